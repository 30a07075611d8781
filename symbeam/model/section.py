"""The section's frame in 3-D: torsion, unequal bending stiffnesses, pitch and pretwist.

A beam whose section has a torsional stiffness ``G J`` or unequal bending stiffnesses
(:attr:`Beam.sectioned <symbeam.beam.Beam.sectioned>`) carries a twist field ``phi = Phi_t Phi``
(:meth:`ShapeBasis.twist_sparse <symbeam.bases.ShapeBasis.twist_sparse>`, the axial functions by
default) besides the three displacement fields of :mod:`symbeam.model.spatial`. Along the
deformed axis the material frame is ``d1 = t = p'/|p'|`` and the section's principal axes

    ``d2 = cos(psi) R e2 + sin(psi) R e3``,  ``d3 = -sin(psi) R e2 + cos(psi) R e3``,

``R = I + [k]x + [k]x^2 / (1 + e1.t)`` (``k = e1 x t``) the smallest rotation from the beam's axis
``e1`` to ``t`` and ``psi = theta_p + k_p x + phi`` the pitch, the pretwist and the twist. The
strains are the stretch ``eps = |p'| - 1``, the twist ``kappa1 = phi' - e1.(t x t') / (1 + e1.t)``
and the components of the curvature vector ``t x t'`` on the axes, ``kappa2`` on ``d2`` (flapwise:
at ``psi = 0`` the bending of ``u3``) and ``kappa3`` on ``d3`` (lagwise):

    ``V = 1/2 int (E S eps^2 + G J kappa1^2 + E I_flap kappa2^2 + E I kappa3^2) dx``

(:meth:`ShapeBasis.section_strains <symbeam.bases.ShapeBasis.section_strains>`). The section
turns in space with the angular velocity whose component along ``t`` is
``w1 = theta' (Z.t) + phi' - e1.(t x t_dot) / (1 + e1.t)`` (``Z`` the hub axis), and adds
``T = 1/2 int rho I_p w1^2 dx`` (the bending's rotary inertia is neglected, as in the
Euler-Bernoulli beam); a tip body turns with the end section: ``1/2 w.J w``, ``J`` its inertia tensor in
the section's axes (:attr:`Beam.tip_tensor <symbeam.beam.Beam.tip_tensor>`), ``w`` the end frame's angular
velocity on them.

The ``first-order`` model: the twist is linear, ``V = 1/2 int G J phi'^2``, and the bending
stiffness is the section's turned by the uniform pitch (no coupling of bending and twist in the
strain energy): ``kappa3 = cos(theta_p) w2'' + sin(theta_p) w3''``,
``kappa2 = sin(theta_p) w2'' - cos(theta_p) w3''``; its kinetic energy, ``w1``'s term with it, is
truncated after the second order as the model's is.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..bases.base import sparse_dm
from ..bases.strains import cross, reference_twist_rate, section_axes


def tangents(basis, x: np.ndarray, with_wc: bool, A, B, C) -> list:
    """The unit tangent ``t = p'/|p'|`` at the points ``x``, in the beam's frame (``first-order``'s
    with the foreshortening's slope ``wc' = -1/2 (w2'^2 + w3'^2)``)."""
    u1p = ca.mtimes(sparse_dm(basis.axial_sparse(x, 1)), A)
    u2p, u3p = (ca.mtimes(sparse_dm(basis.transverse_sparse(x, 1)), v) for v in (B, C))
    pp = [1 + u1p - (0.5 * (u2p**2 + u3p**2) if with_wc else 0), u2p, u3p]
    norm = ca.sqrt(pp[0] ** 2 + pp[1] ** 2 + pp[2] ** 2)
    return [c / norm for c in pp]


def spin_rate(t, twist_rate, thd, cb, sb, X, Xd):
    """``w1 = theta' (Z.t) + phi' - e1.(t x t_dot) / (1 + e1.t)``: the section's angular velocity about
    the tangent ``t`` (beam frame; ``Z = (sin b, 0, cos b)`` there), the rates along ``X' = Xd``."""
    td = [ca.jtimes(c, X, Xd) for c in t]
    return thd * (sb * t[0] + cb * t[2]) + twist_rate + reference_twist_rate(t, cross(t, td))


def _rate(beam, basis, x, with_wc: bool, coords, rates, thd, X, Xd):
    """:func:`spin_rate` at the points ``x``."""
    A, B, C, _ = coords
    return spin_rate(tangents(basis, x, with_wc, A, B, C), ca.mtimes(sparse_dm(basis.twist_sparse(x)), rates[3]),
                     thd, ca.cos(beam.precone), ca.sin(beam.precone), X, Xd)


def kinetic(beam, basis, quad, with_wc: bool, coords, rates, thd, X, Xd, terms) -> ca.SX:
    """``1/2 int rho I_p w1^2 dx`` (the kinetic energy's Gauss rule) and, with a tip body,
    :func:`tip_kinetic`; ``coords = (A, B, C, Phi)``, ``rates`` their rates."""
    T = 0.5 * beam.torsional_inertia * ca.dot(ca.DM(quad.w), _rate(beam, basis, quad.x, with_wc, coords, rates, thd,
                                                                   X, Xd) ** 2)
    if "tip" in terms:
        T = T + tip_kinetic(beam, basis, with_wc, coords, rates, thd, X, Xd)
    return T


def tip_kinetic(beam, basis, with_wc: bool, coords, rates, thd, X, Xd):
    """``1/2 w.J w`` of the tip body's tensor ``J`` in the end section's axes, less the
    ``1/2 J_t |w_perp|^2`` that :func:`~symbeam.model.spatial.tip_kinetic` has (``J_22 = J_t``):
    ``w = (w1, w_perp.d2, w_perp.d3)``, ``w_perp = theta' (Z - (Z.t) t) + t x t_dot``."""
    A, B, C, Phi = coords
    end = np.array([basis.length])
    w1 = _rate(beam, basis, end, with_wc, coords, rates, thd, X, Xd)
    cb, sb = ca.cos(beam.precone), ca.sin(beam.precone)
    t = tangents(basis, end, with_wc, A, B, C)
    td = [ca.jtimes(c, X, Xd) for c in t]
    Z = (sb, 0, cb)
    along = sum(z * c for z, c in zip(Z, t))
    perp = [thd * (z - along * c) + k for z, c, k in zip(Z, t, cross(t, td))]
    psi = beam.pitch + beam.pretwist * basis.length + ca.mtimes(sparse_dm(basis.twist_sparse(end)), Phi)
    d2, d3 = section_axes(t, psi)
    w = [w1, sum(a * b for a, b in zip(perp, d2)), sum(a * b for a, b in zip(perp, d3))]
    J = beam.tip_tensor
    full = 0.5 * sum(J[i][k] * w[i] * w[k] for i in range(3) for k in range(3))
    return full - 0.5 * beam.tip_inertia * (w[1] ** 2 + w[2] ** 2)


def tip_twist(basis, Phi, Phid) -> tuple:
    """``phi(L)`` and its rate."""
    row = sparse_dm(basis.twist_sparse(np.array([basis.length])))
    return ca.mtimes(row, Phi), ca.mtimes(row, Phid)


def first_order_strain(beam, basis, A, B, C, Phi) -> ca.SX:
    """The ``first-order`` model's strain energy: ``1/2 E S A.K1 A``, the bending of both planes with
    the section's stiffness turned by the pitch, and ``1/2 G J Phi.Kt Phi`` (see the module notes)."""
    K1, K2, Kt = (sparse_dm(K) for K in (basis.axial_stiffness(1.0), basis.bending_stiffness(1.0),
                                         basis.gram("twist", 1)))
    c, s = ca.cos(beam.pitch), ca.sin(beam.pitch)
    lag, flap = beam.EI_lag, beam.EI_flap
    bb, cc, bc = ca.dot(B, ca.mtimes(K2, B)), ca.dot(C, ca.mtimes(K2, C)), ca.dot(B, ca.mtimes(K2, C))
    bending = (lag * c**2 + flap * s**2) * bb + (lag * s**2 + flap * c**2) * cc + 2 * (lag - flap) * c * s * bc
    return 0.5 * (beam.ES * ca.dot(A, ca.mtimes(K1, A)) + bending + beam.GJ * ca.dot(Phi, ca.mtimes(Kt, Phi)))


def first_order_dissipation(beam, basis, Ad, Bd, Cd, Phid) -> ca.SX:
    """Rayleigh's function of the ``first-order`` model with the section: ``d_eps`` of the axial
    strain's rate, ``d_K`` of both curvatures' and the twist's."""
    K1, K2, Kt = (sparse_dm(K) for K in (basis.axial_stiffness(1.0), basis.bending_stiffness(1.0),
                                         basis.gram("twist", 1)))
    return 0.5 * beam.axial_damping * ca.dot(Ad, ca.mtimes(K1, Ad)) + 0.5 * beam.bending_damping * (
        ca.dot(Bd, ca.mtimes(K2, Bd)) + ca.dot(Cd, ca.mtimes(K2, Cd)) + ca.dot(Phid, ca.mtimes(Kt, Phid)))


def exact_strains(beam, basis, A, B, C, Phi):
    """The exact model's :class:`~symbeam.bases.strains.SectionStrains` of the beam."""
    return basis.section_strains(A, B, C, Phi, beam.pitch, beam.pretwist)


