"""Speed and accuracy of the spin-up (Omega0 = 4 rad/s, 0-20 s, output every 0.01 s), run by hand.

For each basis and size: derivation time, code generation + compile time, the lines of the
generated C (equations, Jacobian, readout: assembled from cells, see symbeam.assembly.compact), simulate time on
the CasADi virtual machine and on generated C (the first run of a derived model, which also
builds the DAE and the integrator, and the best of ``--repeats`` further runs), the same on
the dense Newton matrix (``running_sums=False``, the setup before the running sums),
integrator steps, accuracy (max |tip u_y - ref| over 0-20 s, the reference being the same
model at rtol 1e-10 by IDAS; of the virtual machine's run, IDAS, and of the compiled run, its
default solver: Radau IIA) and a plain ``scipy.integrate.solve_ivp`` (Radau IIA, L-stable: its
BDF, of order up to 5, collapses the step like IDAS at orders 3-5; the same tolerances, per
state as symbeam's ``atol / x_scale``; the model's explicit right-hand side and its Jacobian
through CasADi) as the baseline, with the ratio to our best time. Prints a table and writes
``benchmarks/results.json``.

    python benchmarks/speed.py                              # the full set (about 45 min)
    python benchmarks/speed.py --models exact,full --nspim 21 --fem --amm   # the models side by side
    python benchmarks/speed.py --nspim 21 --fem --amm --no-scipy --t-end 5
    python benchmarks/speed.py --naive-t 2                  # also the naive IDAS setup, 0-2 s

``--compile-max-dofs``, ``--ref-max-dofs`` and ``--dense-max-dofs`` skip those parts above a
DOF count (reported as null).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from symbeam import cases
from symbeam.codegen.generate import functions, write_sources
from symbeam.assembly.dae import build_dae, compactable, system
from symbeam.model.hub_beam import HubBeamModel

HERE = Path(__file__).resolve().parent


def scipy_baseline(model, drive, grid, rtol, atol, max_s):
    """``solve_ivp(method="Radau")`` on the explicit form; returns (seconds, tip u_y or None)."""
    from scipy.integrate import solve_ivp
    gen = functions(build_dae(model, drive, "explicit"))
    rhs, jac, tip = gen.helpers[0], gen.helpers[1], gen.helpers[2]
    P = gen.sys_dae.parameters(model, drive)          # the clock shift (0), the beam's and the drive's values
    deadline = time.perf_counter() + max_s

    def f(t, x):
        if time.perf_counter() > deadline:
            raise TimeoutError
        return rhs(t, x, P).full().ravel()

    start = time.perf_counter()
    try:
        sol = solve_ivp(f, (grid[0], grid[-1]), np.zeros(gen.sys_dae.n_x), method="Radau", t_eval=grid,
                        rtol=rtol, atol=atol / gen.sys_dae.x_scale, jac=lambda t, x: jac(t, x, P).full())
    except TimeoutError:
        return None, None
    seconds = time.perf_counter() - start
    uy = np.array([float(tip(t, x, P)[1]) for t, x in zip(sol.t, sol.y.T)])
    return seconds, uy


def timed_runs(case, model, repeats, **kw):
    """First run (builds the DAE and the integrator) and the best of ``repeats`` more."""
    first = case.run(model, **kw)
    again = [case.run(model, **kw) for _ in range(repeats)]
    best = min(again, key=lambda r: r.meta["simulate_s"]) if again else first
    return first, best


def source_lines(model, drive) -> int:
    """Lines of the generated C (equations, Jacobian and readout) that ``compiled=True`` compiles."""
    sys_dae = system(model, drive, compact=compactable(model))
    with tempfile.TemporaryDirectory() as tmp:
        paths = write_sources(model, drive, Path(tmp) / "model", functions(sys_dae))
        return sum(len(p.read_text().splitlines()) for p in paths if p.suffix == ".c")


def bench(basis, size, coupling, args):
    case = cases.get("spinup-slow")
    row = {"basis": basis, "size": size, "model": coupling}
    model = HubBeamModel.build(basis, size, case.beam, coupling)
    row.update(dofs=model.dofs, derive_s=model.derive_s)
    kw = dict(t_end=args.t_end, dt=0.01, progress=False)
    first, vm = timed_runs(case, model, args.repeats, **kw)
    row.update(simulate_vm_first_s=first.meta["simulate_s"], simulate_vm_s=vm.meta["simulate_s"],
               steps=vm.meta["steps"])
    row.update(codegen_s=None, source_lines=None, simulate_c_first_s=None, simulate_c_s=None, c_vs_vm_m=None, accuracy_m=None,
               c_solver=None, c_steps=None, accuracy_c_m=None,
               simulate_vm_dense_s=None, scipy_s=None, speedup_vs_scipy=None, scipy_vs_ours_m=None)
    if model.dofs <= args.dense_max_dofs and model.equations.chained is not None:
        _, dense = timed_runs(case, model, 1, running_sums=False, **kw)
        row["simulate_vm_dense_s"] = dense.meta["simulate_s"]
    compiled = model.dofs <= args.compile_max_dofs
    if compiled:
        first_c, c = timed_runs(case, model, args.repeats, compiled=True, **kw)
        row.update(codegen_s=first_c.meta["codegen_s"], simulate_c_first_s=first_c.meta["simulate_s"],
                   simulate_c_s=c.meta["simulate_s"], c_vs_vm_m=float(np.abs(c["tip_uy"] - vm["tip_uy"]).max()),
                   source_lines=source_lines(model, case.drive), c_solver=c.meta["solver"], c_steps=c.meta["steps"])
    if model.dofs <= args.ref_max_dofs:
        # rtol 1e-10 and atol 1e-12 on the coordinates, with two floors: the algebraic
        # variables are outside the error test, and at 161 nodes their roundoff stalls IDAS's
        # corrector below 1e-6 (see symbeam.simulate); the rates of the stiff FEM 40 slopes
        # and axial DOFs stall it below ~1e-10 (from t = 6 s: 9201 steps for 0.05 s, 989
        # convergence failures; with 1e-10: 89 steps). The floors cost the reference little
        # accuracy: NS-PIM 21 with 1e-12 on the rates differs by 3e-7 m.
        s = system(model, case.drive)
        n = model.n                     # spin-up states: theta, the n - 1 coordinates, their rates, work
        atol = np.full(s.n_x, 1e-12)
        atol[n:2 * n - 1] = 1e-10
        floor = {"abstolv": list(atol) + [1e-6] * s.n_z}
        ref = case.run(model, rtol=1e-10, atol=1e-12, compiled=compiled, options=floor, **kw)
        row["accuracy_m"] = float(np.abs(vm["tip_uy"] - ref["tip_uy"]).max())
        if compiled:                    # the compiled run's default solver (radau) against the same
            row["accuracy_c_m"] = float(np.abs(c["tip_uy"] - ref["tip_uy"]).max())
    if not args.no_scipy:
        s, uy = scipy_baseline(model, case.drive, vm.t, 1e-6, 1e-8, args.scipy_max_s)
        row["scipy_s"] = s
        if s is not None:
            row["speedup_vs_scipy"] = s / (row["simulate_c_s"] or row["simulate_vm_s"])
            row["scipy_vs_ours_m"] = float(np.abs(uy - vm["tip_uy"]).max())
    return row


def naive_setup(args):
    """The setup the issue starts from: IDAS at its default BDF order (up to 5), scalar
    ``atol = 1e-9``, NS-PIM 21; integrated over ``--naive-t`` seconds only (it is that slow)."""
    case = cases.get("spinup-slow")
    model = HubBeamModel.build("nspim", 21, case.beam, "full")
    opts = {"max_order": 5, "max_num_steps": 10**7}
    res = case.run(model, t_end=args.naive_t, dt=0.01, atol=1e-9, progress=False, options=opts)
    ours = case.run(model, t_end=args.naive_t, dt=0.01, progress=False)
    return {"case": "nspim 21, IDAS max order 5, rtol 1e-6, atol 1e-9", "t_end": args.naive_t,
            "simulate_s": res.meta["simulate_s"], "steps": res.meta["steps"],
            "defaults_simulate_s": ours.meta["simulate_s"], "defaults_steps": ours.meta["steps"]}


def fmt(v, spec):
    return f"{v:{spec}}" if v is not None else "-"


COLUMNS = (("basis", "basis", "<6"), ("model", "model", ">12"), ("size", "size", ">5"), ("dofs", "DOFs", ">5"), ("derive_s", "derive", "8.3f"),
           ("codegen_s", "codegen", "8.1f"), ("source_lines", "lines", ">8"), ("simulate_vm_first_s", "VM 1st", "8.3f"),
           ("simulate_vm_s", "VM", "7.3f"), ("simulate_vm_dense_s", "VMdense", "8.3f"),
           ("simulate_c_first_s", "C 1st", "7.3f"), ("simulate_c_s", "C", "7.3f"), ("steps", "steps", ">6"),
           ("c_steps", "C steps", ">8"), ("accuracy_m", "accuracy", "10.2e"), ("accuracy_c_m", "C accur.", "10.2e"),
           ("scipy_s", "scipy", "8.2f"), ("speedup_vs_scipy", "speedup", "8.1f"))


def table(rows) -> str:
    width = lambda spec: int("".join(ch for ch in spec.split(".")[0] if ch.isdigit()))
    head = "".join(f"{title:>{width(spec)}}" if i else f"{title:<{width(spec)}}"
                   for i, (_, title, spec) in enumerate(COLUMNS))
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append("".join(fmt(r[key], spec) if r[key] is not None else f"{'-':>{width(spec)}}"
                             for key, _, spec in COLUMNS))
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nspim", type=int, nargs="*", default=[11, 21, 41, 81, 161])
    p.add_argument("--fem", type=int, nargs="*", default=[5, 10, 20, 40, 80])
    p.add_argument("--amm", type=int, nargs="*", default=[3, 5, 7])
    p.add_argument("--models", default="full",
                   help="comma list of models of the hierarchy (exact, full, first-order, zero; default full)")
    p.add_argument("--t-end", type=float, default=20.0)
    p.add_argument("--repeats", type=int, default=2, help="runs after the first; the best is reported")
    p.add_argument("--compile-max-dofs", type=int, default=10**9, help="no generated C above this many DOFs")
    p.add_argument("--ref-max-dofs", type=int, default=10**9, help="no rtol 1e-10 reference above this many DOFs")
    p.add_argument("--dense-max-dofs", type=int, default=160,
                   help="time the dense Newton matrix (running_sums=False) up to this many DOFs")
    p.add_argument("--no-scipy", action="store_true")
    p.add_argument("--scipy-max-s", type=float, default=300.0, help="give up the solve_ivp baseline after this")
    p.add_argument("--naive-t", type=float, default=0.0,
                   help="also time the naive IDAS setup (order 5, atol 1e-9) over this many seconds")
    p.add_argument("--out", type=Path, default=HERE / "results.json")
    args = p.parse_args(argv)
    machine = {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
               "cpus": os.cpu_count(), "python": platform.python_version(), "casadi": ca.__version__}
    rows = []
    write = lambda naive=None: args.out.write_text(json.dumps(
        {"case": "spinup-slow", "t_end": args.t_end, "machine": machine,
         "columns": {k: t for k, t, _ in COLUMNS}, "rows": rows, "naive": naive}, indent=1))
    print(table([]).splitlines()[0], flush=True)
    for basis, sizes in (("nspim", args.nspim), ("fem", args.fem), ("amm", args.amm)):
        for size in sizes:
            for coupling in args.models.split(","):
                rows.append(bench(basis, size, coupling, args))
                print(table(rows[-1:]).splitlines()[-1], flush=True)
                write()                  # after every row: a long run stopped early keeps its rows
    naive = naive_setup(args) if args.naive_t > 0 else None
    print()
    print(table(rows))
    if naive:
        print(f"\nnaive IDAS (order 5, atol 1e-9), NS-PIM 21, 0-{args.naive_t:g} s: {naive['simulate_s']:.2f} s, "
              f"{naive['steps']} steps; defaults: {naive['defaults_simulate_s']:.3f} s, {naive['defaults_steps']} steps")
    write(naive)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
