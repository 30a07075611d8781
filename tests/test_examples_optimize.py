"""The optimisation example runs, on the short settings of its gallery page."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "optimize_slew.py"


def test_optimize_slew_example_runs(tmp_path):
    spec = importlib.util.spec_from_file_location("optimize_slew_example", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    assert example.main(example.DOCS_ARGS + ["--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "optimize_slew.json").read_text())
    assert (tmp_path / "optimize_slew.png").stat().st_size > 1000
    # the optimised torque leaves far less vibration than the paper's sine for the same slew
    assert report["residual_amplitude"] < 0.01 * report["baseline_residual_amplitude"]
