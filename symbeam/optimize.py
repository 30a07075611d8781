"""Hub torque-profile optimisation: rest-to-rest slews of the hub-beam system.

The problem (a direct transcription of an optimal-control problem, solved by IPOPT)::

    find        tau(t) on N intervals (piecewise constant or continuous piecewise linear)
    subject to  M(q, qd) qdd = f(q, qd, tau)              (the derived equations, implicit form)
                q(0) = 0, qd(0) = 0                        (at rest, undeformed)
                theta(T_f) = dtheta, theta'(T_f) = 0       (rest-to-rest slew)
                [deformation and its rates = 0 at T_f]     (default: all of them)
                [tau(0) = tau(T_f) = 0]                    (default, linear profile)
                |tau| <= tau_max, [|tau'| <= rate_max]
    minimising  effort     int_0^T_f tau^2 dt / (tau_ref^2 T_f)
                vibration  E_vib(T_f) / E_ref  (+ 1e-6 effort, which makes the optimum unique)
                mixed      effort + weight * E_vib(T_f) / E_ref
                [+ smoothing * T_f int tau'^2 dt / tau_ref^2]   (default smoothing 0.01)

The residual vibration energy ``E_vib = V(q) + T(q, qd) - H^2 / (2 M_theta_theta(q))`` is the
strain energy plus the kinetic energy relative to the rigid rotation with the same angular
momentum ``H = dT/d theta'`` (the least kinetic energy any hub rate could leave): it is the
energy of the free vibration once the torque is removed. ``tau_ref = tau_max`` and
``E_ref = J dtheta^2 / T_f^2`` with ``J`` the rigid inertia about the hub axis.

**Optimise on a reduced model, verify on the full one.** By default the optimiser works on
a Rayleigh-Ritz reduction of the given model (:class:`Reduction`: 3 bending modes of the
beam on the free hub, no axial mode, through :class:`~symbeam.bases.projected.ProjectedBasis`
and the same generic Lagrange derivation), which has exactly the full model's first three
hub-coupled frequencies. Its equations are collocated (Gauss-Legendre by default: no
numerical damping for the optimiser to hide vibration in; ``degree`` points on ``substeps``
sub-intervals of each control interval) through ``casadi.nlpsol`` using the residual of
:func:`symbeam.lagrange.derive` (no mass-matrix inverse). Neither the reduction nor the
discretisation is trusted: :meth:`SlewSolution.verify` re-simulates the torque on the
**given (full) model** with IDAS on a fine grid (:func:`symbeam.simulate.simulate`) and
measures the residual tip vibration over the span after the manoeuvre, and :func:`compare`
does the same for the paper's sine torque with the same slew.

A thin builder in the manner of rockit, each step a new immutable problem::

    >>> from symbeam import HubBeamModel
    >>> from symbeam.optimize import Slew, Collocation, compare
    >>> model = HubBeamModel.build("nspim", 11)                      # doctest: +SKIP
    >>> sol = (Slew(model, dtheta=4.49, T_f=10.0)                    # doctest: +SKIP
    ...        .control("linear", intervals=50, tau_max=10.0)
    ...        .minimize("mixed")
    ...        .reduce(transverse_modes=3, axial_modes=0)
    ...        .method(Collocation(degree=5, substeps=2, points="legendre"))
    ...        .solve())
    >>> report = compare(sol)                                          # doctest: +SKIP
    >>> report.residual_amplitude, report.baseline_residual_amplitude  # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import math
import time
import weakref
from pathlib import Path

import casadi as ca
import numpy as np

from .bases.projected import ProjectedBasis
from .drive import AppliedTorque, SineTorque
from .errors import SymbeamError, bad_value, raise_if_interrupted, watch_interrupts
from .model import HubBeamModel
from .result import SimulationResult
from .simulate import simulate

PROFILES = ("constant", "linear")
OBJECTIVES = ("effort", "vibration", "mixed")
GUESSES = ("sine", "rigid")
#: Weight of the effort term that regularises the pure vibration objective.
VIBRATION_REGULARIZATION = 1e-6


class InfeasibleSlewError(SymbeamError, ValueError):
    """The requested slew cannot be made within the bounds (decided upfront or by IPOPT)."""


class OptimizationError(SymbeamError, RuntimeError):
    """IPOPT stopped without a solution; ``stats`` holds its statistics."""

    def __init__(self, message: str, stats: dict | None = None):
        super().__init__(message)
        self.stats = stats or {}


def _finite(value, name: str, allowed: str = "a finite number > 0", positive: bool = True) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or (positive and value <= 0):
        raise bad_value(name, value, allowed)
    return float(value)


# --------------------------------------------------------------------------- torque profiles

@dataclasses.dataclass(frozen=True)
class TorqueProfile:
    """A hub torque on ``N`` equal intervals of ``[0, T_f]``, zero after ``T_f``.

    ``kind="constant"``: ``values[i]`` on interval ``i`` (``N`` values);
    ``kind="linear"``: continuous, linear between the nodal ``values`` at ``t_i = i T_f / N``
    (``N + 1`` values).
    """

    kind: str
    T_f: float
    values: np.ndarray

    def __post_init__(self):
        if self.kind not in PROFILES:
            raise bad_value("kind", self.kind, f"one of {PROFILES}")
        object.__setattr__(self, "values", np.asarray(self.values, dtype=float).ravel())

    @property
    def intervals(self) -> int:
        return self.values.size - (self.kind == "linear")

    @property
    def edges(self) -> np.ndarray:
        return np.linspace(0.0, self.T_f, self.intervals + 1)

    @staticmethod
    def n_values(kind: str, intervals: int) -> int:
        return intervals + (kind == "linear")

    @staticmethod
    def basis(kind: str, intervals: int, index: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Matrix ``B`` with ``tau = B @ values`` at local times ``s in [0, 1]`` of intervals ``index``.

        Addressing points by interval keeps a point on an edge in the interval it belongs to.
        """
        index, s = np.asarray(index, dtype=int).ravel(), np.asarray(s, dtype=float).ravel()
        B = np.zeros((index.size, TorqueProfile.n_values(kind, intervals)))
        rows = np.arange(index.size)
        if kind == "constant":
            B[rows, index] = 1.0
        else:
            B[rows, index] = 1.0 - s
            B[rows, index + 1] += s
        return B

    def __call__(self, t) -> np.ndarray:
        """The torque (N m) at the times ``t`` (numpy)."""
        t = np.asarray(t, dtype=float)
        h = self.T_f / self.intervals
        inside = (t >= 0) & (t < self.T_f)
        index = np.clip(np.floor(t / h).astype(int), 0, self.intervals - 1)
        s = np.clip(t / h - index, 0.0, 1.0)
        out = self.basis(self.kind, self.intervals, index, s) @ self.values
        return np.where(inside.ravel(), out, 0.0).reshape(t.shape)

    def expression(self, t):
        """The torque as a CasADi expression of ``t`` (``SX`` or ``MX``): a sum of interval
        indicators, so it enters the integrator's graph exactly (no interpolant)."""
        edges, v, h = self.edges, self.values, self.T_f / self.intervals
        terms = []
        for i in range(self.intervals):
            a = v[i]
            b = (v[i + 1] - v[i]) / h if self.kind == "linear" else 0.0
            if a == 0.0 and b == 0.0:
                continue
            piece = a + b * (t - edges[i]) if b != 0.0 else a
            terms.append(((t >= edges[i]) * (t < edges[i + 1])) * piece)
        return sum(terms[1:], terms[0]) if terms else 0.0 * t

    def drive(self) -> AppliedTorque:
        """This torque as a drive for :func:`symbeam.simulate.simulate`."""
        return AppliedTorque(self.expression)

    def effort(self) -> float:
        """``int_0^T_f tau^2 dt`` (N^2 m^2 s)."""
        return float(_effort(self.kind, self.values, self.T_f / self.intervals))

    def rate(self) -> np.ndarray:
        """Jumps (constant) or slopes (linear) between neighbouring values, per second."""
        return np.diff(self.values) / (self.T_f / self.intervals)

    def replace(self, values) -> "TorqueProfile":
        """The same profile with other values (e.g. a perturbed optimum)."""
        values = np.asarray(values, dtype=float).ravel()
        if values.size != self.values.size:
            raise bad_value("values", values.size, f"{self.values.size} values")
        return dataclasses.replace(self, values=values)


def _effort(kind, v, h):
    if kind == "constant":
        return h * ca.sumsqr(v) if not isinstance(v, np.ndarray) else h * float(v @ v)
    a, b = v[:-1], v[1:]
    if isinstance(v, np.ndarray):
        return h / 3.0 * float(np.sum(a * a + a * b + b * b))
    return h / 3.0 * (ca.sumsqr(a) + ca.dot(a, b) + ca.sumsqr(b))


# --------------------------------------------------------------------------- transcription

@dataclasses.dataclass(frozen=True)
class Collocation:
    """Collocation of the equations: ``degree`` points on each of ``substeps`` sub-intervals
    of a control interval.

    ``points="radau"`` (Radau IIA, order ``2 degree - 1``): stiffly accurate, it damps what
    the grid does not resolve, which an optimiser exploits (it hides vibration in the
    numerical damping). ``points="legendre"`` (Gauss-Legendre, order ``2 degree``, the
    default): symplectic, no numerical damping of the vibration modes at any step size; the
    state at the end of a sub-interval is the collocation polynomial extrapolated to it.
    """

    degree: int = 5
    substeps: int = 2
    hessian: str = "exact"
    points: str = "legendre"

    def __post_init__(self):
        if self.hessian not in ("exact", "objective"):
            raise bad_value("hessian", self.hessian, "'exact' or 'objective'")
        if self.points not in ("radau", "legendre"):
            raise bad_value("points", self.points, "'radau' or 'legendre'")
        for name in ("degree", "substeps"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 1 <= v <= 20):
                raise bad_value(name, v, "an integer in 1..20")

    @property
    def columns(self) -> int:
        """State columns a sub-interval owns: its start and its points, less the end point
        that Radau shares with the next sub-interval's start."""
        return self.degree + (self.points == "legendre")

    def coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points ``tau_j`` (with 0 first), ``C[r, j]``: the derivative at ``tau_j`` of the
        Lagrange polynomial through the points, ``x'(tau_j) = sum_r C[r, j] x_r``, and
        ``E[r]``: its value at ``1``, ``x(1) = sum_r E[r] x_r``."""
        tau = np.append(0.0, ca.collocation_points(self.degree, self.points))
        d = self.degree
        C, E = np.zeros((d + 1, d + 1)), np.zeros(d + 1)
        for r in range(d + 1):
            p = np.poly1d([1.0])
            for m in range(d + 1):
                if m != r:
                    p *= np.poly1d([1.0, -tau[m]]) / (tau[r] - tau[m])
            C[r] = np.polyder(p)(tau)
            E[r] = p(1.0)
        return tau, C, E

    def describe(self) -> str:
        name = {"radau": "Radau IIA", "legendre": "Gauss-Legendre"}[self.points]
        return f"{name} collocation degree {self.degree} x {self.substeps} substeps"


def vibration_energy(model: HubBeamModel) -> ca.Function:
    """``(q, qd) -> E_vib``: strain energy plus kinetic energy relative to the rigid rotation
    with the same angular momentum, ``V + T - H^2 / (2 M_00)``."""
    e = model.energies
    H = ca.gradient(e.T, e.qd)[0]
    M00 = ca.jacobian(H, e.qd)[0, 0]
    return ca.Function("vibration_energy", [e.q, e.qd], [e.V + e.T - H**2 / (2 * M00)],
                       ["q", "qd"], ["E_vib"])


def rigid_inertia(model: HubBeamModel) -> float:
    """Rotary inertia ``J_h + rho S ((a+L)^3 - a^3)/3`` of the undeformed system (kg m^2)."""
    z = np.zeros(model.n)
    return float(model.eom.mass_matrix(z, z)[0, 0])


def sine_tau0(model: HubBeamModel, dtheta: float, T_f: float) -> float:
    """Amplitude of the paper's sine torque ``tau0 sin(2 pi t / T_f)`` that slews a rigid
    system by ``dtheta``: ``tau0 = 2 pi J dtheta / T_f^2``."""
    return 2 * math.pi * rigid_inertia(model) * dtheta / T_f**2


@dataclasses.dataclass(frozen=True)
class Reduction:
    """The model the optimiser works on: a few modes of the given model's basis.

    The optimiser's model is ``HubBeamModel(beam, ProjectedBasis(basis, k, m, ...), coupling)``
    (a Rayleigh-Ritz reduction derived by the same generic Lagrange code), with the bending
    modes of the beam on the free hub (``hub="free"``: the reduced model has exactly the
    given model's first ``k`` hub-coupled frequencies at rest) or clamped to a fixed hub
    (``hub="clamped"``). The verification still simulates the given, full model.

    ``transverse_modes`` larger than the basis has are capped at what it has.
    """

    transverse_modes: int = 3
    axial_modes: int = 0
    hub: str = "free"

    def __post_init__(self):
        if not (isinstance(self.transverse_modes, int) and self.transverse_modes >= 1):
            raise bad_value("transverse_modes", self.transverse_modes, "an integer >= 1")
        if not (isinstance(self.axial_modes, int) and self.axial_modes >= 0):
            raise bad_value("axial_modes", self.axial_modes, "an integer >= 0")
        if self.hub not in ("free", "clamped"):
            raise bad_value("hub", self.hub, "'free' or 'clamped'")

    def apply(self, model: HubBeamModel) -> HubBeamModel:
        """The reduced model of ``model`` (cached per model)."""
        cache = _REDUCED.setdefault(model, {})
        if self not in cache:
            b, beam = model.basis, model.beam
            hub = beam.hub_inertia / beam.mass_per_length if self.hub == "free" else None
            basis = ProjectedBasis(b, min(self.transverse_modes, b.n_transverse),
                                   min(self.axial_modes, b.n_axial), hub_inertia=hub,
                                   hub_radius=beam.hub_radius)
            cache[self] = HubBeamModel(beam, basis, model.coupling)
        return cache[self]

    def describe(self) -> str:
        return f"{self.transverse_modes} bending ({self.hub}-hub) + {self.axial_modes} axial modes"


_REDUCED: "weakref.WeakKeyDictionary[HubBeamModel, dict]" = weakref.WeakKeyDictionary()


@dataclasses.dataclass(frozen=True)
class Slew:
    """A rest-to-rest slew of the hub by ``dtheta`` (rad) in ``T_f`` (s), torque as control.

    Build it step by step (every step returns a new problem) and call :meth:`solve`.

    Parameters
    ----------
    model : HubBeamModel
    dtheta, T_f : float
        Slew angle (rad) and manoeuvre time (s). The system starts at rest, undeformed.
    profile : {"constant", "linear"}
        Piecewise-constant torque, or continuous piecewise-linear (smoother: excites the
        high modes far less).
    intervals : int
        Control intervals ``N``.
    tau_max : float or None
        Torque bound ``|tau| <= tau_max`` (N m); None: unbounded.
    rate_max : float or None
        Bound on ``|tau'|`` (N m/s): on the slopes (linear) or on the jumps between intervals
        divided by the interval length (constant).
    objective : {"effort", "vibration", "mixed"}
    weight : float
        Weight of the normalised vibration energy in ``mixed``.
    smoothing : float
        Weight of the normalised torque rate ``T_f int tau'^2 dt / tau_ref^2`` added to any
        objective (default 0.01; 0 for the pure objectives). A little gives a smooth torque that excites the
        modes the optimiser's reduced model leaves out far less, and a better conditioned NLP.
    rest_deformation : bool or {"transverse", "all"}
        Also require zero deformation and deformation rates (of the optimiser's model) at
        ``T_f``: the transverse coordinates (``True`` or ``"transverse"``) or all of them
        (``"all"``, the default).
    rest_torque : bool
        ``tau(0) = tau(T_f) = 0`` (linear profile only): no torque step at either end, so
        that the beam, at rest at ``T_f``, stays at rest when the torque is removed.
    reduction : Reduction or None
        The model the optimiser works on (default: 3 free-hub bending modes of ``model``'s
        basis, no axial mode); ``None``: ``model`` itself (large, dense NLP: slow).
        The verification always simulates ``model``.
    scheme : Collocation
    """

    model: HubBeamModel
    dtheta: float
    T_f: float
    profile: str = "constant"
    intervals: int = 50
    tau_max: float | None = None
    rate_max: float | None = None
    objective: str = "mixed"
    weight: float = 1e4
    smoothing: float = 0.01
    rest_deformation: bool | str = "all"
    rest_torque: bool = True
    reduction: Reduction | None = Reduction()
    scheme: Collocation = Collocation()

    def __post_init__(self):
        if not isinstance(self.model, HubBeamModel):
            raise bad_value("model", self.model, "a HubBeamModel")
        _finite(self.dtheta, "dtheta", "a finite angle (rad)", positive=False)
        _finite(self.T_f, "T_f")
        if self.profile not in PROFILES:
            raise bad_value("profile", self.profile, f"one of {PROFILES}")
        if not (isinstance(self.intervals, int) and not isinstance(self.intervals, bool)
                and 2 <= self.intervals <= 2000):
            raise bad_value("intervals", self.intervals, "an integer in 2..2000")
        for name in ("tau_max", "rate_max"):
            if getattr(self, name) is not None:
                _finite(getattr(self, name), name, "None or a finite number > 0")
        if self.objective not in OBJECTIVES:
            raise bad_value("objective", self.objective, f"one of {OBJECTIVES}")
        _finite(self.weight, "weight", "a finite number >= 0", positive=False)
        if self.weight < 0:
            raise bad_value("weight", self.weight, "a finite number >= 0")
        if self.rest_deformation not in (False, True, "transverse", "all"):
            raise bad_value("rest_deformation", self.rest_deformation, "False, True, 'transverse' or 'all'")
        _finite(self.smoothing, "smoothing", "a finite number >= 0", positive=False)
        if self.smoothing < 0:
            raise bad_value("smoothing", self.smoothing, "a finite number >= 0")
        if self.rest_torque not in (False, True):
            raise bad_value("rest_torque", self.rest_torque, "True or False")
        if self.reduction is not None and not isinstance(self.reduction, Reduction):
            raise bad_value("reduction", self.reduction, "None or a Reduction")
        if not isinstance(self.scheme, Collocation):
            raise bad_value("scheme", self.scheme, "a Collocation")

    # ---- the builder grammar
    def control(self, profile: str = "constant", intervals: int = 50, tau_max: float | None = None,
                rate_max: float | None = None) -> "Slew":
        """The torque parametrisation and its bounds."""
        return dataclasses.replace(self, profile=profile, intervals=intervals, tau_max=tau_max,
                                   rate_max=rate_max)

    def minimize(self, objective: str = "mixed", weight: float | None = None,
                 smoothing: float | None = None) -> "Slew":
        """``effort``, ``vibration`` or ``mixed`` (``effort + weight * vibration``), plus
        ``smoothing`` times the normalised torque rate ``T_f int tau'^2 dt / tau_ref^2``."""
        return dataclasses.replace(self, objective=objective,
                                   weight=self.weight if weight is None else weight,
                                   smoothing=self.smoothing if smoothing is None else smoothing)

    def terminal(self, deformation: bool | str = "all", torque: bool = True) -> "Slew":
        """Require (or not) a beam at rest relative to the hub and undeformed at ``T_f``:
        ``True`` or ``"transverse"`` fixes the transverse coordinates and rates, ``"all"``
        the axial ones too (on the full model their modes are barely controllable:
        ill-conditioned; a reduction without axial modes has none). ``torque``:
        ``tau(0) = tau(T_f) = 0`` (linear profile)."""
        return dataclasses.replace(self, rest_deformation=deformation, rest_torque=torque)

    def reduce(self, transverse_modes: int | None = 3, axial_modes: int = 0, hub: str = "free") -> "Slew":
        """Optimise on ``transverse_modes`` bending and ``axial_modes`` axial modes of the
        model (see :class:`Reduction`); ``None``: on the model itself."""
        red = None if transverse_modes is None else Reduction(transverse_modes, axial_modes, hub)
        return dataclasses.replace(self, reduction=red)

    @property
    def optimiser_model(self) -> HubBeamModel:
        """The model the optimiser's collocation uses (:attr:`reduction` of :attr:`model`)."""
        return self.model if self.reduction is None else self.reduction.apply(self.model)

    def method(self, scheme: Collocation) -> "Slew":
        return dataclasses.replace(self, scheme=scheme)

    # ---- derived quantities
    @property
    def h(self) -> float:
        """Control interval length (s)."""
        return self.T_f / self.intervals

    @property
    def inertia(self) -> float:
        return rigid_inertia(self.model)

    def describe(self) -> str:
        bounds = f"|tau| <= {self.tau_max:g} N m" if self.tau_max else "unbounded torque"
        if self.rate_max:
            bounds += f", |tau'| <= {self.rate_max:g} N m/s"
        return (f"rest-to-rest slew by {self.dtheta:g} rad in {self.T_f:g} s; {self.profile} torque on "
                f"{self.intervals} intervals, {bounds}; minimise {self.objective}"
                + (f" (weight {self.weight:g})" if self.objective == "mixed" else "")
                + (f" + {self.smoothing:g} x torque rate" if self.smoothing else "")
                + ("; undeformed at T_f" if self.rest_deformation else "")
                + ("; tau(0) = tau(T_f) = 0" if self.rest_torque and self.profile == "linear" else "")
                + (f"; optimised on {self.reduction.describe()}" if self.reduction else "")
                + f"; {self.scheme.describe()}; "
                + f"{self.model!r}")

    def rigid_reach(self) -> float:
        """The largest slew a rigid system of the same inertia makes, at rest at ``T_f``,
        within the torque and rate bounds of this parametrisation (a linear programme).
        ``inf`` when the torque is unbounded."""
        if self.tau_max is None:
            return math.inf
        from scipy.optimize import linprog
        N, kind, h, T = self.intervals, self.profile, self.h, self.T_f
        g, gw = np.polynomial.legendre.leggauss(3)
        s = np.tile(0.5 * (g + 1), N)
        index = np.repeat(np.arange(N), g.size)
        w = np.tile(0.5 * gw * h, N)
        B = TorqueProfile.basis(kind, N, index, s)
        t = (index + s) * h
        J = self.inertia
        reach = (w * (T - t)) @ B / J          # theta(T) = int (T - t) tau dt / J
        rest = (w @ B) / J                     # theta'(T) = int tau dt / J
        n = B.shape[1]
        A_ub = b_ub = None
        if self.rate_max is not None and n > 1:
            D = np.diff(np.eye(n), axis=0)
            A_ub = np.vstack([D, -D])
            b_ub = np.full(2 * (n - 1), self.rate_max * h)
        bounds = [(-self.tau_max, self.tau_max)] * n
        if self.rest_torque and kind == "linear":
            bounds[0] = bounds[-1] = (0.0, 0.0)
        lp = linprog(-reach, A_ub=A_ub, b_ub=b_ub, A_eq=rest[None, :], b_eq=[0.0],
                     bounds=bounds, method="highs")
        return float(-lp.fun) if lp.status == 0 else 0.0

    def check_feasible(self) -> None:
        """Raise :class:`InfeasibleSlewError` if even a rigid system cannot make the slew.

        Without a rate bound and with a continuous-time torque the rigid bound is
        ``|dtheta| <= tau_max T_f^2 / (4 J)`` (bang-bang); :meth:`rigid_reach` gives the
        bound of the chosen parametrisation. The flexible system's reach differs from the
        rigid one only through the deformation, which vanishes at rest.
        """
        reach = self.rigid_reach()
        if abs(self.dtheta) <= reach * (1 + 1e-9):
            return
        J = self.inertia
        bang = self.tau_max * self.T_f**2 / (4 * J)
        need = 4 * J * abs(self.dtheta) / self.T_f**2
        raise InfeasibleSlewError(
            f"dtheta={self.dtheta!r} rad in T_f={self.T_f!r} s is not reachable with tau_max={self.tau_max!r} N m"
            + (f" and rate_max={self.rate_max!r} N m/s" if self.rate_max is not None else "")
            + f": a rigid system of inertia J = {J:.6g} kg m^2 reaches at most {reach:.6g} rad with this "
            f"{self.profile} torque on {self.intervals} intervals (bang-bang bound tau_max T_f^2/(4 J) = "
            f"{bang:.6g} rad). Allow tau_max >= {need:.6g} N m, a longer T_f "
            f"(>= {math.sqrt(4 * J * abs(self.dtheta) / self.tau_max):.6g} s) or a smaller angle.")

    # ---- solving
    def solve(self, guess: str = "sine", check: bool = True, verbose: bool = False,
              ipopt: dict | None = None, max_iter: int = 300, max_time: float = 600.0,
              accept_unconverged: bool = False) -> "SlewSolution":
        """Transcribe and solve with IPOPT.

        Parameters
        ----------
        guess : {"sine", "rigid"}
            Initial guess: the flexible response to the paper's sine torque for this slew
            (simulated with IDAS, clipped to ``tau_max``), or the rigid minimum-effort motion
            with an undeformed beam. The guess also sets the variables' scales.
        check : bool
            Decide feasibility upfront with :meth:`check_feasible`.
        verbose : bool
            Show IPOPT's iterations.
        ipopt : dict, optional
            Further IPOPT options (``tol``, ...).
        max_iter, max_time : int, float
            IPOPT's iteration and wall-time (s) limits.
        accept_unconverged : bool
            Return IPOPT's last iterate when it stops at an iteration or time limit (its
            ``stats["status"]`` says so) instead of raising; the verification simulation
            measures what that torque really does.

        Raises
        ------
        InfeasibleSlewError
            The slew cannot be made (upfront check, or IPOPT found the constraints infeasible).
        OptimizationError
            IPOPT stopped for another reason (iteration limit, restoration failure, ...).
        """
        if guess not in GUESSES:
            raise bad_value("guess", guess, f"one of {GUESSES}")
        if check:
            self.check_feasible()
        start = time.perf_counter()
        X0, u0 = _initial_guess(self, guess)
        guess_s = time.perf_counter() - start
        tr = _Transcription(self, _scales(self, X0))
        opts = {"ipopt.print_level": 5 if verbose else 0, "print_time": bool(verbose),
                "ipopt.sb": "yes", "ipopt.max_iter": int(max_iter), "ipopt.tol": 1e-9,
                "ipopt.acceptable_tol": 1e-8, "ipopt.acceptable_iter": 5,
                "ipopt.max_wall_time": float(max_time)}
        opts.update({k if k.startswith("ipopt.") else "ipopt." + k: v for k, v in (ipopt or {}).items()})
        solver = tr.solver(opts)
        build_s = time.perf_counter() - start - guess_s
        t0 = time.perf_counter()
        with watch_interrupts():                 # IPOPT ends on Ctrl-C with a status: raise it
            out = solver(x0=tr.pack(X0, np.clip(u0, tr.lbx[tr.nX:], tr.ubx[tr.nX:])),
                         lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg)
            solve_s = time.perf_counter() - t0
            st = solver.stats()
            raise_if_interrupted(f"IPOPT iteration {st.get('iter_count', '?')}")
        stats = {"status": st.get("return_status", "unknown"), "success": bool(st.get("success", False)),
                 "iterations": int(st.get("iter_count", -1)), "solve_s": solve_s, "build_s": build_s,
                 "guess_s": guess_s, "guess": guess, "variables": tr.nw, "constraints": tr.ng,
                 "objective": float(out["f"])}
        status = stats["status"]
        limits = ("Maximum_Iterations_Exceeded", "Maximum_WallTime_Exceeded", "Maximum_CpuTime_Exceeded")
        if not stats["success"] and not (accept_unconverged and status in limits):
            if status == "Infeasible_Problem_Detected" or (
                    status in ("Restoration_Failed", "Error_In_Step_Computation", "Maximum_Iterations_Exceeded")
                    and self._near_reach_limit()):
                raise InfeasibleSlewError(
                    f"IPOPT found no torque that makes the slew ({status} after {stats['iterations']} "
                    f"iterations): {self.describe()}. A rigid system reaches at most "
                    f"{self.rigid_reach():.6g} rad within these bounds; allow a larger tau_max or rate_max, "
                    "a longer T_f, or drop the terminal deformation condition.")
            raise OptimizationError(
                f"IPOPT stopped without a solution: {status} after {stats['iterations']} iterations "
                f"({solve_s:.1f} s): {self.describe()}. Hints: more iterations (max_iter), the other "
                "guess, more intervals or substeps, or looser bounds.", stats)
        return tr.solution(np.array(out["x"]).ravel(), stats)

    def _near_reach_limit(self) -> bool:
        reach = self.rigid_reach()
        return math.isfinite(reach) and abs(self.dtheta) > 0.98 * reach


def _grid(p: Slew) -> np.ndarray:
    """Times of the state columns: the start and the collocation points of every sub-interval
    (Radau's last point is the next start), then ``T_f``."""
    K, c = p.intervals * p.scheme.substeps, p.scheme.columns
    tau_c = p.scheme.coefficients()[0]
    local = tau_c[:c] if p.scheme.points == "legendre" else tau_c[1:]
    t = (np.repeat(np.arange(K), c) + np.tile(local, K)) * (p.T_f / K)
    return np.append(0.0, t) if p.scheme.points == "radau" else np.append(t, p.T_f)


def _initial_guess(p: Slew, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """States ``(2n x columns)`` and control values of the initial guess."""
    model = p.optimiser_model
    n, t = model.n, _grid(p)
    J = rigid_inertia(model)
    if kind == "sine":
        tau0 = sine_tau0(p.model, p.dtheta, p.T_f)
        if p.tau_max is not None:
            tau0 = float(np.clip(tau0, -p.tau_max, p.tau_max))
        if tau0 != 0.0:
            res = simulate(model, SineTorque(tau0, p.T_f), t=t, progress=False)
            X = np.hstack([res.q, res.qd]).T
        else:
            X = np.zeros((2 * n, t.size))
        fn = lambda t: tau0 * np.sin(2 * np.pi * t / p.T_f)
    else:
        c = 6 * J * p.dtheta / p.T_f**2
        lim = p.tau_max or np.inf
        fn = lambda t: np.clip(c * (1 - 2 * t / p.T_f), -lim, lim)
        X = np.zeros((2 * n, t.size))
        X[0] = c / J * (t**2 / 2 - t**3 / (3 * p.T_f))
        X[n] = c / J * (t - t**2 / p.T_f)
    if p.profile == "constant":                    # interval means
        g, gw = np.polynomial.legendre.leggauss(4)
        e = np.linspace(0, p.T_f, p.intervals + 1)
        tm = 0.5 * (e[:-1, None] + e[1:, None]) + 0.5 * p.h * g[None, :]
        u = (fn(tm) * gw).sum(axis=1) / 2
    else:
        u = fn(np.linspace(0, p.T_f, p.intervals + 1))
    return X, u


def _scales(p: Slew, X: np.ndarray) -> np.ndarray:
    """One scale a state: its largest magnitude in the guess, floored (deformation coordinates
    and rates differ by orders of magnitude: axial ~1e-5 m, transverse ~0.1 m)."""
    n = p.optimiser_model.n
    scale = np.max(np.abs(X), axis=1)
    angle = max(abs(p.dtheta), 1e-3)
    floor = np.full(2 * n, 1e-8)
    floor[0], floor[n] = angle, angle / p.T_f
    for group in (slice(1, n), slice(n + 1, 2 * n)):      # deformation, deformation rates
        top = scale[group].max(initial=0.0)
        floor[group] = max(1e-3 * top, 1e-9)
    return np.maximum(scale, floor)


class _Transcription:
    """The NLP of a :class:`Slew` for ``casadi.nlpsol``: states at every collocation point.

    Variables ``w = (vec(X / x_scale), U)``: ``X`` holds ``x = (q, qd)`` at ``t = 0`` and at
    the ``degree`` Radau points of each of the ``K`` collocation intervals (the last point
    of an interval is the first of the next); ``U`` the control values. Constraints: the
    collocation equations, interval by interval (``Xd[:n] = qd`` and the residual
    ``res(q, qd, Xd[n:], tau) = 0`` at every point), and the rate bounds; the initial and
    terminal conditions and the torque bounds are bounds on ``w``.

    The equations of one interval are one small ``SX`` Function whose Jacobian and
    Lagrangian Hessian are derived once and mapped over the intervals; the NLP's sparse
    derivatives are assembled from the blocks (differentiating the whole mapped graph
    instead costs a full sweep per colour and is ~10-50x slower).
    """

    def __init__(self, p: Slew, x_scale: np.ndarray):
        self.p = p
        model = p.optimiser_model
        n = model.n
        d, s, N = p.scheme.degree, p.scheme.substeps, p.intervals
        K = N * s
        self.K, self.d, self.n, self.N = K, d, n, N
        self.h = h = p.T_f / K
        tau_c, C, E = p.scheme.coefficients()
        c = p.scheme.columns                  # state columns a sub-interval owns
        nl = d + 2 if p.scheme.points == "legendre" else d + 1   # columns it reads
        self.x_scale = sx = np.asarray(x_scale, dtype=float)
        nv = 1 if p.profile == "constant" else 2
        nu = TorqueProfile.n_values(p.profile, N)
        self.nu = nu
        # times of the columns of X
        self.t = _grid(p)

        # --- one collocation interval, in SX
        P = ca.SX.sym("P", 2 * n, nl)
        v = ca.SX.sym("v", nv)
        S = ca.SX.sym("s", d)
        Pr = P * ca.repmat(ca.DM(sx), 1, nl)
        res = model.eom.residual
        eqs = []
        for j in range(1, d + 1):
            Xd = sum((C[r, j] / h) * Pr[:, r] for r in range(d + 1))
            u = v[0] if nv == 1 else v[0] * (1 - S[j - 1]) + v[1] * S[j - 1]
            eqs += [(Xd[:n] - Pr[n:, j]) / ca.DM(sx[n:]), res(Pr[:n, j], Pr[n:, j], Xd[n:], u)]
        if nl == d + 2:                         # continuity: the next start is x(1)
            eqs.append(P[:, d + 1] - sum(E[r] * P[:, r] for r in range(d + 1)))
        e = ca.vertcat(*eqs)
        z = ca.vertcat(ca.vec(P), v)
        lam = ca.SX.sym("lam", e.numel())
        F = ca.Function("interval", [P, v, S], [e], ["P", "v", "s"], ["e"])
        JF = ca.Function("interval_jac", [P, v, S], [ca.jacobian(e, z)], ["P", "v", "s"], ["jac"])
        HF = ca.Function("interval_hess", [P, v, S, lam], [ca.triu(ca.hessian(ca.dot(lam, e), z)[0])],
                         ["P", "v", "s", "lam"], ["hess"])
        ne, nz = e.numel(), z.numel()

        # --- global variables and the index maps of the intervals
        nX = 2 * n * (K * c + 1)
        self.nX, self.nw = nX, nX + nu
        w = ca.MX.sym("w", self.nw)
        Xh = ca.reshape(w[:nX], 2 * n, K * c + 1)
        U = w[nX:]
        cols = (np.arange(K)[:, None] * c + np.arange(nl)[None, :]).ravel()         # K nl
        ctrl = np.arange(K) // s
        vidx = (ctrl[:, None] + np.arange(nv)[None, :]).ravel()                    # K nv
        Sall = ca.DM(((np.arange(K)[None, :] % s) + tau_c[1:, None]) / s)         # d x K
        Pall = Xh[:, cols.tolist()]
        Vall = ca.reshape(U[vidx.tolist()], nv, K)
        # global index of every local variable of every interval (K x nz, increasing in a row)
        Ik = np.hstack([(cols.reshape(K, nl)[:, :, None] * 2 * n + np.arange(2 * n)).reshape(K, -1),
                        nX + vidx.reshape(K, nv)])
        g_coll = ca.vec(F.map(K)(Pall, Vall, Sall))
        ng_coll = ne * K

        # rate bounds: linear rows D U
        rows = [g_coll]
        self.lbg, self.ubg = [np.zeros(ng_coll)], [np.zeros(ng_coll)]
        D = None
        if p.rate_max is not None:
            D = np.diff(np.eye(nu), axis=0)
            rows.append(ca.mtimes(ca.DM(D), U))
            self.lbg.append(np.full(nu - 1, -p.rate_max * p.h))
            self.ubg.append(np.full(nu - 1, p.rate_max * p.h))
        g = ca.vertcat(*rows)
        self.lbg, self.ubg = np.concatenate(self.lbg), np.concatenate(self.ubg)

        # --- objective: effort (quadratic in U) and vibration energy at T_f
        J = rigid_inertia(model)
        tau_ref = p.tau_max or max(6 * J * abs(p.dtheta) / p.T_f**2, 1e-12)
        self.E_ref = max(J * p.dtheta**2 / p.T_f**2, 1e-12)
        xf_h, Us = ca.SX.sym("xf", 2 * n), ca.SX.sym("U", nu)
        xf = xf_h * ca.DM(sx)
        self.vib = vibration_energy(model)
        effort = _effort(p.profile, Us, p.h) / (tau_ref**2 * p.T_f)
        vib = self.vib(xf[:n], xf[n:]) / self.E_ref
        wf, wv = {"effort": (1.0, 0.0), "vibration": (VIBRATION_REGULARIZATION, 1.0),
                  "mixed": (1.0, p.weight)}[p.objective]
        fo = wf * effort + wv * vib
        if p.smoothing > 0 and nu > 1:          # int tau'^2 dt (linear) or sum of jumps^2 / h
            fo = fo + p.smoothing * ca.sumsqr(ca.diff(Us)) / p.h * p.T_f / tau_ref**2
        zf = ca.vertcat(xf_h, Us)
        Fo = ca.Function("objective", [xf_h, Us], [fo, effort, vib])
        Ho = ca.Function("objective_hess", [xf_h, Us], [ca.triu(ca.hessian(fo, zf)[0])])
        iof = np.concatenate([nX - 2 * n + np.arange(2 * n), nX + np.arange(nu)])
        f_all = Fo(w[nX - 2 * n:nX], U)
        f = f_all[0]
        self.parts = ca.Function("parts", [w], [f_all[1], f_all[2]])

        # --- derivatives assembled from blocks
        jsp = JF.sparsity_out(0)
        jr, jc = jsp.get_triplet()
        jr, jc = np.array(jr), np.array(jc)
        g_rows = (np.arange(K)[:, None] * ne + jr[None, :]).ravel()
        g_cols = Ik[:, jc].ravel()
        Jnz = JF.map(K)(Pall, Vall, Sall).nz[:]
        Jcoll = _assemble(Jnz, g_rows, g_cols, ng_coll, self.nw)
        if D is not None:
            Dg = np.zeros((nu - 1, self.nw))
            Dg[:, nX:] = D
            Jg = ca.vertcat(Jcoll, ca.DM(_csc(Dg)))
        else:
            Jg = Jcoll
        self.jac_g = ca.Function("nlp_jac_g", [w, ca.MX(0, 1)], [g, Jg], ["x", "p"], ["g", "jac_g_x"])
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
        hsp = HF.sparsity_out(0)
        hr, hc = (np.array(a) for a in hsp.get_triplet())
        Lall = ca.reshape(lam_g[:ng_coll], ne, K)
        Hnz = HF.map(K)(Pall, Vall, Sall, Lall).nz[:]
        H = _assemble(Hnz, Ik[:, hr].ravel(), Ik[:, hc].ravel(), self.nw, self.nw)
        if p.scheme.hessian == "objective":
            H = ca.MX(self.nw, self.nw)
        osp = Ho.sparsity_out(0)
        orr, occ = (np.array(a) for a in osp.get_triplet())
        if orr.size:
            H = H + lam_f * _assemble(Ho(w[nX - 2 * n:nX], U).nz[:], iof[orr], iof[occ], self.nw, self.nw)
        self.hess_lag = ca.Function("nlp_hess_l", [w, ca.MX(0, 1), lam_f, lam_g], [ca.triu(H)],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        self.nlp = {"x": w, "f": f, "g": g}

        # --- bounds
        lbx, ubx = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)
        lbx[:2 * n] = ubx[:2 * n] = 0.0                       # at rest, undeformed
        last = nX - 2 * n
        lbx[last] = ubx[last] = p.dtheta / sx[0]
        lbx[last + n] = ubx[last + n] = 0.0
        if p.rest_deformation:
            first = 1 if p.rest_deformation == "all" else 1 + model.energies.n_axial
            lbx[last + first:last + n] = ubx[last + first:last + n] = 0.0
            lbx[last + n + first:nX] = ubx[last + n + first:nX] = 0.0
        if p.tau_max is not None:
            lbx[nX:], ubx[nX:] = -p.tau_max, p.tau_max
        if p.rest_torque and p.profile == "linear":
            lbx[nX] = ubx[nX] = lbx[-1] = ubx[-1] = 0.0
        self.lbx, self.ubx = lbx, ubx
        self.ng = g.numel()

    def solver(self, opts: dict) -> ca.Function:
        return ca.nlpsol("slew", "ipopt", self.nlp, dict(opts, jac_g=self.jac_g, hess_lag=self.hess_lag))

    def pack(self, X: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.concatenate([(X / self.x_scale[:, None]).ravel(order="F"), u])

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = np.asarray(w, dtype=float).ravel()
        X = w[:self.nX].reshape(2 * self.n, -1, order="F") * self.x_scale[:, None]
        return X, w[self.nX:]

    def solution(self, w, stats: dict) -> "SlewSolution":
        p, n = self.p, self.n
        X, u = self.unpack(w)
        profile = TorqueProfile(p.profile, p.T_f, u)
        eff, vib = (float(v) for v in self.parts(w))
        stats = dict(stats, effort=profile.effort(), vibration_energy=vib * self.E_ref)
        q, qd = X[:n].T, X[n:].T
        outputs = p.optimiser_model.outputs
        outs = outputs.map(len(self.t))(q.T, qd.T)
        channels = {"theta": q[:, 0], "omega": qd[:, 0]}
        channels.update({k: np.array(v).ravel() for k, v in zip(outputs.name_out(), outs)})
        channels["torque"] = profile(np.minimum(self.t, p.T_f * (1 - 1e-12)))
        return SlewSolution(problem=p, torque=profile, t=self.t.copy(), q=q, qd=qd, channels=channels,
                            stats=stats)


def _csc(a: np.ndarray):
    import scipy.sparse as sp
    m = sp.csc_matrix(a)
    m.eliminate_zeros()
    return m


def _assemble(nz: ca.MX, rows: np.ndarray, cols: np.ndarray, nrow: int, ncol: int) -> ca.MX:
    """The sparse ``nrow x ncol`` matrix with ``nz[t]`` added at ``(rows[t], cols[t])``."""
    import scipy.sparse as sp
    T = rows.size
    key = sp.csc_matrix((np.ones(T), (rows, cols)), shape=(nrow, ncol))
    key.sum_duplicates()
    key.sort_indices()
    sparsity = ca.Sparsity(nrow, ncol, key.indptr.tolist(), key.indices.tolist())
    # position of each triplet among the nonzeros of the (column-major) result
    order = np.lexsort((rows, cols))
    pos = np.empty(T, dtype=int)
    first = np.r_[True, (np.diff(cols[order]) != 0) | (np.diff(rows[order]) != 0)]
    pos[order] = np.cumsum(first) - 1
    if key.nnz == T:          # a permutation
        inv = np.empty(T, dtype=int)
        inv[pos] = np.arange(T)
        return ca.MX(sparsity, nz[inv.tolist()])
    A = sp.csc_matrix((np.ones(T), (pos, np.arange(T))), shape=(key.nnz, T))
    return ca.MX(sparsity, ca.mtimes(ca.DM(A), nz))


# --------------------------------------------------------------------------- results

@dataclasses.dataclass(frozen=True)
class Verification:
    """An independent IDAS simulation of a torque and the residual vibration after ``T_f``.

    Attributes
    ----------
    simulation : SimulationResult
        From ``t = 0`` to ``T_f + after`` on a fine grid.
    residual_amplitude : float
        ``(max - min)/2`` of the tip ``u_y`` over ``[T_f, T_f + after]`` (m).
    final_angle : float
        Hub angle at ``T_f`` (rad).
    vibration_energy : float
        ``E_vib`` at ``T_f`` from the simulation (J).
    """

    label: str
    simulation: SimulationResult
    T_f: float
    after: float
    residual_amplitude: float
    final_angle: float
    final_rate: float
    vibration_energy: float
    simulate_s: float


def verify_torque(model: HubBeamModel, drive, T_f: float, after: float = 10.0, dt: float = 0.01,
                  rtol: float = 1e-7, atol: float = 1e-9, label: str = "") -> Verification:
    """Simulate ``drive`` with IDAS on ``[0, T_f + after]`` (step ``dt``, ``T_f`` on the grid)
    and measure the residual tip vibration after ``T_f``."""
    _finite(after, "after")
    _finite(dt, "dt")
    n1, n2 = max(1, round(T_f / dt)), max(1, round(after / dt))
    grid = np.concatenate([np.linspace(0.0, T_f, n1 + 1), T_f + np.linspace(0.0, after, n2 + 1)[1:]])
    start = time.perf_counter()
    res = simulate(model, drive, t=grid, solver="idas", rtol=rtol, atol=atol, progress=False,
                   label=label or None)
    elapsed = time.perf_counter() - start
    i_f = n1
    E = float(vibration_energy(model)(res.q[i_f], res.qd[i_f]))
    return Verification(label=label, simulation=res, T_f=T_f, after=after,
                        residual_amplitude=res.amplitude("tip_uy", T_f, T_f + after),
                        final_angle=float(res["theta"][i_f]), final_rate=float(res["omega"][i_f]),
                        vibration_energy=E, simulate_s=elapsed)


@dataclasses.dataclass(frozen=True)
class SlewSolution:
    """The optimised torque, the optimiser's trajectory (on its collocation grid) and IPOPT's
    statistics (``status``, ``success``, ``iterations``, ``solve_s``, ``build_s``, ``objective``,
    ``effort``, ``vibration_energy``: the optimiser's own prediction at ``T_f``)."""

    problem: Slew
    torque: TorqueProfile
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    channels: dict
    stats: dict

    def __getitem__(self, name: str) -> np.ndarray:
        return self.t if name == "t" else self.channels[name]

    def verify(self, after: float = 10.0, dt: float = 0.01, **kwargs) -> Verification:
        """Re-simulate the optimised torque with IDAS (see :func:`verify_torque`)."""
        return verify_torque(self.problem.model, self.torque.drive(), self.problem.T_f, after, dt,
                             label="optimised", **kwargs)


@dataclasses.dataclass(frozen=True)
class SlewReport:
    """An optimised slew next to the paper's sine torque with the same slew, both verified."""

    solution: SlewSolution
    optimised: Verification
    baseline: Verification
    baseline_tau0: float

    @property
    def residual_amplitude(self) -> float:
        return self.optimised.residual_amplitude

    @property
    def baseline_residual_amplitude(self) -> float:
        return self.baseline.residual_amplitude

    @property
    def reduction(self) -> float:
        """Baseline residual amplitude over the optimised one."""
        a = self.residual_amplitude
        return self.baseline_residual_amplitude / a if a > 0 else math.inf

    def to_dict(self) -> dict:
        """The CLI's JSON: the verification simulation of the optimised torque, both residual
        amplitudes, and IPOPT's statistics."""
        sim = self.optimised.simulation
        st = self.solution.stats
        p = self.solution.problem
        return {"t": sim.t.tolist(), "tau": sim["torque"].tolist(), "theta": sim["theta"].tolist(),
                "tip_uy": sim["tip_uy"].tolist(),
                "residual_amplitude": self.residual_amplitude,
                "baseline_residual_amplitude": self.baseline_residual_amplitude,
                "status": st["status"], "iterations": st["iterations"],
                "solve_s": st["solve_s"], "build_s": st["build_s"],
                "reduction": self.reduction, "baseline_tau0": self.baseline_tau0,
                "control": {"profile": p.profile, "intervals": p.intervals,
                            "edges": self.solution.torque.edges.tolist(),
                            "values": self.solution.torque.values.tolist()},
                "dtheta": p.dtheta, "T_f": p.T_f, "tau_max": p.tau_max, "rate_max": p.rate_max,
                "objective": p.objective, "window": [p.T_f, p.T_f + self.optimised.after],
                "final_angle": self.optimised.final_angle,
                "baseline_final_angle": self.baseline.final_angle,
                "vibration_energy": self.optimised.vibration_energy,
                "baseline_vibration_energy": self.baseline.vibration_energy,
                "predicted_vibration_energy": st["vibration_energy"],
                "effort": st["effort"], "baseline_effort": self.baseline_tau0**2 * p.T_f / 2,
                "basis": p.model.basis.name, "dofs": p.model.dofs,
                "optimiser_model": p.optimiser_model.basis.describe(),
                "optimiser_dofs": p.optimiser_model.dofs, "scheme": p.scheme.describe(),
                "smoothing": p.smoothing}

    def summary(self) -> str:
        st, p = self.solution.stats, self.solution.problem
        return "\n".join([
            p.describe(),
            f"IPOPT: {st['status']}, {st['iterations']} iterations, {st['solve_s']:.1f} s "
            f"(build {st['build_s']:.1f} s, guess {st['guess_s']:.1f} s, {st['variables']} variables; "
            f"optimiser's model: {p.optimiser_model.dofs} DOFs, verified on {p.model.dofs} DOFs)",
            f"effort int tau^2 dt: optimised {st['effort']:.4g}, sine {self.baseline_tau0**2 * p.T_f / 2:.4g} "
            "N^2 m^2 s",
            f"verification (IDAS, {self.optimised.after:g} s after T_f): final angle optimised "
            f"{self.optimised.final_angle:.6f} rad, sine {self.baseline.final_angle:.6f} rad",
            f"residual tip u_y amplitude: optimised {self.residual_amplitude:.3e} m, sine "
            f"(tau0 = {self.baseline_tau0:.4g} N m) {self.baseline_residual_amplitude:.3e} m, "
            f"reduction {self.reduction:.0f}x",
        ])

    def plot(self, path=None):
        """Torque, hub angle and tip ``u_y`` of the optimised and the sine torque; the last
        panel zooms on the residual vibration after ``T_f``."""
        import matplotlib.pyplot as plt

        from .plotting import save_figure
        T_f = self.solution.problem.T_f
        fig, axes = plt.subplots(4, 1, figsize=(7.5, 9.5))
        for v, style in ((self.baseline, dict(color="0.5", lw=1.2, ls="--")),
                         (self.optimised, dict(color="C0", lw=1.3))):
            r = v.simulation
            name = f"{v.label}: residual {v.residual_amplitude:.2e} m"
            axes[0].plot(r.t, r["torque"], label=v.label, **style)
            axes[1].plot(r.t, r["theta"], label=v.label, **style)
            axes[2].plot(r.t, r["tip_uy"], label=name, **style)
            m = r.window(T_f, T_f + v.after)
            axes[3].plot(r.t[m], r["tip_uy"][m] * 1e3, label=name, **style)
        axes[0].plot(self.solution.t, self.solution["torque"], ".", ms=2, color="C1",
                     label="optimiser's collocation points")
        for ax, ylab in zip(axes, (r"hub torque $\tau$ (N m)", r"hub angle $\theta$ (rad)",
                                   r"tip $u_y$ (m)", r"tip $u_y$ after $T_f$ (mm)")):
            ax.set_ylabel(ylab)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        for ax in axes[:3]:
            ax.axvline(T_f, color="k", lw=0.6, alpha=0.5)
        axes[-1].set_xlabel("t (s)")
        axes[0].set_title(f"rest-to-rest slew {self.solution.problem.dtheta:.4g} rad in {T_f:g} s "
                          f"(IDAS verification)", fontsize=10)
        return save_figure(fig, path, dpi=120)


def compare(solution: SlewSolution, after: float = 10.0, dt: float = 0.01, baseline_tau0: float | None = None,
            **kwargs) -> SlewReport:
    """Verify an optimised slew and the paper's sine torque ``tau0 sin(2 pi t/T_f)`` for the
    same slew (``tau0 = 2 pi J dtheta / T_f^2`` unless given) in the same way."""
    p = solution.problem
    tau0 = sine_tau0(p.model, p.dtheta, p.T_f) if baseline_tau0 is None else float(baseline_tau0)
    opt = solution.verify(after, dt, **kwargs)
    base = verify_torque(p.model, SineTorque(tau0, p.T_f), p.T_f, after, dt, label="sine", **kwargs)
    return SlewReport(solution=solution, optimised=opt, baseline=base, baseline_tau0=tau0)


def optimize_slew(model: HubBeamModel, dtheta: float, T_f: float, **options) -> SlewSolution:
    """One call: ``Slew(model, dtheta, T_f, **problem_options).solve(**solve_options)``.

    ``guess``, ``check``, ``verbose``, ``ipopt``, ``max_iter``, ``max_time`` and
    ``accept_unconverged`` go to :meth:`Slew.solve`;
    the rest are :class:`Slew` fields.
    """
    solve_keys = ("guess", "check", "verbose", "ipopt", "max_iter", "max_time", "accept_unconverged")
    solve_opts = {k: options.pop(k) for k in solve_keys if k in options}
    return Slew(model, dtheta, T_f, **options).solve(**solve_opts)
