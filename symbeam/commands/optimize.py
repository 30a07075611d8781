"""``symbeam optimize``: a rest-to-rest hub slew with an optimised torque, verified by IDAS.

Example::

    symbeam optimize --angle 4.5 --time 10 --tau-max 20 --basis nspim --nodes 11 \\
        --intervals 50 --objective mixed --json out/opt.json --plot out/opt.png

The optimiser works on a few free-hub modes of the chosen model (``--modes``, ``--axial-modes``;
``--full-model`` for the model itself); the optimised torque and the paper's sine torque for
the same slew are both re-simulated with IDAS on the chosen (full) model, independently of
the optimiser's model and collocation grid; the residual tip vibration amplitudes are
measured over the ``--after`` seconds that follow the manoeuvre.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..bases import BASES
from ..energies import COUPLINGS, DEFAULT_COUPLING, PAPER_COUPLING
from ..model import HubBeamModel
from ..optimize import OBJECTIVES, PROFILES, Collocation, Reduction, Slew, compare
from ._common import add_beam_arguments, beam_from, output_paths, plot_suffixes, write_all


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``optimize`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "optimize", help="optimise the hub torque of a rest-to-rest slew (IPOPT), verified by IDAS",
        description="Rest-to-rest slew of the hub by --angle in --time with the hub torque as the "
                    "control (collocation of a modal reduction of the derived equations, IPOPT), "
                    "re-simulated with IDAS on the full model next to the paper's sine torque for "
                    "the same slew (Wu & Haug beam, J_h = 1).")
    p.add_argument("--angle", type=float, required=True, help="slew angle dtheta (rad)")
    p.add_argument("--time", type=float, required=True, help="manoeuvre time T_f (s)")
    p.add_argument("--tau-max", type=float, default=None, help="torque bound |tau| <= tau_max (N m)")
    p.add_argument("--rate-max", type=float, default=None, help="torque rate bound (N m/s)")
    p.add_argument("--basis", choices=sorted(BASES), default="nspim")
    p.add_argument("--model", default=DEFAULT_COUPLING, choices=COUPLINGS,
                   help=f"model of the hierarchy, verified on (default {DEFAULT_COUPLING}; an exact model is "
                        f"optimised on its {PAPER_COUPLING} reduction)")
    p.add_argument("--nodes", type=int, default=11, help="basis size (NS-PIM nodes, FEM elements, AMM modes)")
    p.add_argument("--intervals", type=int, default=50, help="control intervals N (default 50)")
    p.add_argument("--control", choices=PROFILES, default="linear",
                   help="piecewise-constant or continuous piecewise-linear torque (default linear)")
    p.add_argument("--objective", choices=OBJECTIVES, default="mixed")
    p.add_argument("--weight", type=float, default=1e4, help="weight of the vibration energy in 'mixed'")
    p.add_argument("--smoothing", type=float, default=0.01,
                   help="weight of the normalised torque rate in the objective (default 0.01)")
    p.add_argument("--free-end", action="store_true",
                   help="drop the terminal conditions on the deformation and on tau(0), tau(T_f)")
    p.add_argument("--rest-deformation", action="store_true", help=argparse.SUPPRESS)  # the default now
    p.add_argument("--modes", type=int, default=3, help="bending modes of the optimiser's model (default 3)")
    p.add_argument("--axial-modes", type=int, default=0, help="axial modes of the optimiser's model (default 0)")
    p.add_argument("--full-model", action="store_true",
                   help="optimise on the full model instead of a modal reduction (slow)")
    p.add_argument("--points", choices=("legendre", "radau"), default="legendre",
                   help="collocation points (default legendre: no numerical damping)")
    p.add_argument("--substeps", type=int, default=2, help="collocation sub-intervals per control interval")
    p.add_argument("--degree", type=int, default=5, help="collocation points per sub-interval")
    p.add_argument("--max-time", type=float, default=120.0,
                   help="IPOPT wall-time limit (s); the last iterate is verified and reported")
    p.add_argument("--after", type=float, default=10.0, help="span after T_f for the residual vibration (s)")
    p.add_argument("--json", type=Path, metavar="PATH", help="write the histories and figures as JSON")
    p.add_argument("--plot", type=Path, metavar="PNG", help="save the comparison figure")
    p.add_argument("--verbose", action="store_true", help="show IPOPT's iterations")
    add_beam_arguments(p)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    outputs = output_paths(args, {"json": (), "plot": plot_suffixes()})
    beam = beam_from(args)
    model = HubBeamModel.build(args.basis, args.nodes, beam, args.model)
    reduction = None if args.full_model else Reduction(args.modes, args.axial_modes)
    problem = Slew(model, args.angle, args.time, profile=args.control, intervals=args.intervals,
                   tau_max=args.tau_max, rate_max=args.rate_max, objective=args.objective,
                   weight=args.weight, smoothing=args.smoothing,
                   rest_deformation=False if args.free_end else "all", rest_torque=not args.free_end,
                   reduction=reduction, scheme=Collocation(args.degree, args.substeps, points=args.points))
    solution = problem.solve(verbose=args.verbose, max_time=args.max_time, accept_unconverged=True)
    report = compare(solution, after=args.after)
    print(report.summary())
    writers = {"json": lambda path: _write_text(path, json.dumps(report.to_dict())), "plot": report.plot}
    for path in write_all(outputs, writers):
        print(f"# wrote {path}")
    return 0 if solution.stats["success"] else 1


def _write_text(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
