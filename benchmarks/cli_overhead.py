"""The command line's simulate time against the library's on the same model, run by hand.

Each repeat runs, one after the other, in fresh processes: the library (``HubBeamModel.build`` and
one ``simulate``, as the command line does) and ``symbeam spinup`` with the same model; both
report ``meta["simulate_s"]`` (the command line prints it). Then, in one process, the same model
integrated in one call (today's command line and library) and in 20 chunks (the command line
before: a chunk a restart, each beginning again at small steps). Prints a table of medians and
writes ``benchmarks/results_cli.json``::

    python benchmarks/cli_overhead.py                       # FEM 8 and NS-PIM 21, exact, compiled
    python benchmarks/cli_overhead.py --repeats 9 --vm      # on the virtual machine too
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
API = """
import json, sys
from symbeam import HubBeamModel, SpinUp, simulate
basis, size, compiled = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
model = HubBeamModel.build(basis, size)
res = simulate(model, SpinUp(4.0, 15.0), t_end=20.0, dt=0.01, compiled=compiled)
again = simulate(model, SpinUp(4.0, 15.0), t_end=20.0, dt=0.01, compiled=compiled)
print(json.dumps({"first": res.meta["simulate_s"], "again": again.meta["simulate_s"], "steps": res.meta["steps"]}))
"""


def env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def api_run(basis: str, size: int, compiled: bool) -> dict:
    out = subprocess.run([sys.executable, "-c", API, basis, str(size), "1" if compiled else "0"],
                         capture_output=True, text=True, check=True, env=env())
    return json.loads(out.stdout.strip().splitlines()[-1])


def cli_run(basis: str, size: int, compiled: bool) -> float:
    flag = {"nspim": "--nodes", "fem": "--elements", "amm": "--modes"}[basis]
    cmd = [sys.executable, "-m", "symbeam.cli", "spinup", "--basis", basis, flag, str(size), "--quiet"]
    out = subprocess.run(cmd + (["--compiled"] if compiled else []), capture_output=True, text=True, env=env())
    found = re.search(r"simulate time \(s\)\s+([0-9.]+)", out.stdout)
    if out.returncode != 0 or not found:
        raise RuntimeError(f"{' '.join(cmd)}: exit {out.returncode}: {out.stderr.strip().splitlines()[-1:]}")
    return float(found.group(1))


def chunked(basis: str, size: int, compiled: bool, repeats: int) -> dict:
    """One call against 20 chunks in this process (the best of ``repeats`` runs each, alternated)."""
    from symbeam import HubBeamModel, SimulationError, SpinUp, simulate
    model = HubBeamModel.build(basis, size)
    kw = dict(t_end=20.0, dt=0.01, compiled=compiled, progress=False)
    one = simulate(model, SpinUp(4.0, 15.0), **kw)
    times = {1: [], 20: []}
    row = {"steps_1": one.meta["steps"]}
    for _ in range(repeats):
        for chunks in (1, 20):
            try:
                res = simulate(model, SpinUp(4.0, 15.0), chunks=chunks, **kw)
            except SimulationError as err:
                row[f"failed_{chunks}"] = str(err).split(":")[0] + ": " + err.reason
                continue
            times[chunks].append(res.meta["simulate_s"])
            row[f"steps_{chunks}"] = res.meta["steps"]
            row[f"tip_diff_{chunks}_m"] = float(np.abs(res["tip_uy"] - one["tip_uy"]).max())
    row.update({"one_call_s" if c == 1 else "chunks_20_s": (min(t) if t else None) for c, t in times.items()})
    return row


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--models", default="fem:8,nspim:21", help="comma list of basis:size (exact model)")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--vm", action="store_true", help="also on the virtual machine (no --compiled)")
    p.add_argument("--out", type=Path, default=HERE / "results_cli.json")
    args = p.parse_args(argv)
    rows = []
    print(f"{'model':<12}{'run':>5}{'API 1st':>9}{'API again':>10}{'CLI':>8}{'CLI/API':>8}"
          f"{'1 call':>8}{'20 chunks':>10}{'steps 1/20':>12}", flush=True)
    for spec in args.models.split(","):
        basis, size = spec.split(":")
        for compiled in (True, False) if args.vm else (True,):
            api, cli = [], []
            for _ in range(args.repeats):           # alternated, so that the load falls on both alike
                api.append(api_run(basis, int(size), compiled))
                cli.append(cli_run(basis, int(size), compiled))
            row = {"basis": basis, "size": int(size), "compiled": compiled, "load": os.getloadavg(),
                   "api_first_s": float(np.median([a["first"] for a in api])),
                   "api_again_s": float(np.median([a["again"] for a in api])),
                   "cli_s": float(np.median(cli)), "api_first_all": [a["first"] for a in api], "cli_all": cli,
                   **chunked(basis, int(size), compiled, args.repeats)}
            row["cli_vs_api"] = row["cli_s"] / row["api_first_s"]
            rows.append(row)
            c20 = f"{row['chunks_20_s']:.3f}" if row.get("chunks_20_s") else "failed"
            print(f"{basis + ' ' + size:<12}{'C' if compiled else 'VM':>5}{row['api_first_s']:9.3f}"
                  f"{row['api_again_s']:10.3f}{row['cli_s']:8.3f}{row['cli_vs_api']:8.2f}"
                  f"{row['one_call_s']:8.3f}{c20:>10}{row['steps_1']:>6}/{row.get('steps_20', '-')}", flush=True)
            for key in ("failed_20",):
                if key in row:
                    print(f"    20 chunks: {row[key]}")
    args.out.write_text(json.dumps({"case": "spinup-slow, 0-20 s, dt 0.01, exact model, default tolerances",
                                    "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                                                "python": platform.python_version()},
                                    "rows": rows}, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
