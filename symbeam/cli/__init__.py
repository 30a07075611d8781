"""The ``symbeam`` command line: the entry point (:mod:`~symbeam.cli.entry`) and one module a
subcommand (:mod:`symbeam.cli.commands`)."""

import os

#: OpenBLAS (numpy's, and CasADi's under IPOPT's MUMPS) on one thread unless the environment
#: says otherwise: its other threads spun between the small factorisations of the optimiser and
#: of the models, a robust slew spent 20 s of system time in them and IPOPT took 14.9 s instead of
#: 9.9 s. Read when each library loads: before numpy is imported, and CasADi's at the first solve.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .entry import COMMANDS, build_parser, failure, main  # noqa: E402

__all__ = ["main", "build_parser", "failure", "COMMANDS"]
