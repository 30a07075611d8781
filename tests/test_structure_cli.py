"""The command line's tip body, damping and gravity options on every command that takes a beam,
``--structure FILE.toml`` (every key checked, a wrong one named), the sagged start, and the
several beams' channels in JSON, CSV, NPZ and the plot."""

from __future__ import annotations

import argparse
import csv
import json

import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, SineTorque, simulate
from symbeam.bases import make_basis
from symbeam.cli import build_parser, main
from symbeam.cli.commands._common import TERM_OPTIONS, beam_from
from symbeam.analysis.equilibrium import static_equilibrium
from symbeam.simulation.result import SimulationResult
from symbeam.model.structure import Mount, Structure

TERMS = ["--tip-mass", "2", "--tip-inertia", "0.3", "--tip-offset", "0.1", "--axial-damping", "100",
         "--bending-damping", "4", "--gravity", "9.81", "--gravity-angle", "0.2"]
TWO = """
[hub]
inertia = 5.0
[[beam]]
angle = 0.0
radius = 0.5
length = 8.0
basis = "fem"
elements = 3
tip_mass = 2.0
[[beam]]
angle = 3.141592653589793
radius = 0.5
basis = "nspim"
nodes = 6
bending_damping = 5.0
"""


@pytest.mark.parametrize("command", ["spinup", "torque", "modes", "optimize", "codegen"])
def test_every_command_with_a_beam_takes_the_terms_options(command):
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    extra = {"optimize": ["--angle", "1", "--time", "5"], "codegen": ["--out", "x"]}.get(command, [])
    args = sub.parse_args(TERMS + extra)
    beam = beam_from(args, Beam.named("wu-haug"))
    assert (beam.tip_mass, beam.tip_inertia, beam.tip_offset, beam.axial_damping, beam.bending_damping, beam.gravity,
            beam.gravity_angle) == (2.0, 0.3, 0.1, 100.0, 4.0, 9.81, 0.2)
    assert set(TERM_OPTIONS) <= set(vars(args))


def test_a_structure_file_runs_and_writes_every_beams_channels(tmp_path, capsys):
    """Two beams from TOML (FEM with a payload, NS-PIM damped, opposite, on a hub of 5 kg m^2):
    the run is that of the same structure built in Python; JSON keeps the first beam's channels
    on top and lists each beam's ``tip_ux, tip_uy, tip_rate`` in ``beams``; CSV and NPZ carry them
    with the beam's number; the plot is written."""
    path = tmp_path / "two.toml"
    path.write_text(TWO)
    out = {k: tmp_path / f"run.{k}" for k in ("json", "csv", "npz")}
    args = ["torque", "--structure", str(path), "--t-end", "1", "--dt", "0.1", "--quiet", "--plot",
            str(tmp_path / "run.png")] + [a for k, p in out.items() for a in (f"--{k}", str(p))]
    assert main(args) == 0
    assert "beam 2: final tip u_y" in capsys.readouterr().out
    beam = Beam.named("wu-haug").replace(hub_radius=0.5)
    ref = simulate(HubBeamModel.of(Structure((Mount(beam.replace(tip_mass=2.0), make_basis("fem", 3, 8.0)),
                                              Mount(beam.replace(bending_damping=5.0), make_basis("nspim", 6, 8.0),
                                                    angle=np.pi)), hub_inertia=5.0)),
                   SineTorque(10.0, 10.0), t_end=1.0, dt=0.1, progress=False)   # one call, as the CLI
    data = json.loads(out["json"].read_text())
    assert len(data["beams"]) == 2 and set(data["beams"][1]) == {"tip_ux", "tip_uy", "tip_rate"}
    assert data["tip_uy"] == data["beams"][0]["tip_uy"]
    np.testing.assert_allclose(data["beams"][1]["tip_uy"], ref["tip_uy[2]"], rtol=1e-6, atol=1e-9)
    assert data["mounts"][1] == {"basis": "nspim", "dofs": 10, "coupling": "exact", "angle": np.pi}
    with out["csv"].open() as fh:
        header = next(csv.reader(fh))
    assert {"tip_ux[2]", "tip_uy[2]", "tip_rate[2]", "dissipated"} <= set(header)
    back = SimulationResult.load_npz(out["npz"])
    np.testing.assert_array_equal(back["tip_rate[2]"], data["beams"][1]["tip_rate"])
    assert (tmp_path / "run.png").stat().st_size > 10_000


@pytest.mark.parametrize("text,named", [
    (TWO.replace("tip_mass = 2.0", "tip_mas = 2.0"), "tip_mas"),
    (TWO.replace("elements = 3", 'elements = "three"'), "elements"),
    (TWO.replace("elements = 3", "nodes = 3"), "nodes"),
    (TWO.replace("inertia = 5.0", "inertia = -5.0"), "hub"),
    (TWO.replace('basis = "nspim"', 'basis = "spline"'), "spline"),
    (TWO.replace("angle = 0.0", "angle = true"), "angle"),
    (TWO + "[rotor]\nx = 1\n", "rotor"),
    ("[hub]\ninertia = 1.0\n", "beam"),
    (TWO.replace("radius = 0.5\nlength", "radius = 0.5\nmodel = \"second\"\nlength"), "model"),
    ("[[beam]\n", "TOML"),
])
def test_a_wrong_structure_file_is_bad_input_naming_the_key(tmp_path, capsys, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["spinup", "--structure", str(path), "--t-end", "0.1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert named in err and err.count("\n") == 1, err


def test_a_missing_structure_file_is_bad_input(tmp_path, capsys):
    assert main(["spinup", "--structure", str(tmp_path / "none.toml"), "--quiet"]) == 2
    assert "--structure" in capsys.readouterr().err


def test_the_sagged_start(tmp_path, capsys):
    """``--start static``: the run starts in the static equilibrium under gravity (its first tip
    deflection the sag), refused without gravity."""
    out = tmp_path / "sag.json"
    args = ["spinup", "--basis", "fem", "--elements", "3", "--t-end", "0.2", "--dt", "0.1", "--quiet",
            "--gravity", "9.81", "--E", "6.8952e12", "--start", "static", "--json", str(out)]
    assert main(args) == 0
    model = HubBeamModel.build("fem", 3, Beam.named("wu-haug").replace(gravity=9.81, E=6.8952e12))
    q0, _ = static_equilibrium(model)
    assert json.loads(out.read_text())["tip_uy"][0] == pytest.approx(float(model.outputs(q0, 0 * q0)[1]), rel=1e-12)
    assert main(["spinup", "--start", "static", "--t-end", "0.1", "--quiet"]) == 2
    assert "--start" in capsys.readouterr().err


def test_modes_report_the_damping_ratios(tmp_path, capsys):
    out = tmp_path / "m.json"
    assert main(["modes", "--basis", "fem", "--elements", "4", "--gamma", "0", "--modes", "2", "--bending-damping", "10",
                 "--json", str(out)]) == 0
    assert "zeta 1" in capsys.readouterr().out
    beam = Beam.named("wu-haug")
    zeta = json.loads(out.read_text())["damping_ratio"][0]
    w = np.array(json.loads(out.read_text())["omega_bar"][0]) * beam.omega_ref
    np.testing.assert_allclose(zeta, 10.0 * w / np.sqrt(1 - np.array(zeta) ** 2) / (2 * beam.EI), rtol=1e-6)
    assert main(["modes", "--gamma", "0,1", "--gravity", "9.81"]) == 2


def test_optimize_takes_a_structure_file(tmp_path, capsys):
    """``symbeam optimize --structure FILE.toml`` slews both beams: the JSON says two beams, the
    optimiser's model holds each beam's modes, and the optimised torque's residual vibration
    (the larger of the two tips') is the verification's, recomputed here from its own run; its
    tips are an IDAS run's at tight tolerances."""
    path = tmp_path / "two.toml"
    path.write_text(TWO.replace("bending_damping = 5.0", "bending_damping = 0.0").replace("tip_mass = 2.0",
                                                                                            "tip_mass = 0.5"))
    out = tmp_path / "opt.json"
    assert main(["optimize", "--angle", "0.5", "--time", "4", "--structure", str(path), "--modes", "2",
                 "--intervals", "20", "--baselines", "none", "--after", "1", "--quiet", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["beams"] == 2 and d["optimiser_model"].count("; ") == 1          # each beam's reduced basis
    assert d["optimiser_dofs"] == 4 and abs(d["final_angle"] - 0.5) < 1e-3
    model = HubBeamModel.of(Structure(tuple(
        Mount(Beam.named("wu-haug").replace(hub_radius=0.5, hub_inertia=5.0, **kw), make_basis(b, n, 8.0), angle=a)
        for kw, b, n, a in (({"tip_mass": 0.5}, "fem", 3, 0.0), ({}, "nspim", 6, np.pi)))))
    from symbeam import simulate
    from symbeam.control.optimize import TorqueProfile
    torque = TorqueProfile(d["control"]["profile"], d["T_f"], np.array(d["control"]["values"]))
    v = simulate(model, torque.drive(), t=np.array(d["t"]), solver="idas", rtol=1e-12, atol=1e-14, compiled=True,
                 progress=False)                                      # IDAS, tight, on the JSON's times
    for k in (1, 2):            # the command's Radau at rtol 1e-9: 4e-8 m off Radau at 1e-12
        np.testing.assert_allclose(d["beam_tip_uy"][k - 1], v[f"tip_uy[{k}]"], rtol=0, atol=1e-7)
    t, tips = np.array(d["t"]), np.array(d["beam_tip_uy"])
    after = t >= d["T_f"] - 1e-9
    amplitudes = [(tip[after].max() - tip[after].min()) / 2 for tip in tips]
    assert min(amplitudes) > 0 and d["residual_amplitude"] == pytest.approx(max(amplitudes), rel=1e-6)


@pytest.mark.parametrize("text, complaint", [
    (b"[hub]\ninertia = 5.0\n[[beam]]\nangle = 1e300\n", "[[beam]] 1 angle=1e+300 is not allowed: a finite number of magnitude up to 1e+30"),
    (b"[hub]\ninertia = 5.0\n[[beam]]\nangle = 0.0 # caf\x92\n", "a TOML file in UTF-8 (byte 46 is 0x92"),
    (b"[[beam]]\nbasis = \"fem\"\nelements = 100000\n", "[[beam]] 1: elements=100000 is not allowed: a size that fits in memory"),
])
def test_a_structure_file_is_refused_naming_the_file_the_table_and_the_key(text, complaint, tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_bytes(text)
    assert main(["spinup", "--structure", str(path), "--t-end", "0.1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert complaint in err and len(err.strip().splitlines()) == 1, err
