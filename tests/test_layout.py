"""The layout of the package: a subpackage a stage of the pipeline, imports flowing one way (down
the stages), every module importing on its own, no module past what a reader takes in at once."""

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


def _imports(tree: ast.AST, type_checking: bool = False):
    """Every import statement of a module, at module level and inside functions and classes,
    except those under ``if TYPE_CHECKING:`` (never executed) unless ``type_checking``."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and _is_type_checking(node.test) and not type_checking:
            yield from (n for stmt in node.orelse for n in _imports(ast.Module([stmt], [])))
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        yield from _imports(node, type_checking)


def import_graph(type_checking: bool = False) -> dict[str, set[str]]:
    """``module -> modules of the package it imports``.

    Relative imports are resolved against the importing module's package. ``from P import x``
    is an edge to ``P.x`` when that is a module, else to ``P`` (its ``__init__``). The import
    of a module's parent packages that Python performs first is not an edge (every submodule
    would form a cycle with its package's ``__init__`` otherwise); an explicit import of a
    package, ``from . import name`` included, is. ``type_checking``: the imports under ``if
    TYPE_CHECKING:`` too.
    """
    modules = _modules()
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        edges = set()
        for node in _imports(ast.parse(path.read_text(), str(path)), type_checking):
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
    assert {"symbeam.assembly.dae", "symbeam.codegen.generate"} <= graph["symbeam.simulation.simulate"]
    assert "symbeam.assembly.dae" in graph["symbeam.codegen.generate"]
    assert "symbeam.analysis.modal.steady" in graph["symbeam.analysis.modal.eigen"]      # relative, same package
    assert "symbeam.simulation.simulate" in graph["symbeam.control.optimize.verify"]    # three levels up
    assert "symbeam.simulation.plotting" in graph["symbeam.analysis.modal.plots"]       # inside a function
    assert "symbeam.analysis.cases" in graph["symbeam"]                                  # from .analysis import cases
    assert "symbeam.bases" in graph["symbeam.model.hub_beam"]                            # a package's __init__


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


def test_the_stage_table_sees_every_module_and_a_climb():
    assert stage_of("symbeam.assembly.dae") == "assembly" and stage_of("symbeam") == "api"
    assert stage_of("symbeam.bases.nspim") == "bases" and stage_of("symbeam.limits") == "vocabulary"
    assert climbing({"symbeam.model.energies": {"symbeam.simulation.result", "symbeam.bases"}}) == [
        "symbeam.model.energies (model) -> symbeam.simulation.result (simulation)"]
    stages = {stage_of(m) for m in _modules()}          # every module falls under a stage
    assert stages == set(STAGES), stages ^ set(STAGES)


def test_no_import_climbs_to_a_later_stage():
    """Each stage imports only from the stages before it (and its own): data flows one way,
    beam and basis -> model -> assembly -> codegen -> simulation -> analysis -> control -> cli."""
    assert not (up := climbing(import_graph())), "imports that climb the stages:\n" + "\n".join(up)


def test_every_stage_is_a_package_with_its_summary():
    for stage, prefixes in STAGES.items():
        for prefix in prefixes:
            path = _modules()[prefix]
            assert ast.get_docstring(ast.parse(path.read_text())), f"{path}: say what the stage holds"


def test_the_package_has_no_import_cycle():
    """Modules, packages and function-level imports included: data flows one way."""
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_every_module_imports_alone():
    """Each module imported first, in a fresh interpreter (the package's modules dropped from
    ``sys.modules`` before each; third-party libraries stay loaded, for speed); a ``__main__``,
    which runs the command line, aside."""
    script = (
        "import importlib, json, sys, traceback\n"
        "failed = {}\n"
        f"for name in {sorted(m for m in _modules() if not m.endswith('.__main__'))!r}:\n"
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


def test_no_circle_even_among_the_imports_a_type_checker_sees():
    """An import under ``if TYPE_CHECKING:`` still ties two modules together (the modal figures
    read a protocol of the diagram, not the study's class that imports them)."""
    graph = import_graph(type_checking=True)
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)
    assert not (up := climbing(graph)), "imports that climb the stages:\n" + "\n".join(up)
