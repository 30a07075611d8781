"""Draw the stages of symbeam and the imports between them, from the package's own source.

The stages and the import graph are those that ``tests/test_layout.py`` enforces (the
``STAGES`` table and ``import_graph`` of ``tests/layout.py``), so the figure cannot drift from the code: the
documentation's build draws it anew (``docs/conf.py``), and ``python docs/architecture.py
[out.png]`` draws it by hand.

Each box is a stage, lowest (the vocabulary every stage uses) at the bottom, with its modules;
each arrow an import from a stage to one below it, its width and label the number of module
pairs joined by an import. No arrow points up: that is what the test checks.
"""

from __future__ import annotations

import collections
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

from layout import STAGES, import_graph, stage_of  # noqa: E402

#: What each stage holds, in a few words (the guide's architecture page says more).
ROLES = {
    "vocabulary": "beam parameters, end conditions, drives, errors, limits",
    "bases": "shape functions: NS-PIM, Hermite FEM, assumed modes, projected",
    "model": "energies, attachments, Lagrange's equations, hub-beam model, structures",
    "assembly": "flat or cell-assembled equations -> SystemDAE (implicit, explicit)",
    "codegen": "C sources, compiler, cached libraries, FMU",
    "simulation": "simulate: check, build, start, integrate (IDAS, CVODES, Radau), read out",
    "analysis": "statics, closed forms, linearisation, modes, sweeps, the paper's cases",
    "control": "optimal and robust slews, input shaping, feedback",
    "cli": "the symbeam command and its subcommands",
    "api": "import symbeam: the public names",
}


def stage_edges() -> tuple[dict[str, list[str]], collections.Counter]:
    """The modules of each stage and the number of importing module pairs between two stages."""
    graph = import_graph()
    modules: dict[str, list[str]] = {s: [] for s in STAGES}
    for name in sorted(graph):
        modules[stage_of(name)].append(name)
    edges = collections.Counter((stage_of(a), stage_of(b)) for a, targets in graph.items() for b in targets
                                if stage_of(a) != stage_of(b))
    return modules, edges


def _short(stage: str, names: list[str]) -> str:
    """The modules of a stage as a reader names them (``dae``, ``modal.eigen``), wrapped."""
    if stage == "api":
        return "symbeam/__init__.py"
    package = STAGES[stage][0] if len(STAGES[stage]) == 1 else None      # the vocabulary: modules
    parts = sorted(n[len(package) + 1:] if package and n.startswith(package + ".") else n.rpartition(".")[2]
                   for n in names if n != package)
    lines, line = [], ""
    for p in parts:
        if len(line) + len(p) > 78:
            lines, line = lines + [line.rstrip(", ")], ""
        line += p + ", "
    return "\n".join(lines + [line.rstrip(", ")]) if parts else ""


def draw(path: str | Path) -> Path:
    """Write the figure to ``path`` and return it."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    modules, edges = stage_edges()
    order = list(STAGES)
    fig = Figure(figsize=(9.0, 11.0))
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_xlim(0, 10)
    ax.set_ylim(-0.6, len(order) - 0.2)
    ax.axis("off")
    x0, width, height = 3.4, 6.4, 0.78
    for level, stage in enumerate(order):
        ax.add_patch(FancyBboxPatch((x0, level - height / 2), width, height, boxstyle="round,pad=0.02",
                                    fc=f"C{level % 10}", alpha=0.13, ec="0.3"))
        ax.text(x0 + 0.12, level + 0.22, f"{stage}", fontsize=10, weight="bold", va="center")
        ax.text(x0 + 1.5, level + 0.22, ROLES.get(stage, ""), fontsize=7.5, style="italic", va="center")
        ax.text(x0 + 0.12, level - 0.12, _short(stage, modules[stage]), fontsize=6.2, va="center",
                family="monospace")
    # arrows on the left, from the importing stage down to the imported one, nested by span
    spans = sorted(edges, key=lambda e: (order.index(e[0]) - order.index(e[1]), order.index(e[0])))
    for k, (a, b) in enumerate(spans):
        ia, ib = order.index(a), order.index(b)
        if ia < ib:
            raise RuntimeError(f"an import climbs from {a} to {b}")
        n = edges[(a, b)]
        ax.add_patch(FancyArrowPatch((x0, ia - 0.05), (x0, ib + 0.05),
                                     connectionstyle=f"arc,angleA=180,angleB=180,armA={30 + 7 * (k % 34)},"
                                                     f"armB={30 + 7 * (k % 34)},rad=6",
                                     arrowstyle="-|>", mutation_scale=8, lw=0.4 + 0.25 * min(n, 12) ** 0.5,
                                     color=f"C{ia % 10}", alpha=0.7))
    ax.text(0.1, len(order) - 0.45, "imports point down the stages\n(width: module pairs)", fontsize=8,
            va="top", color="0.3")
    total = sum(edges.values())
    ax.text(0.1, -0.45, f"{sum(len(v) for v in modules.values())} modules, {total} imports between stages, "
                        "0 climbing", fontsize=8, color="0.3")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


if __name__ == "__main__":
    print(draw(sys.argv[1] if len(sys.argv) > 1 else HERE / "_static" / "architecture.png"))
