"""The layout of the package: a subpackage a stage of the pipeline, imports flowing one way (down
the stages), every module importing on its own, no module past what a reader takes in at once."""

from __future__ import annotations

import ast
import json
import subprocess
import sys

import pytest
from layout import (MAX_LINES, PACKAGE, STAGES, climbing, find_cycle, import_graph, module_imports, package_modules,
                    stage_of)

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


def test_the_stage_table_sees_every_module_and_a_climb():
    assert stage_of("symbeam.assembly.dae") == "assembly" and stage_of("symbeam") == "api"
    assert stage_of("symbeam.bases.nspim") == "bases" and stage_of("symbeam.limits") == "vocabulary"
    assert climbing({"symbeam.model.energies": {"symbeam.simulation.result", "symbeam.bases"}}) == [
        "symbeam.model.energies (model) -> symbeam.simulation.result (simulation)"]
    stages = {stage_of(m) for m in package_modules()}          # every module falls under a stage
    assert stages == set(STAGES), stages ^ set(STAGES)


def test_no_import_climbs_to_a_later_stage():
    """Each stage imports only from the stages before it (and its own): data flows one way,
    beam and basis -> model -> assembly -> codegen -> simulation -> analysis -> control -> cli."""
    assert not (up := climbing(import_graph())), "imports that climb the stages:\n" + "\n".join(up)


def test_every_stage_is_a_package_with_its_summary():
    for stage, prefixes in STAGES.items():
        for prefix in prefixes:
            path = package_modules()[prefix]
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
        f"for name in {sorted(m for m in package_modules() if not m.endswith('.__main__'))!r}:\n"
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


@pytest.mark.parametrize("name", sorted(package_modules()))
def test_no_module_is_oversized(name):
    lines = len(package_modules()[name].read_text().splitlines())
    assert lines <= MAX_LINES, f"{name}: {lines} lines; split it into focused modules (at most {MAX_LINES})"


def test_no_private_name_crosses_a_module():
    """What another module needs is public: no ``from .x import _y`` (``__future__`` aside)."""
    offenders = []
    for name, path in package_modules().items():
        for node in module_imports(ast.parse(path.read_text())):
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
