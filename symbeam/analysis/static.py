"""Static deflection and free vibration of a non-rotating beam, for any shape basis.

Both are the linear algebra of the energies a :class:`~symbeam.bases.ShapeBasis`
already provides (the guide's model and bases pages):

* statics: ``K c = f`` with ``K`` the bending stiffness (``1/2 c^T K c`` is the strain
  energy, smoothed for NS-PIM) and ``f`` the generalised force of the loads;
* free vibration: ``K phi = omega^2 M phi`` with ``M`` the consistent transverse mass.

With ``model="exact"`` the statics are those of the geometrically exact beam (large
deflection): both fields, the exact strain energy
(:meth:`~symbeam.bases.ShapeBasis.centreline_strains`), dead forces and an end moment that
works on the rotation of the end tangent; the equilibrium is solved by CasADi's Newton
rootfinder under load steps.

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
import warnings

import casadi as ca
import numpy as np
import scipy.linalg

from ..bases import ShapeBasis
from ..beam import Beam
from ..errors import SymbeamError, bad_value, real_number


def _finite(name: str, value) -> float:
    return real_number(value, name)


def _positive(name: str, value) -> float:
    return real_number(value, name, 0.0, strict=True)


#: Named load cases with exact references (:mod:`symbeam.analysis.closed_form`).
LOAD_KINDS = ("uniform", "tip-moment", "tip-force")
#: Static models: linear beam theory, or the geometrically exact beam.
STATIC_MODELS = ("linear", "exact")
#: Largest axial strain ``|eps|`` of an exact solution taken without a warning: the exact model's
#: strain energy is linear elastic (``1/2 EA eps^2``), and past about 10 % strain that is no
#: material's law (metals yield near 0.2 %, elastomers stiffen or soften well before 100 %).
STRAIN_WARN = 0.1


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
        Moment ``Me`` (N m) at ``x = L``; it does the work ``Me v'(L)`` (linear model) or
        ``Me theta(L)``, the rotation of the end tangent (exact model).
    end_force : float
        Transverse force ``P`` (N) at ``x = L``, a dead load (its direction stays +v).

    Examples
    --------
    >>> Load(q=1.0, end_moment=0.5)
    Load(q=1.0, point=None, end_moment=0.5, end_force=0.0)
    >>> Load.named("tip-moment").end_moment
    1.0
    """

    q: float = 0.0
    point: tuple[float, float] | None = None
    end_moment: float = 0.0
    end_force: float = 0.0

    def __post_init__(self):
        for name in ("q", "end_moment", "end_force"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        if self.point is not None:
            try:
                x0, force = self.point
            except (TypeError, ValueError):
                raise bad_value("point", self.point, "a pair (x0, F) or None") from None
            object.__setattr__(self, "point", (_finite("point[0]", x0), _finite("point[1]", force)))

    @classmethod
    def named(cls, kind: str, magnitude: float = 1.0) -> "Load":
        """One of the reference load cases :data:`LOAD_KINDS`: ``"uniform"`` (``q``),
        ``"tip-moment"`` (``Me``) or ``"tip-force"`` (``P``)."""
        field = {"uniform": "q", "tip-moment": "end_moment", "tip-force": "end_force"}.get(kind)
        if field is None:
            raise bad_value("load", kind, f"one of {list(LOAD_KINDS)}")
        return cls(**{field: magnitude})

    def forces(self, basis: ShapeBasis) -> np.ndarray:
        """The generalised force of the transverse forces alone (without the end moment)."""
        f = basis.uniform_load(self.q) + basis.point_load(basis.length, self.end_force)
        if self.point is not None:
            f = f + basis.point_load(*self.point)
        return f

    def vector(self, basis: ShapeBasis) -> np.ndarray:
        """The generalised force ``f`` of these loads on ``basis``'s coordinates (linear model)."""
        return self.forces(basis) + basis.end_moment(self.end_moment, at="right")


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
        The work of the loads (``f . c``, twice the strain energy at equilibrium of the
        linear model).
    model : {"linear", "exact"}
    axial_coefficients : numpy.ndarray
        ``A``, the axial coordinates (zero in the linear model).
    u : numpy.ndarray
        The axial displacement at :attr:`x` (zero in the linear model).
    """

    basis: ShapeBasis
    EI: float
    load: Load
    coefficients: np.ndarray
    x: np.ndarray
    v: np.ndarray
    compliance: float
    model: str = "linear"
    axial_coefficients: np.ndarray | None = None
    u: np.ndarray | None = None

    def __post_init__(self):
        if self.axial_coefficients is None:
            object.__setattr__(self, "axial_coefficients", _read_only(np.zeros(self.basis.n_axial)))
        if self.u is None:
            object.__setattr__(self, "u", _read_only(np.zeros_like(self.x)))

    def __call__(self, x, d: int = 0) -> np.ndarray:
        """The ``d``-th derivative of the deflection at the points ``x`` (in [0, L])."""
        return self.basis.transverse(np.atleast_1d(np.asarray(x, dtype=float)), d) @ self.coefficients

    def axial(self, x, d: int = 0) -> np.ndarray:
        """The ``d``-th derivative of the axial displacement at the points ``x``."""
        return self.basis.axial(np.atleast_1d(np.asarray(x, dtype=float)), d) @ self.axial_coefficients


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def checked_stiffness(basis: ShapeBasis, EI) -> np.ndarray:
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


def solve_static(basis: ShapeBasis, EI: float = 1.0, load: Load | None = None, model: str = "linear",
                 EA: float | None = None, steps: int = 20) -> StaticSolution:
    """Solve for the static deflection: ``K c = f`` (linear) or the exact beam's equilibrium.

    Parameters
    ----------
    basis : ShapeBasis
        Any basis; its end conditions are already built in.
    EI : float
        Bending stiffness (N m^2), > 0.
    load : Load, optional
        The loads; default a unit uniform load ``Load(q=1)``.
    model : {"linear", "exact"}
        Linear beam theory, or the geometrically exact beam (large deflection; the basis is
        ``basis.for_coupling("exact")``): the stationary point of
        ``V(A, B) - f . B - Me theta(L)`` with ``V`` the exact strain energy, found by Newton's
        method (``casadi.rootfinder``) from the undeformed beam under ``steps`` equal load
        increments.
    EA : float, optional
        Axial stiffness (N) of the exact model; default ``1e6 EI / L^2`` (stretching
        negligible: a strain of about ``1e-6 P L^2 / EI``).
    steps : int
        Load increments of the exact model.

    Returns
    -------
    StaticSolution

    Raises
    ------
    ValueError
        For a non-positive ``EI`` or ``EA``, a ``load`` that is not a :class:`Load` or a point
        force outside the beam, or a ``basis`` whose stiffness is singular.
    SymbeamError
        When Newton's method does not converge on a load step (try more ``steps``).

    Examples
    --------
    The cantilever under a unit end moment bends into ``v = x^2 / 2``: FEM's cubics are
    exact there. Under the exact model a moment ``pi EI / (2 L)`` bends it into a quarter
    circle, its tip at ``(2/pi, 2/pi) L``:

    >>> from symbeam import HermiteFEM
    >>> sol = solve_static(HermiteFEM(10, length=1.0), EI=1.0, load=Load(end_moment=1.0))
    >>> round(float(sol(1.0)[0]), 10)
    0.5
    >>> sol = solve_static(HermiteFEM(10, 1.0), load=Load(end_moment=math.pi / 2), model="exact")
    >>> [round(float(v), 4) for v in (1 + sol.u[-1], sol.v[-1])]
    [0.6366, 0.6366]
    """
    load = Load(q=1.0) if load is None else load
    if not isinstance(load, Load):
        raise bad_value("load", load, "a symbeam.analysis.static.Load, e.g. Load(q=1.0, end_moment=0.5)")
    if model not in STATIC_MODELS:
        raise bad_value("model", model, f"one of {STATIC_MODELS}")
    if model == "exact":
        return _solve_exact(basis, EI, load, EA, steps)
    K = checked_stiffness(basis, EI)
    with np.errstate(all="ignore"):            # an overflow is reported below, naming the inputs
        f = load.vector(basis)
        c = scipy.linalg.solve(K, f, assume_a="pos") if np.all(np.isfinite(f)) else np.full(len(f), np.nan)
        x = basis.sample_points
        v = basis.transverse(x) @ c
        energy = float(f @ c)
    _check_finite(basis, EI, load, v, energy)
    return StaticSolution(basis, float(EI), load, _read_only(c), _read_only(x), _read_only(v), energy)


def _check_finite(basis: ShapeBasis, EI: float, load: Load, *results) -> None:
    """Refuse a deflection that left double precision (an overflow of ``q L^4 / EI``): an error
    naming the inputs, never a table of NaN."""
    if all(np.all(np.isfinite(r)) for r in results):
        return
    given = ", ".join(f"{k}={v:g}" for k, v in (("EI", EI), ("length", basis.length), ("q", load.q),
                                                ("end_moment", load.end_moment), ("end_force", load.end_force))
                      if k in ("EI", "length") or v != 0)
    raise SymbeamError(f"the static deflection is not finite for {given}: the loads times L^4 / EI (or L^2 / EI) "
                       "overflow double precision; use values of a physical size")


def check_steps(steps) -> None:
    """Refuse load increments that are not an integer >= 1."""
    if not (isinstance(steps, (int, np.integer)) and not isinstance(steps, bool) and steps >= 1):
        raise bad_value("steps", steps, "an integer >= 1")


def equilibrium_solver(gradient: ca.Function, loads: float, EA, EI, length: float) -> ca.Function:
    """Newton's method (``casadi.rootfinder``) on ``gradient(c, load factor, ...) = 0``, the exact
    statics' equilibrium: converged when the residual forces are 1e-10 of the loads' (``loads``,
    their size; a tolerance of the stiffness alone took the undeformed beam as the solution of a
    small load), or at their roundoff."""
    return ca.rootfinder("equilibrium", "newton", gradient,
                         {"abstol": max(1e-10 * loads, 1e-14 * (EA + EI / length**2)), "abstolStep": 1e-12 * length,
                          "max_iter": 50, "error_on_fail": True,
                          # a full Newton step first raises the residual of the stiff axial strain;
                          # casadi's line search on |F| then stalls the iteration
                          "line_search": False})


def _solve_exact(basis: ShapeBasis, EI, load: Load, EA, steps) -> StaticSolution:
    """Equilibrium of the geometrically exact beam by Newton's method under load steps."""
    checked_stiffness(basis, EI)                          # the same checks as the linear solve
    basis = basis.for_coupling("exact")
    EA = 1e6 * EI / basis.length**2 if EA is None else _positive("EA", EA)
    check_steps(steps)
    nA, nB = basis.n_axial, basis.n_transverse
    c = ca.SX.sym("c", nA + nB)
    lam, psi = ca.SX.sym("lam"), ca.SX.sym("psi")       # load factor, reference angle of the end
    A, B = c[:nA], c[nA:]
    tx, ty = basis.end_tangent(A, B)
    # rotation of the end tangent, continuous about the reference angle psi (no branch cut there)
    theta_end = psi + ca.atan2(ca.cos(psi) * ty - ca.sin(psi) * tx, ca.cos(psi) * tx + ca.sin(psi) * ty)
    f = load.forces(basis)
    strains = basis.centreline_strains(A, B)
    V = strains.energy(EA, EI)
    work = ca.dot(ca.DM(f), B) + load.end_moment * theta_end
    grad = ca.gradient(V - lam * work, c)
    loads = np.abs(np.array(ca.Function("f", [c, psi], [ca.gradient(work, c)])(0, 0))).max()
    solve = equilibrium_solver(ca.Function("g", [c, ca.vertcat(lam, psi)], [grad]), loads, EA, EI, basis.length)
    angle = ca.Function("theta_end", [c, psi], [theta_end])
    sol, ref = np.zeros(nA + nB), 0.0
    for k in range(1, steps + 1):
        try:
            sol = np.array(solve(sol, [k / steps, ref])).ravel()
        except RuntimeError:
            raise SymbeamError(f"exact statics: Newton's method did not converge on load step {k} of {steps} "
                               f"({basis.describe()}); try more --steps") from None
        ref = float(angle(sol, ref))
    A_, B_ = sol[:nA], sol[nA:]
    peak = float(np.abs(np.array(ca.Function("eps", [c], [strains.eps])(sol))).max())
    if peak > STRAIN_WARN:
        warnings.warn(f"symbeam: the exact statics' axial strain reaches {peak:.3g}, past {STRAIN_WARN:g}: beyond the "
                      "linear elastic law of the model (1/2 EA eps^2), no material's; the deflection is the model's, "
                      "not a beam's", stacklevel=3)
    x = basis.sample_points
    return StaticSolution(basis, float(EI), load, _read_only(B_), _read_only(x), _read_only(basis.transverse(x) @ B_),
                          float(f @ B_ + load.end_moment * ref), model="exact",
                          axial_coefficients=_read_only(A_), u=_read_only(basis.axial(x) @ A_))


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
    if not (isinstance(count, (int, np.integer)) and not isinstance(count, bool) and 1 <= count <= n):
        raise bad_value("count", count, f"an integer in [1, {n}] (the basis's free coordinates)")
    K = checked_stiffness(basis, EI)
    M = basis.transverse_mass(_positive("rho S", rhoS))
    w2 = scipy.linalg.eigh(K, M, eigvals_only=True, subset_by_index=[0, count - 1])
    return np.sqrt(w2)
