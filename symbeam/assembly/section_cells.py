"""The exact strains of a beam with the section's frame cell by cell (:mod:`symbeam.model.section`),
for the equations assembled from cells (:mod:`symbeam.assembly.cells`).

As :class:`~symbeam.bases.strains.StrainCells` states the isotropic strains, :class:`SectionCells`
states the section's: cell ``j`` sees a few rows of sparse matrices applied to the axial, transverse,
flapwise and twist coordinates, and a function gives its
:class:`~symbeam.bases.strains.SectionStrains` from them, its data and the pitch and pretwist
(symbols of the parameters). :func:`section_cells` gives a basis's: NS-PIM's node frames
(:meth:`NSPIM.section_strains <symbeam.bases.NSPIM.section_strains>` cell by cell), or the strains at
each cell's Gauss points of a basis of local functions (:meth:`ShapeBasis.section_strains
<symbeam.bases.ShapeBasis.section_strains>`); ``None`` for global functions, whose strains stay one
expression.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..bases.base import ShapeBasis
from ..bases.nspim import NSPIM, turning_vector
from ..bases.strains import SectionStrains, StrainCells, cross, dot, point_strains, reference_twist


@dataclasses.dataclass(frozen=True)
class SectionCells(StrainCells):
    """:class:`~symbeam.bases.strains.StrainCells` with the twist: cell ``j`` sees also
    ``ut_j[k] = twist[k][twist_rows[j]] @ Phi``, and ``strains(ua_j, ub_j, data_j, uc_j, ut_j,
    pitch, pretwist)`` returns its :class:`~symbeam.bases.strains.SectionStrains`."""

    twist: list = ()
    twist_rows: list = ()


def section_cells(basis: ShapeBasis) -> SectionCells | None:
    """The :class:`SectionCells` of ``basis``, or ``None`` (its strains not in cells)."""
    if type(basis).section_strains is NSPIM.section_strains:
        return node_cells(basis)
    if type(basis).section_strains is not ShapeBasis.section_strains or basis.strain_cells() is None:
        return None
    xs, ws, _ = basis.strain_quadrature()
    cells = point_strains(basis, xs, ws, None)              # its rows of the fields' derivatives at the points
    return SectionCells(axial=cells.axial, transverse=cells.transverse, rows=cells.rows,
                        data=np.vstack([cells.data, np.stack([xs[r] for r in cells.rows], 1)]), strains=_at_points,
                        twist=[basis.twist_sparse(xs, d) for d in (0, 1)], twist_rows=cells.rows)


def _at_points(ua, ub, d, uc, ut, pitch, pretwist) -> SectionStrains:
    """A cell's strains of :meth:`SectionStrains.at_points <symbeam.bases.strains.SectionStrains.at_points>`,
    the curvature's components on the axes by :func:`_on_axes`: ``d`` the weights of its points,
    then the points."""
    k, slope = ut[0].numel(), (1 + ua[0], ub[0], uc[0])
    stretch2 = dot(slope, slope)
    norm = ca.sqrt(stretch2)
    flap, lag, rate = _on_axes([c / norm for c in slope], [c / stretch2 for c in cross(slope, (ua[1], ub[1], uc[1]))],
                               pitch + pretwist * d[k:] + ut[0])
    return SectionStrains(eps=norm - 1, eps_weights=d[:k], twist=ut[1] - rate, twist_weights=d[:k], flap=flap, lag=lag,
                          bending_weights=d[:k])


def _on_axes(t, kb, psi) -> tuple:
    """The components of ``kb``, normal to the unit tangent ``t``, on the section's axes turned by
    ``psi`` (:func:`~symbeam.bases.strains.section_axes`), and ``r = kb_1 / (1 + t_1)`` (the
    reference twist's rate is ``-r``): as ``kb.t = 0``, ``kb.(R e2) = kb_2 - t_2 r`` and
    ``kb.(R e3) = kb_3 - t_3 r``, without the rotation's other terms."""
    r = kb[0] / (1 + t[0])
    e2, e3 = kb[1] - t[1] * r, kb[2] - t[2] * r
    c, s = ca.cos(psi), ca.sin(psi)
    return c * e2 + s * e3, -s * e2 + c * e3, r


def node_cells(basis: NSPIM) -> SectionCells:
    """:meth:`NSPIM.section_strains <symbeam.bases.NSPIM.section_strains>` cell by cell: cell ``c``
    holds its bar strain, its twist and the bending at its left node (the last cell at its right
    node too), from the slopes of its left neighbour, its own and its right neighbour's (a row of
    zeros for a fixed end tangent, the cell's own at a free end) and the twist at its two nodes;
    its data ``(h, 1/l_s left, 1/l_s right or 0, x left, x right)``."""
    x = basis.nodes
    n, ls = len(x), basis.smoothing_lengths()
    mid = 0.5 * (x[:-1] + x[1:])
    slopes = lambda m: sp.vstack([m, sp.csr_matrix((1, m.shape[1]))], format="csr")        # row n - 1: 0
    fixed = n - 1
    left = [fixed if basis.bc[0].fixes_slope else 0] + list(range(n - 2))
    right = list(range(1, n - 1)) + [fixed if basis.bc[1].fixes_slope else n - 2]
    data = np.vstack([np.diff(x), 1 / ls[:-1], np.r_[np.zeros(n - 2), 1 / ls[-1]], x[:-1], x[1:]])
    return SectionCells(axial=[slopes(basis.axial_sparse(mid, 1))],
                        transverse=[slopes(basis.transverse_sparse(mid, 1))],
                        rows=[np.array(r) for r in zip(left, range(n - 1), right)], data=data, strains=_at_nodes,
                        twist=[sp.csr_matrix(basis.twist_sparse(x))],
                        twist_rows=[np.array([c, c + 1]) for c in range(n - 1)])


def _at_nodes(ua, ub, d, uc, ut, pitch, pretwist) -> SectionStrains:
    """A cell's share of :meth:`NSPIM.section_strains <symbeam.bases.NSPIM.section_strains>` (see
    :func:`node_cells`): the bending of each node with the weight ``1/l_s`` (``l_s kappa^2 =
    turn^2 / l_s``)."""
    t = [1 + ua[0], ub[0], uc[0]]
    norm = ca.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
    left, own, right = ([c[i] / norm[i] for c in t] for i in range(3))
    phi, psi = ut[0], pitch + pretwist * d[3:5] + ut[0]

    def node(a, b, angle):                # the bisector of the node's edge tangents, the turn's components on its axes
        z, xx, y = ca.vertsplit(turning_vector(a, b), 1)
        mid = [p + q for p, q in zip(a, b)]
        size = ca.sqrt(dot(mid, mid))
        mid = [c / size for c in mid]
        return (mid, *_on_axes(mid, (xx, y, z), angle)[:2])

    (b0, flap0, lag0), (b1, flap1, lag1) = node(left, own, psi[0]), node(own, right, psi[1])
    twist = (phi[1] - phi[0] + reference_twist(b0, own) + reference_twist(own, b1)) / d[0]
    return SectionStrains(eps=norm[1] - 1, eps_weights=d[0], twist=twist, twist_weights=d[0],
                          flap=ca.vertcat(flap0, flap1), lag=ca.vertcat(lag0, lag1), bending_weights=d[1:3])
