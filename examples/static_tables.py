"""Tables 1-3 and Figs 3 and 5 of Du et al. (2018): static deflection of the unit beam.
====================================================================================

Unit beam ``L = 1 m``, ``EI = 1 N m^2``; uniform load ``q = 1 N/m`` on a cantilever, a
simply-simply and a clamped-simply beam (Tables 1-3, Fig 3), and an end moment
``Me = 1 N m`` on a cantilever (Fig 5). NS-PIM and FEM use 22 DOFs (22 nodes; 10 Hermite
elements), AMM the first three modes of the matching end conditions.

The 22 NS-PIM nodes are evenly spaced (``h = 1/21``), so at most of the table points
``x = 0.1, ..., 1.0`` its value is the linear interpolation between two nodes (its own
shape functions); the FEM nodes fall on the table points. Under each table, the smallest
``v - v_exact`` over the NS-PIM nodes: the upper bound the paper claims holds at the nodes,
while an interpolated value between nodes of a concave deflection (simply-simply) may
fall slightly below the exact one.

Run ``python examples/static_tables.py --out out/``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from symbeam.bases import make_basis, size_from_dofs  # noqa: E402
from symbeam.analysis.closed_form import exact_deflection  # noqa: E402
from symbeam.analysis.static import Load, StaticSolution, solve_static  # noqa: E402

#: Arguments of the documentation's gallery page: the full run (it takes a second or two).
DOCS_ARGS = []

#: (label, basis, DOFs as the paper counts them)
METHODS = (("NS-PIM", "nspim", 22), ("FEM", "fem", 22), ("AMM", "amm", 3))
#: (title, end conditions, load case)
CASES = (("Table 1: cantilever, uniform q = 1", "cantilever", "uniform"),
         ("Table 2: simply-simply, uniform q = 1", "simply-simply", "uniform"),
         ("Table 3: clamped-simply, uniform q = 1", "clamped-simply", "uniform"))
MOMENT_CASE = ("Fig 5: cantilever, end moment Me = 1", "cantilever", "tip-moment")
X_TABLE = np.arange(1, 11) / 10.0


def solutions(bc: str, load: str) -> dict[str, StaticSolution]:
    """The three methods' solutions on the unit beam."""
    return {label: solve_static(make_basis(name, size_from_dofs(name, dofs), 1.0, bc), 1.0,
                                Load.named(load))
            for label, name, dofs in METHODS}


def table(bc: str, load: str, x: np.ndarray = X_TABLE) -> dict[str, np.ndarray]:
    """Deflection of each method and the exact one at ``x``."""
    columns = {label: sol(x) for label, sol in solutions(bc, load).items()}
    columns["Exact"] = exact_deflection(bc, load, x)
    return columns


def nodal_difference(bc: str, load: str) -> tuple[float, float]:
    """Range of NS-PIM's ``v - v_exact`` over its nodes with a free deflection (``min >= 0``: upper bound)."""
    sol = solutions(bc, load)["NS-PIM"]
    exact = exact_deflection(bc, load, sol.x)
    diff = (sol.v - exact)[exact != 0.0]
    return float(diff.min()), float(diff.max())


def format_table(title: str, columns: dict[str, np.ndarray], x: np.ndarray = X_TABLE) -> str:
    lines = [title, f"{'x':>5}" + "".join(f"{name:>13}" for name in columns)]
    for i, xi in enumerate(x):
        lines.append(f"{xi:5.1f}" + "".join(f"{col[i]:13.8f}" for col in columns.values()))
    return "\n".join(lines)


def plot_case(ax, bc: str, load: str, title: str) -> None:
    """Fig 3/5 panel: NS-PIM and FEM at their nodes, AMM and exact as curves."""
    x = np.linspace(0.0, 1.0, 201)
    sols = solutions(bc, load)
    ax.plot(x, exact_deflection(bc, load, x), "k-", lw=1.5, label="Exact")
    ax.plot(x, sols["AMM"](x), "g--", lw=1.2, label="AMM (3 modes)")
    ax.plot(sols["FEM"].x, sols["FEM"].v, "bs", mfc="none", ms=7, label="FEM (22 DOFs)")
    ax.plot(sols["NS-PIM"].x, sols["NS-PIM"].v, "r.", ms=6, label="NS-PIM (22 DOFs)")
    ax.set(title=title, xlabel="x (m)", ylabel="deflection v (m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out"), help="folder for the figures")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    for title, bc, load in CASES + (MOMENT_CASE,):
        print(format_table(title, table(bc, load)))
        low, high = nodal_difference(bc, load)
        print(f"NS-PIM at its free nodes: v - v_exact in [{low:.3e}, {high:.3e}]", end="\n\n")
    tip = table(*MOMENT_CASE[1:], x=np.array([1.0]))
    print("Fig 5 tip deflection v(L) (exact Me L^2 / (2 EI) = 0.5): "
          + ", ".join(f"{name} {col[0]:.10f}" for name, col in tip.items()))

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, (title, bc, load) in zip(axes, CASES):
        plot_case(ax, bc, load, title.split(": ", 1)[1])
    fig.tight_layout()
    fig.savefig(args.out / "fig3_static_uniform.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4.2))
    plot_case(ax, *MOMENT_CASE[1:], MOMENT_CASE[0].split(": ", 1)[1])
    fig.tight_layout()
    fig.savefig(args.out / "fig5_end_moment.png", dpi=120)
    plt.close(fig)
    print(f"wrote {args.out / 'fig3_static_uniform.png'} and {args.out / 'fig5_end_moment.png'}")
    return 0


if __name__ == "__main__":
    status = main()
    if status:                  # no SystemExit on success: the docs' gallery runs this file in-process
        raise SystemExit(status)
