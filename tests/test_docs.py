"""The documentation builds warning-free (``-W``) with the gallery, and shows what it must.

Skipped when the ``docs`` extra is not installed. The build runs every example on its
``DOCS_ARGS`` (about a minute on two cores).
"""

from __future__ import annotations

import inspect

import importlib.util
import os
import re
import subprocess
import sys
import zlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS_EXTRA = ("sphinx", "furo", "numpydoc", "sphinx_gallery", "sphinxarg", "sphinx-mathjax-offline")
missing = [m for m in DOCS_EXTRA if importlib.util.find_spec(m) is None]
pytestmark = pytest.mark.skipif(bool(missing), reason=f"the docs extra is not installed (no {', '.join(missing)})")

EXAMPLES = sorted(p.stem for p in (ROOT / "examples").glob("*.py"))


@pytest.fixture(scope="module")
def html(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("docs")
    env = {k: v for k, v in os.environ.items() if not k.startswith("SYMBEAM_DOCS_")}
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-b", "html", "-d", str(out / "doctrees"),
                           "docs", str(out / "html")], cwd=ROOT, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, f"the docs build failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-6000:]}"
    # an example that exits the interpreter ends the build early with status 0: look for the end
    assert "build succeeded" in proc.stdout, proc.stdout[-3000:]
    return out / "html"


def _inventory(path: Path) -> set[str]:
    data = path.read_bytes()
    body = data.split(b"\n", 4)[4]
    return {line.split(" ", 1)[0] for line in zlib.decompress(body).decode().splitlines() if line}


def test_every_example_has_a_gallery_page_with_its_figures_and_output(html):
    for name in EXAMPLES:
        page = (html / "auto_examples" / f"{name}.html").read_text()
        assert "sphx-glr-script-out" in page, f"{name}: no printed output on its page"
        images = re.findall(r'src="\.\./(_images/sphx_glr_[^"]+\.png)"', page)
        assert images, f"{name}: no figure on its page"
        assert all((html / img).stat().st_size > 1000 for img in images)


def test_every_public_name_is_in_the_api_reference(html):
    import symbeam
    import symbeam.bases

    objects = _inventory(html / "objects.inv")
    for module in (symbeam, symbeam.bases):
        for name in module.__all__:
            obj = getattr(module, name)
            names = {f"{module.__name__}.{name}", f"{getattr(obj, '__module__', '')}.{getattr(obj, '__qualname__', '')}",
                     getattr(obj, "__name__", "") if inspect.ismodule(obj) else ""}   # a module: its page
            if getattr(symbeam, name, None) is obj:            # a subpackage's name exported at the top
                names.add(f"symbeam.{name}")
            assert names & objects, f"{module.__name__}.{name} is not in the API reference"


def test_cli_reference_has_every_subcommand(html):
    from symbeam.cli import COMMANDS

    page = (html / "cli.html").read_text()
    for command in COMMANDS:
        assert f">{command}<" in page, f"the CLI reference lacks {command}"


def test_guide_pages_in_order_and_todo_markers_invisible(html):
    index = (html / "index.html").read_text()
    pages = ["install", "model", "bases", "simulation", "codegen", "modal", "optimize", "sweeps", "paper",
             "performance"]
    positions = [index.find(f'href="guide/{p}.html"') for p in pages]
    assert all(p >= 0 for p in positions) and positions == sorted(positions), positions
    for page in (html / "guide").glob("*.html"):
        assert "TODO" not in page.read_text(), f"{page.name} shows a TODO"


def test_the_architecture_figure_names_every_module_in_its_stage():
    """Each box of the figure lists its stage's modules (the vocabulary's beam was once left out:
    its name was taken for the stage's package)."""
    sys.path.insert(0, str(ROOT / "docs"))
    import architecture
    modules, edges = architecture.stage_edges()
    for stage, names in modules.items():
        listed = architecture._short(stage, names).replace("\n", " ").split(", ") if stage != "api" else []
        listed = {w.strip(",") for item in listed for w in item.split()}
        short = {n.rpartition(".")[2] for n in names if n not in architecture.STAGES[stage]} if stage != "vocabulary" \
            else {n.rpartition(".")[2] for n in names}
        assert short <= {w.rpartition(".")[2] for w in listed}, (stage, short - listed)
    order = list(architecture.STAGES)
    assert edges and all(order.index(a) > order.index(b) for a, b in edges)     # every arrow points down
