"""``symbeam codegen``: write the hub-beam equations as self-contained C.

Examples::

    symbeam codegen --basis nspim --nodes 21 --out nspim21                 # the explicit form
    symbeam codegen --basis nspim --nodes 21 --integrator --out generated/nspim21

The explicit form (the default) is one translation unit, ``nspim21_dae.c``: ``rhs``,
``rhs_jac``, ``tip`` and the DAE layout CVODES takes; the implicit form two, ``_dae.c`` (the
equations) and ``_jac.c`` (their Jacobian and the readout); ``nspim21.h`` documents the state
and parameter layout. ``--integrator`` writes the implicit form with the Radau IIA integrator
(``symbeam_radau.c``, ``symbeam_radau.h``) and ``nspim21_radau.h``, the model for it, as
``generated/`` holds them. ``--compile`` also builds the shared library that
:func:`symbeam.simulate` loads with ``compiled=True``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ...bases import BASES
from ...analysis.cases import CASES, PAPER_SIZES, get
from ...codegen.generate import FORMS, c_name, compile_library, find_compiler, functions, write_sources
from ...model.energies import COUPLINGS, DEFAULT_COUPLING, PAPER_COUPLING
from ...assembly.dae import system, uses_cells
from ...errors import bad_value
from ...codegen.fmu import write_fmu
from ...simulation.radau import write_integrator
from ...simulation.tolerances import DEFAULT_ATOL, DEFAULT_RTOL, absolute_tolerances
from ._common import add_beam_arguments, add_structure_arguments, model_from, output_path


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``codegen`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "codegen", help="write the equations of motion as self-contained C",
        description="Generate C sources (CasADi CodeGenerator, no CasADi runtime needed) for the explicit "
                    "right-hand side x' = F(t, x, p) or the implicit residual, with their Jacobians.")
    p.add_argument("--basis", default="nspim", choices=sorted(BASES))
    p.add_argument("--nodes", type=int, help=f"NS-PIM nodes (default {PAPER_SIZES['nspim']})")
    p.add_argument("--elements", type=int, help=f"FEM elements (default {PAPER_SIZES['fem']})")
    p.add_argument("--modes", type=int, help=f"AMM modes (default {PAPER_SIZES['amm']})")
    p.add_argument("--model", default=DEFAULT_COUPLING, choices=COUPLINGS,
                   help=f"model of the hierarchy (default {DEFAULT_COUPLING}; the paper's: {PAPER_COUPLING})")
    p.add_argument("--form", default=None, choices=FORMS,
                   help="explicit: x' = F(t, x, p) with the mass-matrix solve inside (CVODES, plain C; the default); "
                        "implicit: x' = ode, 0 = M a - f (IDAS, and the integrator of --integrator)")
    p.add_argument("--integrator", action="store_true",
                   help="also write the Radau IIA integrator (symbeam_radau.c/.h) and DIR/<name>_radau.h, the model "
                        "for it with the library's default tolerances, for a plain-C program (see generated/); "
                        "implies --form implicit")
    p.add_argument("--case", default="spinup-slow", choices=sorted(CASES), help="beam and drive (default spinup-slow)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="output directory; its last part names the files (generated/nspim21 -> nspim21_dae.c)")
    p.add_argument("--fmu", action="store_true",
                   help="also write DIR/<name>.fmu, an FMI 3.0 model-exchange FMU of the explicit form (needs the FMI 3 "
                        "headers: $FMI3_INCLUDE, or pip install fmpy)")
    p.add_argument("--compile", action="store_true", help="also compile DIR/<name>.so with the system C compiler")
    add_beam_arguments(p, default=None, title="beam (the case's by default")
    add_structure_arguments(p)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    case = get(args.case)
    if args.out.name == "" or args.out.exists() and not args.out.is_dir():
        raise bad_value("--out", str(args.out), "a folder to write the sources into (its last part names them)")
    c_name(args.out, "--out")
    output_path("--out", args.out / "x.c")             # the folder made and tried, as the writer would
    if args.integrator and args.form == "explicit":
        raise bad_value("--form", args.form, "implicit (the form the integrator of --integrator takes) or none")
    args.form = args.form or ("implicit" if args.integrator else "explicit")
    start = time.perf_counter()
    model = model_from(args, case.beam)
    gen = functions(system(model, case.drive, args.form, compact=uses_cells(model, args.form, purpose="sources")))
    paths = write_sources(model, case.drive, args.out, gen)
    if args.integrator:
        paths += write_integrator(args.out, DEFAULT_RTOL, absolute_tolerances(model, gen.sys_dae, DEFAULT_ATOL),
                                  gen.sys_dae.channels)
    if args.fmu:
        paths.append(write_fmu(model, case.drive, args.out))
    print(f"# {model.describe().splitlines()[0]}; case {case.name}; form {args.form}")
    print(f"# {gen.sys_dae.n_x} states, {gen.sys_dae.n_z} algebraic; generated in "
          f"{time.perf_counter() - start:.2f} s")
    for path in paths:
        print(f"wrote {path}")
    if args.compile:
        paths = [p for p in paths if not p.name.startswith("symbeam_radau")]
        compiler = find_compiler()
        if compiler is None:
            print("no C compiler found (set $CC); sources only")
            return 1
        start = time.perf_counter()
        lib = compile_library(paths, args.out / f"{args.out.name.replace('-', '_')}.so", compiler)
        print(f"compiled {lib} in {time.perf_counter() - start:.1f} s")
    return 0
