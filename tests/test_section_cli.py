"""The section's frame (torsion, unequal bending stiffnesses) on the command line: every flag and
TOML key reaches the model, the twist channels reach every file as the API's run has them, and
the bad uses are refused with exit status 2 in one line naming the flag."""

from __future__ import annotations

import csv
import json
import math
import re

import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, SineTorque, SpinUp, simulate
from symbeam.analysis.spatial_static import solve_static_3d
from symbeam.bases import make_basis
from symbeam.cli import build_parser, main
from symbeam.cli.commands._common import beam_from
from symbeam.model.structure import Mount, Structure
from symbeam.model.structure_file import read_structure
from symbeam.simulation.result import SimulationResult

WU_HAUG = Beam.named("wu-haug")
SECTION = ["--J", "1e-8", "--G", "26e9", "--I-flap", "4e-9", "--pitch", "0.3"]
FAST = ["--nodes", "5", "--t-end", "1", "--dt", "0.1", "--quiet"]
EVERY = {"I_flap": 4e-9, "I": 7e-9, "J": 1e-8, "G": 26e9, "I_p": 2e-8, "pitch": 0.3, "pretwist": 0.01,
         "tip_polar_inertia": 0.1}


@pytest.mark.parametrize("command", ["spinup", "torque", "modes", "linearize", "optimize", "codegen"])
def test_every_section_flag_reaches_the_beam(command):
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    extra = {"optimize": ["--angle", "1", "--time", "5"], "codegen": ["--out", "x"]}.get(command, [])
    args = sub.parse_args(["--3d", "--I-flap", "4e-9", "--I-lag", "7e-9", "--J", "1e-8", "--G", "26e9", "--Ip",
                           "2e-8", "--pitch", "0.3", "--pretwist", "0.01", "--tip-polar-inertia", "0.1"] + extra)
    beam = beam_from(args, WU_HAUG)
    assert {k: getattr(beam, k) for k in EVERY} == EVERY


@pytest.mark.parametrize("command,flags,drive", [
    ("spinup", SECTION, SpinUp(4.0, 15.0)),
    ("torque", ["--J", "2e-8", "--G", "26e9", "--Ip", "3e-8", "--pretwist", "0.05", "--tip-mass", "1",
                "--tip-polar-inertia", "0.01", "--I-flap", "6e-9"], SineTorque(10.0, 10.0)),
])
def test_a_run_writes_the_twist_of_the_apis_run(command, flags, drive, tmp_path, capsys):
    """The JSON's, CSV's and NPZ's ``tip_phi`` and ``tip_phi_rate`` are those of the same model
    built and run through the API; the summary prints the final and peak twist."""
    out = {k: tmp_path / f"r.{k}" for k in ("json", "csv", "npz")}
    assert main([command, "--3d", *flags, *FAST] + [a for k, p in out.items() for a in (f"--{k}", str(p))]) == 0
    printed = capsys.readouterr().out
    fields = {"--J": "J", "--G": "G", "--I-flap": "I_flap", "--pitch": "pitch", "--Ip": "I_p",
              "--pretwist": "pretwist", "--tip-mass": "tip_mass", "--tip-polar-inertia": "tip_polar_inertia"}
    beam = WU_HAUG.replace(**{fields[f]: float(v) for f, v in zip(flags[::2], flags[1::2])})
    ref = simulate(HubBeamModel.build("nspim", 5, beam, dims=3), drive, t_end=1.0, dt=0.1, progress=False)
    assert np.abs(ref["tip_phi"]).max() > 1e-8                      # a twist to compare
    data = json.loads(out["json"].read_text())
    with out["csv"].open() as fh:
        rows = list(csv.DictReader(fh))
    back = SimulationResult.load_npz(out["npz"])
    for name in ("tip_phi", "tip_phi_rate"):
        for got in (data[name], data["beams"][0][name], [float(r[name]) for r in rows], back[name]):
            np.testing.assert_allclose(got, ref[name], rtol=1e-6, atol=1e-12, err_msg=name)
    final = float(re.search(r"final tip twist \(rad\)\s+(\S+)", printed).group(1))
    peak = float(re.search(r"max \|tip twist\| \(rad\)\s+(\S+)", printed).group(1))
    assert math.isclose(final, ref["tip_phi"][-1], rel_tol=1e-5)
    assert math.isclose(peak, np.abs(ref["tip_phi"]).max(), rel_tol=1e-5)


def test_the_tip_plot_has_a_twist_panel():
    beam = WU_HAUG.replace(J=1e-8, G=26e9)
    res = simulate(HubBeamModel.build("nspim", 4, beam, dims=3), SpinUp(4.0, 15.0), t_end=0.2, dt=0.1, progress=False)
    assert "tip twist (rad)" in [ax.get_ylabel() for ax in res.plot_tip().axes]


TOML = """
dims = 3
[[beam]]
J = 1e-8
G = 26e9
I_flap = 4e-9
I_p = 2e-8
pitch = 0.2
pretwist = 0.01
tip_polar_inertia = 0.1
tip_mass = 1.0
[[beam]]
angle = 3.141592653589793
J = 2e-8
G = 26e9
"""


def test_the_toml_keys_reach_the_beams(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(TOML)
    first, second = read_structure(path, WU_HAUG, "nspim", 5, "exact").beams
    assert (first.J, first.G, first.I_flap, first.I_p, first.pitch, first.pretwist, first.tip_polar_inertia) == \
        (1e-8, 26e9, 4e-9, 2e-8, 0.2, 0.01, 0.1)
    assert (second.J, second.I_flap, second.pitch) == (2e-8, None, 0.0)


def test_several_beams_write_each_ones_twist(tmp_path):
    """Two sectioned beams: each one's ``tip_phi[k]`` in the CSV and in the JSON's ``beams``, those
    of the structure built in Python."""
    path = tmp_path / "s.toml"
    path.write_text(TOML.replace("pretwist = 0.01\n", ""))
    out = {k: tmp_path / f"r.{k}" for k in ("json", "csv")}
    assert main(["torque", "--structure", str(path), "--nodes", "4", "--t-end", "0.5", "--dt", "0.1", "--quiet",
                 "--json", str(out["json"]), "--csv", str(out["csv"])]) == 0
    section = dict(J=1e-8, G=26e9, I_flap=4e-9, I_p=2e-8, pitch=0.2, tip_polar_inertia=0.1, tip_mass=1.0)
    basis = make_basis("nspim", 4, WU_HAUG.length)
    ref = simulate(HubBeamModel.of(Structure((Mount(WU_HAUG.replace(**section), basis),
                                              Mount(WU_HAUG.replace(J=2e-8, G=26e9), basis, angle=np.pi)), dims=3)),
                   SineTorque(10.0, 10.0), t_end=0.5, dt=0.1, progress=False)
    data = json.loads(out["json"].read_text())
    with out["csv"].open() as fh:
        rows = list(csv.DictReader(fh))
    for k in (1, 2):
        for name in ("tip_phi", "tip_phi_rate"):
            np.testing.assert_allclose(data["beams"][k - 1][name], ref[f"{name}[{k}]"], rtol=1e-6, atol=1e-12)
            np.testing.assert_allclose([float(r[f"{name}[{k}]"]) for r in rows], ref[f"{name}[{k}]"], rtol=1e-6,
                                       atol=1e-12)
    assert np.abs(ref["tip_phi[1]"]).max() > 1e-8


def test_modes_of_a_weaker_flapwise_section(tmp_path):
    """At rest and pitch 0 the flapwise bending frequencies go with sqrt(E I_flap): half of ``I`` gives
    the isotropic beam's over sqrt(2)."""
    freqs = {}
    for name, extra in (("iso", []), ("half", ["--J", "1e-8", "--G", "26e9", "--I-flap", str(WU_HAUG.I / 2)])):
        path = tmp_path / f"{name}.json"
        assert main(["modes", "--3d", "--basis", "fem", "--elements", "6", "--gamma", "0", "--modes", "2",
                     "--json", str(path), *extra]) == 0
        freqs[name] = np.array(json.loads(path.read_text())["families"]["flap"][0])
    np.testing.assert_allclose(freqs["half"], freqs["iso"] / math.sqrt(2), rtol=1e-6)


def test_static_3d_writes_the_twist_of_solve_static_3d(tmp_path):
    path = tmp_path / "s.json"
    assert main(["static", "--3d", "--model", "exact", "--load", "tip-force", "--force-vector", "0,1,1", "--GJ",
                 "1", "--EI-flap", "3", "--EI-lag", "1.5", "--pitch", "0.3", "--nodes", "6", "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    ref = solve_static_3d(make_basis("nspim", 6, 1.0), 1.5, (0.0, 1.0, 1.0), model="exact", GJ=1.0, EI_flap=3.0,
                          pitch=0.3)
    assert abs(ref.phi[-1]) > 1e-3
    assert math.isclose(data["phi"][-1], ref.phi[-1], rel_tol=1e-9)
    assert (data["GJ"], data["EI_flap"], data["EI"], data["pitch"]) == (1.0, 3.0, 1.5, 0.3)
    assert len(data["phi"]) == len(data["x"])


@pytest.mark.parametrize("mesh,dofs", [(["--basis", "fem", "--elements", "8"], "18"),
                                       (["--basis", "nspim", "--nodes", "7"], "7"),
                                       (["--3d", "--load", "tip-force", "--basis", "amm", "--modes", "4"], "4")])
def test_static_takes_the_mesh_as_the_other_commands(mesh, dofs, tmp_path):
    files = []
    for size in (mesh[-2:], ["--dofs", dofs]):
        files.append(tmp_path / f"{len(files)}.json")
        assert main(["static", *mesh[:-2], *size, "--json", str(files[-1])]) == 0
    by_mesh, by_dofs = (json.loads(f.read_text()) for f in files)
    assert by_mesh == by_dofs and by_mesh["dofs"] == int(dofs)


@pytest.mark.parametrize("args,message", [
    *((["spinup", flag, "0.1"], f"{flag}=0.1 is not allowed: only with --3d") for flag in
      ("--I-flap", "--J", "--G", "--Ip", "--pitch", "--pretwist", "--tip-polar-inertia")),
    (["modes", "--J", "1e-8"], "--J=1e-08 is not allowed: only with --3d"),
    (["spinup", "--3d", "--J=-1e-8", "--G", "26e9"], "J=-1e-08 is not allowed: a finite number >= 0"),
    (["spinup", "--3d", "--J", "1e-8", "--G", "inf"], "G=inf is not allowed"),
    (["spinup", "--3d", "--I-flap", "nan", "--J", "1e-8", "--G", "26e9"], "I_flap=nan is not allowed"),
    (["spinup", "--3d", "--I-flap", "4e-9"], "J=0.0 is not allowed: a positive value"),
    (["torque", "--3d", *SECTION, "--model", "zero"], "coupling='zero' is not allowed"),
    (["linearize", "--3d", *SECTION, "--model", "full"], "coupling='full' is not allowed"),
    (["static", "--3d", "--load", "tip-force", "--EI-flap", "2"], "--EI-flap=2.0 is not allowed: only with --GJ"),
    (["static", "--3d", "--load", "tip-force", "--pitch", "0.2"], "--pitch=0.2 is not allowed: only with --GJ"),
    (["static", "--GJ", "1"], "--GJ=1.0 is not allowed: only with --3d"),
    (["static", "--3d", "--load", "tip-force", "--GJ=-1"], "GJ=-1.0 is not allowed"),
    (["static", "--basis", "fem", "--nodes", "5"], "--nodes=5 is not allowed: only with --basis nspim"),
    (["static", "--basis", "fem", "--elements", "5", "--dofs", "12"], "--dofs=12 is not allowed: left out with --elements"),
    (["spinup", "--structure", "planar.toml"], r"\[\[beam\]\] 1 J=1e-08 is not allowed: left out of a planar model"),
])
def test_bad_section_input_exits_2_in_one_line(args, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "planar.toml").write_text(TOML.replace("dims = 3\n", ""))
    assert main(args + {"spinup": FAST, "torque": FAST, "linearize": FAST[:2]}.get(args[0], [])) == 2
    err = capsys.readouterr().err
    assert re.search(message, err) and err.count("\n") == 1 and "Traceback" not in err, err


def test_a_sweep_over_the_pitch_runs_each_points_section_and_refuses_an_impossible_one(tmp_path, capsys):
    """``sweep --3d`` takes the section's axes: each row's peak twist and flap are those of the API's
    run of that point's beam; a pitch without torsion, and a section's axis without ``--3d``, are
    refused before any point runs (exit 2, one line)."""
    path = tmp_path / "s.json"
    args = ["sweep", "spinup", "--3d", "--J", "1e-8", "--G", "26e9", "--I-flap", "4e-9", "--pitch", "0,0.5",
            "--basis", "nspim", "--nodes", "5", "--t-end", "1", "--dt", "0.1", "--omega0", "4", "--json", str(path)]
    assert main(args) == 0
    rows = json.loads(path.read_text())["rows"]
    for row in rows:
        beam = WU_HAUG.replace(J=1e-8, G=26e9, I_flap=4e-9, pitch=row["parameters"]["pitch"])
        ref = simulate(HubBeamModel.build("nspim", 5, beam, dims=3), SpinUp(4.0, 15.0), t_end=1.0, dt=0.1,
                       progress=False)
        assert np.isclose(row["peak_tip_phi"], np.abs(ref["tip_phi"]).max(), rtol=1e-6)
        assert np.isclose(row["peak_tip_uz"], np.abs(ref["tip_uz"]).max(), rtol=1e-6)
    assert rows[0]["peak_tip_uz"] == 0 and rows[1]["peak_tip_uz"] > 1e-4        # pitch couples flap and lag
    capsys.readouterr()
    for bad in (["--pitch", "0,0.5"], ["--J", "1e-8", "--G", "1"]):
        three = ["--3d"] if "--pitch" in bad else []
        code = main(["sweep", "spinup", *three, *bad, "--nodes", "5", "--json", str(tmp_path / "b.json")])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and ("--3d" in err[0] or "section" in err[0]), err
