"""The dynamic example scripts and the simulation CLI run, on short spans."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from symbeam.cli import main as cli

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("case", ["spinup-slow", "spinup-fast", "large-deformation"])
def test_spinup_tables_example(tmp_path, case):
    rows = load("spinup_tables").main(["--case", case, "--t-end", "2", "--methods", "three", "--out", str(tmp_path)])
    assert [r["method"] for r in rows] == ["AMM 3 modes", "FEM 10 elements", "NS-PIM 21 nodes"]
    fem = next(r for r in rows if r["basis"] == "fem")
    assert fem["relative_error"] == 0.0 and fem["amplitude"] > 0
    assert all(r["error"] is None for r in rows)
    assert (tmp_path / f"{case}_table.json").exists()
    assert list(tmp_path.glob("fig*.png"))


def test_model_hierarchy_example(tmp_path, capsys):
    """At 20 rad/s (E = 50 GPa) the models part in the order of the hierarchy: zero runs away,
    full is the softest of the coupled models, first-order next to exact."""
    rows = load("model_hierarchy").main(["--nodes", "7,11", "--t-end", "6", "--cases", "spinup-fast",
                                         "--out", str(tmp_path)])
    peak = {r["model"]: r["peak_uy"] for r in rows if r["nodes"] == 11}
    assert set(peak) == {"zero", "first-order", "full", "exact"} and len(rows) == 8
    assert peak["zero"] > 8.0 > peak["full"] > peak["first-order"] > peak["exact"]
    assert peak["first-order"] / peak["exact"] - 1 < 0.05 < peak["full"] / peak["exact"] - 1
    assert all(r["d_peak"] is not None for r in rows if r["nodes"] == 11)
    for name in ("model_hierarchy.txt", "model_hierarchy.json", "model_hierarchy.png"):
        assert (tmp_path / name).stat().st_size > 100


def test_paper_examples_say_which_model_they_run(tmp_path, capsys):
    load("spinup_tables").main(["--case", "spinup-slow", "--t-end", "0.5", "--methods", "three", "--out", str(tmp_path)])
    assert "first-order model (the paper's model)" in capsys.readouterr().out
    load("torque_manoeuvre").main(["--case", "torque-10", "--t-end", "0.5", "--model", "exact", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "exact model" in out and "the paper's model" not in out


@pytest.mark.parametrize("case", ["torque-10", "torque-50"])
def test_torque_example(tmp_path, case):
    rows = load("torque_manoeuvre").main(["--case", case, "--t-end", "2", "--out", str(tmp_path)])
    thetas = [r["final_theta"] for r in rows]
    assert max(thetas) - min(thetas) < 1e-3 * max(thetas)     # the bases agree on the hub angle
    assert list(tmp_path.glob("fig1*.png"))


def test_spinup_cli_writes_json_csv_plot(tmp_path, capsys):
    out = tmp_path / "run.json"
    code = cli(["spinup", "--basis", "fem", "--elements", "3", "--t-end", "1", "--dt", "0.05", "--quiet",
                "--json", str(out), "--csv", str(tmp_path / "run.csv"), "--plot", str(tmp_path / "run.png")])
    assert code == 0
    data = json.loads(out.read_text())
    assert set(data) >= {"t", "tip_ux", "tip_uy", "tip_vy", "theta", "omega", "energy", "basis", "dofs",
                         "derive_s", "simulate_s"}
    assert set(data["energy"]) == {"kinetic", "strain", "work"}
    # the default, exact model: 6 bending and 7 Hermite axial coordinates on 3 elements
    assert len(data["t"]) == len(data["tip_uy"]) == 21 and data["basis"] == "fem" and data["dofs"] == 13
    assert data["coupling"] == "exact"
    assert (tmp_path / "run.csv").read_text().splitlines()[0].startswith("t,theta,omega")
    assert (tmp_path / "run.png").stat().st_size > 1000
    assert "simulate time" in capsys.readouterr().out


def test_torque_cli_and_bad_input(capsys):
    assert cli(["torque", "--basis", "amm", "--modes", "2", "--t-end", "0.5", "--dt", "0.1", "--quiet"]) == 0
    assert cli(["torque", "--basis", "nspim", "--nodes", "1", "--t-end", "0.5", "--quiet"]) == 2
    assert "nodes=1" in capsys.readouterr().err


def test_every_command_takes_any_beam(tmp_path):
    """--beam NAME with overrides on modes, optimize and codegen (spinup, torque and sweep have
    their own tests): the run uses that beam."""
    import math
    from symbeam import Beam
    kane = Beam.named("kane").replace(I=3e-7)
    out = tmp_path / "modes.json"
    assert cli(["modes", "--basis", "fem", "--elements", "4", "--gamma", "0", "--beam", "kane", "--I", "3e-7",
                "--json", str(out)]) == 0
    assert json.loads(out.read_text())["omega_ref"] == pytest.approx(
        math.sqrt(kane.EI / (kane.mass_per_length * kane.length**4)), rel=1e-12)
    gen = tmp_path / "k5"
    assert cli(["codegen", "--basis", "nspim", "--nodes", "5", "--beam", "kane", "--E", "5e10", "--out", str(gen)]) == 0
    defaults = next(ln for ln in (gen / "k5.h").read_text().splitlines() if "define SYMBEAM_P_DEFAULTS" in ln)
    values = [float(v) for v in defaults.split("{")[1].split("}")[0].split(",")]
    assert values[1:7] == [5e10, kane.rho, kane.S, 2e-7, kane.hub_inertia, kane.hub_radius]   # E, rho, S, I, J_h, a
    out = tmp_path / "opt.json"
    assert cli(["optimize", "--angle", "0.5", "--time", "6", "--nodes", "5", "--modes", "2", "--intervals", "12",
                "--beam", "kane", "--jh", "3", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    rigid = 3.0 + Beam.named("kane").beam_inertia                 # J_h + rho S L^3 / 3 of the Kane beam
    assert data["final_angle"] == pytest.approx(0.5, abs=1e-3) and data["baseline_tau0"] == pytest.approx(
        0.5 * 2 * math.pi * rigid / 6.0**2, rel=1e-2)


def test_payload_slew_example(tmp_path):
    """The payload slows the slew as the rigid estimate says (1e-3), the damped arm's vibration
    decays while the undamped one's does not, and the damping takes energy."""
    rows = load("payload_slew").main(["--nodes", "7", "--t-end", "13", "--out", str(tmp_path)])
    bare, payload, damped = rows
    assert all(abs(r["final_theta"] / r["rigid_theta"] - 1) < 1e-3 for r in rows)
    assert payload["final_theta"] < 0.5 * bare["final_theta"]
    assert damped["amplitude_last_s"] < 0.5 * damped["amplitude_first_s"] and damped["dissipated_J"] > 0
    assert payload["amplitude_last_s"] > 0.8 * payload["amplitude_first_s"] and payload["dissipated_J"] == 0
    assert (tmp_path / "payload_slew.png").stat().st_size > 10_000


def test_two_beam_hub_example(tmp_path):
    """The structure the example writes as TOML reads back as the one it ran; the two rigid arms
    balance about the axis; the energy balance holds; each beam sags its own way."""
    from symbeam import Beam
    from symbeam.model.structure_file import read_structure
    out = load("two_beam_hub").main(["--nodes", "7", "--elements", "3", "--t-end", "1", "--out", str(tmp_path)])
    res, structure = out["result"], out["structure"]
    back = read_structure(tmp_path / "two_beams.toml", Beam.named("kane"), "nspim", 7, "exact")
    assert [b.replace(gravity=0.0) for b in back.beams] == [b.replace(gravity=0.0) for b in structure.beams]
    assert [m.angle for m in back.mounts] == [m.angle for m in structure.mounts]
    assert out["moments"][0] == pytest.approx(out["moments"][1], rel=1e-12)
    balance = res["kinetic"] + res["strain"] + res["potential"] + res["dissipated"] - res["work"]
    assert np.ptp(balance) < 1e-5 * np.ptp(res["potential"])
    assert res["tip_uy[1]"][0] < 0 < res["tip_uy[2]"][0]
    assert len(json.loads((tmp_path / "two_beam_hub.json").read_text())["beams"]) == 2
