"""What several beams on one hub cost, run by hand: a hub with one beam against the same hub with
two (at 0 and pi), bare and with a payload and structural damping on each beam.

Two drives, 0-``--t-end`` s, output every 0.01 s: the paper's spin-up to 4 rad/s (prescribed:
the beams do not interact, and two alike beams take exactly one beam's steps, so the time
measures what the equations of two cost) and its sine torque of 10 N m (the beams couple
through the free hub: their own dynamics, steps and Newton iterations). For each structure:
derivation time, simulate time on the CasADi virtual machine and on generated C (the best of
``--repeats`` runs after a first one that builds the DAE and the integrator), code generation +
compile time (an empty cache), the lines of the generated C, IDAS's steps, residual
evaluations (Newton iterations) and Jacobian updates, and the time a residual evaluation takes
(everything over the evaluations); then the ratios of two beams to twice one beam. Prints a
table and writes ``benchmarks/results_structures.json``. (Gravity is left out: with it two beams on
opposite sides are another problem than one, the one pointing up a column near its buckling
load as the hub turns, with 60 times the error-test failures; not a measure of what the
equations cost.)

    python benchmarks/structures.py                          # NS-PIM 21 and FEM 10, exact model
    python benchmarks/structures.py --sizes nspim:81 --t-end 5 --repeats 3
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import tempfile
import time
from pathlib import Path

import sys

from symbeam import Beam, HubBeamModel, SineTorque, SpinUp, simulate
from symbeam.bases import make_basis
from symbeam.codegen.generate import functions, write_sources
from symbeam.assembly.dae import compactable, system
from symbeam.model.structure import Mount, Structure

HERE = Path(__file__).resolve().parent
WU_HAUG = Beam.named("wu-haug")
LOADED = WU_HAUG.replace(tip_mass=0.5, tip_inertia=0.05, bending_damping=5.0, axial_damping=1e3)


def structures(basis: str, size: int, coupling: str):
    """(label, model) of the structures compared."""
    def hub(beam, n):
        mounts = tuple(Mount(beam, make_basis(basis, size, 8.0), coupling, k * math.pi) for k in range(n))
        return HubBeamModel.of(Structure(mounts))
    return [("1 beam", hub(WU_HAUG, 1)), ("2 beams", hub(WU_HAUG, 2)),
            ("1 beam, payload, damping", hub(LOADED, 1)), ("2 beams, payload, damping", hub(LOADED, 2))]


def lines_of_c(model, drive) -> int:
    sys_dae = system(model, drive, compact=compactable(model))
    with tempfile.TemporaryDirectory() as tmp:
        paths = write_sources(model, drive, Path(tmp) / "m", functions(sys_dae))
        return sum(len(p.read_text().splitlines()) for p in paths if p.suffix == ".c")


#: the integrator's statistics of the last run (IDAS's counters; simulate keeps only the steps)
STATS: dict = {}


def _counting(evaluate):
    def wrapped(fn, *args, stats=None):
        out = evaluate(fn, *args, stats=stats)
        if stats is not None:
            STATS.update(stats)
        return out
    return wrapped


def best(model, drive, t_end, repeats, compiled):
    kw = dict(t_end=t_end, dt=0.01, progress=False, compiled=compiled, chunks=1)
    first = simulate(model, drive, **kw)
    runs = []
    for _ in range(repeats):
        runs.append((simulate(model, drive, **kw), dict(STATS)))
    return first, min(runs, key=lambda r: r[0].meta["simulate_s"])


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--sizes", default="nspim:21,fem:10", help="basis:size, comma-separated")
    p.add_argument("--model", default="exact")
    p.add_argument("--t-end", type=float, default=10.0)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--json", default=str(HERE / "results_structures.json"))
    args = p.parse_args(argv)
    os.environ["SYMBEAM_CACHE"] = tempfile.mkdtemp(prefix="symbeam-bench-")       # an empty cache
    module = sys.modules["symbeam.simulate"]
    module.evaluate = _counting(module.evaluate)
    rows = []
    for drive in (SpinUp(4.0, 15.0), SineTorque(10.0, 10.0)):
        for item in args.sizes.split(","):
            basis, size = item.split(":")
            for label, model in structures(basis, int(size), args.model):
                _, (vm, vs) = best(model, drive, args.t_end, args.repeats, False)
                first, (cc, cs) = best(model, drive, args.t_end, args.repeats, True)
                rows.append({"drive": drive.kind, "basis": basis, "size": int(size), "structure": label,
                             "dofs": model.dofs, "derive_s": model.derive_s, "vm_s": vm.meta["simulate_s"],
                             "c_s": cc.meta["simulate_s"], "codegen_s": first.meta["codegen_s"],
                             "c_lines": lines_of_c(model, drive), "steps": vs["nsteps"], "evals": vs["nfevals"],
                             "jacobians": vs["nlinsetups"], "vm_eval_us": 1e6 * vm.meta["simulate_s"] / vs["nfevals"],
                             "c_eval_us": 1e6 * cc.meta["simulate_s"] / cs["nfevals"], "c_steps": cs["nsteps"],
                             "compiled": cc.meta["compiled"]})
    print(f"# spin-up to 4 rad/s (prescribed) and sine torque 10 N m (free hub), 0-{args.t_end:g} s, model "
          f"{args.model}; load {os.getloadavg()[0]:.2f}")
    head = ("drive", "basis", "size", "structure", "dofs", "derive_s", "vm_s", "c_s", "codegen_s", "c_lines", "steps",
            "evals", "jacobians", "vm_eval_us", "c_eval_us")
    print("  ".join(f"{h:>10}" if h != "structure" else f"{h:<36}" for h in head))
    for r in rows:
        print("  ".join(f"{r[h]:<36}" if h == "structure" else (f"{r[h]:>10.3f}" if isinstance(r[h], float)
                                                                 else f"{r[h]:>10}") for h in head))
    ratios = []
    for one, two in ((rows[i], rows[i + 1]) for i in range(0, len(rows), 2)):
        ratio = {k: two[k] / (2 * one[k]) for k in ("vm_s", "c_s", "vm_eval_us", "c_eval_us", "derive_s", "codegen_s")}
        ratio["steps"] = two["steps"] / one["steps"]
        ratios.append({"drive": one["drive"], "basis": one["basis"], "size": one["size"], "structure": two["structure"],
                       **ratio})
        print(f"# {one['drive']}, {one['basis']} {one['size']}, {two['structure']} / twice {one['structure']}: "
              + ", ".join(f"{k} {v:.2f}" for k, v in ratio.items()))
    out = {"machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
           "load": os.getloadavg(), "t_end": args.t_end, "model": args.model, "rows": rows, "ratios": ratios}
    Path(args.json).write_text(json.dumps(out, indent=1))
    print(f"# wrote {args.json}")
    return out


if __name__ == "__main__":
    main()
