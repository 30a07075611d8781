"""The layout of the package: imports flow one way, every module imports on its own, no module
grows past what a reader takes in at once."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "symbeam"
#: Lines a module may have (a package of focused modules, each one idea).
MAX_LINES = 400


def _modules() -> dict[str, Path]:
    """Dotted name of every module of the package (a package by its ``__init__``) -> its file."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST):
    """Every import statement of a module, at module level and inside functions and classes,
    except those under ``if TYPE_CHECKING:`` (never executed)."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            yield from (n for stmt in node.orelse for n in _imports(ast.Module([stmt], [])))
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        yield from _imports(node)


def import_graph() -> dict[str, set[str]]:
    """``module -> modules of the package it imports``.

    Relative imports are resolved against the importing module's package. ``from P import x``
    is an edge to ``P.x`` when that is a module, else to ``P`` (its ``__init__``). The import
    of a module's parent packages that Python performs first is not an edge (every submodule
    would form a cycle with its package's ``__init__`` otherwise); an explicit import of a
    package, ``from . import name`` included, is.
    """
    modules = _modules()
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        edges = set()
        for node in _imports(ast.parse(path.read_text(), str(path))):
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


def test_the_graph_walker_sees_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_the_graph_sees_the_edges_that_matter():
    graph = import_graph()
    assert {"symbeam.dae", "symbeam.codegen"} <= graph["symbeam.simulate"]
    assert "symbeam.dae" in graph["symbeam.codegen"]
    assert "symbeam.modal.steady" in graph["symbeam.modal.eigen"]                  # relative, same package
    assert "symbeam.simulate" in graph["symbeam.optimize.verify"]                  # two levels up
    assert "symbeam.plotting" in graph["symbeam.modal.plots"]                      # inside a function
    assert "symbeam.modal.studies" not in graph["symbeam.modal.plots"]            # TYPE_CHECKING only
    assert "symbeam.cases" in graph["symbeam"]                                     # from . import cases


def test_the_package_has_no_import_cycle():
    """Modules, packages and function-level imports included: data flows one way."""
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_every_module_imports_alone():
    """Each module imported first, in a fresh interpreter (the package's modules dropped from
    ``sys.modules`` before each; third-party libraries stay loaded, for speed)."""
    script = (
        "import importlib, json, sys, traceback\n"
        "failed = {}\n"
        f"for name in {sorted(_modules())!r}:\n"
        "    for m in [m for m in sys.modules if m == 'symbeam' or m.startswith('symbeam.')]:\n"
        "        del sys.modules[m]\n"
        "    try:\n"
        "        importlib.import_module(name)\n"
        "    except Exception:\n"
        "        failed[name] = traceback.format_exc(limit=3)\n"
        "print(json.dumps(failed))\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         cwd=PACKAGE.parent, check=True, timeout=300)
    failed = json.loads(out.stdout.strip().splitlines()[-1])
    assert not failed, "\n".join(f"{k}:\n{v}" for k, v in failed.items())


@pytest.mark.parametrize("name", sorted(_modules()))
def test_no_module_is_oversized(name):
    lines = len(_modules()[name].read_text().splitlines())
    assert lines <= MAX_LINES, f"{name}: {lines} lines; split it into focused modules (at most {MAX_LINES})"


def test_no_private_name_crosses_a_module():
    """What another module needs is public: no ``from .x import _y`` (``__future__`` aside)."""
    offenders = []
    for name, path in _modules().items():
        for node in _imports(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module != "__future__":
                offenders += [f"{name}: from {'.' * node.level}{node.module or ''} import {a.name}"
                              for a in node.names if a.name.startswith("_") and not a.name.startswith("__")]
    assert not offenders, "\n".join(offenders)
