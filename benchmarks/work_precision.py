"""Work-precision of symbeam's solvers and of a peer code on the paper's spin-ups, run by hand.

Cases A (``spinup-slow``: 4 rad/s in 15 s, 0-20 s) and B (``spinup-fast``: 20 rad/s, E = 50 GPa).
Every symbeam run is FEM 8 elements, exact model, compiled, output every 0.01 s, for each solver
(and CasADi option) and tolerance; its time is ``meta["simulate_s"]`` of the best of
``--repeats`` runs after a first one (the library and the integrator built). The peer is
Exudyn (``pip install exudyn``; skipped where it is not installed): ANCF cable elements
(``ObjectANCFCable2D``) clamped to a rigid hub whose angle is prescribed, generalized-alpha
(spectral radius 0.9, its default), fixed steps ``h``, sensors every 0.01 s; its time is that
of ``SolveDynamic``, the best of ``--repeats``. Its Newton tolerances are relative 1e-8 and
absolute 1e-7 (at its default absolute 1e-10 the first steps, from rest, never converge and
the step is cut down to 1e-5 s: 140,000 steps instead of 2,000, the same answer; 1e-7 and
1e-8 differ by 3e-6 m in the peak).

Errors against a converged reference: FEM ``--ref-elements`` (32) exact at rtol 1e-10 (atol
1e-12, floors as ``speed.py``'s references); its own error is estimated by the same run on
half the elements (printed, and in the JSON), and, with Exudyn, it is compared with ANCF
``--ref-elements`` at h = ``--peer-ref-h``. The measures: the peak tip deflection
``max |u_y|`` over the output times, ``u_y`` at 5 s, and the residual amplitude
``(max - min) / 2`` of ``u_y`` over 15-20 s (``--references`` reuses an earlier run's:
case B's FEM 32 takes IDAS minutes at rtol 1e-10). A run that takes more than ``--cap`` seconds is
stopped (as Ctrl-C would) and reported as such. Prints tables, writes
``benchmarks/results_work_precision.json`` and the figure ``docs/_static/work_precision.png``::

    python benchmarks/work_precision.py                  # both cases, every solver, the peer
    python benchmarks/work_precision.py --cases A --no-peer --repeats 1
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import signal
import threading
import time
from pathlib import Path

import numpy as np

from symbeam import HubBeamModel, cases
from symbeam.assembly.dae import system
from symbeam.errors import Interrupted, SimulationError
from symbeam.simulation.simulate import SOLVERS

HERE = Path(__file__).resolve().parent
CASES = {"A": "spinup-slow", "B": "spinup-fast"}
MEASURES = ("peak", "tip5", "amplitude")
TOLERANCES = ((1e-4, 1e-6), (1e-5, 1e-7), (1e-6, 1e-8), (1e-7, 1e-9), (1e-8, 1e-10))
#: symbeam's solvers and CasADi options: label, solver, options, tolerances (rtol, atol)
VARIANTS = [("IDAS BDF2 (VM default)", "idas", {}, TOLERANCES),
            ("IDAS BDF2, dense QR", "idas", {"linear_solver": "qr"}, TOLERANCES[2:3]),
            ("IDAS BDF2, nonlin_conv_coeff 0.1", "idas", {"nonlin_conv_coeff": 0.1}, TOLERANCES[2:3]),
            ("IDAS BDF3", "idas", {"max_order": 3}, TOLERANCES[2:3]),
            ("IDAS BDF5", "idas", {"max_order": 5}, TOLERANCES[2:3]),
            ("CVODES BDF2", "cvodes", {}, TOLERANCES[1:4]),
            ("CVODES BDF5", "cvodes", {"max_order": 5}, TOLERANCES[2:3]),
            ("CVODES BDF2, Jacobian kept", "cvodes", {"always_recalculate_jacobian": False}, TOLERANCES[2:3])]
VARIANTS += [("Radau IIA (compiled default)", "radau", {}, TOLERANCES)] if "radau" in SOLVERS else []
PEER_STEPS = {8: (0.04, 0.02, 0.01, 0.005, 0.0025), 16: (0.01, 0.005)}


def measures(t: np.ndarray, uy: np.ndarray) -> dict:
    window = t >= 15.0 - 1e-9
    return {"peak": float(np.abs(uy).max()), "tip5": float(np.interp(5.0, t, uy)),
            "amplitude": float((uy[window].max() - uy[window].min()) / 2)}


def errors(m: dict, ref: dict) -> dict:
    return {k: abs(m[k] - ref[k]) for k in MEASURES}


class Capped:
    """Stops the code inside after ``seconds`` with a SIGINT (symbeam keeps what it computed)."""

    def __init__(self, seconds: float):
        self.timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))

    def __enter__(self):
        self.timer.start()

    def __exit__(self, *exc):
        self.timer.cancel()


def reference(case, elements: int) -> tuple[dict, dict]:
    """The tight run of FEM ``elements`` exact; its measures and how it was obtained."""
    model = HubBeamModel.build("fem", elements, case.beam, "exact")
    s = system(model, case.drive)
    n = model.n
    atol = np.full(s.n_x, 1e-12)
    atol[n:2 * n - 1] = 1e-10                    # the floors of speed.py's references
    start = time.perf_counter()
    res = case.run(model, rtol=1e-10, atol=1e-12, compiled=True, progress=False,
                   options={"abstolv": list(atol) + [1e-6] * s.n_z, "max_num_steps": 10**6})
    return measures(res.t, res["tip_uy"]), {"elements": elements, "steps": res.meta["steps"],
                                             "seconds": time.perf_counter() - start}


def symbeam_row(case, model, label, solver, options, rtol, atol, repeats, cap) -> dict:
    row = {"code": "symbeam", "method": label, "solver": solver, "options": options, "rtol": rtol, "atol": atol,
           "model": "FEM 8 exact, compiled"}
    kw = dict(solver=solver, rtol=rtol, atol=atol, compiled=True, progress=False, options=options)
    runs = []
    for _ in range(1 + repeats):
        try:
            with Capped(cap):
                runs.append(case.run(model, **kw))
        except (SimulationError, Interrupted) as err:
            stopped = "stopped after" if isinstance(err, Interrupted) else "failed:"
            row["error"] = (f"{stopped} {cap:g} s at t = {err.partial.t[-1]:.3g} s" if isinstance(err, Interrupted)
                            else f"{stopped} {getattr(err, 'reason', err)}")
            return row
    best = min(runs[1:] or runs, key=lambda r: r.meta["simulate_s"])
    row.update(seconds=best.meta["simulate_s"], steps=best.meta["steps"], measures=measures(best.t, best["tip_uy"]))
    return row


def exudyn_run(beam, drive, elements: int, h: float, t_end: float = 20.0) -> tuple[float, np.ndarray, np.ndarray]:
    """The peer: seconds of ``SolveDynamic``, output times and tip ``u_y`` in the hub's frame."""
    import exudyn as exu
    from exudyn.itemInterface import (GenericJoint, MarkerBodyRigid, MarkerNodeCoordinate, MarkerNodeRigid,
                                      NodePoint2DSlope1, NodePointGround, ObjectANCFCable2D, ObjectConnectorCoordinate,
                                      ObjectGround, RevoluteJoint2D, SensorNode)
    from exudyn.utilities import InertiaCuboid
    omega0, ts = drive.omega0, drive.ts

    def theta(t):                                # the spin-up law, integrated
        if t <= ts:
            return omega0 / ts * (t * t / 2 + (ts / (2 * math.pi)) ** 2 * (math.cos(2 * math.pi * t / ts) - 1))
        return omega0 * ts / 2 + omega0 * (t - ts)

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    a, le = beam.hub_radius, beam.length / elements
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[a + i * le, 0, 1, 0])) for i in range(elements + 1)]
    for i in range(elements):
        mbs.AddObject(ObjectANCFCable2D(length=le, massPerLength=beam.rho * beam.S, bendingStiffness=beam.E * beam.I,
                                        axialStiffness=beam.E * beam.S, nodeNumbers=[nodes[i], nodes[i + 1]]))
    ground = mbs.AddObject(ObjectGround(referencePosition=[0, 0, 0]))
    hub = mbs.CreateRigidBody(referencePosition=[0, 0, 0], inertia=InertiaCuboid(1000, [0.1, 0.1, 0.1]),
                              create2D=True, returnDict=True)
    rim = mbs.AddMarker(MarkerBodyRigid(bodyNumber=hub["bodyNumber"], localPosition=[a, 0, 0]))
    mbs.AddObject(GenericJoint(markerNumbers=[mbs.AddMarker(MarkerNodeRigid(nodeNumber=nodes[0])), rim],
                               constrainedAxes=[1, 1, 0, 0, 0, 1]))          # the clamp: position and angle
    centre = mbs.AddMarker(MarkerBodyRigid(bodyNumber=hub["bodyNumber"], localPosition=[0, 0, 0]))
    mbs.AddObject(RevoluteJoint2D(markerNumbers=[centre, mbs.AddMarker(MarkerBodyRigid(bodyNumber=ground))]))
    fixed = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    angle = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=hub["nodeNumber"], coordinate=2))
    mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[fixed, angle],
                                            offsetUserFunction=lambda mbs, t, item, offset: theta(t)))
    sensor = mbs.AddSensor(SensorNode(nodeNumber=nodes[-1], outputVariableType=exu.OutputVariableType.Position,
                                      storeInternal=True))
    mbs.Assemble()
    s = exu.SimulationSettings()
    s.timeIntegration.numberOfSteps, s.timeIntegration.endTime = int(round(t_end / h)), t_end
    s.timeIntegration.verboseMode = 0
    s.timeIntegration.newton.relativeTolerance, s.timeIntegration.newton.absoluteTolerance = 1e-8, 1e-7
    s.solution.file.write, s.solution.sensors.writePeriod = False, 0.01
    s.show.statistics, s.show.computationTime = False, False
    if elements > 16:
        s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    start = time.perf_counter()
    mbs.SolveDynamic(s)
    seconds = time.perf_counter() - start
    data = mbs.GetSensorStoredData(sensor)
    t, x, y = data[:, 0], data[:, 1], data[:, 2]
    th = np.array([theta(v) for v in t])
    return seconds, t, -np.sin(th) * x + np.cos(th) * y


def peer_row(case, elements, h, repeats) -> dict:
    import exudyn
    try:
        runs = [exudyn_run(case.beam, case.drive, elements, h) for _ in range(max(1, repeats))]
    except exudyn.SolverError as err:
        return {"code": "exudyn", "method": f"ANCF {elements}, generalized-alpha", "h": h, "error": f"failed: {err}"}
    seconds, t, uy = min(runs, key=lambda r: r[0])
    return {"code": "exudyn", "method": f"ANCF {elements}, generalized-alpha", "h": h, "steps": int(round(20.0 / h)),
            "seconds": seconds, "measures": measures(t, uy)}


def table(rows) -> str:
    head = f"{'code':<8}{'method':<34}{'tol/h':>14}{'steps':>8}{'time s':>9}{'peak':>10}{'u_y(5 s)':>10}{'amplitude':>10}"
    lines = [head, "-" * len(head)]
    for r in rows:
        tol = f"{r['rtol']:.0e}/{r['atol']:.0e}" if r["code"] == "symbeam" else f"h={r['h']:g}"
        if "error" in r:
            lines.append(f"{r['code']:<8}{r['method']:<34}{tol:>14}  {r['error']}")
            continue
        e = r["errors"]
        lines.append(f"{r['code']:<8}{r['method']:<34}{tol:>14}{r['steps']:>8}{r['seconds']:9.3f}"
                     f"{e['peak']:10.2e}{e['tip5']:10.2e}{e['amplitude']:10.2e}")
    return "\n".join(lines)


def figure(results: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = {"peak": "peak tip deflection", "tip5": "tip u_y at 5 s", "amplitude": "residual amplitude"}
    fig, axes = plt.subplots(len(results), 3, figsize=(13, 4.2 * len(results)), squeeze=False)
    labels = list(dict.fromkeys(f"{r['code']}: {r['method']}" for res in results.values() for r in res["rows"]))
    palette = plt.get_cmap("tab20").colors
    colour = {label: palette[(2 * k) % 20 + (2 * k) // 20 % 2] for k, label in enumerate(labels)}   # one a method
    for i, (key, res) in enumerate(results.items()):
        groups: dict = {}
        for r in res["rows"]:
            if "errors" in r:
                groups.setdefault(f"{r['code']}: {r['method']}", []).append(r)
        for j, m in enumerate(MEASURES):
            ax = axes[i][j]
            for label, rs in groups.items():               # joined in the order of their tolerances or steps
                style = "s--" if rs[0]["code"] == "exudyn" else "o-"
                ax.loglog([r["seconds"] for r in rs], [max(r["errors"][m], 1e-12) for r in rs], style, label=label,
                          ms=4, color=colour[label])
            ax.set_title(f"case {key} ({res['case']}): {names[m]}", fontsize=9)
            ax.set_xlabel("run time (s)")
            ax.set_ylabel("error against the reference (m)")
            ax.grid(True, which="both", alpha=0.3)
        axes[i][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", default="A,B")
    p.add_argument("--repeats", type=int, default=3, help="timed runs after the first (the best is reported)")
    p.add_argument("--ref-elements", type=int, default=32)
    p.add_argument("--peer-ref-h", type=float, default=1e-3, help="step of the peer's cross-check of the reference")
    p.add_argument("--cap", type=float, default=120.0, help="seconds a run may take")
    p.add_argument("--no-peer", action="store_true")
    p.add_argument("--merge", type=Path, help="draw the figure with the cases of an earlier run's JSON too")
    p.add_argument("--references", type=Path, help="reuse the references of an earlier run (JSON: case -> reference)")
    p.add_argument("--out", type=Path, default=HERE / "results_work_precision.json")
    p.add_argument("--figure", type=Path, default=HERE.parent / "docs" / "_static" / "work_precision.png")
    args = p.parse_args(argv)
    signal.signal(signal.SIGINT, signal.default_int_handler)     # also when started in the background (--cap)
    try:
        import exudyn                                               # noqa: F401
        peer = not args.no_peer
    except ImportError:
        print("exudyn is not installed: the peer is skipped (pip install exudyn)")
        peer = False
    results = {}
    out = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version(),
                       "load_at_start": os.getloadavg()}, "cases": results}
    for key in args.cases.split(","):
        case = cases.get(CASES[key])
        if args.references:
            how = json.loads(args.references.read_text())[key]
            ref = how["measures"]
        else:
            ref, how = reference(case, args.ref_elements)
            half, _ = reference(case, args.ref_elements // 2)
            how.update(measures=ref, half_mesh_difference=errors(half, ref))
        if peer and "peer_difference" not in how:
            seconds, t, uy = exudyn_run(case.beam, case.drive, args.ref_elements, args.peer_ref_h)
            how["peer_difference"] = errors(measures(t, uy), ref)
            how["peer"] = {"elements": args.ref_elements, "h": args.peer_ref_h, "seconds": seconds}
        print(f"\ncase {key} ({case.description}); reference FEM {args.ref_elements} exact, rtol 1e-10: "
              f"{ref}; FEM {args.ref_elements // 2} differs by {how['half_mesh_difference']}"
              + (f"; ANCF {args.ref_elements} at h = {args.peer_ref_h:g} by {how['peer_difference']}" if "peer_difference" in how else ""),
              flush=True)
        model = HubBeamModel.build("fem", 8, case.beam, "exact")
        rows = []
        for label, solver, options, tolerances in VARIANTS:
            for rtol, atol in tolerances:
                rows.append(symbeam_row(case, model, label, solver, options, rtol, atol, args.repeats, args.cap))
        if peer:
            for elements, steps in PEER_STEPS.items():
                rows.extend(peer_row(case, elements, h, args.repeats) for h in steps)
        for r in rows:
            if "measures" in r:
                r["errors"] = errors(r["measures"], ref)
        results[key] = {"case": CASES[key], "reference": how, "rows": rows}
        print(table(rows), flush=True)
        out["machine"]["load_at_end"] = os.getloadavg()
        args.out.write_text(json.dumps(out, indent=1) + "\n")     # after every case
    if args.merge:                                  # the cases of an earlier run's JSON beside these
        results = {**json.loads(args.merge.read_text())["cases"], **results}
    figure(results, args.figure)
    print(f"wrote {args.out} and {args.figure}")


if __name__ == "__main__":
    main()
