"""The integrals the energies are written with: Gauss rules on a basis's cells, the running
foreshortening integral ``int_0^x (w2')^2`` (and ``+ (w3')^2`` out of the plane), running sums,
and the truncation of the kinetic energy to the first-order model's order."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..bases.base import ShapeBasis, sparse_dm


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

    def squared_slope(self, B, C=None) -> ca.SX:
        """``(w2')^2`` at ``x_sub`` (``+ (w3')^2`` with the flapwise coordinates ``C``)."""
        s2 = ca.mtimes(self.slope, B) ** 2
        return s2 if C is None else s2 + ca.mtimes(self.slope, C) ** 2

    def increments(self, B, C=None) -> ca.SX:
        """``int (w2')^2`` over each cell: the increments of the cumulative integral."""
        return ca.mtimes(self.total, self.squared_slope(B, C))

    def at_points(self, B, c, C=None) -> ca.SX:
        """``int_0^x (w2')^2`` at every point from ``c``, the integral up to each cell's end."""
        before = ca.vertcat(0, c)
        return ca.vertcat(*[before[k] for k in self.cell]) + ca.mtimes(self.partial, self.squared_slope(B, C))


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



def truncate(T, q, qd, deformation, order: int):
    """Taylor polynomial of ``T`` to ``order`` in the ``deformation`` coordinates and their rates."""
    eps = ca.SX.sym("eps")
    scale = ca.SX.ones(q.numel())
    for i in deformation:
        scale[i] = eps
    Te = ca.substitute(T, ca.vertcat(q, qd), ca.vertcat(scale * q, scale * qd))
    terms, d, fact = [], Te, 1.0
    for k in range(order + 1):
        terms.append(ca.substitute(d, eps, 0) / fact)
        d = ca.jacobian(d, eps)
        fact *= k + 1
    return sum(terms[1:], terms[0])
