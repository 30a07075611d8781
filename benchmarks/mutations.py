"""Mutation check, run by hand: inject plausible bugs one at a time and see whether the tests fail.

    python benchmarks/mutations.py              # the fast subset with the channel/property tests
    python benchmarks/mutations.py --old        # the same subset without them (tests before issue 12)
    python benchmarks/mutations.py --from "residual amplitude" --tests tests/test_outputs.py  # a part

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
    ("coriolis sign", "symbeam/model/attachments.py", "2 * thd * (px * pyd - py * pxd)", "2 * thd * (py * pxd - px * pyd)"),
    ("tip rate from the deflection", "symbeam/model/energies.py",
     "vy_tip = ca.mtimes(sparse_dm(basis.transverse_sparse(end)), Bd)",
     "vy_tip = ca.mtimes(sparse_dm(basis.transverse_sparse(end)), B)"),
    ("tip u_x foreshortening sign", "symbeam/model/energies.py", "tip_ux = w1_tip - 0.5 * c[-1]", "tip_ux = w1_tip + 0.5 * c[-1]"),
    ("hub radius dropped", "symbeam/model/energies.py", "px = beam.hub_radius + quad.x + w1 + wc", "px = quad.x + w1 + wc"),
    ("prescribed hub torque sign", "symbeam/assembly/dae.py", 'tau = res[0] if kind == "prescribed" else drv',
     'tau = -res[0] if kind == "prescribed" else drv'),
    ("work of the torque on the wrong rate", "symbeam/assembly/dae.py", '"ode": ca.vertcat(qd, a, *power, tau * qd[0])}',
     '"ode": ca.vertcat(qd, a, *power, tau * qd[-1])}'),
    ("chunk clock shift dropped", "symbeam/simulation/integrate.py", 'given = {"x0": X[-1], "p": np.r_[grid[i], P[1:]], "z0": Z[-1]}',
     'given = {"x0": X[-1], "p": np.r_[0.0, P[1:]], "z0": Z[-1]}'),
    ("angular momentum from q", "symbeam/model/hub_beam.py", "momentum = ca.gradient(e.T, e.qd)[0]",
     "momentum = ca.gradient(e.T, e.q)[0]"),
    ("point load at x0 / L", "symbeam/bases/base.py", "return force * self.transverse(np.array([x0]))[0]",
     "return force * self.transverse(np.array([x0 / self.length]))[0]"),
    ("NS-PIM end smoothing domain a full cell", "symbeam/bases/nspim.py",
     "return np.concatenate([[h[0] / 2], (h[:-1] + h[1:]) / 2, [h[-1] / 2]])",
     "return np.concatenate([[h[0]], (h[:-1] + h[1:]) / 2, [h[-1] / 2]])"),
    ("optimiser torque-rate bound dropped", "symbeam/control/optimize/transcription.py",
     "        if p.rate_max is not None and nu > 1:\n", "        if False:\n"),
    ("strain channel without the axial energy", "symbeam/model/energies.py",
     "strain = 0.5 * ca.dot(A, ca.mtimes(K1, A)) + 0.5 * ca.dot(B, ca.mtimes(K2, B))",
     "strain = 0.5 * ca.dot(A, ca.mtimes(K1, A)) * 0 + 0.5 * ca.dot(B, ca.mtimes(K2, B))"),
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
    ("exact: the linear strain energy", "symbeam/model/energies.py",
     "    if strains is not None:\n        strain = strains.energy(beam.ES, beam.EI)\n",
     "    if False:\n        pass\n"),
    ("exact: FEM keeps its linear bars", "symbeam/bases/fem.py",
     'return HermiteFEM(self.nodes, self.length, self.bc, axial="hermite")', "return self"),
    ("exact: AMM without the uniform strain", "symbeam/bases/amm.py",
     'return AssumedModes(self.modes, self.length, self.bc, self._n_axial, axial="complete")', "return self"),
    ("exact: end moment on the reversed rotation", "symbeam/analysis/static.py",
     "theta_end = psi + ca.atan2(ca.cos(psi) * ty - ca.sin(psi) * tx,", "theta_end = psi - ca.atan2(ca.cos(psi) * ty - ca.sin(psi) * tx,"),
    ("axial rate tolerance on the wrong states", "symbeam/simulation/tolerances.py",
     "tol[first - 1 + model.axial_coordinates] *= AXIAL_RATE_TOLERANCE",
     "tol[model.axial_coordinates] *= AXIAL_RATE_TOLERANCE"),
    ("reduction without the foreshortening shapes", "symbeam/bases/projected.py",
     "self.U = self._with_foreshortening(self.U, V)", "pass"),
    # large meshes and the equations assembled from cells
    ("implicit equations unscaled", "symbeam/assembly/dae.py", "alg = alg / s\n", "alg = alg / 1.0 + 0 * s\n"),
    ("accelerations without their roundoff floor", "symbeam/simulation/tolerances.py",
     "floor = ROUNDOFF_MARGIN * model.acceleration_roundoff", "floor = 0.0"),
    ("hub acceleration inside the Cuthill-McKee search", "symbeam/assembly/ordering.py", "return np.r_[order, dense].astype(int)",
     "return np.asarray(reverse_cuthill_mckee(S, symmetric_mode=True), dtype=int)"),
    ("start mass matrix without its hub row", "symbeam/simulation/start.py", "np.r_[values, first]", "np.r_[values, 0 * first]"),
    ("cell strain energy with the wrong sign", "symbeam/assembly/cells.py",
     "rq = rq + ca.gradient(V, Q)", "rq = rq - ca.gradient(V, Q)"),
    # the equations assembled from cells (compact code)
    ("cells: NS-PIM cell strain without the slope", "symbeam/bases/nspim.py",
     "eps = ca.sqrt(tx[1] ** 2 + ty[1] ** 2) - 1", "eps = tx[1] - 1"),
    ("cells: linear strains without the bending", "symbeam/assembly/cells.py",
     "stiff[1] * ca.dot(sdata[1], products)", "0 * ca.dot(sdata[1], products)"),
    ("cells: repeated expressions gathered as one", "symbeam/assembly/gathers.py",
     "computed.setdefault(e.element_hash(), (len(computed), e))[0]", "computed.setdefault(0, (len(computed), e))[0]"),
    ("cells: the scale's derivative dropped", "symbeam/assembly/compact.py",
     "J[7] = J[7] - ca.mtimes(alg_nominal, dsdp) / sv", "J[7] = J[7]"),
    # the numbers a user reads: files, tables, summaries, the optimiser's measure, end conditions, options
    ("residual amplitude scaled", "symbeam/simulation/result.py", "return float((y.max() - y.min()) / 2)",
     "return float((y.max() - y.min()) / 2.2)"),
    ("table amplitude scaled", "symbeam/analysis/compare.py", '"amplitude": amp,', '"amplitude": amp and 1.1 * amp,'),
    ("table error against the method's own amplitude", "symbeam/analysis/compare.py", "abs(amp - ref_amp) / ref_amp if",
     "abs(amp - ref_amp) / amp if"),
    ("JSON tip rate filled with the deflection", "symbeam/simulation/result.py", '"tip_vy": c["tip_vy"]', '"tip_vy": c["tip_uy"]'),
    ("JSON strain energy filled with the kinetic", "symbeam/simulation/result.py", '"strain": c["strain"]', '"strain": c["kinetic"]'),
    ("CSV tip rate column filled with the deflection", "symbeam/simulation/result.py",
     "[repr(float(self.channels[k][i])) for k in columns]",
     '[repr(float(self.channels["tip_uy" if k == "tip_vy" else k][i])) for k in columns]'),
    ("NPZ rates saved as the coordinates", "symbeam/simulation/result.py", "q=self.q, qd=self.qd,", "q=self.q, qd=self.q,"),
    ("one beam's tip rate from its deflection", "symbeam/simulation/result.py", '"tip_rate": self["tip_vy"]',
     '"tip_rate": self["tip_uy"]'),
    ("summary: final tip u_x shows u_y", "symbeam/cli/commands/_common.py", "f\"{res['tip_ux'][-1]:.6e}\"",
     "f\"{res['tip_uy'][-1]:.6e}\""),
    ("summary: max |tip u_y| without the modulus", "symbeam/cli/commands/_common.py",
     "f\"{abs(res['tip_uy']).max():.6e}\"", "f\"{res['tip_uy'].max():.6e}\""),
    ("sweep: peak without the modulus", "symbeam/cli/commands/sweep.py", 'float(np.abs(res["tip_uy"]).max())',
     'float(res["tip_uy"].max())'),
    ("sweep: residual amplitude over the whole run", "symbeam/cli/commands/sweep.py",
     'float(res.amplitude("tip_uy", start, t_end))', 'float(res.amplitude("tip_uy", 0.0, t_end))'),
    ("vibration energy: strain energy halved", "symbeam/control/optimize/measures.py", "[e.V + e.T - H**2 / (2 * M00)]",
     "[0.5 * e.V + e.T - H**2 / (2 * M00)]"),
    ("vibration energy: rigid part without its half", "symbeam/control/optimize/measures.py",
     "[e.V + e.T - H**2 / (2 * M00)]", "[e.V + e.T - H**2 / M00]"),
    ("verification: residual amplitude from t = 0", "symbeam/control/optimize/verify.py",
     "residual_amplitude=max(res.amplitude(c, T_f, T_f + after) for c in tips)",
     "residual_amplitude=max(res.amplitude(c, 0.0, T_f + after) for c in tips)"),
    ("NS-PIM: clamped right end curvature branch", "symbeam/bases/nspim.py",
     "np.vstack([slope, np.zeros(n) if self.bc[1].fixes_slope else slope[-1]])", "np.vstack([slope, slope[-1]])"),
    ("NS-PIM exact: clamped right end tangent free", "symbeam/bases/nspim.py",
     "ry = ca.vertcat(ty, 0 if fixed(1) else ty[-1])", "ry = ca.vertcat(ty, ty[-1])"),
    ("FEM: right end slope never fixed", "symbeam/bases/fem.py",
     "keep[-2], keep[-1] = not right.fixes_deflection, not right.fixes_slope",
     "keep[-2], keep[-1] = not right.fixes_deflection, True"),
    ("AMM: a sliding end without its shear condition", "symbeam/bases/amm.py", "End.SLIDING: (1, 3)", "End.SLIDING: (1, 2)"),
    ("exact reference: clamped-simply deflection doubled", "symbeam/analysis/closed_form.py",
     "np.array([0, 0, 3, -5, 2]) / 48", "np.array([0, 0, 3, -5, 2]) / 24"),
    ("static CLI: reference on a unit length", "symbeam/cli/commands/static.py", "EI=args.EI, L=args.length,",
     "EI=args.EI, L=1.0,"),
    ("natural frequencies: (EI, rho S) swapped", "symbeam/analysis/static.py", "            EI, rhoS = beam\n",
     "            rhoS, EI = beam\n"),
    ("Campbell: gyroscopic option ignored", "symbeam/analysis/modal/studies.py",
     "m = modal_analysis(model, gamma=float(gamma), gyroscopic=gyroscopic)",
     "m = modal_analysis(model, gamma=float(gamma), gyroscopic=True)"),
    ("Campbell: first axial mode from the second", "symbeam/analysis/modal/studies.py", "float(m.omega_bar[axial[0]])",
     "float(m.omega_bar[axial[-1]])"),
    ("reference frequencies: in-plane option inverted", "symbeam/analysis/modal/reference.py",
     "(gamma**2 if inplane else 0.0)", "(gamma**2 if not inplane else 0.0)"),
    # large deflection at other end conditions, options at both settings
    ("NS-PIM exact: guided right end's tangent along x free (equivalent: the end's angle stays 0)",
     "symbeam/bases/nspim.py", "rx = ca.vertcat(tx, 1 if fixed(1) else tx[-1])", "rx = ca.vertcat(tx, tx[-1])"),
    ("a sliding end does not hold its slope", "symbeam/bc.py", "return self in (End.CLAMPED, End.SLIDING)",
     "return self is End.CLAMPED"),
    ("static: a point force's work at the mirrored point", "symbeam/bases/base.py",
     "return force * self.transverse(np.array([x0]))[0]",
     "return force * self.transverse(np.array([self.length - x0]))[0]"),
    ("linearize: the state's accelerations without its torque", "symbeam/analysis/linear.py",
     "jac(q0, qd0, np.zeros(n), tau)[2:5:2]", "jac(q0, qd0, np.zeros(n), 0.0)[2:5:2]"),
    ("robust: the mean minimised for the worst case", "symbeam/control/optimize/transcription.py",
     'bounded = p.objective == "time" or (C > 1 and p.robust_measure == "worst")',
     'bounded = p.objective == "time" or (C > 1 and p.robust_measure == "sum")'),
    # the run's overhead (issue 23, fourth round): the readout's loop in C, the drive evaluated once,
    # the command line's lazy imports and its FEM size
    ("run overhead: the readout's blocks all from the first point", "symbeam/simulation/radau.py",
     "_pointer(a[first * k:])", "_pointer(a[first:])"),
    ("run overhead: a sparse readout output packed at the front", "symbeam/simulation/radau.py",
     "d[:, entries] = o", "d[:, :o.shape[1]] = o"),
    ("run overhead: the hub acceleration taken from the drive's rate", "symbeam/simulation/readout.py",
     "np.asarray(drive_at[1], dtype=float)", "np.asarray(drive_at[0], dtype=float)"),
    ("run overhead: the plot formats queried on every run", "symbeam/cli/commands/_common.py",
     '"npz": (), "plot": plot_suffixes})', '"npz": (), "plot": plot_suffixes()})'),
    ("run overhead: optimize's --elements ignored", "symbeam/cli/commands/optimize.py",
     "        return args.elements\n", "        return 11\n"),
    # the slew of several beams on one hub
    ("several beams: the projector's blocks the first beam's for every beam", "symbeam/control/optimize/reduction.py",
     "model.field_blocks, reduced.field_blocks)", "model.field_blocks[:1] * 9, reduced.field_blocks)"),
    ("several beams: the residual vibration of the first tip only", "symbeam/control/optimize/verify.py",
     'tips = [f"tip_uy[{i + 1}]" for i in range(k)] if k > 1 else ["tip_uy"]', 'tips = ["tip_uy"]'),
    ("several beams: a named parameter set on the first beam", "symbeam/model/hub_beam.py",
     "beams[k] = beams[k].replace(**{field: float(value)})", "beams[0] = beams[0].replace(**{field: float(value)})"),
    # the stages of the pipeline: the layering, simulate's phases, the DAE built once
    ("stages: an import climbing from the model to the simulation", "symbeam/model/energies.py",
     "from .structure import", "from ..simulation import result  # noqa\nfrom .structure import"),
    ("stages: the start's hub rate not the drive's", "symbeam/simulation/simulate.py",
     '        qd0[0] = float(sys_dae.drive_terms(grid[0], np.zeros(sys_dae.drive_terms.nnz_in("x")), P)[0])', "        pass"),
    ("stages: IDAS started from zero rates under load", "symbeam/simulation/simulate.py",
     '    if built.solver == "idas" and z0 is not None and np.any(z0 != 0):', "    if False:"),
    ("stages: a failure's partial without its last point", "symbeam/simulation/simulate.py",
     "    sys_dae, grid, n = built.sys_dae, request.grid, len(run.X)",
     "    sys_dae, grid, n = built.sys_dae, request.grid, max(len(run.X) - (run.error is not None), 1)"),
    ("stages: the flat explicit Jacobian's solve without its sign", "symbeam/assembly/explicit.py",
     '    solve = lambda b: -ca.solve(Mm, ca.densify(b), "ldl")', '    solve = lambda b: ca.solve(Mm, ca.densify(b), "ldl")'),
    ("stages: the flat explicit Jacobian without the drive's rate in t", "symbeam/assembly/explicit.py",
     "ca.vertcat(st, solve(rt), *ex[1:2])", "ca.vertcat(0 * st, solve(rt), *ex[1:2])"),
    ("stages: a compiled run's C from the flat equations", "symbeam/assembly/dae.py",
     '    if purpose == "vm" or purpose == "run" and form != "implicit":', '    if purpose in ("vm", "run"):'),
    ("stages: the roundoff floor on one acceleration fewer", "symbeam/simulation/tolerances.py",
     "ztol[accelerations < sys_dae.n_accelerations] = ", "ztol[accelerations < sys_dae.n_accelerations - 1] = "),
    ("stages: a prescribed hub's accelerations one too many", "symbeam/assembly/dae.py",
     '        return (n - 1) // 2 if self.kind == "prescribed" else n // 2',
     '        return (n + 1) // 2 if self.kind == "prescribed" else n // 2'),
    ("stages: the library built from the run's DAE, not the source given", "symbeam/codegen/generate.py",
     "lambda: _build(model, drive, source, lib.parent, lib, key, compiler)",
     "lambda: _build(model, drive, sys_dae, lib.parent, lib, key, compiler)"),
    # the optimiser on the slews users bring, the cache, the newer doors
    ("slews: the reduction's modes without the tip body's mass", "symbeam/bases/projected.py",
     "parent.transverse_mass(1.0) + dM", "parent.transverse_mass(1.0)"),
    ("slews: the tip body's rotary inertia left out of its mass", "symbeam/bases/projected.py",
     "return m * np.outer(sa, sb) + J * np.outer(ra, rb)", "return m * np.outer(sa, sb)"),
    ("slews: the tip body's offset lever dropped from the hub coupling", "symbeam/bases/projected.py",
     "R = self.hub_radius + self.length + d", "R = self.hub_radius + self.length"),
    ("slews: the projector without the tip body", "symbeam/control/optimize/reduction.py",
     "gram, cross = gram + tip_mass(red.tip, red, red), cross + tip_mass(red.tip, red, full)", "pass"),
    ("slews: a worse pass taken as the best", "symbeam/control/optimize/correction.py",
     "if self.best is None or energy < self.best[2]:", "if True:"),
    ("slews: the kinematics chosen by the most vibration", "symbeam/control/optimize/solve.py",
     "if best is None or rank < best[2]:", "if best is None or rank > best[2]:"),
    ("slews: the rigid minimum time without its factor 2", "symbeam/control/optimize/report.py",
     "t_min = 2 * math.sqrt(abs(p.dtheta) * rigid_inertia(p.model) / p.tau_max)",
     "t_min = math.sqrt(abs(p.dtheta) * rigid_inertia(p.model) / p.tau_max)"),
    ("slews: the bound's share at 99 % of the torque's magnitude", "symbeam/control/optimize/report.py",
     "share = float(np.mean(np.abs(sol.torque(t)) >= 0.99 * p.tau_max))", "share = float(np.mean(sol.torque(t) >= 0.99 * p.tau_max))"),
    ("cache: a truncated library passing as whole", "symbeam/codegen/cache.py",
     "return shoff > 0 and shoff + shentsize * shnum <= size", "return shoff > 0"),
    ("cache: the integrator's library not verified", "symbeam/simulation/radau.py",
     "    return load_or_build(target, build,",
     "    return _declared(ctypes.CDLL(str(target))) if target.exists() else load_or_build(target, build,"),
    # (a sweep's grid left uncounted is not listed: the test's grid of 19,802 points then runs, a
    # failure by time rather than by an assertion)
    ("cache: a rebuilt library loaded under the name the process had", "symbeam/codegen/cache.py",
     "path = fresh_name(lib) if attempt else lib", "path = lib"),
    ("doors: a sweep resumed whatever its case", "symbeam/cli/commands/sweep.py", "    if old != case:", "    if False:"),
    # the 3-D model (symbeam/model/spatial.py, the strains in space, the families)
    ("3d: precone sign in X", "symbeam/model/spatial.py", "return [a + cb * v[0] - sb * v[2], v[1], sb * v[0] + cb * v[2]]",
     "return [a + cb * v[0] + sb * v[2], v[1], sb * v[0] + cb * v[2]]"),
    ("3d: flapwise speed dropped", "symbeam/model/spatial.py",
     "speed2(qd[0], p[0], p[1], pd[0], pd[1]) + pd[2] ** 2)", "speed2(qd[0], p[0], p[1], pd[0], pd[1]))"),
    ("3d: tip spin's axial part kept", "symbeam/model/spatial.py", "float(i == 2) - t[2] * t[i] / t2", "float(i == 2)"),
    ("3d: tip turn sign", "symbeam/model/spatial.py", "+ cross[i] / t2 for i in range(3)]",
     "- cross[i] / t2 for i in range(3)]"),
    ("3d: gravity along Z sign", "symbeam/model/spatial.py", "- mass * beam.gravity_z * P[2]",
     "+ mass * beam.gravity_z * P[2]"),
    ("3d: gravity's wc without flap", "symbeam/model/spatial.py",
     "(ca.dot(B, ca.mtimes(Hg, B)) + ca.dot(C, ca.mtimes(Hg, C)))", "ca.dot(B, ca.mtimes(Hg, B))"),
    ("3d: tip wc without flap", "symbeam/model/spatial.py",
     "return -0.5 * (ca.dot(B, ca.mtimes(H, B)) + ca.dot(C, ca.mtimes(H, C)))", "return -0.5 * ca.dot(B, ca.mtimes(H, B))"),
    ("3d: flap bending energy halved", "symbeam/model/spatial.py",
     "+ 0.5 * beam.EI * (ca.dot(B, ca.mtimes(K2, B)) + ca.dot(C, ca.mtimes(K2, C)))",
     "+ 0.5 * beam.EI * (ca.dot(B, ca.mtimes(K2, B)) + 0.5 * ca.dot(C, ca.mtimes(K2, C)))"),
    ("3d: flap damping dropped", "symbeam/model/spatial.py", " + ca.dot(Cd, ca.mtimes(K2, Cd)))", ")"),
    ("3d: first-order truncation misses flap", "symbeam/model/spatial.py", "range(first, first + nA + 2 * nB)",
     "range(first, first + nA + nB)"),
    ("3d: tip u_z without the stretch", "symbeam/model/spatial.py", "ux, uy, uz = to_mount((d1 + wc_end, d2, d3), cb, sb)",
     "ux, uy, uz = to_mount((d1 + wc_end, d2, d3), cb, 0 * sb)"),
    ("3d: foreshortening without flap", "symbeam/model/integrals.py",
     "return s2 if C is None else s2 + ca.mtimes(self.slope, C) ** 2", "return s2"),
    ("3d: curvature x component sign", "symbeam/bases/strains.py", "py * u3pp - pz * u2pp", "py * u3pp + pz * u2pp"),
    ("3d: curvature y component dropped", "symbeam/bases/strains.py", "pz * u1pp - px * u3pp)", "0 * pz)"),
    ("3d: nspim turn's cross product sign", "symbeam/bases/nspim.py", "ly * rz - lz * ry,", "lz * ry - ly * rz,"),
    ("3d: nspim turn without its floor", "symbeam/bases/nspim.py", "ca.fmax(sum(c**2 for c in cross), 1e-300)",
     "sum(c**2 for c in cross)"),
    ("3d: flap scales wrong", "symbeam/model/hub_beam.py", "b.coordinate_scales()[b.n_axial:] if self.dims == 3",
     "b.coordinate_scales()[:b.n_transverse] if self.dims == 3"),
    ("3d: families not split", "symbeam/analysis/modal/families.py", "for A in (lin.M, lin.G, lin.K)) >= 1e-13",
     "for A in (lin.M, lin.G, lin.K)) >= 0"),
    ("3d: planar precone accepted", "symbeam/model/structure.py", "        if self.dims == 2:\n            for k, m",
     "        if self.dims == 0:\n            for k, m"),
    ("3d: statics' force component swapped", "symbeam/analysis/spatial_static.py",
     "return sum(f * t for f, t in zip(F, tip))", "return sum(f * t for f, t in zip(F[::-1], tip))"),
    # the section's frame (symbeam/model/section.py, the strains with the frame, the torsion family)
    ("section: reference twist's sign", "symbeam/bases/strains.py", "return -w[0] / (1 + t[0])", "return w[0] / (1 + t[0])"),
    ("section: flap and lag stiffnesses swapped", "symbeam/bases/strains.py",
     "+ f * ca.dot(w[2], flap**2) + l * ca.dot(w[2], lag**2))", "+ l * ca.dot(w[2], flap**2) + f * ca.dot(w[2], lag**2))"),
    ("section: pitch turns the other way", "symbeam/bases/strains.py",
     "return [c * a + s * b for a, b in zip(r2, r3)], [-s * a + c * b for a, b in zip(r2, r3)]",
     "return [c * a - s * b for a, b in zip(r2, r3)], [s * a + c * b for a, b in zip(r2, r3)]"),
    ("section: twist damping dropped", "symbeam/bases/strains.py", "return self._weighted(*rates, d_eps, d_K, d_K, d_K)",
     "return self._weighted(*rates, d_eps, 0.0, d_K, d_K)"),
    ("section: the hub's spin about the section's axis dropped", "symbeam/model/section.py",
     "return thd * (sb * t[0] + cb * t[2]) + twist_rate", "return twist_rate"),
    ("section: torsional inertia halved", "symbeam/model/section.py", "T = 0.5 * beam.torsional_inertia *",
     "T = 0.25 * beam.torsional_inertia *"),
    ("section: tip polar inertia dropped", "symbeam/beam.py",
     "return [[self.tip_polar_inertia, j12, j13], [j12, self.tip_inertia, j23], [j13, j23, j33]]",
     "return [[0.0, j12, j13], [j12, self.tip_inertia, j23], [j13, j23, j33]]"),
    ("section: first-order cross stiffness sign", "symbeam/model/section.py", "+ 2 * (lag - flap) * c * s * bc",
     "- 2 * (lag - flap) * c * s * bc"),
    ("section: tip twist read at the root", "symbeam/model/section.py", "row = sparse_dm(basis.twist_sparse(np.array([basis.length])))",
     "row = sparse_dm(basis.twist_sparse(np.array([0.0])))"),
    ("section: nspim's reference twist dropped", "symbeam/bases/nspim.py",
     "+ reference_twist(unit, [c[1:] for c in mid])) / h", ") / h"),
    ("section: torsion family called lag", "symbeam/analysis/modal/eigen.py", '("axial", "flap", "lag", "torsion")[k]',
     '("axial", "flap", "lag", "lag")[k]'),
    ("section: statics' pitch ignored", "symbeam/analysis/spatial_static.py",
     'section_strains(A, B, C, Phi, section["pitch"])', "section_strains(A, B, C, Phi)"),
    ("section: tip tensor's products dropped", "symbeam/model/section.py",
     "full = 0.5 * sum(J[i][k] * w[i] * w[k] for i in range(3) for k in range(3))",
     "full = 0.5 * sum(J[i][i] * w[i] ** 2 for i in range(3))"),
    ("section: cells' axes without the reference turn", "symbeam/assembly/section_cells.py",
     "e2, e3 = kb[1] - t[1] * r, kb[2] - t[2] * r", "e2, e3 = kb[1], kb[2]"),

    # the optimiser's simulations by Radau (benchmarks/mutations_integrator.json)
    ("integrator: Radau's tolerance loosened", "symbeam/control/optimize/correction.py",
     'INTEGRATORS = {True: ("radau", 1e-9, 1e-11)', 'INTEGRATORS = {True: ("radau", 1e-6, 1e-8)'),
    ("integrator: a pass worse within 5 % never settles", "symbeam/control/optimize/correction.py",
     "if energy < (1 + SETTLED) * self.best[2]:", "if energy < (1 - SETTLED) * self.best[2]:"),
    ("integrator: the verification ignores its rtol", "symbeam/control/optimize/correction.py",
     "return solver, r if rtol is None else rtol, a if atol is None else atol", "return solver, r, a"),
    ("integrator: the robust check reuses another integrator's response", "symbeam/control/optimize/robustness.py",
     'kwargs.get("atol")) == integrator()', 'kwargs.get("atol")) != ()'),
    ("integrator: the summary names IDAS always", "symbeam/control/optimize/report.py",
     "f\"verification ({self.optimised.simulation.meta['solver']}, ", "f\"verification (IDAS, "),
    ("integrator: the kinematics chosen by the uncorrected optimum alone", "symbeam/control/optimize/solve.py",
     'tried[kinematics] = min(tried[kinematics], once.stats.get("model_vibration_energy", math.inf))',
     "tried[kinematics] = tried[kinematics]"),
    ("integrator: the torque guess's notes said", "symbeam/control/optimize/solve.py",
     '        warnings.simplefilter("ignore", RuntimeWarning)\n        res = simulate(p.optimiser_model',
     '        warnings.simplefilter("default", RuntimeWarning)\n        res = simulate(p.optimiser_model'),
]

#: The fast subset (no code generation, no examples of the paper's long runs, no pools).
OLD = ["tests/test_dynamics.py", "tests/test_static.py", "tests/test_bases.py", "tests/test_modal.py",
       "tests/test_optimize.py"]
NEW = OLD + ["tests/test_channels.py", "tests/test_properties.py", "tests/test_exact.py",
             "tests/test_solver_accuracy.py", "tests/test_compact.py",
             "tests/test_reliability.py::test_the_newton_matrix_factorises_without_fill_at_any_step_size",
             "tests/test_reliability.py::test_the_start_mass_matrix_is_the_hessian_of_the_kinetic_energy",
             "tests/test_end_conditions.py", "tests/test_outputs.py", "tests/test_options.py",
             "tests/test_radau.py::test_points_evaluates_a_generated_function_at_every_point",
             "tests/test_reliability.py::test_a_run_without_a_plot_does_not_import_the_plotting_or_optimisation_libraries",
             "tests/test_structure_cli.py::test_optimize_takes_a_structure_file",
             "tests/test_phases.py", "tests/test_layout.py", "tests/test_explicit.py"]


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
    ap.add_argument("--from", dest="first", help="the mutations from the one whose name contains this text on")
    ap.add_argument("--tests", nargs="+", help="these test files instead of the subset")
    args = ap.parse_args(argv)
    tests = args.tests or (OLD if args.old else NEW)
    failed, seconds, first = run(tests)
    if failed:
        raise SystemExit(f"the tests fail without a mutation ({first}): fix that first")
    print(f"control  {seconds:6.1f} s  (no mutation: the tests pass)", flush=True)
    rows = []
    start = next((i for i, m in enumerate(MUTATIONS) if args.first and args.first in m[0]), 0)
    for m in MUTATIONS[start:]:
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
