"""Symbolic kinematics and energies of the planar hub-beam system (MODEL.md section 3).

The beam point at material coordinate ``x`` sits, in the floating frame, at
``p = (a + x + w1 + wc, w2)`` with ``w1 = Phi1 A``, ``w2 = Phi2 B`` and the
foreshortening ``wc(x) = -1/2 int_0^x (w2')^2``; in the geometrically exact model at
``p = (a + x + u1, u2)``, the foreshortening carried by ``u1``. All spatial integrals are
Gauss rules on the basis's cells, chosen to be exact for polynomial bases.

The hierarchy of models (``coupling``):

=================  ==========================================  =============================
model              kinetic energy                              strain energy
=================  ==========================================  =============================
``zero``           ``p = (a + x + w1, w2)``                    linear
``first-order``    ``full``'s, truncated after second order    linear
``full``           ``p = (a + x + w1 + wc, w2)``               linear
``exact``          ``p = (a + x + u1, u2)``                    exact strain and curvature
=================  ==========================================  =============================

linear: ``1/2 int ES w1'^2 + 1/2 int EI w2''^2`` (NS-PIM: its smoothed curvature).
``exact``: ``V = 1/2 int EA eps^2 + 1/2 int EI kappa^2`` with the axial strain of the centre
line ``eps = |p'| - 1`` and its material curvature ``kappa = (p'_x p''_y - p'_y p''_x) / |p'|^2``
(the rotation of the tangent per unit of reference length; ``|p'|^3`` in the denominator gives
the spatial curvature, which differs at the order ``eps kappa``, negligible for a slender beam;
established ANCF cable elements use ``|p'|^2``). The energy is invariant under rigid rotations
of the beam and equals the linear one to second order in the deformation
(:meth:`~symbeam.bases.ShapeBasis.centreline_strains`, smoothed node by node for NS-PIM).
``full`` keeps ``wc`` to all orders in ``T`` but its strain linear: its centrifugal potential
holds a negative quartic term (about ``-1/2 Omega^2 rho S int wc^2``) that the quadratic bending
energy cannot bound, so it softens as the slopes grow and runs away at large deflection.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import scipy.sparse as sp

from .bases.base import ShapeBasis, sparse_dm
from .beam import PARAMETERS, Beam, BeamSymbols
from .errors import bad_value
from .lagrange import Cumulative

COUPLINGS = ("exact", "full", "first-order", "zero")
#: The library's default: the model to trust at large deflection, and as fast as ``full``.
DEFAULT_COUPLING = "exact"
#: The paper's model (Du et al. 2018), on which :mod:`symbeam.cases` reproduces its tables.
PAPER_COUPLING = "first-order"


@dataclasses.dataclass(frozen=True)
class Quadrature:
    """Points, weights and what a basis's functions are at them."""

    x: np.ndarray
    w: np.ndarray
    cell: np.ndarray
    foreshortening: "Foreshortening"


@dataclasses.dataclass(frozen=True)
class Foreshortening:
    """Exact ``int_0^x (w2')^2`` at the quadrature points, as a cumulative sum over cells.

    ``I(x_k) = sum_{c < cell(k)} total_c + partial_k``; both are Gauss rules on the squared
    slope ``s = Phi2' B``, sampled at ``x_sub``. The work grows linearly with the cells.
    """

    slope: ca.DM        # Phi2'(x_sub)
    total: ca.DM        # (n_cells x n_sub): weights of whole-cell integrals
    partial: ca.DM      # (n_points x n_sub): weights from the cell's start to each point
    cell: np.ndarray

    def increments(self, B) -> ca.SX:
        """``int (w2')^2`` over each cell: the increments of the cumulative integral."""
        return ca.mtimes(self.total, ca.mtimes(self.slope, B) ** 2)

    def at_points(self, B, c) -> ca.SX:
        """``int_0^x (w2')^2`` at every point from ``c``, the integral up to each cell's end."""
        before = ca.vertcat(0, c)
        s2 = ca.mtimes(self.slope, B) ** 2
        return ca.vertcat(*[before[k] for k in self.cell]) + ca.mtimes(self.partial, s2)


def cumulative_sum(v: ca.SX) -> ca.SX:
    """Running sums ``v_0, v_0 + v_1, ...`` (linear work, no dense matrix)."""
    cum = [v[0]]
    for k in range(1, v.numel()):
        cum.append(cum[-1] + v[k])
    return ca.vertcat(*cum)


def _gauss(a: np.ndarray, b: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    g, gw = np.polynomial.legendre.leggauss(n)
    return (0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * g), 0.5 * (b - a)[:, None] * gw


def quadrature(basis: ShapeBasis, with_wc: bool = True) -> Quadrature:
    """Gauss rules exact for the kinetic energy of a polynomial basis of degree p.

    The richest integrand is ``wc^2`` of degree ``4p - 2`` (``2p`` without ``wc``); ``wc``
    needs ``(w2')^2`` of degree ``2p - 2`` integrated from each cell's start.
    """
    p = basis.degree
    degree = max(4 * p - 2 if with_wc else 0, 2 * p, 2) if p is not None else 0
    x, w, cell = basis.quadrature(degree)
    edges = basis.breakpoints
    n_sub = basis.points_per_cell(max(2 * p - 2, 0) if p is not None else 0)
    xs_tot, ws_tot = _gauss(edges[:-1], edges[1:], n_sub)
    xs_part, ws_part = _gauss(edges[cell], x, n_sub)
    n_cells, n_pts = len(edges) - 1, len(x)
    rows_tot = np.repeat(np.arange(n_cells), n_sub)
    total = sp.csc_matrix((ws_tot.ravel(), (rows_tot, np.arange(rows_tot.size))),
                          shape=(n_cells, n_cells * n_sub + n_pts * n_sub))
    partial = sp.csc_matrix((ws_part.ravel(), (np.repeat(np.arange(n_pts), n_sub),
                                               n_cells * n_sub + np.arange(n_pts * n_sub))),
                            shape=(n_pts, n_cells * n_sub + n_pts * n_sub))
    x_sub = np.concatenate([xs_tot.ravel(), np.clip(xs_part.ravel(), 0.0, basis.length)])
    fs = Foreshortening(slope=sparse_dm(basis.transverse_sparse(x_sub, 1)), total=ca.DM(total),
                        partial=ca.DM(partial), cell=cell)
    return Quadrature(x=x, w=w, cell=cell, foreshortening=fs)


@dataclasses.dataclass(frozen=True)
class HubBeamEnergies:
    """Symbols and symbolic energies of the hub-beam system.

    Coordinates ``q = (theta, A, B)``: hub angle, axial and transverse basis coordinates;
    ``p`` the beam's parameters as symbols, ordered as :data:`symbeam.beam.PARAMETERS`
    (``E, rho, S, I, J_h, a``), or empty when the numbers are baked in.
    """

    q: ca.SX
    qd: ca.SX
    tau: ca.SX
    T: ca.SX
    V: ca.SX
    Q: ca.SX
    tip_ux: ca.SX
    tip_uy: ca.SX
    tip_vy: ca.SX
    labels: tuple[str, ...]
    n_axial: int
    n_transverse: int
    cumulative: Cumulative | None = None
    p: ca.SX = dataclasses.field(default_factory=lambda: ca.SX(0, 1))

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(PARAMETERS)[:self.p.numel()]


def hub_beam_energies(beam: Beam, basis: ShapeBasis, coupling: str = DEFAULT_COUPLING,
                      parametric: bool = False) -> HubBeamEnergies:
    """Kinetic and strain energy of a hub with a beam clamped to its rim.

    Parameters
    ----------
    beam : Beam
    basis : ShapeBasis
        Must be clamped at x = 0 and have the beam's length.
    coupling : {"exact", "full", "first-order", "zero"}
        ``exact``: geometrically exact kinematics and strains (see the module notes; the
        basis is ``basis.for_coupling("exact")``); ``full``: ``wc`` kept in full in the
        kinetic energy, strains linear; ``first-order`` (the paper's model): the kinetic
        energy truncated after the terms of second order in the deformation (linear
        equations of the deformation that keep the dynamic stiffening); ``zero``: no
        foreshortening term ``wc`` (the classic model that softens at high spin).

    With ``full`` coupling the energies also come written in the running foreshortening
    integrals ``c`` (``cumulative``): the only long-range dependence of ``T`` on ``B``, which
    :func:`symbeam.lagrange.derive` turns into equations local in the cells.

    ``parametric``: the beam's parameters (:data:`symbeam.beam.PARAMETERS`) enter as the
    symbols ``p`` instead of numbers (``beam`` gives only the length); one derivation then
    serves every value of them.
    """
    if coupling not in COUPLINGS:
        raise bad_value("coupling", coupling, f"one of {COUPLINGS}")
    if abs(basis.length - beam.length) > 1e-9 * beam.length:
        raise bad_value("basis.length", basis.length, f"the beam length {beam.length}")
    nA, nB = basis.n_axial, basis.n_transverse
    q, qd = ca.SX.sym("q", 1 + nA + nB), ca.SX.sym("qd", 1 + nA + nB)
    tau = ca.SX.sym("tau")
    p = ca.SX.sym("p", len(PARAMETERS)) if parametric else ca.SX(0, 1)
    beam = BeamSymbols.of(beam.length, p) if parametric else beam
    with_wc = coupling in ("full", "first-order")
    quad = quadrature(basis, with_wc)
    T, V, tips, cumulative = _energies(beam, basis, quad, q, qd, with_wc)
    if coupling == "exact":
        nA = basis.n_axial
        V = basis.centreline_strains(q[1:1 + nA], q[1 + nA:]).energy(beam.ES, beam.EI)
    if coupling == "first-order":
        T, cumulative = _truncate(T, q, qd, nA + nB, order=2), None
    labels = ("theta",) + tuple(basis.axial_labels) + tuple(basis.transverse_labels)
    Q = ca.vertcat(tau, ca.SX.zeros(nA + nB))
    return HubBeamEnergies(q=q, qd=qd, tau=tau, T=T, V=V, Q=Q, tip_ux=tips[0], tip_uy=tips[1],
                           tip_vy=tips[2], labels=labels, n_axial=nA, n_transverse=nB,
                           cumulative=cumulative, p=p)


def _energies(beam, basis, quad, q, qd, with_wc: bool):
    """``T``, ``V``, the tip motion and (``with_wc``) ``T`` in the running integrals ``c``."""
    nA = basis.n_axial
    A, B = q[1:1 + nA], q[1 + nA:]
    thd, Ad, Bd = qd[0], qd[1:1 + nA], qd[1 + nA:]
    phi1, phi2 = sparse_dm(basis.axial_sparse(quad.x)), sparse_dm(basis.transverse_sparse(quad.x))
    w1, w2 = ca.mtimes(phi1, A), ca.mtimes(phi2, B)
    end = np.array([basis.length])
    w1_tip = ca.mtimes(sparse_dm(basis.axial_sparse(end)), A)
    w2_tip = ca.mtimes(sparse_dm(basis.transverse_sparse(end)), B)
    vy_tip = ca.mtimes(sparse_dm(basis.transverse_sparse(end)), Bd)
    fs = quad.foreshortening
    n_cells = fs.total.size1()
    c, cd = ca.SX.sym("c", n_cells), ca.SX.sym("cd", n_cells)
    wc = -0.5 * fs.at_points(B, c) if with_wc else ca.SX.zeros(len(quad.x))
    px = beam.hub_radius + quad.x + w1 + wc
    py = w2
    pxd = ca.jtimes(px, ca.vertcat(q, c), ca.vertcat(qd, cd))
    pyd = ca.mtimes(phi2, Bd)
    speed2 = thd**2 * (px**2 + py**2) + 2 * thd * (px * pyd - py * pxd) + pxd**2 + pyd**2
    T_aux = 0.5 * beam.hub_inertia * thd**2 + 0.5 * beam.mass_per_length * ca.dot(ca.DM(quad.w), speed2)
    # a number goes into the matrix as before; a symbol multiplies the unit-stiffness matrix
    stiffness = lambda K, c: sparse_dm(K(c)) if isinstance(c, (int, float)) else c * sparse_dm(K(1.0))
    K1 = stiffness(basis.axial_stiffness, beam.ES)
    K2 = stiffness(basis.bending_stiffness, beam.EI)
    V = 0.5 * ca.dot(A, ca.mtimes(K1, A)) + 0.5 * ca.dot(B, ca.mtimes(K2, B))
    tip_ux = w1_tip - 0.5 * c[-1] if with_wc else w1_tip
    if not with_wc:
        return T_aux, V, (tip_ux, w2_tip, vy_tip), None
    increments = fs.increments(B)
    C = cumulative_sum(increments)
    aux, value = ca.vertcat(c, cd), ca.vertcat(C, ca.jtimes(C, q, qd))
    T, tip_ux = ca.substitute([T_aux, tip_ux], [aux], [value])
    return T, V, (tip_ux, w2_tip, vy_tip), Cumulative(c=c, cd=cd, T=T_aux, increments=increments)


def _truncate(T, q, qd, n_def: int, order: int):
    """Taylor polynomial of ``T`` to ``order`` in the deformation coordinates and rates."""
    eps = ca.SX.sym("eps")
    scale = ca.vertcat(1, eps * ca.DM.ones(n_def))
    Te = ca.substitute(T, ca.vertcat(q, qd), ca.vertcat(scale * q, scale * qd))
    terms, d, fact = [], Te, 1.0
    for k in range(order + 1):
        terms.append(ca.substitute(d, eps, 0) / fact)
        d = ca.jacobian(d, eps)
        fact *= k + 1
    return sum(terms[1:], terms[0])
