"""The hierarchy of models side by side: zero, first-order, full and exact.
=========================================================================

The full run (NS-PIM 21, 41 and 81 nodes; a few minutes)::

    python examples/model_hierarchy.py

Each model of the same beam (``symbeam.model.energies``: no foreshortening; the paper's first-order
coupling; the foreshortening ``wc`` kept in full with linear strains; geometrically exact
kinematics and strains) runs the paper's three spin-up cases (4 rad/s; 20 rad/s with E = 50 GPa;
20 rad/s with E = 20 GPa) and the 50 N m torque case on every mesh. The table gives the peak
tip deflection, the residual vibration after the manoeuvre (amplitude and frequency of tip
u_y), the final tip u_x, the run time, and how far the two finest meshes are apart (the
convergence of each figure); a model whose run fails is reported with the time it reached.
The figure shows tip u_y of every model on the finest mesh.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import matplotlib.pyplot as plt

from symbeam import SimulationError, cases
from symbeam.analysis.modal import measured_frequency
from symbeam.simulation.plotting import save_figure

#: Arguments of the documentation's gallery page: one mesh of 11 nodes instead of 21/41/81.
DOCS_ARGS = ["--nodes", "11"]

MODELS = ("zero", "first-order", "full", "exact")
CASES = ("spinup-slow", "spinup-fast", "large-deformation", "torque-50")


def run_one(case, model: str, nodes: int, t_end: float) -> dict:
    """One model on one mesh: the figures of the table (a failure keeps what was computed)."""
    start = time.perf_counter()
    with warnings.catch_warnings():       # a small-slope model beyond its range: the table shows it
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            res, error = case.run("nspim", nodes, model, t_end=t_end, progress=False), None
        except SimulationError as err:
            res, error = err.partial, f"failed at t = {err.t_fail:.3g} s"
    row = {"case": case.name, "model": model, "nodes": nodes, "error": error,
           "run_s": time.perf_counter() - start, "t_reached": float(res.t[-1])}
    row["peak_uy"] = float(abs(res["tip_uy"]).max())
    row["final_ux"] = float(res["tip_ux"][-1])
    t0, t1 = min(case.window[0], 0.75 * t_end), t_end
    inside = res.window(t0, t1)
    row["amplitude"] = row["frequency_hz"] = None
    if error is None and inside.sum() > 2:
        row["amplitude"] = res.amplitude("tip_uy", t0, t1)
        try:
            row["frequency_hz"] = measured_frequency(res.t[inside], res["tip_uy"][inside]) / (2 * 3.141592653589793)
        except ValueError:                         # fewer than three periods in the window
            pass
    row["result"] = res
    return row


def converged(rows: list[dict], key: str) -> float | None:
    """Relative change of ``key`` between the two finest meshes (None if either is missing)."""
    a, b = (r.get(key) for r in rows[-2:]) if len(rows) > 1 else (None, None)
    return None if a is None or b is None or b == 0 else abs(a - b) / abs(b)


def table(rows: list[dict]) -> str:
    def num(v, fmt):
        width = int(fmt.split(".")[0])
        return f"{'-':>{width}}" if v is None else format(v, fmt)
    head = (f"{'case':<18} {'model':<11} {'nodes':>5} {'peak |u_y| (m)':>14} {'amplitude (m)':>13} "
            f"{'freq (Hz)':>9} {'final u_x (m)':>13} {'run (s)':>7} {'d peak':>7} {'d ampl':>7}  status")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['case']:<18} {r['model']:<11} {r['nodes']:>5} {r['peak_uy']:>14.5f} "
                     f"{num(r['amplitude'], '13.5e')} {num(r['frequency_hz'], '9.4f')} {r['final_ux']:>13.4e} "
                     f"{r['run_s']:>7.2f} {num(r.get('d_peak'), '7.1e')} {num(r.get('d_amplitude'), '7.1e')}  "
                     f"{r['error'] or 'ok'}")
    return "\n".join(lines)


def main(argv=None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--nodes", default="21,41,81", help="NS-PIM meshes, coarse to fine (default 21,41,81)")
    p.add_argument("--cases", default=",".join(CASES), help=f"comma list of cases (default {','.join(CASES)})")
    p.add_argument("--t-end", type=float, help="shorter span for a quick look (default: the cases' 20 s)")
    p.add_argument("--out", default="out", help="folder for the table (text, JSON) and the figure")
    args = p.parse_args(argv)
    meshes = [int(n) for n in args.nodes.split(",")]
    chosen = [cases.get(name) for name in args.cases.split(",")]
    rows, finest = [], {}
    for case in chosen:
        t_end = args.t_end or case.t_end
        print(f"{case.name}: {case.description}; 0-{t_end:g} s", flush=True)
        for model in MODELS:
            runs = [run_one(case, model, n, t_end) for n in meshes]
            runs[-1]["d_peak"], runs[-1]["d_amplitude"] = converged(runs, "peak_uy"), converged(runs, "amplitude")
            finest[case.name, model] = runs[-1]["result"]
            rows.extend(runs)
    text = table(rows)
    note = ("d peak / d ampl: relative change of the peak and of the residual amplitude between the two "
            "finest meshes (NS-PIM converges at order 2: the finest mesh is about a third of that off)")
    print(text + "\n" + note)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "model_hierarchy.txt").write_text(text + "\n" + note + "\n")
    (out / "model_hierarchy.json").write_text(json.dumps([{k: v for k, v in r.items() if k != "result"}
                                                           for r in rows], indent=1))
    fig, axes = plt.subplots(len(chosen), 1, figsize=(7, 2.3 * len(chosen)), squeeze=False)
    for ax, case in zip(axes[:, 0], chosen):
        for model in MODELS:
            res = finest[case.name, model]
            ax.plot(res.t, res["tip_uy"], lw=1.0, label=model)
        ax.set(title=f"{case.description}, NS-PIM {meshes[-1]} nodes", xlabel="t (s)", ylabel="tip u_y (m)")
        ax.title.set_fontsize(8)
        ax.grid(True, alpha=0.3)
        span = 1.6 * max(abs(finest[case.name, "exact"]["tip_uy"]).max(), 1e-3)   # runaways leave the frame
        ax.set_ylim(-span, span)
    axes[0, 0].legend(fontsize=7, ncol=4)
    save_figure(fig, out / "model_hierarchy.png")
    print(f"wrote {out / 'model_hierarchy.txt'}, {out / 'model_hierarchy.json'}, {out / 'model_hierarchy.png'}")
    return rows


if __name__ == "__main__":
    main()
