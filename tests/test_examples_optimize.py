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


def _load(name: str):
    path = EXAMPLE.parent / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"{name}_example", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_robust_slew_example_runs(tmp_path):
    example = _load("robust_slew")
    assert example.main(example.DOCS_ARGS + ["--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "robust_slew.json").read_text())
    assert data["worst"]["robust"] < data["worst"]["nominal"]           # across the stiffness range


def test_lqr_slew_example_runs(tmp_path):
    example = _load("lqr_slew")
    rows = {r["drive"]: r for r in example.main(example.DOCS_ARGS + ["--out", str(tmp_path)])}
    lqr, opt = rows["LQR on a reference"], rows["optimised (open loop)"]
    assert abs(lqr["final_angle"] - 4.49) < 1e-3 and lqr["peak_torque"] <= 10.0 + 1e-9
    # feedback damps what is left; the open-loop vibration stays
    assert lqr["residual_last"] < 0.1 * lqr["residual_first"] and lqr["residual_last"] < opt["residual_last"]
    assert (tmp_path / "lqr_slew.png").stat().st_size > 10_000
