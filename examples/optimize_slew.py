"""The paper's torque manoeuvre (Fig 12), then an optimised torque for the same slew.
==================================================================================

Wu & Haug beam on a hub with ``J_h = 1 kg m^2``. First the paper's torque
``tau = 10 sin(2 pi t / 10)`` N m for 10 s is simulated (NS-PIM, IDAS): the hub ends at
about 4.49 rad and the beam keeps vibrating. Then the same slew (the angle the sine
reaches, in 10 s, at rest at the end) is optimised with ``|tau| <= 10 N m`` (no more than
the sine's peak), and both torques are re-simulated with IDAS for 10 s beyond the
manoeuvre: the residual tip vibration amplitudes are compared. The optimiser works on
three free-hub bending modes of the NS-PIM model (Gauss-Legendre collocation); the
verification simulates the full NS-PIM model.

Run ``python examples/optimize_slew.py --out out/`` (``--nodes 5`` for a quick look; with
20 intervals IPOPT finds the slew infeasible).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from symbeam import cases  # noqa: E402
from symbeam.control.optimize import Collocation, Slew, compare  # noqa: E402

#: Arguments of the documentation's gallery page: the quick look (NS-PIM 5 nodes).
DOCS_ARGS = ["--nodes", "5"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out"), help="folder for the figure and JSON")
    parser.add_argument("--nodes", type=int, default=11, help="NS-PIM nodes (default 11)")
    parser.add_argument("--intervals", type=int, default=50, help="control intervals (default 50)")
    parser.add_argument("--control", choices=("constant", "linear"), default="linear")
    parser.add_argument("--objective", choices=("effort", "vibration", "mixed"), default="mixed")
    parser.add_argument("--modes", type=int, default=3, help="bending modes of the optimiser's model")
    parser.add_argument("--degree", type=int, default=5)
    parser.add_argument("--substeps", type=int, default=2)
    parser.add_argument("--max-time", type=float, default=120.0, help="IPOPT wall-time limit (s)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    case = cases.get("torque-10")
    model = case.model("nspim", args.nodes)
    tt = case.drive.tt
    paper = case.run(model, t_end=tt, dt=0.01, progress=False)
    dtheta = float(paper["theta"][-1])
    print(f"paper manoeuvre: {case.drive.describe()}, {model!r}: theta({tt:g} s) = {dtheta:.6f} rad")

    start = time.perf_counter()
    problem = (Slew(model, dtheta, tt, profile=args.control, intervals=args.intervals,
                    tau_max=case.drive.tau0, objective=args.objective)
               .reduce(args.modes, 0).method(Collocation(args.degree, args.substeps)))
    solution = problem.solve(max_time=args.max_time, accept_unconverged=True)
    optimised_s = time.perf_counter() - start
    report = compare(solution, baseline_tau0=case.drive.tau0)
    elapsed = time.perf_counter() - start
    print(report.summary())
    print(f"optimisation (set-up + IPOPT): {optimised_s:.1f} s; with both verifications: {elapsed:.1f} s")
    report.plot(args.out / "optimize_slew.png")
    (args.out / "optimize_slew.json").write_text(json.dumps(report.to_dict()))
    print(f"wrote {args.out / 'optimize_slew.png'} and {args.out / 'optimize_slew.json'}")
    return 0


if __name__ == "__main__":
    status = main()
    if status:                  # no SystemExit on success: the docs' gallery runs this file in-process
        raise SystemExit(status)
