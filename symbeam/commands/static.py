"""``symbeam static``: deflection of a non-rotating beam, compared with the exact solution.

Example::

    symbeam static --bc cantilever --load uniform --basis nspim --dofs 22 --json out/v.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ..bases import BASES, make_basis, size_from_dofs
from ..exact import exact_deflection
from ..static import LOAD_KINDS, Load, StaticSolution, solve_static
from ._common import output_paths

#: End conditions offered on the command line (those with an exact reference).
BCS = ("cantilever", "simply-simply", "clamped-simply")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``static`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "static", help="static deflection under a uniform load or an end moment",
        description="Static deflection of a non-rotating Euler-Bernoulli beam with one basis, "
                    "tabulated against the exact solution (unit beam L = EI = q = Me = 1 by default).")
    p.add_argument("--bc", choices=BCS, default="cantilever", help="end conditions (x=0 - x=L)")
    p.add_argument("--load", choices=LOAD_KINDS, default="uniform",
                   help="uniform load q, or moment Me at x = L")
    p.add_argument("--basis", choices=sorted(BASES), default="nspim")
    p.add_argument("--dofs", type=int, default=22,
                   help="DOFs before boundary conditions, as in the paper: NS-PIM nodes, "
                        "2 x FEM nodes (22 -> 10 elements), AMM modes (default 22)")
    p.add_argument("--q", type=float, default=1.0, help="uniform load (N/m) for --load uniform")
    p.add_argument("--moment", type=float, default=1.0, help="end moment Me (N m) for --load tip-moment")
    p.add_argument("--EI", type=float, default=1.0, help="bending stiffness (N m^2)")
    p.add_argument("--length", type=float, default=1.0, help="beam length L (m)")
    p.add_argument("--json", type=Path, metavar="PATH", help="also write x, v, v_exact as JSON")
    p.set_defaults(func=run)
    return p


def solve(args: argparse.Namespace) -> tuple[StaticSolution, np.ndarray | None]:
    """The solution the arguments ask for, and the exact deflection at its sample points (or None)."""
    basis = make_basis(args.basis, size_from_dofs(args.basis, args.dofs), args.length, args.bc)
    load = Load.named(args.load, args.q if args.load == "uniform" else args.moment)
    sol = solve_static(basis, args.EI, load)
    exact = exact_deflection(args.bc, args.load, sol.x, q=args.q, EI=args.EI, L=args.length,
                             Me=args.moment)
    return sol, exact


def run(args: argparse.Namespace) -> int:
    outputs = output_paths(args, {"json": ()})
    sol, exact = solve(args)
    print(f"# {sol.basis.describe()}; load {args.load}")
    print(f"{'x':>10} {'v':>14} {'v_exact':>14} {'error':>11}")
    for i, (x, v) in enumerate(zip(sol.x, sol.v)):
        ref = "" if exact is None else f"{exact[i]:14.6e} {v - exact[i]:11.2e}"
        print(f"{x:10.5f} {v:14.6e} {ref}")
    if outputs:
        outputs["json"].parent.mkdir(parents=True, exist_ok=True)
        outputs["json"].write_text(json.dumps({
            "x": sol.x.tolist(), "v": sol.v.tolist(),
            "v_exact": None if exact is None else exact.tolist(),
            "basis": args.basis, "dofs": args.dofs, "bc": args.bc, "load": args.load,
        }, indent=1))
        print(f"# wrote {args.json}")
    return 0
