"""Large meshes: a 0.1 s spin-up of the Wu-Haug beam (4 rad/s in 15 s) on NS-PIM and FEM with
hundreds to thousands of nodes/elements; wall time, integrator steps and peak memory.

Each row runs in a fresh process (its peak resident memory is its own). Prints a table and
writes ``benchmarks/results_large.json``::

    python benchmarks/large.py                       # NS-PIM and FEM at 500, 1000, 2000, exact
    python benchmarks/large.py --sizes 2000 --models exact,full
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca


def one(basis: str, size: int, coupling: str) -> dict:
    """One row, in this process."""
    from symbeam import Beam, HubBeamModel, SpinUp, simulate

    start = time.perf_counter()
    model = HubBeamModel.build(basis, size, Beam.named("wu-haug"), coupling)
    built = time.perf_counter()
    res = simulate(model, SpinUp(4.0, 15.0), t_end=0.1, dt=0.01, progress=False)
    done = time.perf_counter()
    return {"basis": basis, "size": size, "model": coupling, "dofs": model.dofs,
            "build_s": built - start, "simulate_s": done - built, "steps": res.meta["steps"],
            "tip_uy_m": float(res["tip_uy"][-1]),
            "peak_rss_gib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bases", default="nspim,fem")
    p.add_argument("--sizes", type=int, nargs="+", default=[500, 1000, 2000])
    p.add_argument("--models", default="exact")
    p.add_argument("--timeout", type=float, default=1800.0, help="seconds a row may take")
    p.add_argument("--json", default=str(Path(__file__).with_name("results_large.json")))
    p.add_argument("--row", nargs=3, help=argparse.SUPPRESS)       # basis size model: one row, JSON out
    args = p.parse_args()
    if args.row:
        print(json.dumps(one(args.row[0], int(args.row[1]), args.row[2])))
        return
    head = f"{'basis':<6}{'model':>12}{'size':>6}{'DOFs':>6}{'build':>8}{'simulate':>10}{'steps':>7}{'peak GiB':>10}"
    print(head + "\n" + "-" * len(head), flush=True)
    rows = []
    for coupling in args.models.split(","):
        for basis in args.bases.split(","):
            for size in args.sizes:
                cmd = [sys.executable, __file__, "--row", basis, str(size), coupling]
                try:
                    out = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout, check=True)
                    row = json.loads(out.stdout.strip().splitlines()[-1])
                except subprocess.TimeoutExpired:
                    row = {"basis": basis, "size": size, "model": coupling, "error": f"over {args.timeout:g} s"}
                except subprocess.CalledProcessError as err:
                    row = {"basis": basis, "size": size, "model": coupling,
                           "error": (err.stderr.strip().splitlines() or ["failed"])[-1]}
                rows.append(row)
                if "error" in row:
                    print(f"{basis:<6}{coupling:>12}{size:>6}  {row['error']}", flush=True)
                else:
                    print(f"{basis:<6}{coupling:>12}{size:>6}{row['dofs']:>6}{row['build_s']:>8.1f}"
                          f"{row['simulate_s']:>10.1f}{row['steps']:>7}{row['peak_rss_gib']:>10.2f}", flush=True)
    machine = {"platform": platform.platform(), "processor": platform.processor(), "python": platform.python_version(),
               "casadi": ca.__version__}
    Path(args.json).write_text(json.dumps({"case": "spin-up 4 rad/s in 15 s, 0-0.1 s, dt 0.01", "machine": machine,
                                           "rows": rows}, indent=1) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
