"""Vibration control of the exact model: the optimised slews of the Wu-Haug beam and of the
structures users bring (payloads, a tip body, two beams on a free hub) against the sine torque
and the input shapers, robust profiles against the nominal ones, and an LQR slew.

Every row runs ``symbeam optimize`` in a fresh process with the command line's defaults (the
exact model; the reduction corrected by it) and reads its JSON; the optimisation's wall time is
the solve's (set-up, IPOPT and the model's simulations, the verification left out) and the
whole command's. Prints the tables and writes ``benchmarks/results_control.json`` and the
figures of the guide's "Vibration control" page (``docs/_static/control_*.png``)::

    python benchmarks/control.py                     # both slews on NS-PIM 21 and FEM 10, robust, LQR
    python benchmarks/control.py --cases 4.49 --bases nspim:21 --no-robust --no-lqr
    python benchmarks/control.py --cases "" --structures payload,body --no-robust --no-lqr
    python benchmarks/control.py --only robust       # the robust table alone, into the committed results

The robust table: both slews on NS-PIM 11 with ``--robust E=0.9:1.1:COUNT`` for each of
:data:`ROBUST_COUNTS`, the robust and the nominal optimum checked at :data:`ROBUST_POINTS`
stiffnesses across the range; a run that ends at IPOPT's limit (exit 1) is a row too.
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

HERE = Path(__file__).resolve().parent
STATIC = HERE.parent / "docs" / "_static"
#: The two slews of the paper's beam: (angle, time, torque bound).
SLEWS = {"4.49": (4.49, 10.0, 10.0), "1": (1.0, 3.0, 40.0)}
#: Slews of the structures users bring (the guide's "Structures"), each on the command line's
#: beam (NS-PIM 11 nodes, exact): name -> (what, the command's arguments).
STRUCTURES = {
    "payload": ("0.5 kg at the tip", ["--tip-mass", "0.5", "--angle", "1", "--time", "6", "--tau-max", "20"]),
    "heavy": ("1 kg at the tip", ["--tip-mass", "1.0", "--angle", "1", "--time", "6", "--tau-max", "20"]),
    "body": ("1 kg, 0.02 kg m^2, 0.1 m beyond", ["--tip-mass", "1.0", "--tip-inertia", "0.02", "--tip-offset", "0.1",
                                                "--angle", "1", "--time", "6", "--tau-max", "20"]),
    "two beams": ("two beams on a free hub", ["--structure", "@two", "--angle", "1", "--time", "6", "--tau-max", "40"]),
}
#: The two beams' structure: the beam with a payload, a 6 m beam with a body opposite it.
TWO_BEAMS = """[hub]
inertia = 5.0
[[beam]]
angle = 0.0
tip_mass = 0.5
[[beam]]
angle = 3.141592653589793
length = 6.0
tip_mass = 0.2
tip_inertia = 0.01
"""
SIZE_FLAG = {"nspim": "--nodes", "fem": "--nodes", "amm": "--nodes"}
#: Copies of the robust table's slews, and the stiffnesses each robust torque is checked at.
ROBUST_COUNTS = (3, 5)
ROBUST_POINTS = 9


def optimize(args: list[str], tmp: Path, name: str, exits: tuple = (0,)) -> dict:
    """``symbeam optimize ARGS --json ... --plot ...`` in a fresh process: its JSON, with the
    command's wall time and exit status (one of ``exits``, else the benchmark stops)."""
    out, png = tmp / f"{name}.json", tmp / f"{name}.png"
    start = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "symbeam.cli", "optimize", *args, "--json", str(out),
                        "--plot", str(png), "--quiet"], capture_output=True, text=True)
    wall = time.perf_counter() - start
    if p.returncode not in exits:
        raise SystemExit(f"symbeam optimize {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()}")
    data = json.loads(out.read_text())
    data["command_s"], data["stdout"], data["png"], data["exit"] = wall, p.stdout, str(png), p.returncode
    return data


def row(case: str, basis: str, size: int, d: dict, structure: str = "bare beam") -> dict:
    base = d["baselines"]
    solve_s = d["build_s"] + d["solve_s"] + d["simulate_s"]
    return {"slew": case, "structure": structure, "basis": basis, "size": size, "residual_m": d["residual_amplitude"],
            "sine_m": base["sine"]["residual_amplitude"], "reduction": d["reduction"],
            "zv_m": base["zv"].get("residual_amplitude"), "zvd_m": base["zvd"].get("residual_amplitude"),
            "ei_m": base["ei"].get("residual_amplitude"), "limits": d.get("limits"),
            "peak_torque": d["peak_torque"], "zvd_peak_torque": base["zvd"]["peak_torque"],
            "passes": len(d["passes"]), "ipopt_iterations": d["iterations"], "optimise_s": solve_s,
            "ipopt_s": d["solve_s"], "model_simulations_s": d["simulate_s"], "command_s": d["command_s"],
            "status": d["status"]}


def robust_rows(tmp: Path, figure: bool = True) -> list[dict]:
    """The robust table: each slew of :data:`SLEWS` with each count of :data:`ROBUST_COUNTS`
    (NS-PIM 11); the residuals of the robust torque at the nominal stiffness and at its worst
    over the range, beside the nominal optimum's worst and the sine torque's. ``figure``: the
    slow slew's five copies draw the guide's figure."""
    rows = []
    for case, (angle, T, tau) in SLEWS.items():
        for count in ROBUST_COUNTS:
            drawn = figure and (case, count) == ("4.49", 5)
            plot = ["--robust-plot", str(STATIC / "control_robust.png")] if drawn else []
            d = optimize(["--angle", str(angle), "--time", str(T), "--tau-max", str(tau), "--basis", "nspim",
                          "--nodes", "11", "--robust", f"E=0.9:1.1:{count}", "--robust-points", str(ROBUST_POINTS),
                          "--baselines", "sine", *plot], tmp, f"robust_{case}_{count}", exits=(0, 1))
            rb = d["robust"]
            rows.append({"slew": f"{angle:g} rad in {T:g} s, {tau:g} N m", "copies": count,
                         "points": len(rb["factors"]), "nominal_m": d["residual_amplitude"],
                         "sine_m": d["baselines"]["sine"]["residual_amplitude"], "worst_m": rb["worst"]["robust"],
                         "nominal_optimum_worst_m": rb["worst"]["nominal"], "ratio": rb["ratio"],
                         "passes": len(d["passes"]), "ipopt_iterations": d["iterations"], "ipopt_s": d["solve_s"],
                         "optimise_s": d["build_s"] + d["solve_s"] + d["simulate_s"], "command_s": d["command_s"],
                         "added": rb.get("added", []), "status": d["status"], "exit": d["exit"]})
            r = rows[-1]
            print(f"robust {r['slew']}, {count} copies: nominal {r['nominal_m']:.2e} m (sine {r['sine_m']:.2e}), "
                  f"worst {r['worst_m']:.2e} m (nominal optimum {r['nominal_optimum_worst_m']:.2e}, ratio "
                  f"{r['ratio']:.3f}, added {r['added']}); "
                  f"IPOPT {r['ipopt_s']:.1f} s, command {r['command_s']:.1f} s, exit {r['exit']}",
                  flush=True)
    return rows


def lqr_row(nodes: int) -> dict:
    """An LQR slew (4.49 rad, tracking the rigid minimum-jerk reference with its feed-forward,
    saturated at 10 N m) on the exact NS-PIM model: settling of the tip vibration."""
    import numpy as np

    from symbeam import HubBeamModel, simulate
    from symbeam.control.feedback import FeedbackTorque, lqr
    from symbeam.control.optimize import rigid_inertia
    model = HubBeamModel.build("nspim", nodes)
    J, dth, T = rigid_inertia(model), 4.49, 10.0
    K, closed = lqr(model, q_angle=1e4, q_vibration=1e3, r=1.0)
    s = lambda t: t / T                  # the rigid minimum-jerk motion: no torque step at either end
    ref = lambda t: dth * ((10 * s(t) ** 3 - 15 * s(t) ** 4 + 6 * s(t) ** 5) * (t < T) + (t >= T))
    ff = lambda t: J * dth / T**2 * (60 * s(t) - 180 * s(t) ** 2 + 120 * s(t) ** 3) * (t < T)
    start = time.perf_counter()
    res = simulate(model, FeedbackTorque(tuple(K), reference=ref, feedforward=ff, tau_max=10.0),
                   t_end=20.0, dt=0.01, progress=False)
    return {"nodes": nodes, "simulate_s": time.perf_counter() - start, "final_angle": float(res["theta"][-1]),
            "residual_m": res.amplitude("tip_uy", 10, 20), "peak_torque": float(np.abs(res["torque"]).max()),
            "slowest_closed_loop_pole": float(np.max(closed.real[np.abs(closed) < 100]))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    ap.add_argument("--cases", default="4.49,1", help="slews: 4.49 (rad in 10 s, 10 N m) and/or 1 (in 3 s, 40 N m)")
    ap.add_argument("--bases", default="nspim:21,fem:10", help="BASIS:SIZE list")
    ap.add_argument("--structures", default=",".join(STRUCTURES), help=f"slews of {', '.join(STRUCTURES)} ('' none)")
    ap.add_argument("--no-robust", action="store_true")
    ap.add_argument("--no-lqr", action="store_true")
    ap.add_argument("--out", type=Path, default=HERE / "results_control.json")
    ap.add_argument("--only", choices=("robust",), default=None,
                    help="run only this table and replace it in --out (the other results kept)")
    args = ap.parse_args()
    load = os.getloadavg()[0]
    if args.only == "robust":
        with tempfile.TemporaryDirectory() as tmp:
            rows = robust_rows(Path(tmp), figure=False)
        result = json.loads(args.out.read_text()) if args.out.exists() else {}
        result["robust"] = {"load_at_start": load, "rows": rows}
        args.out.write_text(json.dumps(result, indent=1))
        print(f"wrote {args.out}")
        return
    rows, robust = [], None
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for case in filter(None, args.cases.split(",")):
            angle, T, tau = SLEWS[case]
            for spec in args.bases.split(","):
                basis, size = spec.split(":")
                d = optimize(["--angle", str(angle), "--time", str(T), "--tau-max", str(tau), "--basis", basis,
                              "--nodes", size], tmp, f"{case}_{basis}{size}")
                r = row(case, basis, int(size), d)
                rows.append(r)
                print(f"{case:>5} rad {basis:>5} {size:>3}: residual {r['residual_m']:.3e} m, sine {r['sine_m']:.3e} m "
                      f"({r['reduction']:.0f}x), ZV {r['zv_m']:.2e}, ZVD {r['zvd_m']:.2e}, EI {r['ei_m']:.2e}; "
                      f"optimise {r['optimise_s']:.1f} s ({r['passes']} passes, {r['ipopt_iterations']} IPOPT "
                      f"iterations), command {r['command_s']:.1f} s", flush=True)
                if case == "4.49" and basis == "nspim":
                    STATIC.mkdir(exist_ok=True)
                    Path(d["png"]).replace(STATIC / "control_slew.png")
        (tmp / "two.toml").write_text(TWO_BEAMS)
        for name in filter(None, args.structures.split(",")):
            what, extra = STRUCTURES[name]
            d = optimize([str(tmp / "two.toml") if a == "@two" else a for a in extra], tmp, name.replace(" ", "_"))
            r = row(f"{extra[extra.index('--angle') + 1]} rad in {extra[extra.index('--time') + 1]} s, "
                    f"{extra[extra.index('--tau-max') + 1]} N m", "nspim", 11, d, what)
            rows.append(r)
            show = lambda v: f"{v:.2e}" if v is not None else "n/f"
            print(f"{what:>32}: residual {r['residual_m']:.3e} m, sine {r['sine_m']:.3e} m ({r['reduction']:.0f}x), "
                  f"ZV {show(r['zv_m'])}, ZVD {show(r['zvd_m'])}, EI {show(r['ei_m'])}; optimise {r['optimise_s']:.1f} s "
                  f"({r['passes']} passes), command {r['command_s']:.1f} s", flush=True)
        if not args.no_robust:
            robust = {"load_at_start": os.getloadavg()[0], "rows": robust_rows(tmp)}
    lqr = None if args.no_lqr else lqr_row(21)
    if lqr:
        print(f"LQR slew 4.49 rad, NS-PIM 21: final angle {lqr['final_angle']:.6f} rad, residual {lqr['residual_m']:.3e} m "
              f"over 10-20 s, peak torque {lqr['peak_torque']:.3f} N m, {lqr['simulate_s']:.1f} s", flush=True)
    result = {"machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
              "load_at_start": load, "python": platform.python_version(), "rows": rows, "robust": robust, "lqr": lqr}
    args.out.write_text(json.dumps(result, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
