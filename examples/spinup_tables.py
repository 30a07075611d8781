"""Reproduce the paper's spin-up results: Tables 4-5 and Figs 7-11.
================================================================

The full runs::

    python examples/spinup_tables.py --case spinup-slow          # Table 4, Figs 7-8
    python examples/spinup_tables.py --case spinup-fast          # Table 5, Figs 9-10
    python examples/spinup_tables.py --case large-deformation    # Fig 11

The paper's model is the first-order coupling model, the default here (``--model exact``
runs the geometrically exact one; ``examples/model_hierarchy.py`` compares them all).
Every method is derived and simulated in this one process; the table gives the
derivation time apart from the simulation time, the simulation time relative to
3-mode AMM, the residual vibration amplitude ((max - min)/2 of tip u_y over
15-20 s) and its error relative to 10-element FEM.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from symbeam import cases
from symbeam.model.energies import COUPLINGS, PAPER_COUPLING
from symbeam.analysis.compare import PAPER_METHODS, amplitude_table, format_table, run_methods
from symbeam.simulation.plotting import tip_figure

#: Arguments of the documentation's gallery page: Table 4 with AMM 3, FEM 10 and NS-PIM 21
#: over the full 20 s (the README's first command).
DOCS_ARGS = ["--case", "spinup-slow", "--methods", "three"]

FIGURES = {
    "spinup-slow": {"fig7": ["tip_ux", "tip_uy", ("tip_uy", (15, 20))], "fig8": ["tip_vy", ("tip_vy", (15, 20))]},
    "spinup-fast": {"fig9": ["tip_ux", "tip_uy", ("tip_uy", (15, 20))], "fig10": ["tip_vy", ("tip_vy", (15, 20))]},
    "large-deformation": {"fig11": ["tip_uy", ("tip_uy", (15, 20))]},
}


def main(argv=None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--case", default="spinup-slow", choices=sorted(FIGURES))
    p.add_argument("--out", default="out", help="folder for the table (JSON, text) and the figures")
    p.add_argument("--t-end", type=float, help="shorter span for a quick look (default: the case's 20 s)")
    p.add_argument("--methods", default="paper", choices=["paper", "three"],
                   help="paper: AMM 3-7, FEM 10, NS-PIM 21; three: AMM 3, FEM 10, NS-PIM 21")
    p.add_argument("--model", default=PAPER_COUPLING, choices=COUPLINGS,
                   help=f"model of the hierarchy (default {PAPER_COUPLING}, the paper's)")
    args = p.parse_args(argv)
    case = cases.get(args.case)
    methods = PAPER_METHODS if args.methods == "paper" else (("amm", 3), ("fem", 10), ("nspim", 21))
    t_end = args.t_end or case.t_end
    window = (min(case.window[0], t_end * 0.75), t_end)
    paper = " (the paper's model)" if args.model == PAPER_COUPLING else ""
    print(f"{case.name}: {case.description}; simulating 0-{t_end:g} s with the {args.model} model{paper}")
    runs = run_methods(case, methods, args.model, t_end=t_end)
    rows = amplitude_table(runs, window)
    text = format_table(rows, f"{case.name}, {args.model} model: residual vibration of tip u_y over "
                              f"{window[0]:g}-{window[1]:g} s (relative error against FEM 10 elements)")
    print(text)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{case.name}_table.txt").write_text(text + "\n")
    (out / f"{case.name}_table.json").write_text(json.dumps(rows, indent=1))
    for name, panels in FIGURES[case.name].items():
        panels = [p if isinstance(p, str) else (p[0], window) for p in panels]
        path = out / f"{name}_{case.name}.png"
        tip_figure([r.result for r in runs], [r.label for r in runs], path, panels,
                   title=f"{case.description}, {args.model} model")
        print(f"wrote {path}")
    return rows


if __name__ == "__main__":
    main()
