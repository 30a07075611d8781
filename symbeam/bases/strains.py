"""The exact model's strain energy as a sum over cells, for the equations assembled from cells.

:class:`StrainCells` says how: cell ``j`` sees a few rows of some sparse matrices applied to the
axial and transverse coordinates (slopes and curvatures at its points, say), and a function
gives its strains from them and from its data (whence its strain energy and, with damping, its
dissipation). :mod:`symbeam.assembly.compact` evaluates that
function, written once, in every cell; a basis states its own with
:meth:`ShapeBasis.strain_cells <symbeam.bases.base.ShapeBasis.strain_cells>`.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import casadi as ca
import numpy as np
import scipy.sparse as sp


@dataclasses.dataclass(frozen=True)
class CentrelineStrains:
    """Axial strains ``eps`` and curvatures ``kappa`` (CasADi column vectors) with the
    weights (lengths, m) of the points or domains they stand for:
    ``V = 1/2 EA sum(eps_weights eps^2) + 1/2 EI sum(kappa_weights kappa^2)``."""

    eps: ca.SX
    eps_weights: np.ndarray
    kappa: ca.SX
    kappa_weights: np.ndarray

    @classmethod
    def at_points(cls, u1p, u1pp, u2p, u2pp, w, u3p=None, u3pp=None) -> "CentrelineStrains":
        """The exact strains from the first and second derivatives of both fields (of the three,
        with the flapwise ``u3``) at points of weights ``w`` (:meth:`ShapeBasis.centreline_strains`).
        In space the curvature is a vector: its components (``z``, then ``x`` and ``y``) are
        stacked in ``kappa``, each with the points' weights, so that ``kappa^2`` sums to ``|kappa|^2``."""
        px, py = 1 + u1p, u2p
        if u3p is None:
            stretch2 = px**2 + py**2
            return cls(eps=ca.sqrt(stretch2) - 1, eps_weights=w, kappa=(px * u2pp - py * u1pp) / stretch2,
                       kappa_weights=w)
        pz = u3p
        stretch2 = px**2 + py**2 + pz**2
        kappa = ca.vertcat(px * u2pp - py * u1pp, py * u3pp - pz * u2pp, pz * u1pp - px * u3pp) / ca.repmat(stretch2, 3, 1)
        return cls(eps=ca.sqrt(stretch2) - 1, eps_weights=w, kappa=kappa, kappa_weights=tiled(w, 3))

    def energy(self, EA: float, EI: float) -> ca.SX:
        return self._weighted(self.eps, self.kappa, EA, EI)

    def dissipation(self, x, xd, d_eps, d_K) -> ca.SX:
        """Rayleigh's dissipation function of Kelvin-Voigt damping of these strains,
        ``1/2 d_eps sum(w_eps eps'^2) + 1/2 d_K sum(w_kappa kappa'^2)``, the rates along
        ``x' = xd`` (``x`` the symbols the strains are expressions of): the ANCF cable's
        damping, whose virtual work is ``int (d_eps eps' d eps + d_K kappa' d kappa) dx``."""
        return self._weighted(ca.jtimes(self.eps, x, xd), ca.jtimes(self.kappa, x, xd), d_eps, d_K)

    def _weighted(self, eps, kappa, a, b):
        w_eps, w_kappa = (w if isinstance(w, ca.SX) else ca.DM(w) for w in (self.eps_weights, self.kappa_weights))
        return 0.5 * a * ca.dot(w_eps, eps**2) + 0.5 * b * ca.dot(w_kappa, kappa**2)


def tiled(w, n: int):
    """The weights ``w`` repeated ``n`` times, one after the other (numbers, or a cell's symbols)."""
    return ca.repmat(w, n, 1) if isinstance(w, ca.SX) else np.tile(w, n)


@dataclasses.dataclass(frozen=True)
class StrainCells:
    """``V = sum_j strains(ua_j, ub_j, data_j).energy(EA, EI)``.

    ``ua_j[k] = axial[k][rows[j]] @ A`` and ``ub_j[k] = transverse[k][rows[j]] @ B`` (CasADi
    column vectors, as many rows a cell in every cell), ``data_j = data[:, j]``; ``strains``
    returns the cell's :class:`~symbeam.bases.strains.CentrelineStrains`. Out of the plane its
    fourth argument ``uc_j[k] = transverse[k][rows[j]] @ C``, the flapwise field's (the same
    rows of the transverse matrices): ``strains(ua_j, ub_j, data_j, uc_j)``."""

    axial: list[sp.csr_matrix]
    transverse: list[sp.csr_matrix]
    rows: list[np.ndarray]
    data: np.ndarray
    strains: Callable

    @property
    def n_rows(self) -> int:
        return len(self.rows[0])

    def energy(self, ua, ub, data, EA, EI, uc=None):
        """The strain energy of one cell (``uc`` the flapwise field's, in 3-D)."""
        return self.strains(ua, ub, data, *([uc] if uc is not None else [])).energy(EA, EI)


def point_strains(basis, xs: np.ndarray, ws: np.ndarray, at_points) -> StrainCells:
    """The exact strains at points ``xs`` (weights ``ws``), listed cell by cell, from the first
    and second derivatives of the fields there (``at_points``:
    :meth:`CentrelineStrains.at_points <symbeam.bases.strains.CentrelineStrains.at_points>`)."""
    n_cells = len(basis.breakpoints) - 1
    k = len(xs) // n_cells
    rows = [np.arange(j * k, (j + 1) * k) for j in range(n_cells)]
    return StrainCells(axial=[basis.axial_sparse(xs, d) for d in (1, 2)],
                       transverse=[basis.transverse_sparse(xs, d) for d in (1, 2)], rows=rows,
                       data=np.stack([ws[r] for r in rows], 1),
                       strains=lambda ua, ub, w, uc=(): at_points(ua[0], ua[1], ub[0], ub[1], w, *uc))


def quadratic_stiffness(cells: StrainCells) -> list[sp.csr_matrix]:
    """The stiffness of the energy's quadratic part at zero, ``d^2 V / d(A, B)^2``, at
    ``(EA, EI) = (1, 0)`` and ``(0, 1)``: what the linear strain energy of a model with the
    basis's stiffness matrices must equal for its cells to stand for it."""
    na, nr, n_cells = len(cells.axial), cells.n_rows, len(cells.rows)
    n_u = (na + len(cells.transverse)) * nr
    u, d, E = ca.SX.sym("u", n_u), ca.SX.sym("d", cells.data.shape[0]), ca.SX.sym("E", 2)
    parts = ca.vertsplit(u, nr)
    H = ca.Function("h", [u, d, E], [ca.hessian(cells.energy(parts[:na], parts[na:], d, E[0], E[1]), u)[0]])
    M = [sp.block_diag([sp.vstack([m[r] for m in cells.axial]), sp.vstack([m[r] for m in cells.transverse])])
         for r in cells.rows]
    out = []
    for e in ((1.0, 0.0), (0.0, 1.0)):
        Hs = np.array(H.map(n_cells)(np.zeros((n_u, n_cells)), cells.data, np.tile(e, (n_cells, 1)).T))
        out.append(sum(m.T @ sp.csr_matrix(Hs[:, j * n_u:(j + 1) * n_u]) @ m for j, m in enumerate(M)))
    return out


@dataclasses.dataclass(frozen=True)
class SectionStrains:
    """The strains of a beam with the section's frame (CasADi column vectors, each with the
    weights of its points or domains): the axial strain ``eps``, the twist ``kappa1`` and the
    curvatures ``kappa2`` (flapwise: its energy takes ``E I_flap``) and ``kappa3`` (lagwise,
    ``E I``):
    ``V = 1/2 sum(w_eps (EA eps^2)) + 1/2 sum(w_t GJ kappa1^2) + 1/2 sum(w_b (EI_flap kappa2^2 + EI_lag kappa3^2))``."""

    eps: ca.SX
    eps_weights: np.ndarray
    twist: ca.SX
    twist_weights: np.ndarray
    flap: ca.SX
    lag: ca.SX
    bending_weights: np.ndarray

    @classmethod
    def at_points(cls, u1p, u1pp, u2p, u2pp, u3p, u3pp, phi, phip, w) -> "SectionStrains":
        """The exact strains from the derivatives of the three fields and the section's angle
        ``phi`` (the twist with the pitch and pretwist) and its derivative at points of weights ``w``:
        the tangent ``t = p'/|p'|``, the curvature vector ``t x t' = p' x p'' / |p'|^2``, its
        components on the section's axes (:func:`section_axes`) and the twist ``phi' +
        reference_twist``."""
        pp = (1 + u1p, u2p, u3p)
        ppp = (u1pp, u2pp, u3pp)
        stretch2 = pp[0] ** 2 + pp[1] ** 2 + pp[2] ** 2
        norm = ca.sqrt(stretch2)
        t = [c / norm for c in pp]
        kb = [c / stretch2 for c in cross(pp, ppp)]
        d2, d3 = section_axes(t, phi)
        return cls(eps=norm - 1, eps_weights=w, twist=phip + reference_twist_rate(t, kb), twist_weights=w,
                   flap=dot(kb, d2), lag=dot(kb, d3), bending_weights=w)

    def energy(self, EA, GJ, EI_flap, EI_lag) -> ca.SX:
        return self._weighted(self.eps, self.twist, self.flap, self.lag, EA, GJ, EI_flap, EI_lag)

    def dissipation(self, x, xd, d_eps, d_K) -> ca.SX:
        """Kelvin-Voigt damping of these strains: ``d_eps`` of the axial strain's rate, ``d_K`` of
        the twist's and both curvatures' (as :meth:`CentrelineStrains.dissipation`)."""
        rates = [ca.jtimes(e, x, xd) for e in (self.eps, self.twist, self.flap, self.lag)]
        return self._weighted(*rates, d_eps, d_K, d_K, d_K)

    def _weighted(self, eps, twist, flap, lag, a, g, f, l):
        w = [v if isinstance(v, ca.SX) else ca.DM(v) for v in (self.eps_weights, self.twist_weights,
                                                                self.bending_weights)]
        return 0.5 * (a * ca.dot(w[0], eps**2) + g * ca.dot(w[1], twist**2)
                      + f * ca.dot(w[2], flap**2) + l * ca.dot(w[2], lag**2))


def cross(a, b) -> list:
    """``a x b`` of two lists of three components."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def smallest_rotation(t) -> tuple[list, list]:
    """``R e2`` and ``R e3`` of the smallest rotation ``R = I + [k]x + [k]x^2 / (1 + e1.t)``,
    ``k = e1 x t``, that takes the beam's axis ``e1`` to the unit tangent ``t`` (a list of three
    components in the beam's frame ``e1, e2, e3``)."""
    c = 1 + t[0]
    return ([-t[1], 1 - t[1] ** 2 / c, -t[1] * t[2] / c], [-t[2], -t[1] * t[2] / c, 1 - t[2] ** 2 / c])


def section_axes(t, psi) -> tuple[list, list]:
    """The section's axes ``d2 = cos(psi) R e2 + sin(psi) R e3``, ``d3 = -sin(psi) R e2 + cos(psi) R e3``
    (:func:`smallest_rotation`), ``psi`` the pitch, the pretwist and the twist at the point."""
    r2, r3 = smallest_rotation(t)
    c, s = ca.cos(psi), ca.sin(psi)
    return [c * a + s * b for a, b in zip(r2, r3)], [-s * a + c * b for a, b in zip(r2, r3)]


def reference_twist_rate(t, w):
    """The turn of the axes :func:`smallest_rotation` carries about the tangent ``t`` per unit of
    ``w = t x t_dot`` (``t_dot`` along the beam or in time): ``(R e2)_dot.(R e3) = -w_1 / (1 + t_1)``."""
    return -w[0] / (1 + t[0])


def reference_twist(a, b):
    """The turn of the axes :func:`smallest_rotation` carries about the tangent while it turns
    along the great circle from the unit tangent ``a`` to ``b`` (the integral of
    :func:`reference_twist_rate` there): ``-2 atan2(e1.(a x b), 1 + a_1 + b_1 + a.b)``."""
    return -2 * ca.atan2(a[1] * b[2] - a[2] * b[1], 1 + a[0] + b[0] + dot(a, b))
