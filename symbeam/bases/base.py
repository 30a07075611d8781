"""The interface every shape basis implements, and what all of them share."""

from __future__ import annotations

import abc
from typing import ClassVar

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..bc import End, parse_bc
from ..errors import bad_value, real_number
from .strains import CentrelineStrains, SectionStrains, point_strains


class ShapeBasis(abc.ABC):
    """Discretisation of the transverse field ``w2 = Phi2(x) B`` and axial field ``w1 = Phi1(x) A``.

    A basis is immutable. It knows the beam length and the end conditions and
    gives its shape functions *after* the boundary conditions are applied: every
    column is a free generalised coordinate.

    A new basis implements :meth:`transverse`, :meth:`axial`, :attr:`breakpoints`
    and the two label lists; mass, stiffness, load vectors and quadrature come
    from here. A basis whose bending energy is not ``1/2 int EI (w2'')^2`` (as
    NS-PIM's smoothed curvature) overrides :meth:`bending_stiffness`.

    Attributes
    ----------
    name : str
        Registry name (``"nspim"``, ``"fem"``, ``"amm"``).
    degree : int or None
        Polynomial degree of the transverse functions on one cell between
        :attr:`breakpoints`; ``None`` for non-polynomial functions. Used to choose
        Gauss rules that integrate the energies exactly.

    Examples
    --------
    A basis of one function a field, ``x^2`` bending and ``x`` stretch (the Legendre basis of
    the user guide with ``n = 1``). Everything else comes from this class:

    >>> import numpy as np
    >>> class Quadratic(ShapeBasis):
    ...     name, degree = "quadratic", 2
    ...     breakpoints = property(lambda self: np.array([0.0, self.length]))
    ...     transverse_labels = property(lambda self: ["c0"])
    ...     axial_labels = property(lambda self: ["a0"])
    ...     raw_dofs = property(lambda self: 1)
    ...     def transverse(self, x, d=0):
    ...         x = self._check_x(x)
    ...         return np.stack([[x**2, 2 * x, 2 + 0 * x][d]], 1)
    ...     def axial(self, x, d=0):
    ...         x = self._check_x(x)
    ...         return np.stack([[x, 1 + 0 * x][d]], 1)
    >>> b = Quadratic(length=2.0)
    >>> b.bending_stiffness(EI=1.0)                  # int_0^2 (2)^2 dx
    array([[8.]])
    >>> b.coordinate_scales()                        # largest displacement of one unit: x = L
    array([2., 4.])
    """

    name: ClassVar[str]
    degree: ClassVar[int | None]

    def __init__(self, length: float, bc=("clamped", "free")):
        self.length = real_number(length, "length", 0.0, strict=True)
        self.bc: tuple[End, End] = parse_bc(bc)

    # --- what a basis implements -------------------------------------------------
    @property
    @abc.abstractmethod
    def breakpoints(self) -> np.ndarray:
        """Edges of the cells on which the shape functions are smooth."""

    @abc.abstractmethod
    def transverse(self, x, d: int = 0) -> np.ndarray:
        """``d``-th x-derivative of the transverse functions at ``x``: shape ``(len(x), n_transverse)``."""

    @abc.abstractmethod
    def axial(self, x, d: int = 0) -> np.ndarray:
        """``d``-th x-derivative of the axial functions at ``x``: shape ``(len(x), n_axial)``."""

    @property
    @abc.abstractmethod
    def transverse_labels(self) -> list[str]:
        """One label a transverse coordinate, e.g. ``"v[3]"``, ``"v'[3]"``, ``"mode 2"``."""

    @property
    @abc.abstractmethod
    def axial_labels(self) -> list[str]:
        """One label an axial coordinate."""

    @property
    @abc.abstractmethod
    def raw_dofs(self) -> int:
        """Transverse DOFs before boundary conditions (the paper's DOF count; modes for AMM)."""

    def transverse_sparse(self, x, d: int = 0) -> sp.csr_matrix:
        """:meth:`transverse` stored sparsely (a point sees only the functions that do not vanish
        there), so that memory grows with the points, not points x functions. This default
        evaluates the dense functions a block of points at a time; a local basis overrides it."""
        return _blocked(self.transverse, self._check_x(x), d, self.n_transverse)

    def axial_sparse(self, x, d: int = 0) -> sp.csr_matrix:
        """:meth:`axial` stored sparsely (see :meth:`transverse_sparse`)."""
        return _blocked(self.axial, self._check_x(x), d, self.n_axial)

    # --- shared ---------------------------------------------------------------------
    def for_coupling(self, coupling: str) -> "ShapeBasis":
        """The basis a model of ``coupling`` needs: this one, unless its functions cannot carry
        that model (:class:`~symbeam.bases.HermiteFEM` swaps its linear bar functions for Hermite
        cubics under ``"exact"``, whose curvature needs a C1 centre line)."""
        return self

    def centreline_strains(self, A, B, C=None) -> "CentrelineStrains":
        """Exact axial strain and curvature of the centre line ``p(x) = (x + u1, u2)``
        (``(x + u1, u2, u3)`` with the flapwise coordinates ``C``, ``u3 = Phi2 C``: the curvature is
        then the vector ``p' x p'' / |p'|^2``).

        With ``u1 = Phi1 A``, ``u2 = Phi2 B`` and ``p' = (1 + u1', u2')``:

        .. math:: \\varepsilon = |p'| - 1, \\qquad
                  \\kappa = \\frac{p'_x p''_y - p'_y p''_x}{|p'|^2}

        (``kappa`` is the material curvature: the rotation of the tangent per unit of
        reference length, ``d theta/dx`` with ``theta = atan2(p'_y, p'_x)``), sampled at Gauss
        points of every cell (:meth:`strain_quadrature`). This needs C1 functions in both fields
        with second derivatives; a basis without them (NS-PIM) overrides this method.

        Parameters
        ----------
        A, B : casadi.SX
            Axial and transverse coordinates (column vectors).
        C : casadi.SX, optional
            Flapwise coordinates (3-D), discretised by the transverse functions.

        Returns
        -------
        CentrelineStrains
            The strain energy of the exact model is
            ``1/2 EA sum(w_eps eps^2) + 1/2 EI sum(w_kappa kappa^2)``.
        """
        x, w, _ = self.strain_quadrature()
        u1p, u1pp = (ca.mtimes(sparse_dm(self.axial_sparse(x, d)), A) for d in (1, 2))
        u2p, u2pp = (ca.mtimes(sparse_dm(self.transverse_sparse(x, d)), B) for d in (1, 2))
        flap = [ca.mtimes(sparse_dm(self.transverse_sparse(x, d)), C) for d in (1, 2)] if C is not None else []
        return CentrelineStrains.at_points(u1p, u1pp, u2p, u2pp, w, *flap)

    # --- the twist field of a beam with the section's frame ------------------------------
    def twist_sparse(self, x, d: int = 0) -> sp.csr_matrix:
        """The twist's functions ``phi = Phi_t Phi`` (``C0``, ``phi(0) = 0`` at a clamped root):
        by default the axial ones, which have the same end conditions (and, for assumed modes,
        are the clamped-free shaft's torsional modes). A basis with its own overrides this,
        :attr:`twist_labels` and, if they are not the axial ones, :meth:`gram`'s ``"twist"``."""
        return self.axial_sparse(x, d)

    @property
    def twist_labels(self) -> list[str]:
        return [("phi" + s[1:] if s.startswith("u") else "twist " + s) for s in self.axial_labels]

    @property
    def n_twist(self) -> int:
        return len(self.twist_labels)

    def section_strains(self, A, B, C, Phi, pitch=0.0, pretwist=0.0) -> SectionStrains:
        """The exact strains of a beam with the section's frame (:class:`~symbeam.bases.strains.SectionStrains`)
        at the Gauss points of :meth:`centreline_strains`: its stretch and curvature vector, the
        latter's components on the section's axes turned by ``psi = pitch + pretwist x + phi``
        about the tangent, and the twist ``kappa1 = phi' - e1.(t x t') / (1 + e1.t)`` (``pitch``,
        ``pretwist`` numbers or symbols). A basis without second derivatives (NS-PIM) overrides it."""
        x, w, _ = self.strain_quadrature()
        at = lambda f, c, d: ca.mtimes(sparse_dm(f(x, d)), c)
        fields = [at(f, c, d) for f, c in ((self.axial_sparse, A), (self.transverse_sparse, B),
                                            (self.transverse_sparse, C)) for d in (1, 2)]
        psi = pitch + pretwist * ca.DM(x) + at(self.twist_sparse, Phi, 0)
        return SectionStrains.at_points(*fields, psi, at(self.twist_sparse, Phi, 1), w)

    def strain_cells(self):
        """The exact strain energy as a sum over the cells
        (:class:`~symbeam.bases.strains.StrainCells`), for the equations assembled from cells;
        ``None`` keeps it one expression. By default the strains of :meth:`centreline_strains`
        at its Gauss points, for a basis of local functions that does not override it."""
        if type(self).centreline_strains is not ShapeBasis.centreline_strains:
            return None
        xs, ws, _ = self.strain_quadrature()
        if 2 * self.transverse_sparse(xs).getnnz(axis=1).max() > self.n_transverse:
            return None                       # global functions: every one in every cell
        return point_strains(self, xs, ws, CentrelineStrains.at_points)

    def strain_quadrature(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gauss rule of :meth:`centreline_strains`: ``2p + 2`` exact for a polynomial basis of
        degree ``p`` (the small-deformation energies, of degree ``2p - 2``, exactly; the
        non-polynomial ones to the order of the rule); 10 points a cell otherwise."""
        return self.quadrature(2 * self.degree + 2 if self.degree is not None else 0)

    def curvature(self, x) -> np.ndarray:
        """Rows giving the small-deformation curvature ``w2''`` at the points ``x`` from the
        transverse coordinates (the bending strain of the linear models; the exact model's to
        first order). A basis with its own curvature (NS-PIM's smoothed one) overrides this."""
        return self.transverse(self._check_x(x), 2)

    def end_tangent(self, A, B, at: str = "right") -> tuple:
        """``p'`` at an end (``x = 0`` or ``L``): the direction an end moment turns."""
        xe = np.array([{"left": 0.0, "right": self.length}[at]])
        return (1 + ca.mtimes(sparse_dm(self.axial_sparse(xe, 1)), A),
                ca.mtimes(sparse_dm(self.transverse_sparse(xe, 1)), B))

    @property
    def n_transverse(self) -> int:
        return len(self.transverse_labels)

    @property
    def n_axial(self) -> int:
        return len(self.axial_labels)

    @property
    def sample_points(self) -> np.ndarray:
        """Where results are reported: the nodes, or 101 even points for a nodeless basis."""
        return np.linspace(0.0, self.length, 101)

    def describe(self) -> str:
        """A one-line summary: basis, DOF counts, end conditions."""
        return (f"{self.name}: {self.raw_dofs} raw DOFs, {self.n_transverse} transverse + "
                f"{self.n_axial} axial coordinates, bc {self.bc[0].value}-{self.bc[1].value}")

    def points_per_cell(self, degree: int) -> int:
        """Gauss points per cell that integrate a polynomial of ``degree`` exactly.

        A non-polynomial basis (``degree = None``) gets 10 points a cell at least: make its
        cells short enough for that (one per half wave, say).
        """
        return degree // 2 + 1 if self.degree is not None else max(10, degree // 2 + 1)

    def quadrature(self, degree: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gauss rule on every cell, exact for piecewise polynomials of ``degree``.

        Returns points, weights and the index of the cell of each point.
        """
        g, gw = np.polynomial.legendre.leggauss(self.points_per_cell(degree))
        a, b = self.breakpoints[:-1, None], self.breakpoints[1:, None]
        x = 0.5 * (a + b) + 0.5 * (b - a) * g
        w = 0.5 * (b - a) * gw
        cell = np.repeat(np.arange(len(a)), len(g))
        return x.ravel(), w.ravel(), cell

    def coordinate_scales(self) -> np.ndarray:
        """Largest displacement one unit of each coordinate gives anywhere on the beam:
        ``max_x |phi_i(x)|``, axial coordinates first, then transverse (1 for a nodal value,
        about ``0.15 h`` for a Hermite slope, 2 for a mode normalised to ``int phi^2 = L``).

        The integrators divide their absolute tolerance by it, so that ``atol`` is in metres
        of displacement (m/s for the rates) whatever the coordinates are.
        """
        a, b = self.breakpoints[:-1, None], self.breakpoints[1:, None]
        x = (a + (b - a) * np.linspace(0.0, 1.0, 33)).ravel()      # 33 even points a cell
        scales = np.concatenate([abs(f(x)).max(axis=0).toarray().ravel()
                                 for f in (self.axial_sparse, self.transverse_sparse)])
        return np.where(scales > 0, scales, 1.0)

    def gram(self, field: str, d: int = 0) -> np.ndarray:
        """``int Phi^(d)T Phi^(d) dx`` for ``field`` ``"transverse"``, ``"axial"`` or ``"twist"``."""
        fun = {"transverse": self.transverse_sparse, "axial": self.axial_sparse, "twist": self.twist_sparse}[field]
        p = self.degree if self.degree is not None else 0
        x, w, _ = self.quadrature(2 * p)
        phi = fun(x, d)
        return (phi.T @ phi.multiply(w[:, None])).toarray()

    def bending_stiffness(self, EI: float = 1.0) -> np.ndarray:
        """Stiffness of ``1/2 int EI (w2'')^2 dx``."""
        return EI * self.gram("transverse", 2)

    def axial_stiffness(self, ES: float = 1.0) -> np.ndarray:
        """Stiffness of ``1/2 int ES (w1')^2 dx``."""
        return ES * self.gram("axial", 1)

    def transverse_mass(self, rhoS: float = 1.0) -> np.ndarray:
        """Consistent mass ``int rho S Phi2^T Phi2 dx``."""
        return rhoS * self.gram("transverse", 0)

    def axial_mass(self, rhoS: float = 1.0) -> np.ndarray:
        return rhoS * self.gram("axial", 0)

    def uniform_load(self, q: float = 1.0) -> np.ndarray:
        """Generalised force of a uniform transverse load ``q`` (N/m)."""
        p = self.degree if self.degree is not None else 0
        x, w, _ = self.quadrature(p)
        return q * (self.transverse_sparse(x).T @ w)

    def point_load(self, x0: float, force: float = 1.0) -> np.ndarray:
        """Generalised force of a transverse point force at ``x0``."""
        self._check_x(x0, "x0")
        return force * self.transverse(np.array([x0]))[0]

    def end_moment(self, moment: float = 1.0, at: str = "right") -> np.ndarray:
        """Generalised force of a moment at an end: its work is ``M v'(end)``."""
        xe = {"left": 0.0, "right": self.length}.get(at)
        if xe is None:
            raise bad_value("at", at, "'left' or 'right'")
        return moment * self.transverse(np.array([xe]), 1)[0]

    def _check_x(self, x, name: str = "x") -> np.ndarray:
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if x.ndim != 1 or np.any(~np.isfinite(x)) or x.min() < -1e-12 * self.length \
                or x.max() > self.length * (1 + 1e-12):
            raise bad_value(name, x if x.size < 6 else f"array with range [{x.min()}, {x.max()}]",
                            f"points in [0, L] = [0, {self.length}]")
        return x

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.describe()}>"


def sparse_dm(a) -> ca.DM:
    """A numpy (or scipy.sparse) matrix as a CasADi DM that keeps only its non-zeros."""
    a = sp.csc_matrix(a)
    a.sum_duplicates()                   # sorted, as CasADi's compressed columns must be
    a.eliminate_zeros()
    return ca.DM(a)


# ------------------------------------------------------------------------------------
# Piecewise-linear functions on a node set, shared by NS-PIM (both fields) and by the
# axial bar elements of FEM.
#: Shortest cell accepted, as a fraction of the beam length.
MIN_CELL = 1e-9


def check_nodes(nodes, length: float | None, minimum: int, name: str = "nodes") -> np.ndarray:
    """Validate a node coordinate array (sorted, distinct, starting at 0)."""
    nodes = np.asarray(nodes, dtype=float)
    if nodes.ndim != 1 or nodes.size < minimum:
        raise bad_value(name, nodes.size if nodes.ndim == 1 else nodes.shape,
                        f"at least {minimum} nodes for these end conditions")
    if not np.all(np.isfinite(nodes)):
        raise bad_value(name, nodes, "finite coordinates")
    if np.any(np.diff(nodes) <= 0):
        raise bad_value(name, nodes, "strictly increasing coordinates (no duplicates, sorted)")
    if np.diff(nodes).min() < MIN_CELL * (nodes[-1] - nodes[0]):
        raise bad_value(name, nodes, f"cells at least {MIN_CELL:g} of the beam long (shorter ones make "
                                     "the stiffness overflow or singular)")
    if abs(nodes[0]) > 1e-12 * max(1.0, abs(nodes[-1])):
        raise bad_value(name, nodes, "a first node at x = 0")
    if length is not None and abs(nodes[-1] - length) > 1e-9 * length:
        raise bad_value(name, nodes, f"a last node at x = L = {length}")
    return nodes


#: Entries of the dense block in which :meth:`ShapeBasis.transverse_sparse` evaluates a basis.
BLOCK_ENTRIES = 1 << 20


def _blocked(fun, x: np.ndarray, d: int, n: int) -> sp.csr_matrix:
    rows = max(1, BLOCK_ENTRIES // max(n, 1))
    blocks = [sp.csr_matrix(fun(x[i:i + rows], d)) for i in range(0, len(x), rows)]
    return sp.vstack(blocks, format="csr") if blocks else sp.csr_matrix((0, n))


def local_matrix(cells: np.ndarray, values: np.ndarray, n: int) -> sp.csr_matrix:
    """``(len(cells), n)`` sparse matrix whose row ``k`` holds ``values[k]`` in the columns
    ``cells[k] + (0, 1, ..., m-1)`` (``values`` of shape ``(len(cells), m)``)."""
    m = values.shape[1]
    cols = cells[:, None] + np.arange(m)
    return sp.csr_matrix((values.ravel(), cols.ravel(), np.arange(0, values.size + 1, m)), shape=(len(cells), n))


def linear_hats_sparse(nodes: np.ndarray, x: np.ndarray, d: int) -> sp.csr_matrix:
    """Hat functions of ``nodes`` (``d = 0``) or their slopes (``d = 1``) at ``x``, sparse.

    A point on an interior node belongs to the cell on its right; x = L to the last cell.
    """
    n = len(nodes)
    cell = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, n - 2)
    h = nodes[cell + 1] - nodes[cell]
    if d == 0:
        s = (x - nodes[cell]) / h
        values = np.stack([1.0 - s, s], axis=1)
    elif d == 1:
        values = np.stack([-1.0 / h, 1.0 / h], axis=1)
    else:
        values = np.zeros((len(x), 2))
    return local_matrix(cell, values, n)


def linear_hats(nodes: np.ndarray, x: np.ndarray, d: int) -> np.ndarray:
    """:func:`linear_hats_sparse` as a dense array."""
    return linear_hats_sparse(nodes, x, d).toarray()


def free_columns(n: int, fixed_first: bool, fixed_last: bool) -> np.ndarray:
    keep = np.ones(n, dtype=bool)
    keep[0] = not fixed_first
    keep[-1] = keep[-1] and not fixed_last
    return np.flatnonzero(keep)

