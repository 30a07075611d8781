"""Static deflection and free vibration of a non-rotating beam, for any shape basis.

Both are the linear algebra of the energies a :class:`~symbeam.bases.ShapeBasis`
already provides (MODEL.md sections 1-2):

* statics: ``K c = f`` with ``K`` the bending stiffness (``1/2 c^T K c`` is the strain
  energy, smoothed for NS-PIM) and ``f`` the generalised force of the loads;
* free vibration: ``K phi = omega^2 M phi`` with ``M`` the consistent transverse mass.

Examples
--------
>>> from symbeam import NSPIM
>>> sol = solve_static(NSPIM(22, length=1.0, bc="cantilever"), EI=1.0, load=Load(q=1.0))
>>> round(float(sol(1.0)[0]), 4)          # tip; exact qL^4/(8EI) = 0.125
0.1253
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg

from .bases import ShapeBasis
from .beam import Beam
from .errors import bad_value


def _finite(name: str, value) -> float:
    if not (isinstance(value, (int, float, np.number)) and math.isfinite(value)):
        raise bad_value(name, value, "a finite number")
    return float(value)


def _positive(name: str, value) -> float:
    if not (isinstance(value, (int, float, np.number)) and math.isfinite(value) and value > 0):
        raise bad_value(name, value, "a finite number > 0")
    return float(value)


#: Named load cases with exact references (:mod:`symbeam.exact`).
LOAD_KINDS = ("uniform", "tip-moment")


@dataclasses.dataclass(frozen=True)
class Load:
    """Static transverse loads, combinable (all positive in +v).

    Parameters
    ----------
    q : float
        Uniform distributed load (N/m) over the whole beam.
    point : (float, float) or None
        A point force ``(x0, F)``: force ``F`` (N) at ``0 <= x0 <= L``.
    end_moment : float
        Moment ``Me`` (N m) at ``x = L``; it does the work ``Me v'(L)``.

    Examples
    --------
    >>> Load(q=1.0, end_moment=0.5)
    Load(q=1.0, point=None, end_moment=0.5)
    >>> Load.named("tip-moment").end_moment
    1.0
    """

    q: float = 0.0
    point: tuple[float, float] | None = None
    end_moment: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "q", _finite("q", self.q))
        object.__setattr__(self, "end_moment", _finite("end_moment", self.end_moment))
        if self.point is not None:
            try:
                x0, force = self.point
            except (TypeError, ValueError):
                raise bad_value("point", self.point, "a pair (x0, F) or None") from None
            object.__setattr__(self, "point", (_finite("point[0]", x0), _finite("point[1]", force)))

    @classmethod
    def named(cls, kind: str, magnitude: float = 1.0) -> "Load":
        """One of the reference load cases :data:`LOAD_KINDS`: ``"uniform"`` (``q``) or ``"tip-moment"`` (``Me``)."""
        if kind == "uniform":
            return cls(q=magnitude)
        if kind == "tip-moment":
            return cls(end_moment=magnitude)
        raise bad_value("load", kind, f"one of {list(LOAD_KINDS)}")

    def vector(self, basis: ShapeBasis) -> np.ndarray:
        """The generalised force ``f`` of these loads on ``basis``'s coordinates."""
        f = basis.uniform_load(self.q)
        if self.point is not None:
            f = f + basis.point_load(*self.point)
        return f + basis.end_moment(self.end_moment, at="right")


@dataclasses.dataclass(frozen=True)
class StaticSolution:
    """The static deflection ``v(x) = Phi2(x) c`` of one basis under one load.

    Attributes
    ----------
    basis : ShapeBasis
    EI : float
    load : Load
    coefficients : numpy.ndarray
        ``c``, the free generalised coordinates (read-only).
    x : numpy.ndarray
        ``basis.sample_points``: the nodes (NS-PIM, FEM) or 101 even points (AMM).
    v : numpy.ndarray
        The deflection at :attr:`x`.
    compliance : float
        ``f . c``, the work of the load (twice the strain energy at equilibrium).
    """

    basis: ShapeBasis
    EI: float
    load: Load
    coefficients: np.ndarray
    x: np.ndarray
    v: np.ndarray
    compliance: float

    def __call__(self, x, d: int = 0) -> np.ndarray:
        """The ``d``-th derivative of the deflection at the points ``x`` (in [0, L])."""
        return self.basis.transverse(np.atleast_1d(np.asarray(x, dtype=float)), d) @ self.coefficients


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _stiffness(basis: ShapeBasis, EI) -> np.ndarray:
    """``basis``'s bending stiffness, refused when it leaves a zero-energy motion."""
    if not isinstance(basis, ShapeBasis):
        raise bad_value("basis", basis, "a ShapeBasis (e.g. make_basis('nspim', 22, 1.0))")
    K = basis.bending_stiffness(_positive("EI", EI))
    if K.shape[0] == 0:
        raise bad_value("basis", basis.describe(), "a basis with at least one free coordinate")
    # Singular (a zero-energy motion) if the Jacobi-scaled K fails numpy's matrix_rank
    # tolerance; the scaling keeps tiny cells of an irregular node set from looking singular.
    d = np.sqrt(np.abs(np.diag(K)))
    ratio = 0.0
    if np.all(d > 0):
        eig = np.linalg.eigvalsh(K / np.outer(d, d))
        ratio = eig[0] / eig[-1]
    if ratio <= len(K) * np.finfo(float).eps:
        raise bad_value("basis", basis.describe(),
                        "a basis whose stiffness is positive definite (this one is numerically "
                        f"singular: scaled smallest/largest eigenvalue {ratio:.2e})")
    return K


def solve_static(basis: ShapeBasis, EI: float = 1.0, load: Load | None = None) -> StaticSolution:
    """Solve ``K c = f`` for the static deflection.

    Parameters
    ----------
    basis : ShapeBasis
        Any basis; its end conditions are already built in.
    EI : float
        Bending stiffness (N m^2), > 0.
    load : Load, optional
        The loads; default a unit uniform load ``Load(q=1)``.

    Returns
    -------
    StaticSolution

    Raises
    ------
    ValueError
        For a non-positive ``EI``, a ``load`` that is not a :class:`Load` or a point
        force outside the beam, or a ``basis`` whose stiffness is singular.

    Examples
    --------
    The cantilever under a unit end moment bends into ``v = x^2 / 2``: FEM's cubics are
    exact there.

    >>> from symbeam import HermiteFEM
    >>> sol = solve_static(HermiteFEM(10, length=1.0), EI=1.0, load=Load(end_moment=1.0))
    >>> round(float(sol(1.0)[0]), 10)
    0.5
    """
    load = Load(q=1.0) if load is None else load
    if not isinstance(load, Load):
        raise bad_value("load", load, "a symbeam.static.Load, e.g. Load(q=1.0, end_moment=0.5)")
    K = _stiffness(basis, EI)
    f = load.vector(basis)
    c = scipy.linalg.solve(K, f, assume_a="pos")
    x = basis.sample_points
    return StaticSolution(basis, float(EI), load, _read_only(c), _read_only(x),
                          _read_only(basis.transverse(x) @ c), float(f @ c))


def natural_frequencies(basis: ShapeBasis, beam: Beam | tuple[float, float] = (1.0, 1.0),
                        count: int | None = None) -> np.ndarray:
    """Natural frequencies (rad/s) of the non-rotating beam, ascending.

    The generalised eigenproblem ``K phi = omega^2 M phi`` of
    ``basis.bending_stiffness(EI)`` and ``basis.transverse_mass(rho S)``.

    Parameters
    ----------
    basis : ShapeBasis
    beam : Beam or (float, float)
        A :class:`~symbeam.Beam` (its length must be the basis's) or the pair
        ``(EI, rho S)``. Default ``(1, 1)``: frequencies in units of
        ``sqrt(EI / (rho S))``; for ``L = 1`` these are the coefficients ``c_i``.
    count : int, optional
        How many; default all (``basis.n_transverse``).

    Examples
    --------
    The clamped-free coefficients ``c = 3.5160, 22.0345, 61.6972`` (``L = 1``): FEM from
    above, NS-PIM from below.

    >>> from symbeam import NSPIM, HermiteFEM
    >>> natural_frequencies(HermiteFEM(10, length=1.0), count=3).round(4)
    array([ 3.516 , 22.0352, 61.7129])
    >>> natural_frequencies(NSPIM(41, length=1.0), count=3).round(4)
    array([ 3.515 , 22.0126, 61.5965])
    """
    if isinstance(beam, Beam):
        if not math.isclose(beam.length, basis.length, rel_tol=1e-12):
            raise bad_value("beam", f"length {beam.length}", f"a beam of the basis length {basis.length}")
        EI, rhoS = beam.EI, beam.mass_per_length
    else:
        try:
            EI, rhoS = beam
        except (TypeError, ValueError):
            raise bad_value("beam", beam, "a Beam or a pair (EI, rho S)") from None
    n = basis.n_transverse
    count = n if count is None else count
    if not (isinstance(count, (int, np.integer)) and 1 <= count <= n):
        raise bad_value("count", count, f"an integer in [1, {n}] (the basis's free coordinates)")
    K = _stiffness(basis, EI)
    M = basis.transverse_mass(_positive("rho S", rhoS))
    w2 = scipy.linalg.eigh(K, M, eigvals_only=True, subset_by_index=[0, count - 1])
    return np.sqrt(w2)
