"""Hermite cubic beam elements (bending) with linear bar elements (axial)."""

from __future__ import annotations

import numpy as np

from ..errors import bad_value
from .base import ShapeBasis, check_nodes, free_columns, linear_hats_sparse, local_matrix


#: Functions of the axial field.
AXIAL_KINDS = ("linear", "hermite")


def _hermite(s: np.ndarray, h: np.ndarray, d: int) -> np.ndarray:
    """Local Hermite functions (v_i, v'_i, v_j, v'_j) and their d-th x-derivatives."""
    one = np.ones_like(s)
    if d == 0:
        cols = [1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3), 3 * s**2 - 2 * s**3, h * (s**3 - s**2)]
    elif d == 1:
        cols = [(-6 * s + 6 * s**2) / h, 1 - 4 * s + 3 * s**2, (6 * s - 6 * s**2) / h, 3 * s**2 - 2 * s]
    elif d == 2:
        cols = [(-6 + 12 * s) / h**2, (-4 + 6 * s) / h, (6 - 12 * s) / h**2, (6 * s - 2) / h]
    elif d == 3:
        cols = [12 / h**3 * one, 6 / h**2 * one, -12 / h**3 * one, 6 / h**2 * one]
    else:
        cols = [0 * one] * 4
    return np.stack(cols, axis=1)


class HermiteFEM(ShapeBasis):
    """Cubic Hermite beam elements: DOFs ``(v_i, v'_i)`` per node; linear bar elements for ``w1``.

    With ``axial="hermite"`` the axial field is of Hermite cubics too (DOFs ``(u_i, u'_i)``,
    ``u`` fixed where ``v`` is): the centre line is then C1 in both components, as the exact
    model's curvature needs (the planar gradient-deficient ANCF cable element). The exact
    model chooses it by itself (:meth:`for_coupling`).

    Parameters
    ----------
    elements : int or array_like
        Number of equal elements, or the node coordinates ``0 = x_0 < ... < x_Ne = L``.
    length : float
        Beam length (needed when ``elements`` is a count).
    bc : str or pair
        End conditions. A fixed deflection removes ``v``, a fixed slope removes ``v'``.
    axial : {"linear", "hermite"}
        Functions of the axial field (default linear bar elements).

    Examples
    --------
    >>> b = HermiteFEM(10, length=1.0, bc="cantilever")
    >>> b.raw_dofs, b.n_transverse, b.n_axial
    (22, 20, 10)
    """

    name = "fem"
    degree = 3

    def __init__(self, elements, length: float | None = None, bc=("clamped", "free"), axial: str = "linear"):
        if axial not in AXIAL_KINDS:
            raise bad_value("axial", axial, f"one of {AXIAL_KINDS}")
        self.axial_kind = axial
        if np.ndim(elements) == 0:
            if not (isinstance(elements, (int, np.integer)) and not isinstance(elements, bool) and elements >= 1):
                raise bad_value("elements", elements, "an integer >= 1 or an array of node coordinates")
            if length is None:
                raise bad_value("length", length, "a number > 0 when elements is a count")
            elements = np.linspace(0.0, length, int(elements) + 1)
        nodes = np.asarray(elements, dtype=float)
        super().__init__(nodes[-1] if length is None else length, bc)
        self.nodes = check_nodes(nodes, self.length, 2, "elements")
        self.nodes.setflags(write=False)
        n = len(self.nodes)
        left, right = self.bc
        keep = np.ones(2 * n, dtype=bool)
        keep[0], keep[1] = not left.fixes_deflection, not left.fixes_slope
        keep[-2], keep[-1] = not right.fixes_deflection, not right.fixes_slope
        self._free = np.flatnonzero(keep)
        if self._free.size == 0:
            raise bad_value("elements", n - 1, "at least 2 elements between two clamped ends "
                            "(one element leaves no free DOF)")
        if axial == "linear":
            self._free_axial = free_columns(n, left.fixes_deflection, right.fixes_deflection)
        else:
            keep = np.ones(2 * n, dtype=bool)
            keep[0], keep[-2] = not left.fixes_deflection, not right.fixes_deflection
            self._free_axial = np.flatnonzero(keep)

    @property
    def breakpoints(self) -> np.ndarray:
        return self.nodes

    @property
    def raw_dofs(self) -> int:
        return 2 * len(self.nodes)

    @property
    def sample_points(self) -> np.ndarray:
        return self.nodes

    @property
    def transverse_labels(self) -> list[str]:
        return [("v[%d]" if k % 2 == 0 else "v'[%d]") % (k // 2) for k in self._free]

    @property
    def axial_labels(self) -> list[str]:
        if self.axial_kind == "linear":
            return [f"u[{i}]" for i in self._free_axial]
        return [("u[%d]" if k % 2 == 0 else "u'[%d]") % (k // 2) for k in self._free_axial]

    def for_coupling(self, coupling: str) -> "HermiteFEM":
        if coupling == "exact" and self.axial_kind == "linear":
            return HermiteFEM(self.nodes, self.length, self.bc, axial="hermite")
        return self

    def describe(self) -> str:
        return super().describe() + ("" if self.axial_kind == "linear" else ", Hermite axial")

    def transverse(self, x, d: int = 0) -> np.ndarray:
        return self.transverse_sparse(x, d).toarray()

    def axial(self, x, d: int = 0) -> np.ndarray:
        return self.axial_sparse(x, d).toarray()

    def _hermite_columns(self, x, d: int):
        """All Hermite functions (before boundary conditions) at ``x``, sparse."""
        x = self._check_x(x)
        nodes = self.nodes
        e = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, len(nodes) - 2)
        h = nodes[e + 1] - nodes[e]
        return local_matrix(2 * e, _hermite((x - nodes[e]) / h, h, d), 2 * len(nodes))

    def transverse_sparse(self, x, d: int = 0):
        return self._hermite_columns(x, d)[:, self._free]

    def axial_sparse(self, x, d: int = 0):
        if self.axial_kind == "hermite":
            return self._hermite_columns(x, d)[:, self._free_axial]
        return linear_hats_sparse(self.nodes, self._check_x(x), d)[:, self._free_axial]
