"""Kelvin-Voigt damping of each model's own strains (Rayleigh's dissipation function), against
the damping ratio of a Kelvin-Voigt beam, zeta = d_K omega / (2 E I): from the modal analysis
and from the decay of a free vibration; the energy it takes (T + V + dissipated = work, to the
integrator's tolerance); and no effect at rest."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, PrescribedSpin, SineTorque, simulate
from symbeam.analysis.modal import modal_analysis, steady_state

WU_HAUG = Beam.named("wu-haug")
MODELS = [("fem", 6, "exact"), ("nspim", 21, "exact"), ("amm", 4, "exact"), ("fem", 6, "first-order"),
          ("nspim", 21, "full"), ("amm", 4, "zero")]


@pytest.mark.parametrize("basis,size,coupling", MODELS)
def test_the_modal_damping_ratio_is_that_of_a_kelvin_voigt_beam(basis, size, coupling):
    """At rest, damping proportional to the strains' stiffness: each bending mode of (undamped)
    frequency ``omega`` gets ``zeta = d_K omega / (2 E I)``, the first axial mode
    ``d_eps omega / (2 E S)``; the damped frequency is ``omega sqrt(1 - zeta^2)``. To 1e-7: the
    round-off of the non-symmetric eigenproblem, whose spectrum spans four decades (2e-9 measured)."""
    beam = WU_HAUG.replace(bending_damping=10.0, axial_damping=2e3)
    plain = modal_analysis(HubBeamModel.build(basis, size, WU_HAUG, coupling), Omega=0.0)
    damped = modal_analysis(HubBeamModel.build(basis, size, beam, coupling), Omega=0.0)
    w = plain.frequencies(3, dimensionless=False)
    zeta = 10.0 * w / (2 * beam.EI)
    np.testing.assert_allclose(damped.damping_ratios(3), zeta, rtol=1e-7)
    np.testing.assert_allclose(damped.frequencies(3, dimensionless=False), w * np.sqrt(1 - zeta**2), rtol=1e-7)
    wa = plain.omega[plain.indices("axial")[0]]
    assert damped.damping_ratio[damped.indices("axial")[0]] == pytest.approx(2e3 * wa / (2 * beam.ES), rel=1e-6)
    assert damped.stable and np.all(damped.growth < 0) and np.all(plain.damping_ratio == 0)


def _peaks(t, y):
    """The maxima of a sampled signal, each refined by the parabola through its three samples."""
    i = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1
    a, b, c = y[i - 1], y[i], y[i + 1]
    shift = 0.5 * (a - c) / (a - 2 * b + c)
    return t[i] + shift * (t[1] - t[0]), b - 0.25 * (a - c) * shift


@pytest.mark.parametrize("basis,size,coupling", [("fem", 3, "exact")])
def test_a_free_vibration_decays_at_the_damping_ratio(basis, size, coupling):
    """The hub slews by 0.05 rad in 1 s and stops; the tip's free vibration then decays by the
    logarithmic decrement of ``zeta = d_K omega_1 / (2 E I) = 0.01`` (its mode; the higher modes,
    damped 6 times as much and more, have died out): measured from the peaks within 5e-3 of it,
    and of the modal analysis's ratio. (NS-PIM 11 on the first-order model, measured: within
    8e-4, FEM 3 on the exact model 3.5e-3.)"""
    zeta, T0 = 0.01, 1.0
    w1 = modal_analysis(HubBeamModel.build(basis, size, WU_HAUG, coupling), Omega=0.0).frequencies(1, dimensionless=False)[0]
    beam = WU_HAUG.replace(bending_damping=2 * zeta * WU_HAUG.EI / w1)
    model = HubBeamModel.build(basis, size, beam, coupling)
    slew = PrescribedSpin(lambda t: ca.if_else(t < T0, 0.05 * (1 - ca.cos(2 * math.pi * t / T0)) / T0, 0.0))
    period = 2 * math.pi / w1
    res = simulate(model, slew, t=np.linspace(0, T0 + 5 * period, 1001), rtol=1e-8, atol=1e-10, progress=False)
    late = res.t > T0 + period
    tp, yp = _peaks(res.t[late], res["tip_uy"][late])
    delta = np.log(yp[:-1] / yp[1:])
    measured = delta / np.sqrt(4 * math.pi**2 + delta**2)
    assert len(measured) >= 3 and np.all(np.abs(measured / zeta - 1) < 5e-3), measured
    assert modal_analysis(model, Omega=0.0).damping_ratios(1)[0] == pytest.approx(zeta, rel=1e-7)
    # and without damping it does not decay (the same peaks within 1e-3)
    free = simulate(HubBeamModel.build(basis, size, WU_HAUG, coupling), slew, t=res.t, rtol=1e-8, atol=1e-10,
                    progress=False)
    _, y0 = _peaks(res.t[late], free["tip_uy"][late])
    assert np.ptp(y0) < 5e-3 * y0.max() and yp[-1] < 0.9 * yp[0]


def test_the_energy_the_damping_takes_closes_the_balance():
    """Torque-driven, damped: ``T + V + dissipated = work`` to the integrator's tolerance (ten times
    closer at rtol 1e-9 than at 1e-7; the explicit form with CVODES too), the dissipated energy
    growing, and a visible share of the work (the damping is not vanishing)."""
    beam = WU_HAUG.replace(bending_damping=20.0, axial_damping=1e3, tip_mass=0.5)
    model = HubBeamModel.build("fem", 3, beam)
    misfit = {}
    for solver, rtol in (("idas", 1e-7), ("idas", 1e-9), ("cvodes", 1e-7)):
        res = simulate(model, SineTorque(10.0, 4.0), t_end=6.0, dt=0.2, rtol=rtol, atol=rtol * 1e-2, solver=solver,
                       progress=False)
        balance = res["kinetic"] + res["strain"] + res["dissipated"] - res["work"]
        misfit[solver, rtol] = np.abs(balance).max() / res["work"].max()
        assert np.all(np.diff(res["dissipated"]) >= 0) and res["dissipated"][-1] > 1e-2 * res["work"].max()
    assert max(misfit.values()) < 1e-4 and misfit["idas", 1e-9] < 0.1 * misfit["idas", 1e-7], misfit


@pytest.mark.parametrize("coupling", ["exact", "full"])
def test_damping_has_no_effect_at_rest(coupling):
    """The relative equilibrium of steady spin and the static sag under gravity are those of the
    undamped beam (the damping force vanishes at rest), to round-off."""
    damped = WU_HAUG.replace(bending_damping=50.0, axial_damping=1e4)
    a, b = (steady_state(HubBeamModel.build("nspim", 11, beam, coupling), 5.0) for beam in (WU_HAUG, damped))
    assert np.abs(a.y - b.y).max() <= 1e-12 * np.abs(a.y).max() and abs(b.torque) < 1e-9
    from symbeam.analysis.equilibrium import static_equilibrium
    sag = [static_equilibrium(HubBeamModel.build("fem", 4, beam.replace(gravity=9.81), coupling))[0]
           for beam in (WU_HAUG, damped)]
    assert np.abs(sag[0] - sag[1]).max() <= 1e-12 * np.abs(sag[0]).max()
