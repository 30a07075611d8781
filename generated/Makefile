# Standalone example: the generated 21-node NS-PIM spin-up, integrated for 1 s in plain C.
# Regenerate the sources with:  symbeam codegen --basis nspim --nodes 21 --form explicit --out generated/nspim21
# Run with other parameter values (no regeneration): ./spinup 1.0 1e-3 omega0=6 E=50e9  (names in nspim21/nspim21.h)
MODEL ?= nspim21
CC ?= cc

spinup: main.c $(MODEL)/$(MODEL)_dae.c $(MODEL)/$(MODEL)_jac.c
	$(CC) -O2 -c $(MODEL)/$(MODEL)_dae.c -o $(MODEL)_dae.o
	$(CC) -O0 -c $(MODEL)/$(MODEL)_jac.c -o $(MODEL)_jac.o
	$(CC) -O2 -I$(MODEL) -DMODEL_HEADER='"$(MODEL).h"' main.c $(MODEL)_dae.o $(MODEL)_jac.o -lm -o $@

run: spinup
	./spinup 1.0 1e-3

clean:
	rm -f spinup *.o

.PHONY: run clean
