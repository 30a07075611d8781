"""``symbeam modes``: natural frequencies about steady spin (Campbell diagram).

Examples::

    symbeam modes --basis nspim --nodes 41 --gamma 0:10:1 --modes 3
    symbeam modes --basis fem --elements 20 --gamma 0:10:0.5 --delta 0.5 --json out/fem.json --plot out/fem.png
    symbeam modes --basis amm --modes-basis 10 --gamma 0,5,10 --workers 2
    symbeam modes --basis nspim --gamma 0:10:1 --scheduler tcp://10.0.0.5:8786     # a Dask cluster

The frequencies are those of the first ``--modes`` in-plane bending modes, dimensionless:
``omega_bar = omega L^2 sqrt(rho S / E I)`` at ``gamma = Omega L^2 sqrt(rho S / E I)``, from the
gyroscopic eigenproblem about the relative equilibrium (``--no-gyroscopic`` drops the
gyroscopic matrix). ``--json`` writes ``{"gamma": [...], "omega_bar": [[mode 1, mode 2, ...]
per gamma], "basis", "size", "dofs" (deformation coordinates, axial + transverse),
"raw_dofs" (the basis's transverse DOFs before boundary conditions), "delta", ...}``.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from ...bases import BASES
from ...model.energies import COUPLINGS, DEFAULT_COUPLING, PAPER_COUPLING
from ...errors import Interrupted, SymbeamError, bad_value
from ...limits import MAX_SWEEP_POINTS
from ...analysis.modal import campbell
from ...analysis.sweep import ModelSpec
from ._common import (add_beam_arguments, beam_from, executor_from, keep_partial, output_paths, plot_suffixes,
                      write_all)

#: Default size of each basis and the flag that sets it.
SIZES = {"nspim": ("nodes", 41), "fem": ("elements", 20), "amm": ("modes_basis", 10)}


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``modes`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "modes", help="natural frequencies about steady spin (Campbell diagram)",
        description="Steady state at constant spin, linearisation by AD and the gyroscopic eigenproblem: "
                    "frequencies of the first in-plane bending modes over spin rates, in the "
                    "dimensionless form gamma = Omega L^2 sqrt(rho S/EI), omega_bar = omega L^2 sqrt(rho S/EI).")
    g = p.add_argument_group("discretisation")
    g.add_argument("--basis", choices=sorted(BASES), default="nspim", help="shape basis (default nspim)")
    g.add_argument("--nodes", type=int, help="NS-PIM nodes (default 41)")
    g.add_argument("--elements", type=int, help="FEM elements (default 20)")
    g.add_argument("--modes-basis", type=int, help="assumed modes of the AMM basis (default 10)")
    g.add_argument("--model", "--coupling", dest="coupling", choices=COUPLINGS, default=DEFAULT_COUPLING,
                   help=f"model of the hierarchy (default {DEFAULT_COUPLING}; the paper's: {PAPER_COUPLING})")
    add_beam_arguments(p)
    b = p.add_argument_group("spin")
    b.add_argument("--gamma", default="0:10:1",
                   help="spin rates: START:STOP:STEP (STOP included) or a comma list (default 0:10:1)")
    b.add_argument("--delta", type=float, default=0.0, help="hub radius ratio a / L (default 0)")
    b.add_argument("--modes", type=int, default=3, help="bending modes to report (default 3)")
    b.add_argument("--no-gyroscopic", action="store_true", help="drop the gyroscopic matrix (K phi = omega^2 M phi)")
    r = p.add_argument_group("execution and output")
    r.add_argument("--workers", type=int, default=1, help="local worker processes (default 1: in-process)")
    r.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the sweep on a Dask cluster at ADDRESS (needs symbeam[distributed])")
    r.add_argument("--json", metavar="PATH", help="write gamma, omega_bar, basis, dofs as JSON")
    r.add_argument("--plot", metavar="PNG", help="write the Campbell diagram")
    p.set_defaults(func=run)
    return p


def parse_gamma(text: str) -> np.ndarray:
    """``"0:10:1"`` -> 0, 1, ..., 10 (stop included); ``"0,2.5,5"`` -> those values."""
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if not (step > 0 and stop >= start and math.isfinite(stop - start)):
                raise ValueError
            n = (stop - start) / step
            if n >= MAX_SWEEP_POINTS:
                raise bad_value("--gamma", text, f"at most {MAX_SWEEP_POINTS} spin rates (this gives "
                                                 f"{n + 1:.3g}): a larger STEP or a shorter range")
            n = int(math.floor(n + 1e-9))
            values = start + step * np.arange(n + 1)
        else:
            values = np.array([float(v) for v in text.split(",")])
    except ValueError as err:
        if "spin rates" in str(err):
            raise
        raise bad_value("--gamma", text, "START:STOP:STEP with STEP > 0 and STOP >= START, or a comma list") from None
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise bad_value("--gamma", text, "finite spin rates")
    return values


def spec_from(args: argparse.Namespace) -> ModelSpec:
    """The model the arguments ask for; a size flag of another basis is an error."""
    for basis, (flag, _) in SIZES.items():
        if basis != args.basis and getattr(args, flag) is not None:
            raise bad_value(f"--{flag.replace('_', '-')}", getattr(args, flag),
                            f"only with --basis {basis} (this run uses --basis {args.basis})")
    flag, default = SIZES.get(args.basis, ("nodes", 41))
    size = getattr(args, flag)
    size = default if size is None else size
    beam = beam_from(args)
    if args.modes < 1:
        raise bad_value("--modes", args.modes, "an integer >= 1")
    spec = ModelSpec(args.basis, size, beam, args.coupling, dims=3 if args.spatial else 2)
    if args.hub_radius is not None:             # the hub given in metres: no ratio on top
        if args.delta != 0.0:
            raise bad_value("--delta", args.delta, "0 (the default) with --hub-radius, which gives the hub already")
        return spec
    return spec.with_delta(args.delta)


def run(args: argparse.Namespace) -> int:
    outputs = output_paths(args, {"json": (), "plot": plot_suffixes})
    spec = spec_from(args)
    gamma = parse_gamma(args.gamma)
    if (spec.beam.gravity or spec.beam.gravity_z) and np.any(gamma != 0):
        raise bad_value("--gamma", args.gamma, "0 with --gravity (gravity turns in the hub's frame: a spinning hub has "
                                               "no steady state; at rest the modes are those about the sagged beam)")
    try:
        with executor_from(args) as executor:
            diagram = campbell(spec, gamma, args.modes, gyroscopic=not args.no_gyroscopic, executor=executor)
    except Interrupted as err:
        keep_partial(err, outputs, _writers)
        raise
    except ValueError as err:                  # more modes asked for than the model has: said of --modes
        if not str(err).startswith("count="):
            raise
        raise bad_value("--modes", args.modes, str(err).partition("is not allowed: ")[2]) from None
    print(diagram.table())
    failed = np.array([e is not None for e in diagram.errors], dtype=bool)
    if not (diagram.stable | failed).all():
        print(f"# unstable (growing) modes at gamma = {diagram.gamma[~diagram.stable & ~failed].tolist()}")
    print(f"# {len(gamma)} points in {diagram.sweep.seconds:.2f} s ({diagram.sweep.executor}, "
          f"{len(diagram.sweep.workers)} worker process(es))")
    for path in write_all(outputs, _writers(diagram)):
        print(f"# wrote {path}")
    if failed.any():
        first = int(np.argmax(failed))
        raise SymbeamError(f"{failed.sum()} of {len(gamma)} spin rates failed (gamma = "
                           f"{diagram.gamma[failed].tolist()}), the first: {diagram.errors[first]}; "
                           "the others are in the table and outputs (NaN where failed)")
    return 0


def _writers(diagram) -> dict:
    return {"json": diagram.save_json, "plot": diagram.plot}
