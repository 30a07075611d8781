"""Sphinx configuration of symbeam's documentation.

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (needs the ``docs`` extra).
``SYMBEAM_DOCS_GALLERY=0`` skips running the examples (their pages then show the code only).
The build needs no network: the intersphinx inventories are written from a table in
``_ext/symbeam_docs.py``; ``SYMBEAM_DOCS_INTERSPHINX=online`` fetches the projects' own instead.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent))           # the symbeam of this source tree

import symbeam  # noqa: E402
import symbeam_docs  # noqa: E402

project = "symbeam"
author = "the symbeam developers"
copyright = "symbeam developers"
release = version = symbeam.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",                 # MathJax shipped with the pages: no network to read them
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "sphinxarg.ext",
]

root_doc = "index"
smartquotes = False                        # "--load" in the CLI's help must not become an en dash
# The CLI's help texts are plain text that sphinx-argparse reads as reST: "|tau| <= tau_max"
# would be a substitution reference. Make it print as written.
rst_prolog = r"""
.. |tau| replace:: \|tau\|
"""
exclude_patterns = ["_build", "_ext", "**/sg_execution_times.rst", "auto_examples/*.ipynb"]
templates_path = []
html_theme = "furo"
html_title = f"symbeam {release}"
html_static_path = ["_static"]

# --- API reference: pages written from the package at every build --------------------------
API_MODULES = symbeam_docs.write_api_pages(HERE / "api" / "generated")
# --- the architecture page's figure: the stages drawn from the package's own imports ----------
sys.path.insert(0, str(HERE))
import architecture  # noqa: E402

architecture.draw(HERE / "guide" / "generated" / "architecture.png")
autosummary_generate = False
autodoc_member_order = "bysource"
autodoc_typehints = "none"                  # the numpydoc sections give the types
autodoc_default_options = {"exclude-members": "__init__"}
numpydoc_show_class_members = False
numpydoc_xref_param_type = True
numpydoc_xref_ignore = {"optional", "or", "of", "default", "shape", "callable", "array_like", "pair",
                        "None", "True", "False", "str,", "a", "the", "to", "in"}
numpydoc_xref_aliases = {
    "ndarray": "numpy.ndarray", "Path": "pathlib.Path", "Executor": "concurrent.futures.Executor",
    "Figure": "matplotlib.figure.Figure",
}

# --- intersphinx without network ---------------------------------------------------------------
if os.environ.get("SYMBEAM_DOCS_INTERSPHINX") == "online":
    intersphinx_mapping = {name: (base, None) for name, (base, _) in symbeam_docs.INVENTORIES.items()}
else:
    intersphinx_mapping = symbeam_docs.write_inventories(Path(tempfile.gettempdir()) / "symbeam-docs-inventories")

# --- the example gallery -----------------------------------------------------------------------
run_gallery = os.environ.get("SYMBEAM_DOCS_GALLERY", "1") != "0"
sphinx_gallery_conf = {
    "examples_dirs": str(HERE.parent / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r".*\.py$",          # run every example (not only plot_*.py)
    "plot_gallery": "True" if run_gallery else "False",
    "reset_argv": "symbeam_docs.reset_argv",
    "image_scrapers": ("symbeam_docs.saved_figures",),
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "write_computation_times": False,
    "abort_on_example_error": True,
    "show_memory": False,
    "show_signature": False,
}
