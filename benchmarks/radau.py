"""The Radau IIA integrator in C against IDAS, in the library and as a plain-C program (run by hand).

Part 1, the library (``simulate(..., compiled=True)``, one process, runs interleaved, best of
``--repeats``): for case A (4 rad/s spin-up, 20 s) and case B (20 rad/s, E = 50 GPa) on FEM 8
exact, IDAS at the default tolerances and radau at the default tolerances and looser ones:
``simulate_s``, ``integrate_s`` (the integration alone), steps, time per step, and the errors
of u_y(5 s), of the peak tip deflection and of the residual amplitude (15-20 s), against a
converged reference (FEM 32 exact at rtol 1e-10: the spatial error of FEM 8 is in it) and
against the same model at rtol 1e-10 (the integrator's error alone).

Part 2, the plain-C program of ``generated/`` (``main.c`` and the integrator) for NS-PIM 21 and
FEM 10 (``symbeam codegen --integrator`` into a temporary folder), built with the system
compiler (``-O1`` model units, ``-O2`` integrator and driver) in double and in float: the run's
time (as it reports, best of ``--repeats``; and the process's wall time) against the library's
compiled IDAS run in the same session, and the largest difference of ``tip_uy`` and ``tip_ux``
from the library's run at every printed time (0.1 s), and from the tight run. Float at the
default tolerances is stopped after ``--float-timeout`` seconds (its step collapses).

Prints tables and writes ``benchmarks/results_radau.json``.

    python benchmarks/radau.py                  # about 3 minutes on two shared cores
    python benchmarks/radau.py --repeats 5 --skip-program
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from symbeam import HubBeamModel, cases, simulate
from symbeam.codegen.generate import find_compiler

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
TIGHT = dict(rtol=1e-10, atol=1e-12)


def metrics(res, ref) -> dict:
    i5 = int(np.argmin(abs(ref.t - 5.0)))
    amp = lambda r: r.amplitude("tip_uy", 15, 20)
    return {"u5": float(abs(res["tip_uy"][i5] - ref["tip_uy"][i5])),
            "peak": float(abs(res["tip_uy"].min() - ref["tip_uy"].min())),
            "amplitude_rel": float(abs(amp(res) - amp(ref)) / amp(ref)),
            "max": float(np.abs(res["tip_uy"] - ref["tip_uy"]).max())}


def library_part(repeats: int) -> list[dict]:
    runs = [("idas", 1e-6, 1e-8), ("radau", 1e-6, 1e-8), ("radau", 1e-5, 1e-7), ("radau", 1e-4, 1e-6)]
    rows = []
    for name in ("spinup-slow", "spinup-fast"):
        case = cases.get(name)
        model = HubBeamModel.build("fem", 8, case.beam)
        kw = dict(t_end=20.0, dt=0.01, compiled=True, progress=False)
        converged = simulate(HubBeamModel.build("fem", 32, case.beam), case.drive, **kw, **TIGHT)
        own = simulate(model, case.drive, **kw, **TIGHT)
        best = {}
        for _ in range(repeats + 1):                  # the first round compiles and warms up
            for solver, rtol, atol in runs:
                res = simulate(model, case.drive, solver=solver, rtol=rtol, atol=atol, **kw)
                key = (solver, rtol)
                if key not in best or res.meta["integrate_s"] < best[key].meta["integrate_s"]:
                    best[key] = res
        for (solver, rtol), res in best.items():
            row = {"case": name, "model": "fem 8 exact", "solver": solver, "rtol": rtol,
                   "simulate_s": res.meta["simulate_s"], "integrate_s": res.meta["integrate_s"],
                   "steps": res.meta["steps"], "us_per_step": 1e6 * res.meta["integrate_s"] / res.meta["steps"],
                   "error_converged": metrics(res, converged), "error_integrator": metrics(res, own)}
            rows.append(row)
            e, o = row["error_converged"], row["error_integrator"]
            print(f"{name:12s} {solver:6s} rtol {rtol:<6g} simulate {row['simulate_s']:.4f} s, integrate "
                  f"{row['integrate_s']:.4f} s, {row['steps']:5d} steps ({row['us_per_step']:5.1f} us) | vs converged: "
                  f"u5 {e['u5']:.1e} peak {e['peak']:.1e} amp {e['amplitude_rel']:.1e} | integrator alone: peak "
                  f"{o['peak']:.1e} max {o['max']:.1e}", flush=True)
    return rows


def build_program(folder: Path, basis: str, size: int, float_build: bool) -> Path:
    name = folder.name
    cc = find_compiler()
    defs = ["-DSYMBEAM_FLOAT", "-Dcasadi_real=float"] if float_build else []
    objs = []
    for unit, opt in ((f"{name}_dae.c", "-O1"), (f"{name}_jac.c", "-O1"), ("symbeam_radau.c", "-O2")):
        obj = folder / (unit[:-2] + ("_f" if float_build else "") + ".o")
        subprocess.run([cc, opt, *(defs if "radau" not in unit else defs[:1]), "-c", str(folder / unit), "-o", str(obj)],
                       check=True)
        objs.append(str(obj))
    exe = folder.parent / ("spinup_" + name + ("_float" if float_build else ""))
    subprocess.run([cc, "-O2", *defs[:1], f"-I{folder}", f'-DMODEL_HEADER="{name}_radau.h"', str(ROOT / "generated" / "main.c"),
                    *objs, "-lm", "-o", str(exe)], check=True)
    return exe


def run_program(exe: Path, args: list[str], timeout: float):
    start = time.perf_counter()
    try:
        out = subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, None, None, f"did not finish in {timeout:g} s"
    wall = time.perf_counter() - start
    rows = np.array([[float(v) for v in ln.split()] for ln in out.stdout.splitlines() if not ln.startswith("#")])
    run_s = float(out.stderr.split(" in ")[1].split(" s")[0]) if " in " in out.stderr else None
    return rows, run_s, wall, (out.stderr.strip().splitlines() or [""])[-1] if out.returncode else "ok"


def program_part(repeats: int, float_timeout: float) -> list[dict]:
    rows = []
    case = cases.get("spinup-slow")
    for basis, size, label in (("nspim", 21, "nspim21"), ("fem", 10, "fem10")):
        model = HubBeamModel.build(basis, size, case.beam)
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp) / label
            subprocess.run([sys.executable, "-m", "symbeam.cli", "codegen", "--basis", basis,
                            "--nodes" if basis == "nspim" else "--elements", str(size), "--integrator", "--out", str(folder)],
                           check=True, capture_output=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
            exe, exe_f = build_program(folder, basis, size, False), build_program(folder, basis, size, True)
            kw = dict(t_end=20.0, dt=0.1, compiled=True, progress=False)
            tight = simulate(model, case.drive, **kw, **TIGHT)
            lib_idas, lib_radau, prog = [], [], []
            for _ in range(repeats):                      # interleaved, the same load on each
                lib_idas.append(simulate(model, case.drive, **kw))
                lib_radau.append(simulate(model, case.drive, solver="radau", **kw))
                prog.append(run_program(exe, ["20"], 60.0))
            idas = min(lib_idas, key=lambda r: r.meta["simulate_s"])
            radau = min(lib_radau, key=lambda r: r.meta["simulate_s"])
            out, run_s, wall = prog[0][0], min(p[1] for p in prog), min(p[2] for p in prog)
            floats = {}
            for tol in (["rtol=1e-3", "atol=1e-5"], []):
                got, f_run, f_wall, status = run_program(exe_f, ["20", *tol], float_timeout)
                same, d_run, _, _ = run_program(exe, ["20", *tol], 60.0)
                floats[" ".join(tol) or "default"] = {
                    "status": status, "run_s": f_run, "double_run_s": d_run,
                    "max_vs_double_same_tolerance": None if got is None else float(np.abs(got[:, 1] - same[:len(got), 1]).max()),
                    "max_vs_tight": None if got is None else float(np.abs(got[:, 1] - tight["tip_uy"][:len(got)]).max())}
            row = {"model": f"{basis} {size} exact", "program_run_s": run_s, "program_wall_s": wall,
                   "library_idas_simulate_s": idas.meta["simulate_s"], "library_idas_integrate_s": idas.meta["integrate_s"],
                   "library_radau_simulate_s": radau.meta["simulate_s"], "program_over_idas": run_s / idas.meta["simulate_s"],
                   "max_vs_library_idas": {c: float(np.abs(out[:, k] - idas[c]).max()) for k, c in ((1, "tip_uy"), (2, "tip_ux"))},
                   "max_vs_library_radau": float(np.abs(out[:, 1] - radau["tip_uy"]).max()),
                   "max_vs_tight": float(np.abs(out[:, 1] - tight["tip_uy"]).max()),
                   "library_idas_vs_tight": float(np.abs(idas["tip_uy"] - tight["tip_uy"]).max()), "float": floats}
            rows.append(row)
            print(f"{row['model']:16s} program {run_s:.4f} s (wall {wall:.4f} s) | library IDAS {idas.meta['simulate_s']:.4f} s "
                  f"(integration {idas.meta['integrate_s']:.4f} s), radau {radau.meta['simulate_s']:.4f} s | program/IDAS "
                  f"{row['program_over_idas']:.2f} | max |program - IDAS| u_y {row['max_vs_library_idas']['tip_uy']:.1e} "
                  f"u_x {row['max_vs_library_idas']['tip_ux']:.1e}, - radau {row['max_vs_library_radau']:.1e}, - tight "
                  f"{row['max_vs_tight']:.1e} (IDAS - tight {row['library_idas_vs_tight']:.1e})", flush=True)
            for tol, f in floats.items():
                print(f"    float, {tol:20s}: {f['status']}, run {f['run_s']} s (double {f['double_run_s']} s), max vs double "
                      f"{f['max_vs_double_same_tolerance']}, vs tight {f['max_vs_tight']}", flush=True)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--float-timeout", type=float, default=20.0)
    ap.add_argument("--skip-library", action="store_true")
    ap.add_argument("--skip-program", action="store_true")
    ap.add_argument("--json", type=Path, default=HERE / "results_radau.json")
    args = ap.parse_args(argv)
    meta = {"machine": platform.processor() or platform.machine(), "cores": os.cpu_count(),
            "load_before": os.getloadavg(), "compiler": find_compiler(), "date": time.strftime("%Y-%m-%d %H:%M")}
    result = {"meta": meta}
    if not args.skip_library:
        result["library"] = library_part(args.repeats)
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    if not args.skip_program:
        result["program"] = program_part(args.repeats, args.float_timeout)
    meta["load_after"] = os.getloadavg()
    args.json.write_text(json.dumps(result, indent=1) + "\n")
    print(f"load {meta['load_before']} -> {meta['load_after']}; wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
