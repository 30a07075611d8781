"""A payload slew: the paper's torque-driven arm carrying a body at its tip, with and without damping.
====================================================================================================

The full run::

    python examples/payload_slew.py            # NS-PIM 21 nodes, 0-20 s
    python examples/payload_slew.py --nodes 41 --out out/payload

The hub (J_h = 1 kg m^2) is driven by the paper's sine torque (10 N m for 10 s) and then let
go. The arm is the Wu-Haug beam (1.61 kg), on the geometrically exact model, three ways: bare;
carrying a 1 kg payload (rotary inertia 0.02 kg m^2 about its centre, 0.1 m beyond the tip
along the end tangent); and the same with Kelvin-Voigt damping of its curvature that gives its
first bending mode on a held hub (1.5 rad/s) a damping ratio of 2 %.

The payload slows the slew (the rigid estimate holds to 1e-3) and changes the vibration. The
damping, proportional to the rate of curvature, damps each mode in proportion to its frequency
(``zeta = d_K omega / (2 E I)``): the free hub's modes, faster than the held one's, are damped by
10 % and more. It does not lessen the residual vibration at once (here, at the end of the
torque, the damped arm swings more than the undamped one, at the slower frequency of the free
hub's first flexible mode, its faster ones having died out), but it makes it decay: a few
seconds later it is far less.

Prints, for each, the final hub angle against the rigid-body estimate
``tau0 T^2 / (2 pi J)`` (``J`` the hub's, the arm's and the payload's inertia about the axis, the
body's offset included), the peak tip deflection, and the residual vibration after the torque,
its amplitude over the first and the last second; writes ``payload_slew.png`` and
``payload_slew.json``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from symbeam import Beam, HubBeamModel, SineTorque, simulate
from symbeam.analysis.modal import modal_analysis
from symbeam.simulation.plotting import tip_figure

#: Arguments of the documentation's gallery page: NS-PIM 11 nodes, 0-14 s.
DOCS_ARGS = ["--nodes", "11", "--t-end", "14"]


def main(argv=None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--nodes", type=int, default=21, help="NS-PIM nodes (default 21)")
    p.add_argument("--t-end", type=float, default=20.0, help="end of the run (default 20 s)")
    p.add_argument("--out", default="out")
    args = p.parse_args(argv)
    bare = Beam.named("wu-haug")
    payload = bare.replace(tip_mass=1.0, tip_inertia=0.02, tip_offset=0.1)
    # the damping that gives the first bending mode of the loaded arm, hub held, zeta = 2 %
    w1 = modal_analysis(HubBeamModel.build("nspim", args.nodes, payload), Omega=0.0).frequencies(1, dimensionless=False)[0]
    damped = payload.replace(bending_damping=2 * 0.02 * bare.EI / w1)
    drive = SineTorque(10.0, 10.0)
    arms = {"bare arm": bare, "1 kg payload": payload, "payload, zeta_1 = 2 %": damped}
    runs, rows = [], []
    window = (drive.tt, args.t_end)
    for label, beam in arms.items():
        model = HubBeamModel.build("nspim", args.nodes, beam)
        res = simulate(model, drive, t_end=args.t_end, dt=0.02, progress=False)
        J = beam.hub_inertia + beam.beam_inertia + beam.tip_mass * (beam.length + beam.tip_offset) ** 2 + beam.tip_inertia
        rigid = drive.tau0 * drive.tt**2 / (2 * math.pi * J)
        after = res.window(*window)
        first = res.window(window[0], window[0] + 1.0) & after
        last = res.window(args.t_end - 1.0, args.t_end) & after
        rows.append({"arm": label, "final_theta": float(res["theta"][-1]), "rigid_theta": rigid,
                     "peak_tip_uy": float(np.abs(res["tip_uy"]).max()),
                     "amplitude_first_s": float(np.ptp(res["tip_uy"][first]) / 2),
                     "amplitude_last_s": float(np.ptp(res["tip_uy"][last]) / 2),
                     "dissipated_J": float(res["dissipated"][-1]) if "dissipated" in res.channels else 0.0})
        runs.append(res)
    print(f"sine torque {drive.tau0:g} N m for {drive.tt:g} s, NS-PIM {args.nodes} nodes, exact model, "
          f"0-{args.t_end:g} s; damping d_K = {damped.bending_damping:.4g} N m^2 s (first mode {w1:.4f} rad/s)")
    print(f"{'arm':<24} {'final theta':>12} {'rigid':>8} {'peak |u_y|':>11} {'residual':>10} {'last 1 s':>10} "
          f"{'dissipated':>11}")
    for r in rows:
        print(f"{r['arm']:<24} {r['final_theta']:12.4f} {r['rigid_theta']:8.4f} {r['peak_tip_uy']:10.4f}m "
              f"{r['amplitude_first_s']:9.5f}m {r['amplitude_last_s']:9.5f}m {r['dissipated_J']:10.5f}J")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "payload_slew.json").write_text(json.dumps(rows, indent=1))
    path = out / "payload_slew.png"
    tip_figure(runs, list(arms), path, ["theta", "tip_uy", ("tip_uy", window)],
               title="payload slew: sine torque 10 N m for 10 s")
    print(f"wrote {path}")
    return rows


if __name__ == "__main__":
    main()
