"""Node-based smoothed point interpolation (NS-PIM), rotation-free (the guide's model page, the bases)."""

from __future__ import annotations

import numpy as np
import scipy.sparse

from ..bc import End
from ..errors import bad_value
import casadi as ca

from .base import CentrelineStrains, ShapeBasis, check_nodes, free_columns, linear_hats_sparse, sparse_dm
from .strains import SectionStrains, StrainCells, dot, reference_twist, section_axes, tiled


class NSPIM(ShapeBasis):
    """Linear point interpolation on arbitrary nodes with node-based smoothed curvature.

    One DOF per node and field (the nodal deflection / axial displacement). The
    bending energy is ``1/2 sum_n EI l_s,n kappa_n^2`` with the smoothed curvature

    .. math:: \\kappa_n = \\frac{v'(\\text{right edge}) - v'(\\text{left edge})}{l_{s,n}}

    over the smoothing domain of node ``n`` (the nearer halves of its two cells).
    At a clamped or sliding end the slope of the outer edge is 0 (the zero-slope
    condition without a rotation DOF); at a free or simply supported end it is the
    slope of the adjacent cell, so that ``kappa`` and the moment vanish there.

    Parameters
    ----------
    nodes : int or array_like
        Number of evenly spaced nodes, or the node coordinates ``0 = x_1 < ... < x_N = L``.
    length : float
        Beam length (needed when ``nodes`` is a count; checked against the last node otherwise).
    bc : str or pair
        End conditions, e.g. ``"cantilever"`` or ``("clamped", "free")``.

    Examples
    --------
    >>> b = NSPIM(22, length=1.0, bc="cantilever")
    >>> b.raw_dofs, b.n_transverse
    (22, 21)
    """

    name = "nspim"
    degree = 1

    def __init__(self, nodes, length: float | None = None, bc=("clamped", "free")):
        if np.ndim(nodes) == 0:
            if not (isinstance(nodes, (int, np.integer)) and not isinstance(nodes, bool) and nodes >= 3):
                raise bad_value("nodes", nodes, "an integer >= 3 or an array of node coordinates")
            if length is None:
                raise bad_value("length", length, "a number > 0 when nodes is a count")
            nodes = np.linspace(0.0, length, int(nodes))
        nodes = np.asarray(nodes, dtype=float)
        super().__init__(nodes[-1] if length is None else length, bc)
        self.nodes = check_nodes(nodes, self.length, 3)
        self.nodes.setflags(write=False)
        left, right = self.bc
        self._free = free_columns(len(nodes), left.fixes_deflection, right.fixes_deflection)
        self._free_axial = free_columns(len(nodes), left.fixes_deflection, right.fixes_deflection)

    @property
    def breakpoints(self) -> np.ndarray:
        return self.nodes

    @property
    def raw_dofs(self) -> int:
        return len(self.nodes)

    @property
    def sample_points(self) -> np.ndarray:
        return self.nodes

    @property
    def transverse_labels(self) -> list[str]:
        return [f"v[{i}]" for i in self._free]

    @property
    def axial_labels(self) -> list[str]:
        return [f"u[{i}]" for i in self._free_axial]

    def transverse(self, x, d: int = 0) -> np.ndarray:
        return self.transverse_sparse(x, d).toarray()

    def axial(self, x, d: int = 0) -> np.ndarray:
        return self.axial_sparse(x, d).toarray()

    def transverse_sparse(self, x, d: int = 0):
        if d >= 2:
            raise bad_value("d", d, "0 or 1: NS-PIM functions are piecewise linear; its curvature is "
                            "the smoothed one of bending_stiffness()/curvature_operator()")
        return linear_hats_sparse(self.nodes, self._check_x(x), d)[:, self._free]

    def axial_sparse(self, x, d: int = 0):
        return linear_hats_sparse(self.nodes, self._check_x(x), d)[:, self._free_axial]

    def centreline_strains(self, A, B, C=None) -> CentrelineStrains:
        """The exact model's strains on NS-PIM's linear pieces, curvature smoothed node by node.

        Each cell ``c`` is a straight piece of the centre line with the tangent
        ``t_c = (l_c + du_c, dv_c) / l_c`` (``du_c``, ``dv_c`` the differences of its nodal
        values): its axial strain ``eps_c = |t_c| - 1`` is exact (the unsmoothed bar energy of
        the bar energy of the guide's model page, weight ``l_c``). The curvature is smoothed over each node's smoothing
        domain ``Omega_n`` as in the linear method, but applied to the exact material
        curvature ``kappa = d theta/dx``, ``theta`` the tangent angle. By the divergence
        theorem, as for the smoothed strains of G. R. Liu's S-PIM (Liu & Zhang, *Smoothed
        Point Interpolation Methods*, World Scientific 2013),

        .. math:: \\bar\\kappa_n = \\frac{1}{l_{s,n}} \\int_{\\Omega_n} \\kappa\\,dx
                  = \\frac{\\theta(\\text{right edge}) - \\theta(\\text{left edge})}{l_{s,n}},

        the turning angle of the tangent across the node, ``atan2(t_L x t_R, t_L . t_R)`` (no
        branch cut below half a turn per node; the same measure as the discrete curvature of
        discrete elastic rods). The edge tangents are the cells' and, at the beam ends, those of
        :meth:`curvature_operator`: the fixed direction ``(1, 0)`` of a clamped or sliding end
        (zero slope), the adjacent cell's at a free or simply supported end (zero moment). At
        small deformation ``theta ~ v'`` and this is the linear NS-PIM curvature ``B_n``.

        With the flapwise coordinates ``C`` the pieces are straight in space and the turn is the
        vector of :func:`turning_vector`: the angle between the tangents along their normal
        (in the plane, the signed angle above).
        """
        x = self.nodes
        n, h = len(x), np.diff(x)
        # nodal differences of each cell
        D = scipy.sparse.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n), format="csc")
        fields = ((self._free_axial, A), (self._free, B)) + (((self._free, C),) if C is not None else ())
        du, *dv = (ca.mtimes(sparse_dm(D[:, free]), c) for free, c in fields)
        t = [1 + du / h] + [d / h for d in dv]
        eps = ca.sqrt(sum(c**2 for c in t)) - 1
        fixed = lambda end: self.bc[end].fixes_slope
        left = [ca.vertcat((1 if i == 0 else 0) if fixed(0) else c[0], c) for i, c in enumerate(t)]
        right = [ca.vertcat(c, (1 if i == 0 else 0) if fixed(1) else c[-1]) for i, c in enumerate(t)]
        ls = self.smoothing_lengths()
        if C is None:
            turn = _turning_angle(left[0], left[1], right[0], right[1])
            return CentrelineStrains(eps=eps, eps_weights=h, kappa=turn / ls, kappa_weights=ls)
        turn = turning_vector(left, right)
        return CentrelineStrains(eps=eps, eps_weights=h, kappa=turn / ca.DM(np.tile(ls, 3)), kappa_weights=np.tile(ls, 3))

    def section_strains(self, A, B, C, Phi, pitch=0.0, pretwist=0.0) -> SectionStrains:
        """The exact strains with the section's frame on NS-PIM's straight pieces.

        Each node ``n`` carries the section's axes (:func:`~symbeam.bases.strains.section_axes`)
        on the tangent ``b_n`` halfway between its edge tangents (those of
        :meth:`centreline_strains`) turned by ``psi_n = pitch + pretwist x_n + phi_n``; its
        curvatures are the components of its turning vector on them over ``l_s,n``. Each cell's
        twist is ``(phi_{n+1} - phi_n + r(b_n, t_c) + r(t_c, b_{n+1})) / h_c``, ``r`` the
        :func:`~symbeam.bases.strains.reference_twist` of the axes carried from one tangent to the
        next (weight ``h_c``), so that a straight beam's twist is ``phi'`` and a beam bent in one
        plane has none."""
        x = self.nodes
        n, h = len(x), np.diff(x)
        D = scipy.sparse.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n), format="csc")
        du, dv, dw = (ca.mtimes(sparse_dm(D[:, free]), c) for free, c in
                      ((self._free_axial, A), (self._free, B), (self._free, C)))
        t = [1 + du / h, dv / h, dw / h]
        norm = ca.sqrt(sum(c**2 for c in t))
        unit = [c / norm for c in t]
        fixed = lambda end: self.bc[end].fixes_slope
        left = [ca.vertcat((1 if i == 0 else 0) if fixed(0) else c[0], c) for i, c in enumerate(unit)]
        right = [ca.vertcat(c, (1 if i == 0 else 0) if fixed(1) else c[-1]) for i, c in enumerate(unit)]
        mid = [a + b for a, b in zip(left, right)]
        size = ca.sqrt(sum(c**2 for c in mid))
        mid = [c / size for c in mid]
        z, xx, y = ca.vertsplit(turning_vector(left, right), n)
        ls = self.smoothing_lengths()
        phi = ca.mtimes(sparse_dm(self.twist_sparse(x)), Phi)
        d2, d3 = section_axes(mid, pitch + pretwist * ca.DM(x) + phi)
        turn = [xx, y, z]
        twist = (ca.mtimes(sparse_dm(D), phi) + reference_twist([c[:-1] for c in mid], unit)
                 + reference_twist(unit, [c[1:] for c in mid])) / h
        return SectionStrains(eps=norm - 1, eps_weights=h, twist=twist, twist_weights=h,
                              flap=dot(turn, d2) / ca.DM(ls), lag=dot(turn, d3) / ca.DM(ls), bending_weights=ls)

    def strain_cells(self) -> StrainCells:
        """:meth:`centreline_strains` cell by cell: cell ``c`` holds its bar strain and the
        turning angle at its left node (the last cell also at its right node), from the slopes
        ``(du, dv) / h`` of its neighbours and its own; a fixed end tangent ``(1, 0)`` is a
        zero row of slopes, a free end's is the cell's own (no turning)."""
        n, h = len(self.nodes), np.diff(self.nodes)
        D = scipy.sparse.diags([-1 / h, 1 / h], [0, 1], shape=(n - 1, n))
        slopes = scipy.sparse.vstack([D, scipy.sparse.csr_matrix((1, n))], format="csr")   # row n - 1: zero
        fixed = n - 1
        left = [fixed if self.bc[0].fixes_slope else 0] + list(range(n - 2))
        right = list(range(n - 2)) + [fixed if self.bc[1].fixes_slope else n - 2]
        ls = self.smoothing_lengths()
        data = np.vstack([h, 1 / ls[:-1], np.r_[np.zeros(n - 2), 1 / ls[-1]]])
        return StrainCells(axial=[slopes[:, self._free_axial]], transverse=[slopes[:, self._free]],
                           rows=[np.array(r) for r in zip(left, range(n - 1), right)], data=data, strains=_cell_strains)

    def smoothing_lengths(self) -> np.ndarray:
        """``l_s,n``: each node's smoothing domain, the nearer halves of its cells."""
        h = np.diff(self.nodes)
        return np.concatenate([[h[0] / 2], (h[:-1] + h[1:]) / 2, [h[-1] / 2]])

    def curvature_operator(self) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``B_n`` giving the smoothed curvatures from the free DOFs, and the lengths ``l_s,n``."""
        x = self.nodes
        n = len(x)
        h = np.diff(x)
        slope = np.zeros((n - 1, n))            # slope of each cell from all nodal values
        slope[np.arange(n - 1), np.arange(n - 1)] = -1.0 / h
        slope[np.arange(n - 1), np.arange(1, n)] = 1.0 / h
        left_edge = np.vstack([np.zeros(n) if self.bc[0].fixes_slope else slope[0], slope])
        right_edge = np.vstack([slope, np.zeros(n) if self.bc[1].fixes_slope else slope[-1]])
        ls = self.smoothing_lengths()
        B = (right_edge - left_edge) / ls[:, None]
        return B[:, self._free], ls

    def curvature(self, x) -> np.ndarray:
        """The smoothed curvature of the node whose smoothing domain holds each point ``x``
        (piecewise constant: NS-PIM's bending strain)."""
        x = self._check_x(x)
        mid = 0.5 * (self.nodes[:-1] + self.nodes[1:])      # the edges of the smoothing domains
        return self.curvature_operator()[0][np.searchsorted(mid, x, side="right")]

    def bending_stiffness(self, EI: float = 1.0) -> np.ndarray:
        B, ls = self.curvature_operator()
        return EI * B.T @ (ls[:, None] * B)


def _cell_strains(ua, ub, d, uc=None) -> CentrelineStrains:
    """A cell's share of :meth:`NSPIM.centreline_strains`: ``ua``, ``ub`` (and ``uc``, the
    flapwise field's, in 3-D) the slopes of the left neighbour, the cell and the right
    neighbour; ``d = (h, 1/l_s left, 1/l_s right or 0)``. Its bar strain (weight ``h``) and the
    turning angles at its left and right nodes (weights ``1/l_s``: ``l_s kappa^2 = turn^2 /
    l_s``, and so for their rates); in 3-D the turning vectors (:func:`turning_vector`), the
    components of each node's with its weight."""
    tx, ty = 1 + ua[0], ub[0]
    if uc is None:
        turn = lambda i, k: _turning_angle(tx[i], ty[i], tx[k], ty[k])
        eps = ca.sqrt(tx[1] ** 2 + ty[1] ** 2) - 1
        return CentrelineStrains(eps=eps, eps_weights=d[0], kappa=ca.vertcat(turn(0, 1), turn(1, 2)),
                                 kappa_weights=d[1:3])
    t = (tx, ty, uc[0])
    eps = ca.sqrt(tx[1] ** 2 + ty[1] ** 2 + t[2][1] ** 2) - 1
    turn = lambda i, k: turning_vector([c[i] for c in t], [c[k] for c in t])
    return CentrelineStrains(eps=eps, eps_weights=d[0], kappa=ca.vertcat(turn(0, 1), turn(1, 2)),
                             kappa_weights=ca.vertcat(tiled(d[1], 3), tiled(d[2], 3)))


def turning_vector(l, r):
    """The turn from tangent ``l`` to tangent ``r`` in space, as a vector along their normal.

    ``l`` and ``r`` are lists of their three components. The turn is ``phi n``, ``n`` the unit
    normal ``l x r / |l x r|`` and ``phi`` the angle ``atan2(|l x r|, l.r)``; its components ``z,
    x, y`` are stacked. In the plane (``l_z = r_z = 0``) its ``z`` component is the signed angle of
    :func:`_turning_angle` and the others vanish.

    ``phi / |l x r|`` is an even function of ``|l x r|``, smooth where the tangents are parallel
    (``1 / l.r`` there); ``|l x r|`` is kept from 0 by ``1e-300`` inside its root, so that the value
    and every derivative the equations take are finite for a straight beam (there the gradient of
    ``|l x r|^2`` vanishes, and with it what the floor changes).
    """
    (lx, ly, lz), (rx, ry, rz) = l, r
    cross = (lx * ry - ly * rx, ly * rz - lz * ry, lz * rx - lx * rz)
    dot = lx * rx + ly * ry + lz * rz
    s = ca.sqrt(ca.fmax(sum(c**2 for c in cross), 1e-300))
    factor = ca.atan2(s, dot) / s
    return ca.vertcat(*[c * factor for c in cross])


def _turning_angle(lx, ly, rx, ry):
    """The angle from tangent ``l`` to tangent ``r``, ``atan2(l x r, l . r)``."""
    return ca.atan2(lx * ry - ly * rx, lx * rx + ly * ry)
