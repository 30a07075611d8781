"""``symbeam static``: deflection of a non-rotating beam, compared with the exact solution.

Examples::

    symbeam static --bc cantilever --load uniform --basis nspim --dofs 22 --json out/v.json
    symbeam static --model exact --load tip-moment --moment 3.14159 --basis fem --dofs 42
    symbeam static --model exact --load tip-force --force 5 --basis nspim --dofs 81 --steps 40
    symbeam static --3d --model exact --load tip-force --force-vector 0,1,1 --GJ 1 --EI-flap 3 --pitch 0.3 --nodes 11

``--model exact`` solves the geometrically exact beam (large deflection) by Newton's method
under ``--steps`` load increments; its references are the circular arc (tip moment) and the
elastica (tip force) of an inextensible cantilever. ``--3d --GJ`` carries the section's frame
(``--EI`` lagwise, ``--EI-flap`` flapwise, ``--pitch``) and writes the twist ``phi`` beside ``u, v, w``.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

from ...bases import BASES, ShapeBasis, make_basis, size_from_dofs
from ...bc import parse_bc
from ...errors import bad_value
from ...analysis.closed_form import circular_arc, elastica, exact_deflection
from ...analysis.static import LOAD_KINDS, STATIC_MODELS, Load, StaticSolution, solve_static
from ._common import SIZE_FLAGS, basis_size, output_paths, three_numbers, write_json

#: End conditions offered on the command line (those with an exact reference).
BCS = ("cantilever", "simply-simply", "clamped-simply")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``static`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "static", help="static deflection (linear or geometrically exact) under a uniform load, an end moment or an end force",
        description="Static deflection of a non-rotating Euler-Bernoulli beam with one basis, "
                    "tabulated against the exact solution (unit beam L = EI = q = Me = 1 by default).")
    p.add_argument("--bc", choices=BCS, default="cantilever", help="end conditions (x=0 - x=L)")
    p.add_argument("--model", choices=STATIC_MODELS, default="linear",
                   help="linear beam theory (default) or the geometrically exact beam (large deflection)")
    p.add_argument("--load", choices=LOAD_KINDS, default="uniform",
                   help="uniform load q, moment Me at x = L, or transverse force P at x = L")
    p.add_argument("--basis", choices=sorted(BASES), default="nspim")
    p.add_argument("--dofs", type=int, default=None,
                   help="DOFs before boundary conditions, as in the paper: NS-PIM nodes, "
                        "2 x FEM nodes (22 -> 10 elements), AMM modes (default 22; or the mesh by the next flags)")
    p.add_argument("--nodes", type=int, help="NS-PIM nodes (in place of --dofs)")
    p.add_argument("--elements", type=int, help="FEM elements (in place of --dofs)")
    p.add_argument("--modes", type=int, help="AMM modes (in place of --dofs)")
    p.add_argument("--q", type=float, default=1.0, help="uniform load (N/m) for --load uniform")
    p.add_argument("--moment", type=float, default=1.0, help="end moment Me (N m) for --load tip-moment")
    p.add_argument("--force", type=float, default=1.0, help="end force P (N) for --load tip-force")
    p.add_argument("--EA", type=float, default=None,
                   help="axial stiffness (N) of the exact model (default 1e6 EI/L^2: stretching negligible)")
    p.add_argument("--steps", type=int, default=20, help="load increments of the exact model (default 20)")
    p.add_argument("--EI", "--EI-lag", dest="EI", type=float, default=1.0,
                   help="bending stiffness (N m^2; with --3d --GJ the lagwise one, about the section's axis g3)")
    p.add_argument("--length", type=float, default=1.0, help="beam length L (m)")
    p.add_argument("--json", type=Path, metavar="PATH", help="also write x, v, v_exact as JSON")
    p.add_argument("--3d", dest="spatial", action="store_true",
                   help="in space: a cantilever under the tip force --force-vector (with --load tip-force); the "
                        "table and the JSON give w, the flapwise deflection, beside u and v")
    p.add_argument("--force-vector", metavar="FX,FY,FZ",
                   help="the tip force in the beam's frame (x along it, y lagwise, z flapwise), N; with --3d "
                        "(default 0,0,--force)")
    t = p.add_argument_group("the section's frame (with --3d: the twist phi solved with the displacements)")
    t.add_argument("--GJ", type=float, help="torsional stiffness (N m^2): the section's frame and its twist")
    t.add_argument("--EI-flap", type=float, help="flapwise bending stiffness, about the section's axis g2 (N m^2; "
                                                 "default --EI), with --GJ")
    t.add_argument("--pitch", type=float, metavar="RAD",
                   help="the section's principal axes turned about the beam's axis, rad, with --GJ")
    p.set_defaults(func=run)
    return p


def basis_from(args: argparse.Namespace) -> ShapeBasis:
    """The basis of ``--basis`` and ``--dofs`` or its size flag (``--nodes``, ``--elements``,
    ``--modes``, as the other commands: :func:`~symbeam.cli.commands._common.basis_size`)."""
    given = [flag for flag in SIZE_FLAGS.values() if getattr(args, flag) is not None]
    if given and args.dofs is not None:
        raise bad_value("--dofs", args.dofs, f"left out with --{given[0]} (both give the mesh)")
    size = basis_size(args) if given else size_from_dofs(args.basis, 22 if args.dofs is None else args.dofs)
    return make_basis(args.basis, size, args.length, args.bc)


def section(args: argparse.Namespace) -> dict:
    """The section's frame of ``--GJ``, ``--EI-flap``, ``--pitch`` (keywords of ``solve_static_3d``)."""
    given = [(flag, getattr(args, name)) for flag, name in (("--GJ", "GJ"), ("--EI-flap", "EI_flap"),
                                                            ("--pitch", "pitch")) if getattr(args, name) is not None]
    if given and not args.spatial:
        raise bad_value(*given[0], "only with --3d (the section's frame and its twist are of the beam in space)")
    if given and args.GJ is None:
        raise bad_value(*given[0], "only with --GJ, the torsional stiffness (N m^2) of the section's frame")
    return {} if args.GJ is None else {"GJ": args.GJ, "EI_flap": args.EI_flap, "pitch": args.pitch or 0.0}


def solve(args: argparse.Namespace) -> tuple[StaticSolution, np.ndarray | None, np.ndarray | None]:
    """The solution the arguments ask for and the exact ``(u, v)`` at its sample points (or None)."""
    basis = basis_from(args)
    magnitude = {"uniform": args.q, "tip-moment": args.moment, "tip-force": args.force}[args.load]
    sol = solve_static(basis, args.EI, Load.named(args.load, magnitude), model=args.model, EA=args.EA,
                       steps=args.steps)
    if args.model == "linear":
        v = exact_deflection(args.bc, args.load, sol.x, q=args.q, EI=args.EI, L=args.length,
                             Me=args.moment, P=args.force)
        return sol, (None if v is None else np.zeros_like(v)), v
    if parse_bc(args.bc) != parse_bc("cantilever") or args.load == "uniform":
        return sol, None, None                    # no closed form of the exact model
    if args.load == "tip-moment":
        return sol, *circular_arc(sol.x, args.moment, args.EI)
    if args.force == 0:
        return sol, np.zeros_like(sol.x), np.zeros_like(sol.x)
    try:
        u, v = elastica(sol.x, abs(args.force), args.EI, args.length)      # a negative force mirrors it
    except ValueError as err:                 # beyond the reference's range: the solution alone
        warnings.warn(f"symbeam: no exact reference: {err}", stacklevel=2)
        return sol, None, None
    return sol, u, np.sign(args.force) * v


def run_3d(args: argparse.Namespace) -> int:
    """``static --3d``: the cantilever under a tip force in any direction (``solve_static_3d``)."""
    from ...analysis.spatial_static import solve_static_3d
    if args.load != "tip-force":
        raise bad_value("--load", args.load, "tip-force with --3d (the force of --force-vector)")
    if args.bc != "cantilever":
        raise bad_value("--bc", args.bc, "cantilever with --3d")
    frame = section(args)
    outputs = output_paths(args, {"json": ()})
    force = (0.0, 0.0, args.force) if args.force_vector is None else \
        three_numbers("--force-vector", args.force_vector, "FX,FY,FZ in N (e.g. 0,1,1)")
    sol = solve_static_3d(basis_from(args), args.EI, force, model=args.model, EA=args.EA, steps=args.steps,
                          **frame)
    print(f"# {sol.basis.describe()}; tip force ({', '.join(f'{f:g}' for f in sol.force)}) N; model {args.model}")
    twist = sol.phi is not None
    print(f"{'x':>10} {'u':>14} {'v':>14} {'w':>14}" + (f" {'phi':>14}" if twist else ""))
    for i, x in enumerate(sol.x):
        print(f"{x:10.5f} {sol.u[i]:14.6e} {sol.v[i]:14.6e} {sol.w[i]:14.6e}" + (f" {sol.phi[i]:14.6e}" if twist else ""))
    if outputs:
        write_json(outputs["json"], {**sol.to_dict(), "basis": args.basis, "dofs": sol.basis.raw_dofs, "bc": args.bc,
                                     "load": args.load}, indent=1)
        print(f"# wrote {args.json}")
    return 0


def run(args: argparse.Namespace) -> int:
    if args.spatial:
        return run_3d(args)
    if args.force_vector is not None:
        raise bad_value("--force-vector", args.force_vector, "only with --3d (in the plane: --force)")
    section(args)
    outputs = output_paths(args, {"json": ()})
    sol, u_exact, v_exact = solve(args)
    print(f"# {sol.basis.describe()}; load {args.load}; model {args.model}")
    exact = args.model == "exact"
    head = (f"{'u':>14} " if exact else "") + f"{'v':>14}"
    if v_exact is not None:
        head += (f" {'u_exact':>14}" if exact else "") + f" {'v_exact':>14} {'error':>11}"
    print(f"{'x':>10} {head}")
    for i, x in enumerate(sol.x):
        row = (f"{sol.u[i]:14.6e} " if exact else "") + f"{sol.v[i]:14.6e}"
        if v_exact is not None:
            err = np.hypot(sol.u[i] - u_exact[i], sol.v[i] - v_exact[i])
            row += (f" {u_exact[i]:14.6e}" if exact else "") + f" {v_exact[i]:14.6e} {err:11.2e}"
        print(f"{x:10.5f} {row}")
    if outputs:
        listed = lambda a: None if a is None else a.tolist()
        write_json(outputs["json"], {
            "x": sol.x.tolist(), "u": sol.u.tolist(), "v": sol.v.tolist(),
            "u_exact": listed(u_exact), "v_exact": listed(v_exact), "model": args.model,
            "basis": args.basis, "dofs": sol.basis.raw_dofs, "bc": args.bc, "load": args.load,
        }, indent=1)
        print(f"# wrote {args.json}")
    return 0
