"""Gravity in the plane of motion, on the beam, its tip body and through the hub radius: the
linear sag of a cantilever, the pull along its axis, a large sag against an independent chain
of rigid links, the energy balance with gravity's potential, and a sagged start that stays at
rest."""

from __future__ import annotations

import math

import numpy as np
import pytest

from chain_reference import chain_sag
from symbeam import Beam, HubBeamModel, PrescribedSpin, SineTorque, simulate
from symbeam.analysis.equilibrium import static_equilibrium
from symbeam.analysis.modal import steady_state

WU_HAUG = Beam.named("wu-haug")
#: stiff enough that the sag is linear to 1e-5: rho S g L^4 / (8 EI) = 0.0179 m
STIFF = WU_HAUG.replace(E=WU_HAUG.E * 100, gravity=9.81, tip_mass=0.3, tip_offset=0.25)


def tip(model, q):
    ux, uy = (float(v) for v in model.outputs(q, 0 * q)[:2])
    return ux, uy


def linear_sag(beam: Beam) -> float:
    """The cantilever's tip deflection (``-Y``) under its weight and the tip body's, whose centre
    ``d_t`` beyond the tip adds the moment ``m_t g d_t``."""
    g, L, EI = beam.gravity, beam.length, beam.EI
    return -(beam.mass_per_length * g * L**4 / (8 * EI) + beam.tip_mass * g * L**3 / (3 * EI)
             + beam.tip_mass * g * beam.tip_offset * L**2 / (2 * EI))


@pytest.mark.parametrize("basis,size,tol", [("fem", 6, 1e-11), ("nspim", 41, 1.2e-3), ("amm", 4, 1e-3)])
@pytest.mark.parametrize("coupling", ["first-order", "zero", "exact"])
def test_a_horizontal_cantilever_sags_by_the_linear_deflection(basis, size, coupling, tol):
    """The hub held at 0 (the beam along +X), gravity along -Y: the tip goes down by
    ``rho S g L^4 / (8 EI) + m_t g L^3 / (3 EI) + m_t g d_t L^2 / (2 EI)``; FEM's cubics are exact
    for the small-slope models, the exact model departs at the order of the squared slope
    (1e-5 here)."""
    model = HubBeamModel.build(basis, size, STIFF, coupling)
    q0, qd0 = static_equilibrium(model)
    ref = linear_sag(STIFF)
    ux, uy = tip(model, q0)
    assert abs(uy / ref - 1) < (tol if coupling != "exact" else max(tol, 2e-5)) and uy < 0
    assert np.all(qd0 == 0) and q0[0] == 0.0
    # the same from the modal analysis's steady state at rest (Newton on the same equations)
    assert steady_state(model, 0.0).bending_offset(STIFF.length)[0] == pytest.approx(uy, rel=1e-9)


def test_nspim_sags_at_second_order():
    errors = [abs(tip(m, static_equilibrium(m)[0])[1] - linear_sag(STIFF))
              for m in (HubBeamModel.build("nspim", n, STIFF, "first-order") for n in (11, 21, 41))]
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 1.9), rates


@pytest.mark.parametrize("coupling", ["exact", "first-order"])
def test_gravity_along_the_axis_stretches_or_shortens_the_beam(coupling):
    """Gravity turned by pi/2 pulls along +X, the beam's axis: its tip moves out by
    ``rho g L^2 / (2 E) + m_t g L / (E S)`` without bending; turned up by the hub (theta = pi/2),
    under gravity along -Y, it shortens by as much."""
    beam = STIFF.replace(gravity_angle=math.pi / 2, tip_offset=0.0)
    ref = beam.rho * beam.gravity * beam.length**2 / (2 * beam.E) + beam.tip_mass * beam.gravity * beam.length / beam.ES
    model = HubBeamModel.build("fem", 4, beam, coupling)
    ux, uy = tip(model, static_equilibrium(model)[0])
    assert ux == pytest.approx(ref, rel=1e-6) and abs(uy) < 1e-12
    up = HubBeamModel.build("fem", 4, beam.replace(gravity_angle=0.0), coupling)
    ux, uy = tip(up, static_equilibrium(up, theta=math.pi / 2)[0])
    assert ux == pytest.approx(-ref, rel=1e-6) and abs(uy) < 1e-12


@pytest.mark.parametrize("basis,size,tol", [("fem", 10, 5e-5), ("nspim", 41, 1.2e-3), ("amm", 5, 4e-5)])
def test_a_hanging_beam_is_stiffened_by_the_weight_below_it(basis, size, tol):
    """Gravity along the beam's axis (turned by pi/2: the beam hangs from the hub): the tension
    ``rho S g (L - x)`` of the weight below raises the bending frequencies, those of
    ``w'''' - (c (1 - xi) w')' = omega_bar^2 w``, ``c = rho S g L^3 / EI = 1.79`` (Chebyshev
    collocation, independent of every basis: +10.8 % on the first mode); every model with the
    foreshortening or exact kinematics gets it on the first two modes (FEM 10: 8e-7 and 3.2e-5), the
    zero model misses it as it misses the centrifugal stiffening."""
    from symbeam.analysis.modal import modal_analysis, reference_frequencies
    beam = WU_HAUG.replace(gravity=9.81, gravity_angle=math.pi / 2)
    c = beam.mass_per_length * beam.gravity * beam.length**3 / beam.EI
    ref = reference_frequencies(math.sqrt(c / 1e8), 1e8, 2, inplane=False)     # the tension c (1 - xi)
    for coupling in ("exact", "full", "first-order"):
        w = modal_analysis(HubBeamModel.build(basis, size, beam, coupling), Omega=0.0).frequencies(2)
        assert np.all(np.abs(w / ref - 1) < tol), (coupling, w / ref - 1)
    zero = modal_analysis(HubBeamModel.build(basis, size, beam, "zero"), Omega=0.0).frequencies(1)[0]
    assert zero < 0.92 * ref[0] and ref[0] > 1.1 * 3.5160


def test_a_large_sag_is_that_of_a_chain_of_rigid_links():
    """A soft cantilever (``rho S g L^3 / EI = 4``, linear theory: a tip 1.27 L down) with a payload
    of half its mass 0.1 L beyond the tip: the exact model's tip against the chain of 800 rigid
    links (an independent formulation in angles), FEM converging at fourth order to it (8, 16, 32
    elements: 2.0e-3, 1.6e-4, 7e-7 m measured)."""
    L, EI, rhoS, g, m_t, d_t = 1.0, 1.0, 1.0, 4.0, 0.5, 0.1
    ref = np.array(chain_sag(L, EI, rhoS, g, 800, m_t, d_t))
    beam = Beam(length=L, E=1e6, S=1.0, I=1e-6, rho=1.0, gravity=g, tip_mass=m_t, tip_offset=d_t)
    errors = []
    for n in (8, 16):
        model = HubBeamModel.build("fem", n, beam)
        errors.append(np.hypot(*(np.array(tip(model, static_equilibrium(model)[0])) - ref)))
    assert errors[-1] < 2e-4 and errors[0] > 8 * errors[1], errors
    assert ref[1] > 0.6 * linear_sag(beam) and ref[0] < -0.3 * L      # far from linear: 0.67 L down, 0.33 L in


def test_a_sagged_start_stays_at_rest_and_an_undeformed_one_falls():
    """Started in the static equilibrium (``static_equilibrium``), the hub held, the beam does not
    move (its tip within 1e-7 m over 2 s, at rest); started undeformed (gravity applied at t = 0),
    it falls through it and (damped) swings about it."""
    model = HubBeamModel.build("fem", 3, STIFF.replace(bending_damping=50.0))
    q0, _ = static_equilibrium(model)
    hold = PrescribedSpin(0.0)
    res = simulate(model, hold, t_end=2.0, dt=0.1, q0=q0, rtol=1e-9, atol=1e-11, progress=False)
    sag = tip(model, q0)[1]
    assert np.abs(res["tip_uy"] - sag).max() < 1e-7 and np.abs(res["tip_vy"]).max() < 1e-6
    fall = simulate(model, hold, t_end=2.0, dt=0.02, progress=False)
    assert fall["tip_uy"].min() < 1.5 * sag and abs(np.mean(fall["tip_uy"]) / sag - 1) < 0.1


@pytest.mark.parametrize("coupling", ["exact", "full"])
def test_gravity_works_on_the_energy_balance_of_a_torque_driven_hub(coupling):
    """The hub free under the sine torque, the beam (damped) on a hub of radius 0.5 m swinging
    through a vertical plane from rest, undeformed: ``T + V_strain + V_gravity + dissipated -
    work`` stays at its start value to the integrator's tolerance (measured: 5e-7 of gravity's
    swing at rtol 1e-7), gravity's potential swinging by 96 J."""
    beam = WU_HAUG.replace(E=WU_HAUG.E * 10, gravity=9.81, tip_mass=0.3, hub_radius=0.5, hub_inertia=5.0,
                           bending_damping=50.0, axial_damping=1e3)
    model = HubBeamModel.build("nspim", 7, beam, coupling)
    res = simulate(model, SineTorque(30.0, 3.0), t_end=3.0, dt=0.1, rtol=1e-7, atol=1e-9, progress=False)
    total = res["kinetic"] + res["strain"] + res["potential"] + res["dissipated"] - res["work"]
    assert np.abs(total - total[0]).max() < 5e-6 * np.ptp(res["potential"]) and np.ptp(res["potential"]) > 50.0


def test_a_spinning_hub_under_gravity_has_no_steady_state():
    with pytest.raises(ValueError, match="Omega"):
        steady_state(HubBeamModel.build("nspim", 5, STIFF), 2.0)


def test_a_stiff_arm_on_a_free_hub_swings_down_as_a_rigid_pendulum():
    """A stiff arm (E x 100, damped) with a payload on a free hub of radius 0.5 m, let go from its
    sagged start: the hub falls as the rigid pendulum ``J theta'' = -g M cos(theta)`` with
    ``M = rho S L (a + L/2) + m_t (a + L + d_t)`` and ``J = J_h + rho S ((a + L)^3 - a^3)/3 +
    m_t (a + L + d_t)^2 + J_t`` (the hub radius is 5 % of M and 6 % of J), within 1e-2 of its angle
    (4.2e-3 measured: the arm's sag and vibration)."""
    from scipy.integrate import solve_ivp

    from symbeam import AppliedTorque
    beam = WU_HAUG.replace(E=WU_HAUG.E * 100, bending_damping=200.0, gravity=9.81, hub_radius=0.5, hub_inertia=2.0,
                           tip_mass=1.0, tip_offset=0.2, tip_inertia=0.1)
    a, L, arm = beam.hub_radius, beam.length, beam.hub_radius + beam.length + beam.tip_offset
    M = beam.mass_per_length * L * (a + L / 2) + beam.tip_mass * arm
    J = beam.hub_inertia + beam.beam_inertia + beam.tip_mass * arm**2 + beam.tip_inertia
    t = np.linspace(0.0, 1.5, 16)
    rigid = solve_ivp(lambda _, y: [y[1], -beam.gravity * M * math.cos(y[0]) / J], (0, 1.5), [0.0, 0.0], t_eval=t,
                      rtol=1e-12, atol=1e-12).y[0]
    model = HubBeamModel.build("nspim", 5, beam)
    res = simulate(model, AppliedTorque(0.0), t=t, q0=static_equilibrium(model)[0], rtol=1e-8, atol=1e-10,
                   progress=False)
    assert np.abs(res["theta"] - rigid).max() < 1e-2 * np.abs(rigid).max() and rigid[-1] < -1.0
