"""Speed and accuracy of the spin-up (Omega0 = 4 rad/s, 0-20 s, output every 0.01 s), run by hand.

For each basis and size: derivation time, code generation + compile time, simulate time on
the CasADi virtual machine and on generated C, integrator steps, accuracy (max |tip u_y - ref|,
the reference being the same model at rtol 1e-10) and a plain ``scipy.integrate.solve_ivp``
(Radau IIA, L-stable: its BDF, of order up to 5, collapses the step like IDAS at orders 3-5;
same tolerances, the model's explicit right-hand side and its Jacobian through CasADi)
as the baseline. Prints a table and writes ``benchmarks/results.json``.

    python benchmarks/speed.py                              # the default (moderate) set
    python benchmarks/speed.py --nspim 11 21 41 81 161 --fem 5 10 20 40 80 --amm 3 5 7
    python benchmarks/speed.py --nspim 21 --no-scipy --t-end 5

Large sizes are slow to compile and to reference: ``--compile-max-dofs`` and ``--ref-max-dofs``
skip those parts above a DOF count (reported as null).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from symbeam import cases
from symbeam.codegen import functions
from symbeam.model import HubBeamModel

HERE = Path(__file__).resolve().parent


def scipy_baseline(model, drive, grid, rtol, atol, max_s):
    """``solve_ivp(method="Radau")`` on the explicit form; returns (seconds, tip u_y or None)."""
    from scipy.integrate import solve_ivp
    gen = functions(model, drive, "explicit")
    rhs, jac, tip = gen.helpers[0], gen.helpers[1], gen.helpers[2]
    deadline = time.perf_counter() + max_s

    def f(t, x):
        if time.perf_counter() > deadline:
            raise TimeoutError
        return rhs(t, x, 0.0).full().ravel()

    start = time.perf_counter()
    try:
        sol = solve_ivp(f, (grid[0], grid[-1]), np.zeros(gen.sys_dae.n_x), method="Radau", t_eval=grid,
                        rtol=rtol, atol=atol, jac=lambda t, x: jac(t, x, 0.0).full())
    except TimeoutError:
        return None, None
    seconds = time.perf_counter() - start
    uy = np.array([float(tip(t, x, 0.0)[1]) for t, x in zip(sol.t, sol.y.T)])
    return seconds, uy


def bench(basis, size, args):
    case = cases.get("spinup-slow")
    row = {"basis": basis, "size": size}
    model = HubBeamModel.build(basis, size, case.beam)
    row.update(dofs=model.dofs, derive_s=model.derive_s)
    kw = dict(t_end=args.t_end, dt=0.01, progress=False)
    vm = case.run(model, **kw)
    row.update(simulate_vm_s=vm.meta["simulate_s"], steps=vm.meta["steps"])
    row.update(codegen_s=None, simulate_c_s=None, accuracy_m=None, scipy_s=None, speedup_vs_scipy=None)
    if model.dofs <= args.compile_max_dofs:
        first = case.run(model, compiled=True, **kw)
        again = case.run(model, compiled=True, **kw)
        row.update(codegen_s=first.meta["codegen_s"], simulate_c_s=min(first.meta["simulate_s"], again.meta["simulate_s"]),
                   c_vs_vm_m=float(np.abs(again["tip_uy"] - vm["tip_uy"]).max()))
    if model.dofs <= args.ref_max_dofs:
        ref = case.run(model, rtol=1e-10, atol=1e-12, compiled=model.dofs <= args.compile_max_dofs, **kw)
        row["accuracy_m"] = float(np.abs(vm["tip_uy"] - ref["tip_uy"]).max())
    if not args.no_scipy:
        s, uy = scipy_baseline(model, case.drive, vm.t, 1e-6, 1e-8, args.scipy_max_s)
        row["scipy_s"] = s
        if s is not None:
            best = row["simulate_c_s"] or row["simulate_vm_s"]
            row["speedup_vs_scipy"] = s / best
            row["scipy_vs_ours_m"] = float(np.abs(uy - vm["tip_uy"]).max())
    return row


def fmt(v, spec):
    return f"{v:{spec}}" if v is not None else "-"


def table(rows) -> str:
    head = (f"{'basis':<6}{'size':>5}{'DOFs':>6}{'derive s':>10}{'codegen s':>11}{'sim VM s':>10}"
            f"{'sim C s':>9}{'steps':>7}{'accuracy m':>12}{'scipy s':>9}{'speedup':>9}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['basis']:<6}{r['size']:>5}{r['dofs']:>6}{r['derive_s']:>10.3f}{fmt(r['codegen_s'], '11.1f')}"
                     f"{r['simulate_vm_s']:>10.3f}{fmt(r['simulate_c_s'], '9.3f')}{r['steps']:>7}"
                     f"{fmt(r['accuracy_m'], '12.2e')}{fmt(r['scipy_s'], '9.2f')}{fmt(r['speedup_vs_scipy'], '9.1f')}")
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nspim", type=int, nargs="*", default=[11, 21, 41])
    p.add_argument("--fem", type=int, nargs="*", default=[5, 10, 20])
    p.add_argument("--amm", type=int, nargs="*", default=[3])
    p.add_argument("--t-end", type=float, default=20.0)
    p.add_argument("--compile-max-dofs", type=int, default=80, help="no generated C above this many DOFs")
    p.add_argument("--ref-max-dofs", type=int, default=80, help="no rtol 1e-10 reference above this many DOFs")
    p.add_argument("--no-scipy", action="store_true")
    p.add_argument("--scipy-max-s", type=float, default=600.0, help="give up the solve_ivp baseline after this")
    p.add_argument("--out", type=Path, default=HERE / "results.json")
    args = p.parse_args(argv)
    rows = []
    for basis, sizes in (("nspim", args.nspim), ("fem", args.fem), ("amm", args.amm)):
        for size in sizes:
            rows.append(bench(basis, size, args))
            print(table(rows[-1:]).splitlines()[-1], flush=True)
    print()
    print(table(rows))
    args.out.write_text(json.dumps({"case": "spinup-slow", "t_end": args.t_end, "rows": rows}, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
