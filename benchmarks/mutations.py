"""Mutation check, run by hand: inject plausible bugs one at a time and see whether the tests fail.

    python benchmarks/mutations.py              # the fast subset with the channel/property tests
    python benchmarks/mutations.py --old        # the same subset without them (tests before issue 12)

Each mutation is a text replacement in a copy of the package (the worktree is never touched);
the tests run on the copy (``pytest -x -q``, PYTHONPATH set to it). A mutation is *killed* when
the tests fail. Prints a table and writes ``benchmarks/mutations.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (name, file, text, replacement)
MUTATIONS = [
    ("coriolis sign", "symbeam/energies.py", "2 * thd * (px * pyd - py * pxd)", "2 * thd * (py * pxd - px * pyd)"),
    ("tip rate from the deflection", "symbeam/energies.py",
     "vy_tip = ca.mtimes(sparse_dm(basis.transverse_sparse(end)), Bd)",
     "vy_tip = ca.mtimes(sparse_dm(basis.transverse_sparse(end)), B)"),
    ("tip u_x foreshortening sign", "symbeam/energies.py", "tip_ux = w1_tip - 0.5 * c[-1]", "tip_ux = w1_tip + 0.5 * c[-1]"),
    ("hub radius dropped", "symbeam/energies.py", "px = beam.hub_radius + quad.x + w1 + wc", "px = quad.x + w1 + wc"),
    ("prescribed hub torque sign", "symbeam/dae.py", 'tau = res[0] if kind == "prescribed" else drv',
     'tau = -res[0] if kind == "prescribed" else drv'),
    ("work of the torque on the wrong rate", "symbeam/dae.py", '"ode": ca.vertcat(qd, a, tau * qd[0])}',
     '"ode": ca.vertcat(qd, a, tau * qd[-1])}'),
    ("chunk clock shift dropped", "symbeam/integrate.py", 'given = {"x0": X[-1], "p": np.r_[grid[i], P[1:]], "z0": Z[-1]}',
     'given = {"x0": X[-1], "p": np.r_[0.0, P[1:]], "z0": Z[-1]}'),
    ("angular momentum from q", "symbeam/model.py", "momentum = ca.gradient(e.T, e.qd)[0]",
     "momentum = ca.gradient(e.T, e.q)[0]"),
    ("point load at x0 / L", "symbeam/bases/base.py", "return force * self.transverse(np.array([x0]))[0]",
     "return force * self.transverse(np.array([x0 / self.length]))[0]"),
    ("NS-PIM end smoothing domain a full cell", "symbeam/bases/nspim.py",
     "return np.concatenate([[h[0] / 2], (h[:-1] + h[1:]) / 2, [h[-1] / 2]])",
     "return np.concatenate([[h[0]], (h[:-1] + h[1:]) / 2, [h[-1] / 2]])"),
    ("optimiser torque-rate bound dropped", "symbeam/optimize/transcription.py", "        if p.rate_max is not None:\n",
     "        if False:\n"),
    ("strain channel without the axial energy", "symbeam/energies.py",
     "V = 0.5 * ca.dot(A, ca.mtimes(K1, A)) + 0.5 * ca.dot(B, ca.mtimes(K2, B))",
     "V = 0.5 * ca.dot(A, ca.mtimes(K1, A)) * 0 + 0.5 * ca.dot(B, ca.mtimes(K2, B))"),
    ("Hermite slope functions not scaled by h", "symbeam/bases/fem.py",
     "cols = [(-6 * s + 6 * s**2) / h, 1 - 4 * s + 3 * s**2, (6 * s - 6 * s**2) / h, 3 * s**2 - 2 * s]",
     "cols = [(-6 * s + 6 * s**2), 1 - 4 * s + 3 * s**2, (6 * s - 6 * s**2), 3 * s**2 - 2 * s]"),
    ("reference frequency with L^2", "symbeam/beam.py", "self.mass_per_length * self.length**4",
     "self.mass_per_length * self.length**2"),
    # the geometrically exact model
    ("exact: curvature cross product sign", "symbeam/bases/base.py", "kappa=(px * u2pp - py * u1pp) / stretch2",
     "kappa=(px * u2pp + py * u1pp) / stretch2"),
    ("exact: NS-PIM strain without the slope", "symbeam/bases/nspim.py", "eps = ca.sqrt(tx**2 + ty**2) - 1",
     "eps = tx - 1"),
    ("exact: NS-PIM clamp tangent tilted", "symbeam/bases/nspim.py", "ly = ca.vertcat(0 if fixed(0) else ty[0], ty)",
     "ly = ca.vertcat(0.01 if fixed(0) else ty[0], ty)"),
    ("exact: the linear strain energy", "symbeam/energies.py",
     "V = basis.centreline_strains(q[1:1 + nA], q[1 + nA:]).energy(beam.ES, beam.EI)", "pass"),
    ("exact: FEM keeps its linear bars", "symbeam/bases/fem.py",
     'return HermiteFEM(self.nodes, self.length, self.bc, axial="hermite")', "return self"),
    ("exact: AMM without the uniform strain", "symbeam/bases/amm.py",
     'return AssumedModes(self.modes, self.length, self.bc, self._n_axial, axial="complete")', "return self"),
    ("exact: end moment on the reversed rotation", "symbeam/static.py",
     "theta_end = psi + ca.atan2(ca.cos(psi) * ty - ca.sin(psi) * tx,", "theta_end = psi - ca.atan2(ca.cos(psi) * ty - ca.sin(psi) * tx,"),
    ("axial rate tolerance on the wrong states", "symbeam/simulate.py",
     "tol[first:first + model.basis.n_axial] *= AXIAL_RATE_TOLERANCE", "tol[1:1 + model.basis.n_axial] *= AXIAL_RATE_TOLERANCE"),
    ("reduction without the foreshortening shapes", "symbeam/bases/projected.py",
     "self.U = self._with_foreshortening(self.U, V)", "pass"),
    # large meshes and the equations assembled from cells
    ("implicit equations unscaled", "symbeam/dae.py", "alg = alg / s\n", "alg = alg / 1.0 + 0 * s\n"),
    ("accelerations without their roundoff floor", "symbeam/simulate.py",
     "floor = ROUNDOFF_MARGIN * acceleration_roundoff(model.beam, model.basis) if", "floor = 0.0 if"),
    ("hub acceleration inside the Cuthill-McKee search", "symbeam/dae.py", "return np.r_[order, dense].astype(int)",
     "return np.asarray(reverse_cuthill_mckee(S, symmetric_mode=True), dtype=int)"),
    ("start mass matrix without its hub row", "symbeam/start.py", "np.r_[values, first]", "np.r_[values, 0 * first]"),
    ("cell strain energy with the wrong sign", "symbeam/compact.py",
     "rq = rq + ca.gradient(V, Q)", "rq = rq - ca.gradient(V, Q)"),
    # the equations assembled from cells (compact code)
    ("cells: NS-PIM cell strain without the slope", "symbeam/bases/nspim.py",
     "eps = ca.sqrt(tx[1] ** 2 + ty[1] ** 2) - 1", "eps = tx[1] - 1"),
    ("cells: linear strains without the bending", "symbeam/compact.py",
     "stiff[1] * ca.dot(sdata[1], products)", "0 * ca.dot(sdata[1], products)"),
    ("cells: repeated expressions gathered as one", "symbeam/gathers.py",
     "computed.setdefault(e.element_hash(), (len(computed), e))[0]", "computed.setdefault(0, (len(computed), e))[0]"),
    ("cells: the scale's derivative dropped", "symbeam/dae.py",
     "J[7] = J[7] - ca.mtimes(alg_nominal, dsdp) / sv", "J[7] = J[7]"),
]

#: The fast subset (no code generation, no examples of the paper's long runs, no pools).
OLD = ["tests/test_dynamics.py", "tests/test_static.py", "tests/test_bases.py", "tests/test_modal.py",
       "tests/test_optimize.py"]
NEW = OLD + ["tests/test_channels.py", "tests/test_properties.py", "tests/test_exact.py",
             "tests/test_solver_accuracy.py", "tests/test_compact.py",
             "tests/test_reliability.py::test_the_newton_matrix_factorises_without_fill_at_any_step_size",
             "tests/test_reliability.py::test_the_start_mass_matrix_is_the_hessian_of_the_kinetic_energy"]


def run(tests: list[str], mutation=None) -> tuple[bool, float, str]:
    """Whether the tests fail on a copy with ``mutation`` applied, how long they took, and the
    first failing test."""
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp)
        for part in ("symbeam", "tests", "examples"):
            shutil.copytree(ROOT / part, copy / part)
        if mutation is not None:
            name, rel, old, new = mutation
            target = copy / rel
            text = target.read_text()
            if text.count(old) != 1:
                raise SystemExit(f"mutation {name!r}: the text to replace occurs {text.count(old)} times in {rel}")
            target.write_text(text.replace(old, new))
        env = {**os.environ, "PYTHONPATH": str(copy), "SYMBEAM_CACHE": str(copy / "cache")}
        start = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests],
                           cwd=copy, env=env, capture_output=True, text=True)
        first = next((ln.split()[1] for ln in p.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))), "")
        return p.returncode != 0, time.perf_counter() - start, first


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", action="store_true", help="only the tests that predate the channel tests")
    ap.add_argument("--only", help="run the mutations whose name contains this text")
    ap.add_argument("--out", help="the JSON to write (default benchmarks/mutations.json)")
    args = ap.parse_args(argv)
    tests = OLD if args.old else NEW
    failed, seconds, first = run(tests)
    if failed:
        raise SystemExit(f"the tests fail without a mutation ({first}): fix that first")
    print(f"control  {seconds:6.1f} s  (no mutation: the tests pass)", flush=True)
    rows = []
    for m in MUTATIONS:
        if args.only and args.only not in m[0]:
            continue
        killed, seconds, first = run(tests, m)
        rows.append({"mutation": m[0], "file": m[1], "killed": killed, "seconds": round(seconds, 1),
                     "caught_by": first})
        print(f"{'killed ' if killed else 'SURVIVED'} {seconds:6.1f} s  {m[0]:42s} {first}", flush=True)
    n = sum(r["killed"] for r in rows)
    print(f"{n}/{len(rows)} killed ({'old' if args.old else 'new'} subset: {' '.join(tests)})")
    out = Path(args.out) if args.out else ROOT / "benchmarks" / f"mutations{'_old' if args.old else ''}.json"
    out.write_text(json.dumps({"tests": tests, "rows": rows, "killed": n, "total": len(rows)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
