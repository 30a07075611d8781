"""Large meshes: a 0.1 s spin-up of the Wu-Haug beam (4 rad/s in 15 s) on NS-PIM and FEM with
hundreds to thousands of nodes/elements; wall time and its phases (the DAE, the consistent
start with its checks, the construction of the integrator, the integration, the readout;
*set-up* is the run without the integration), integrator steps and peak memory.

Each row runs in a fresh process (its peak resident memory is its own). Prints a table and
writes ``benchmarks/results_large.json``::

    python benchmarks/large.py                       # NS-PIM and FEM at 500, 1000, 2000, exact
    python benchmarks/large.py --sizes 2000 --models exact,full
    python benchmarks/large.py --sizes 1000 --bases nspim --compiled   # compiled, Radau IIA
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


#: The phases of a run timed by ``one`` (the function of each, wrapped for the run).
PHASES = {"dae_s": ("symbeam.simulate", "system"), "start_s": ("symbeam.simulate", "initial_algebraic"),
          "integrator_s": ("casadi", "integrator"), "radau_s": ("symbeam.simulation.radau", "Radau"),
          "integrate_s": ("symbeam.simulation.integrate", "evaluate"),
          "readout_s": ("symbeam.simulate", "collect")}


def one(basis: str, size: int, coupling: str, compiled: bool = False) -> dict:
    """One row, in this process: the derivation (``build_s``), then the run (``simulate_s``) and
    its phases: the DAE, the consistent start with the checks of the mass matrix, CasADi's
    construction of the integrator (its Newton matrix's Jacobian by AD), the integration, the
    readout; ``setup_s`` is the run without the integration. ``compiled``: on the compiled model
    (its library built beforehand by another process, as a user's earlier session leaves it
    cached), by its default solver, Radau IIA, whose integration is ``meta["integrate_s"]`` less
    the construction of its :class:`~symbeam.simulation.radau.Radau` (the sparse LU's symbolic analysis,
    set-up as IDAS's construction is)."""
    import importlib

    from symbeam import Beam, HubBeamModel, SpinUp, simulate

    phases = dict.fromkeys(PHASES, 0.0)

    def timed(name, f):
        def wrapper(*args, **kwargs):
            began = time.perf_counter()
            try:
                return f(*args, **kwargs)
            finally:
                phases[name] += time.perf_counter() - began
        return wrapper

    for name, (module, attr) in PHASES.items():
        mod = importlib.import_module(module)
        setattr(mod, attr, timed(name, getattr(mod, attr)))
    start = time.perf_counter()
    model = HubBeamModel.build(basis, size, Beam.named("wu-haug"), coupling)
    built = time.perf_counter()
    res = simulate(model, SpinUp(4.0, 15.0), t_end=0.1, dt=0.01, progress=False, compiled=compiled)
    done = time.perf_counter()
    radau_s = phases.pop("radau_s")
    if res.meta["solver"] == "radau":      # its construction (the sparse LU's symbolic analysis) is set-up
        phases["integrator_s"] = radau_s
        phases["integrate_s"] = res.meta["integrate_s"] - radau_s
    return {"basis": basis, "size": size, "model": coupling, "dofs": model.dofs, "solver": res.meta["solver"],
            "compiled": res.meta["compiled"], "codegen_s": res.meta["codegen_s"],
            "build_s": built - start, "simulate_s": done - built, "steps": res.meta["steps"], **phases,
            "setup_s": done - built - phases["integrate_s"],
            "tip_uy_m": float(res["tip_uy"][-1]),
            "peak_rss_gib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bases", default="nspim,fem")
    p.add_argument("--sizes", type=int, nargs="+", default=[500, 1000, 2000])
    p.add_argument("--models", default="exact")
    p.add_argument("--timeout", type=float, default=1800.0, help="seconds a row may take")
    p.add_argument("--json", default=str(Path(__file__).with_name("results_large.json")))
    p.add_argument("--compiled", action="store_true",
                   help="on the compiled model (built first by a separate run), by its default solver (Radau IIA)")
    p.add_argument("--row", nargs=3, help=argparse.SUPPRESS)       # basis size model: one row, JSON out
    args = p.parse_args()
    if args.row:
        print(json.dumps(one(args.row[0], int(args.row[1]), args.row[2], args.compiled)))
        return
    head = (f"{'basis':<6}{'model':>12}{'size':>6}{'DOFs':>6}{'build':>8}{'simulate':>10}{'DAE':>7}{'start':>7}"
            f"{'integr.':>8}{'run':>7}{'readout':>8}{'set-up':>8}{'steps':>7}{'peak GiB':>10}")
    print(head + "\n" + "-" * len(head), flush=True)
    rows = []
    for coupling in args.models.split(","):
        for basis in args.bases.split(","):
            for size in args.sizes:
                cmd = [sys.executable, __file__, "--row", basis, str(size), coupling] + ["--compiled"] * args.compiled
                try:
                    codegen = None
                    if args.compiled:                 # the library built and cached by one run, timed by the next
                        out = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout, check=True)
                        codegen = json.loads(out.stdout.strip().splitlines()[-1])["codegen_s"]
                    out = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout, check=True)
                    row = json.loads(out.stdout.strip().splitlines()[-1])
                    row["codegen_s"] = codegen if codegen is not None else row["codegen_s"]
                except subprocess.TimeoutExpired:
                    row = {"basis": basis, "size": size, "model": coupling, "error": f"over {args.timeout:g} s"}
                except subprocess.CalledProcessError as err:
                    row = {"basis": basis, "size": size, "model": coupling,
                           "error": (err.stderr.strip().splitlines() or ["failed"])[-1]}
                rows.append(row)
                if "error" in row:
                    print(f"{basis:<6}{coupling:>12}{size:>6}  {row['error']}", flush=True)
                else:
                    print(f"{basis:<6}{coupling:>12}{size:>6}{row['dofs']:>6}{row['build_s']:>8.2f}"
                          f"{row['simulate_s']:>10.2f}{row['dae_s']:>7.2f}{row['start_s']:>7.2f}{row['integrator_s']:>8.2f}"
                          f"{row['integrate_s']:>7.2f}{row['readout_s']:>8.2f}{row['setup_s']:>8.2f}{row['steps']:>7}"
                          f"{row['peak_rss_gib']:>10.2f}", flush=True)
    machine = {"platform": platform.platform(), "processor": platform.processor(), "python": platform.python_version(),
               "casadi": ca.__version__}
    Path(args.json).write_text(json.dumps({"case": "spin-up 4 rad/s in 15 s, 0-0.1 s, dt 0.01", "machine": machine,
                                           "rows": rows}, indent=1) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
