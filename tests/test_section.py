"""The section's frame (torsion, unequal bending stiffnesses, pitch) against independent references:
the shaft's torsional frequencies, the elastica of each principal axis, Prandtl's lateral-torsional
buckling load, the clamped cantilever's frequencies, the isotropic 3-D model, conservation laws
and the frame's geometry computed numerically."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq

from symbeam import Beam, HermiteFEM, HubBeamModel, NSPIM, SineTorque, SpinUp, simulate
from symbeam.analysis.closed_form import cantilever_frequency_coefficients, elastica
from symbeam.analysis.modal import modal_analysis
from symbeam.analysis.spatial_static import solve_static_3d, stability
from symbeam.bases.strains import reference_twist, section_axes, smallest_rotation

WU_HAUG = Beam.named("wu-haug")
#: a blade-like section of the Wu-Haug beam: flapwise 2.7x softer, its own torsion
BLADE = WU_HAUG.replace(I_flap=3e-9, J=1e-8, G=26e9, I_p=5e-9)


def _num(expr):
    return np.array(ca.evalf(ca.vertcat(*expr) if isinstance(expr, list) else expr)).ravel()


def test_the_frame_is_the_rotation_that_takes_the_axis_to_the_tangent_and_its_twist_integrates():
    """``R e2``, ``R e3`` with the tangent ``t`` are an orthonormal right-handed frame; turned by
    ``psi`` about ``t``; the reference twist of a great-circle turn is the integral of
    ``(R e2)' . (R e3)`` along it, computed by finite differences of the frame itself."""
    t = np.array([0.8, 0.36, -0.48])
    r2, r3 = (_num(v) for v in smallest_rotation(list(t)))
    frame = np.array([t, r2, r3])
    assert np.allclose(frame @ frame.T, np.eye(3), atol=1e-14) and np.isclose(np.linalg.det(frame), 1.0)
    d2, d3 = (_num(v) for v in section_axes(list(t), 0.3))
    assert np.allclose(d2, math.cos(0.3) * r2 + math.sin(0.3) * r3) and np.isclose(d3 @ np.cross(t, d2), 1.0)
    a, b = np.array([0.9, 0.3, 0.1]), np.array([0.7, -0.2, 0.6])
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    angle, n = math.acos(a @ b), np.cross(a, b) / np.linalg.norm(np.cross(a, b))
    s = np.linspace(0.0, 1.0, 4001)
    path = np.cos(np.outer(s, angle)) * a + np.sin(np.outer(s, angle)) * np.cross(n, a)
    frames = [[_num(v) for v in smallest_rotation(list(p))] for p in path]
    e2, e3 = np.array([f[0] for f in frames]), np.array([f[1] for f in frames])
    rate = np.einsum("ij,ij->i", np.gradient(e2, s, axis=0), e3)
    integral = np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(s))
    assert abs(float(reference_twist(list(a), list(b))) - integral) < 1e-6 * abs(integral), integral


@pytest.mark.parametrize("basis, size, coupling, tol", [("fem", 10, "exact", 2e-5), ("nspim", 21, "exact", 7e-3),
                                                        ("amm", 4, "exact", 1e-9), ("fem", 20, "first-order", 1.1e-2)])
def test_the_torsion_family_is_the_clamped_free_shafts(basis, size, coupling, tol):
    """``omega_k = (2k - 1) pi / (2L) sqrt(G J / (rho I_p))`` (the numbers of the beam, not its
    properties), the first three, at rest and spinning (no propeller moment: the section's rotary
    inertia about its principal axes is not in the model)."""
    beam = BLADE
    ref = (2 * np.arange(1, 4) - 1) * np.pi / (2 * beam.length) * math.sqrt(26e9 * 1e-8 / (2766.7 * 5e-9))
    model = HubBeamModel.build(basis, size, beam, coupling, dims=3)
    for Omega in (0.0, 3.0):
        m = modal_analysis(model, Omega)
        got = m.frequencies(3, "torsion", dimensionless=False)
        assert np.abs(got / ref - 1).max() < tol, (got / ref - 1)


def test_linear_twist_functions_converge_at_second_order():
    """FEM's linear twist functions (the first-order model's): the error of the third torsional
    frequency falls 4x when the mesh is halved."""
    ref = 5 * np.pi / (2 * BLADE.length) * math.sqrt(BLADE.GJ / BLADE.torsional_inertia)
    err = [modal_analysis(HubBeamModel.build("fem", n, BLADE, "first-order", dims=3), 0.0)
           .frequencies(3, "torsion", dimensionless=False)[2] / ref - 1 for n in (10, 20)]
    assert 3.8 < err[0] / err[1] < 4.2, err


def test_a_tip_disk_lowers_the_torsion_family_as_the_shafts_equation():
    """A disk of polar inertia ``J_t1`` at the free end: ``beta tan(beta) = rho I_p L / J_t1``,
    ``omega = beta / L sqrt(G J / (rho I_p))``; its mass and its inertia about the section's
    axes do not twist the beam."""
    J1 = 2 * BLADE.torsional_inertia * BLADE.length
    beam = BLADE.replace(tip_mass=0.3, tip_inertia=1e-3, tip_polar_inertia=J1)
    ratio = BLADE.torsional_inertia * BLADE.length / J1
    betas = [brentq(lambda b: b * math.tan(b) - ratio, k * math.pi + 1e-9, k * math.pi + math.pi / 2 - 1e-9)
             for k in range(3)]
    ref = np.array(betas) / BLADE.length * math.sqrt(BLADE.GJ / BLADE.torsional_inertia)
    got = modal_analysis(HubBeamModel.build("fem", 12, beam, dims=3), 0.0).frequencies(3, "torsion", dimensionless=False)
    assert np.abs(got / ref - 1).max() < 1e-4, got / ref - 1


@pytest.mark.parametrize("coupling", ["exact", "first-order"])
def test_pitch_turns_the_principal_axes_a_quarter_turn_swaps_flap_and_lag(coupling):
    """At rest the flapwise family has ``E I_flap``'s clamped-free frequencies and the lagwise ``E I``'s
    (``omega_bar = b_k^2 sqrt(I_flap / I)``); at pitch pi/2 the families swap, and a pitch between
    leaves the frequencies (the principal axes turned) unchanged."""
    c = cantilever_frequency_coefficients(3)
    soft = c * math.sqrt(BLADE.I_flap / BLADE.I)
    out = {}
    for pitch in (0.0, math.pi / 2, 0.7):
        m = modal_analysis(HubBeamModel.build("fem", 12, BLADE.replace(pitch=pitch), coupling, dims=3), 0.0)
        out[pitch] = m.families(3)
    assert np.allclose(out[0.0]["flap"], soft, rtol=2e-4) and np.allclose(out[0.0]["lag"], c, rtol=2e-4)
    assert np.allclose(out[math.pi / 2]["flap"], out[0.0]["lag"], rtol=1e-9)
    assert np.allclose(out[math.pi / 2]["lag"], out[0.0]["flap"], rtol=1e-9)
    both = np.sort(np.r_[out[0.7]["flap"], out[0.7]["lag"]])
    assert np.allclose(both, np.sort(np.r_[soft, c]), rtol=2e-4)


def test_spin_stiffens_the_pitched_blades_flap_and_lag_families_differently():
    """Spinning, pitch pi/2 is no longer a relabelling: the flapwise motion has the centrifugal
    stiffening only, the lagwise the spin softening too, so the lowest flap frequency with the
    stiff axis flapwise exceeds the soft one's by more than at rest."""
    f = {p: modal_analysis(HubBeamModel.build("fem", 10, BLADE.replace(pitch=p), dims=3), gamma=3.0).families(1)
         for p in (0.0, math.pi / 2)}
    assert f[math.pi / 2]["flap"][0] > f[0.0]["flap"][0] and f[math.pi / 2]["lag"][0] < f[0.0]["lag"][0]
    assert f[0.0]["flap"][0] > f[0.0]["lag"][0] * 0.5


@pytest.mark.parametrize("axis", ["flap", "lag"])
def test_a_tip_force_along_a_principal_axis_is_the_elastica_of_its_stiffness(axis):
    """``P L^2 / EI = 2`` along each principal axis (the other stiffness 3.5x): Euler's elastica
    with that axis's ``EI``, nothing across, no twist; at pitch pi/2 the other stiffness bends."""
    L, soft, stiff, P = 2.0, 3.0, 10.5, 2.0 * 3.0 / 4.0
    u_ref, v_ref = elastica(L, P, soft, L)
    EI, EI_flap = (stiff, soft) if axis == "flap" else (soft, stiff)
    force = (0.0, 0.0, P) if axis == "flap" else (0.0, P, 0.0)
    s = solve_static_3d(HermiteFEM(32, L), EI, force, "exact", EA=1e10, EI_flap=EI_flap, GJ=4.0)
    along, across = (s.w, s.v) if axis == "flap" else (s.v, s.w)
    assert math.hypot(s.u[-1] - u_ref, along[-1] - v_ref) < 2e-4 and np.abs(across).max() < 1e-7 * L
    assert np.abs(s.phi).max() < 1e-7                        # Newton's tolerance: nothing leaves the plane
    turned = solve_static_3d(HermiteFEM(32, L), EI, force, "exact", EA=1e10, EI_flap=EI_flap, GJ=4.0, pitch=math.pi / 2)
    u_other, v_other = elastica(L, P, stiff, L)
    along = turned.w if axis == "flap" else turned.v
    assert math.hypot(turned.u[-1] - u_other, along[-1] - v_other) < 2e-4


@pytest.mark.parametrize("basis", [HermiteFEM(10, 1.0), NSPIM(41, 1.0)], ids=["fem", "nspim"])
def test_a_thin_strip_buckles_sideways_and_twists_at_prandtls_load(basis):
    """A cantilever strip, ``EI_min = GJ = 1``, ``EI_max = 1000``, under a tip force at the centroid in
    its stiff plane: ``P_cr = 4.0126 sqrt(EI_min GJ) / L^2`` within 1 %, where the total potential's
    Hessian stops being positive (the straight path); with an imperfection (a lateral force of
    1e-3 of the load's order) the lateral deflection stays of the imperfection's order well below,
    grows as the load nears ``P_cr`` (its Southwell plot from 0.9..0.98 ``P_cr`` gives it within 1 %
    too) and past it is large, bent and twisted, and stable."""
    prandtl = 4.0126
    solve = lambda P, lateral=0.0, steps=4: solve_static_3d(basis, 1000.0, (0.0, P, lateral), "exact", steps=steps,
                                                            EI_flap=1.0, GJ=1.0)
    lo, hi = 3.6, 4.4
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stability(solve(mid)) > 0 else (lo, mid)
    assert abs(0.5 * (lo + hi) / prandtl - 1) < 0.01, 0.5 * (lo + hi)
    low = solve(0.3 * prandtl, 1e-3).w[-1]
    assert abs(low / (1e-3 / 3) - 1) < 0.2, low              # the lateral force alone: 1e-3 L^3 / (3 EI_min)
    loads = prandtl * np.array([0.9, 0.93, 0.96, 0.98])
    w = np.array([solve(P, 1e-3, steps=10).w[-1] for P in loads])
    slope = np.polyfit(w * loads, w, 1)[0]                  # Southwell, a constant lateral force: w = w P / P_cr + w_0
    assert abs(1 / slope / prandtl - 1) < 0.01, 1 / slope
    assert np.abs(w).max() < 0.01 and w[-1] > 10 * low
    if basis.name == "fem":                                  # NS-PIM's load steps do not follow the buckled branch
        past = solve(1.1 * prandtl, 1e-3, steps=40)
        assert abs(past.w[-1]) > 30 * np.abs(w).max() and abs(past.phi[-1]) > 0.1 and stability(past) > 0


def test_equal_stiffnesses_and_no_torque_give_the_isotropic_model():
    """The section's frame with ``I_flap = I``: an oblique tip force bends as the isotropic model (to
    round-off) with no twist strain; a spin-up in the plane leaves the twist at 0 exactly and every
    channel as the isotropic 3-D model's."""
    basis = HermiteFEM(8, 1.0)
    iso = solve_static_3d(basis, 2.0, (0.1, 1.0, 2.5), "exact", EA=1e5)
    sec = solve_static_3d(basis, 2.0, (0.1, 1.0, 2.5), "exact", EA=1e5, GJ=1.3)
    assert max(np.abs(a - b).max() for a, b in zip((iso.u, iso.v, iso.w), (sec.u, sec.v, sec.w))) < 1e-10
    A, B, C, Phi = (ca.DM(c) for c in sec.coordinates)
    kappa1 = np.array(ca.evalf(basis.for_coupling("exact").section_strains(A, B, C, Phi).twist)).ravel()
    assert np.abs(kappa1).max() < 1e-9
    drive = SpinUp(4.0, 15.0)
    runs = [simulate(HubBeamModel.build("nspim", 7, b, dims=3), drive, t_end=3.0, dt=0.1, rtol=1e-9, atol=1e-11,
                     progress=False) for b in (WU_HAUG, WU_HAUG.replace(J=1e-8, G=26e9))]
    assert np.all(runs[1]["tip_phi"] == 0) and np.all(runs[1]["tip_uz"] == 0)
    for name in ("tip_ux", "tip_uy", "theta", "kinetic", "strain"):
        assert np.abs(runs[0][name] - runs[1][name]).max() <= 1e-7 * max(np.abs(runs[0][name]).max(), 1e-3), name


@pytest.mark.parametrize("basis, size", [("nspim", 7), ("fem", 4)])
def test_a_pitched_blade_conserves_energy_and_angular_momentum_with_twist(basis, size):
    """A free hub under a sine torque, the pitched blade (unequal stiffnesses, precone, a tip body with
    its polar inertia) started twisting: the torque's work is the change of ``T + V`` and its
    impulse the change of the angular momentum; the twist, the flap and the lag all move."""
    beam = BLADE.replace(J=1e-10, pitch=0.4, precone=0.05, tip_mass=0.2, tip_inertia=0.01, tip_polar_inertia=2e-7)
    model = HubBeamModel.build(basis, size, beam, dims=3)
    q0, qd0 = modal_analysis(model, 0.0).initial_state(0, 0.05, "torsion")
    res = simulate(model, SineTorque(10.0, 2.0), t_end=1.0, dt=0.01, q0=q0, qd0=qd0, rtol=1e-9, atol=1e-11,
                   progress=False)
    energy = res["kinetic"] + res["strain"]
    assert np.abs(energy - energy[0] - res["work"]).max() < 1e-6 * np.abs(energy - energy[0]).max()
    impulse = np.r_[0.0, np.cumsum(0.5 * np.diff(res.t) * (res["torque"][1:] + res["torque"][:-1]))]
    H = res["angular_momentum"]
    assert np.abs(H - H[0] - impulse).max() < 1e-4 * np.abs(H).max()
    assert min(np.abs(res[c]).max() for c in ("tip_phi", "tip_uz", "tip_uy")) > 1e-4


def test_the_first_order_models_linearisation_is_the_exact_ones_at_rest():
    """At rest both models have the same quadratic energies: the frame's strains to second order
    against the pitch-turned stiffness written apart (a pitch between the axes, a damped twist)."""
    beam = BLADE.replace(pitch=0.6)
    fams = [modal_analysis(HubBeamModel.build("nspim", 11, beam, c, dims=3), 0.0).families(4)
            for c in ("exact", "first-order")]
    for k in ("flap", "lag", "torsion"):
        assert np.allclose(fams[0][k], fams[1][k], rtol=1e-8), k


def test_kelvin_voigt_damping_damps_the_twist_as_the_curvatures():
    """``d_K`` damps the twist rate: a torsion mode at rest gets ``zeta = d_K omega / (2 G J)``."""
    d_K = 0.05
    m = modal_analysis(HubBeamModel.build("fem", 8, BLADE.replace(bending_damping=d_K), dims=3), Omega=0.0)
    omega = np.hypot(m.omega, m.growth)[m.indices("torsion")[:3]]
    assert np.allclose(m.damping_ratios(3, "torsion"), d_K * omega / (2 * BLADE.GJ), rtol=1e-5)


def test_the_tip_twist_channel_is_the_twist_field_at_the_end():
    """``tip_phi`` of the outputs is the twist functions' value at ``x = L`` (read off the basis
    apart), its rate the functions' rate."""
    model = HubBeamModel.build("fem", 4, BLADE, dims=3)
    rng = np.random.default_rng(3)
    q, qd = 1e-3 * rng.standard_normal(model.n), rng.standard_normal(model.n)
    twist = 1 + model.twist_blocks[0]
    row = model.basis.twist_sparse(np.array([model.basis.length])).toarray()[0]
    out = model.outputs(q=q, qd=qd)
    assert np.isclose(float(out["tip_phi"]), row @ q[twist], rtol=1e-12)
    assert np.isclose(float(out["tip_phi_rate"]), row @ qd[twist], rtol=1e-12)


@pytest.mark.parametrize("change, dims, coupling, words", [
    (dict(J=1e-8, G=26e9), 2, "exact", "3-D model"),
    (dict(I_flap=3e-9), 3, "exact", "torsional stiffness"),
    (dict(J=1e-8, G=0.0), 3, "exact", "torsional stiffness"),
    (dict(J=1e-8, G=26e9), 3, "zero", "use 'exact'"),
    (dict(J=1e-8, G=26e9), 3, "full", "use 'exact'"),
    (dict(J=1e-8, G=26e9, pretwist=0.1), 3, "first-order", "pretwist needs 'exact'"),
    (dict(pitch=0.2), 3, "exact", "for the section's frame"),
])
def test_a_section_the_model_cannot_carry_is_refused_naming_what_it_needs(change, dims, coupling, words):
    with pytest.raises(ValueError, match=words):
        HubBeamModel.build("nspim", 5, WU_HAUG.replace(**change), coupling, dims=dims)


def test_bad_section_values_are_refused_naming_the_field():
    for field, value in (("J", -1.0), ("G", float("nan")), ("I_flap", 0.0), ("I_p", -2.0), ("pitch", float("inf"))):
        with pytest.raises(ValueError, match=field):
            WU_HAUG.replace(**{field: value})


def test_a_preconed_sections_spin_about_its_axis_is_in_the_hubs_inertia():
    """At the undeformed state the kinetic energy is ``1/2 I Omega^2`` with
    ``I = J_h + rho S int (a + x cos b)^2 dx + rho I_p L sin^2 b + J_t1 sin^2 b`` (each section turns
    about its axis at ``Omega sin b``) plus the tip body's ``m_t (a + L cos b)^2 + J_t cos^2 b``."""
    b, a, W = 0.3, 0.4, 2.0
    beam = BLADE.replace(precone=b, hub_radius=a, tip_mass=0.2, tip_inertia=0.01, tip_polar_inertia=0.003)
    model = HubBeamModel.build("fem", 4, beam, dims=3)
    q, qd = np.zeros(model.n), np.zeros(model.n)
    qd[0] = W
    L, rhoS = beam.length, 2766.7 * 7.2968e-5
    arm = lambda x: a + x * math.cos(b)
    inertia = (1.0 + rhoS * ((arm(L) ** 3 - a**3) / (3 * math.cos(b))) + 2766.7 * 5e-9 * L * math.sin(b) ** 2
               + 0.003 * math.sin(b) ** 2 + 0.2 * arm(L) ** 2 + 0.01 * math.cos(b) ** 2)
    assert np.isclose(float(model.outputs(q=q, qd=qd)["kinetic"]), 0.5 * inertia * W**2, rtol=1e-12)


def test_the_generated_tip_function_carries_the_twist_of_the_models_outputs():
    """The explicit form's plain-C helper ``tip(t, x, p)`` (what the generated C and the FMU read)
    ends with ``tip_phi`` and ``tip_phi_rate``, equal to the model's outputs at the same state."""
    from symbeam import AppliedTorque
    from symbeam.assembly.dae import system
    from symbeam.codegen.generate import functions
    model = HubBeamModel.build("fem", 3, BLADE.replace(pitch=0.2), dims=3)
    drive = AppliedTorque(lambda t: 0.0 * t)
    sys_dae = system(model, drive, "explicit")
    tip = functions(sys_dae).helpers[2]
    assert tip.name_out()[-2:] == ["tip_phi", "tip_phi_rate"]
    rng = np.random.default_rng(5)
    q, qd = 1e-2 * rng.standard_normal(model.n), rng.standard_normal(model.n)
    out = tip(t=0.0, x=np.r_[q, qd, 0.0][:sys_dae.n_x], p=sys_dae.parameters(model, drive))
    ref = model.outputs(q=q, qd=qd)
    for name in ("tip_phi", "tip_phi_rate", "tip_uz"):
        assert np.isclose(float(out[name]), float(ref[name]), rtol=1e-12, atol=1e-15), name


def test_the_linearisation_outputs_the_tip_twist_as_the_twist_functions_give_it():
    """``linearize``'s last output row is ``tip_phi``: the twist functions' value at ``x = L`` on the
    twist coordinates (read off the basis apart), nothing on the others."""
    from symbeam.analysis.linear import linearize
    model = HubBeamModel.build("nspim", 5, BLADE, dims=3)
    lin = linearize(model, "rest")
    assert lin.outputs[-2:] == ("tip_uz", "tip_phi")
    row = lin.C[-1, :model.n]
    twist = 1 + model.twist_blocks[0]
    expected = np.zeros(model.n)
    expected[twist] = model.basis.twist_sparse(np.array([model.basis.length])).toarray()[0]
    assert np.allclose(row, expected, atol=1e-14) and np.all(lin.C[-1, model.n:] == 0)


def test_a_tip_bodys_inertia_tensor_acts_in_the_end_sections_axes():
    """Spinning undeformed, the tip body turns at ``Omega Z``, whose components on the end section's
    axes ``(e1, g2, g3)`` turned by the pitch and the pretwist are
    ``Omega (sin b, cos b sin psi_L, cos b cos psi_L)``: its kinetic energy is ``1/2 w.J w`` with the
    full tensor (products of inertia too) beside ``1/2 m_t (a + L cos b)^2 Omega^2``."""
    b, a, W, pitch, k_p = 0.3, 0.4, 2.0, 0.5, 0.02
    J = {"tip_polar_inertia": 0.003, "tip_inertia": 0.02, "tip_inertia_33": 0.05, "tip_inertia_12": 0.001,
         "tip_inertia_13": -0.002, "tip_inertia_23": 0.004}
    beam = BLADE.replace(precone=b, hub_radius=a, tip_mass=0.2, pitch=pitch, pretwist=k_p, **J)
    model = HubBeamModel.build("fem", 4, beam, dims=3)
    q, qd = np.zeros(model.n), np.zeros(model.n)
    qd[0] = W
    L, rhoS = beam.length, 2766.7 * 7.2968e-5
    psi = pitch + k_p * L
    w = W * np.array([math.sin(b), math.cos(b) * math.sin(psi), math.cos(b) * math.cos(psi)])
    tensor = np.array([[0.003, 0.001, -0.002], [0.001, 0.02, 0.004], [-0.002, 0.004, 0.05]])
    arm = lambda x: a + x * math.cos(b)
    beam_part = 0.5 * W**2 * (1.0 + rhoS * (arm(L) ** 3 - a**3) / (3 * math.cos(b))
                              + 2766.7 * 5e-9 * L * math.sin(b) ** 2 + 0.2 * arm(L) ** 2)
    assert np.isclose(float(model.outputs(q=q, qd=qd)["kinetic"]), beam_part + 0.5 * w @ tensor @ w, rtol=1e-12)
    with pytest.raises(ValueError, match="positive semi-definite"):
        beam.replace(tip_inertia_12=1.0)
    with pytest.raises(ValueError, match="tip_inertia_13"):
        HubBeamModel.build("fem", 4, WU_HAUG.replace(tip_mass=1.0, tip_inertia_13=1e-4), dims=3)


def test_nspims_discrete_frame_converges_to_the_continuous_one_on_a_bent_and_twisted_strip():
    """A pitched strip of unequal stiffnesses under an oblique tip force bends out of the force's
    plane and twists (0.12 rad): NS-PIM's node frames and cell twists (a discrete formulation of their
    own) converge at second order to the tip that FEM's Hermite functions give with the
    continuous frame."""
    kw = dict(EI=3.0, force=(0.0, 1.5, 2.0), model="exact", EA=1e6, EI_flap=1.0, GJ=0.8, pitch=0.6, steps=10)
    ref = solve_static_3d(HermiteFEM(32, 1.0), **kw)
    tip = lambda s: np.array([s.u[-1], s.v[-1], s.w[-1], s.phi[-1]])
    assert abs(tip(ref)[3]) > 0.1 and abs(tip(ref)[1]) > 0.05
    err = [np.abs(tip(solve_static_3d(NSPIM(n, 1.0), **kw)) - tip(ref)).max() for n in (41, 81)]
    assert err[1] < 1e-4 and 3.5 < err[0] / err[1] < 4.5, err


@pytest.mark.parametrize("coupling", ["exact", "first-order"])
def test_a_pitched_section_sags_along_its_principal_axis_with_that_axiss_stiffness(coupling):
    """Gravity along the pitched section's soft principal axis ``g3 = (0, -sin p, cos p)`` (a stiff
    beam, small sag): the tip moves along ``-g3`` only, by ``rho S g L^4 / (8 E I_flap)``; along ``g2``
    by ``E I``'s sag."""
    from symbeam.analysis.equilibrium import static_equilibrium
    from symbeam.beam import gravity_fields
    p, g = 0.6, 9.81
    for axis, EI in (("g3", BLADE.EI_flap * 100), ("g2", BLADE.EI * 100)):
        d = np.array([0.0, -math.sin(p), math.cos(p)]) if axis == "g3" else np.array([0.0, math.cos(p), math.sin(p)])
        beam = BLADE.replace(E=BLADE.E * 100, pitch=p, **gravity_fields(*(-g * d)))
        model = HubBeamModel.build("fem", 6, beam, coupling, dims=3)
        q0, _ = static_equilibrium(model)
        out = model.outputs(q=q0, qd=0 * q0)
        tip = np.array([0.0, float(out["tip_uy"]), float(out["tip_uz"])])
        ref = -beam.mass_per_length * g * beam.length**4 / (8 * EI)
        assert abs(tip @ d / ref - 1) < 1e-4 and abs(np.cross(tip, d)[0]) < 1e-6 * abs(ref), (axis, tip)


def test_a_free_torsional_vibration_of_a_blade_with_a_tip_disk_has_the_shafts_frequency():
    """Simulated (the parametric equations the runs integrate): started in its first torsion mode, a
    shaft with a tip disk ``J_t1 = 2 rho I_p L`` oscillates at ``beta / L sqrt(G J / (rho I_p))``,
    ``beta tan(beta) = rho I_p L / J_t1``: the period from the twist's zero crossings within 1e-3."""
    J1 = 2 * BLADE.torsional_inertia * BLADE.length
    beam = BLADE.replace(tip_mass=0.3, tip_polar_inertia=J1)
    model = HubBeamModel.build("fem", 8, beam, dims=3)
    beta = brentq(lambda b: b * math.tan(b) - 0.5, 1e-9, math.pi / 2 - 1e-9)
    omega = beta / BLADE.length * math.sqrt(BLADE.GJ / BLADE.torsional_inertia)
    q0, qd0 = modal_analysis(model, 0.0).initial_state(0, 0.01, "torsion")
    period = 2 * math.pi / omega
    res = simulate(model, SineTorque(0.0, 1.0), t_end=6 * period, dt=period / 100, q0=q0, qd0=qd0, rtol=1e-8,
                   atol=1e-10, progress=False)
    phi = res["tip_phi"]
    up = np.nonzero((phi[:-1] < 0) & (phi[1:] >= 0))[0]
    t_up = res.t[up] - phi[up] * (res.t[up + 1] - res.t[up]) / (phi[up + 1] - phi[up])
    measured = np.diff(t_up).mean()
    assert len(t_up) >= 5 and abs(measured / period - 1) < 1e-3, measured / period
