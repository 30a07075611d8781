"""The virtual machine's IDAS with the Jacobian assembled from cells instead of CasADi's AD.

A 0.1 s spin-up of the Wu-Haug beam (4 rad/s in 15 s) on the exact NS-PIM model, integrated by
IDAS on CasADi's virtual machine in two ways, in one process:

* ``flat``: what :func:`symbeam.simulate` does, the flat ``SX`` DAE; CasADi forms the Newton
  matrix's Jacobian by AD of the whole graph when it constructs the integrator;
* ``cells``: the DAE assembled from cells (``build_dae(..., compact=True)``) as a Function whose
  ``custom_jacobian`` is the Jacobian assembled cell by cell (the one the generated C carries),
  called from an ``MX`` Function, so that CasADi's integrator takes it instead of differentiating.

Times the DAE's build with the consistent start, the construction of the integrator and the
integration, and the largest difference of the states at the output times. Prints a table
and writes ``benchmarks/results_vm_jacobian.json``::

    python benchmarks/vm_jacobian.py --sizes 100 500 1000
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import casadi as ca
import numpy as np

from symbeam import Beam, HubBeamModel, SpinUp
from symbeam.codegen.generate import _jacobian_blocks
from symbeam.assembly.dae import build_dae
from symbeam.simulation.tolerances import absolute_tolerances
from symbeam.simulation.start import initial_algebraic


def with_jacobian(sys_dae) -> ca.Function:
    """The cells' DAE as a Function whose Jacobian is the assembled one (``custom_jacobian``)."""
    dae = sys_dae.function()
    jac = _jacobian_blocks(dae, sys_dae.jacobian)             # named "jac_dae", as CasADi requires
    ins = [ca.MX.sym(nm, dae.sparsity_in(nm)) for nm in dae.name_in()]
    inner = ca.Function("dae", ins, dae.call(ins), dae.name_in(), dae.name_out(),
                        {"custom_jacobian": jac, "jac_penalty": 0, "never_inline": True})
    return ca.Function("dae_outer", ins, inner.call(ins), dae.name_in(), dae.name_out())


def one(size: int, way: str) -> dict:
    model = HubBeamModel.build("nspim", size, Beam.named("wu-haug"), "exact")
    drive = SpinUp(4.0, 15.0)
    began = time.perf_counter()
    sys_dae = build_dae(model, drive, "implicit", True, way == "cells")
    P, q0 = sys_dae.parameters(model, drive), np.zeros(model.n)
    x0, z0 = sys_dae.initial_state(q0, q0), initial_algebraic(model, sys_dae, q0, q0, 0.0, P)
    built = time.perf_counter()
    oracle = sys_dae.dae if way == "flat" else with_jacobian(sys_dae)
    opts = {"abstol": 1e-8, "reltol": 1e-6, "max_num_steps": 20000, "max_order": 2, "linear_solver": "csparse",
            "disable_internal_warnings": True, "suppress_algebraic": True, "calc_ic": False,
            "abstolv": list(absolute_tolerances(model, sys_dae, 1e-8))}
    F = ca.integrator("sim", "idas", oracle, 0.0, np.linspace(0.01, 0.1, 10).tolist(), opts)
    constructed = time.perf_counter()
    xf = np.array(F(x0=x0, z0=z0, p=P)["xf"])
    done = time.perf_counter()
    return {"size": size, "way": way, "dae_and_start_s": built - began, "integrator_s": constructed - built,
            "integrate_s": done - constructed, "total_s": done - began, "steps": int(F.stats()["nsteps"]), "xf": xf}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[100, 500, 1000])
    p.add_argument("--json", default=str(Path(__file__).with_name("results_vm_jacobian.json")))
    args = p.parse_args()
    head = f"{'size':>6}{'way':>7}{'DAE+start':>11}{'integr.':>9}{'run':>8}{'total':>8}{'steps':>7}{'max |dx|':>11}"
    print(f"load {os.getloadavg()[0]:.2f}\n{head}\n" + "-" * len(head), flush=True)
    rows = []
    for size in args.sizes:
        pair = [one(size, way) for way in ("flat", "cells")]
        diff = float(np.abs(pair[0]["xf"] - pair[1]["xf"]).max())
        largest = float(np.abs(pair[0]["xf"]).max())
        for r in pair:
            del r["xf"]
            r.update(max_state_difference=diff, max_state=largest)
            print(f"{size:>6}{r['way']:>7}{r['dae_and_start_s']:>11.3f}{r['integrator_s']:>9.3f}{r['integrate_s']:>8.3f}"
                  f"{r['total_s']:>8.3f}{r['steps']:>7}{diff:>11.1e}", flush=True)
            rows.append(r)
    machine = {"platform": platform.platform(), "python": platform.python_version(), "casadi": ca.__version__,
               "load": os.getloadavg()[0]}
    Path(args.json).write_text(json.dumps({"case": "NS-PIM exact, spin-up 4 rad/s in 15 s, 0-0.1 s, rtol 1e-6",
                                           "machine": machine, "rows": rows}, indent=1) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
