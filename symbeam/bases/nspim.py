"""Node-based smoothed point interpolation (NS-PIM), rotation-free (MODEL.md 2.1)."""

from __future__ import annotations

import numpy as np

from ..bc import End
from ..errors import bad_value
from .base import ShapeBasis, check_nodes, free_columns, linear_hats_sparse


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
            if not (isinstance(nodes, (int, np.integer)) and nodes >= 3):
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
        ls = np.concatenate([[h[0] / 2], (h[:-1] + h[1:]) / 2, [h[-1] / 2]])
        B = (right_edge - left_edge) / ls[:, None]
        return B[:, self._free], ls

    def bending_stiffness(self, EI: float = 1.0) -> np.ndarray:
        B, ls = self.curvature_operator()
        return EI * B.T @ (ls[:, None] * B)
