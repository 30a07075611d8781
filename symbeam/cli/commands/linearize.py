"""``symbeam linearize``: the state-space model ``A, B, C, D`` of a hub-beam system about rest,
steady spin or a state, with its eigenvalues (see :mod:`symbeam.analysis.linear`).

Example::

    symbeam linearize --basis fem --elements 10 --json out/lin.json
    symbeam linearize --about spin --omega 4 --hub prescribed --nodes 21
"""

from __future__ import annotations

import argparse
import numpy as np

from ...errors import bad_value
from ...analysis.linear import ABOUT, HUBS, linearize
from ...analysis.modal.spin import spin_rate
from ._common import add_beam_arguments, add_discretisation_arguments, model_from, output_paths, write_all, write_json


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``linearize`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "linearize", help="state-space model (A, B, C, D) about rest, steady spin or a state",
        description="Linearise the derived equations by AD: x' = A x + B u, y = C x + D u with the hub "
                    "torque as input when the hub is free, and outputs hub angle, hub rate, tip deflection "
                    "and root bending strain (the curvature at the root, 1/m). Prints the lowest modes.")
    add_discretisation_arguments(p)
    add_beam_arguments(p)
    s = p.add_argument_group("linearisation")
    s.add_argument("--about", choices=ABOUT[:2], default="rest",
                   help="rest (default) or steady spin at --omega")
    s.add_argument("--omega", type=float, default=None, help="spin rate of --about spin (rad/s)")
    s.add_argument("--hub", choices=HUBS, default="free",
                   help="free: the hub angle a state, the torque the input (default); prescribed: the "
                        "deformation alone")
    s.add_argument("--show", type=int, default=6, help="modes printed (default 6)")
    o = p.add_argument_group("output")
    o.add_argument("--json", metavar="PATH", help="write A, B, C, D, states, inputs, outputs, eigenvalues as JSON")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    outputs = output_paths(args, {"json": ()})
    if args.about == "spin" and args.omega is None:
        raise bad_value("--omega", None, "the spin rate (rad/s) with --about spin")
    if args.about == "rest" and args.omega is not None:
        raise bad_value("--omega", args.omega, "only with --about spin")
    if not (isinstance(args.show, int) and args.show >= 0):
        raise bad_value("--show", args.show, "an integer >= 0")
    model = model_from(args)
    if args.omega is not None:                   # the spin rate's checks, said of the option
        try:
            spin_rate(model, args.omega, None)
        except ValueError as err:
            raise bad_value("--omega", args.omega, str(err).partition("is not allowed: ")[2]) from None
    lin = linearize(model, args.about, Omega=args.omega, hub=args.hub)
    print(f"{model.describe().splitlines()[0]}")
    print(lin.describe())
    omega, zeta = lin.modes()
    print(f"  {'mode':>4}  {'f (Hz)':>12}  {'omega (rad/s)':>14}  {'zeta':>10}")
    for i, (w, z) in enumerate(zip(omega[:args.show], zeta[:args.show]), 1):
        print(f"  {i:>4}  {w / (2 * np.pi):12.6g}  {w:14.6g}  {z:10.3g}")
    writers = {"json": lambda path: write_json(path, lin.to_dict())}
    for path in write_all(outputs, writers):
        print(f"wrote {path}")
    return 0
