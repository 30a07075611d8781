"""The package's import graph and the stages of its pipeline, read from the source alone (no
import of symbeam): the table and the graph that ``tests/test_layout.py`` enforces and
``docs/architecture.py`` draws."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "symbeam"
#: Lines a module may have (a package of focused modules, each one idea).
MAX_LINES = 400
#: The stages of the pipeline, lowest first: a module may import from its own stage and the stages
#: before it, never from one after it. ``vocabulary``: the top-level modules every stage uses
#: (the beam's parameters, end conditions, drives, errors, limits); the package's ``__init__``
#: is the public face over all of them.
STAGES = {
    "vocabulary": ("symbeam.beam", "symbeam.bc", "symbeam.drive", "symbeam.errors", "symbeam.limits",
                   "symbeam.version"),
    "bases": ("symbeam.bases",),
    "model": ("symbeam.model",),
    "assembly": ("symbeam.assembly",),
    "codegen": ("symbeam.codegen",),
    "simulation": ("symbeam.simulation",),
    "analysis": ("symbeam.analysis",),
    "control": ("symbeam.control",),
    "cli": ("symbeam.cli",),
    "api": ("symbeam",),
}


def package_modules() -> dict[str, Path]:
    """Dotted name of every module of the package (a package by its ``__init__``) -> its file."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def module_imports(tree: ast.AST, type_checking: bool = False):
    """Every import statement of a module, at module level and inside functions and classes,
    except those under ``if TYPE_CHECKING:`` (never executed) unless ``type_checking``."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and _is_type_checking(node.test) and not type_checking:
            yield from (n for stmt in node.orelse for n in module_imports(ast.Module([stmt], [])))
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        yield from module_imports(node, type_checking)


def import_graph(type_checking: bool = False) -> dict[str, set[str]]:
    """``module -> modules of the package it imports``.

    Relative imports are resolved against the importing module's package. ``from P import x``
    is an edge to ``P.x`` when that is a module, else to ``P`` (its ``__init__``). The import
    of a module's parent packages that Python performs first is not an edge (every submodule
    would form a cycle with its package's ``__init__`` otherwise); an explicit import of a
    package, ``from . import name`` included, is, and so is a module named (as a string
    relative to the package) in a module that has a ``__getattr__`` importing on first use.
    ``type_checking``: the imports under ``if TYPE_CHECKING:`` too.
    """
    modules = package_modules()
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        edges = set()
        tree = ast.parse(path.read_text(), str(path))
        if any(isinstance(n, ast.FunctionDef) and n.name == "__getattr__" for n in tree.body):
            # a module's __getattr__ that imports on first use (PEP 562): the strings naming the
            # package's modules in it are its imports
            edges.update(f"{package}.{c.value}" for c in ast.walk(tree) if isinstance(c, ast.Constant)
                         and isinstance(c.value, str) and f"{package}.{c.value}" in modules)
        for node in module_imports(tree, type_checking):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                if node.level:
                    base = package.split(".")
                    base = base[:len(base) - node.level + 1]
                    origin = ".".join(base + ([node.module] if node.module else []))
                else:
                    origin = node.module or ""
                targets = [f"{origin}.{a.name}" if f"{origin}.{a.name}" in modules else origin
                           for a in node.names]
            edges.update(t for t in targets if t in modules and t != name)
        graph[name] = edges
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or ``None`` when it is acyclic."""
    state: dict[str, int] = {}        # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def stage_of(module: str) -> str:
    """The stage a module belongs to: the longest prefix of :data:`STAGES` it falls under."""
    best = max(((prefix, stage) for stage, prefixes in STAGES.items() for prefix in prefixes
                if module == prefix or module.startswith(prefix + ".")), key=lambda ps: len(ps[0]))
    return best[1]


def climbing(graph: dict[str, set[str]]) -> list[str]:
    """The imports of ``graph`` from a stage to a later one, as ``"a (stage) -> b (stage)"``."""
    order = list(STAGES)
    return sorted(f"{a} ({stage_of(a)}) -> {b} ({stage_of(b)})" for a, targets in graph.items() for b in targets
                  if order.index(stage_of(b)) > order.index(stage_of(a)))
