"""The Radau IIA integrator in C (symbeam.simulation.radau, symbeam/c/symbeam_radau.c)."""

from __future__ import annotations

import os
import signal
import subprocess
import threading

import casadi as ca
import numpy as np
import pytest

from symbeam import HubBeamModel, SineTorque, SpinUp, cases, simulate
from symbeam.codegen.generate import find_compiler
from symbeam.errors import Interrupted, SimulationError
from symbeam.simulation.radau import Points, Radau, integrator_library

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler: the radau solver is C")
pytestmark = needs_cc


# --- a linear DAE with a closed-form solution ----------------------------------------------
M = np.array([[2.0, 0.3], [0.3, 1.0]])


def _oscillator(tmp_path):
    """Two masses on springs k1 (to ground) and k2 (between them), the first forced by
    F sin(2 t), in the layout of symbeam's implicit form: x = (q, v), z = a, 0 = M a + K q - f."""
    t, x, z, p = ca.SX.sym("t"), ca.SX.sym("x", 4), ca.SX.sym("z", 2), ca.SX.sym("p", 3)
    K = ca.vertcat(ca.horzcat(p[0] + p[1], -p[1]), ca.horzcat(-p[1], p[1]))
    alg = ca.mtimes(ca.DM(M), z) + ca.mtimes(K, x[:2]) - ca.vertcat(p[2] * ca.sin(2 * t), 0)
    dae = ca.Function("dae", [t, x, z, p, ca.SX(0, 1)], [ca.vertcat(x[2:], z), alg, ca.SX(0, 1), ca.SX(0, 1)],
                      ["t", "x", "z", "p", "u"], ["ode", "alg", "quad", "zero"])
    cwd = os.getcwd()
    try:
        os.chdir(tmp_path)
        cg = ca.CodeGenerator("osc.c")
        cg.add(dae)
        cg.add(dae.jacobian())
        cg.generate()
    finally:
        os.chdir(cwd)
    subprocess.run([find_compiler(), "-O1", "-fPIC", "-shared", str(tmp_path / "osc.c"), "-o",
                    str(tmp_path / "osc.so"), "-lm"], check=True)
    return tmp_path / "osc.so"


def _exact(P, times):
    """The forced response alone, q = V diag(1 / (w_i^2 - 4)) g sin(2 t) with q = V eta the
    modes (M^-1 K V = V diag(w_i^2)) and g = V^-1 M^-1 (F, 0): from q(0) = 0 and its velocity,
    no free vibration, so every component is smooth while the stiff mode is there."""
    K = np.array([[P[0] + P[1], -P[1]], [-P[1], P[1]]])
    w2, V = np.linalg.eig(np.linalg.solve(M, K))
    amp = V @ (np.linalg.solve(V, np.linalg.solve(M, [P[2], 0.0])) / (w2 - 4))
    return np.outer(np.sin(2 * times), amp), np.outer(2 * np.cos(2 * times), amp), np.outer(-4 * np.sin(2 * times), amp)


def test_meets_its_tolerance_on_a_linear_dae_with_a_closed_form_solution(tmp_path):
    """A stiff pair of masses (modes at 1.3 and 140 rad/s), forced at 2 rad/s: positions,
    velocities and accelerations (the algebraic variables, by dense output) within a small
    multiple of the tolerance of the closed form at every output, and the error falling with
    the tolerance (RADAU5's mapping: as 0.1 rtol^(2/3))."""
    lib, P, grid = _oscillator(tmp_path), np.array([3.0, 1e4, 1.0]), np.linspace(0, 10, 201)
    q, v, a = _exact(P, grid)
    errors = []
    for rtol in (1e-4, 1e-6, 1e-8):
        r = Radau(integrator_library(find_compiler(), str(tmp_path)), lib, 4, 2, 3, rtol, np.full(6, 1e-2 * rtol))
        r.start(0.0, 10.0, np.r_[q[0], v[0]], None, P)         # z0 solved at the start
        X, Z, status = r.outputs(grid[1:])
        assert status == 0 and len(X) == 200
        err = [np.abs(got - want[1:]).max() / np.abs(want).max() for got, want in ((X[:, :2], q), (X[:, 2:], v), (Z, a))]
        errors.append(max(err[:2]))
        assert max(err[:2]) < 0.1 * rtol ** (2 / 3), (rtol, err)
        assert err[2] < 10 * rtol ** (2 / 3), (rtol, err)
    assert errors[0] > 10 * errors[1] > 100 * errors[2]


def test_rejects_an_output_time_outside_the_integration(tmp_path):
    lib = _oscillator(tmp_path)
    r = Radau(integrator_library(find_compiler(), str(tmp_path)), lib, 4, 2, 3, 1e-6, np.full(6, 1e-8))
    r.start(0.0, 1.0, np.zeros(4), None, np.array([3.0, 1e4, 1.0]))
    assert r.outputs(np.array([0.5]))[2] == 0
    assert r.outputs(np.array([0.4]))[2] == -7                   # before the last output
    assert r.outputs(np.array([2.0]))[2] == -7                   # after t_end


# --- the hub-beam models ------------------------------------------------------------------
@pytest.mark.parametrize("basis,size", [("nspim", 7), ("fem", 3)])
def test_spin_up_agrees_with_idas_in_every_channel(basis, size):
    """Case A's spin-up (5 s) by radau and by IDAS at tight tolerances: every output channel,
    the accelerations' channel (the hub torque of the prescribed drive) included."""
    case = cases.get("spinup-slow")
    model = HubBeamModel.build(basis, size, case.beam)
    ref = simulate(model, case.drive, t_end=5.0, dt=0.05, rtol=1e-10, atol=1e-12, progress=False)
    res = simulate(model, case.drive, t_end=5.0, dt=0.05, solver="radau", progress=False)
    assert res.meta["solver"] == "radau" and res.meta["compiled"] and res.meta["status"] == "complete"
    assert 0 < res.meta["steps"] < 200
    np.testing.assert_allclose(res["tip_uy"], ref["tip_uy"], rtol=0, atol=1e-6)
    for name in ("theta", "omega", "tip_ux", "tip_vy", "torque", "kinetic", "strain", "angular_momentum", "work"):
        scale = np.abs(ref[name]).max()
        assert np.abs(res[name] - ref[name]).max() <= 1e-4 * scale + 1e-12, name


def test_torque_drive_conserves_the_energy_balance():
    """Hub torque, free hub angle: T + V equals the work of the torque (the DAE's last state)
    at every output, to the tolerance; the angle matches IDAS."""
    case = cases.get("torque-10")
    model = HubBeamModel.build("nspim", 5, case.beam)
    res = simulate(model, case.drive, t_end=12.0, dt=0.1, solver="radau", progress=False)
    balance = res["kinetic"] + res["strain"] - res["work"]
    assert np.abs(balance).max() <= 1e-5 * np.abs(res["work"]).max()
    ref = simulate(model, case.drive, t_end=12.0, dt=0.1, rtol=1e-10, atol=1e-12, progress=False)
    np.testing.assert_allclose(res["theta"], ref["theta"], rtol=0, atol=1e-5)
    assert np.abs(res["tip_uy"] - ref["tip_uy"]).max() <= 1e-4 * np.abs(ref["tip_uy"]).max()


def test_tighter_tolerances_converge_to_idas_reference():
    """The tip of NS-PIM 8's spin-up at rtol 1e-4, 1e-6, 1e-8 against IDAS at 1e-10: errors
    fall with the tolerance, and the default tolerances stay a tenth of the library's promise
    (1e-4 m of the tip against a run at rtol 1e-10) inside it."""
    model = HubBeamModel.build("nspim", 8)
    drive = SpinUp(4.0, 15.0)
    ref = simulate(model, drive, t_end=8.0, dt=0.05, rtol=1e-10, atol=1e-12, progress=False)
    err = [np.abs(simulate(model, drive, t_end=8.0, dt=0.05, solver="radau", rtol=r, atol=1e-2 * r,
                           progress=False)["tip_uy"] - ref["tip_uy"]).max() for r in (1e-4, 1e-6, 1e-8)]
    assert err[0] > err[1] > err[2] and err[1] < 1e-5


def test_failure_keeps_the_partial_trajectory():
    """The zero-order model diverges at 20 rad/s: a SimulationError whose partial trajectory
    ends before the failure, finite."""
    model = HubBeamModel.build("nspim", 5, coupling="zero")
    with pytest.raises(SimulationError) as info:
        simulate(model, SpinUp(20.0, 15.0), t_end=20.0, dt=0.1, solver="radau", progress=False)
    err = info.value
    assert err.partial.status == "failed" and 0 < err.partial.t[-1] <= err.t_fail < 20.0
    assert np.all(np.isfinite(err.partial["tip_uy"])) and "radau failed" in str(err)


def test_ctrl_c_stops_a_run_with_its_partial_trajectory():
    model = HubBeamModel.build("nspim", 11)
    simulate(model, SineTorque(), t_end=1.0, dt=0.1, solver="radau", progress=False)    # compiled once
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as info:
            simulate(model, SineTorque(), t_end=5000.0, dt=1.0, solver="radau", progress=False)
    finally:
        timer.cancel()
    err = info.value
    assert isinstance(err, Interrupted) and err.partial.status == "interrupted"
    assert 0 < err.partial.t[-1] < 5000 and np.all(np.isfinite(err.partial["theta"]))


def test_bad_options_are_named():
    model = HubBeamModel.build("nspim", 4)
    with pytest.raises(ValueError, match="not options of the radau solver"):
        simulate(model, SpinUp(), t_end=0.1, solver="radau", progress=False, options={"max_order": 2})


def test_without_a_compiler_runs_idas_with_a_warning(monkeypatch):
    monkeypatch.setattr("symbeam.codegen.generate.find_compiler", lambda: None)
    model = HubBeamModel.build("nspim", 4)
    with pytest.warns(RuntimeWarning, match="radau solver needs a C compiler"):
        res = simulate(model, SpinUp(), t_end=0.2, dt=0.05, solver="radau", progress=False)
    assert res.meta["solver"] == "idas"


def test_points_evaluates_a_generated_function_at_every_point(tmp_path, monkeypatch):
    """The readout's loop in C (sb_eval_points): a generated function with a dense and a sparse
    output at 7 points in blocks of 3, one input given a row a point and one shared, against the
    closed form; sizes that fit neither are refused."""
    import symbeam.simulation.radau
    monkeypatch.setattr(symbeam.simulation.radau, "POINTS_BLOCK", 3)
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    sparse = ca.SX(4, 1)
    sparse[1], sparse[3] = x[0] * x[2], p[1] - t
    f = ca.Function("pts", [t, x, p], [p[0] * ca.sin(t) + x[1], sparse], ["t", "x", "p"], ["a", "b"])
    cwd = os.getcwd()
    try:
        os.chdir(tmp_path)
        cg = ca.CodeGenerator("pts.c")
        cg.add(f)
        cg.generate()
    finally:
        os.chdir(cwd)
    lib = tmp_path / "pts.so"
    subprocess.run([find_compiler(), "-O1", "-fPIC", "-shared", str(tmp_path / "pts.c"), "-o", str(lib), "-lm"],
                   check=True)
    ts = np.linspace(0.0, 3.0, 7)
    xs = np.arange(21.0).reshape(7, 3) / 7
    P = np.array([2.5, -1.25])
    a, b = Points(ca.external("pts", str(lib)), lib, find_compiler())(7, ts, xs, P)
    np.testing.assert_allclose(a.ravel(), P[0] * np.sin(ts) + xs[:, 1], rtol=1e-15)
    assert b.shape == (7, 4)
    np.testing.assert_allclose(b, np.column_stack([0 * ts, xs[:, 0] * xs[:, 2], 0 * ts, P[1] - ts]), rtol=1e-15)
    with pytest.raises(ValueError, match="input x has 6 values"):
        Points(ca.external("pts", str(lib)), lib, find_compiler())(7, ts, xs[:2], P)


def test_compiled_readout_matches_the_virtual_machines_on_the_runs_states():
    """The readout a compiled run uses (the loop in C over the library's readout) against the
    CasADi virtual machine's readout of the model's own DAE, every channel, at the run's states
    with consistent algebraic variables."""
    from symbeam.assembly.dae import system
    from symbeam.simulation.evaluation import evaluate_columns
    from symbeam.simulation.start import initial_algebraic

    case = cases.get("spinup-slow")
    model = HubBeamModel.build("fem", 3, beam=case.beam, coupling="exact")
    res = simulate(model, case.drive, t_end=2.0, dt=0.1, compiled=True)
    sys_dae = system(model, case.drive, "implicit")
    (points,) = [v for v in sys_dae.cache.values() if isinstance(v, Points)]
    N, P = len(res.t), sys_dae.parameters(model, case.drive)
    X = np.column_stack([res.q[:, 0], res.q[:, 1:], res.qd[:, 1:], res["work"]])
    Z = np.array([initial_algebraic(model, sys_dae, res.q[k], res.qd[k], res.t[k], P) for k in range(N)])
    ours = points(N, res.t, X, Z, P)
    vm = evaluate_columns(sys_dae.readout, res.t, X, Z, np.tile(P, (N, 1)), cache={})
    assert len(ours) == len(vm) == 2 + len(sys_dae.channels)
    for name, a, b in zip(("q", "qd") + sys_dae.channels, ours, vm):
        assert a.shape == b.shape, name
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(b).max()), err_msg=name)
