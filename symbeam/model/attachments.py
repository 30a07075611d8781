"""What a structure adds to the bare beam's energies: a tip body, gravity and Kelvin-Voigt
damping, written once for the flat derivation (:mod:`symbeam.model.energies`) and the equations
assembled from cells (:mod:`symbeam.assembly.compact`).

In the beam's floating frame (turned by ``psi = theta + alpha`` from the inertial one) a point
at ``p`` moving at ``p'`` has the inertial speed :func:`speed2`. The beam's end is ``p(L)``,
its tangent ``t_L`` (:func:`end_frame`):

=================  ==============================================  ===============================
model              end ``p(L) - (a + L, 0)``                        tangent ``t_L``
=================  ==============================================  ===============================
``exact``          ``(u1(L), u2(L))``                               ``p'(L) / |p'(L)|``
``full``, ``1st``  ``(w1(L) + wc(L), w2(L))``                      ``(1 - w2'(L)^2 / 2, w2'(L))``
``zero``           ``(w1(L), w2(L))``                               ``(1, w2'(L))``
=================  ==============================================  ===============================

The small-slope models take the tangent to their own order: ``(1 + wc'(L), w2'(L))``, the
direction of their inextensible centre line, whose length is 1 to second order in the slope as
``wc`` makes the beam's (with ``(1, w2')`` an offset body would move outwards as the end turns:
a spurious softening ``-1/2 m_t Omega^2 d_t^2 w2'^2`` of the spin where the body's pendulum
stiffens it). NS-PIM's end tangent is that of its last cell, as in its exact strains.

A tip body of mass ``m_t`` and inertia ``J_t`` has its centre at ``P = p(L) + d_t t_L`` and turns
with the tangent, ``phi_t = psi + atan2(t_Ly, t_Lx)``:
``T_t = 1/2 m_t |r_t'|^2 + 1/2 J_t phi_t'^2`` (:func:`tip_kinetic`).

Gravity ``g`` along ``Rot(gamma) (0, -1)`` of the inertial frame has the potential
``m g (P_x sin(psi - gamma) + P_y cos(psi - gamma))`` of a mass ``m`` at ``P``
(:func:`gravity_potential`); over the beam, ``int p_x dx`` holds ``int wc dx =
-1/2 B^T (int (L - x) Phi2'^T Phi2' dx) B`` in the ``wc`` models, and ``wc(L) =
-1/2 B^T (int Phi2'^T Phi2' dx) B``: gravity needs no running sums.

Damping: Rayleigh's dissipation function ``R = 1/2 int (d_eps eps'^2 + d_K kappa'^2) dx`` of the
model's own strains (:func:`dissipation`), whose generalised force is ``Q_d = -dR/dq'``.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..bases.base import ShapeBasis, sparse_dm


def speed2(thd, px, py, pxd, pyd, pzd=None):
    """``|r'|^2`` of the point ``r = Rot(psi) p`` with ``psi' = thd``:
    ``thd^2 |p|^2 + 2 thd (p_x p_y' - p_y p_x') + |p'|^2`` (``p`` in the plane of rotation, or
    with the rate ``pzd`` along the axis, ``+ p_z'^2``: the turn about the axis moves no ``p_z``)."""
    planar = thd**2 * (px**2 + py**2) + 2 * thd * (px * pyd - py * pxd) + pxd**2 + pyd**2
    return planar if pzd is None else planar + pzd**2


@functools.lru_cache(maxsize=64)
def end_rows(basis: ShapeBasis) -> tuple:
    end = np.array([basis.length])
    return tuple(sparse_dm(f(end, d)) for f in (basis.axial_sparse, basis.transverse_sparse) for d in (0, 1))


@functools.lru_cache(maxsize=64)
def slope_moments(basis: ShapeBasis) -> tuple[ca.DM, ca.DM, ca.DM, ca.DM]:
    """``int Phi1 dx``, ``int Phi2 dx``, ``int_0^L Phi2'^T Phi2' dx`` and
    ``int_0^L (L - x) Phi2'^T Phi2' dx`` (sparse; exact for a polynomial basis)."""
    p = basis.degree if basis.degree is not None else 0
    x, w, _ = basis.quadrature(2 * p)
    S = basis.transverse_sparse(x, 1)
    f1 = basis.axial_sparse(x).T @ w
    f2 = basis.transverse_sparse(x).T @ w
    H = S.T @ sp.diags(w) @ S
    Hg = S.T @ sp.diags(w * (basis.length - x)) @ S
    return ca.DM(f1), ca.DM(f2), sparse_dm(H), sparse_dm(Hg)


def end_frame(basis: ShapeBasis, coupling: str, A, B, wc_end=0):
    """The end ``p(L)`` without ``(a + L, 0)`` and the tangent ``t_L`` of the model (table of
    the module notes); ``wc_end`` the foreshortening at ``L`` of a ``wc`` model."""
    u1, s1, u2, s2 = (ca.mtimes(m, v) for m, v in zip(end_rows(basis), (A, A, B, B)))
    if coupling == "exact":
        norm = ca.sqrt((1 + s1) ** 2 + s2**2)
        return (u1, u2), ((1 + s1) / norm, s2 / norm)
    if coupling == "zero":
        return (u1, u2), (1, s2)
    return (u1 + wc_end, u2), (1 - 0.5 * s2**2, s2)


def tip_centre(beam, basis, coupling, A, B, wc_end=0):
    """The tip body's centre ``P = p(L) + d_t t_L`` in the floating frame and its tangent."""
    (ux, uy), (tx, ty) = end_frame(basis, coupling, A, B, wc_end)
    L = beam.hub_radius + basis.length
    return (L + ux + beam.tip_offset * tx, uy + beam.tip_offset * ty), (tx, ty)


def tip_kinetic(beam, thd, P, t, X, Xd):
    """``T_t = 1/2 m_t |r_t'|^2 + 1/2 J_t (thd + d/dt atan2(t_y, t_x))^2``, the rates of ``P``
    and ``t`` along ``X' = Xd``."""
    rate = lambda e: ca.jtimes(e, X, Xd)
    turn = rate(ca.atan2(t[1], t[0]))
    return 0.5 * beam.tip_mass * speed2(thd, P[0], P[1], rate(P[0]), rate(P[1])) \
        + 0.5 * beam.tip_inertia * (thd + turn) ** 2


def gravity_potential(mass, g, P, angle):
    """``mass g (P_x sin(angle) + P_y cos(angle))``: a mass at ``P`` of a frame turned by
    ``angle = psi - gamma`` from gravity's."""
    return mass * g * (P[0] * ca.sin(angle) + P[1] * ca.cos(angle))


def beam_gravity(beam, basis, coupling, A, B, angle):
    """Gravity's potential of the beam's distributed mass: ``rho S g int (p_x sin + p_y cos) dx``."""
    f1, f2, _, Hg = slope_moments(basis)
    L, a = basis.length, beam.hub_radius
    px = a * L + 0.5 * L**2 + ca.dot(f1, A)
    if coupling in ("full", "first-order"):
        px = px - 0.5 * ca.dot(B, ca.mtimes(Hg, B))
    return gravity_potential(beam.mass_per_length, beam.gravity, (px, ca.dot(f2, B)), angle)


def wc_at_end(basis, B):
    """``wc(L) = -1/2 int_0^L (w2')^2 dx`` in the coordinates alone."""
    return -0.5 * ca.dot(B, ca.mtimes(slope_moments(basis)[2], B))


def dissipation(beam, basis, coupling, Ad, Bd, strains=None, X=None, Xd=None):
    """Rayleigh's ``R``: of the exact strains (``strains``, a
    :class:`~symbeam.bases.strains.CentrelineStrains`, their rates along ``X' = Xd``), or of the
    linear ones, ``1/2 d_eps A'^T K_1 A' + 1/2 d_K B'^T K_2 B'`` with the basis's unit
    stiffness matrices (NS-PIM's smoothed curvature)."""
    if coupling == "exact":
        return strains.dissipation(X, Xd, beam.axial_damping, beam.bending_damping)
    K1, K2 = (sparse_dm(K(1.0)) for K in (basis.axial_stiffness, basis.bending_stiffness))
    return 0.5 * beam.axial_damping * ca.dot(Ad, ca.mtimes(K1, Ad)) \
        + 0.5 * beam.bending_damping * ca.dot(Bd, ca.mtimes(K2, Bd))
