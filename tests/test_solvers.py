"""The solvers against closed-form solutions and against each other; what a run keeps when it
stops (recorded as the integrator produces it, nothing integrated twice); the start's mass
matrix check on a large model."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse

from symbeam import AppliedTorque, HubBeamModel, PrescribedSpin, SimulationError, SpinUp, cases, simulate
from symbeam.simulation.simulate import SOLVERS

FREE = PrescribedSpin(0.0)                     # the hub held still: the beam vibrates freely


def _free_vibration(model: HubBeamModel, tip: float):
    """The linear free vibration of ``model`` released from rest in its first mode of vibration
    with ``tip`` m at the tip: ``q(t) = Phi cos(Omega t) Phi^T M q0`` from the mass and
    stiffness matrices at rest (the hub's row and column dropped: it is held). Released from
    a static deflection instead, every mode up to the mesh's highest (~1e4 rad/s, undamped)
    is excited, and a BDF method resolves them all: 24,526 IDAS steps for 4 s."""
    eom = model.eom
    zero = np.zeros(model.n)
    M = np.array(eom.mass_matrix(zero, zero))[1:, 1:]
    K = np.array(ca.Function("K", [eom.q], [ca.hessian(eom.V, eom.q)[0]])(zero))[1:, 1:]
    outputs = model.outputs
    names = ("tip_ux", "tip_uy", "tip_vy", "kinetic", "strain", "angular_momentum")
    q = ca.SX.sym("q", model.n)                   # the tip's transverse displacement per coordinate
    g = np.array(ca.Function("g", [q], [ca.jacobian(outputs(q, zero)[names.index("tip_uy")], q)])(zero)).ravel()[1:]
    w2, Phi = scipy.linalg.eigh(K, M)            # M-orthonormal modes
    q0 = Phi[:, 0] * tip / (g @ Phi[:, 0])
    omega, c = np.sqrt(w2), Phi.T @ M @ q0

    def tip_at(t):
        qt = (np.cos(np.outer(t, omega)) * c) @ Phi.T                  # rows: times
        qdt = -(np.sin(np.outer(t, omega)) * (omega * c)) @ Phi.T
        full = np.c_[np.zeros(len(t)), qt]
        rates = np.c_[np.zeros(len(t)), qdt]
        return np.array([float(outputs(a, b)[names.index("tip_uy")]) for a, b in zip(full, rates)])

    return np.r_[0.0, q0], tip_at, 2 * np.pi / omega.min()


@pytest.mark.parametrize("solver", SOLVERS)
def test_each_solver_meets_its_tolerance_on_a_free_vibration(solver):
    """FEM 4 released in its first mode with 1 mm at the tip, the hub held, on the ``zero``
    model (linear with the hub held: ``M q'' + K q = 0`` exactly): the closed-form modal
    solution over two periods. The global error stays within the local tolerance
    (``rtol`` of the motion plus ``atol``) summed over the steps (with a margin of 2: IDAS's
    default 3.2e-6 m in 488 steps against 5.4e-6 m), and falls with it."""
    model = HubBeamModel.build("fem", 4, coupling="zero")
    q0, tip_at, period = _free_vibration(model, 1e-3)
    errors = {}
    for rtol, atol in ((1e-6, 1e-8), (1e-8, 1e-10)):
        res = simulate(model, FREE, t_end=2 * round(period, 1), dt=0.01, q0=q0, solver=solver, rtol=rtol,
                       atol=atol, progress=False, compiled=solver == "radau")
        errors[rtol] = np.abs(res["tip_uy"] - tip_at(res.t)).max()
        assert errors[rtol] < 2 * res.meta["steps"] * (rtol * 1e-3 + atol), (rtol, errors[rtol], res.meta["steps"])
    assert errors[1e-8] < 0.1 * errors[1e-6]        # BDF2: as tol^(2/3), 21x; order 5: more
    assert abs(res["tip_uy"][0] - 1e-3) < 1e-12 and np.abs(res["tip_uy"]).max() < 1e-3 * (1 + 1e-6)


CHANNELS = ("tip_ux", "tip_uy", "tip_vy", "torque", "kinetic", "strain", "angular_momentum", "work")


@pytest.mark.parametrize("name", ["spinup-slow", "spinup-fast"])
def test_the_paper_cases_agree_across_solvers(name):
    """Cases A and B on FEM 4 (exact model), the first 3 s. At ``rtol = 1e-10`` IDAS (BDF2) and
    Radau IIA (order 5), two unrelated methods, give every channel to 1e-6 of its range
    (measured: 4e-7); at the default tolerances every solver is within 5e-4 of that range
    (measured: IDAS's tip velocity 1.9e-4, the worst) and the tip within 1e-4 m."""
    case = cases.get(name)
    model = HubBeamModel.build("fem", 4, case.beam, "exact")
    run = lambda solver, **kw: case.run(model, solver=solver, t_end=3.0, progress=False, compiled=solver == "radau", **kw)
    tight = {s: run(s, rtol=1e-10, atol=1e-12) for s in ("idas", "radau") if s in SOLVERS}
    ref = tight["idas"]
    assert ref["tip_uy"].min() < -0.01                  # the tip lags the accelerating hub
    for solver in SOLVERS:
        res = tight.get(solver)
        if res is not None:
            for channel in CHANNELS:
                assert np.abs(res[channel] - ref[channel]).max() < 1e-6 * np.ptp(ref[channel]), (solver, channel)
        res = run(solver)
        for channel in CHANNELS:
            assert np.abs(res[channel] - ref[channel]).max() < 5e-4 * np.ptp(ref[channel]), (solver, channel)
        assert np.abs(res["tip_uy"] - ref["tip_uy"]).max() < 1e-4


def test_a_failure_keeps_every_output_time_reached_without_a_rerun():
    """IDAS stopped by its step limit (500 steps an output interval: the last interval, 10 s,
    needs more): the partial trajectory, 0-10 s, is what a run ending at its last row
    computes (the rows the integrator wrote, not a re-run in pieces; the last row aside, where
    the shorter run stops its steps at its end instead of interpolating), and the failure is
    placed after its last row, within one output interval. A diverging run (the zero model at
    20 rad/s) is cut at its first bad row likewise."""
    model = HubBeamModel.build("nspim", 5)
    grid = np.r_[np.arange(0.0, 10.01, 0.5), 20.0]
    kw = dict(progress=False, options={"max_num_steps": 500})
    with pytest.raises(SimulationError) as info:
        simulate(model, SpinUp(4.0, 15.0), t=grid, **kw)
    err, partial = info.value, info.value.partial
    assert partial.status == "failed" and partial.t[-1] == 10.0 and "TOO_MUCH_WORK" in err.reason
    assert 10.0 < err.t_fail < 20.0
    again = simulate(model, SpinUp(4.0, 15.0), t=grid[:-1], **kw)
    for channel in ("tip_uy", "tip_ux", "torque", "strain"):
        assert np.allclose(again[channel][:-1], partial[channel][:-1], rtol=1e-12, atol=1e-15), channel
    with pytest.raises(SimulationError) as info:
        simulate(HubBeamModel.build("nspim", 5, coupling="zero"), SpinUp(20.0, 15.0), t_end=8.0, dt=0.1,
                 progress=False)
    err, partial = info.value, info.value.partial
    assert "diverged" in err.reason and 0.5 < partial.t[-1] <= err.t_fail <= partial.t[-1] + 0.1 + 1e-9
    assert np.all(np.isfinite(partial["tip_uy"]))


def test_a_run_starting_under_load_starts_from_consistent_derivatives():
    """A constant hub torque from t = 0 (the accelerations are not zero at the start): IDAS is
    given the start's state derivatives (from zero ones it failed its error test at t = 0 at
    rtol 1e-8), and the hub's angular momentum is the torque's impulse tau t (Euler's law for
    the whole system: the beam exerts no external moment)."""
    res = simulate(HubBeamModel.build("fem", 3), AppliedTorque(10.0), t_end=0.6, dt=0.1, rtol=1e-8, atol=1e-10,
                   progress=False)
    np.testing.assert_allclose(res["angular_momentum"], 10.0 * res.t, rtol=0, atol=1e-6)
    assert res["omega"][-1] > 0 and res["tip_uy"][-1] < 0          # the tip lags the hub it turns


def test_progress_is_drawn_while_the_integrator_runs(monkeypatch, capsys):
    """One integrator call, its progress read from the outputs it has written so far: lines
    before the end, and the same result as without progress."""
    monkeypatch.setattr("symbeam.simulation.integrate.PROGRESS_PERIOD", 0.002)
    model = HubBeamModel.build("fem", 4, coupling="exact")
    quiet = simulate(model, SpinUp(4.0, 15.0), t_end=6.0, dt=0.01, progress=False)
    shown = simulate(model, SpinUp(4.0, 15.0), t_end=6.0, dt=0.01, progress=True)
    times = [float(part.split("t =")[1].split("/")[0]) for part in capsys.readouterr().err.split("\r") if "t =" in part]
    assert times and min(times) < 6.0 and times == sorted(times)
    assert np.array_equal(quiet["tip_uy"], shown["tip_uy"])


def test_the_mass_check_of_a_large_model_finds_its_extreme_eigenvalues_and_refuses_a_singular_one():
    """Above 200 coordinates the start's mass matrix is checked by its factors and Lanczos
    (NS-PIM 120: 238 coordinates): the extreme eigenvalues are the dense spectrum's to 1e-3;
    shifted by its smallest eigenvalue (singular) or twice that (indefinite) it is refused."""
    from symbeam.simulation.checks import DENSE_SPECTRUM, MassFactors, _extreme_eigenvalues, check_mass
    from symbeam.simulation.start import mass_matrix_at
    model = HubBeamModel.build("nspim", 120, coupling="exact")
    zero = np.zeros(model.n)
    M = mass_matrix_at(model.equations, zero, zero, model.parameter_values, {})[1:, 1:]
    assert M.shape[0] > DENSE_SPECTRUM
    w = np.linalg.eigvalsh(M.toarray())
    factors = check_mass(model, M)
    lo, hi = _extreme_eigenvalues(M, factors)
    assert lo == pytest.approx(w[0], rel=1e-3) and hi == pytest.approx(w[-1], rel=1e-3)
    b = np.arange(M.shape[0], dtype=float)
    assert np.allclose(M @ factors.solve(b), b, rtol=1e-10, atol=1e-8 * np.abs(b).max())
    eye = scipy.sparse.identity(M.shape[0], format="csc")
    for shift in (1.0, 2.0):
        assert not MassFactors.of(M - shift * w[0] * eye).positive or shift == 1.0
        with pytest.raises(ValueError, match="regular mass matrix"):
            check_mass(model, M - shift * w[0] * eye)



def test_the_command_line_integrates_as_the_library_does(tmp_path):
    """One integrator call on the command line too (it used to restart in 20 chunks): the same
    steps and the same trajectory as ``simulate``."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "r.json"
    subprocess.run([sys.executable, "-m", "symbeam.cli", "spinup", "--basis", "fem", "--elements", "4", "--t-end", "3",
                    "--quiet", "--json", str(out)], check=True, capture_output=True,
                   env={**os.environ, "PYTHONPATH": str(root)})
    cli = json.loads(out.read_text())
    api = simulate(HubBeamModel.build("fem", 4), SpinUp(4.0, 15.0), t_end=3.0, dt=0.01)
    assert cli["steps"] == api.meta["steps"] and np.array_equal(cli["tip_uy"], api["tip_uy"])


def test_evaluate_lays_out_sparse_outputs_as_casadi_does():
    """The output layouts read once (:func:`symbeam.simulation.evaluation.evaluate`): a sparse, non-square
    output comes back as the transpose of CasADi's own dense result, an output with no entries
    as zeros, and a second call of the same Function (its layout reused) likewise."""
    from symbeam.simulation.evaluation import evaluate

    x = ca.SX.sym("x", 3)
    A = ca.SX(2, 3)
    A[0, 0], A[0, 2], A[1, 1] = x[0], 2 * x[1], x[2] ** 2
    f = ca.Function("f", [x], [A, ca.SX(2, 2)])
    for v in (np.array([1.0, 2.0, 3.0]), np.array([-4.0, 0.5, 7.0])):
        sparse, empty = evaluate(f, v)
        np.testing.assert_array_equal(sparse, np.array(f(v)[0]).T)
        np.testing.assert_array_equal(empty, np.zeros((2, 2)))
