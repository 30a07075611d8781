"""``symbeam sweep``: writes one row a point, records a failing point, resumes, and gives the
same rows on a process pool as in-process."""

from __future__ import annotations

import json

import numpy as np
import pytest

from symbeam import HubBeamModel, SpinUp, simulate
from symbeam.beam import Beam
from symbeam.cli import main

#: a grid whose fastest spin-ups (6 rad/s in 1 s) diverge on the zero model: failed rows
ARGS = ["sweep", "spinup", "--basis", "nspim", "--nodes", "5", "--model", "zero", "--omega0", "2:6:2",
        "--E", "5e9,50e9", "--ts", "1", "--t-end", "2", "--dt", "0.1"]


def test_sweep_writes_records_failures_and_resumes(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(ARGS + ["--json", str(out), "--csv", str(tmp_path / "s.csv")]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert len(rows) == 6 and sum(r["status"] == "failed" for r in rows) == 2
    assert all(r["error"].startswith("SimulationError") and r["parameters"]["omega0"] == 6.0
               for r in rows if r["status"] == "failed")
    # a point's figures are those of the same run made directly
    r = next(r for r in rows if r["status"] == "ok" and r["parameters"] == {"omega0": 4.0, "ts": 1.0, "E": 50e9})
    beam = Beam.named("wu-haug").replace(E=50e9)
    ref = simulate(HubBeamModel.build("nspim", 5, beam, "zero"), SpinUp(4.0, 1.0), t_end=2.0, dt=0.1, progress=False)
    assert r["peak_tip_uy"] == np.abs(ref["tip_uy"]).max() and r["final_theta"] == ref["theta"][-1]
    capsys.readouterr()
    assert main(ARGS + ["--json", str(out)]) == 0                    # resumed: the ok points are kept
    assert "4 done, 2 to run" in capsys.readouterr().err
    again = json.loads(out.read_text())["rows"]
    assert [r for r in again if r["status"] == "ok"] == [r for r in rows if r["status"] == "ok"]
    assert len((tmp_path / "s.csv").read_text().splitlines()) == 7


def test_a_process_pool_gives_the_same_rows(tmp_path):
    one, two = tmp_path / "one.json", tmp_path / "two.json"
    assert main(ARGS + ["--json", str(one)]) == 0
    assert main(ARGS + ["--json", str(two), "--workers", "2"]) == 0
    key = lambda r: (r["parameters"]["omega0"], r["parameters"]["E"])
    a, b = (sorted(json.loads(p.read_text())["rows"], key=key) for p in (one, two))
    assert [(r["status"], r.get("peak_tip_uy")) for r in a] == [(r["status"], r.get("peak_tip_uy")) for r in b]


def test_a_dask_cluster_gives_the_same_rows(tmp_path):
    """--scheduler ADDRESS: the rows of a local Dask cluster are the process pool's."""
    distributed = __import__("pytest").importorskip("distributed")
    pool, dask = tmp_path / "pool.json", tmp_path / "dask.json"
    assert main(ARGS + ["--json", str(pool), "--workers", "2"]) == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        assert main(ARGS + ["--json", str(dask), "--scheduler", cluster.scheduler_address]) == 0
    key = lambda r: (r["parameters"]["omega0"], r["parameters"]["E"])
    a, b = (sorted(json.loads(p.read_text())["rows"], key=key) for p in (pool, dask))
    assert [(r["status"], r.get("peak_tip_uy")) for r in a] == [(r["status"], r.get("peak_tip_uy")) for r in b]


@pytest.mark.parametrize("args, complaint", [
    (["--omega0", "0:1:0.000001"], "--omega0='0:1:0.000001' is not allowed: at most 10000 points (this range has 1000001)"),
    (["--omega0", "nan,1"], "--omega0='nan,1' is not allowed: a comma list of finite numbers"),
    (["--omega0", "1e300"], "--omega0='1e300' is not allowed"),
    (["--gravity", "0:1e300:1e299"], "--gravity='0:1e300:1e299' is not allowed"),
    (["--tip-mass=-1:1:1"], "--tip-mass='-1:1:1' is not allowed: values allowed for tip_mass, not -1"),
    (["--omega0=-2,2"], "--omega0='-2,2' is not allowed: values allowed for omega0, not -2"),
    (["--omega0", "1,2", "--E", "1e9:1e11:1e7"], "axes='2 omega0 x 9901 E' is not allowed: at most 10000 points"),
    (["--omega0", "1,2", "--workers", "0"], "--workers=0 is not allowed: an integer >= 1"),
    (["--omega0", "1,2", "--workers", "-1"], "--workers=-1 is not allowed: an integer >= 1"),
])
def test_every_axis_value_is_checked_before_a_point_runs(args, complaint, tmp_path, capsys):
    """What a point would refuse (a negative mass, a spin that is not positive) or what no point
    could hold (a non-finite value, a grid past the limit) is refused at the door, exit 2, nothing
    written: not a row of failures with exit 0."""
    out = tmp_path / "s.json"
    assert main(["sweep", "spinup", "--nodes", "3", "--t-end", "0.1", *args, "--json", str(out)]) == 2
    err = capsys.readouterr().err
    assert complaint in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_a_sweep_resumes_only_a_file_of_the_same_case(tmp_path, capsys):
    """Rows of another kind, size or time are not reused as this case's; a truncated or foreign
    file is named as such; the same case resumes (its rows kept)."""
    out = tmp_path / "s.json"
    base = ["sweep", "spinup", "--nodes", "3", "--t-end", "0.2", "--omega0", "1,2", "--json", str(out)]
    assert main(base) == 0
    rows = json.loads(out.read_text())["rows"]
    capsys.readouterr()
    for change, differs in ((["--nodes", "4"], "size: 3 there, 4 here"), (["--t-end", "0.3"], "t_end: 0.2 there, 0.3 here"),
                            (["--model", "full"], "model: 'exact' there, 'full' here")):
        assert main(base + change) == 2
        assert differs in capsys.readouterr().err
    assert main(["sweep", "torque", "--nodes", "3", "--t-end", "0.2", "--tau0", "1,2", "--json", str(out)]) == 2
    assert "kind: 'spinup' there, 'torque' here" in capsys.readouterr().err
    assert json.loads(out.read_text())["rows"] == rows                  # nothing overwritten
    for name, text, why in (("cut.json", out.read_text()[:200], "line "), ("list.json", "[1, 2, 3]", "not a sweep's rows")):
        (tmp_path / name).write_text(text)
        assert main(base[:-1] + [str(tmp_path / name)]) == 2
        err = capsys.readouterr().err
        assert "a sweep file of symbeam to resume, or a new path" in err and why in err
    assert main(base[:-3] + ["1,2,3", "--json", str(out)]) == 0
    assert "3 points, 2 done, 1 to run" in capsys.readouterr().err
