"""Reproduce the paper's torque-driven manoeuvres: Fig 12 (tau0 = 10 N m) and Fig 13 (50 N m).
===========================================================================================

The full runs::

    python examples/torque_manoeuvre.py --case torque-10
    python examples/torque_manoeuvre.py --case torque-50

On the paper's first-order coupling model by default (``--model exact`` for the
geometrically exact one). The hub angle is free; J_h = 1 kg m^2 (the paper does not state it; a rigid-body estimate of its final angle gives it).
Prints, for each method, the final hub angle, the residual tip vibration after the
torque ends (10-20 s) and whether the integration went through.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from symbeam import cases
from symbeam.model.energies import COUPLINGS, PAPER_COUPLING
from symbeam.analysis.compare import amplitude_table, format_table, run_methods
from symbeam.simulation.plotting import tip_figure

#: Arguments of the documentation's gallery page: Fig 12 on 0-14 s instead of 0-20 s.
DOCS_ARGS = ["--case", "torque-10", "--t-end", "14"]

FIGURES = {"torque-10": "fig12", "torque-50": "fig13"}
METHODS = (("amm", 3), ("fem", 10), ("nspim", 21))


def main(argv=None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--case", default="torque-10", choices=sorted(FIGURES))
    p.add_argument("--out", default="out")
    p.add_argument("--t-end", type=float, help="shorter span for a quick look (default 20 s)")
    p.add_argument("--model", default=PAPER_COUPLING, choices=COUPLINGS,
                   help=f"model of the hierarchy (default {PAPER_COUPLING}, the paper's)")
    args = p.parse_args(argv)
    case = cases.get(args.case)
    t_end = args.t_end or case.t_end
    window = (min(case.window[0], 0.75 * t_end), t_end)
    paper = " (the paper's model)" if args.model == PAPER_COUPLING else ""
    print(f"{case.name}: {case.description}; simulating 0-{t_end:g} s with the {args.model} model{paper}")
    runs = run_methods(case, METHODS, args.model, t_end=t_end)
    rows = amplitude_table(runs, window)
    for row, run in zip(rows, runs):
        row["final_theta"] = float(run.result["theta"][-1]) if run.result is not None and run.error is None else None
    print(format_table(rows, f"{case.name}, {args.model} model: tip u_y vibration over {window[0]:g}-{window[1]:g} s"))
    for row in rows:
        theta = "-" if row["final_theta"] is None else f"{row['final_theta']:.4f} rad"
        print(f"  {row['method']:<18} final hub angle {theta}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{case.name}_table.json").write_text(json.dumps(rows, indent=1))
    path = out / f"{FIGURES[case.name]}_{case.name}.png"
    tip_figure([r.result for r in runs], [r.label for r in runs], path,
               ["theta", ("tip_uy", (0, min(15, t_end))), ("tip_uy", window)],
               title=f"{case.description}, {args.model} model")
    print(f"wrote {path}")
    return rows


if __name__ == "__main__":
    main()
