"""Arguments and output shared by the simulation subcommands (``spinup``, ``torque``)."""

from __future__ import annotations

import argparse

from ..bases import BASES
from ..beam import Beam
from ..cases import PAPER_SIZES
from ..energies import COUPLINGS, DEFAULT_COUPLING, PAPER_COUPLING
from ..model import HubBeamModel
from ..simulate import SOLVERS, simulate


def add_simulation_arguments(p: argparse.ArgumentParser) -> None:
    """Basis, beam, integrator and output options."""
    g = p.add_argument_group("discretisation")
    g.add_argument("--basis", default="nspim", choices=sorted(BASES), help="shape basis (default nspim)")
    g.add_argument("--nodes", type=int, help=f"NS-PIM nodes (default {PAPER_SIZES['nspim']})")
    g.add_argument("--elements", type=int, help=f"FEM elements (default {PAPER_SIZES['fem']})")
    g.add_argument("--modes", type=int, help=f"AMM modes (default {PAPER_SIZES['amm']})")
    g.add_argument("--model", default=DEFAULT_COUPLING, choices=COUPLINGS,
                   help=f"model of the hierarchy (default {DEFAULT_COUPLING}; the paper's: {PAPER_COUPLING})")
    b = p.add_argument_group("beam (Wu & Haug by default)")
    b.add_argument("--E", type=float, help="Young's modulus in Pa (default 68.952e9)")
    b.add_argument("--jh", type=float, help="hub inertia J_h in kg m^2 (default 1)")
    b.add_argument("--hub-radius", type=float, help="hub radius a in m (default 0)")
    s = p.add_argument_group("integration")
    s.add_argument("--t-end", type=float, default=20.0, help="end time in s (default 20)")
    s.add_argument("--dt", type=float, default=0.01, help="output step in s (default 0.01)")
    s.add_argument("--solver", default="idas", choices=SOLVERS, help="idas: implicit form; cvodes: explicit")
    s.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance (default 1e-6)")
    s.add_argument("--atol", type=float, default=1e-8,
                   help="absolute tolerance in m of beam displacement, m/s for rates (default 1e-8)")
    s.add_argument("--compiled", action="store_true",
                   help="run on the equations generated as C and compiled (cached; see symbeam codegen)")
    o = p.add_argument_group("output")
    o.add_argument("--json", metavar="PATH", help="write the time series as JSON")
    o.add_argument("--csv", metavar="PATH", help="write the scalar channels as CSV")
    o.add_argument("--npz", metavar="PATH", help="write everything as .npz")
    o.add_argument("--plot", metavar="PNG", help="write the tip-response plot")
    o.add_argument("--quiet", action="store_true", help="no progress on stderr")


def basis_size(args) -> int:
    """The size flag that belongs to ``args.basis``, or the paper's size."""
    flag = {"nspim": "nodes", "fem": "elements", "amm": "modes"}.get(args.basis, "nodes")
    value = getattr(args, flag)
    return PAPER_SIZES.get(args.basis, 11) if value is None else value


def beam_from(args) -> Beam:
    changes = {k: v for k, v in (("E", args.E), ("hub_inertia", args.jh), ("hub_radius", args.hub_radius))
               if v is not None}
    return Beam.named("wu-haug").replace(**changes)


def run_and_report(args, drive, window: tuple[float, float]) -> int:
    """Derive, simulate, print a summary and write the requested files."""
    model = HubBeamModel.build(args.basis, basis_size(args), beam_from(args), args.model)
    res = simulate(model, drive, t_end=args.t_end, dt=args.dt, solver=args.solver, rtol=args.rtol,
                   atol=args.atol, progress=False if args.quiet else None,
                   compiled=getattr(args, "compiled", False))
    t0, t1 = window
    inside = res.window(t0, t1).any()
    print(f"{model.describe().splitlines()[0]}")
    print(f"drive: {drive.describe()}; solver {args.solver}, rtol {args.rtol:g}, atol {args.atol:g}")
    rows = [("derive time (s)", f"{res.meta['derive_s']:.3f}"),
            ("simulate time (s)", f"{res.meta['simulate_s']:.3f}"),
            ("final hub angle (rad)", f"{res['theta'][-1]:.6f}"),
            ("final tip u_x (m)", f"{res['tip_ux'][-1]:.6e}"),
            ("final tip u_y (m)", f"{res['tip_uy'][-1]:.6e}"),
            ("max |tip u_y| (m)", f"{abs(res['tip_uy']).max():.6e}")]
    if inside:
        rows.append((f"tip u_y amplitude {t0:g}-{t1:g} s (m)", f"{res.amplitude('tip_uy', t0, t1):.6e}"))
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"  {k:<{width}}  {v}")
    for path, save in ((args.json, res.save_json), (args.csv, res.save_csv), (args.npz, res.save_npz),
                       (args.plot, res.plot_tip)):
        if path:
            save(path)
            print(f"wrote {path}")
    return 0
