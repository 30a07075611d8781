"""The examples in the docstrings run (the API reference shows them), and every public name has one."""

from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil

import matplotlib
import pytest

import symbeam
import symbeam.bases

matplotlib.use("Agg")

MODULES = ["symbeam"] + sorted(m.name for m in pkgutil.walk_packages(symbeam.__path__, "symbeam.")
                           if not m.name.endswith(".__main__"))   # (which runs the command line)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                     # an example that writes a file writes it here
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = finder.find(module, name, globs=dict(vars(module)))
    # the ``#:`` comments of module constants are their docstrings in the reference
    for constant, text in _comment_docs(module).items():
        tests.append(doctest.DocTestParser().get_doctest(text, dict(vars(module)), f"{name}.{constant}",
                                                        module.__file__, 0))
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} doctest examples of {name} failed (output above)"


def _comment_docs(module) -> dict[str, str]:
    """``{name: text}`` of the ``#:`` comment blocks above module-level assignments."""
    try:
        lines = inspect.getsource(module).splitlines()
    except (OSError, TypeError):
        return {}
    out, block = {}, []
    for line in lines:
        if line.startswith("#:"):
            block.append(line[3:] if line.startswith("#: ") else line[2:])
            continue
        if block and line and not line[0].isspace():
            target = line.split("=", 1)[0].split(":", 1)[0].strip()
            if target.isidentifier():
                out[target] = "\n".join(block)
        block = []
    return out


PUBLIC = sorted({(mod.__name__, n) for mod in (symbeam, symbeam.bases) for n in mod.__all__})


@pytest.mark.parametrize("module, name", PUBLIC)
def test_public_name_has_an_example(module, name):
    obj = getattr(importlib.import_module(module), name)
    if inspect.ismodule(obj) or callable(obj):
        doc = inspect.getdoc(obj) or ""
    else:                                       # a constant: its ``#:`` comment
        doc = _comment_docs(importlib.import_module(module)).get(name, "")
    assert ">>>" in doc, f"{module}.{name} has no example in its docstring (an Examples section)"

