"""An LQR slew on the exact model, against the open-loop torques.
================================================================

The full run::

    python examples/lqr_slew.py                    # NS-PIM 11 nodes
    python examples/lqr_slew.py --nodes 21 --out out/lqr

The paper's slew (4.49 rad in 10 s, ``|tau| <= 10 N m``) three ways, all simulated by IDAS on the
geometrically exact model: the paper's sine torque (open loop), the optimised torque of
:mod:`symbeam.control.optimize` (open loop), and feedback: the rigid minimum-jerk motion
``theta_r = dtheta (10 s^3 - 15 s^4 + 6 s^5)``, ``s = t / T`` (no torque step at either end), as
the reference, its torque
``J theta_r''`` as feed-forward, and full-state LQR gains designed on the linearisation at rest
(:func:`symbeam.control.feedback.lqr`: the hub angle error and the vibration energy weighed against the
torque), the torque saturated at the bound. The feed-forward takes 9.2 of the 10 N m, so the
feedback has little authority during the slew and the arm leaves it vibrating more than after
the optimised torque; but feedback damps what is left (the slowest closed-loop mode decays with
a time constant of about 1.3 s), where the open-loop torques leave an undamped vibration for
ever. Prints the final angles and the vibration just after the manoeuvre and over the last
seconds; writes ``lqr_slew.png`` and ``lqr_slew.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from symbeam import HubBeamModel, SineTorque, simulate  # noqa: E402
from symbeam.control.feedback import FeedbackTorque, lqr  # noqa: E402
from symbeam.control.optimize import Collocation, Slew, rigid_inertia, sine_tau0  # noqa: E402
from symbeam.simulation.plotting import tip_figure  # noqa: E402

#: Arguments of the documentation's gallery page: NS-PIM 5 nodes, 20 intervals, 0-24 s.
DOCS_ARGS = ["--nodes", "5", "--intervals", "20", "--t-end", "24"]


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--nodes", type=int, default=11, help="NS-PIM nodes (default 11)")
    parser.add_argument("--intervals", type=int, default=50, help="control intervals of the optimised torque")
    parser.add_argument("--t-end", type=float, default=30.0, help="end of the runs (default 30 s)")
    parser.add_argument("--out", type=Path, default=Path("out"), help="folder for the figure and JSON")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    dtheta, T, tau_max = 4.49, 10.0, 10.0
    model = HubBeamModel.build("nspim", args.nodes)
    J = rigid_inertia(model)
    K, _ = lqr(model, q_angle=1e4, q_vibration=1e3, r=1.0)
    s = lambda t: t / T                  # the rigid minimum-jerk motion: no torque step at either end
    reference = lambda t: dtheta * ((10 * s(t) ** 3 - 15 * s(t) ** 4 + 6 * s(t) ** 5) * (t < T) + (t >= T))
    feedforward = lambda t: J * dtheta / T**2 * (60 * s(t) - 180 * s(t) ** 2 + 120 * s(t) ** 3) * (t < T)
    optimised = (Slew(model, dtheta, T).control("linear", args.intervals, tau_max=tau_max)
                 .method(Collocation(4 if args.intervals < 50 else 5, 2)).solve()).torque
    drives = {"sine (open loop)": SineTorque(sine_tau0(model, dtheta, T), T),
              "optimised (open loop)": optimised.drive(),
              "LQR on a reference": FeedbackTorque(tuple(K), reference, feedforward, tau_max=tau_max)}
    runs, rows = [], []
    last = (max(T, args.t_end - 4.0), args.t_end)
    for label, drive in drives.items():
        res = simulate(model, drive, t_end=args.t_end, dt=0.01, rtol=1e-7, atol=1e-9, progress=False)
        runs.append(res)
        rows.append({"drive": label, "final_angle": float(res["theta"][-1]),
                     "peak_torque": float(abs(res["torque"]).max()),
                     "residual_first": res.amplitude("tip_uy", T, T + 2.0), "residual_last": res.amplitude("tip_uy", *last)})
        print(f"{label:22s} final angle {rows[-1]['final_angle']:.5f} rad, peak torque {rows[-1]['peak_torque']:.3f} N m, "
              f"tip vibration {rows[-1]['residual_first']:.2e} m just after T, {rows[-1]['residual_last']:.2e} m over "
              f"{last[0]:g}-{last[1]:g} s")
    tip_figure(runs, list(drives), args.out / "lqr_slew.png",
               panels=("torque", "theta", "tip_uy", ("tip_uy", (T, args.t_end))),
               title=f"slew {dtheta} rad in {T:g} s, exact NS-PIM {args.nodes}")
    (args.out / "lqr_slew.json").write_text(json.dumps(rows))
    print(f"wrote {args.out / 'lqr_slew.png'} and {args.out / 'lqr_slew.json'}")
    return rows


if __name__ == "__main__":
    main()
