"""Large deflection of a cantilever: the exact model against the circular arc and the elastica.
============================================================================================

The full run::

    python examples/large_deflection.py

The geometrically exact model (``solve_static(..., model="exact")``, ``symbeam static
--model exact``) under a tip moment ``M`` bends the cantilever into a circular arc of radius
``EI/M`` (``M L / EI = pi/2`` and ``pi``: a quarter and a half circle) and under a transverse
tip force ``P`` into Euler's elastica (``P L^2 / EI = 1, 2, 5``; elliptic integrals, checked
against Mattiasson's 1981 table). The table gives the largest distance between the computed
and the closed-form centre line at the nodes, for NS-PIM and FEM on three meshes each, and
the observed order of convergence; the figure shows the deformed beams on the finest mesh.
The unit beam, ``L = EI = 1``, with ``EA = 1e6`` (stretching negligible).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from symbeam import HermiteFEM, NSPIM
from symbeam.analysis.closed_form import circular_arc, elastica
from symbeam.simulation.plotting import save_figure
from symbeam.analysis.static import Load, solve_static

#: Arguments of the documentation's gallery page: the full run (a few seconds).
DOCS_ARGS: list[str] = []

LOADS = [("tip moment", "M L/EI = pi/2", Load(end_moment=math.pi / 2), lambda x: circular_arc(x, math.pi / 2)),
         ("tip moment", "M L/EI = pi", Load(end_moment=math.pi), lambda x: circular_arc(x, math.pi)),
         ("tip force", "P L^2/EI = 1", Load(end_force=1.0), lambda x: elastica(x, 1.0)),
         ("tip force", "P L^2/EI = 2", Load(end_force=2.0), lambda x: elastica(x, 2.0)),
         ("tip force", "P L^2/EI = 5", Load(end_force=5.0), lambda x: elastica(x, 5.0))]


def main(argv=None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--nspim", default="21,41,81", help="NS-PIM node counts (default 21,41,81)")
    p.add_argument("--fem", default="5,10,20", help="FEM element counts (default 5,10,20)")
    p.add_argument("--out", default="out", help="folder for the table (JSON, text) and the figure")
    args = p.parse_args(argv)
    meshes = {"nspim": [int(n) for n in args.nspim.split(",")], "fem": [int(n) for n in args.fem.split(",")]}
    make = {"nspim": lambda n: NSPIM(n, 1.0), "fem": lambda n: HermiteFEM(n, 1.0)}
    rows, shapes = [], {}
    for kind, label, load, reference in LOADS:
        for basis, sizes in meshes.items():
            errors = []
            for n in sizes:
                sol = solve_static(make[basis](n), 1.0, load, model="exact", EA=1e6, steps=20)
                u, v = reference(sol.x)
                errors.append(float(np.hypot(sol.u - u, sol.v - v).max()))
                shapes[label, basis] = sol
            h = np.array([1.0 / (n - 1 if basis == "nspim" else n) for n in sizes])
            order = float(np.polyfit(np.log(h), np.log(errors), 1)[0]) if len(sizes) > 1 else None
            rows.append({"load": kind, "case": label, "basis": basis, "sizes": sizes, "errors": errors,
                         "order": order})
    lines = [f"{'load':<11} {'case':<14} {'basis':<6} " + " ".join(f"{'error, size ' + str(i + 1):>15}"
                                                               for i in range(3)) + f" {'order':>6}"]
    for r in rows:
        errs = " ".join(f"{f'{e:.2e} ({n})':>15}" for e, n in zip(r["errors"], r["sizes"]))
        lines.append(f"{r['load']:<11} {r['case']:<14} {r['basis']:<6} {errs} {r['order']:6.2f}")
    text = "\n".join(["max distance to the closed-form centre line (L = 1; in brackets: nodes or elements)"]
                     + lines)
    print(text)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "large_deflection.txt").write_text(text + "\n")
    (out / "large_deflection.json").write_text(json.dumps(rows, indent=1))
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for i, (_, label, _, reference) in enumerate(LOADS):
        s = np.linspace(0, 1, 201)
        u, v = reference(s)
        ax.plot(s + u, v, color=f"C{i}", lw=3, alpha=0.35)
        sol = shapes[label, "nspim"]
        ax.plot(sol.x + sol.u, sol.v, "o", color=f"C{i}", ms=2.5, label=f"{label} (NS-PIM {len(sol.x)})")
        fem = shapes[label, "fem"]
        ax.plot(fem.x + fem.u, fem.v, "x", color=f"C{i}", ms=4)
    ax.set(xlabel="x + u", ylabel="v", aspect="equal",
           title="exact model (dots NS-PIM, crosses FEM nodes) on the arc and the elastica")
    ax.title.set_fontsize(9)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    save_figure(fig, out / "large_deflection.png")
    print(f"wrote {out / 'large_deflection.txt'}, {out / 'large_deflection.png'}")
    return rows


if __name__ == "__main__":
    main()
