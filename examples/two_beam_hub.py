"""Two beams on one hub: a payload arm balanced by a shorter, stiffer counter-arm, in a vertical plane.
=======================================================================================================

The full run::

    python examples/two_beam_hub.py             # NS-PIM 21 and 11 nodes, 0-12 s
    python examples/two_beam_hub.py --out out/two-beams

A hub of 5 kg m^2 carries two beams on opposite sides, clamped at a radius of 0.3 m: the beam of
Kane, Ryan & Banerjee (10 m, 12 kg) with a 2 kg payload at its tip (NS-PIM, exact model), and a
5 m beam of twice its section (FEM, exact model, damped) with a counterweight at its tip that
balances the two (rigid) arms' weights about the axis. The hub turns in a vertical plane (gravity 9.81 m/s^2
along ``-Y``, the beams horizontal at the start); both beams start sagged in static equilibrium,
the hub held, then a sine torque of 40 N m for 6 s slews it. The arms sag unequally, so a small
moment of gravity is left; it and the torque move the hub, and each beam vibrates in its own
frame (the counter-arm, pointing along ``-X``, sags toward its own ``+y``).

The same structure as a file for the command line (``two_beams.toml``, written to ``--out``)::

    symbeam torque --beam kane --structure two_beams.toml --gravity 9.81 --start static --tau0 40 --tt 6

Prints each beam's sag at the start, peak and final tip deflection, the hub's final angle and
the energy balance ``T + V + dissipated - work`` (gravity's potential in ``V``); writes
``two_beam_hub.png`` (a line a beam) and ``two_beam_hub.json`` (``beams``: each beam's tip).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from symbeam import Beam, HubBeamModel, Mount, SineTorque, Structure, simulate, static_equilibrium
from symbeam.bases import make_basis

#: Arguments of the documentation's gallery page: coarser meshes, 0-6 s.
DOCS_ARGS = ["--nodes", "11", "--elements", "4", "--t-end", "6"]

TOML = """[hub]
inertia = 5.0
[[beam]]
angle = 0.0
radius = 0.3
basis = "nspim"
nodes = {nodes}
tip_mass = 2.0
[[beam]]
angle = 3.141592653589793
radius = 0.3
length = 5.0
S = 8e-4
I = 8e-7
basis = "fem"
elements = {elements}
bending_damping = 20.0
tip_mass = {counterweight!r}
"""


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--nodes", type=int, default=21, help="NS-PIM nodes of the payload arm (default 21)")
    p.add_argument("--elements", type=int, default=8, help="FEM elements of the counter-arm (default 8)")
    p.add_argument("--t-end", type=float, default=12.0)
    p.add_argument("--out", default="out")
    args = p.parse_args(argv)
    g = 9.81
    arm = Beam.named("kane").replace(hub_radius=0.3, tip_mass=2.0, gravity=g)
    counter = arm.replace(length=5.0, S=2 * arm.S, I=4 * arm.I, tip_mass=0.0, bending_damping=20.0)
    # the counterweight: the moments about the axis of the rigid, horizontal arms equal
    lever = lambda b: b.mass_per_length * b.length * (b.hub_radius + b.length / 2) + b.tip_mass * (b.hub_radius + b.length)
    counter = counter.replace(tip_mass=(lever(arm) - lever(counter)) / (counter.hub_radius + counter.length))
    structure = Structure((Mount(arm, make_basis("nspim", args.nodes, arm.length)),
                           Mount(counter, make_basis("fem", args.elements, counter.length), angle=math.pi)),
                          hub_inertia=5.0)
    model = HubBeamModel.of(structure)
    q0, _ = static_equilibrium(model)
    drive = SineTorque(40.0, 6.0)
    res = simulate(model, drive, t_end=args.t_end, dt=0.02, q0=q0, progress=False)
    moment = [g * lever(b) for b in structure.beams]
    print(f"{model.describe().splitlines()[0]}; counterweight {counter.tip_mass:.4f} kg: gravity's moments of the rigid "
          f"horizontal arms {moment[0]:.2f} and {moment[1]:.2f} N m about the axis")
    print(f"{'beam':<34} {'sag at start':>13} {'peak |u_y|':>11} {'final u_y':>11}")
    for k, (m, b) in enumerate(zip(structure.mounts, res.beams)):
        print(f"{k + 1}: {m.basis.name} {m.beam.length:g} m at {m.angle:.4f} rad{'':<8} {b['tip_uy'][0]:12.4f}m "
              f"{np.abs(b['tip_uy']).max():10.4f}m {b['tip_uy'][-1]:10.4f}m")
    balance = res["kinetic"] + res["strain"] + res["potential"] + res["dissipated"] - res["work"]
    print(f"final hub angle {res['theta'][-1]:.4f} rad; energy balance within {np.ptp(balance):.2e} J "
          f"(gravity's potential spans {np.ptp(res['potential']):.2f} J)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "two_beams.toml").write_text(TOML.format(nodes=args.nodes, elements=args.elements,
                                                    counterweight=counter.tip_mass))
    res.save_json(out / "two_beam_hub.json")
    res.plot_tip(out / "two_beam_hub.png", label="two beams")
    print(f"wrote {out / 'two_beam_hub.png'}, {out / 'two_beam_hub.json'}, {out / 'two_beams.toml'}")
    return {"result": res, "structure": structure, "moments": moment}


if __name__ == "__main__":
    main()
