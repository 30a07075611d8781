"""``symbeam optimize``: a rest-to-rest hub slew with an optimised torque, verified by simulation.

Example::

    symbeam optimize --angle 4.49 --time 10 --tau-max 10 --basis nspim --nodes 21 \\
        --json out/opt.json --plot out/opt.png

The optimiser works on a few free-hub modes of the chosen model (``--modes``, ``--axial-modes``;
``--full-model`` for the model itself), corrected by the chosen model's own simulations
(``--corrections``); the optimised torque and its baselines (the paper's sine torque and the ZV,
ZVD and EI input-shaped commands for the same slew, ``--baselines``) are all re-simulated
(Radau IIA on the model compiled to C) on the chosen (full) model; the residual tip vibration amplitudes are measured over the
``--after`` seconds that follow the manoeuvre. ``--robust E=0.9:1.1:3`` optimises one torque
for several stiffnesses (any model parameter) and checks it against the nominal optimum across
the range; ``--min-time`` finds the shortest slew within the bounds. ``--structure FILE.toml``
slews several beams on the hub: each beam reduced to its own modes (on a free hub that carries
the other beams as rigid bodies), the residual vibration the largest of their tips'.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from ...bases import BASES
from ...model.energies import COUPLINGS, DEFAULT_COUPLING
from ...errors import Interrupted, bad_value, finite_number
from ...control.optimize import OBJECTIVES, PROFILES, Collocation, Reduction, RobustParameter, Slew, compare, rigid_inertia
from ...control.optimize.reduction import KINEMATICS
from ...control.optimize.report import BASELINES
from ...control.optimize.robustness import MAX_POINTS, robust_check
from ._common import (add_beam_arguments, add_structure_arguments, check_output_grid, model_from, output_paths,
                      plot_suffixes, write_all, write_json)

#: The output step of the verifications (s).
VERIFY_DT = 0.01


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``optimize`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "optimize", help="optimise the hub torque of a rest-to-rest slew (IPOPT), verified by simulation",
        description="Rest-to-rest slew of the hub by --angle in --time with the hub torque as the "
                    "control (collocation of a modal reduction corrected by the model's own simulations, "
                    "IPOPT), re-simulated on the full model next to the paper's sine torque and "
                    "input-shaped commands for the same slew (Wu & Haug beam, J_h = 1).")
    p.add_argument("--angle", type=float, required=True, help="slew angle dtheta (rad)")
    p.add_argument("--time", type=float, default=None,
                   help="manoeuvre time T_f (s); with --min-time the initial guess (default 1.5 x the rigid "
                        "bang-bang time)")
    p.add_argument("--tau-max", type=float, default=None, help="torque bound |tau| <= tau_max (N m)")
    p.add_argument("--rate-max", type=float, default=None, help="torque rate bound (N m/s)")
    p.add_argument("--basis", choices=sorted(BASES), default="nspim")
    p.add_argument("--model", default=DEFAULT_COUPLING, choices=COUPLINGS,
                   help=f"model of the hierarchy the torque is for: it corrects the optimiser's reduction and "
                        f"verifies the result (default {DEFAULT_COUPLING})")
    p.add_argument("--nodes", type=int, default=None,
                   help="basis size (NS-PIM nodes, FEM elements, AMM modes; default 11)")
    p.add_argument("--elements", type=int, default=None, help="FEM elements (with --basis fem, as the other commands)")
    add_structure_arguments(p)
    p.add_argument("--intervals", type=int, default=50, help="control intervals N (default 50)")
    p.add_argument("--control", choices=PROFILES, default="linear",
                   help="piecewise-constant or continuous piecewise-linear torque (default linear)")
    p.add_argument("--objective", choices=[o for o in OBJECTIVES if o != "time"], default="mixed")
    p.add_argument("--weight", type=float, default=1e4, help="weight of the vibration energy in 'mixed'")
    p.add_argument("--smoothing", type=float, default=0.01,
                   help="weight of the normalised torque rate in the objective (default 0.01)")
    p.add_argument("--free-end", action="store_true",
                   help="drop the terminal conditions on the deformation and on tau(0), tau(T_f)")
    p.add_argument("--rest-deformation", action="store_true", help=argparse.SUPPRESS)  # the default now
    p.add_argument("--modes", type=int, default=3, help="bending modes of the optimiser's model (default 3)")
    p.add_argument("--axial-modes", type=int, default=0, help="axial modes of the optimiser's model (default 0)")
    p.add_argument("--kinematics", choices=KINEMATICS, default="auto",
                   help="the kinematics of an exact model's reduction: the full or the first-order model of its "
                        "modes, or auto (default): the one whose first two passes (uncorrected, corrected once) "
                        "leave the model itself with less vibration")
    p.add_argument("--full-model", action="store_true",
                   help="optimise on the full model instead of a modal reduction (slow)")
    p.add_argument("--corrections", type=int, default=6,
                   help="at most this many corrections of the reduction by the model (default 6; 0: none)")
    p.add_argument("--robust", action="append", default=[], metavar="NAME=LO:HI:COUNT",
                   help="one torque for COUNT copies of the dynamics with the parameter NAME (E, rho, S, I, "
                        "J_h, a, ...) from LO to HI times its nominal value; repeatable")
    p.add_argument("--robust-measure", choices=("worst", "sum"), default="worst",
                   help="minimise the worst (default) or the summed vibration energy of the copies")
    p.add_argument("--robust-exchange", action=argparse.BooleanOptionalAction, default=True,
                   help="add copies where the robust torque leaves the model more vibration than at its copies, "
                        "between them on the check grid of the default --robust-points, and solve again (default; "
                        "the COUNT copies are the first ones)")
    p.add_argument("--robust-points", type=int, default=None, metavar="N",
                   help="check the robust and the nominal torque at N values of each --robust parameter across "
                        "its range (default 2 COUNT - 1, at least 5: the copies and the midpoints between them)")
    p.add_argument("--min-time", action="store_true",
                   help="find the shortest manoeuvre within --tau-max whose vibration energy at its end is "
                        "at most --max-vibration")
    p.add_argument("--max-vibration", type=float, default=None,
                   help="the bound of --min-time on the vibration energy (J; default 1e-6 J dtheta^2/T^2)")
    p.add_argument("--baselines", default=",".join(BASELINES),
                   help=f"baselines verified next to the optimum, a comma list of {', '.join(BASELINES)} "
                        "(default all; the sine is always shown)")
    p.add_argument("--shaped-modes", type=int, default=None,
                   help="modes the input shapers cancel (default: --modes)")
    p.add_argument("--points", choices=("legendre", "radau"), default="legendre",
                   help="collocation points (default legendre: no numerical damping)")
    p.add_argument("--substeps", type=int, default=2, help="collocation sub-intervals per control interval")
    p.add_argument("--degree", type=int, default=5, help="collocation points per sub-interval")
    p.add_argument("--max-time", type=float, default=120.0,
                   help="wall-time limit of the optimisation (s); the best iterate is verified and reported")
    p.add_argument("--after", type=float, default=10.0, help="span after T_f for the residual vibration (s)")
    p.add_argument("--compiled", action=argparse.BooleanOptionalAction, default=True,
                   help="verify the torques on the model compiled to C (default; about 5x faster than the "
                        "virtual machine, which --no-compiled uses and a machine without a C compiler falls back to)")
    p.add_argument("--json", type=Path, metavar="PATH", help="write the histories and figures as JSON")
    p.add_argument("--plot", type=Path, metavar="PNG", help="save the comparison figure")
    p.add_argument("--robust-plot", type=Path, metavar="PNG",
                   help="save the residual vibration across the --robust range (robust and nominal torque)")
    p.add_argument("--verbose", action="store_true", help="show IPOPT's iterations")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_beam_arguments(p)
    p.set_defaults(func=run)
    return p


def _size(args: argparse.Namespace) -> int:
    """The basis size: ``--nodes`` (any basis; --modes is the optimiser's reduction here), or
    ``--elements`` with ``--basis fem``."""
    if args.elements is not None:
        if args.basis != "fem":
            raise bad_value("--elements", args.elements, f"only with --basis fem (this run uses --basis {args.basis})")
        if args.nodes is not None and args.nodes != args.elements:
            raise bad_value("--nodes", args.nodes, f"left out, or equal to --elements {args.elements}: both give the "
                                                   "FEM size")
        return args.elements
    return 11 if args.nodes is None else args.nodes


def run(args: argparse.Namespace) -> int:
    outputs = output_paths(args, {"json": (), "plot": plot_suffixes, "robust_plot": plot_suffixes})
    names = tuple(b.strip() for b in args.baselines.split(",") if b.strip()) if args.baselines != "none" else ()
    for b in names:
        if b not in BASELINES:
            raise bad_value("--baselines", args.baselines, f"a comma list of {', '.join(BASELINES)} or none")
    finite_number(args.after, "--after", "a finite span > 0 (s) after the manoeuvre")
    if args.shaped_modes is not None and not 1 <= args.shaped_modes <= 20:
        raise bad_value("--shaped-modes", args.shaped_modes, "an integer in 1..20")
    if "robust_plot" in outputs and not args.robust:
        raise bad_value("--robust-plot", str(outputs["robust_plot"]), "only with --robust")
    if args.robust_points is not None and not (args.robust and 2 <= args.robust_points <= MAX_POINTS):
        raise bad_value("--robust-points", args.robust_points, f"an integer in 2..{MAX_POINTS}, with --robust")
    if not args.robust_exchange and not args.robust:
        raise bad_value("--robust-exchange", False, "only with --robust")
    if args.time is None and not args.min_time:
        raise bad_value("--time", None, "a manoeuvre time (s); only --min-time may leave it out")
    robust = tuple(RobustParameter.parse(r) for r in args.robust)
    model = model_from(args, size=_size(args))     # (--modes is the optimiser's reduction here)
    T_f = args.time
    if T_f is None:                         # 1.5 x the rigid bang-bang time
        if args.tau_max is None:
            raise bad_value("--tau-max", None, "a torque bound (N m) with --min-time")
        T_f = 3.0 * (rigid_inertia(model) * abs(args.angle) / args.tau_max) ** 0.5
    for flag, count, top in (("--modes", args.modes, model.basis.n_transverse),
                             ("--axial-modes", args.axial_modes, model.basis.n_axial)):
        if not args.full_model and count > top:
            raise bad_value(flag, count, f"at most the {top} coordinates of the model's basis ({model.basis.describe()})")
    check_output_grid("--time", T_f, T_f + args.after, VERIFY_DT, 3 * model.n + 12, 2 + len(names),
                      "a shorter --time or --after (the torques are verified over T_f + --after)")
    reduction = None if args.full_model else Reduction(args.modes, args.axial_modes, kinematics=args.kinematics)
    problem = Slew(model, args.angle, T_f, profile=args.control, intervals=args.intervals,
                   tau_max=args.tau_max, rate_max=args.rate_max,
                   objective="time" if args.min_time else args.objective, weight=args.weight,
                   smoothing=args.smoothing, rest_deformation=False if args.free_end else "all",
                   rest_torque=not args.free_end, reduction=reduction,
                   scheme=Collocation(args.degree, args.substeps, points=args.points),
                   corrections=args.corrections, robust=robust, robust_measure=args.robust_measure,
                   robust_exchange=args.robust_exchange,
                   max_vibration=args.max_vibration)
    progress = False if args.quiet else None
    solve = dict(verbose=args.verbose, max_time=args.max_time, accept_unconverged=True, progress=progress)
    solution = None
    try:
        solution = problem.solve(**solve)
        nominal = (dataclasses.replace(problem, robust=(), reduction=solution.problem.reduction).solve(**solve)
                   if robust else None)          # the kinematics the robust solve chose on the nominal slew
    except KeyboardInterrupt as err:      # the best pass so far; the robust optimum over the nominal's
        raise _keep_partial(err, outputs, solution, "the optimisation")
    verify = dict(after=args.after, dt=VERIFY_DT, compiled=args.compiled)
    try:
        report = compare(solution, names=names, shaped_modes=args.shaped_modes, **verify)
        check = robust_check(problem, {"robust": solution.torque, "nominal": nominal.torque}, points=args.robust_points,
                             verified={"robust": report.optimised}, **verify) if robust else None
    except (Exception, KeyboardInterrupt) as err:   # the verifications failed or interrupted: the torque is kept
        raise _keep_partial(err, outputs, solution, "the verifications")
    print(report.summary())
    data = report.to_dict()
    if robust:
        data["robust"] = dict(check.to_dict(), measure=args.robust_measure,
                              copies=len(problem.copies()), added=solution.stats.get("exchange", {}).get("added", []),
                              exchange=solution.stats.get("exchange"),
                              ratio=check.worst("robust") / check.worst("nominal"),
                              nominal_control=nominal.torque.values.tolist())
        print(f"robust: worst residual amplitude over {', '.join(check.names)} in "
              + ", ".join(f"{r.low:g}..{r.high:g}" for r in robust)
              + f" x nominal ({len(check.factors)} points): robust {check.worst('robust'):.3e} m, nominal optimum "
              f"{check.worst('nominal'):.3e} m (ratio {data['robust']['ratio']:.3g})")
        if "exchange" in solution.stats:
            ex = solution.stats["exchange"]
            print(f"robust: {len(problem.copies())} copies, added "
                  + (", ".join("(" + ", ".join(f"{f:.4g}" for f in x) + ")" for x in ex["added"]) or "none")
                  + f" ({ex['stopped']})")
    if not solution.stats["success"]:          # IPOPT's last iterate, not an optimum: marked so
        data["partial"] = True
    writers = {"json": lambda path: write_json(path, data), "plot": report.plot,
               "robust_plot": lambda path: check.plot(path)}
    for path in write_all(outputs, writers):
        print(f"# wrote {path}")
    if not solution.stats["success"]:          # an iterate at IPOPT's limit: said, and exit 1
        st = solution.stats
        print(f"symbeam optimize: failed: IPOPT stopped at {st['status']} ({st['iterations']} iterations): the "
              "torque verified and written is its last iterate, not a converged optimum; allow more --max-time, "
              "or try fewer --intervals or --modes", file=sys.stderr)
        return 1
    return 0


def _keep_partial(err: BaseException, outputs: dict, solution, where: str) -> BaseException:
    """On Ctrl-C or a failure: the optimised torque (``solution``, or the best pass's of an
    interrupted solve), unverified and marked partial, to --json; returns the error to raise (a
    bare ``KeyboardInterrupt`` becomes an :class:`Interrupted` stopped in ``where``)."""
    interrupted = isinstance(err, KeyboardInterrupt)
    if interrupted and not isinstance(err, Interrupted):
        err = Interrupted(where)
    if solution is not None:
        err.partial = solution
    sol = getattr(err, "partial", None)
    if sol is None or "json" not in outputs:
        return err
    data = {"status": "interrupted" if interrupted else "failed", "partial": True,
            "error": f"interrupted at {err.where}" if interrupted else f"{where} failed: {' '.join(str(err).split())}",
            "T_f": sol.T_f, "control": {"profile": sol.torque.kind, "values": sol.torque.values.tolist(),
                                        "edges": sol.torque.edges.tolist()},
            "passes": sol.stats.get("passes", []), "model_vibration_energy": sol.stats.get("model_vibration_energy")}
    write_json(outputs["json"], data)
    err.written = [str(outputs["json"])]
    return err
