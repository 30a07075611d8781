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
class StrainCells:
    """``V = sum_j strains(ua_j, ub_j, data_j).energy(EA, EI)``.

    ``ua_j[k] = axial[k][rows[j]] @ A`` and ``ub_j[k] = transverse[k][rows[j]] @ B`` (CasADi
    column vectors, as many rows a cell in every cell), ``data_j = data[:, j]``; ``strains``
    returns the cell's :class:`~symbeam.bases.base.CentrelineStrains`."""

    axial: list[sp.csr_matrix]
    transverse: list[sp.csr_matrix]
    rows: list[np.ndarray]
    data: np.ndarray
    strains: Callable

    @property
    def n_rows(self) -> int:
        return len(self.rows[0])

    def energy(self, ua, ub, data, EA, EI):
        """The strain energy of one cell."""
        return self.strains(ua, ub, data).energy(EA, EI)


def point_strains(basis, xs: np.ndarray, ws: np.ndarray, at_points) -> StrainCells:
    """The exact strains at points ``xs`` (weights ``ws``), listed cell by cell, from the first
    and second derivatives of both fields there (``at_points``:
    :meth:`CentrelineStrains.at_points <symbeam.bases.base.CentrelineStrains.at_points>`)."""
    n_cells = len(basis.breakpoints) - 1
    k = len(xs) // n_cells
    rows = [np.arange(j * k, (j + 1) * k) for j in range(n_cells)]
    return StrainCells(axial=[basis.axial_sparse(xs, d) for d in (1, 2)],
                       transverse=[basis.transverse_sparse(xs, d) for d in (1, 2)], rows=rows,
                       data=np.stack([ws[r] for r in rows], 1),
                       strains=lambda ua, ub, w: at_points(ua[0], ua[1], ub[0], ub[1], w))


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
