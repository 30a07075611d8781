# Standalone example: the generated 21-node NS-PIM spin-up in plain C, integrated by symbeam's
# Radau IIA integrator (needs cc and libm only). Regenerate the sources with:
#     symbeam codegen --basis nspim --nodes 21 --integrator --out generated/nspim21
# Run with other parameter values (no regeneration): ./spinup 20 omega0=6 E=50e9 (names in nspim21/nspim21.h)
# `make spinup_float`: the model's functions in float (casadi_real float; the integrator computes in double).
# Exit status 0 done, 1 the integration failed, 2 bad input (README.md).
MODEL ?= nspim21
CC ?= cc
SOURCES = main.c $(MODEL)/$(MODEL)_dae.c $(MODEL)/$(MODEL)_jac.c $(MODEL)/symbeam_radau.c
HEADER = -I$(MODEL) -DMODEL_HEADER='"$(MODEL)_radau.h"'

spinup: $(SOURCES)
	$(CC) -O1 -c $(MODEL)/$(MODEL)_dae.c -o $(MODEL)_dae.o
	$(CC) -O1 -c $(MODEL)/$(MODEL)_jac.c -o $(MODEL)_jac.o
	$(CC) -O2 -c $(MODEL)/symbeam_radau.c -o symbeam_radau.o
	$(CC) -O2 $(HEADER) main.c $(MODEL)_dae.o $(MODEL)_jac.o symbeam_radau.o -lm -o $@

spinup_float: $(SOURCES)
	$(CC) -O1 -DSYMBEAM_FLOAT -Dcasadi_real=float -c $(MODEL)/$(MODEL)_dae.c -o $(MODEL)_dae_float.o
	$(CC) -O1 -DSYMBEAM_FLOAT -Dcasadi_real=float -c $(MODEL)/$(MODEL)_jac.c -o $(MODEL)_jac_float.o
	$(CC) -O2 -DSYMBEAM_FLOAT -c $(MODEL)/symbeam_radau.c -o symbeam_radau_float.o
	$(CC) -O2 -DSYMBEAM_FLOAT $(HEADER) main.c $(MODEL)_dae_float.o $(MODEL)_jac_float.o symbeam_radau_float.o -lm -o $@

run: spinup
	./spinup 20

clean:
	rm -f spinup spinup_float *.o

.PHONY: run clean
