"""A basis of a few free-vibration modes of another basis (modal reduction, Rayleigh-Ritz)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.linalg as sla

from ..errors import bad_value
from .base import CentrelineStrains, ShapeBasis


def _count(value, name: str, top: int, minimum: int) -> int:
    if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool) and minimum <= value <= top):
        raise bad_value(name, value, f"an integer in {minimum}..{top} (the parent's coordinates)")
    return int(value)


def _modes(K: np.ndarray, M: np.ndarray, count: int) -> np.ndarray:
    """The ``count`` lowest mass-normalised eigenvectors of ``K phi = omega^2 M phi``."""
    if count == 0:
        return np.zeros((K.shape[0], 0))
    _, phi = sla.eigh(K, M, subset_by_index=[0, count - 1])
    return phi


def tip_motion(basis: ShapeBasis, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """The rows ``s = Phi2(L) + d_t Phi2'(L)`` and ``r = Phi2'(L)`` of ``basis``: how its bending
    coordinates move a tip body's centre (``d_t`` beyond the end) and turn it, at rest."""
    end = np.array([basis.length])
    r = basis.transverse(end, 1)[0]
    return basis.transverse(end)[0] + offset * r, r


def tip_mass(tip, a: ShapeBasis, b: ShapeBasis) -> np.ndarray:
    """The tip body's mass at rest between the bending coordinates of ``a`` and ``b``,
    ``m_t s_a^T s_b + J_t r_a^T r_b`` (``tip = (m_t, J_t, d_t)`` over ``rho S``, see
    :class:`ProjectedBasis`; zero without one)."""
    if tip is None:
        return np.zeros((a.n_transverse, b.n_transverse))
    m, J, d = tip
    (sa, ra), (sb, rb) = tip_motion(a, d), tip_motion(b, d)
    return m * np.outer(sa, sb) + J * np.outer(ra, rb)


class ProjectedBasis(ShapeBasis):
    """The lowest free-vibration modes of a parent basis, as a basis of their own.

    Every function is a fixed linear combination of the parent's, ``Phi2 = Phi2_parent V``
    and ``Phi1 = Phi1_parent U``, with the columns of ``V`` (``U``) the mass-normalised
    generalised eigenvectors of the parent's bending (axial) stiffness and mass,

    .. math:: K_\\text{parent} v_i = \\omega_i^2 M_\\text{parent} v_i,
              \\qquad v_i^T M_\\text{parent} v_j = \\delta_{ij}

    (for ``rho S = EI = ES = 1``: the modes of a uniform beam do not depend on its
    constants). The breakpoints and the polynomial degree are the parent's, so the
    quadratures of the energies stay exact, and the bending stiffness is
    ``V^T K_parent V``, so a parent with its own bending energy (NS-PIM's smoothed
    curvature) keeps it. A :class:`~symbeam.model.hub_beam.HubBeamModel` on this basis is the
    Rayleigh-Ritz reduction of the parent's model: the generic Lagrange derivation gives
    its (nonlinear, foreshortening-coupled) equations; nothing is derived by hand.

    Parameters
    ----------
    parent : ShapeBasis
    transverse_modes : int
        Bending modes kept (``1 .. parent.n_transverse``).
    axial_modes : int
        Axial modes kept (``0 .. parent.n_axial``); ``0`` makes the beam inextensible
        apart from the foreshortening.
    hub_inertia : float or None
        ``None``: the modes of the beam with the parent's end conditions (clamped to a fixed
        hub). A number ``J_h / (rho S)`` (m^3): the bending modes of the beam on a hub of
        that rotary inertia turning freely about its axis (the hub-coupled modes of the
        system at rest, whose deformation parts then span the subspace). A Rayleigh-Ritz
        model on those reproduces the parent model's first ``transverse_modes`` hub-coupled
        frequencies exactly.
    hub_radius : float
        Hub radius ``a`` (m), used with ``hub_inertia``.
    tip : (float, float, float), optional
        A tip body carried by the modes: ``(m_t / (rho S), J_t / (rho S), d_t)``, its mass (m) and
        rotary inertia about its centre (m^3) over the beam's mass per length and the offset of
        its centre along the end tangent (m). The modes are then those of the beam with the
        body, which adds ``m_t s^T s + J_t r^T r`` to the bending mass (``s = Phi2(L) + d_t
        Phi2'(L)`` moves its centre, ``r = Phi2'(L)`` turns it) and, on a free hub,
        ``m_t R s + J_t r`` to the hub coupling and ``m_t R^2 + J_t`` to the hub
        (``R = a + L + d_t``): the Rayleigh-Ritz model of a beam with that body keeps its first
        frequencies exactly. Without it the modes of the bare beam would stand for a loaded
        one, whose first mode bends with a larger end slope.
    foreshortening : bool
        Add to the axial functions the foreshortening shapes of the kept bending modes,
        ``-1/2 int_0^x phi_i' phi_j'`` (``i <= j``), projected onto the parent's axial
        functions (the quadratic shapes that modal derivatives add to a reduction of a
        geometrically nonlinear structure, Idelsohn & Cardona 1985). Under exact kinematics the
        axial field must carry the foreshortening of the bending modes; the bar's own lowest
        modes cannot (their strain vanishes at the free end), and the reduced beam would lock.
        :meth:`for_coupling` turns it on for ``"exact"``.

    Examples
    --------
    >>> from symbeam.bases import NSPIM
    >>> b = ProjectedBasis(NSPIM(11, 8.0), transverse_modes=3, axial_modes=1)
    >>> b.n_transverse, b.n_axial
    (3, 1)
    """

    name = "projected"

    def __init__(self, parent: ShapeBasis, transverse_modes: int = 4, axial_modes: int = 1,
                 hub_inertia: float | None = None, hub_radius: float = 0.0, foreshortening: bool = False,
                 tip: tuple[float, float, float] | None = None):
        if not isinstance(parent, ShapeBasis):
            raise bad_value("parent", parent, "a ShapeBasis")
        super().__init__(parent.length, parent.bc)
        self.parent = parent
        k = _count(transverse_modes, "transverse_modes", parent.n_transverse, 1)
        m = _count(axial_modes, "axial_modes", parent.n_axial, 0)
        if hub_inertia is not None and not (np.isfinite(hub_inertia) and hub_inertia >= 0):
            raise bad_value("hub_inertia", hub_inertia, "None or a finite J_h / (rho S) >= 0 (m^3)")
        if not np.isfinite(hub_radius) or hub_radius < 0:
            raise bad_value("hub_radius", hub_radius, "a finite number >= 0 (m)")
        if tip is not None and not (len(tip) == 3 and all(np.isfinite(v) for v in tip) and min(tip[:2]) >= 0):
            raise bad_value("tip", tip, "None or (m_t / (rho S) >= 0, J_t / (rho S) >= 0, d_t), finite")
        self.hub_inertia, self.hub_radius = hub_inertia, float(hub_radius)
        self.tip = tuple(float(v) for v in tip) if tip is not None and any(tip[:2]) else None
        self._counts = (k, m)
        self.degree = parent.degree
        dJ, dc, dM = self._tip_terms()
        Kb, Mb = parent.bending_stiffness(1.0), parent.transverse_mass(1.0) + dM
        if hub_inertia is None:
            V = _modes(Kb, Mb, k)
        else:
            V = self._hub_coupled_modes(Kb, Mb, k, dJ, dc)
        self.V = V
        self.U = _modes(parent.axial_stiffness(1.0), parent.axial_mass(1.0), m)
        self.foreshortening = bool(foreshortening)
        if self.foreshortening:
            self.U = self._with_foreshortening(self.U, V)
        for phi in (self.V, self.U):             # sign: tip deflection / stretch >= 0
            if phi.size:
                end = (parent.transverse if phi is self.V else parent.axial)(np.array([self.length])) @ phi
                phi *= np.where(end[0] < 0, -1.0, 1.0)
            phi.setflags(write=False)

    def _hub_coupled_modes(self, Kb: np.ndarray, Mb: np.ndarray, k: int, dJ: float, dc: np.ndarray) -> np.ndarray:
        """Deformation parts of the ``k`` lowest flexible modes with the hub angle free.

        At rest the linearised system in ``(theta, B)`` has the mass
        ``[[J, c^T], [c, M]]`` with ``J = J_h/(rho S) + int (a + x)^2`` and
        ``c = int (a + x) Phi2^T``, and the stiffness ``diag(0, K)``; ``dJ``, ``dc`` and (in ``Mb``)
        the tip body's shares of them (:meth:`_tip_terms`). The deformation parts are made
        mass-orthonormal (they span the same subspace).
        """
        p = self.parent
        x, w, _ = p.quadrature((p.degree or 0) + 2)
        r = self.hub_radius + x
        c = (w * r) @ p.transverse(x) + dc
        J = self.hub_inertia + float(w @ r**2) + dJ
        n = Kb.shape[0]
        M = np.block([[np.array([[J]]), c[None, :]], [c[:, None], Mb]])
        K = np.zeros((n + 1, n + 1))
        K[1:, 1:] = Kb
        _, phi = sla.eigh(K, M, subset_by_index=[1, k])        # skip the rigid rotation
        V = phi[1:]
        # mass-orthonormal basis of span(V): V L^-T with V^T M V = L L^T
        L = np.linalg.cholesky(V.T @ Mb @ V)
        return np.linalg.solve(L, V.T).T

    def _tip_terms(self) -> tuple[float, np.ndarray, np.ndarray]:
        """What the tip body adds at rest (over ``rho S``): to the hub's inertia, to the hub
        coupling of the bending coordinates and to their mass (see ``tip``)."""
        n = self.parent.n_transverse
        if self.tip is None:
            return 0.0, np.zeros(n), np.zeros((n, n))
        m, J, d = self.tip
        s, r = tip_motion(self.parent, d)
        R = self.hub_radius + self.length + d
        return m * R**2 + J, m * R * s + J * r, tip_mass(self.tip, self.parent, self.parent)

    def _with_foreshortening(self, U: np.ndarray, V: np.ndarray) -> np.ndarray:
        """``U`` and the foreshortening shapes of the modes ``V``, mass-orthonormal."""
        p = self.parent
        edges = p.breakpoints
        deg = 2 * p.degree if p.degree is not None else 0
        g, gw = np.polynomial.legendre.leggauss(p.points_per_cell(deg))
        pairs = [(i, j) for i in range(V.shape[1]) for j in range(i, V.shape[1])]

        def integrals(a, b):                      # int_a^b phi_i' phi_j' for every pair
            xs = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * g
            S = (p.transverse(xs.ravel(), 1) @ V).reshape(len(a), len(g), -1)
            ws = 0.5 * (b - a)[:, None] * gw
            return np.stack([(ws * S[:, :, i] * S[:, :, j]).sum(axis=1) for i, j in pairs], axis=1)

        x, w, cell = p.quadrature(deg + 2)
        before = np.vstack([np.zeros(len(pairs)), np.cumsum(integrals(edges[:-1], edges[1:]), axis=0)])
        shapes = -0.5 * (before[cell] + integrals(edges[cell], x))      # (points, pairs)
        Ma = p.axial_mass(1.0)
        C = np.linalg.solve(Ma, p.axial(x).T @ (w[:, None] * shapes))    # L2 projection
        Q = np.hstack([U, C])
        lam, R = np.linalg.eigh(Q.T @ Ma @ Q)
        keep = lam > 1e-10 * lam.max()                                   # drop dependent shapes
        return Q @ R[:, keep] / np.sqrt(lam[keep])

    # --- the interface ------------------------------------------------------------
    @property
    def breakpoints(self) -> np.ndarray:
        return self.parent.breakpoints

    @property
    def raw_dofs(self) -> int:
        return self.V.shape[1]

    @property
    def sample_points(self) -> np.ndarray:
        return self.parent.sample_points

    @property
    def transverse_labels(self) -> list[str]:
        return [f"mode {i + 1}" for i in range(self.V.shape[1])]

    @property
    def axial_labels(self) -> list[str]:
        name = "axial function" if self.foreshortening else "axial mode"
        return [f"{name} {i + 1}" for i in range(self.U.shape[1])]

    def transverse(self, x, d: int = 0) -> np.ndarray:
        return self.parent.transverse(x, d) @ self.V

    def axial(self, x, d: int = 0) -> np.ndarray:
        return self.parent.axial(x, d) @ self.U

    def curvature(self, x) -> np.ndarray:
        return self.parent.curvature(x) @ self.V

    def gram(self, field: str, d: int = 0) -> np.ndarray:
        P = {"transverse": self.V, "axial": self.U, "twist": self.U}[field]
        return P.T @ self.parent.gram(field, d) @ P

    def bending_stiffness(self, EI: float = 1.0) -> np.ndarray:
        return self.V.T @ self.parent.bending_stiffness(EI) @ self.V

    def axial_stiffness(self, ES: float = 1.0) -> np.ndarray:
        return self.U.T @ self.parent.axial_stiffness(ES) @ self.U

    def centreline_strains(self, A, B, C=None) -> CentrelineStrains:
        """The parent's exact strains at the parent coordinates ``U A``, ``V B`` (and ``V C``)."""
        V = ca.DM(self.V)
        return self.parent.centreline_strains(ca.mtimes(ca.DM(self.U), A), ca.mtimes(V, B),
                                              None if C is None else ca.mtimes(V, C))

    def section_strains(self, A, B, C, Phi, pitch=0.0, pretwist=0.0):
        """The parent's strains with the section's frame at ``U A``, ``V B``, ``V C``, ``U Phi``."""
        U, V = ca.DM(self.U), ca.DM(self.V)
        return self.parent.section_strains(ca.mtimes(U, A), ca.mtimes(V, B), ca.mtimes(V, C), ca.mtimes(U, Phi),
                                           pitch, pretwist)

    def for_coupling(self, coupling: str) -> "ProjectedBasis":
        parent = self.parent.for_coupling(coupling)
        foreshortening = self.foreshortening or coupling == "exact"
        if parent is self.parent and foreshortening == self.foreshortening:
            return self
        return ProjectedBasis(parent, *self._counts, hub_inertia=self.hub_inertia, hub_radius=self.hub_radius,
                              foreshortening=foreshortening, tip=self.tip)

    def describe(self) -> str:
        hub = "clamped modes" if self.hub_inertia is None else \
            f"free-hub modes (J_h/rho S = {self.hub_inertia:.4g} m^3)"
        if self.tip is not None:
            hub += " with the tip body (m_t, J_t / rho S = {:.4g} m, {:.4g} m^3, d_t = {:.4g} m)".format(*self.tip)
        return (f"projected: {self.V.shape[1]} bending + {self.U.shape[1]} axial {hub} of "
                f"[{self.parent.describe()}]")
