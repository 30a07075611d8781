"""The 3-D hub-beam (flapwise bending, precone, gravity in space) against independent references:
published frequency tables, closed-form sags and arcs, the chain of rigid links, conservation
laws, and the planar model where nothing leaves the plane."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import scipy.linalg
import pytest

from chain_reference import chain_sag
from symbeam import End
from symbeam.bases import base as base_module
from symbeam import Beam, HermiteFEM, HubBeamModel, NSPIM, SineTorque, SpinUp, simulate
from symbeam.analysis.equilibrium import static_equilibrium
from symbeam.analysis.modal import modal_analysis, steady_state
from symbeam.model.structure import Mount, Structure

WU_HAUG = Beam.named("wu-haug")

#: Wright et al. (1982), flapwise omega_bar of the rotating cantilever (a = 0), gamma 0..12
WRIGHT = np.array([
    [3.516, 3.682, 4.137, 4.797, 5.585, 6.450, 7.360, 8.300, 9.257, 10.226, 11.202, 12.184, 13.170],
    [22.035, 22.181, 22.615, 23.320, 24.273, 25.446, 26.809, 28.334, 29.995, 31.771, 33.640, 35.589, 37.603],
    [61.697, 61.842, 62.273, 62.985, 63.967, 65.205, 66.684, 68.386, 70.293, 72.387, 74.649, 77.064, 79.615]])
#: Bir (2010): a tip mass equal to the beam's, flap modes 1 and 2 at gamma 0, 4, 8, 12
BIR_TIP = {0: (1.557, 16.25), 4: (4.543, 23.03), 8: (8.495, 36.21), 12: (12.48, 50.86)}


@pytest.mark.parametrize("basis,size,coupling,tol", [("fem", 20, "exact", 2e-3), ("nspim", 41, "exact", 5e-3),
                                                   ("fem", 20, "first-order", 2e-3)])
def test_the_flapwise_family_follows_wrights_table(basis, size, coupling, tol):
    """Flap modes 1-3 for gamma 0..12 (FEM 20 within 0.2 %, NS-PIM 41 within 0.5 %; the exact
    model and the paper's first-order one); the flap family is stiffened by the spin more than
    the lag family (no spin softening out of the plane)."""
    model = HubBeamModel.build(basis, size, WU_HAUG, coupling, dims=3)
    worst = 0.0
    for g in range(13):
        fam = modal_analysis(model, gamma=float(g)).families(3)
        worst = max(worst, np.abs(fam["flap"] / WRIGHT[:, g] - 1).max())
        if g > 0:
            assert np.all(fam["flap"] > fam["lag"])
    assert worst < tol, worst


def test_a_tip_mass_lowers_the_flap_family_as_birs_table():
    beam = WU_HAUG.replace(tip_mass=WU_HAUG.mass_per_length * WU_HAUG.length)
    model = HubBeamModel.build("fem", 20, beam, dims=3)
    for g, ref in BIR_TIP.items():
        flap = modal_analysis(model, gamma=float(g)).families(2)["flap"]
        assert np.abs(flap / np.array(ref) - 1).max() < 5e-3, (g, flap)


def test_the_lag_family_of_the_3d_model_is_the_planar_models():
    """... and at rest, where a lag and a flap mode share each frequency, every flap mode moves
    out of the plane only and every lag mode in it only."""
    planar, spatial = (HubBeamModel.build("nspim", 11, WU_HAUG, dims=d) for d in (2, 3))
    for g in (0.0, 5.0, 10.0):
        m = modal_analysis(spatial, gamma=g)
        assert np.allclose(m.families(4)["lag"], modal_analysis(planar, gamma=g).frequencies(4), rtol=1e-10)
    flap = spatial.flap_coordinates - 1
    rest = np.setdiff1d(np.arange(spatial.dofs), flap)
    at_rest = modal_analysis(spatial, gamma=0.0)
    for kind, off in (("flap", rest), ("lag", flap)):
        v = at_rest.vectors[:, at_rest.indices(kind)[:4]]
        assert np.abs(v[off]).max() < 1e-12 * np.abs(v).max(), kind


PAYLOAD = WU_HAUG.replace(tip_mass=0.4, tip_inertia=0.05, tip_offset=0.3, bending_damping=5.0, axial_damping=2e3,
                          gravity=9.81, gravity_angle=0.4, hub_inertia=2.0)


@pytest.mark.filterwarnings("ignore:.*small-slope kinematics")
@pytest.mark.parametrize("basis,size,coupling,drive", [
    ("nspim", 9, "exact", SpinUp(4.0, 6.0)),
    ("fem", 4, "exact", SineTorque(20.0, 3.0)),
    ("fem", 4, "first-order", SpinUp(4.0, 6.0)),
    ("nspim", 9, "full", SineTorque(20.0, 3.0)),
    ("amm", 3, "zero", SpinUp(2.0, 6.0))])
def test_nothing_out_of_the_plane_gives_the_planar_run(basis, size, coupling, drive):
    """A tip body with inertia and offset, damping and in-plane gravity under a spin-up or a
    torque: every planar channel of the 3-D run equals the planar run's (1e-7 m; tight tolerances),
    the flapwise ones are exactly 0."""
    runs = [simulate(HubBeamModel.build(basis, size, PAYLOAD, coupling, dims=d), drive, t_end=2.0, dt=0.1,
                     rtol=1e-10, atol=1e-12, progress=False) for d in (2, 3)]
    for name in ("tip_ux", "tip_uy", "theta", "tip_vy", "omega", "kinetic", "strain", "potential", "dissipated"):
        # displacements to 1e-7 m; the rest (rates, energies) to 1e-6 of their scale, the
        # integrators' error at these tolerances (the equations agree to round-off: below)
        scale = 1.0 if name in ("tip_ux", "tip_uy", "theta") else 10 * max(np.abs(runs[0][name]).max(), 1.0)
        assert np.abs(runs[1][name] - runs[0][name]).max() < 1e-7 * scale, name
    assert np.abs(runs[0]["tip_uy"]).max() > 1e-2             # the planar run does move
    assert not np.any(runs[1]["tip_uz"]) and not np.any(runs[1]["tip_vz"])


@pytest.mark.parametrize("coupling", ["exact", "full", "first-order", "zero"])
@pytest.mark.parametrize("basis,size", [("nspim", 7), ("fem", 3), ("amm", 3)])
def test_the_3d_equations_without_flap_are_the_planar_ones(basis, size, coupling):
    """At random states of large deformation in the plane (slopes up to about 0.5, any rates and
    accelerations): the 3-D model's residual is the planar one's in the planar rows (to
    round-off) and 0 in the flapwise rows, with every term of the payload beam."""
    planar, spatial = (HubBeamModel.build(basis, size, PAYLOAD, coupling, dims=d) for d in (2, 3))
    n, nf = planar.n, len(spatial.flap_coordinates)
    rng = np.random.default_rng(3)
    scales = planar.coordinate_scales()
    for _ in range(3):
        q, qd, qdd = (rng.normal(size=n) * 0.3 / scales for _ in range(3))
        u = rng.normal()
        r2 = np.array(planar.eom.residual(q, qd, qdd, u)).ravel()
        r3 = np.array(spatial.eom.residual(*(np.r_[v, np.zeros(nf)] for v in (q, qd, qdd)), u)).ravel()
        assert np.abs(r3[:n] - r2).max() < 1e-11 * np.abs(r2).max() and not np.any(r3[n:])


def test_the_first_order_model_in_space_is_linear_in_the_deformation():
    """The paper's model keeps the kinetic energy to second order in the deformation: under a
    given hub motion its equations are linear in the deformation coordinates, rates and
    accelerations, flapwise ones included (and the ``full`` model's are not)."""
    for coupling, linear in (("first-order", True), ("full", False)):
        model = HubBeamModel.build("fem", 3, WU_HAUG.replace(precone=0.1), coupling, dims=3)
        rng = np.random.default_rng(5)
        y, yd, ydd = (rng.normal(size=model.n) * 0.2 for _ in range(3))
        hub = lambda v: np.r_[0.7, v[1:]]
        r = lambda s: np.array(model.eom.residual(*(np.r_[h[0], s * h[1:]] for h in (hub(y), hub(yd), hub(ydd))),
                                                  0.0)).ravel()[1:]
        defect = np.abs(r(2.0) - 2 * r(1.0) + r(0.0)).max() / np.abs(r(1.0) - r(0.0)).max()
        assert (defect < 1e-12) == linear, (coupling, defect)


def test_the_tip_channels_are_the_end_point_in_the_mounts_frame():
    """``tip_ux``, ``tip_uy``, ``tip_uz`` of a preconed beam against the end point formed here from
    the basis's functions (``p(L) - p_0(L)`` turned by the precone), and the rates ``tip_vy``,
    ``tip_vz`` against a finite difference along ``qd``; the small-slope models' ``u_x`` holds ``wc(L)``."""
    beta = 0.3
    for coupling in ("exact", "first-order"):
        model = HubBeamModel.build("fem", 3, WU_HAUG.replace(precone=beta), coupling, dims=3)
        b, rng = model.basis, np.random.default_rng(8)
        q, qd = rng.normal(size=model.n) * 0.3, rng.normal(size=model.n)
        nA, nB = b.n_axial, b.n_transverse
        A, B, C = q[1:1 + nA], q[1 + nA:1 + nA + nB], q[1 + nA + nB:]
        end = np.array([b.length])
        u1, u2, u3 = b.axial(end)[0] @ A, b.transverse(end)[0] @ B, b.transverse(end)[0] @ C
        if coupling == "first-order":
            xs, ws = np.polynomial.legendre.leggauss(6)          # Gauss on each element: exact here
            e = b.breakpoints
            x = np.concatenate([0.5 * (e[i + 1] - e[i]) * (xs + 1) + e[i] for i in range(len(e) - 1)])
            w = np.concatenate([0.5 * (e[i + 1] - e[i]) * ws for i in range(len(e) - 1)])
            u1 = u1 - 0.5 * w @ ((b.transverse(x, 1) @ B) ** 2 + (b.transverse(x, 1) @ C) ** 2)
        ref = (math.cos(beta) * u1 - math.sin(beta) * u3, u2, math.sin(beta) * u1 + math.cos(beta) * u3)
        out = {k: float(v) for k, v in model.outputs(q=q, qd=qd).items() if v.numel() == 1}
        assert np.allclose([out["tip_ux"], out["tip_uy"], out["tip_uz"]], ref, rtol=1e-12, atol=1e-14), coupling
        h = 1e-6
        shifted = {k: float(v) for k, v in model.outputs(q=q + h * qd, qd=qd).items() if v.numel() == 1}
        for u, v in (("tip_uy", "tip_vy"), ("tip_uz", "tip_vz")):
            assert abs((shifted[u] - out[u]) / h - out[v]) < 1e-5 * max(abs(out[v]), 1.0), (coupling, v)


@pytest.mark.parametrize("coupling", ["exact", "first-order", "zero"])
def test_a_preconed_beam_with_a_tip_body_turns_with_the_rotary_inertia_of_its_cone(coupling):
    """The undeformed structure turning at ``Omega``: its angular momentum about ``Z`` is
    ``(J_h + rho S int (a + x cos b)^2 dx + m_t (a + (L + d_t) cos b)^2 + J_t cos^2 b) Omega`` (the
    body turns about ``Z``, its spin about the tilted tangent not modelled: ``|w_perp|^2 = Omega^2
    cos^2 b``), and the kinetic energy half of it times ``Omega``."""
    b, Omega = 0.4, 1.7
    beam = WU_HAUG.replace(hub_radius=0.6, hub_inertia=2.5, tip_mass=1.3, tip_inertia=0.7, tip_offset=0.4, precone=b)
    model = HubBeamModel.build("fem", 3, beam, coupling, dims=3)
    q, qd = np.zeros(model.n), np.zeros(model.n)
    qd[0] = Omega
    out = model.outputs(q=q, qd=qd)
    a, L = beam.hub_radius, beam.length
    beam_part = beam.mass_per_length * ((a + L * math.cos(b)) ** 3 - a**3) / (3 * math.cos(b))
    inertia = beam.hub_inertia + beam_part + beam.tip_mass * (a + (L + beam.tip_offset) * math.cos(b)) ** 2 \
        + beam.tip_inertia * math.cos(b) ** 2
    assert abs(float(out["angular_momentum"]) / (inertia * Omega) - 1) < 1e-12
    assert abs(float(out["kinetic"]) / (0.5 * inertia * Omega**2) - 1) < 1e-12


def test_the_first_order_model_loses_its_hub_inertia_under_a_large_flap():
    """What the paper's model cannot carry (why the exact model is the one to trust): its kinetic
    energy keeps the foreshortening's loss of rotary inertia, ``2 x wc`` in ``(x + wc)^2``, but not
    the loss it brings to the in-plane coupling, ``(x + wc) Phi2``. Under the flap
    ``w3 = u (x / L)^2`` the free hub's effective inertia (the mass matrix's Schur complement on
    ``theta``) falls by ``-2 rho S int x wc dx = 4 rho S u^2 L / 15`` and, for this light hub, turns
    negative past ``u = 0.19 L`` (the runs then fail); the exact model's does not move."""
    L, rhoS = WU_HAUG.length, WU_HAUG.mass_per_length
    tips = (0.0, 0.6, 1.2, 1.8)
    out = {}
    for coupling in ("first-order", "exact"):
        model = HubBeamModel.build("fem", 4, WU_HAUG, coupling, dims=3)
        C, x = model.flap_coordinates, model.basis.breakpoints[1:]        # FEM's nodal values and slopes
        out[coupling] = []
        for u in tips:
            q = np.zeros(model.n)
            q[C[0::2]], q[C[1::2]] = u * (x / L) ** 2, 2 * u * x / L**2
            M = np.array(model.eom.mass_matrix(q, 0 * q))
            rest = np.arange(1, model.n)
            out[coupling].append(M[0, 0] - M[0, rest] @ np.linalg.solve(M[np.ix_(rest, rest)], M[rest, 0]))
    first, exact = np.array(out["first-order"]), np.array(out["exact"])
    assert np.abs(exact / exact[0] - 1).max() < 1e-9 and abs(first[0] / exact[0] - 1) < 1e-9
    drop = 4 * rhoS * np.array(tips) ** 2 * L / 15
    assert np.allclose(first[0] - first[1:3], drop[1:3], rtol=1e-2) and first[3] < 0, (first, drop)


def _at_rest(model, q) -> dict:
    """The model's named outputs at ``q``, at rest."""
    out = model.outputs(q=q, qd=0 * q)
    return {k: np.array(v).ravel() for k, v in out.items()} | {k: float(v) for k, v in out.items() if v.numel() == 1}


def _fit(basis, field):
    """The coordinates of the displacement ``field(x) -> (u1, u2, u3)``: NS-PIM's nodal values, a
    least-squares fit on 60 points otherwise (exact for a field the basis holds)."""
    x = basis.nodes if isinstance(basis, NSPIM) else np.linspace(0.0, basis.length, 60)
    u1, u2, u3 = field(x)
    solve = lambda F, u: np.linalg.lstsq(F, u, rcond=None)[0]
    return solve(basis.axial(x), u1), solve(basis.transverse(x), u2), solve(basis.transverse(x), u3)


def _strain_energy(model, A, B, C):
    q = np.r_[0.0, A, B, C]
    return _at_rest(model, q)["strain"]


def _exact_energy(basis, EA, EI):
    A, B, C = (ca.SX.sym(n, k) for n, k in (("A", basis.n_axial), ("B", basis.n_transverse), ("C", basis.n_transverse)))
    return ca.Function("V", [A, B, C], [basis.centreline_strains(A, B, C).energy(EA, EI)])


@pytest.mark.parametrize("name", ["nspim", "fem"])
def test_a_rigid_rotation_about_any_axis_has_no_strain_energy(name, monkeypatch):
    """Frame indifference in space: the beam (pinned at the root, free at the tip: a clamp forbids
    the rotation) turned rigidly about Y, Z and an oblique axis by 1.2 rad has no strain energy
    (to round-off of the axial energy the same motion has in the linear strains)."""
    monkeypatch.setattr(base_module, "parse_bc", lambda bc: (End.SIMPLY, End.FREE))
    L, EA, EI = 2.0, 1e7, 5e2
    basis = (NSPIM(9, L) if name == "nspim" else HermiteFEM(4, L)).for_coupling("exact")
    V = _exact_energy(basis, EA, EI)
    for axis in ((0, 1, 0), (0, 0, 1), (0.3, -0.5, 0.8)):
        k = np.array(axis) / np.linalg.norm(axis)
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        R = np.eye(3) + math.sin(1.2) * K + (1 - math.cos(1.2)) * K @ K
        A, B, C = _fit(basis, lambda x: (x * (R[0, 0] - 1), x * R[1, 0], x * R[2, 0]))
        linear = 0.5 * A @ basis.axial_stiffness(EA) @ A
        assert linear > 1e5 and abs(float(V(A, B, C))) < 1e-13 * linear, axis


@pytest.mark.parametrize("basis,tol", [(NSPIM(41, 2.0), 0.03), (HermiteFEM(16, 2.0), 2e-3)], ids=["nspim", "fem"])
def test_an_arc_in_an_oblique_plane_has_the_bending_energy_of_its_curvature(basis, tol):
    """Bent into a circular arc of radius ``R`` in a plane through its axis turned 0.7 rad from the
    plane of rotation: the strain energy ``E I L / (2 R^2)`` of its curvature, as in the plane (the
    bases approximate the arc: Hermite cubics closely, NS-PIM's straight pieces to its end's half
    cell), and the same energy whatever the turn of the plane."""
    L, EI = 2.0, 3.0
    model = HubBeamModel(Beam(length=L, E=EI, S=1.0, I=1.0, rho=1.0), basis, "exact", dims=3)
    radius = 1.5
    energies = []
    for tilt in (0.0, 0.7, -2.0):
        arc = lambda x: (radius * np.sin(x / radius) - x, np.cos(tilt) * radius * (1 - np.cos(x / radius)),
                         np.sin(tilt) * radius * (1 - np.cos(x / radius)))
        energies.append(_strain_energy(model, *_fit(model.basis, arc)))
    ref = EI * L / (2 * radius**2)
    assert abs(energies[1] / ref - 1) < tol and np.ptp(energies) < 1e-9 * ref, (energies, ref)


def test_gravity_along_minus_z_sags_a_beam_that_does_not_spin():
    """Stiff: the linear sag ``rho S g L^4 / (8 EI)``, downwards (``tip_uz < 0``), nothing in the
    plane of rotation."""
    beam = WU_HAUG.replace(E=WU_HAUG.E * 100, gravity_z=-9.81)
    model = HubBeamModel.build("fem", 6, beam, dims=3)
    q0, _ = static_equilibrium(model)
    out = _at_rest(model, q0)
    ux, uy, uz = out["tip_ux"], out["tip_uy"], out["tip_uz"]
    ref = -beam.mass_per_length * 9.81 * beam.length**4 / (8 * beam.EI)
    assert uz < 0 and abs(uz / ref - 1) < 1e-4 and uy == 0.0 and ux < 0


@pytest.mark.parametrize("direction", [-math.pi / 2, -2.3], ids=["down", "oblique"])
def test_a_large_sag_lies_in_the_plane_of_gravity_as_the_chain_of_links(direction):
    """A soft cantilever (``rho S g L^3 / EI = 4``) under gravity in the ``Y``-``Z`` plane (along
    ``-Z``, and oblique): its tip against the chain of 800 rigid links in the plane of gravity, and
    no deflection across it."""
    g = 4.0
    gy, gz = g * math.cos(direction), g * math.sin(direction)
    beam = Beam(length=1.0, E=1e6, S=1.0, I=1e-6, rho=1.0, gravity=abs(gy), gravity_angle=0.0 if gy < 0 else math.pi,
                gravity_z=gz)
    model = HubBeamModel.build("fem", 16, beam, dims=3)
    q0, _ = static_equilibrium(model)
    out = _at_rest(model, q0)
    ux, uy, uz = out["tip_ux"], out["tip_uy"], out["tip_uz"]
    ref_x, ref_along = chain_sag(1.0, 1.0, 1.0, g, 800)
    unit = np.array([gy, gz]) / g
    along, across = -(uy * unit[0] + uz * unit[1]), uy * unit[1] - uz * unit[0]
    assert abs(ux - ref_x) < 2e-4 and abs(along - ref_along) < 2e-4 and abs(across) < 1e-9, (ux, along, across)


def test_spin_pulls_a_preconed_beam_back_towards_the_plane():
    """Precone 0.1 rad, spinning: the tip moves down (``tip_uz < 0``) and outwards, and more with a
    faster spin; without spin it stays where it is."""
    beam = WU_HAUG.replace(precone=0.1)
    model = HubBeamModel.build("nspim", 11, beam, dims=3)
    uz = []
    for g in (0.0, 2.0, 4.0):
        s = steady_state(model, gamma=g)
        uz.append(_at_rest(model, s.q)["tip_uz"])
    assert uz[0] == 0.0 and 0 > uz[1] > uz[2], uz


def test_a_torque_driven_hub_with_flapping_beams_conserves_energy_and_angular_momentum():
    """A free hub driven by a sine torque, the beam started flapping (tip body with inertia,
    precone, gravity along the hub axis): the work of the torque is the change of ``T + V`` and its
    impulse the change of the angular momentum about ``Z``."""
    beam = WU_HAUG.replace(tip_mass=0.5, tip_inertia=0.05, tip_offset=0.2, precone=0.05, gravity_z=-9.81)
    model = HubBeamModel.build("nspim", 5, beam, dims=3)
    q0, qd0 = np.zeros(model.n), np.zeros(model.n)
    qd0[model.flap_coordinates[-1]] = 0.5                  # the tip's flapwise rate (m/s) at rest
    drive = SineTorque(15.0, 2.0)
    # (the beam falls 5 m under its weight: stiff axial waves; a short span keeps the test quick)
    res = simulate(model, drive, t_end=1.5, dt=0.01, q0=q0, qd0=qd0, rtol=1e-8, atol=1e-10, progress=False)
    energy = res["kinetic"] + res["strain"] + res["potential"]
    assert np.abs(energy - energy[0] - res["work"]).max() < 1e-6 * np.abs(energy - energy[0]).max()
    t = res.t
    impulse = np.r_[0.0, np.cumsum(0.5 * np.diff(t) * (res["torque"][1:] + res["torque"][:-1]))]
    H = res["angular_momentum"]
    assert np.abs(H - H[0] - impulse).max() < 1e-3 * np.abs(H).max()
    assert np.abs(res["tip_uz"]).max() > 1e-2 and np.abs(res["tip_uy"]).max() > 1e-2


def test_an_oblique_tip_force_bends_the_cantilever_in_its_plane_as_the_elastica():
    """A dead tip force 0.6 rad out of the plane of rotation, ``P L^2 / EI = 2``: the tip along the
    force and along the axis as Euler's elastica (elliptic integrals), FEM converging to it at
    second order (16, 32 elements), and nothing across the plane of the force."""
    from symbeam.analysis.closed_form import elastica
    from symbeam.analysis.spatial_static import solve_static_3d
    L, EI, phi = 2.0, 3.0, 0.6
    P = 2.0 * EI / L**2
    u_ref, v_ref = elastica(L, P, EI, L)
    errors = []
    for n in (16, 32):
        s = solve_static_3d(HermiteFEM(n, L), EI, (0.0, P * math.cos(phi), P * math.sin(phi)), "exact", EA=1e9)
        along = s.v[-1] * math.cos(phi) + s.w[-1] * math.sin(phi)
        across = -s.v[-1] * math.sin(phi) + s.w[-1] * math.cos(phi)
        errors.append(math.hypot(s.u[-1] - u_ref, along - v_ref))
        assert abs(across) < 1e-8 * L
    assert errors[1] < 2e-4 and errors[0] > 3.5 * errors[1], errors
    lin = solve_static_3d(HermiteFEM(4, L), EI, (0.0, -1.0, 2.0))      # the linear model: F L^3 / (3 EI)
    assert np.allclose([lin.v[-1], lin.w[-1]], np.array([-1.0, 2.0]) * L**3 / (3 * EI), rtol=1e-12)


def test_bad_3d_inputs_are_refused_naming_what_is_allowed(tmp_path):
    from symbeam.model.structure_file import read_structure
    basis = NSPIM(5, WU_HAUG.length)
    with pytest.raises(ValueError, match=r"precone=0.1 is not allowed: 0 in a planar model.*dims=3"):
        Structure.single(WU_HAUG.replace(precone=0.1), basis)
    with pytest.raises(ValueError, match=r"gravity_z=-9.81 is not allowed: 0 in a planar model"):
        HubBeamModel(WU_HAUG.replace(gravity_z=-9.81), basis)
    with pytest.raises(ValueError, match=r"dims=4 is not allowed: 2 .* or 3"):
        Structure.single(WU_HAUG, basis, dims=4)
    with pytest.raises(ValueError, match=r"precone=2.0 is not allowed: an angle in rad with \|precone\| < pi/2"):
        WU_HAUG.replace(precone=2.0)
    with pytest.raises(ValueError, match=r"structure"):                # a planar model's values, a 3-D structure
        HubBeamModel(WU_HAUG, basis).with_structure(Structure.single(WU_HAUG, basis, dims=3))
    path = tmp_path / "s.toml"
    for text, message in (("gravity = [0, 0, -9.81]\n[[beam]]\n", r"gz = 0 in a planar model"),
                          ("[[beam]]\nprecone = 0.1\n", r"precone.*0 in a planar model"),
                          ("dims = 5\n[[beam]]\n", r"dims=5 is not allowed"),
                          ("dims = 3\ngravity = [0, 1]\n[[beam]]\n", r"three numbers"),
                          ("dims = 3\ngravity = [0, 0, -9.81]\n[hub]\ngravity = 9.81\n[[beam]]\n", r"either the vector")):
        path.write_text(text)
        with pytest.raises(ValueError, match=message):
            read_structure(path, WU_HAUG, "nspim", 5, "exact")
    path.write_text("dims = 3\ngravity = [1.0, -2.0, -9.81]\n[[beam]]\nprecone = 0.1\n[[beam]]\nangle = 3.0\n")
    s = read_structure(path, WU_HAUG, "nspim", 5, "exact")
    g = np.array([s.gravity * math.sin(s.gravity_angle), -s.gravity * math.cos(s.gravity_angle), s.gravity_z])
    assert s.dims == 3 and np.allclose(g, [1.0, -2.0, -9.81]) and s.beams[0].precone == 0.1 and s.beams[1].precone == 0


@pytest.mark.parametrize("coupling,dims", [("exact", 3), ("first-order", 3), ("full", 2)])
def test_the_animation_draws_each_beam_where_the_tip_channels_put_it(coupling, dims, tmp_path):
    """The drawn centre lines' ends, turned back into each mount's frame, are the tips of the run's
    channels (two beams, precone in 3-D); the GIF is written; a bad suffix and a result that lost its
    structure are refused by name."""
    from symbeam.simulation.animation import centre_lines
    from symbeam.simulation.result import SimulationResult
    # (gravity along the hub axis with the first-order model and this light hub: see the next test)
    beam = WU_HAUG.replace(precone=0.1 if dims == 3 else 0.0, gravity_z=-9.81 if coupling == "exact" else 0.0)
    s = Structure((Mount(beam, NSPIM(7, 8.0), coupling), Mount(beam, HermiteFEM(2, 8.0), coupling, angle=2.0)),
                  dims=dims)
    res = simulate(HubBeamModel.of(s), SineTorque(20.0, 2.0), t_end=2.0, dt=0.1, progress=False)
    cb, sb = math.cos(beam.precone), math.sin(beam.precone)
    for i in (5, -1):
        q = res.q[i]
        for k, (m, line) in enumerate(zip(s.mounts, centre_lines(s, q))):
            psi = q[0] + m.angle
            back = np.array([[math.cos(psi), math.sin(psi), 0], [-math.sin(psi), math.cos(psi), 0], [0, 0, 1]]) @ line[-1]
            tip = back - np.array([8.0 * cb, 0.0, 8.0 * sb])
            uz = res[f"tip_uz[{k + 1}]"][i] if dims == 3 else 0.0
            assert np.allclose(tip, [res[f"tip_ux[{k + 1}]"][i], res[f"tip_uy[{k + 1}]"][i], uz], atol=2e-5 * 8), k
    path = res.animate(tmp_path / "run.gif", frames=3)
    assert path.stat().st_size > 1000 and path.read_bytes()[:3] == b"GIF"
    with pytest.raises(ValueError, match=r"path=.*run.avi.* a file ending in one of \['.gif', '.mp4'\]"):
        res.animate(tmp_path / "run.avi")
    res.save_npz(tmp_path / "run.npz")
    with pytest.raises(ValueError, match=r"structure=None is not allowed: the run's structure"):
        SimulationResult.load_npz(tmp_path / "run.npz").animate(tmp_path / "again.gif")


def test_the_linearisation_of_a_3d_model_holds_the_flap_modes_and_the_flapwise_tip():
    """``linearize`` (hub free, at rest) of a preconed beam with a tip body: its frequencies include
    the flap family of the modal analysis (hub held: at rest the flap motion has no angular momentum
    about ``Z``, so the free hub does not move its frequencies), and its ``tip_uz`` output row is
    the derivative of the ``tip_uz`` channel (a finite difference of it)."""
    from symbeam.analysis.linear import linearize
    beam = WU_HAUG.replace(precone=0.1, tip_mass=0.5, tip_inertia=0.02)
    model = HubBeamModel.build("fem", 4, beam, dims=3)
    lin = linearize(model)
    omega = np.sort(np.abs(np.linalg.eigvals(lin.A).imag))
    flap = modal_analysis(model, Omega=0.0).families(3)["flap"] * beam.omega_ref
    assert all(np.abs(omega - f).min() < 1e-8 * f for f in flap), (flap, omega[:12])
    row = lin.C[lin.outputs.index("tip_uz")]
    rng = np.random.default_rng(2)
    dq = rng.normal(size=model.n) * 1e-6
    fd = _at_rest(model, dq)["tip_uz"] - _at_rest(model, -dq)["tip_uz"]
    assert abs(row[:model.n] @ (2 * dq) - fd) < 1e-9 * abs(fd) + 1e-16 and np.abs(row[model.n:]).max() == 0


def test_a_small_slope_run_past_its_range_out_of_the_plane_says_so():
    beam = WU_HAUG.replace(gravity_z=-9.81)
    with pytest.warns(RuntimeWarning, match=r"max \|tip u_z\| = 3.\d+ m is 0.4\d of the beam length: beyond the "
                                            r"small-slope kinematics of the 'zero' model"):
        simulate(HubBeamModel.build("nspim", 5, beam, "zero", dims=3), SpinUp(0.5, 1.0), t_end=1.0, dt=0.1,
                 progress=False)


def test_a_preconed_beam_is_slewed_to_rest_out_of_the_plane_as_well():
    """A precone of 0.2 rad couples the flap to the hub's turn (the sine torque's slew leaves the
    tip flapping): the optimiser's reduction carries flapwise modes too, and its slew leaves over
    20 times less vibration than the sine torque's in both planes, measured here on a run of the
    optimised torque (the report's figure is the larger of the two amplitudes)."""
    from symbeam.control.optimize import Slew
    from symbeam.control.optimize.report import compare
    beam = WU_HAUG.replace(precone=0.2)
    model = HubBeamModel(beam, NSPIM(7, beam.length), dims=3)
    sol = Slew(model, 1.0, 6.0).control("linear", 30, tau_max=20.0).reduce(2, 0, corrections=1, kinematics="full") \
        .solve(progress=False)
    assert sol.problem.reduction.apply(model).dims == 3
    rep = compare(sol, after=5.0, names=("sine",))
    T = sol.T_f
    run = simulate(model, sol.torque.drive(), t_end=T + 5.0, dt=0.01, rtol=1e-7, atol=1e-9, progress=False)
    sine = simulate(model, SineTorque(rep.baseline_tau0, T), t_end=T + 5.0, dt=0.01, rtol=1e-7, atol=1e-9,
                    progress=False)
    amp = {c: (run.amplitude(c, T, T + 5.0), sine.amplitude(c, T, T + 5.0)) for c in ("tip_uy", "tip_uz")}
    assert amp["tip_uz"][1] > 1e-3                      # the sine's slew does flap the tip
    assert all(opt < base / 20 for opt, base in amp.values()), amp
    assert rep.residual_amplitude == pytest.approx(max(a for a, _ in amp.values()), rel=1e-3)


def test_lqr_feedback_on_a_3d_model_slews_it_and_damps_the_in_plane_vibration():
    """LQR gains of the linearisation at rest of a preconed 3-D beam (one gain a state, flapwise
    ones included), simulated on the nonlinear 3-D model: the hub reaches the target and the
    lagwise tip vibration decays (the last second's amplitude a hundredth of the peak)."""
    from symbeam.control.feedback import FeedbackTorque, lqr
    model = HubBeamModel.build("nspim", 5, WU_HAUG.replace(precone=0.1), dims=3)
    K, poles = lqr(model, q_angle=10.0, q_vibration=10.0)
    assert K.size == 2 * model.n and poles.real.max() < 1e-9
    res = simulate(model, FeedbackTorque(tuple(K), reference=0.5), t_end=30.0, dt=0.05, progress=False)
    assert abs(res["theta"][-1] - 0.5) < 5e-3
    assert res.amplitude("tip_uy", 29.0, 30.0) < 1e-2 * np.abs(res["tip_uy"]).max() and "tip_uz" in res.channels


def test_an_mp4_without_ffmpeg_is_refused_naming_what_is_missing(tmp_path, monkeypatch):
    import matplotlib.animation
    res = simulate(HubBeamModel.build("nspim", 4, WU_HAUG, dims=3), SpinUp(1.0, 1.0), t_end=0.2, dt=0.1,
                   progress=False)
    monkeypatch.setattr(matplotlib.animation.writers, "is_available", lambda name: name != "ffmpeg")
    with pytest.raises(ValueError, match=r"run.mp4.* the 'ffmpeg' writer needs ffmpeg on the PATH; write a .gif"):
        res.animate(tmp_path / "run.mp4")
    assert not (tmp_path / "run.mp4").exists()


@pytest.mark.parametrize("coupling", ["exact", "first-order", "zero"])
def test_the_potential_channel_is_gravitys_work_on_the_deformed_beam_and_its_body(coupling):
    """Gravity ``(g sin g_angle, -g cos g_angle, g_z)`` on a preconed beam with a tip mass at an
    offset, at a random deformed state and hub angle: the ``potential`` channel against
    ``-g . (int rho S r dx + m_t r_t)`` formed here from the basis's functions on a fine grid
    (the small-slope models' axial position holding ``wc``, the tip body on each model's tangent)."""
    g, angle, gz, b = 9.81, 0.3, -4.0, 0.2
    beam = WU_HAUG.replace(gravity=g, gravity_angle=angle, gravity_z=gz, precone=b, tip_mass=0.7, tip_offset=0.3,
                           hub_radius=0.4)
    model = HubBeamModel.build("fem", 3, beam, coupling, dims=3)
    bs, rng = model.basis, np.random.default_rng(4)
    q = rng.normal(size=model.n) * 0.2
    nA, nB = bs.n_axial, bs.n_transverse
    A, B, C = q[1:1 + nA], q[1 + nA:1 + nA + nB], q[1 + nA + nB:]
    xs, ws = np.polynomial.legendre.leggauss(8)
    e = bs.breakpoints
    x = np.concatenate([0.5 * (e[i + 1] - e[i]) * (xs + 1) + e[i] for i in range(len(e) - 1)])
    w = np.concatenate([0.5 * (e[i + 1] - e[i]) * ws for i in range(len(e) - 1)])
    fine = np.linspace(0.0, bs.length, 4001)
    slope2 = (bs.transverse(fine, 1) @ B) ** 2 + (bs.transverse(fine, 1) @ C) ** 2
    run = np.r_[0.0, np.cumsum(0.5 * np.diff(fine) * (slope2[1:] + slope2[:-1]))]
    wc = lambda s: -0.5 * np.interp(s, fine, run) if coupling == "first-order" else 0.0 * s
    along = lambda s: s + bs.axial(s) @ A + wc(s)
    def point(s):                                        # the mount frame, then the inertial one
        u2, u3 = bs.transverse(s) @ B, bs.transverse(s) @ C
        p = np.stack([beam.hub_radius + math.cos(b) * along(s) - math.sin(b) * u3, u2,
                      math.sin(b) * along(s) + math.cos(b) * u3])
        psi = q[0]
        return np.stack([math.cos(psi) * p[0] - math.sin(psi) * p[1], math.sin(psi) * p[0] + math.cos(psi) * p[1], p[2]])
    end = np.array([bs.length])
    s1, s2, s3 = bs.axial(end, 1)[0] @ A, bs.transverse(end, 1)[0] @ B, bs.transverse(end, 1)[0] @ C
    t = {"exact": np.array([1 + s1, s2, s3]) / math.sqrt((1 + s1) ** 2 + s2**2 + s3**2), "zero": np.array([1, s2, s3]),
         "first-order": np.array([1 - 0.5 * (s2**2 + s3**2), s2, s3])}[coupling]
    t_mount = np.array([math.cos(b) * t[0] - math.sin(b) * t[2], t[1], math.sin(b) * t[0] + math.cos(b) * t[2]])
    psi = q[0]
    tip = point(end)[:, 0] + beam.tip_offset * np.array([math.cos(psi) * t_mount[0] - math.sin(psi) * t_mount[1],
                                                         math.sin(psi) * t_mount[0] + math.cos(psi) * t_mount[1],
                                                         t_mount[2]])
    gvec = np.array([g * math.sin(angle), -g * math.cos(angle), gz])
    ref = -gvec @ (beam.mass_per_length * point(x) @ w + beam.tip_mass * tip)
    got = float(model.outputs(q=q, qd=0 * q)["potential"])
    assert abs(got - ref) < 1e-6 * abs(ref), (got, ref)


@pytest.mark.parametrize("coupling", ["exact", "first-order"])
def test_kelvin_voigt_damping_gives_each_flap_mode_its_ratio(coupling):
    """At rest a bending mode of the linear strains gets ``zeta = d_K omega / (2 E I)`` (the
    guide's damping page): the flap family's too, measured by the damped eigenproblem."""
    d_K = 20.0
    beam = WU_HAUG.replace(bending_damping=d_K)
    m = modal_analysis(HubBeamModel.build("fem", 8, beam, coupling, dims=3), Omega=0.0)
    omega = np.hypot(m.omega, m.growth)[m.indices("flap")[:3]]
    assert np.allclose(m.damping_ratios(3, "flap"), d_K * omega / (2 * beam.EI), rtol=1e-6)
    assert np.allclose(m.damping_ratios(3, "flap"), m.damping_ratios(3, "lag"), rtol=1e-9)


@pytest.mark.parametrize("tilt", [0.0, 0.9])
def test_nspims_turn_in_space_has_the_linear_stiffness_near_the_straight_beam(tilt):
    """The exact strain energy's Hessian at a state bent by 1e-7 rad (in a plane turned ``tilt`` from
    the plane of rotation) is NS-PIM's linear stiffness in both transverse fields and the bar's
    axially (its small-deformation limit), to 1e-6: the turn's derivatives stay exact where the
    tangents are all but parallel."""
    basis = NSPIM(9, 2.0)
    EA, EI = 1e3, 3.0
    nA, nB = basis.n_axial, basis.n_transverse
    A, B, C = (ca.SX.sym(n, k) for n, k in (("A", nA), ("B", nB), ("C", nB)))
    y = ca.vertcat(A, B, C)
    H = ca.Function("H", [y], [ca.hessian(basis.centreline_strains(A, B, C).energy(EA, EI), y)[0]])
    x = basis.nodes[1:]
    bend = 1e-7 * x**2 / 2
    at = np.r_[np.zeros(nA), math.cos(tilt) * bend, math.sin(tilt) * bend]
    got = np.array(H(at))
    K = basis.bending_stiffness(EI)
    ref = scipy.linalg.block_diag(basis.axial_stiffness(EA), K, K)
    assert np.abs(got - ref).max() < 1e-6 * np.abs(ref).max()


def test_the_flapwise_coordinates_have_the_displacement_scales_of_their_functions():
    """The integrators' tolerances are in metres through each coordinate's scale, the largest
    displacement one unit gives: for the flapwise coordinates of FEM (values and slopes) that of
    the transverse functions, found here on a fine grid."""
    model = HubBeamModel.build("fem", 4, WU_HAUG, dims=3)
    x = np.linspace(0.0, WU_HAUG.length, 20001)
    ref = np.abs(model.basis.transverse(x)).max(axis=0)
    got = model.coordinate_scales()[model.flap_coordinates]
    assert np.allclose(got, ref, rtol=1e-3) and got.min() < 0.5        # the slopes' scale is well below 1 m
