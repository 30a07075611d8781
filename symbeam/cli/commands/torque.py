"""``symbeam torque``: the hub driven by the paper's sine torque, its angle free."""

from __future__ import annotations

from ...drive import SineTorque
from ._common import add_simulation_arguments, run_and_report


def add_parser(sub) -> None:
    p = sub.add_parser("torque", help="torque-driven hub (paper Figs 12-13)",
                       description="Drive the hub by tau(t) = tau0 sin(2 pi t/Tt) for t <= Tt, 0 after.")
    p.add_argument("--tau0", type=float, default=10.0, help="torque amplitude in N m (default 10)")
    p.add_argument("--tt", type=float, default=10.0, help="torque duration in s (default 10)")
    add_simulation_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    return run_and_report(args, SineTorque(args.tau0, args.tt), (args.tt, args.t_end))
