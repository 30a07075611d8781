"""``symbeam sweep``: writes one row a point, records a failing point, resumes, and gives the
same rows on a process pool as in-process."""

from __future__ import annotations

import json

import numpy as np

from symbeam import HubBeamModel, SpinUp, simulate
from symbeam.beam import Beam
from symbeam.cli import main

ARGS = ["sweep", "spinup", "--basis", "nspim", "--nodes", "5", "--model", "full", "--omega0", "2:6:2",
        "--E=-1,50e9", "--t-end", "2", "--dt", "0.1"]


def test_sweep_writes_records_failures_and_resumes(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(ARGS + ["--json", str(out), "--csv", str(tmp_path / "s.csv")]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert len(rows) == 6 and sum(r["status"] == "failed" for r in rows) == 3
    assert all("E=-1.0" in r["error"] for r in rows if r["status"] == "failed")
    # a point's figures are those of the same run made directly
    r = next(r for r in rows if r["status"] == "ok" and r["parameters"]["omega0"] == 4.0)
    beam = Beam.named("wu-haug").replace(E=50e9)
    ref = simulate(HubBeamModel.build("nspim", 5, beam, "full"), SpinUp(4.0, 15.0), t_end=2.0, dt=0.1, progress=False)
    assert r["peak_tip_uy"] == np.abs(ref["tip_uy"]).max() and r["final_theta"] == ref["theta"][-1]
    capsys.readouterr()
    assert main(ARGS + ["--json", str(out)]) == 0                    # resumed: the ok points are kept
    assert "3 done, 3 to run" in capsys.readouterr().err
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
