"""Wall-clock time of the Campbell sweeps in-process, on a local process pool and on a Dask LocalCluster.

Run by hand: ``python benchmarks/sweep_timing.py [--workers 2] [--step 0.25] [--json out/sweep_timing.json]``.
Each executor sweeps NS-PIM 41 nodes and FEM 20 elements over gamma = 0..10 from a cold start
(every worker derives its models once); "startup" is the time to start the pool or cluster,
"sweep" the time of the two ``campbell`` calls. The results must be identical: checked.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from symbeam.analysis.modal import campbell
from symbeam.analysis.sweep import ModelSpec, clear_model_cache, process_pool

SPECS = (ModelSpec("nspim", 41), ModelSpec("fem", 20))


def run(executor, gamma):
    start = time.perf_counter()
    diagrams = [campbell(spec, gamma, 3, executor=executor) for spec in SPECS]
    return time.perf_counter() - start, diagrams


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--step", type=float, default=0.25)
    p.add_argument("--json", type=Path)
    args = p.parse_args(argv)
    gamma = np.round(np.arange(0.0, 10.0 + 1e-9, args.step), 12)
    rows = []
    clear_model_cache()
    seconds, ref = run(None, gamma)
    rows.append(("in-process", 0.0, seconds, 1))
    t0 = time.perf_counter()
    with process_pool(args.workers) as ex:
        ex.submit(os.getpid).result()
        startup = time.perf_counter() - t0
        seconds, pooled = run(ex, gamma)
    rows.append((f"process pool ({args.workers})", startup, seconds, len(pooled[0].sweep.workers)))
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        dask = None
    else:
        t0 = time.perf_counter()
        with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=40) as cluster, Client(cluster) as client:
            startup = time.perf_counter() - t0
            seconds, dask = run(client.get_executor(), gamma)
        rows.append((f"dask LocalCluster ({args.workers})", startup, seconds, len(dask[0].sweep.workers)))
    for other in (pooled, dask):
        if other is not None:
            assert all(np.array_equal(a.omega_bar, b.omega_bar) for a, b in zip(ref, other)), "results differ"
    n = len(gamma) * len(SPECS)
    print(f"# {n} Campbell points ({', '.join(s.label() for s in SPECS)}; gamma step {args.step:g}), "
          f"{os.cpu_count()} cores; results identical")
    print(f"{'executor':<24} {'startup s':>10} {'sweep s':>9} {'per point s':>12} {'workers':>8}")
    for name, startup, seconds, workers in rows:
        print(f"{name:<24} {startup:10.2f} {seconds:9.2f} {seconds / n:12.3f} {workers:8d}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps([dict(zip(("executor", "startup_s", "sweep_s", "workers"), r)) for r in rows],
                                        indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
