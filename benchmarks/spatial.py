"""What the third field costs, run by hand: the planar model against the 3-D one of the same basis
and size (nothing out of the plane, so both runs compute the same motion).

For each basis, size and model: the derivation time; the time of one evaluation of the implicit
DAE's residual (``SystemDAE.function()``: the equations IDAS evaluates) on CasADi's virtual machine
and as C compiled with ``-O2`` (the best of ``--repeats`` batches of ``--calls`` calls at a random
state); then the paper's 20 s spin-up (to 4 rad/s in 15 s, output every 0.01 s) simulated on the
virtual machine and compiled (the best of ``--repeats`` runs after a first one that builds and
compiles; ``codegen_s`` is that first build). The ratios 3-D / planar are printed beside; the
table goes to ``benchmarks/results_spatial.json``.

    python benchmarks/spatial.py                          # NS-PIM 21 and FEM 10, exact model
    python benchmarks/spatial.py --sizes nspim:41 --models exact,first-order --repeats 3
    python benchmarks/spatial.py --section     # the isotropic 3-D model against the section's frame

``--section`` measures what the twist and the section's frame cost instead: the isotropic 3-D
model against the same beam with a pitched section of unequal bending stiffnesses and a torsional
stiffness (:data:`SECTION`), written to ``benchmarks/results_section.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from symbeam import Beam, HubBeamModel, SpinUp, simulate
from symbeam.assembly.dae import system, uses_cells

HERE = Path(__file__).resolve().parent
DRIVE = SpinUp(4.0, 15.0)
#: the section of ``--section``: flapwise 2.7x softer, pitched, with its torsion
SECTION = dict(I_flap=3e-9, J=1e-8, G=26e9, I_p=5e-9, pitch=0.3)


def evaluation_us(fn: ca.Function, args, calls: int, repeats: int) -> float:
    """Microseconds a call, the best of ``repeats`` batches."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn(*args)
        best = min(best, (time.perf_counter() - start) / calls)
    return 1e6 * best


def compiled(fn: ca.Function, folder: Path) -> ca.Function:
    """``fn`` as C compiled with ``-O2`` and loaded back."""
    source = fn.generate(f"{fn.name()}_bench.c", {"with_header": False})
    src = folder / Path(source).name
    Path(source).replace(src)
    lib = src.with_suffix(".so")
    subprocess.run(["gcc", "-O2", "-fPIC", "-shared", str(src), "-o", str(lib)], check=True)
    return ca.external(fn.name(), str(lib))


def measure(basis: str, size: int, coupling: str, dims: int, calls: int, repeats: int, folder: Path,
            section: bool = False) -> dict:
    beam = Beam.named("wu-haug").replace(**(SECTION if section else {}))
    model = HubBeamModel.build(basis, size, beam, coupling, dims=dims)
    cells = uses_cells(model, purpose="run")
    sys_dae = system(model, DRIVE)
    run_dae = system(model, DRIVE, compact=cells) if cells else sys_dae
    rng = np.random.default_rng(0)
    args = [0.5, 1e-3 * rng.normal(size=sys_dae.n_x), 1e-3 * rng.normal(size=sys_dae.n_z),
            sys_dae.parameters(model, DRIVE), np.zeros(0)]
    vm = evaluation_us(sys_dae.function(), args, calls, repeats)
    c = evaluation_us(compiled(run_dae.function(), folder), args if not cells else
                      [0.5, args[1], 1e-3 * rng.normal(size=run_dae.n_z), args[3], args[4]], calls, repeats)
    runs = {}
    for kind in ("vm", "compiled"):
        kw = dict(t_end=20.0, dt=0.01, progress=False, compiled=kind == "compiled")
        first = simulate(model, DRIVE, **kw)
        times = [simulate(model, DRIVE, **kw).meta["simulate_s"] for _ in range(repeats)]
        runs[kind] = (min(times), first)
    return {"basis": basis, "size": size, "model": coupling, "dims": dims, "section": section, "dofs": model.dofs,
            "derive_s": model.derive_s, "cells_in_c": cells, "vm_eval_us": vm, "c_eval_us": c,
            "vm_run_s": runs["vm"][0], "c_run_s": runs["compiled"][0],
            "codegen_s": runs["compiled"][1].meta.get("codegen_s"),
            "tip_uy_20s": float(runs["compiled"][1]["tip_uy"][-1])}


def main(argv=None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--sizes", default="nspim:21,fem:10", help="basis:size, comma-separated")
    p.add_argument("--models", default="exact", help="models of the hierarchy, comma-separated")
    p.add_argument("--calls", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--section", action="store_true", help="the isotropic 3-D model against the section's frame")
    p.add_argument("--json", default=None, help="default benchmarks/results_spatial.json (--section: results_section.json)")
    args = p.parse_args(argv)
    args.json = args.json or str(HERE / ("results_section.json" if args.section else "results_spatial.json"))
    pairs = ((3, False), (3, True)) if args.section else ((2, False), (3, False))
    os.environ["SYMBEAM_CACHE"] = tempfile.mkdtemp(prefix="symbeam-bench-")       # an empty cache
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for coupling in args.models.split(","):
            for item in args.sizes.split(","):
                basis, size = item.split(":")
                pair = [measure(basis, int(size), coupling, d, args.calls, args.repeats, Path(tmp), sec)
                        for d, sec in pairs]
                for key in ("vm_eval_us", "c_eval_us", "vm_run_s", "c_run_s"):
                    pair[1][key + "_ratio"] = pair[1][key] / pair[0][key]
                rows += pair
    what = "isotropic 3-D against the section's frame" if args.section else "planar (2) against 3-D (3), nothing out of the plane"
    print(f"# {what}; spin-up 20 s; load {os.getloadavg()[0]:.2f}, "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    head = ("basis", "size", "model", "dims", "section", "dofs", "derive_s", "cells_in_c", "vm_eval_us", "c_eval_us",
            "vm_run_s", "c_run_s", "codegen_s")
    print(" ".join(f"{h:>11}" for h in head) + "   ratios second/first: eval vm, c; run vm, c")
    for r in rows:
        cells = [f"{r[h]:>11.4g}" if isinstance(r[h], float) else f"{str(r[h]):>11}" for h in head]
        ratios = "".join(f" {r[k + '_ratio']:6.2f}" for k in ("vm_eval_us", "c_eval_us", "vm_run_s", "c_run_s")
                         if k + "_ratio" in r)
        print(" ".join(cells) + ("   " + ratios if ratios else ""))
    out = {"machine": {"platform": platform.platform(), "processor": platform.processor(), "cores": os.cpu_count(),
                       "load": os.getloadavg()[0]}, "rows": rows}
    Path(args.json).write_text(json.dumps(out, indent=1))
    print(f"wrote {args.json}")
    return rows


if __name__ == "__main__":
    main()
