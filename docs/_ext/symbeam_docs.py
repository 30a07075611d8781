"""Build helpers of symbeam's documentation (imported by ``conf.py``).

* :func:`write_api_pages`: one reference page a module, generated from the code at every
  build (``symbeam.__all__`` first, then each subpackage's ``__all__``, then what every
  other module defines), so that the reference follows the package;
* :func:`write_inventories`: intersphinx inventories written from the table below, so that
  the build needs no network (the links point to the projects' own pages);
* :func:`reset_argv` and :func:`saved_figures`: how sphinx-gallery runs an example (the
  arguments in its ``DOCS_ARGS``, output into a scratch folder) and collects the PNG files
  it writes.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import shutil
import tempfile
import zlib
from pathlib import Path

# --- API reference ----------------------------------------------------------------------------
#: Modules left out of the reference: the CLI's subcommands are documented from their parsers
#: (``cli.rst``).
SKIP_MODULES = ("symbeam.cli.commands",)


def _public_modules(package: str = "symbeam") -> list[str]:
    pkg = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(pkg.__path__, package + "."):
        parts = info.name.split(".")
        if any(p.startswith("_") for p in parts) or info.name.startswith(SKIP_MODULES):
            continue
        names.append(info.name)
    return sorted(names, key=lambda n: (n != package, n))


def _members(module, claimed: dict[int, str]) -> tuple[list[tuple[str, object]], list[str]]:
    """``(name, object)`` of what ``module`` makes public and no earlier page documents, and
    the full names of the exports an earlier page documents."""
    if hasattr(module, "__all__"):
        names = list(module.__all__)
    else:
        names = [n for n, obj in vars(module).items()
                 if not n.startswith("_") and (inspect.isclass(obj) or inspect.isfunction(obj))
                 and getattr(obj, "__module__", None) == module.__name__]
    out, elsewhere = [], []
    for name in names:
        obj = getattr(module, name)
        if id(obj) in claimed:
            if hasattr(module, "__all__") and not inspect.ismodule(obj):
                elsewhere.append(claimed[id(obj)])
            continue
        claimed[id(obj)] = f"{module.__name__}.{name}"
        out.append((name, obj))
    return out, elsewhere


def _directive(modname: str, name: str, obj) -> str:
    target = f"{modname}.{name}"
    if inspect.ismodule(obj):
        return ""                                       # has a page of its own
    if inspect.isclass(obj):
        kind = "autoexception" if issubclass(obj, BaseException) else "autoclass"
        return f".. {kind}:: {target}\n   :members:\n   :show-inheritance:\n"
    if callable(obj):
        return f".. autofunction:: {target}\n"
    return f".. autodata:: {target}\n   :no-value:\n"


def write_api_pages(out: Path, package: str = "symbeam") -> list[str]:
    """Write ``out/<module>.rst`` for every public module; returns the module names."""
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.rst"):
        old.unlink()
    claimed: dict[int, str] = {}
    modules = _public_modules(package)
    pages = []
    # packages with __all__ claim their names before the modules that define them
    order = sorted(modules, key=lambda n: (n != package, not hasattr(importlib.import_module(n), "__all__"), n))
    for modname in order:
        module = importlib.import_module(modname)
        members, elsewhere = _members(module, claimed)
        title = f"``{modname}``"
        lines = [title, "=" * len(title), ""]
        lines += [f".. automodule:: {modname}", "   :no-members:", ""]
        if elsewhere:
            lines += ["Also exported here (documented where they are first exported): "
                      + ", ".join(f":obj:`~{full}`" for full in elsewhere) + ".", ""]
        if members:
            lines += [".. autosummary::", ""] + [f"   {name}" for name, _ in members] + [""]
            lines += [_directive(modname, name, obj) for name, obj in members]
        (out / f"{modname}.rst").write_text("\n".join(lines) + "\n")
        pages.append(modname)
    return sorted(pages, key=lambda n: (n != package, n))


# --- intersphinx without network ---------------------------------------------------------------
#: ``project: (base URL, {name: (role, page#anchor)})``: the objects symbeam's pages refer to.
INVENTORIES = {
    "python": ("https://docs.python.org/3/", {
        "float": ("py:class", "library/functions.html#float"),
        "int": ("py:class", "library/functions.html#int"),
        "bool": ("py:class", "library/functions.html#bool"),
        "str": ("py:class", "library/stdtypes.html#str"),
        "dict": ("py:class", "library/stdtypes.html#dict"),
        "list": ("py:class", "library/stdtypes.html#list"),
        "tuple": ("py:class", "library/stdtypes.html#tuple"),
        "object": ("py:class", "library/functions.html#object"),
        "Exception": ("py:exception", "library/exceptions.html#Exception"),
        "ValueError": ("py:exception", "library/exceptions.html#ValueError"),
        "RuntimeError": ("py:exception", "library/exceptions.html#RuntimeError"),
        "KeyboardInterrupt": ("py:exception", "library/exceptions.html#KeyboardInterrupt"),
        "enum.Enum": ("py:class", "library/enum.html#enum.Enum"),
        "pathlib.Path": ("py:class", "library/pathlib.html#pathlib.Path"),
        "argparse.ArgumentParser": ("py:class", "library/argparse.html#argparse.ArgumentParser"),
        "concurrent.futures.Executor": ("py:class", "library/concurrent.futures.html#concurrent.futures.Executor"),
        "concurrent.futures.ProcessPoolExecutor": (
            "py:class", "library/concurrent.futures.html#concurrent.futures.ProcessPoolExecutor"),
        "doctest": ("py:module", "library/doctest.html#module-doctest"),
        # numpydoc's default aliases of bool and sequence
        "bltin-boolean-values": ("std:label", "library/stdtypes.html#boolean-type-bool"),
        "sequence": ("std:term", "glossary.html#term-sequence"),
    }),
    "numpy": ("https://numpy.org/doc/stable/", {
        "array_like": ("std:term", "glossary.html#term-array_like"),     # numpydoc's alias
        "numpy.ndarray": ("py:class", "reference/generated/numpy.ndarray.html#numpy.ndarray"),
        "numpy.linspace": ("py:function", "reference/generated/numpy.linspace.html#numpy.linspace"),
        "numpy.savez": ("py:function", "reference/generated/numpy.savez.html#numpy.savez"),
        "numpy.polynomial.legendre.Legendre": (
            "py:class", "reference/generated/numpy.polynomial.legendre.Legendre.html"
                        "#numpy.polynomial.legendre.Legendre"),
    }),
    "scipy": ("https://docs.scipy.org/doc/scipy/", {
        "scipy.integrate.solve_ivp": (
            "py:function", "reference/generated/scipy.integrate.solve_ivp.html#scipy.integrate.solve_ivp"),
        "scipy.linalg.eigh": ("py:function", "reference/generated/scipy.linalg.eigh.html#scipy.linalg.eigh"),
        "scipy.linalg.eig": ("py:function", "reference/generated/scipy.linalg.eig.html#scipy.linalg.eig"),
        "scipy.sparse.csgraph.reverse_cuthill_mckee": (
            "py:function", "reference/generated/scipy.sparse.csgraph.reverse_cuthill_mckee.html"
                           "#scipy.sparse.csgraph.reverse_cuthill_mckee"),
    }),
    "matplotlib": ("https://matplotlib.org/stable/", {
        "matplotlib.figure.Figure": ("py:class", "api/_as_gen/matplotlib.figure.Figure.html#matplotlib.figure.Figure"),
        "matplotlib.axes.Axes": ("py:class", "api/_as_gen/matplotlib.axes.Axes.html#matplotlib.axes.Axes"),
        "matplotlib.pyplot.savefig": (
            "py:function", "api/_as_gen/matplotlib.pyplot.savefig.html#matplotlib.pyplot.savefig"),
    }),
}


def write_inventories(folder: Path) -> dict[str, tuple[str, str]]:
    """Write one ``objects.inv`` (Sphinx inventory version 2) a project; the intersphinx mapping."""
    folder.mkdir(parents=True, exist_ok=True)
    mapping = {}
    for project, (base, entries) in INVENTORIES.items():
        header = ("# Sphinx inventory version 2\n"
                  f"# Project: {project}\n# Version: \n"
                  "# The remainder of this file is compressed using zlib.\n").encode()
        body = "".join(f"{name} {role} 1 {uri} -\n" for name, (role, uri) in sorted(entries.items()))
        path = folder / f"{project}.inv"
        path.write_bytes(header + zlib.compress(body.encode()))
        mapping[project] = (base, str(path))
    return mapping


# --- sphinx-gallery ------------------------------------------------------------------------------
#: Scratch folder of the gallery's runs: one sub-folder an example.
GALLERY_OUT = Path(tempfile.gettempdir()) / "symbeam-docs-gallery"


def docs_args(src_file) -> list[str]:
    """The example's ``DOCS_ARGS`` (a list of strings at module level), or ``[]``."""
    tree = ast.parse(Path(src_file).read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "DOCS_ARGS" for t in node.targets):
            return [str(a) for a in ast.literal_eval(node.value)]
    return []


def _out_dir(src_file) -> Path:
    return GALLERY_OUT / Path(src_file).stem


def reset_argv(gallery_conf, script_vars) -> list[str]:
    """``sys.argv[1:]`` of an example on its page: its ``DOCS_ARGS`` and a fresh ``--out``."""
    out = _out_dir(script_vars["src_file"])
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    return docs_args(script_vars["src_file"]) + ["--out", str(out)]


def saved_figures(block, block_vars, gallery_conf) -> str:
    """Image scraper: the PNG files the example wrote into its ``--out`` folder, one image each."""
    from sphinx_gallery.scrapers import figure_rst

    out = _out_dir(block_vars["src_file"])
    seen = block_vars.setdefault("symbeam_seen", set())
    new = sorted((p for p in out.rglob("*.png") if p not in seen), key=lambda p: (p.stat().st_mtime_ns, p.name))
    rst = ""
    for png, dest in zip(new, block_vars["image_path_iterator"]):
        shutil.copyfile(png, dest)
        seen.add(png)
        rst += figure_rst([dest], gallery_conf["src_dir"], png.name)
    return rst
