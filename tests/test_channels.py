"""Every output channel against an independent quantity, and the direction of every response:
tests that a wrong model (a flipped sign, a channel computed from the wrong state, a dropped
clock shift, a length taken as 1) cannot pass."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, simulate
from symbeam.bases import NSPIM, HermiteFEM, AssumedModes
from symbeam.drive import SineTorque, SpinUp
from symbeam.analysis.modal import modal_analysis
from symbeam.control.optimize import OBJECTIVES, Collocation, Slew, rigid_inertia
from symbeam.analysis.static import Load, solve_static

BEAM = Beam.named("wu-haug")
BASES = [("nspim", 7), ("fem", 3), ("amm", 3)]


@pytest.fixture(scope="module", params=BASES, ids=[b for b, _ in BASES])
def spinup(request):
    """The accelerating half of a spin-up (to Omega0 = 1 rad/s in 6 s) on a fine output grid."""
    basis, size = request.param
    model = HubBeamModel.build(basis, size)
    return model, simulate(model, SpinUp(1.0, 6.0), t_end=3.0, dt=0.003, rtol=1e-9, atol=1e-11,
                           progress=False)


def _ddt(res, name):
    return np.gradient(res[name], res.t, edge_order=2)


def test_tip_rate_is_the_time_derivative_of_the_tip_deflection(spinup):
    _, res = spinup
    inner = slice(5, -5)
    scale = np.abs(res["tip_vy"]).max()
    assert np.abs(_ddt(res, "tip_uy") - res["tip_vy"])[inner].max() < 2e-3 * scale


def test_hub_torque_of_a_prescribed_spin_is_the_rate_of_angular_momentum(spinup):
    _, res = spinup
    inner = slice(5, -5)
    scale = np.abs(res["torque"]).max()
    assert np.abs(_ddt(res, "angular_momentum") - res["torque"])[inner].max() < 2e-3 * scale
    # and its work is the energy it puts in: W = T + V
    assert np.allclose(res["work"], res["kinetic"] + res["strain"], rtol=1e-5, atol=1e-6 * res["work"].max())


def exact_strain_energy(model, A, B) -> float:
    """The exact model's strain energy by numpy, from the model's formulas: NS-PIM's straight
    cells and the turning angles of their tangents over the smoothing domains; the other bases
    at the points of the basis's strain rule (eps = |p'| - 1, kappa = p' x p'' / |p'|^2; that
    the rule is fine enough shows in the convergence to the arc and the elastica)."""
    b, EA, EI = model.basis, model.beam.ES, model.beam.EI
    if isinstance(b, NSPIM):
        x = b.nodes
        h = np.diff(x)
        u, v = np.zeros(len(x)), np.zeros(len(x))
        u[1:], v[1:] = A, B                          # clamped root: node 0 fixed
        t = np.stack([h + np.diff(u), np.diff(v)], axis=1) / h[:, None]
        eps = np.hypot(t[:, 0], t[:, 1]) - 1
        left, right = np.vstack([[1.0, 0.0], t]), np.vstack([t, t[-1:]])     # clamp; free tip
        turn = np.arctan2(left[:, 0] * right[:, 1] - left[:, 1] * right[:, 0], (left * right).sum(axis=1))
        ls = np.r_[h[0] / 2, (h[:-1] + h[1:]) / 2, h[-1] / 2]
        return 0.5 * EA * h @ eps**2 + 0.5 * EI * ls @ (turn / ls) ** 2
    x, w, _ = b.strain_quadrature()
    px, py = 1 + b.axial(x, 1) @ A, b.transverse(x, 1) @ B
    pxx, pyy = b.axial(x, 2) @ A, b.transverse(x, 2) @ B
    eps, kappa = np.hypot(px, py) - 1, (px * pyy - py * pxx) / (px**2 + py**2)
    return 0.5 * EA * w @ eps**2 + 0.5 * EI * w @ kappa**2


@pytest.mark.parametrize("basis,size", BASES)
@pytest.mark.parametrize("coupling", ["exact", "full"])
def test_strain_energy_is_that_of_the_model(basis, size, coupling):
    """The strain channel: 1/2 A K1 A + 1/2 B K2 B with the basis's stiffness matrices (the
    linear models), the exact strain energy evaluated independently (the exact model)."""
    model = HubBeamModel.build(basis, size, coupling=coupling)
    b, nA = model.basis, model.basis.n_axial
    rng = np.random.default_rng(4)
    for scale in (1e-3, 0.3):                         # small and large deformation (slopes ~ scale)
        q = np.r_[0.7, rng.normal(0, scale, model.n - 1)]
        A, B = q[1:1 + nA], q[1 + nA:]
        strain = float(model.outputs(q=q, qd=np.zeros(model.n))["strain"])
        if coupling == "full":
            ref = 0.5 * A @ b.axial_stiffness(BEAM.ES) @ A + 0.5 * B @ b.bending_stiffness(BEAM.EI) @ B
        else:
            ref = exact_strain_energy(model, A, B)
        assert strain == pytest.approx(ref, rel=1e-9)


def test_tip_deflection_is_the_basis_at_the_tip(spinup):
    model, res = spinup
    b, nA = model.basis, model.basis.n_axial
    B = res.q[:, 1 + nA:]
    assert np.allclose(res["tip_uy"], B @ b.transverse(np.array([b.length]))[0], rtol=1e-12, atol=1e-15)


def test_a_spin_up_deflects_the_tip_against_the_rotation(spinup):
    """The hub accelerates counter-clockwise (theta, omega > 0); the beam lags: tip u_y < 0
    while the hub accelerates (quasi-static lag: 11 rho S alpha L^5 / (120 EI))."""
    _, res = spinup
    assert np.all(np.diff(res["theta"]) > 0) and res["omega"][-1] == pytest.approx(0.5)
    accelerating = res.t > 0.5
    assert np.all(res["tip_uy"][accelerating] < 0) and np.all(res["torque"][accelerating] > 0)
    alpha = 2 * 1.0 / 6.0                        # Omega' = (Omega0/Ts)(1 - cos(2 pi t/Ts)) at t = Ts/2
    lag = 11 * BEAM.mass_per_length * alpha * BEAM.length**5 / (120 * BEAM.EI)   # load rho S alpha x
    assert -res["tip_uy"][-1] == pytest.approx(lag, rel=0.1)


def test_a_positive_torque_turns_the_hub_forward_and_the_tip_lags():
    res = simulate(HubBeamModel.build("nspim", 5), SineTorque(10.0, 10.0), t_end=1.0, dt=0.01)
    assert np.all(np.diff(res["theta"]) > 0) and np.all(res["tip_uy"][10:] < 0)
    assert np.all(res["angular_momentum"][1:] > 0)
    assert np.allclose(_ddt(res, "angular_momentum")[5:-5], res["torque"][5:-5], atol=2e-3 * 10)


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_chunked_and_unchunked_runs_agree(solver):
    model = HubBeamModel.build("nspim", 5)
    kw = dict(t_end=3.0, dt=0.01, rtol=1e-9, atol=1e-11, solver=solver, progress=False)
    one = simulate(model, SpinUp(1.0, 2.0), **kw)
    many = simulate(model, SpinUp(1.0, 2.0), chunks=7, **kw)
    for name in ("theta", "tip_uy", "torque", "work"):
        # a restart costs the step history: agreement to what the runs are held to, not to the last
        # digit (measured: at most 4e-6 of each channel's range, IDAS on the exact model); the
        # chunks' clock shift matters by O(1)
        assert np.abs(one[name] - many[name]).max() < 2e-5 * np.abs(one[name]).max(), name



def test_a_fine_exact_fem_mesh_restarts_in_chunks():
    """FEM 40 elements, exact model, in two chunks (a run with progress has ten, the CLI twenty):
    the restart at t = 0.1 s follows the unchunked run to its tolerance. A restart begins at
    small steps, where the accelerations' roundoff (symbeam.model.hub_beam.acceleration_roundoff, 1.1e-6
    m/s^2 here) exceeded their old tolerance of 1e-8 and IDAS's corrector never converged: the
    step collapsed to ~1e-11 s and the run stopped with "too much work"."""
    model = HubBeamModel.build("fem", 40, Beam.named("wu-haug"), "exact")
    kw = dict(t_end=0.2, dt=0.01, progress=False)
    kw["options"] = {"max_num_steps": 2000}                 # fail fast (a normal run takes ~60 steps)
    one, many = (simulate(model, SpinUp(4.0, 15.0), chunks=c, **kw) for c in (1, 2))
    assert np.abs(one["tip_uy"] - many["tip_uy"]).max() < 5e-8      # five times atol (1e-8 m)


@pytest.mark.parametrize("make", [lambda L: NSPIM(41, L), lambda L: HermiteFEM(8, L), lambda L: AssumedModes(8, L)],
                         ids=["nspim", "fem", "amm"])
def test_statics_on_non_unit_length_and_stiffness(make):
    L, EI, q, F, x0, Me = 3.0, 2.5, 1.7, 0.8, 1.8, 0.6
    basis = make(L)
    tol = 1e-2
    sol = solve_static(basis, EI, Load(q=q))
    assert sol(L)[0] == pytest.approx(q * L**4 / (8 * EI), rel=tol)
    sol = solve_static(basis, EI, Load(end_moment=Me))
    assert sol(L)[0] == pytest.approx(Me * L**2 / (2 * EI), rel=tol)
    sol = solve_static(basis, EI, Load(point=(x0, F)))     # tip under a point force at x0
    exact = F * x0**2 * (3 * L - x0) / (6 * EI)
    assert sol(L)[0] == pytest.approx(exact, rel=tol)


@pytest.mark.parametrize("basis, size", [("fem", 10), ("amm", 4), ("nspim", 41)])
def test_frequencies_on_a_non_unit_beam(basis, size):
    beam = Beam(length=2.5, E=3e9, S=2e-4, I=3e-9, rho=1500.0)
    m = modal_analysis(HubBeamModel.build(basis, size, beam), Omega=0.0)
    omega = m.frequencies(3, dimensionless=False)
    exact = np.array([3.5160, 22.0345, 61.6972]) * np.sqrt(beam.EI / (beam.mass_per_length * beam.length**4))
    assert np.allclose(omega, exact, rtol=1e-2)


@pytest.fixture(scope="module")
def slew_model():
    return HubBeamModel.build("nspim", 4)


@pytest.mark.parametrize("objective", OBJECTIVES)
def test_every_objective_respects_the_torque_and_rate_bounds(slew_model, objective):
    J, T_f, n = rigid_inertia(slew_model), 3.0, 12
    tau_max = 8 * J / T_f**2                     # twice the 4 J dtheta / T^2 of bang-bang

    def solve(rate_max):
        bound = 1e-3 if objective == "time" else None       # J: what this coarse grid can hold
        return (Slew(slew_model, 1.0, T_f, objective=objective, max_vibration=bound)
                .control("linear", n, tau_max=tau_max, rate_max=rate_max)
                .reduce(2, 0).method(Collocation(3, 1, points="legendre"))).solve()

    free = solve(None)
    rate_max = 0.95 * (np.abs(np.diff(free.torque.values)) / (free.T_f / n)).max()     # binds
    for sol, bound in ((free, None), (solve(rate_max), rate_max)):
        tau = sol.torque.values
        assert sol.stats["success"] and np.abs(tau).max() <= tau_max * (1 + 1e-6)
        assert sol["theta"][-1] == pytest.approx(1.0, abs=1e-6)
        assert tau[0] == pytest.approx(0.0, abs=1e-9) and tau[-1] == pytest.approx(0.0, abs=1e-9)
    rates = np.abs(np.diff(tau)) / (sol.T_f / n)
    assert rates.max() <= rate_max * (1 + 1e-6)


def test_optimize_slew_example_runs(tmp_path):
    """The README promises that every example runs in the suite (here on a small problem)."""
    path = Path(__file__).resolve().parents[1] / "examples" / "optimize_slew.py"
    spec = importlib.util.spec_from_file_location("optimize_slew", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    assert example.main(["--out", str(tmp_path), "--nodes", "4", "--intervals", "10", "--modes", "2",
                         "--degree", "3", "--substeps", "1"]) == 0
    assert any(tmp_path.iterdir())
