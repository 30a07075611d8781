"""Physics of the rotating hub-beam: rest, rigid limits, steady spin, conservation, agreement."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from symbeam import (AppliedTorque, Beam, HubBeamModel, PrescribedSpin, ShapeBasis, SimulationError,
                     SineTorque, SpinUp, cases, derive, simulate)

WU_HAUG = Beam.named("wu-haug")
SMALL = [("nspim", 7), ("fem", 3), ("amm", 2)]


@pytest.fixture(scope="module")
def small_models():
    return {b: HubBeamModel.build(b, n, WU_HAUG) for b, n in SMALL}


@pytest.mark.parametrize("basis", [b for b, _ in SMALL])
@pytest.mark.parametrize("drive", [AppliedTorque(0.0), PrescribedSpin(0.0)], ids=["torque", "prescribed"])
def test_rest_stays_exactly_at_rest(small_models, basis, drive):
    res = simulate(small_models[basis], drive, t_end=2.0, dt=0.1, progress=False)
    assert np.all(res.q == 0.0) and np.all(res.qd == 0.0)
    assert np.all(res["work"] == 0.0) and np.all(res["torque"] == 0.0)


@pytest.mark.parametrize("basis", ["nspim", "fem", "amm"])
def test_stiff_beam_approaches_rigid_hub_law(basis):
    """Deformation, and the departure from the rigid hub law, shrink like 1/E.

    At the paper's E the sine torque's theta(t) departs from the rigid law by 0.72 % of the
    final angle (measured); a beam 100 times stiffer must come within 1e-4.
    """
    size = dict(SMALL)[basis]
    stiff = WU_HAUG.replace(E=WU_HAUG.E * 100)
    model = HubBeamModel.build(basis, size, stiff)            # the exact model
    tau0, tt, t_end = 10.0, 10.0, (10.0 if basis != "amm" else 5.0)
    res = simulate(model, SineTorque(tau0, tt), t_end=t_end, dt=0.5, rtol=1e-8, atol=1e-8, progress=False)
    J = stiff.hub_inertia + stiff.beam_inertia
    w = 2 * math.pi / tt
    theta = tau0 / J * (res.t / w - np.sin(w * res.t) / w**2)
    final = tau0 * tt**2 / (2 * math.pi * J)        # rigid angle when the torque ends
    assert np.max(np.abs(res["theta"] - theta)) < 1e-4 * final
    # prescribed spin: the deformation is 100 times smaller (quasi-static spin-up, within 2 %)
    # in a model linear in the deformation (the exact one adds its geometric nonlinearity)
    soft = simulate(HubBeamModel.build(basis, size, WU_HAUG, "first-order"), SpinUp(4.0, 15.0), t_end=5.0,
                    dt=0.5, progress=False)
    flex = simulate(HubBeamModel.build(basis, size, stiff, "first-order"), SpinUp(4.0, 15.0), t_end=5.0,
                    dt=0.5, progress=False)
    ratio = np.abs(flex["tip_uy"]).max() / np.abs(soft["tip_uy"]).max()
    assert 0.98e-2 < ratio < 1.02e-2


def steady_state(model: HubBeamModel, omega: float) -> np.ndarray:
    """Coordinates of the relative equilibrium at constant spin (f = 0 with qdd = 0), by Newton."""
    qd = ca.DM.zeros(model.n)
    qd[0] = omega
    f = model.eom.forcing(model.eom.q, qd, 0)
    fj = ca.Function("fj", [model.eom.q], [f[1:], ca.jacobian(f, model.eom.q)[1:, 1:]])
    q = np.zeros(model.n)
    for _ in range(20):
        r, jac = (np.array(v) for v in fj(q))
        dq = np.linalg.solve(jac, r).ravel()
        q[1:] -= dq
        if np.max(np.abs(dq)) < 1e-15:
            break
    return q


@pytest.mark.parametrize("basis,size,tol", [("nspim", 21, 2e-3), ("nspim", 81, 2e-4), ("fem", 10, 2e-3),
                                            ("fem", 40, 2e-4), ("amm", 3, 2e-2), ("amm", 7, 2e-3)])
def test_steady_spin_axial_stretch(basis, size, tol):
    """Tip stretch at 20 rad/s vs the bar solution tan(kL)/k - L (k^2 = rho Omega^2/E) ~ rho Omega^2 L^3/(3E)."""
    beam = WU_HAUG.replace(E=50e9)
    omega = 20.0
    model = HubBeamModel.build(basis, size, beam)
    q = steady_state(model, omega)
    qd = np.zeros(model.n)
    qd[0] = omega
    out = model.outputs(q=q, qd=qd)
    k, L = omega * math.sqrt(beam.rho / beam.E), beam.length
    exact = math.tan(k * L) / k - L
    z = k * L     # the bar formula rho Omega^2 L^3/(3E) drops the w1 in the centrifugal force: 1 + 2z^2/5
    assert abs(exact / (beam.rho * omega**2 * L**3 / (3 * beam.E)) - (1 + 0.4 * z**2)) < 1e-6
    assert abs(float(out["tip_uy"])) < 1e-12          # a straight beam stays straight
    assert abs(float(out["tip_ux"]) / exact - 1) < tol


@pytest.mark.parametrize("basis", ["nspim", "fem"])
def test_steady_stretch_converges_at_second_order(basis):
    beam, omega = WU_HAUG.replace(E=50e9), 20.0
    k, L = omega * math.sqrt(beam.rho / beam.E), beam.length
    exact = math.tan(k * L) / k - L
    sizes = (10, 20, 40) if basis == "fem" else (11, 21, 41)
    errors = []
    for n in sizes:
        model = HubBeamModel.build(basis, n, beam, "full")       # linear bar elements for FEM
        qd = np.zeros(model.n)
        qd[0] = omega
        errors.append(abs(float(model.outputs(q=steady_state(model, omega), qd=qd)["tip_ux"]) - exact))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 1.9) & (orders < 2.1)), orders


def half_sine(t):
    """5 sin(pi t/2) N m for 2 s: a net angular impulse of 20/pi N m s, then no torque."""
    return ca.if_else(t < 2.0, 5.0 * ca.sin(math.pi * t / 2.0), 0.0)


@pytest.fixture(scope="module")
def torque_runs():
    model = HubBeamModel.build("nspim", 7, WU_HAUG)
    return {tol: simulate(model, AppliedTorque(half_sine), t_end=6.0, dt=0.02, rtol=tol, atol=tol * 1e-2,
                          progress=False) for tol in (1e-5, 1e-7, 1e-9)}


def test_energy_balance_in_torque_driven_run(torque_runs):
    """T + V - int tau theta' dt stays constant, the closer the tighter the tolerance."""
    drifts = []
    for tol, res in torque_runs.items():
        e = res["kinetic"] + res["strain"] - res["work"]
        drifts.append(np.max(np.abs(e - e[0])) / res["kinetic"].max())
    assert drifts[-1] < 1e-7
    assert drifts[0] > drifts[1] > drifts[2]


def test_angular_momentum_constant_after_torque(torque_runs):
    res = torque_runs[1e-9]
    after = res["angular_momentum"][res.t >= 2.0]
    assert after == pytest.approx(20 / math.pi, rel=1e-6)     # = the angular impulse of the torque
    assert np.ptp(after) < 1e-8 * after.max()


@pytest.mark.parametrize("drive", [SpinUp(4.0, 15.0), SineTorque(10.0, 10.0)], ids=["spinup", "torque"])
def test_idas_and_cvodes_agree(small_models, drive):
    model = small_models["nspim"]
    a = simulate(model, drive, t_end=4.0, dt=0.05, solver="idas", rtol=1e-8, atol=1e-10, progress=False)
    b = simulate(model, drive, t_end=4.0, dt=0.05, solver="cvodes", rtol=1e-8, atol=1e-10, progress=False)
    scale = np.abs(a["tip_uy"]).max()
    assert scale > 0.05
    assert np.max(np.abs(a["tip_uy"] - b["tip_uy"])) < 1e-5 * scale
    # the hub angle is a state of both forms: its global error is ~ (steps x rtol) x theta, some 1e-7 here
    assert np.max(np.abs(a["theta"] - b["theta"])) < 1e-6 * max(1.0, np.abs(a["theta"]).max())
    if isinstance(drive, SpinUp):     # against the integral of the spin-up law
        w0, ts, t = drive.omega0, drive.ts, a.t
        exact = w0 / ts * (t**2 / 2 + (ts / (2 * math.pi))**2 * (np.cos(2 * math.pi * t / ts) - 1))
        for res in (a, b):
            assert np.max(np.abs(res["theta"] - exact)) < 1e-6 * max(1.0, exact.max())


@pytest.fixture(scope="module")
def spinup_8s():
    case = cases.get("spinup-slow")
    sizes = [("fem", 5), ("nspim", 6), ("nspim", 11), ("nspim", 21), ("amm", 3), ("fem", 3)]
    return {key: case.run(*key, t_end=8.0, dt=0.05, rtol=1e-7, atol=1e-9, progress=False) for key in sizes}


def test_three_bases_agree_on_slow_spinup(spinup_8s):
    """Omega0 = 4 rad/s, 0-8 s (the largest deflection, ~0.54 m): tip u_y within 0.5 % of its peak."""
    ref = spinup_8s[("fem", 5)]["tip_uy"]
    peak = np.abs(ref).max()
    assert peak > 0.5
    for key in [("nspim", 21), ("amm", 3), ("fem", 3)]:
        assert np.max(np.abs(spinup_8s[key]["tip_uy"] - ref)) < 5e-3 * peak, key


def test_nspim_converges_at_second_order_to_fem(spinup_8s):
    ref = spinup_8s[("fem", 5)]["tip_uy"]
    err = [np.max(np.abs(spinup_8s[("nspim", n)]["tip_uy"] - ref)) for n in (6, 11, 21)]
    orders = np.log2(np.array(err[:-1]) / np.array(err[1:]))      # h halves between 6, 11, 21 nodes
    assert np.all((orders > 1.8) & (orders < 2.2)), orders


def test_zero_order_model_softens_spuriously_at_high_spin():
    """Without foreshortening the beam loses its centrifugal stiffening and the deflection runs away."""
    case = cases.get("spinup-fast")
    full = case.run("nspim", 11, coupling="full", t_end=15.0, dt=0.1, progress=False)
    first = case.run("nspim", 11, coupling="first-order", t_end=15.0, dt=0.1, progress=False)
    bound = np.abs(full["tip_uy"]).max()
    assert bound < 0.5 * case.beam.length and np.abs(first["tip_uy"]).max() < 2 * bound
    try:
        zero = case.run("nspim", 11, coupling="zero", t_end=15.0, dt=0.1, progress=False)
        peak = np.abs(zero["tip_uy"]).max()
    except SimulationError as err:
        assert err.partial is not None and err.t_fail > 0
        peak = np.abs(err.partial["tip_uy"]).max()
    assert peak > 20 * bound


def test_failure_keeps_partial_trajectory_and_says_when():
    model = HubBeamModel.build("nspim", 7, WU_HAUG.replace(E=20e9), coupling="zero")
    with pytest.raises(SimulationError) as info:
        simulate(model, SpinUp(20.0, 15.0), t_end=20.0, dt=0.1, progress=False)
    err = info.value
    assert f"t = {err.t_fail:.6g} s" in str(err)
    assert err.partial.t[-1] <= err.t_fail
    assert np.all(np.isfinite(err.partial.q))


def test_first_order_model_close_to_full_for_small_deformation(spinup_8s):
    model = HubBeamModel.build("nspim", 11, WU_HAUG, coupling="full")
    full = simulate(model, SpinUp(4.0, 15.0), t_end=8.0, dt=0.05, rtol=1e-7, atol=1e-9, progress=False)
    first = spinup_8s[("nspim", 11)]                   # the cases run the paper's first-order model
    # tip deflection ~7 % of L: the neglected terms are of relative order (u/L)^2 ~ 0.5 %
    diff = np.max(np.abs(first["tip_uy"] - full["tip_uy"])) / np.abs(full["tip_uy"]).max()
    assert 1e-5 < diff < 1e-2


class Legendre(ShapeBasis):
    """A user basis in a few lines: x^2 P_k(2x/L - 1) (clamped root), x P_k for the bar."""

    name = "legendre"

    def __init__(self, n, length, bc="cantilever"):
        super().__init__(length, bc)
        self.n, self.degree = n, n + 1        # one polynomial cell: Gauss rules are exact

    breakpoints = property(lambda self: np.array([0.0, self.length]))
    transverse_labels = property(lambda self: [f"c{k}" for k in range(self.n)])
    axial_labels = property(lambda self: [f"a{k}" for k in range(self.n)])
    raw_dofs = property(lambda self: self.n)

    def _poly(self, x, d, power):
        xi = np.polynomial.Polynomial([0, 1 / self.length])
        cols = [(xi**power * np.polynomial.Legendre.basis(k).convert(kind=np.polynomial.Polynomial)(2 * xi - 1))
                .deriv(d) for k in range(self.n)]
        return np.stack([c(self._check_x(x)) for c in cols], axis=1)

    def transverse(self, x, d=0):
        return self._poly(x, d, 2)

    def axial(self, x, d=0):
        return self._poly(x, d, 1)


@pytest.mark.parametrize("coupling", ["exact", "first-order"])
def test_user_defined_basis_goes_through_the_same_derivation(spinup_8s, coupling):
    beam = WU_HAUG
    kw = dict(t_end=8.0, dt=0.05, rtol=1e-7, atol=1e-9, progress=False)
    res = simulate(HubBeamModel(beam, Legendre(6, beam.length), coupling), SpinUp(4.0, 15.0), **kw)
    if coupling == "exact":
        ref = simulate(HubBeamModel.build("fem", 10, beam, "exact"), SpinUp(4.0, 15.0), **kw)["tip_uy"]
        assert np.max(np.abs(res["tip_uy"] - ref)) < 1e-4 * np.abs(ref).max()
    else:
        ref = spinup_8s[("fem", 5)]["tip_uy"]
        assert np.max(np.abs(res["tip_uy"] - ref)) < 1e-3 * np.abs(ref).max()


def test_derive_reproduces_a_pendulum():
    """The generic derivation on a textbook system: M = m l^2, f = -m g l sin(phi)."""
    phi, dphi = ca.SX.sym("phi"), ca.SX.sym("dphi")
    m, l, g = 2.0, 0.5, 9.81
    eom = derive(0.5 * m * l**2 * dphi**2, -m * g * l * ca.cos(phi), phi, dphi)
    assert float(eom.mass_matrix(0.3, 0.0)) == pytest.approx(m * l**2)
    assert float(eom.forcing(0.3, 1.0, ca.DM(0, 1))) == pytest.approx(-m * g * l * math.sin(0.3))
    assert float(eom.residual(0.3, 1.0, 2.0, ca.DM(0, 1))) == pytest.approx(m * l**2 * 2 + m * g * l * math.sin(0.3))


def test_bad_inputs_are_named():
    model = HubBeamModel.build("nspim", 5, WU_HAUG)
    with pytest.raises(ValueError, match="solver='rk4'"):
        simulate(model, SpinUp(), solver="rk4")
    with pytest.raises(ValueError, match="dt=0.3"):
        simulate(model, SpinUp(), t_end=1.0, dt=0.3)
    with pytest.raises(ValueError, match="omega"):
        simulate(model, PrescribedSpin(omega=lambda t: [t, t]), t_end=1.0)
    with pytest.raises(ValueError, match="coupling='second'"):
        HubBeamModel.build("nspim", 5, WU_HAUG, coupling="second")
    with pytest.raises(ValueError, match="q0"):
        simulate(model, SpinUp(), q0=np.zeros(3))
    with pytest.raises(ValueError, match="Unknown option: max_stepz"):
        simulate(model, SpinUp(), t_end=1.0, options={"max_stepz": 1e-3}, progress=False)
    with pytest.raises(ValueError, match="basis.bc"):
        from symbeam import NSPIM
        HubBeamModel(WU_HAUG, NSPIM(5, WU_HAUG.length, bc="simply-simply"))


def gauss_on(edges: np.ndarray, n: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """An n-point Gauss rule on each interval between ``edges``."""
    g, w = np.polynomial.legendre.leggauss(n)
    a, b = edges[:-1, None], edges[1:, None]
    return (0.5 * (a + b) + 0.5 * (b - a) * g).ravel(), (0.5 * (b - a) * w).ravel()


@pytest.mark.parametrize("basis,size", [("nspim", 5), ("fem", 3), ("amm", 3)])
@pytest.mark.parametrize("coupling", ["full", "zero", "exact"])
def test_kinetic_energy_matches_independent_quadrature(basis, size, coupling):
    """T(q, qd) of the symbolic pipeline equals the model's integral on a finer, separate Gauss rule.

    Here ``wc(x)`` at every outer point is its own Gauss rule on ``[0, x]`` split at the cell
    edges (no cumulative sums), and every cell is cut in 8 pieces of 8 points.
    """
    beam = WU_HAUG.replace(hub_radius=0.3)
    model = HubBeamModel.build(basis, size, beam, coupling)
    b = model.basis
    rng = np.random.default_rng(1)
    q, qd = rng.normal(size=model.n) * 0.05, rng.normal(size=model.n) * 0.05
    nA = b.n_axial
    A, B, Ad, Bd = q[1:1 + nA], q[1 + nA:], qd[1:1 + nA], qd[1 + nA:]
    fine = np.unique(np.concatenate([np.linspace(e0, e1, 9) for e0, e1 in zip(b.breakpoints[:-1], b.breakpoints[1:])]))
    x, w = gauss_on(fine)

    def wc_and_rate(xk):
        if coupling in ("zero", "exact"):           # no wc: u1 carries the foreshortening
            return 0.0, 0.0
        xs, ws = gauss_on(np.concatenate([fine[fine < xk], [xk]]))
        s, sd = b.transverse(xs, 1) @ B, b.transverse(xs, 1) @ Bd
        return -0.5 * ws @ s**2, -(ws @ (s * sd))

    wc, wcd = np.array([wc_and_rate(xk) for xk in np.append(x, b.length)]).T
    px = beam.hub_radius + x + b.axial(x) @ A + wc[:-1]
    py = b.transverse(x) @ B
    pxd, pyd = b.axial(x) @ Ad + wcd[:-1], b.transverse(x) @ Bd
    speed2 = qd[0] ** 2 * (px**2 + py**2) + 2 * qd[0] * (px * pyd - py * pxd) + pxd**2 + pyd**2
    T_ref = 0.5 * beam.hub_inertia * qd[0] ** 2 + 0.5 * beam.mass_per_length * (w @ speed2)
    out = model.outputs(q=q, qd=qd)
    assert float(out["kinetic"]) == pytest.approx(T_ref, rel=1e-10)
    tip_ux = float(b.axial(np.array([b.length]))[0] @ A) + wc[-1]
    assert float(out["tip_ux"]) == pytest.approx(tip_ux, rel=1e-10, abs=1e-15)


def test_first_order_model_is_the_second_order_taylor_polynomial_of_T():
    """T_full - T_first-order vanishes like eps^3 when the deformation is scaled by eps."""
    full = HubBeamModel.build("fem", 3, WU_HAUG, coupling="full")
    first = HubBeamModel.build("fem", 3, WU_HAUG, coupling="first-order")
    rng = np.random.default_rng(2)
    q, qd = rng.normal(size=full.n), rng.normal(size=full.n)
    gaps = []
    for eps in (1e-1, 5e-2, 2.5e-2):
        s = np.r_[1.0, eps * np.ones(full.n - 1)]
        T = lambda m: float(m.outputs(q=s * q, qd=s * qd)["kinetic"])
        gaps.append(abs(T(full) - T(first)))
    ratios = np.array(gaps[:-1]) / np.array(gaps[1:])
    assert np.all((ratios > 7.0) & (ratios < 9.0)), ratios


@pytest.mark.parametrize("basis,size", [("nspim", 6), ("fem", 3), ("amm", 3)])
def test_running_sum_equations_are_the_lagrange_equations(basis, size):
    """The equations in running sums give the residual of the dense derivation once the sums
    and the reverse sum of E_c are those of the state (random state, all bases)."""
    model = HubBeamModel.build(basis, size, coupling="full")
    eom, pv = model.equations, model.parameter_values
    rng = np.random.default_rng(3)
    q, qd, qdd = rng.normal(0, 0.05, eom.n), rng.normal(0, 0.5, eom.n), rng.normal(0, 1, eom.n)
    zero = np.zeros(eom.chained.size1_in("c"))
    _, _, inc, dinc, ddinc = (np.array(v).ravel() for v in eom.chained(q, qd, qdd, zero, zero, zero, zero, 0.3, pv))
    c, cd, cdd = np.cumsum(inc), np.cumsum(dinc), np.cumsum(ddinc)
    Ec = np.array(eom.chained(q, qd, qdd, c, cd, cdd, zero, 0.3, pv)[1]).ravel()
    res = np.array(eom.chained(q, qd, qdd, c, cd, cdd, np.cumsum(Ec[::-1])[::-1], 0.3, pv)[0]).ravel()
    dense = np.array(eom.residual(q, qd, qdd, 0.3, pv)).ravel()
    assert np.max(np.abs(res - dense)) < 1e-12 * np.max(np.abs(dense))
    wrong = np.array(eom.chained(q, qd, qdd, c, cd, cdd, zero, 0.3, pv)[0]).ravel()   # sigma matters
    assert np.max(np.abs(wrong - dense)) > 1e3 * max(np.max(np.abs(res - dense)), 1e-300)


@pytest.mark.parametrize("drive", [SpinUp(4.0, 15.0), SineTorque(10.0, 10.0)], ids=["spinup", "torque"])
def test_running_sums_and_dense_newton_matrix_agree(drive):
    model = HubBeamModel.build("nspim", 7, WU_HAUG, coupling="full")
    kw = dict(t_end=4.0, dt=0.05, rtol=1e-8, atol=1e-10, progress=False)
    a, b = simulate(model, drive, **kw), simulate(model, drive, running_sums=False, **kw)
    assert a.meta["dofs"] == b.meta["dofs"]
    scale = np.abs(a["tip_uy"]).max()
    assert np.max(np.abs(a["tip_uy"] - b["tip_uy"])) < 1e-6 * scale
    assert np.max(np.abs(a["torque"] - b["torque"])) < 1e-5 * np.abs(a["torque"]).max()


def test_newton_matrix_grows_linearly_with_the_nodes():
    """In running sums the Jacobian IDAS factorises has a bounded number of non-zeros per DOF
    (dense accelerations: it grows like the DOFs squared); the exact model, whose energies are
    local in the cells, has one without running sums."""
    from symbeam.assembly.dae import build_dae
    per_dof = {}
    for coupling, sums in (("full", True), ("full", False), ("exact", False)):
        for nodes in (11, 21, 41):
            model = HubBeamModel.build("nspim", nodes, coupling=coupling)
            d = build_dae(model, SpinUp(4.0, 15.0), "implicit", running_sums=sums).dae
            nnz = ca.jacobian_sparsity(d["alg"], ca.vertcat(d["x"], d["z"])).nnz()
            per_dof[coupling, sums, nodes] = nnz / model.dofs
    assert per_dof["full", True, 41] < 1.2 * per_dof["full", True, 11]
    assert per_dof["full", False, 41] > 3 * per_dof["full", False, 11]
    assert per_dof["exact", False, 41] < 1.2 * per_dof["exact", False, 11]


@pytest.mark.parametrize("coupling", ["full", "exact"])
def test_a_pinned_tip_does_not_deflect(coupling):
    """Clamped at the hub, simply supported at the tip: the tip channels are exactly zero
    (structurally zero outputs come back as zeros) while the beam itself bends. The pin fixes
    the tip axially too: with wc the tip still foreshortens (u_x = wc(L) < 0); in the exact
    model it cannot move at all, and the beam stretches as it bends."""
    from symbeam.bases import make_basis
    model = HubBeamModel(WU_HAUG, make_basis("nspim", 6, WU_HAUG.length, ("clamped", "simply")), coupling)
    res = simulate(model, SpinUp(4.0, 15.0), t_end=2.0, dt=0.1, progress=False)
    assert np.all(res["tip_uy"] == 0.0) and np.all(res["tip_vy"] == 0.0)
    assert np.abs(res.q[:, model.flexible]).max() > 0
    assert res["tip_ux"][-1] < 0 if coupling == "full" else np.all(res["tip_ux"] == 0.0)
