"""Options of the public functions at both of their settings, each run checked against an
independent identity or closed form (not only against the other setting)."""

import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, SineTorque, simulate
from symbeam.analysis.linear import linearize

WU_HAUG = Beam.named("wu-haug")


@pytest.fixture(scope="module")
def torque_runs():
    model = HubBeamModel.build("nspim", 7, WU_HAUG, coupling="full")
    kw = dict(t_end=4.0, dt=0.02, rtol=1e-8, atol=1e-10, progress=False)
    return {sums: simulate(model, SineTorque(10.0, 10.0), running_sums=sums, **kw) for sums in (True, False)}


@pytest.mark.parametrize("sums", [True, False])
def test_running_sums_either_way_conserve_energy_and_take_the_torques_impulse(torque_runs, sums):
    """An undamped beam on a free hub under tau = tau0 sin(2 pi t / Tt): the hub's angular
    momentum is the torque's impulse, tau0 Tt / (2 pi) (1 - cos(2 pi t / Tt)) in closed form; the
    kinetic plus strain energy is the torque's work, int tau omega dt summed here from the
    channels by the trapezoid rule; both forms give one trajectory."""
    r = torque_runs[sums]
    H = 10.0 * 10.0 / (2 * np.pi) * (1 - np.cos(2 * np.pi * r.t / 10.0))
    assert np.abs(r["angular_momentum"] - H).max() < 1e-6 * H.max()
    power = r["torque"] * r["omega"]
    work = np.r_[0.0, np.cumsum(np.diff(r.t) * (power[1:] + power[:-1]) / 2)]
    assert np.abs(work - r["work"]).max() < 1e-4 * work.max()
    assert np.abs(r["kinetic"] + r["strain"] - r["work"]).max() < 1e-6 * work.max()
    assert r["strain"].max() > 1e-6 * work.max()              # the beam does deform
    other = torque_runs[not sums]
    assert np.abs(r["tip_uy"] - other["tip_uy"]).max() < 1e-6 * np.abs(other["tip_uy"]).max()


@pytest.mark.parametrize("angle", [0.0, 0.7])
def test_linearize_about_a_given_state_at_rest_gives_the_cantilevers_frequencies(angle):
    """about='state' with the hub prescribed, at rest (any hub angle: without gravity nothing
    depends on it): the cantilever's frequencies (beta_n L)^2 sqrt(EI / (rho S L^4)),
    beta L = 1.8751, 4.6941 (FEM from above); about='state' at the undeformed rest with the hub free gives
    those of about='rest' (the free hub's rigid mode and its stiffer clamped-free modes)."""
    model = HubBeamModel.build("fem", 8, WU_HAUG, coupling="zero")
    q = np.zeros(model.n)
    q[0] = angle
    lin = linearize(model, "state", q=q, qd=np.zeros(model.n), hub="prescribed")
    assert lin.about.startswith(f"the state at hub angle {angle:.6g} rad")
    omega = lin.modes()[0][:2]
    closed = np.array([1.87510407, 4.69409113]) ** 2 * WU_HAUG.omega_ref
    # a conforming Rayleigh-Ritz basis: from above, within 1e-4 on 8 elements (h^4 convergence)
    assert np.all(omega >= closed * (1 - 1e-9)) and np.all(omega <= closed * (1 + 1e-4))
    free = linearize(model, "state", q=q, qd=np.zeros(model.n))
    rest = linearize(model)
    assert free.modes()[0][:3] == pytest.approx(rest.modes()[0][:3], rel=1e-9)
    assert free.modes()[0][0] > 1.01 * closed[0]              # a free hub stiffens the first mode


@pytest.mark.parametrize("label", [None, "my-run-xyz"])
def test_the_progress_line_names_the_run_by_its_label(capsys, label):
    model = HubBeamModel.build("fem", 2, WU_HAUG)
    simulate(model, SineTorque(), t_end=0.2, dt=0.1, progress=True, label=label)
    err = capsys.readouterr().err
    assert (label or "fem idas") + ": t =" in err and "0.2 s (100 %)" in err


def _hat_qp(J: float, dtheta: float, T: float, N: int, pinned: bool) -> np.ndarray:
    """The rest-to-rest minimum of int tau^2 for J theta'' = tau over piecewise-linear tau on N
    intervals, solved here from its KKT system: tau = sum v_k hat_k, the Gram matrix G of the
    hats, int tau dt = 0 (at rest at T) and int (T - t) tau dt = J dtheta (the angle);
    ``pinned``: v_0 = v_N = 0 as well."""
    h, n = T / N, N + 1
    G = np.zeros((n, n))
    for k in range(N):                               # int over an interval of two hats
        G[k:k + 2, k:k + 2] += h / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])
    t = np.linspace(0.0, T, n)
    w = np.full(n, h)
    w[[0, -1]] = h / 2                                # int hat_k dt
    # int (T - t) hat_k dt: exact for a hat (linear times piecewise linear), Simpson on each piece
    m = np.zeros(n)
    for k in range(N):
        a, b = t[k], t[k + 1]
        mid = (T - (a + b) / 2)
        m[k] += h / 6 * ((T - a) + 2 * mid)
        m[k + 1] += h / 6 * (2 * mid + (T - b))
    A = [w, m] + ([np.eye(n)[0], np.eye(n)[-1]] if pinned else [])
    rhs = [0.0, J * dtheta] + ([0.0, 0.0] if pinned else [])
    A = np.array(A)
    kkt = np.block([[2 * G, A.T], [A, np.zeros((len(A), len(A)))]])
    return np.linalg.solve(kkt, np.r_[np.zeros(n), rhs])[:n]


@pytest.mark.parametrize("rest_torque, hessian", [(True, "exact"), (False, "exact"), (True, "objective"),
                                                  (False, "objective")])
def test_slews_rest_torque_and_hessian_options_reach_the_qp_optimum_solved_here(rest_torque, hessian):
    """The Wu & Haug beam a million times stiffer (a rigid body) slewed by 1 rad in 2 s with
    the least effort, linear profile on 8 intervals: with rest_torque the torque starts and
    ends at 0, without it the analytic 6 J dtheta / T^2 (1 - 2 t / T); each against the QP over
    the hats solved in the test, under either Hessian of the collocation."""
    from symbeam.control.optimize import Collocation, Slew, rigid_inertia
    model = HubBeamModel.build("nspim", 3, WU_HAUG.replace(E=WU_HAUG.E * 1e6), "first-order")
    J, N = rigid_inertia(model), 8
    sol = (Slew(model, 1.0, 2.0).control("linear", N).minimize("effort", smoothing=0.0)
           .terminal(False, torque=rest_torque).method(Collocation(3, 1, points="radau", hessian=hessian))
           .solve(guess="sine"))
    assert sol.stats["success"]
    expected = _hat_qp(J, 1.0, 2.0, N, rest_torque)
    c = 6 * J / 4.0
    np.testing.assert_allclose(sol.torque.values, expected, rtol=1e-4, atol=1e-4 * c)
    if not rest_torque:       # the QP is the analytic optimum, linear in t
        np.testing.assert_allclose(expected, c * (1 - 2 * np.linspace(0, 2.0, N + 1) / 2.0), atol=1e-9 * c)
    else:
        assert sol.torque.values[0] == 0.0 or abs(sol.torque.values[0]) < 1e-9 * c
        assert sol.torque.effort() > 12 * J**2 / 8.0 * (1 + 1e-3)    # dearer than the free optimum


def test_the_mixed_objectives_weight_trades_effort_for_vibration_as_an_optimum_must():
    """min effort + w * vibration without a terminal rest: for optima, a larger w can only
    lower the vibration energy at T_f and raise the effort (compare the two optimality
    inequalities of w1 < w2); as w grows the effort tends to that of the slew forced to rest
    at T_f, which bounds it from above. A small slew (0.05 rad in 2 s), where the NLP is nearly
    the convex problem of the linear plant, so IPOPT's optimum is the global one."""
    from symbeam.control.optimize import Collocation, Slew
    model = HubBeamModel.build("nspim", 4, coupling="first-order")

    def solve(weight, rest):
        slew = Slew(model, 0.05, 2.0).control("linear", 12)
        slew = slew.minimize("effort" if rest else "mixed", weight=weight, smoothing=0.0).terminal("all" if rest else False)
        sol = slew.reduce(2, 0, corrections=0).method(Collocation(3, 1, points="legendre")).solve()
        assert sol.stats["success"]
        return sol.stats["effort"], sol.stats["vibration_energy"]

    runs = [solve(w, False) for w in (1e2, 1e4, 1e6)]
    efforts, vibrations = np.array(runs).T
    assert np.all(np.diff(efforts) > 0) and np.all(np.diff(vibrations) < 0)
    assert vibrations[-1] < 1e-6 * vibrations[0]
    at_rest, rest_vibration = solve(None, True)
    assert rest_vibration < 1e-9 * vibrations[0]
    assert efforts[-1] <= at_rest * (1 + 1e-6) and efforts[-1] == pytest.approx(at_rest, rel=1e-3)


def test_slews_terminal_deformation_options_fix_what_they_say_and_cost_in_that_order():
    """The exact model's FEM beam slewed by 1 rad in 6 s on 2 bending and 1 axial mode, least
    effort: "all" fixes every coordinate and rate at T_f, "transverse" (and True, the same) the
    bending ones only, leaving the axial mode moving, False none. Each drops constraints of the
    one before, so its optimal effort can only be lower, strictly here."""
    from symbeam.control.optimize import Collocation, Slew
    model = HubBeamModel.build("fem", 3, coupling="exact")
    sols = {}
    for rest in ("all", "transverse", True, False):
        sols[rest] = (Slew(model, 1.0, 6.0).control("linear", 12).minimize("effort", smoothing=0.0).terminal(rest)
                      .reduce(2, 1, corrections=0).method(Collocation(3, 1, points="legendre")).solve())
        assert sols[rest].stats["success"] and sols[rest]["theta"][-1] == pytest.approx(1.0, abs=1e-9)
    # the reduced coordinates: the hub, the axial mode, the two bending modes
    end = {k: np.r_[s.q[-1][1:], s.qd[-1][1:]] for k, s in sols.items()}
    assert np.all(end["all"] == 0.0)
    assert np.all(end["transverse"][[1, 2, 4, 5]] == 0.0) and np.abs(end["transverse"][[0, 3]]).max() > 1e-7
    assert np.abs(end[False][[1, 2, 4, 5]]).max() > 1e-3
    np.testing.assert_array_equal(sols[True].torque.values, sols["transverse"].torque.values)
    effort = {k: s.torque.effort() for k, s in sols.items()}
    assert effort["all"] > effort["transverse"] * (1 + 1e-4) and effort["transverse"] > 1.2 * effort[False]
    assert sols["all"].stats["vibration_energy"] == 0.0 < sols["transverse"].stats["vibration_energy"] \
        < 1e-6 * sols[False].stats["vibration_energy"]


def test_linearize_with_a_torque_acting_is_the_derivative_of_the_simulated_accelerations():
    """about='state' with ``tau`` 0 and 30 N m at a deformed, moving state of the exact model (a
    sine slew's state at 0.6 s, hub inertia 3 kg m^2): the rows of ``A`` and ``B`` that give the
    accelerations against central differences of the accelerations that ``simulate`` solves at
    the start of a run under the constant torque (its DAE, not the linearisation's Jacobians).
    The torque changes ``A`` little (through ``M(q)^-1`` and the accelerations it causes), so the
    change ``A(30) - A(0)`` itself is compared with the differences' change."""
    from symbeam.drive import AppliedTorque
    model = HubBeamModel.build("fem", 3, WU_HAUG.replace(hub_inertia=3.0), coupling="exact")
    n = model.n
    state = simulate(model, SineTorque(40.0, 2.0), t_end=0.6, dt=0.6, progress=False, rtol=1e-9, atol=1e-11)
    q, qd = state.q[-1], state.qd[-1]
    assert np.abs(q[1:]).max() > 0.1 and np.abs(qd[1:]).max() > 0.1      # deformed and moving

    def acc(dx, tau):
        return simulate(model, AppliedTorque(tau), t=[0.0, 1e-9], q0=q + dx[:n], qd0=qd + dx[n:],
                        progress=False).qdd[0]

    rows, cols = {}, {}
    for tau in (0.0, 30.0):
        lin = linearize(model, "state", q=q, qd=qd, tau=tau)
        assert lin.inputs == ("tau",)
        J = np.zeros((n, 2 * n))
        for k in range(2 * n):
            e = np.zeros(2 * n)
            e[k] = 1e-6 * max(1.0, abs(np.r_[q, qd][k]))
            J[:, k] = (acc(e, tau) - acc(-e, tau)) / (2 * e[k])
        b = (acc(np.zeros(2 * n), tau + 1e-3) - acc(np.zeros(2 * n), tau - 1e-3)) / 2e-3
        assert np.abs(lin.A[n:] - J).max() < 1e-8 * np.abs(J).max()
        assert np.abs(lin.B[n:, 0] - b).max() < 1e-8 * np.abs(b).max()
        np.testing.assert_array_equal(lin.A[:n], np.c_[np.zeros((n, n)), np.eye(n)])
        rows[tau], cols[tau] = lin.A[n:], J
    change, measured = rows[30.0] - rows[0.0], cols[30.0] - cols[0.0]
    assert np.abs(change).max() > 1e-9 * np.abs(rows[0.0]).max()
    assert np.abs(change - measured).max() < 0.05 * np.abs(change).max()


def test_robust_measure_worst_and_sum_minimise_what_they_name():
    """One torque for three stiffnesses (E x 0.6, 1, 1.4), least vibration at T_f (no terminal
    rest) on 2 modes, with either robust measure. Each copy's vibration energy at T_f is
    measured here by simulating that copy (the reduced model at its own E, IDAS) under the
    optimal torque: "worst" has the smaller largest energy, "sum" the smaller mean, as their
    optimality requires; the largest simulated energy is the optimiser's reported one; and the
    worst-case optimum balances its two largest copies (a minimax optimum where the largest
    is not alone)."""
    from symbeam.control.optimize import Collocation, Slew, verify_torque
    model = HubBeamModel.build("nspim", 4, coupling="first-order")
    energies = {}
    for measure in ("worst", "sum"):
        slew = (Slew(model, 0.05, 2.0).control("linear", 8).minimize("vibration", smoothing=0.0).terminal(False)
                .reduce(2, 0, corrections=0).method(Collocation(3, 4, points="legendre"))
                .make_robust("E=0.6:1.4:3", measure=measure))
        sol = slew.solve()
        assert sol.stats["success"]
        reduced = slew.optimiser_model
        E = []
        for copy in slew.copies():
            at_E = HubBeamModel(reduced.beam.replace(E=copy["E"]), reduced.basis, reduced.coupling)
            E.append(verify_torque(at_E, sol.torque.drive(), 2.0, after=0.1, rtol=1e-10, atol=1e-12).vibration_energy)
        energies[measure] = E = np.array(E)
        assert E.max() == pytest.approx(sol.stats["vibration_energy"], rel=1e-2)
    worst, mean = energies["worst"], energies["sum"]
    assert worst.max() < 0.95 * mean.max()
    assert mean.mean() < 0.95 * worst.mean()
    top = np.sort(worst)[-2:]
    assert top[0] == pytest.approx(top[1], rel=2e-2)
