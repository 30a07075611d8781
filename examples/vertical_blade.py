"""A blade on a vertical hub axis: sagging under gravity, lifted by the spin; a preconed rotor.
============================================================================================

The 3-D model (``dims=3``) with gravity along the hub axis (``gravity_z = -9.81``: the hub axis
vertical, the blade horizontal at rest). The blade starts at rest in its sagged static
equilibrium (:func:`~symbeam.analysis.equilibrium.static_equilibrium`) and the hub spins up to
``--omega`` rad/s in ``--ts`` s: the centrifugal stiffening lifts the tip towards the plane of
rotation, and the spin-up leaves it flapping about its new equilibrium. A rotor of three such
blades mounted with a precone (raised 0.05 rad towards the hub axis) spins up the same way: its
tips rise with the cone and are pulled back towards the plane by the spin.

Writes to ``--out`` (default ``out/vertical_blade``): ``blade.png`` (tip ``u_z``, ``u_y`` and the hub
rate of both), ``blade.json`` (the single blade's run) and prints the tips' flapwise position at rest and
at the end.

Run ``python examples/vertical_blade.py [--out DIR] [--t-end 20]``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from symbeam import NSPIM, Beam, HubBeamModel, SpinUp, simulate
from symbeam.analysis.equilibrium import static_equilibrium
from symbeam.model.structure import Mount, Structure
from symbeam.simulation.plotting import tip_figure

#: Arguments of the documentation's gallery page: half the span.
DOCS_ARGS = ["--t-end", "10"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/vertical_blade"), help="output folder")
    parser.add_argument("--t-end", type=float, default=20.0, help="span of the runs, s (default 20)")
    parser.add_argument("--omega", type=float, default=3.0, help="final hub rate, rad/s (default 3)")
    parser.add_argument("--ts", type=float, default=8.0, help="spin-up time, s (default 8)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    blade = Beam.named("wu-haug").replace(E=5 * 68.952e9, gravity_z=-9.81, hub_radius=0.5, hub_inertia=5.0)
    drive = SpinUp(args.omega, args.ts)
    runs, labels = [], []
    for label, beams in (("one blade", [(blade, 0.0)]),
                         ("rotor, precone 0.05 rad", [(blade.replace(precone=0.05), 2 * math.pi * k / 3)
                                                      for k in range(3)])):
        structure = Structure(tuple(Mount(b, NSPIM(11, b.length), angle=a) for b, a in beams), dims=3)
        model = HubBeamModel.of(structure)
        q0, _ = static_equilibrium(model)
        res = simulate(model, drive, t_end=args.t_end, dt=0.02, q0=q0, progress=False)
        runs.append(res)
        labels.append(label)
        rise = blade.length * math.sin(beams[0][0].precone)        # the undeformed tip's height
        print(f"{label}: tip u_z at rest {res['tip_uz'][0]:+.4f} m (height {rise + res['tip_uz'][0]:+.4f} m), at "
              f"{args.t_end:g} s {res['tip_uz'][-1]:+.4f} m (height {rise + res['tip_uz'][-1]:+.4f} m, flapping "
              f"{res.amplitude('tip_uz', 0.75 * args.t_end):.2e} m about it)")
    runs[0].save_json(args.out / "blade.json")
    tip_figure(runs, labels, args.out / "blade.png", ("tip_uz", "tip_uy", "omega"),
               title=f"spin-up to {args.omega:g} rad/s in {args.ts:g} s, hub axis vertical")
    print(f"wrote {args.out}/blade.png, blade.json")
    return 0


if __name__ == "__main__":
    status = main()
    if status:                  # no SystemExit on success: the docs' gallery runs this file in-process
        sys.exit(status)
