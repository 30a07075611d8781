"""A rigid body at the beam's end (mass m_t, inertia J_t, centre d_t along the end tangent) on
every basis and every model, against the continuum: the frequency equation of a cantilever
with a tip body, the exact stretch of a spinning bar pulled by it, the rigid hub law with its
inertia, and which way it bends the tip."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from symbeam import Beam, HubBeamModel, SineTorque, SpinUp, simulate
from symbeam.analysis.modal import modal_analysis, steady_state

WU_HAUG = Beam.named("wu-haug")
COUPLINGS = ("exact", "full", "first-order", "zero")
#: (basis, size, relative accuracy of the first frequency, from below (NS-PIM) or above)
#: (AMM's modes are the bare cantilever's: with a body's inertia and offset at the end they
#: converge slowly, 5.4e-4 with 4 modes)
BASES = [("fem", 8, 1e-6, +1), ("nspim", 41, 3e-4, -1), ("amm", 4, 1e-3, +1)]


def tip_body_frequency(beam: Beam, mass: float, inertia: float, offset: float) -> float:
    """The first frequency (rad/s) of the Euler-Bernoulli cantilever with a rigid tip body, from
    the continuum: ``v = A (cosh bx - cos bx) + B (sinh bx - sin bx)`` with the body's conditions
    at ``x = L`` (the variation of ``T = 1/2 m (v' + d v'_x)^2 + 1/2 J v'_x^2``):
    ``EI v'' = w^2 (m d (v + d v_x) + J v_x)``, ``EI v''' = -w^2 m (v + d v_x)``; the root of the
    2 x 2 determinant. With ``d = J = 0``: ``1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0``."""
    L, EI, rhoS = beam.length, beam.EI, beam.mass_per_length

    def det(b):
        k = b / L
        c, co, s, si = math.cosh(b), math.cos(b), math.sinh(b), math.sin(b)
        v = np.array([c - co, s - si])
        v1, v2, v3 = k * np.array([s + si, c - co]), k**2 * np.array([c + co, s + si]), k**3 * np.array([s - si, c + co])
        w2 = EI * k**4 / rhoS
        rows = [EI * v2 - w2 * (mass * offset * (v + offset * v1) + inertia * v1), EI * v3 + w2 * mass * (v + offset * v1)]
        return np.linalg.det(np.array(rows)) / (c * c)

    grid = np.linspace(0.3, 3.0, 400)           # the first root: below 1.8751 with a body
    values = [det(b) for b in grid]
    i = next(i for i in range(len(grid) - 1) if values[i] * values[i + 1] < 0)
    b = brentq(det, grid[i], grid[i + 1], xtol=1e-15)
    return (b / L) ** 2 * math.sqrt(EI / rhoS)


def test_the_reference_is_the_classical_frequency_equation():
    """With only a mass: the root of ``1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0``
    (mu = 0.5: b = 1.41996), and 1.8751 without one."""
    mu = 0.5
    classical = brentq(lambda b: 1 + math.cos(b) * math.cosh(b)
                       + mu * b * (math.cos(b) * math.sinh(b) - math.sin(b) * math.cosh(b)), 0.5, 1.875)
    m = mu * WU_HAUG.mass_per_length * WU_HAUG.length
    assert tip_body_frequency(WU_HAUG, m, 0.0, 0.0) == pytest.approx(classical**2 * WU_HAUG.omega_ref, rel=1e-12)
    assert tip_body_frequency(WU_HAUG, 0.0, 0.0, 0.0) == pytest.approx(1.8751041**2 * WU_HAUG.omega_ref, rel=1e-7)


@pytest.mark.parametrize("coupling", COUPLINGS)
@pytest.mark.parametrize("basis,size,tol,side", BASES, ids=[b for b, *_ in BASES])
def test_a_cantilever_with_a_tip_body_has_the_frequency_of_the_continuum(basis, size, tol, side, coupling):
    """Modal analysis at rest of every basis and model, a payload of half the beam's mass with its
    own inertia and offset: the first frequency within ``tol`` of the continuum's, NS-PIM from
    below (softer), FEM and AMM from above; a bare beam's is higher (the payload lowers it)."""
    m_t = 0.5 * WU_HAUG.mass_per_length * WU_HAUG.length
    J_t, d_t = 0.4, 0.3
    model = HubBeamModel.build(basis, size, WU_HAUG.replace(tip_mass=m_t, tip_inertia=J_t, tip_offset=d_t), coupling)
    w = modal_analysis(model, Omega=0.0).frequencies(1, dimensionless=False)[0]
    ref = tip_body_frequency(WU_HAUG, m_t, J_t, d_t)
    assert abs(w / ref - 1) < tol and side * (w - ref) > 0
    assert ref < 0.8 * tip_body_frequency(WU_HAUG, 0.0, 0.0, 0.0)


def test_nspim_converges_to_the_tip_body_frequency_at_second_order():
    m_t = WU_HAUG.mass_per_length * WU_HAUG.length
    beam = WU_HAUG.replace(tip_mass=m_t, tip_inertia=0.2)
    ref = tip_body_frequency(WU_HAUG, m_t, 0.2, 0.0)
    errors = [ref - modal_analysis(HubBeamModel.build("nspim", n, beam, "first-order"), Omega=0.0)
              .frequencies(1, dimensionless=False)[0] for n in (11, 21, 41)]
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.array(errors) > 0) and np.all(rates > 1.8), rates


def exact_stretch_with_tip(beam: Beam, Omega: float, mass: float, offset: float) -> float:
    """The tip stretch of the spinning bar ``E S w1'' + rho S Omega^2 (a + x + w1) = 0``,
    ``w1(0) = 0``, pulled at its end by the body's centrifugal force,
    ``E S w1'(L) = mass Omega^2 (a + L + w1(L) + offset)``: ``w1 = a cos kx + C sin kx - (a + x)``."""
    a, L, ES = beam.hub_radius, beam.length, beam.ES
    k = Omega * math.sqrt(beam.rho / beam.E)
    f = mass * Omega**2 / ES
    # w1'(L) = -a k sin kL + C k cos kL - 1 = f (a cos kL + C sin kL + offset)
    C = (1 + a * k * math.sin(k * L) + f * (a * math.cos(k * L) + offset)) / (k * math.cos(k * L) - f * math.sin(k * L))
    return a * math.cos(k * L) + C * math.sin(k * L) - (a + L)


@pytest.mark.parametrize("basis,size", [("fem", 6), ("nspim", 41)])
def test_steady_spin_stretches_the_beam_by_the_tip_bodys_centrifugal_force(basis, size):
    """The relative equilibrium at 6 rad/s on a hub of radius 0.5 m with a 3 kg body 0.2 m beyond
    the tip: the tip stretch of the exact bar solution (FEM's linear bar elements are exact at
    the nodes; NS-PIM's to its order), and the body's share ``m_t Omega^2 (a + L + d_t) L / E S``
    is what it adds."""
    beam = WU_HAUG.replace(hub_radius=0.5, tip_mass=3.0, tip_offset=0.2)
    W = 6.0
    for coupling in ("full", "exact"):
        s = steady_state(HubBeamModel.build(basis, size, beam, coupling), W)
        ref = exact_stretch_with_tip(beam, W, 3.0, 0.2)
        bare = exact_stretch_with_tip(beam, W, 0.0, 0.0)
        assert abs(s.tip_stretch / ref - 1) < (1e-7 if basis == "fem" else 2e-4)
        assert abs(s.bending_offset(beam.length)[0]) < 1e-12
    assert ref - bare == pytest.approx(3.0 * W**2 * (0.5 + 8.0 + 0.2) * 8.0 / beam.ES, rel=1e-3)


@pytest.mark.parametrize("basis,size", [("nspim", 5), ("fem", 2), ("amm", 2)])
def test_a_stiff_beam_with_a_tip_body_follows_the_rigid_hub_law(basis, size):
    """A beam 1000 times stiffer under the sine torque: the hub turns as a rigid body of inertia
    ``J_h + rho S ((a + L)^3 - a^3) / 3 + m_t (a + L + d_t)^2 + J_t`` to 5e-4 of the final angle
    (measured 2.6e-4: the beam's own vibration; the body's inertia is 4.6e-3 of the whole, its
    offset's share 7e-2)."""
    beam = WU_HAUG.replace(E=WU_HAUG.E * 1e3, hub_radius=0.3, tip_mass=1.5, tip_inertia=0.7, tip_offset=0.4)
    res = simulate(HubBeamModel.build(basis, size, beam), SineTorque(10.0, 4.0), t_end=4.0, dt=0.5,
                   rtol=1e-8, atol=1e-8, progress=False)
    J = beam.hub_inertia + beam.beam_inertia + 1.5 * (0.3 + 8.0 + 0.4) ** 2 + 0.7
    w = 2 * math.pi / 4.0
    theta = 10.0 / J * (res.t / w - np.sin(w * res.t) / w**2)
    assert np.max(np.abs(res["theta"] - theta)) < 5e-4 * theta[-1]


def test_a_tip_mass_makes_the_tip_lag_more_in_a_spin_up():
    """Under a prescribed spin-up the tip lags the hub (u_y < 0), more with a payload once the
    beam carries the load (after its first period, 2.2 s; before, the tip flies free of the
    clamp's stiffness either way), and the hub must give more torque."""
    drive = SpinUp(4.0, 15.0)
    runs = [simulate(HubBeamModel.build("nspim", 7, WU_HAUG.replace(tip_mass=m)), drive, t_end=4.0, dt=0.5,
                     progress=False) for m in (0.0, 1.0)]
    late = runs[0].t >= 2.0
    assert np.all(runs[1]["tip_uy"][late] < 1.3 * runs[0]["tip_uy"][late]) and np.all(runs[0]["tip_uy"][1:] < 0)
    assert np.all(runs[1]["torque"][late] > runs[0]["torque"][late])


def test_the_small_slope_models_turn_an_offset_body_with_their_own_tangent():
    """Spinning (gamma = 6) with a payload 1 m beyond the tip: the first two frequencies of the
    full and first-order models, whose end tangent is ``(1 - w2'^2 / 2, w2')``, are the exact
    model's (``p'(L) / |p'(L)|``) within 2e-4 (1.7e-4 measured). With ``(1, w2')`` the body would
    move outwards as the end turns, a spurious softening: they would be 48 % low (measured)."""
    beam = WU_HAUG.replace(tip_mass=0.5 * WU_HAUG.mass_per_length * WU_HAUG.length, tip_offset=1.0,
                           tip_inertia=0.05)
    w = {c: modal_analysis(HubBeamModel.build("fem", 8, beam, c), gamma=6.0).frequencies(2)
         for c in ("exact", "full", "first-order")}
    for coupling in ("full", "first-order"):
        assert np.all(np.abs(w[coupling] / w["exact"] - 1) < 2e-4), (coupling, w[coupling] / w["exact"] - 1)
