"""A robust slew: one torque for a beam whose stiffness is known to 10 %.
=========================================================================

The full run::

    python examples/robust_slew.py                 # NS-PIM 11 nodes, E from 0.9 to 1.1 of nominal
    python examples/robust_slew.py --nodes 21 --copies 7 --out out/robust

The paper's slew (4.49 rad in 10 s, ``|tau| <= 10 N m``) on the exact model of the Wu-Haug beam,
optimised twice: for the nominal Young's modulus, and robustly, one torque for ``--copies``
copies of the dynamics with ``E`` from 0.9 to 1.1 of nominal (the copies share the torque; their
worst vibration energy at the end is minimised). Both torques are then re-simulated by IDAS at
stiffnesses across the range, between the copies too: the nominal optimum, exact at its own
stiffness, leaves a vibration that grows fast away from it; the robust one stays low across the
range. Prints the worst residual amplitudes and writes ``robust_slew.png`` (residual against the
stiffness) and ``robust_slew.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from symbeam import HubBeamModel  # noqa: E402
from symbeam.control.optimize import Collocation, Slew  # noqa: E402
from symbeam.control.optimize.robustness import robust_check  # noqa: E402

#: Arguments of the documentation's gallery page: NS-PIM 5 nodes, 3 copies, 20 intervals.
DOCS_ARGS = ["--nodes", "5", "--copies", "3", "--intervals", "20", "--range", "0.8:1.2"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--nodes", type=int, default=11, help="NS-PIM nodes (default 11)")
    parser.add_argument("--copies", type=int, default=5, help="copies of the dynamics (default 5)")
    parser.add_argument("--range", default="0.9:1.1", help="E as factors of nominal, LO:HI (default 0.9:1.1)")
    parser.add_argument("--intervals", type=int, default=50, help="control intervals (default 50)")
    parser.add_argument("--out", type=Path, default=Path("out"), help="folder for the figure and JSON")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    model = HubBeamModel.build("nspim", args.nodes)
    nominal = (Slew(model, 4.49, 10.0).control("linear", args.intervals, tau_max=10.0)
               .method(Collocation(4 if args.intervals < 50 else 5, 2)))
    robust = nominal.make_robust(f"E={args.range}:{args.copies}")
    sols = {"robust": robust.solve(max_time=600.0), "nominal": nominal.solve(max_time=600.0)}
    check = robust_check(robust, {k: s.torque for k, s in sols.items()})
    for label in sols:
        print(f"{label:8s} torque: worst residual amplitude {check.worst(label):.3e} m over E x {args.range} "
              f"({len(check.factors)} stiffnesses)")
    print(f"robust / nominal worst: {check.worst('robust') / check.worst('nominal'):.3f}")
    check.plot(args.out / "robust_slew.png")
    (args.out / "robust_slew.json").write_text(json.dumps(
        dict(check.to_dict(), controls={k: s.torque.values.tolist() for k, s in sols.items()})))
    print(f"wrote {args.out / 'robust_slew.png'} and {args.out / 'robust_slew.json'}")
    return 0


if __name__ == "__main__":
    status = main()
    if status:                  # no SystemExit on success: the docs' gallery runs this file in-process
        raise SystemExit(status)
