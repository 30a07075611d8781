"""The 3-D model on the command line: every file channel against the API's run, the bad flags
refused with exit status 2 and a message naming the flag."""

from __future__ import annotations

import csv
import json
import math
import re

import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, SpinUp, simulate
from symbeam.analysis.equilibrium import static_equilibrium
from symbeam.cli import main

WU_HAUG = Beam.named("wu-haug")


def test_spinup_3d_writes_the_flapwise_channels_of_the_apis_run(tmp_path, capsys):
    """``spinup --3d --gravity-vector 0,0,-9.81 --precone 0.05 --start static``: the JSON's and the
    CSV's ``tip_uz``, ``tip_vz`` and ``tip_uy`` are those of the same run through the API, the
    summary prints the final ``u_z``; an animation is written."""
    args = ["spinup", "--3d", "--gravity-vector", "0,0,-9.81", "--precone", "0.05", "--start", "static",
            "--nodes", "7", "--t-end", "2", "--dt", "0.1", "--omega0", "2", "--ts", "1.5", "--quiet",
            "--json", str(tmp_path / "r.json"), "--csv", str(tmp_path / "r.csv"), "--animate", str(tmp_path / "r.gif")]
    assert main(args) == 0
    printed = capsys.readouterr().out
    beam = WU_HAUG.replace(gravity_z=-9.81, precone=0.05)
    model = HubBeamModel.build("nspim", 7, beam, dims=3)
    q0, _ = static_equilibrium(model)
    ref = simulate(model, SpinUp(2.0, 1.5), t_end=2.0, dt=0.1, q0=q0, progress=False)
    data = json.loads((tmp_path / "r.json").read_text())
    with open(tmp_path / "r.csv") as fh:
        rows = list(csv.DictReader(fh))
    for name in ("tip_uz", "tip_vz", "tip_uy", "tip_ux"):
        assert np.allclose(data[name], ref[name], rtol=1e-6, atol=1e-9), name
        assert np.allclose([float(r[name]) for r in rows], ref[name], rtol=1e-6, atol=1e-9), name
    assert data["dims"] == 3 and ref["tip_uz"][0] < -0.1                 # sagged
    shown = float(re.search(r"final tip u_z \(m\)\s+(\S+)", printed).group(1))
    assert math.isclose(shown, ref["tip_uz"][-1], rel_tol=1e-5)
    assert (tmp_path / "r.gif").read_bytes()[:3] == b"GIF"


def test_modes_3d_writes_the_families(tmp_path):
    assert main(["modes", "--3d", "--basis", "fem", "--elements", "10", "--gamma", "0,6", "--modes", "3",
                 "--json", str(tmp_path / "m.json")]) == 0
    fam = json.loads((tmp_path / "m.json").read_text())["families"]
    # Wright et al. (1982): flap at gamma 6; the lag family below it (spin softening in the plane)
    assert np.allclose(fam["flap"][1], [7.360, 26.809, 66.684], rtol=2e-3)
    assert all(lag < flap for lag, flap in zip(fam["lag"][1], fam["flap"][1])) and fam["axial"][1][0] > 1000


def test_static_3d_writes_w_beside_u_and_v(tmp_path):
    """The linear cantilever under ``(0, 1, -2)`` N: ``v`` and ``w`` at the tip ``F L^3 / (3 EI)``."""
    assert main(["static", "--3d", "--load", "tip-force", "--force-vector", "0,1,-2", "--basis", "fem",
                 "--dofs", "10", "--EI", "2", "--length", "1.5", "--json", str(tmp_path / "s.json")]) == 0
    d = json.loads((tmp_path / "s.json").read_text())
    assert np.allclose([d["v"][-1], d["w"][-1]], np.array([1.0, -2.0]) * 1.5**3 / 6.0, rtol=1e-10)


def test_sweep_3d_over_the_precone(tmp_path):
    """Two precones: the peak flap of each row against the API's run of that precone."""
    assert main(["sweep", "spinup", "--3d", "--precone", "0.0,0.1", "--nodes", "5", "--t-end", "1.5",
                 "--dt", "0.05", "--json", str(tmp_path / "sw.json")]) == 0
    rows = json.loads((tmp_path / "sw.json").read_text())["rows"]
    for r in rows:
        model = HubBeamModel.build("nspim", 5, WU_HAUG.replace(precone=r["parameters"]["precone"]), dims=3)
        ref = simulate(model, SpinUp(4.0, 15.0), t_end=1.5, dt=0.05, progress=False)
        assert math.isclose(r["peak_tip_uz"], np.abs(ref["tip_uz"]).max(), rel_tol=1e-6, abs_tol=1e-12)
    assert rows[0]["peak_tip_uz"] == 0.0 and rows[1]["peak_tip_uz"] > 0


@pytest.mark.parametrize("args,message", [
    (["spinup", "--precone", "0.1"], "--precone=0.1 is not allowed: 0 without --3d"),
    (["spinup", "--gravity-vector", "0,0,-9.81"], "GZ = 0 without --3d"),
    (["torque", "--3d", "--gravity-vector", "1,2"], "three numbers GX,GY,GZ"),
    (["spinup", "--3d", "--gravity-vector", "0,0,-9.81", "--gravity", "9.81"], "either --gravity-vector or --gravity"),
    (["spinup", "--3d", "--precone", "2.0"], "precone=2.0 is not allowed"),
    (["static", "--force-vector", "1,2,3"], "only with --3d"),
    (["static", "--3d", "--load", "uniform"], "tip-force with --3d"),
    (["static", "--3d", "--load", "tip-force", "--force-vector", "1,x,3"], "three numbers FX,FY,FZ"),
    (["sweep", "spinup", "--gravity-z=-9.81", "--json", "x.json"], "--gravity-z=.* 0 without --3d"),
    (["spinup", "--3d", "--animate", "run.avi"], "--animate"),
])
def test_bad_3d_flags_exit_2_naming_the_flag(args, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(args + ["--quiet"] if args[0] in ("spinup", "torque") else args) == 2
    assert re.search(message, capsys.readouterr().err), message


def test_an_animation_its_writer_cannot_write_is_refused_before_the_run(capsys, tmp_path, monkeypatch):
    import matplotlib.animation
    monkeypatch.setattr(matplotlib.animation.writers, "is_available", lambda name: name != "ffmpeg")
    monkeypatch.chdir(tmp_path)
    assert main(["spinup", "--3d", "--nodes", "4", "--t-end", "0.5", "--json", "a.json", "--animate", "a.mp4",
                 "--quiet"]) == 2
    assert "--animate='a.mp4' is not allowed" in capsys.readouterr().err and not (tmp_path / "a.json").exists()
