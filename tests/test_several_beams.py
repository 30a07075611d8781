"""Several beams on one hub: each its own beam, basis, model, mount angle, hub radius, tip body
and damping, coupled only through the hub. One beam is today's model at any mount angle; on a
prescribed hub the beams are each their own model; two alike beams on opposite sides of a free
hub move alike and as one beam on half the hub; gravity balances on opposite beams."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symbeam import AppliedTorque, Beam, HubBeamModel, SineTorque, SpinUp, simulate
from symbeam.bases import make_basis
from symbeam.analysis.modal import modal_analysis
from symbeam.model.structure import Mount, Structure

WU_HAUG = Beam.named("wu-haug")
TIGHT = dict(rtol=1e-10, atol=1e-12, progress=False)


def _same(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


@pytest.mark.parametrize("basis,size,coupling", [("nspim", 7, "exact"), ("fem", 3, "full"), ("amm", 2, "first-order")])
def test_one_beam_at_any_mount_angle_is_todays_model(basis, size, coupling):
    """A structure of one beam at the mount angle 1.3 rad (no gravity: nothing sees the angle)
    has the single-beam model's equations and outputs to 1e-12 and its run; under gravity the
    mount angle turns the beam as the gravity angle turns gravity (``alpha - gamma`` is what
    counts)."""
    beam = WU_HAUG.replace(tip_mass=0.5, bending_damping=3.0)
    single = HubBeamModel(beam, make_basis(basis, size, 8.0), coupling)
    mounted = HubBeamModel.of(Structure((Mount(beam, make_basis(basis, size, 8.0), coupling, 1.3),)))
    assert mounted.parameter_names == single.parameter_names
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.normal(0, 0.05, single.n) for _ in range(3))
    p = single.parameter_values
    for name in ("residual", "forcing", "mass_times"):
        fa, fb = getattr(mounted.equations, name), getattr(single.equations, name)
        args = {"residual": (q, qd, qdd, 0.4, p), "forcing": (q, qd, 0.4, p), "mass_times": (q, qd, qdd, p)}[name]
        assert _same(fa(*args), fb(*args)) < 1e-12, name
    a, b = (simulate(m, SineTorque(10.0, 3.0), t_end=2.0, dt=0.1, progress=False) for m in (mounted, single))
    assert _same(a["tip_uy"], b["tip_uy"]) < 1e-12 and _same(a["theta"], b["theta"]) < 1e-12
    g = beam.replace(gravity=9.81)
    turned = HubBeamModel.of(Structure((Mount(g.replace(gravity_angle=0.7), make_basis(basis, size, 8.0), coupling, 0.7),)))
    plain = HubBeamModel(g, make_basis(basis, size, 8.0), coupling)
    assert _same(turned.equations.residual(q, qd, qdd, 0.4, turned.parameter_values),
                 plain.equations.residual(q, qd, qdd, 0.4, plain.parameter_values)) < 1e-12


def test_beams_on_a_prescribed_hub_are_each_their_own_model():
    """Two different beams (NS-PIM 7 with a payload, FEM 3 with other parameters, hub radius and
    mount angle, both on the full model: each beam's running foreshortening integrals start at
    its own root): under a prescribed spin each beam's equations are those of its own
    single-beam model (to 1e-12), the hub torque the sum of theirs, and the runs follow each
    single beam's to the integrator's tolerance."""
    b1 = WU_HAUG.replace(tip_mass=1.0, tip_inertia=0.1)
    b2 = WU_HAUG.replace(E=5e10, rho=2500.0, hub_radius=0.4, bending_damping=2.0)
    m1, m2 = Mount(b1, make_basis("nspim", 7, 8.0), "full"), Mount(b2, make_basis("fem", 3, 8.0), "full", 2.1)
    both = HubBeamModel.of(Structure((m1, m2), hub_inertia=3.0))
    s1, s2 = (HubBeamModel.of(Structure((m,), hub_inertia=3.0)) for m in (m1, m2))
    rng = np.random.default_rng(4)
    q, qd, qdd = (rng.normal(0, 0.05, both.n) for _ in range(3))
    cut = s1.n
    parts = [(s1, np.r_[0, 1:cut]), (s2, np.r_[0, cut:both.n])]
    res = np.array(both.eom.residual(q, qd, qdd, 0.0)).ravel()
    hub = -3.0 * qdd[0]                         # the hub's own inertia is in both single models
    for model, idx in parts:
        own = np.array(model.eom.residual(q[idx], qd[idx], qdd[idx], 0.0)).ravel()
        assert _same(res[idx[1:]], own[1:]) < 1e-12
        hub += own[0]
    assert res[0] == pytest.approx(hub, rel=1e-12)
    drive = SpinUp(4.0, 8.0)
    run = simulate(both, drive, t_end=3.0, dt=0.1, **TIGHT)
    for k, model in enumerate((s1, s2), start=1):           # the error norms differ: 2e-8 measured
        alone = simulate(model, drive, t_end=3.0, dt=0.1, **TIGHT)
        for name in ("tip_uy", "tip_ux"):
            assert np.abs(run[f"{name}[{k}]"] - alone[name]).max() < 1e-7 * np.abs(alone[name]).max()
    assert np.array_equal(run["tip_uy"], run["tip_uy[1]"]) and np.array_equal(run["tip_vy"], run["tip_rate[1]"])


def test_two_alike_beams_on_opposite_sides_of_a_free_hub_move_alike():
    """Two identical beams at 0 and pi on a hub driven by the sine torque: their tips move
    alike (to 1e-12), and the hub and each tip as one beam on a hub of half the inertia under
    half the torque (the symmetric motion; to the integrator's tolerance: 1e-8 of the angle
    measured at rtol 1e-8)."""
    beam = WU_HAUG.replace(tip_mass=0.5, hub_radius=0.3)
    mounts = tuple(Mount(beam, make_basis("nspim", 7, 8.0), "exact", a) for a in (0.0, math.pi))
    pair = HubBeamModel.of(Structure(mounts, hub_inertia=2.0))
    tol = dict(rtol=1e-8, atol=1e-10, progress=False)
    run = simulate(pair, SineTorque(20.0, 4.0), t_end=4.0, dt=0.2, **tol)
    assert _same(run["tip_uy[1]"], run["tip_uy[2]"]) < 1e-12 and _same(run["tip_ux[1]"], run["tip_ux[2]"]) < 1e-12
    half = simulate(HubBeamModel(beam.replace(hub_inertia=1.0), make_basis("nspim", 7, 8.0)),
                    SineTorque(10.0, 4.0), t_end=4.0, dt=0.2, **tol)
    assert np.abs(run["theta"] - half["theta"]).max() < 1e-6 * np.abs(half["theta"]).max()
    assert np.abs(run["tip_uy[2]"] - half["tip_uy"]).max() < 1e-6 * np.abs(half["tip_uy"]).max()
    assert run["work"][-1] == pytest.approx(2 * half["work"][-1], rel=1e-6)


def test_gravity_on_opposite_beams_balances_the_hub():
    """Gravity (-Y) on two alike beams at 0 and pi of a free hub: each sags down, the first toward
    its -y, the second (pointing along -X) toward its own +y, and the hub stays balanced; one
    beam alone turns the hub clockwise under its weight."""
    beam = WU_HAUG.replace(E=WU_HAUG.E * 10, gravity=9.81, bending_damping=20.0, hub_inertia=5.0)
    mounts = tuple(Mount(beam, make_basis("fem", 3, 8.0), "exact", a) for a in (0.0, math.pi))
    pair = simulate(HubBeamModel.of(Structure(mounts)), AppliedTorque(0.0), t_end=1.0, dt=0.1, progress=False)
    assert np.abs(pair["theta"]).max() < 1e-9
    assert np.all(pair["tip_uy[1]"][1:] < 0) and np.allclose(pair["tip_uy[2]"], -pair["tip_uy[1]"], rtol=1e-6, atol=1e-12)
    alone = simulate(HubBeamModel.of(Structure(mounts[:1])), AppliedTorque(0.0), t_end=1.0, dt=0.1, progress=False)
    assert np.all(alone["theta"][1:] < 0)


def test_two_sagged_beams_stay_at_rest_on_a_held_hub():
    """Two beams on the full model (each with its running foreshortening integrals from its own
    root) started in their static equilibrium under gravity, the hub held: the start's algebraic
    variables (the accelerations and the running sums of the deformed beams) satisfy the DAE's
    equations, and the beams stay at rest (1e-8 m over 1 s)."""
    from symbeam import PrescribedSpin, static_equilibrium
    beam = WU_HAUG.replace(E=WU_HAUG.E * 100, gravity=9.81, bending_damping=50.0)
    mounts = (Mount(beam, make_basis("nspim", 6, 8.0), "full"), Mount(beam.replace(tip_mass=0.5),
                                                                      make_basis("nspim", 5, 8.0), "full", 2.5))
    model = HubBeamModel.of(Structure(mounts))
    q0, _ = static_equilibrium(model)
    from symbeam.assembly.dae import system
    from symbeam.simulation.start import initial_algebraic
    hold = PrescribedSpin(0.0)
    s = system(model, hold)
    P = s.parameters(model, hold)
    z0 = initial_algebraic(model, s, q0, 0 * q0, 0.0, P)          # the accelerations and the running sums
    alg = np.array(s.function()(0.0, s.initial_state(q0, 0 * q0), z0, P, [])[1]).ravel() * model.stiffness_scale
    assert np.abs(alg).max() < 1e-9 * np.abs(z0).max()          # (the DAE divides them by its stiffness scale)
    res = simulate(model, hold, t_end=1.0, dt=0.1, q0=q0, rtol=1e-9, atol=1e-11, progress=False)
    for k in (1, 2):
        assert np.abs(res[f"tip_uy[{k}]"] - res[f"tip_uy[{k}]"][0]).max() < 1e-8 and abs(res[f"tip_uy[{k}]"][0]) > 1e-3


def test_alike_beams_on_a_held_hub_have_the_single_beams_frequencies_twice():
    """Held at rest, two alike beams vibrate each as one: every frequency of the single beam
    twice (a symmetric and an antisymmetric mode), to 1e-10."""
    beam = WU_HAUG.replace(tip_mass=0.3)
    mounts = tuple(Mount(beam, make_basis("fem", 4, 8.0), "exact", a) for a in (0.0, 2.0))
    pair = modal_analysis(HubBeamModel.of(Structure(mounts)), Omega=0.0).frequencies(4, dimensionless=False)
    one = modal_analysis(HubBeamModel(beam, make_basis("fem", 4, 8.0)), Omega=0.0).frequencies(2, dimensionless=False)
    np.testing.assert_allclose(pair, np.repeat(one, 2), rtol=1e-10)


def test_a_structure_names_what_is_wrong():
    beam, basis = WU_HAUG, make_basis("nspim", 5, 8.0)
    with pytest.raises(ValueError, match="mounts"):
        Structure(())
    with pytest.raises(ValueError, match="angle"):
        Mount(beam, basis, angle=float("nan"))
    with pytest.raises(ValueError, match="basis.length"):
        Mount(beam.replace(length=9.0), basis)
    with pytest.raises(ValueError, match="coupling"):
        Mount(beam, basis, "second-order")
    model = HubBeamModel.of(Structure((Mount(beam, basis), Mount(beam, make_basis("nspim", 5, 8.0), angle=1.0))))
    names = model.parameter_names
    assert names[:7] == ("E[1]", "rho[1]", "S[1]", "I[1]", "J_h", "a[1]", "E[2]")
    assert len(set(names)) == len(names) and names.count("J_h") == 1


def test_the_linearisation_of_several_beams_reads_the_first_beams_tip_and_root_curvature():
    """The outputs of linearize (the input shapers' design model): the first beam's tip and root
    curvature rows are those of that beam alone, nothing on the second beam's coordinates."""
    from symbeam import HermiteFEM, NSPIM
    from symbeam.analysis.linear import linearize
    beam = Beam.named("wu-haug")
    single = HubBeamModel.build("nspim", 5, beam)
    both = HubBeamModel.of(Structure((Mount(beam, NSPIM(5, beam.length)),
                                      Mount(beam.replace(length=5.0), HermiteFEM(2, 5.0), angle=math.pi))))
    a, b = linearize(single), linearize(both)
    n1, m = single.n, both.n
    for name in ("tip_uy", "root_bending_strain"):
        ra, rb = a.C[a.outputs.index(name)], b.C[b.outputs.index(name)]
        assert np.abs(ra).max() > 0
        np.testing.assert_allclose(rb[:n1], ra[:n1], rtol=1e-12, atol=1e-15, err_msg=name)
        assert not rb[n1:].any(), name
