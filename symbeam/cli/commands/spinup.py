"""``symbeam spinup``: the paper's prescribed spin-up of the hub."""

from __future__ import annotations

from ...drive import SpinUp
from ._common import add_simulation_arguments, run_and_report


def add_parser(sub) -> None:
    p = sub.add_parser("spinup", help="prescribed hub spin-up (paper Figs 7-11, Tables 4-5)",
                       description="Spin the hub up to --omega0 in --ts seconds by the paper's law "
                                   "Omega(t) = Omega0/Ts (t - Ts/(2 pi) sin(2 pi t/Ts)) and hold it.")
    p.add_argument("--omega0", type=float, default=4.0, help="final spin rate in rad/s (default 4)")
    p.add_argument("--ts", type=float, default=15.0, help="spin-up time in s (default 15)")
    add_simulation_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    drive = SpinUp(args.omega0, args.ts)
    return run_and_report(args, drive, (args.ts, args.t_end))
