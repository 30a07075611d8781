"""Hub torque optimisation: rigid-body optimum, feasibility, independent verification."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import scipy.linalg as sla

from symbeam import Beam, HubBeamModel
from symbeam.bases import NSPIM
from symbeam.bases.projected import ProjectedBasis
from symbeam.drive import SineTorque
from symbeam.errors import SymbeamError
from symbeam.control.optimize import (Collocation, InfeasibleSlewError, Slew, TorqueProfile, compare,
                              rigid_inertia, verify_torque)
from symbeam.simulation.simulate import simulate


@pytest.fixture(scope="module")
def rigid_model():
    """The Wu & Haug beam a million times stiffer, on 3 NS-PIM nodes: a rigid body.

    Its (very stiff) modes need the stiffly accurate Radau points: Gauss-Legendre does not
    damp them, and at this step size follows them wrongly."""
    beam = Beam.named("wu-haug").replace(E=68.952e9 * 1e6)
    return HubBeamModel.build("nspim", 3, beam, "first-order")    # linear in the deformation


@pytest.fixture(scope="module")
def flexible_model():
    return HubBeamModel.build("nspim", 4, coupling="first-order")


DTHETA, T = 1.0, 2.0


def test_rigid_constant_torque_is_the_discrete_minimum_effort(rigid_model):
    """For J theta'' = tau, min int tau^2 with rest-to-rest: tau = 6 J dtheta/T^2 (1 - 2t/T).

    On N constant intervals the optimum is linear in the interval midpoints,
    tau_k = -12 J dtheta (t_k - T/2) / (T^3 (1 - 1/N^2)): the interval averages of the
    continuous optimum times N^2/(N^2 - 1).
    """
    N = 10
    J = rigid_inertia(rigid_model)
    sol = (Slew(rigid_model, DTHETA, T).control("constant", N).minimize("effort", smoothing=0.0)
           .terminal(False, torque=False).method(Collocation(3, 1, points="radau")).solve(guess="rigid"))
    assert sol.stats["success"]
    h = T / N
    edges = np.arange(N + 1) * h
    c = 6 * J * DTHETA / T**2
    average = c * (1 - (edges[1:] + edges[:-1]) / T)        # of the linear analytic optimum
    expected = average * N**2 / (N**2 - 1)
    np.testing.assert_allclose(sol.torque.values, expected, rtol=1e-4, atol=1e-4 * c)
    assert sol["theta"][-1] == pytest.approx(DTHETA, rel=1e-9)
    # the effort of the continuous optimum is 12 J^2 dtheta^2 / T^3; the discrete one is larger
    assert sol.torque.effort() == pytest.approx(12 * J**2 * DTHETA**2 / T**3 * N**2 / (N**2 - 1), rel=1e-4)


def test_rigid_linear_torque_is_the_analytic_minimum_effort(rigid_model):
    """The analytic optimum is linear in t, so the piecewise-linear profile holds it exactly."""
    N = 8
    J = rigid_inertia(rigid_model)
    sol = (Slew(rigid_model, DTHETA, T).control("linear", N).minimize("effort", smoothing=0.0)
           .terminal(False, torque=False).method(Collocation(3, 1, points="radau")).solve(guess="sine"))
    t = np.linspace(0, T, N + 1)
    c = 6 * J * DTHETA / T**2
    np.testing.assert_allclose(sol.torque.values, c * (1 - 2 * t / T), rtol=1e-4, atol=1e-4 * c)


def test_too_small_torque_bound_is_refused_upfront(rigid_model):
    J = rigid_inertia(rigid_model)
    tau_max = 0.5 * 4 * J * DTHETA / T**2       # half what bang-bang needs
    problem = Slew(rigid_model, DTHETA, T).control("constant", 10, tau_max=tau_max)
    assert problem.rigid_reach() == pytest.approx(tau_max * T**2 / (4 * J), rel=1e-9)
    with pytest.raises(ValueError, match="not reachable with tau_max") as err:
        problem.solve()
    assert isinstance(err.value, SymbeamError)
    assert "tau_max >=" in str(err.value)


def test_infeasibility_found_by_ipopt_is_a_clear_error(rigid_model):
    J = rigid_inertia(rigid_model)
    tau_max = 0.5 * 4 * J * DTHETA / T**2
    problem = Slew(rigid_model, DTHETA, T).control("constant", 10, tau_max=tau_max)
    with pytest.raises(InfeasibleSlewError, match="IPOPT found no torque"):
        problem.solve(check=False, guess="rigid")


def test_rate_bound_enters_the_reach(rigid_model):
    J = rigid_inertia(rigid_model)
    free = Slew(rigid_model, DTHETA, T).control("linear", 20, tau_max=4 * J)
    slow = free.control("linear", 20, tau_max=4 * J, rate_max=4 * J)
    assert slow.rigid_reach() < free.rigid_reach() <= 4 * J * T**2 / (4 * J) + 1e-12


@pytest.mark.parametrize("kind", ["constant", "linear"])
def test_torque_expression_matches_profile_in_sx_and_mx(kind):
    rng = np.random.default_rng(1)
    N = 7
    profile = TorqueProfile(kind, 3.5, rng.normal(size=TorqueProfile.n_values(kind, N)))
    t = np.concatenate([np.linspace(-0.5, 4.0, 91), profile.edges])
    for X in (ca.SX, ca.MX):
        s = X.sym("t")
        f = ca.Function("tau", [s], [profile.expression(s)])
        got = np.array([float(f(ti)) for ti in t])
        np.testing.assert_allclose(got, profile(t), atol=1e-12)


def test_residual_amplitude_comes_from_the_resimulation(flexible_model):
    """The verification simulates the torque it is given: perturbing the optimum changes the
    reported residual amplitude (and it agrees with a direct IDAS run), while the
    optimiser's own prediction cannot know about the perturbation."""
    J = rigid_inertia(flexible_model)
    dtheta, T_f = 1.0, 4.0
    sol = (Slew(flexible_model, dtheta, T_f).control("linear", 12, tau_max=2 * 4 * J * dtheta / T_f**2)
           .minimize("mixed").method(Collocation(3, 2)).solve(max_iter=200, accept_unconverged=True))
    after = 3.0
    base = sol.verify(after=after, dt=0.01)
    bump = np.zeros_like(sol.torque.values)
    bump[5], bump[6] = 0.5, -0.5                   # a torque doublet: same angle, extra vibration
    small = verify_torque(flexible_model, sol.torque.replace(sol.torque.values + bump).drive(), T_f, after)
    large = verify_torque(flexible_model, sol.torque.replace(sol.torque.values + 4 * bump).drive(), T_f, after)
    assert small.residual_amplitude != pytest.approx(base.residual_amplitude, rel=1e-3)
    # the response to the doublet is (nearly) linear in its size: 4x the bump, 4x the change
    w = base.simulation.window(T_f, T_f + after)
    d1 = small.simulation["tip_uy"][w] - base.simulation["tip_uy"][w]
    d4 = large.simulation["tip_uy"][w] - base.simulation["tip_uy"][w]
    assert np.abs(d4).max() == pytest.approx(4 * np.abs(d1).max(), rel=0.1)
    # the reported figure is what IDAS gives for that torque, measured over [T_f, T_f + after]
    direct = simulate(flexible_model, sol.torque.drive(), t_end=T_f + after, dt=0.01, rtol=1e-7, atol=1e-9,
                      progress=False)
    assert base.residual_amplitude == pytest.approx(direct.amplitude("tip_uy", T_f, T_f + after), rel=1e-3)


def test_report_compares_with_the_paper_sine(flexible_model):
    J = rigid_inertia(flexible_model)
    dtheta, T_f = 0.5, 3.0
    sol = (Slew(flexible_model, dtheta, T_f).control("linear", 10).minimize("mixed")
           .method(Collocation(3, 2)).solve(max_iter=200, accept_unconverged=True))
    rep = compare(sol, after=2.0)
    tau0 = 2 * np.pi * J * dtheta / T_f**2
    assert rep.baseline_tau0 == pytest.approx(tau0)
    sine = verify_torque(flexible_model, SineTorque(tau0, T_f), T_f, 2.0)
    assert rep.baseline_residual_amplitude == pytest.approx(sine.residual_amplitude, rel=1e-9)
    d = rep.to_dict()
    for key in ("t", "tau", "theta", "tip_uy", "residual_amplitude", "baseline_residual_amplitude",
                "status", "iterations"):
        assert key in d
    assert len(d["t"]) == len(d["tau"]) == len(d["theta"]) == len(d["tip_uy"])


def test_bad_arguments_name_themselves(rigid_model):
    with pytest.raises(ValueError, match="objective"):
        Slew(rigid_model, 1.0, 2.0, objective="speed")
    with pytest.raises(ValueError, match="T_f"):
        Slew(rigid_model, 1.0, -2.0)
    with pytest.raises(ValueError, match="profile"):
        Slew(rigid_model, 1.0, 2.0).control("cubic", 10)
    for kwargs, name in (({"max_time": -1.0}, "max_time"), ({"max_iter": 0}, "max_iter"),
                         ({"ipopt": {"tol": None}}, "ipopt"), ({"ipopt": {"no_such_option": 1}}, "ipopt")):
        with pytest.raises(ValueError, match=name):
            Slew(rigid_model, 1.0, 2.0).control("constant", 8).solve(**kwargs)
    # more terminal conditions than free torque values: refused before IPOPT, with the count
    # (2 deformation coordinates held: 6 conditions; a linear torque at rest at both ends on
    # N intervals has N - 1 free values)
    with pytest.raises(ValueError, match="at least 7 for the 6 terminal conditions"):
        Slew(rigid_model, 1.0, 2.0).control("linear", 6).solve()
    with pytest.raises(ValueError, match="at least 6 for the 6"):
        Slew(rigid_model, 1.0, 2.0).control("constant", 5).solve()


def _frequencies(model, hub_free=True):
    e, z = model.energies, np.zeros(model.n)
    M = np.array(model.eom.mass_matrix(z, z))
    K = np.array(ca.Function("K", [e.q], [ca.hessian(e.V, e.q)[0]])(z))
    if not hub_free:
        M, K = M[1:, 1:], K[1:, 1:]
    return np.sqrt(np.abs(sla.eigh(K, M, eigvals_only=True)))


def test_projected_basis_with_all_modes_is_the_parent():
    """Same span: the static tip deflection under a uniform load and all frequencies agree."""
    parent = NSPIM(7, 8.0)
    full = ProjectedBasis(parent, parent.n_transverse, parent.n_axial)
    tip = lambda b: b.transverse(np.array([8.0]))[0] @ np.linalg.solve(b.bending_stiffness(2.0),
                                                                      b.uniform_load(3.0))
    assert tip(full) == pytest.approx(tip(parent), rel=1e-10)
    beam = Beam.named("wu-haug")
    np.testing.assert_allclose(_frequencies(HubBeamModel(beam, full))[1:],
                               _frequencies(HubBeamModel(beam, parent))[1:], rtol=1e-9)


@pytest.mark.parametrize("hub_free", [False, True])
def test_projected_basis_keeps_the_parents_first_frequencies(hub_free):
    """k clamped modes give the parent's first k clamped-beam frequencies exactly; k free-hub
    modes the first k frequencies of the hub-beam system with the hub free."""
    beam = Beam.named("wu-haug")
    parent = NSPIM(11, beam.length)
    k = 3
    hub = beam.hub_inertia / beam.mass_per_length if hub_free else None
    reduced = HubBeamModel(beam, ProjectedBasis(parent, k, 0, hub_inertia=hub))
    ref = _frequencies(HubBeamModel(beam, parent), hub_free)
    got = _frequencies(reduced, hub_free)
    first = 1 if hub_free else 0                      # skip the rigid rotation
    bending = ref[first:first + k]                    # the first axial mode lies far above
    np.testing.assert_allclose(got[first:first + k], bending, rtol=1e-9)
    with pytest.raises(ValueError, match="transverse_modes"):
        ProjectedBasis(parent, parent.n_transverse + 1)


@pytest.mark.parametrize("coupling", ["full", "exact"])
def test_reduced_model_optimum_leaves_far_less_vibration_than_the_sine(coupling):
    """Optimised on 2 free-hub modes, verified by IDAS on the full NS-PIM model: the beam ends
    nearly at rest, while the sine torque with the same slew leaves it vibrating. An exact
    model is reduced to the full model of its modes and verified exact, on a 6 s slew (tip
    deflection about 0.1 m); the full model itself on the 3 s slew (0.2 m residual after the sine)."""
    model = HubBeamModel.build("nspim", 6, coupling=coupling)
    J = rigid_inertia(model)
    T_f = 3.0 if coupling == "full" else 6.0
    problem = (Slew(model, 1.0, T_f).control("linear", 16, tau_max=12 * J / T_f**2)
               .reduce(2, 0).method(Collocation(4, 2, points="legendre")))
    assert problem.optimiser_model.n == 3 and problem.model.n == 11
    assert problem.optimiser_model.coupling == {"exact": "full"}.get(coupling, coupling)
    sol = problem.solve()
    assert sol.stats["success"]
    assert sol.torque.values[0] == 0.0 and sol.torque.values[-1] == 0.0
    rep = compare(sol, after=3.0)
    assert rep.optimised.simulation.q.shape[1] == model.n          # verified on the full model
    assert rep.optimised.final_angle == pytest.approx(1.0, abs=1e-3)
    assert rep.residual_amplitude < rep.baseline_residual_amplitude / (100 if coupling == "full" else 50)


def test_the_command_takes_the_fem_size_as_the_other_commands_do(capsys):
    """``symbeam optimize --basis fem --elements 4`` builds FEM 4 (``--nodes`` stays the size of
    any basis); ``--elements`` with another basis, or disagreeing with ``--nodes``, exits 2 naming it."""
    from symbeam.cli import build_parser, main
    from symbeam.cli.commands.optimize import _size
    parse = lambda *a: build_parser().parse_args(["optimize", "--angle", "1", "--time", "2", *a])
    assert _size(parse("--basis", "fem", "--elements", "4")) == 4
    assert _size(parse("--basis", "fem", "--nodes", "6")) == 6
    assert _size(parse("--basis", "amm", "--nodes", "5")) == 5 and _size(parse()) == 11
    for args, name in ((["--basis", "nspim", "--elements", "4"], "--elements"),
                       (["--basis", "fem", "--elements", "4", "--nodes", "5"], "--nodes")):
        assert main(["optimize", "--angle", "1", "--time", "2", *args]) == 2
        err = capsys.readouterr().err
        assert name in err and "Traceback" not in err


# --- several beams on one hub ---------------------------------------------------------------
def _rotor(beam, hub_inertia, bases):
    import math

    from symbeam import Mount, Structure
    return HubBeamModel.of(Structure(tuple(Mount(b, basis, angle=math.pi * k) for k, (b, basis) in
                                           enumerate(zip(beam, bases))), hub_inertia=hub_inertia))


def test_a_symmetric_two_beam_rotor_needs_twice_the_torque_of_one_beam_on_half_the_hub():
    """Two alike beams opposite each other on a hub J_h move alike (no gravity): the rotor is
    one beam on a hub J_h / 2, turned by half the torque. So the optimal slew torque of the
    rotor (both beams reduced, both vibration energies) is twice the single beam's, which the
    optimiser computes independently (its own reduction, corrections, normalisations)."""
    beam = Beam.named("wu-haug")
    two = _rotor([beam, beam], 2.0, [NSPIM(7, beam.length)] * 2)
    one = HubBeamModel.build("nspim", 7, beam.replace(hub_inertia=1.0))
    torques = []
    for model in (two, one):
        p = (Slew(model, 1.0, 4.0).control("linear", 30).minimize("mixed", weight=1e3).terminal(False)
             .reduce(3, 0, hub="clamped", corrections=4))
        assert p.optimiser_model.dofs == 3 * len(model.structure.mounts)
        torques.append(p.solve().torque(np.linspace(0.0, 4.0, 81)))
    assert np.abs(torques[0]).max() > 10.0
    np.testing.assert_allclose(torques[0], 2 * torques[1], rtol=0, atol=1e-5 * np.abs(torques[0]).max())


def test_an_unlike_pair_of_beams_is_slewed_with_less_vibration_than_the_sine_torque():
    """A payload-carrying NS-PIM beam and a shorter FEM beam opposite it: each reduced to its
    free-hub modes (the other beam rigid on the hub); the optimum, simulated here on the full
    model, ends the slew at its angle, at rest, with a fraction of the sine torque's vibration
    energy (computed here from the simulated states)."""
    from symbeam import AppliedTorque, HermiteFEM
    from symbeam.control.optimize import sine_tau0, vibration_energy
    beam = Beam.named("wu-haug")
    model = _rotor([beam.replace(tip_mass=0.5), beam.replace(length=5.0)], 2.0,
                   [NSPIM(7, beam.length), HermiteFEM(3, 5.0)])
    p = Slew(model, 1.0, 5.0).control("linear", 30)
    assert [m.basis.n_transverse for m in p.optimiser_model.structure.mounts] == [3, 3]
    sol = p.solve()
    E = vibration_energy(model)
    grid = np.linspace(0.0, 5.0, 51)
    ours = simulate(model, sol.torque.drive(), t=grid, rtol=1e-8, atol=1e-10, progress=False)
    tau0 = sine_tau0(model, 1.0, 5.0)
    sine = simulate(model, SineTorque(tau0, 5.0), t=grid, rtol=1e-8, atol=1e-10, progress=False)
    e_ours, e_sine = (float(E(r.q[-1], r.qd[-1])) for r in (ours, sine))
    # at its angle; the angular momentum left is the torque's integral (conserved), and so small
    # that the hub it turns drifts by less than 1e-4 rad in the next 10 s (the beams' residual
    # vibration carries it: 4e-6 of the slew's mean momentum with 3e-6 of the sine's energy left)
    J = rigid_inertia(model)
    fine = np.linspace(0.0, 5.0, 30001)                       # the piecewise-linear torque's integral
    tau = sol.torque(fine)
    impulse = float(np.sum(np.diff(fine) * 0.5 * (tau[1:] + tau[:-1])))
    assert ours["angular_momentum"][-1] == pytest.approx(impulse, abs=1e-7 * J)
    assert abs(ours["theta"][-1] - 1.0) < 1e-3 and abs(ours["angular_momentum"][-1]) / J * 10.0 < 1e-4
    assert e_ours < 1e-4 * e_sine, (e_ours, e_sine)          # 2.8e-6 measured (9e-4 on the bare beam's modes)
    # both beams' tips move (the second beam's channel is its own)
    assert min(np.abs(ours[f"tip_uy[{k}]"]).max() for k in (1, 2)) > 1e-3


def test_robust_copies_of_a_structure_vary_the_named_beams_parameter():
    beam = Beam.named("wu-haug")
    model = _rotor([beam, beam.replace(length=5.0)], 2.0, [NSPIM(5, 8.0), NSPIM(5, 5.0)])
    copies = Slew(model, 1.0, 5.0).make_robust("E[2]=0.8:1.2:3").copy_models()
    assert [m.structure.beams[1].E / beam.E for m in copies] == pytest.approx([0.8, 1.0, 1.2])
    assert all(m.structure.beams[0].E == beam.E for m in copies)
    with pytest.raises(ValueError, match="E\\[3\\]"):
        model.with_parameters({"E[3]": 1.0})


def test_the_projector_of_several_beams_recovers_the_reduced_coordinates_of_each_beam():
    """Full coordinates built from reduced ones (each beam's fields are its reduced modes, which
    are combinations of its basis functions: U a, V b) project back onto them exactly."""
    from symbeam import HermiteFEM
    from symbeam.control.optimize import Reduction
    beam = Beam.named("wu-haug")
    model = _rotor([beam.replace(tip_mass=0.5), beam.replace(length=5.0)], 2.0,
                   [NSPIM(7, beam.length), HermiteFEM(3, 5.0)])
    red = Reduction(3, 1)
    reduced = red.apply(model)
    r = np.random.default_rng(3).normal(size=reduced.n)
    q = np.zeros(model.n)
    q[0] = r[0]
    for m, (fa, fb), (ra, rb) in zip(reduced.structure.mounts, model.field_blocks, reduced.field_blocks):
        q[1 + fa], q[1 + fb] = m.basis.U @ r[1 + ra], m.basis.V @ r[1 + rb]
    np.testing.assert_allclose(red.projector(model) @ q, r, rtol=1e-9, atol=1e-12)


def test_the_transverse_terminal_conditions_of_several_beams_hold_every_beams_bending_only():
    """``terminal("transverse")``: every beam's transverse coordinates and rates at rest at T_f,
    none of the axial ones (the beams' coordinates are interleaved: theta, A_1, B_1, A_2, B_2)."""
    from symbeam.control.optimize.transcription import Transcription
    beam = Beam.named("wu-haug")
    model = _rotor([beam, beam.replace(length=5.0)], 2.0, [NSPIM(5, 8.0), NSPIM(5, 5.0)])
    p = Slew(model, 1.0, 5.0).control("linear", 12).terminal("transverse").reduce(2, 1)
    red = p.optimiser_model
    n = red.n
    tr = Transcription(p, np.ones(2 * n), np.atleast_2d(red.parameter_values))
    last = tr.nX - 2 * n
    fixed = lambda i: tr.lbx[i] == tr.ubx[i] == 0.0
    axial = set(red.axial_coordinates.tolist())
    assert axial == {1, 4}                                   # theta, A_1, B_1 (2), A_2, B_2 (2)
    for i in range(1, n):
        assert fixed(last + i) == fixed(last + n + i) == (i not in axial), i
    assert tr.lbx[last] == tr.ubx[last] == pytest.approx(1.0)   # the angle (unit scale)


def test_the_guess_speaks_of_the_optimisers_reduction_not_of_a_model_the_user_did_not_choose():
    """A fast slew of a soft beam: the sine torque's guess on the first-order reduction bends the
    tip past 0.1 L. The note names the optimiser's reduction and the model chosen (exact)."""
    import warnings
    from symbeam.control.optimize.guess import initial_guess
    beam = Beam.named("wu-haug").replace(E=2e10)
    model = HubBeamModel(beam, NSPIM(7, beam.length))
    p = Slew(model, 4.49, 6.0).control("linear", 10)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        initial_guess(p, "sine")
    notes = [str(w.message) for w in caught]
    assert len(notes) == 1 and "the optimiser's 3-mode reduction" in notes[0], notes
    assert "'exact' model" in notes[0] and "of the 'first-order' model" not in notes[0]
    assert p.optimiser_model.coupling == "full"              # what the reduction's kinematics are


@pytest.mark.parametrize("hub", ["free", "clamped"])
def test_the_reduction_of_a_beam_with_a_payload_keeps_its_first_frequencies(hub):
    """Rayleigh-Ritz on the modes of the beam *with* its tip body (mass, inertia, offset):
    the reduced model's first three frequencies at rest are the given model's to roundoff; on
    the bare beam's modes they are not (the loaded modes bend with another end slope)."""
    from symbeam.analysis.linear import linearize
    from symbeam.analysis.modal import modal_analysis
    from symbeam.control.optimize import Reduction
    beam = Beam.named("wu-haug").replace(tip_mass=0.5, tip_inertia=0.02, tip_offset=0.3, hub_inertia=3.0)
    model = HubBeamModel.build("fem", 8, beam)
    reduced = Reduction(3, 0, hub).apply(model)
    assert reduced.basis.tip == pytest.approx((0.5 / beam.mass_per_length, 0.02 / beam.mass_per_length, 0.3))
    if hub == "free":
        full, red = linearize(model).modes()[0][:3], linearize(reduced).modes()[0][:3]
    else:                                       # the hub held: the cantilever's frequencies
        full, red = (modal_analysis(m, Omega=0.0).frequencies(3) * m.beam.omega_ref for m in (model, reduced))
    np.testing.assert_allclose(red, full, rtol=1e-10)
    bare = ProjectedBasis(model.basis, 3, 0, hub_inertia=reduced.basis.hub_inertia, hub_radius=beam.hub_radius)
    bare_model = HubBeamModel(beam, bare, "first-order")
    off = (linearize(bare_model).modes()[0][:3] if hub == "free"
           else modal_analysis(bare_model, Omega=0.0).frequencies(3) * beam.omega_ref)
    assert np.max(np.abs(off - full) / full) > 1e-3


def test_a_poor_optimum_says_what_limits_it():
    """A heavy payload slewed 8 % above the rigid minimum time on one uncorrected mode: the
    optimum is poor, and the report says why in the summary and the JSON: the time against
    the rigid bang-bang time ``2 sqrt(dtheta J / tau_max)`` (computed here from the rigid
    inertia), the share of the slew at the torque bound (from the torque itself), --min-time."""
    import json
    from symbeam.control.optimize.report import POOR
    beam = Beam.named("wu-haug").replace(tip_mass=1.0)
    model = HubBeamModel(beam, NSPIM(7, beam.length))
    J = beam.hub_inertia + beam.mass_per_length * ((beam.hub_radius + beam.length) ** 3 - beam.hub_radius ** 3) / 3 \
        + beam.tip_mass * (beam.hub_radius + beam.length) ** 2
    t_min = 2 * np.sqrt(1.0 * J / 20.0)
    sol = Slew(model, 1.0, 1.08 * t_min).control("linear", 50, tau_max=20.0).reduce(1, 0, corrections=0).solve()
    rep = compare(sol, after=5.0)
    assert rep.reduction < POOR
    why = rep.limits()
    assert why["rigid_minimum_time"] == pytest.approx(t_min, rel=1e-12)
    assert why["time_over_rigid_minimum"] == pytest.approx(1.08, rel=1e-12)
    t = np.linspace(0, sol.T_f, 2001)
    assert why["torque_bound_share"] == pytest.approx(np.mean(np.abs(sol.torque(t)) >= 0.99 * 20.0))
    assert why["torque_bound_share"] > 0.3 and why["suggest"] == "--min-time"
    assert any("8 % above the rigid minimum time" in w for w in why["why"])
    summary = rep.summary()
    assert "the optimum is poor" in summary and "try --min-time" in summary
    data = json.loads(json.dumps(rep.to_dict(), allow_nan=False))       # valid JSON: no Infinity
    assert data["limits"]["suggest"] == "--min-time"


def test_a_payload_slew_leaves_less_vibration_than_the_best_shaper_and_a_hundredth_of_the_sines():
    """0.5 kg at the tip of the exact Wu-Haug beam, 1 rad in 6 s, |tau| <= 20 N m (NS-PIM 7 for
    the suite): every baseline verified on the same model; the optimum below each shaper's
    residual and 100 times below the sine torque's (on the bare beam's modes it was 12 times)."""
    beam = Beam.named("wu-haug").replace(tip_mass=0.5)
    model = HubBeamModel(beam, NSPIM(7, beam.length))
    sol = Slew(model, 1.0, 6.0).control("linear", 50, tau_max=20.0).solve()
    rep = compare(sol)
    shapers = [b.residual_amplitude for name, b in rep.baselines.items() if name != "sine" and b.verification]
    assert len(shapers) == 3 and rep.residual_amplitude < min(shapers)
    assert rep.residual_amplitude < rep.baseline_residual_amplitude / 100
    assert rep.limits() is None


def test_the_kinematics_of_an_exact_models_reduction_are_chosen_by_the_model_itself():
    """Each candidate's uncorrected optimum and its optimum corrected once along the model's
    response to it, simulated here on the exact model (IDAS, its own grid, tight): the lesser
    energy they leave is what the choice saw, and the one chosen leaves the least."""
    from symbeam.control.optimize.reduction import EXACT_REDUCED
    from symbeam.control.optimize.solve import choose_kinematics, solve
    from symbeam.control.optimize import vibration_energy
    beam = Beam.named("wu-haug").replace(tip_mass=1.0)
    model = HubBeamModel(beam, NSPIM(7, beam.length))
    p = Slew(model, 1.0, 6.0).control("linear", 30, tau_max=20.0)
    chosen, tried = choose_kinematics(p)
    assert set(tried) == set(EXACT_REDUCED) | {"chosen"}
    E = vibration_energy(model)
    left = lambda torque: float(E(*(lambda r: (r.q[-1], r.qd[-1]))(simulate(
        model, torque.drive(), t=np.linspace(0, 6.0, 601), rtol=1e-10, atol=1e-12, progress=False))))
    for kinematics in EXACT_REDUCED:
        alone = p.reduce(3, 0, corrections=0, kinematics=kinematics).solve()
        once = solve(p.reduce(3, 0, corrections=1, kinematics=kinematics), guess=alone.torque, corrected=True)
        # (the choice simulates by Radau at rtol 1e-9: the energy left, a residual of the slew's, to 1 %)
        assert min(left(alone.torque), left(once.torque)) == pytest.approx(tried[kinematics], rel=1e-2)
    assert tried["chosen"] == min(EXACT_REDUCED, key=tried.get)
    assert chosen.reduction.kinematics == tried["chosen"] and chosen.optimiser_model.coupling == tried["chosen"]
    forced = p.reduce(3, 0, kinematics="first-order")
    assert choose_kinematics(forced) == (forced, {})                      # a choice made is kept
    assert choose_kinematics(p.reduce(3, 0, corrections=0))[1] == {}     # nothing corrected: nothing to choose


def test_the_corrections_steps_accelerate_retry_and_settle():
    """The safeguarded fixed-point iteration of the corrections, on a linear map ``G(D) = A D + b``
    whose plain iteration diverges (an eigenvalue 1.5): it reaches the fixed point ``(I - A)^-1 b``
    (computed here); after passes worse than the best it steps by the secant, then halves the
    step from the best pass's ``D``; a pass within 5 % of the best, better or worse, ends
    the passes."""
    from symbeam.control.optimize.correction import RETRIES, SETTLED, Steps
    A, b = np.diag([1.5, 0.3]), np.array([1.0, -2.0])
    fixed = np.linalg.solve(np.eye(2) - A, b)
    steps, D, best = Steps(), np.zeros(2), np.inf
    for _ in range(12):
        G = A @ D + b
        energy = float(np.sum((G - D) ** 2))
        best = min(best, energy)
        nxt = steps(D, G, energy)
        if nxt is None:
            break
        D = nxt
    assert np.allclose(steps.best[0], fixed, atol=1e-8) and best < 1e-16
    # scripted energies: the best, then two passes worse than it
    s = Steps()
    D0, D1, D2 = np.array([0.0]), np.array([1.0]), np.array([3.0])
    s(D0, np.array([1.0]), 1.0)
    secant = s(D1, np.array([5.0]), 2.0)                # worse: the step through it (Anderson's)
    f0, f1 = 1.0 - 0.0, 5.0 - 1.0                       # the residuals G - D of the two passes
    assert s.retries == 1 and secant == pytest.approx(0.0 - f0 * (1.0 - 0.0) / (f1 - f0))   # the secant's root
    halved = s(D2, np.array([9.0]), 1.5)                # worse again: halfway from the best pass's D
    assert s.retries == 2 and halved == pytest.approx(0.5 * (D0 + D2))
    assert s(np.array([2.0]), np.array([9.0]), 1.2) is not None and s.retries == 3
    assert s(np.array([2.5]), np.array([9.0]), 1.3) is None and RETRIES == 3   # passes in a row worse: the end
    settle = Steps()
    settle(D0, np.array([1.0]), 1.0)
    assert settle(D1, np.array([1.1]), 1.0 - 0.5 * SETTLED) is None and settle.settled
    stall = Steps()                                     # a pass worse than the best, but within 5 %
    stall(D0, np.array([1.0]), 1.0)
    assert stall(D1, np.array([1.1]), 1.0 + 0.5 * SETTLED) is None and stall.settled and stall.retries == 0
    assert stall.best[2] == 1.0                         # the best pass stays the one kept
