"""The hub-beam out of the plane of rotation: one beam's kinematics and energies in 3-D.

The hub turns about the inertial ``Z`` axis by ``theta``; beam ``k`` is mounted at the azimuth
``alpha_k`` (its :class:`~symbeam.model.structure.Mount`'s angle), the hub radius ``a_k`` and
the precone ``beta_k`` (:class:`~symbeam.beam.Beam`'s ``precone``: its undeformed axis raised
from the plane of rotation towards ``+Z``). In the mount's rotating frame (``X`` radial through
the mount, ``Y`` in the plane of rotation, ``Z`` the hub axis) the beam's axes are

    ``e1 = (cos b, 0, sin b)``, ``e2 = (0, 1, 0)``, ``e3 = (-sin b, 0, cos b)``

and a point is ``p = a X + (x + u1) e1 + u2 e2 + u3 e3`` (exact model), its inertial position
``r = Rot_Z(theta + alpha) p``, so that ``|r'|^2`` is the planar :func:`~symbeam.model.attachments.speed2`
of ``(p_X, p_Y)`` plus ``p_Z'^2``. The flapwise field ``u3 = Phi2 C`` takes the transverse
functions of the basis with coordinates of its own: a basis declares nothing for it.

The models of the hierarchy, by the beam-frame point and the strain energy:

* ``exact``: ``(x + u1, u2, u3)``; ``1/2 int (EA eps^2 + EI |kappa|^2) dx``;
* ``full`` and ``first-order``: ``(x + w1 + wc, w2, w3)`` with ``wc = -1/2 int_0^x (w2'^2 + w3'^2)``;
  the linear strain energy of both planes;
* ``zero``: ``(x + w1, w2, w3)``; the linear strain energy of both planes.

``exact``: ``eps = |p'| - 1`` and the curvature vector ``kappa = p' x p'' / |p'|^2``
(:meth:`~symbeam.bases.ShapeBasis.centreline_strains` with ``C``; NS-PIM: the turn vector of
its nodes), one ``EI``: a section of equal principal stiffnesses, whose twist decouples.
``first-order`` truncates ``full``'s kinetic energy after the second order in the deformation.

A tip body's centre is ``P = p(L) + d_t t_L``; it turns with the end tangent (its spin about the
tangent not modelled): ``T_t = 1/2 m_t |r_t'|^2 + 1/2 J_t |w_perp|^2``, ``w_perp`` the angular
velocity of the tangent's direction in space, ``theta' (Z - (Z.t) t) + t x t'`` for a unit
``t`` (:func:`tip_kinetic`; in the plane, the planar ``(theta' + phi')^2``). Gravity is the
inertial vector ``(g sin g_angle, -g cos g_angle, g_z)``: ``V = -int rho S g.r dx - m_t g.r_t``.
Damping: Rayleigh's ``R = 1/2 int (d_eps eps'^2 + d_K |kappa'|^2) dx``.

Outputs: the tip's displacement from its undeformed place in the mount's frame,
``tip_ux, tip_uy, tip_uz`` (for ``b = 0`` the planar ``u_x``, ``u_y`` and the flapwise ``u_z``),
and the rates ``tip_vy``, ``tip_vz``.
"""

from __future__ import annotations

import casadi as ca

from ..bases.base import sparse_dm
from .attachments import end_rows, gravity_potential, slope_moments, speed2
from .integrals import cumulative_sum, quadrature, truncate
from .lagrange import Cumulative
from . import section


def to_mount(v, cb, sb, a=0.0) -> list:
    """The beam-frame vector ``v`` (three components along ``e1, e2, e3``) in the mount's frame,
    plus ``a X``."""
    return [a + cb * v[0] - sb * v[2], v[1], sb * v[0] + cb * v[2]]


def end_frame(basis, coupling: str, A, B, C, wc_end=0):
    """The end's displacement ``p(L) - L e1`` and tangent ``t_L`` in the beam's frame, to each
    model's order (the planar :func:`~symbeam.model.attachments.end_frame` with the flapwise slope)."""
    r_u1, r_s1, r_u2, r_s2 = end_rows(basis)
    u1, s1 = ca.mtimes(r_u1, A), ca.mtimes(r_s1, A)
    (u2, s2), (u3, s3) = ((ca.mtimes(r_u2, v), ca.mtimes(r_s2, v)) for v in (B, C))
    if coupling == "exact":
        norm = ca.sqrt((1 + s1) ** 2 + s2**2 + s3**2)
        return (u1, u2, u3), ((1 + s1) / norm, s2 / norm, s3 / norm)
    if coupling == "zero":
        return (u1, u2, u3), (1, s2, s3)
    return (u1 + wc_end, u2, u3), (1 - 0.5 * (s2**2 + s3**2), s2, s3)


def tip_centre(beam, basis, coupling, A, B, C, wc_end=0):
    """The tip body's centre ``P = p(L) + d_t t_L`` and the tangent, in the mount's frame."""
    (u1, u2, u3), t = end_frame(basis, coupling, A, B, C, wc_end)
    d, L = beam.tip_offset, basis.length
    cb, sb = ca.cos(beam.precone), ca.sin(beam.precone)
    P = to_mount((L + u1 + d * t[0], u2 + d * t[1], u3 + d * t[2]), cb, sb, beam.hub_radius)
    return P, to_mount(t, cb, sb)


def tip_kinetic(beam, thd, P, t, X, Xd):
    """``1/2 m_t |r_t'|^2 + 1/2 J_t |w_perp|^2`` with ``w_perp = thd (Z - t_Z t / |t|^2) +
    t x t' / |t|^2`` (the direction of ``t`` need not be of unit length: the small-slope models'
    is not), the rates along ``X' = Xd``."""
    rate = lambda e: ca.jtimes(e, X, Xd)
    Pd, td = [rate(c) for c in P], [rate(c) for c in t]
    t2 = t[0] ** 2 + t[1] ** 2 + t[2] ** 2
    cross = (t[1] * td[2] - t[2] * td[1], t[2] * td[0] - t[0] * td[2], t[0] * td[1] - t[1] * td[0])
    w = [(thd * (float(i == 2) - t[2] * t[i] / t2)) + cross[i] / t2 for i in range(3)]
    return 0.5 * beam.tip_mass * speed2(thd, P[0], P[1], *Pd) \
        + 0.5 * beam.tip_inertia * (w[0] ** 2 + w[1] ** 2 + w[2] ** 2)


def potential(mass, beam, P, angle):
    """Gravity's potential of a mass at ``P`` (mount frame) turned by ``angle = psi - g_angle``:
    the planar :func:`~symbeam.model.attachments.gravity_potential` and ``-m g_z P_Z``."""
    return gravity_potential(mass, beam.gravity, (P[0], P[1]), angle) - mass * beam.gravity_z * P[2]


def beam_gravity(beam, basis, with_wc: bool, A, B, C, angle):
    """Gravity's potential of the beam's own mass, from ``int p dx`` in the coordinates alone."""
    f1, f2, _, Hg = slope_moments(basis)
    L = basis.length
    along = 0.5 * L**2 + ca.dot(f1, A)
    if with_wc:
        along = along - 0.5 * (ca.dot(B, ca.mtimes(Hg, B)) + ca.dot(C, ca.mtimes(Hg, C)))
    cb, sb = ca.cos(beam.precone), ca.sin(beam.precone)
    integral = to_mount((along, ca.dot(f2, B), ca.dot(f2, C)), cb, sb, beam.hub_radius * L)
    return potential(beam.mass_per_length, beam, integral, angle)


def wc_at_end(basis, B, C):
    """``wc(L) = -1/2 int_0^L (w2'^2 + w3'^2) dx`` in the coordinates alone."""
    H = slope_moments(basis)[2]
    return -0.5 * (ca.dot(B, ca.mtimes(H, B)) + ca.dot(C, ca.mtimes(H, C)))


def beam_part(k: int, beam, mount, q, qd, first: int, terms: frozenset, gravity: bool, sectioned: bool = False) -> dict:
    """One beam's energies in 3-D, as :func:`symbeam.model.energies` has them for a planar beam:
    ``T`` (with ``wc``, ``cumulative`` in its running integrals too), ``strain``, ``gravity``,
    ``R`` and ``tip = (tip_ux, tip_uy, tip_vy, tip_uz, tip_vz)`` (and ``tip_phi``, ``tip_phi_rate``
    with the section's frame, ``sectioned``: :mod:`symbeam.model.section`, its twist coordinates
    after ``C``)."""
    basis, coupling, with_wc = mount.basis, mount.coupling, mount.with_wc
    quad = quadrature(basis, with_wc)
    nA, nB, nT = basis.n_axial, basis.n_transverse, basis.n_twist if sectioned else 0
    blocks = ((0, nA), (nA, nB), (nA + nB, nB), (nA + 2 * nB, nT))
    A, B, C, Phi = (q[first + s:first + s + n] for s, n in blocks)
    Ad, Bd, Cd, Phid = (qd[first + s:first + s + n] for s, n in blocks)
    phi1, phi2 = sparse_dm(basis.axial_sparse(quad.x)), sparse_dm(basis.transverse_sparse(quad.x))
    fs = quad.foreshortening
    n_cells = fs.total.size1()
    c, cd = ca.SX.sym(f"c{k}" if k else "c", n_cells), ca.SX.sym(f"cd{k}" if k else "cd", n_cells)
    wc = -0.5 * fs.at_points(B, c, C) if with_wc else ca.SX.zeros(len(quad.x))
    X, Xd = ca.vertcat(q, c), ca.vertcat(qd, cd)
    cb, sb = ca.cos(beam.precone), ca.sin(beam.precone)
    p = to_mount((quad.x + ca.mtimes(phi1, A) + wc, ca.mtimes(phi2, B), ca.mtimes(phi2, C)), cb, sb, beam.hub_radius)
    pd = [ca.jtimes(e, X, Xd) for e in p]
    T_aux = 0.5 * beam.mass_per_length * ca.dot(ca.DM(quad.w), speed2(qd[0], p[0], p[1], *pd))
    if "tip" in terms:
        P, t = tip_centre(beam, basis, coupling, A, B, C, -0.5 * c[-1] if with_wc else 0)
        T_aux = T_aux + tip_kinetic(beam, qd[0], P, t, X, Xd)
    if sectioned:
        T_aux = T_aux + section.kinetic(beam, basis, quad, with_wc, (A, B, C, Phi), (Ad, Bd, Cd, Phid), qd[0], X, Xd,
                                        terms)
        strains = section.exact_strains(beam, basis, A, B, C, Phi) if coupling == "exact" else None
    else:
        strains = basis.centreline_strains(A, B, C) if coupling == "exact" else None
    if sectioned and strains is not None:
        strain = strains.energy(beam.ES, beam.GJ, beam.EI_flap, beam.EI_lag)
    elif sectioned:
        strain = section.first_order_strain(beam, basis, A, B, C, Phi)
    elif strains is not None:
        strain = strains.energy(beam.ES, beam.EI)
    else:
        K1, K2 = (sparse_dm(K(1.0)) for K in (basis.axial_stiffness, basis.bending_stiffness))
        strain = 0.5 * beam.ES * ca.dot(A, ca.mtimes(K1, A)) \
            + 0.5 * beam.EI * (ca.dot(B, ca.mtimes(K2, B)) + ca.dot(C, ca.mtimes(K2, C)))
    R = 0.0
    if "damping" in terms and strains is not None:
        R = strains.dissipation(q, qd, beam.axial_damping, beam.bending_damping)
    elif "damping" in terms and sectioned:
        R = section.first_order_dissipation(beam, basis, Ad, Bd, Cd, Phid)
    elif "damping" in terms:
        R = 0.5 * beam.axial_damping * ca.dot(Ad, ca.mtimes(K1, Ad)) \
            + 0.5 * beam.bending_damping * (ca.dot(Bd, ca.mtimes(K2, Bd)) + ca.dot(Cd, ca.mtimes(K2, Cd)))
    wc_end = wc_at_end(basis, B, C) if with_wc else 0
    V_g = 0.0
    if gravity:
        angle = q[0] + mount.angle - beam.gravity_angle
        V_g = beam_gravity(beam, basis, with_wc, A, B, C, angle)
        if "tip" in terms:
            V_g = V_g + potential(beam.tip_mass, beam, tip_centre(beam, basis, coupling, A, B, C, wc_end)[0], angle)
    (d1, d2, d3), _ = end_frame(basis, "zero", A, B, C)      # the end's displacement, any model
    ux, uy, uz = to_mount((d1 + wc_end, d2, d3), cb, sb)
    tip = (ux, uy, ca.jtimes(uy, q, qd), uz, ca.jtimes(uz, q, qd)) + (section.tip_twist(basis, Phi, Phid)
                                                                       if sectioned else ())
    cumulative, T = None, T_aux
    if with_wc:
        increments = fs.increments(B, C)
        run = cumulative_sum(increments)
        T = ca.substitute(T_aux, ca.vertcat(c, cd), ca.vertcat(run, ca.jtimes(run, q, qd)))
        cumulative = Cumulative(c=c, cd=cd, T=T_aux, increments=increments)
    if coupling == "first-order":
        T, cumulative = truncate(T, q, qd, range(first, first + nA + 2 * nB + nT), order=2), None
    return {"T": T, "strain": strain, "gravity": V_g, "R": R, "tip": tip, "cumulative": cumulative}
