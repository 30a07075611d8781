"""The optimisation problem: a rest-to-rest slew built step by step (:class:`Slew`), its copies
for a robust profile and its feasibility; :mod:`~symbeam.control.optimize.solve` solves it."""

from __future__ import annotations

import dataclasses
import itertools
import math
import time

import numpy as np

from ...errors import bad_value, finite_number
from ...model.hub_beam import HubBeamModel
from .collocation import Collocation
from .measures import rigid_inertia
from .profile import PROFILES, TorqueProfile
from .reduction import Reduction
from .robustness import MAX_COPIES, RobustParameter, exchange
from .mintime import minimum_time
from .solve import GUESSES, InfeasibleSlewError, choose_kinematics, solve

OBJECTIVES = ("effort", "vibration", "mixed", "time")
ROBUST_MEASURES = ("worst", "sum")
@dataclasses.dataclass(frozen=True)
class Slew:
    """A rest-to-rest slew of the hub by ``dtheta`` (rad) in ``T_f`` (s), torque as control.

    Build it step by step (every step returns a new problem) and call :meth:`solve`.

    Parameters
    ----------
    model : HubBeamModel
        The model the torque is for: verified on, and (``corrections``) corrected by.
    dtheta, T_f : float
        Slew angle (rad) and manoeuvre time (s; with ``objective="time"`` the initial guess of
        the time). The system starts at rest, undeformed.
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
    objective : {"effort", "vibration", "mixed", "time"}
        ``time``: the shortest manoeuvre whose vibration energy at its end stays below
        ``max_vibration`` (the terminal deformation conditions are replaced by that bound).
    weight : float
        Weight of the normalised vibration energy in ``mixed``.
    smoothing : float
        Weight of the normalised torque rate ``T_f int tau'^2 dt / tau_ref^2`` added to any
        objective (default 0.01; 0 for the pure objectives). A little gives a smooth torque that excites the
        modes the optimiser's reduced model leaves out far less, and a better conditioned NLP.
    rest_deformation : bool or {"transverse", "all"}
        Also require zero deformation and deformation rates (of the optimiser's model) at
        ``T_f``: the transverse coordinates (``True`` or ``"transverse"``) or all of them
        (``"all"``, the default). Of several copies only the nominal one (:meth:`nominal_copy`),
        the others' vibration energies minimised; not with ``objective="time"``.
    rest_torque : bool
        ``tau(0) = tau(T_f) = 0`` (linear profile only): no torque step at either end, so
        that the beam, at rest at ``T_f``, stays at rest when the torque is removed.
    reduction : Reduction or None
        The model the optimiser works on (default: 3 free-hub bending modes of ``model``'s
        basis, no axial mode); ``None``: ``model`` itself (large, dense NLP: slow).
    scheme : Collocation
    corrections : int
        At most this many corrections of the reduced model by ``model`` (see
        :mod:`symbeam.control.optimize.solve`): ``0`` optimises the reduction alone.
    robust : tuple of RobustParameter
        Parameters of ``model`` (beam, hub or tip: any of :attr:`HubBeamModel.parameter_names`)
        that the torque must tolerate; one copy of the dynamics for every combination of their
        values, all sharing the torque.
    robust_measure : {"worst", "sum"}
        What a robust problem minimises: the largest of the copies' vibration energies or
        their mean.
    robust_exchange : bool
        Solve a robust problem by exchange (:func:`~symbeam.control.optimize.robustness.exchange`):
        copies added where the torque leaves the given model more than at its copies.
    max_vibration : float or None
        The bound on the vibration energy (J) of ``objective="time"``; default ``1e-6`` times
        ``J dtheta^2 / T_f^2``.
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
    corrections: int = 6
    robust: tuple = ()
    robust_measure: str = "worst"
    robust_exchange: bool = True
    max_vibration: float | None = None

    def __post_init__(self):
        if not isinstance(self.model, HubBeamModel):
            raise bad_value("model", self.model, "a HubBeamModel")
        finite_number(self.dtheta, "dtheta", "a finite angle (rad)", positive=False)
        finite_number(self.T_f, "T_f")
        if self.profile not in PROFILES:
            raise bad_value("profile", self.profile, f"one of {PROFILES}")
        if not (isinstance(self.intervals, int) and not isinstance(self.intervals, bool)
                and 2 <= self.intervals <= 2000):
            raise bad_value("intervals", self.intervals, "an integer in 2..2000")
        for name in ("tau_max", "rate_max", "max_vibration"):
            if getattr(self, name) is not None:
                finite_number(getattr(self, name), name, "None or a finite number > 0")
        if self.objective not in OBJECTIVES:
            raise bad_value("objective", self.objective, f"one of {OBJECTIVES}")
        for name in ("weight", "smoothing"):
            finite_number(getattr(self, name), name, "a finite number >= 0", positive=False)
            if getattr(self, name) < 0:
                raise bad_value(name, getattr(self, name), "a finite number >= 0")
        if self.rest_deformation not in (False, True, "transverse", "all"):
            raise bad_value("rest_deformation", self.rest_deformation, "False, True, 'transverse' or 'all'")
        if self.rest_torque not in (False, True):
            raise bad_value("rest_torque", self.rest_torque, "True or False")
        if self.reduction is not None and not isinstance(self.reduction, Reduction):
            raise bad_value("reduction", self.reduction, "None or a Reduction")
        if not isinstance(self.scheme, Collocation):
            raise bad_value("scheme", self.scheme, "a Collocation")
        if not (isinstance(self.corrections, int) and not isinstance(self.corrections, bool)
                and 0 <= self.corrections <= 50):
            raise bad_value("corrections", self.corrections, "an integer in 0..50")
        if self.robust_measure not in ROBUST_MEASURES:
            raise bad_value("robust_measure", self.robust_measure, f"one of {ROBUST_MEASURES}")
        if self.robust_exchange not in (False, True):
            raise bad_value("robust_exchange", self.robust_exchange, "True or False")
        self._check_robust()

    def _check_robust(self) -> None:
        names = [r.name for r in self.robust if isinstance(r, RobustParameter)]
        if len(names) != len(self.robust):
            raise bad_value("robust", self.robust, "a tuple of RobustParameter")
        allowed = self.model.parameter_names
        for r in self.robust:
            if r.name not in allowed:
                raise bad_value("robust", r.name, f"a parameter of the model, one of {allowed}"
                                if allowed else "a parameter of a parametric model (this one has its numbers baked in)")
            if dict(zip(allowed, self.model.parameter_values))[r.name] == 0:
                raise bad_value("robust", r.name, "a parameter whose nominal value is not 0 (the range is "
                                "factors of it)")
        if len(set(names)) != len(names):
            raise bad_value("robust", names, "each parameter once")
        if math.prod(len(r.factors) for r in self.robust) > MAX_COPIES:
            raise bad_value("robust", [f"{r.name}:{r.count}" for r in self.robust],
                            f"at most {MAX_COPIES} copies of the dynamics in all (the product of the counts)")

    # ---- the builder grammar
    def control(self, profile: str = "constant", intervals: int = 50, tau_max: float | None = None,
                rate_max: float | None = None) -> "Slew":
        """The torque parametrisation and its bounds."""
        return dataclasses.replace(self, profile=profile, intervals=intervals, tau_max=tau_max,
                                   rate_max=rate_max)

    def minimize(self, objective: str = "mixed", weight: float | None = None,
                 smoothing: float | None = None, max_vibration: float | None = None) -> "Slew":
        """``effort``, ``vibration``, ``mixed`` (``effort + weight * vibration``) or ``time``
        (with the vibration energy below ``max_vibration``), plus ``smoothing`` times the
        normalised torque rate ``T_f int tau'^2 dt / tau_ref^2``."""
        return dataclasses.replace(self, objective=objective,
                                   weight=self.weight if weight is None else weight,
                                   smoothing=self.smoothing if smoothing is None else smoothing,
                                   max_vibration=max_vibration)

    def terminal(self, deformation: bool | str = "all", torque: bool = True) -> "Slew":
        """Require (or not) a beam at rest relative to the hub and undeformed at ``T_f``:
        ``True`` or ``"transverse"`` fixes the transverse coordinates and rates, ``"all"``
        the axial ones too. ``torque``: ``tau(0) = tau(T_f) = 0`` (linear profile)."""
        return dataclasses.replace(self, rest_deformation=deformation, rest_torque=torque)

    def reduce(self, transverse_modes: int | None = 3, axial_modes: int = 0, hub: str = "free",
               corrections: int | None = None, kinematics: str = "auto") -> "Slew":
        """Optimise on ``transverse_modes`` bending and ``axial_modes`` axial modes of the
        model (see :class:`Reduction`; ``kinematics`` those of an exact model's), corrected at
        most ``corrections`` times by the model; ``None``: on the model itself."""
        red = None if transverse_modes is None else Reduction(transverse_modes, axial_modes, hub, kinematics)
        return dataclasses.replace(self, reduction=red,
                                   corrections=self.corrections if corrections is None else corrections)

    def make_robust(self, *parameters: RobustParameter | str, measure: str = "worst", exchange: bool = True) -> "Slew":
        """One torque for several copies of the dynamics: ``make_robust("E=0.9:1.1:3")``."""
        robust = tuple(RobustParameter.parse(r) if isinstance(r, str) else r for r in parameters)
        return dataclasses.replace(self, robust=robust, robust_measure=measure, robust_exchange=exchange)

    def method(self, scheme: Collocation) -> "Slew":
        return dataclasses.replace(self, scheme=scheme)

    # ---- derived quantities
    @property
    def optimiser_model(self) -> HubBeamModel:
        """The model the optimiser's collocation uses (:attr:`reduction` of :attr:`model`)."""
        return self.model if self.reduction is None else self.reduction.apply(self.model)

    @property
    def h(self) -> float:
        """Control interval length (s)."""
        return self.T_f / self.intervals

    @property
    def inertia(self) -> float:
        return rigid_inertia(self.model)

    def copies(self) -> list[dict[str, float]]:
        """The parameter values of every copy of the dynamics (``{name: value}``; one copy, the
        nominal values, unless robust)."""
        nominal = dict(zip(self.model.parameter_names, self.model.parameter_values))
        grids = [[(r.name, f * nominal[r.name]) for f in r.factors] for r in self.robust]
        return [dict(nominal, **dict(combo)) for combo in itertools.product(*grids)]

    def copy_models(self) -> list[HubBeamModel]:
        """:attr:`model` with the parameters of each copy (one derivation: :meth:`HubBeamModel.with_parameters`)."""
        return [self.model.with_parameters(c) for c in self.copies()]

    def vibration_bound(self) -> float:
        """The vibration energy bound (J) of ``objective="time"``."""
        if self.max_vibration is not None:
            return self.max_vibration
        return 1e-6 * self.inertia * self.dtheta**2 / self.T_f**2

    def time_bounds(self) -> tuple[float, float]:
        """The manoeuvre times a minimum-time problem searches: from the rigid bang-bang time
        ``2 sqrt(J |dtheta| / tau_max)`` (no flexible slew is faster) to four times ``T_f``."""
        rigid = 2 * math.sqrt(self.inertia * abs(self.dtheta) / self.tau_max)
        return rigid, max(4 * self.T_f, 2 * rigid)

    def describe(self) -> str:
        bounds = f"|tau| <= {self.tau_max:g} N m" if self.tau_max else "unbounded torque"
        if self.rate_max:
            bounds += f", |tau'| <= {self.rate_max:g} N m/s"
        what = (f"shortest time with vibration energy <= {self.vibration_bound():.3g} J"
                if self.objective == "time" else self.objective)
        return (f"rest-to-rest slew by {self.dtheta:g} rad in {self.T_f:g} s; {self.profile} torque on "
                f"{self.intervals} intervals, {bounds}; minimise {what}"
                + (f" (weight {self.weight:g})" if self.objective == "mixed" else "")
                + (f" + {self.smoothing:g} x torque rate" if self.smoothing else "")
                + (("; the nominal copy undeformed at T_f" if self.robust else "; undeformed at T_f")
                   if self.held_coordinates().size else "")
                + ("; tau(0) = tau(T_f) = 0" if self.rest_torque and self.profile == "linear" else "")
                + (f"; robust ({self.robust_measure}) over {len(self.copies())} copies: "
                   + ", ".join(f"{r.name} x {r.low:g}..{r.high:g}" for r in self.robust) if self.robust else "")
                + (f"; optimised on {self.reduction.describe()}, corrected by the model at most "
                   f"{self.corrections} times" if self.reduction else "")
                + f"; {self.scheme.describe()}; {self.model!r}")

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
        # in units of tau_max (a bound of 1e20 N m and more must not lose the reach to round-off)
        reach = (w * (T - t)) @ B / J          # theta(T) = int (T - t) tau dt / J
        rest = (w @ B) / J                     # theta'(T) = int tau dt / J
        n = B.shape[1]
        A_ub = b_ub = None
        if self.rate_max is not None and n > 1:
            D = np.diff(np.eye(n), axis=0)
            A_ub = np.vstack([D, -D])
            b_ub = np.full(2 * (n - 1), self.rate_max * h / self.tau_max)
        bounds = [(-1.0, 1.0)] * n
        if self.rest_torque and kind == "linear":
            bounds[0] = bounds[-1] = (0.0, 0.0)
        lp = linprog(-reach, A_ub=A_ub, b_ub=b_ub, A_eq=rest[None, :], b_eq=[0.0],
                     bounds=bounds, method="highs")
        return float(-lp.fun) * self.tau_max if lp.status == 0 else 0.0

    def nominal_copy(self) -> int | None:
        """The index in :meth:`copies` of the copy at the nominal parameters (``0`` unless
        robust; ``None`` when no copy is nominal, an even count): the copy that ends at rest
        (:meth:`held_coordinates`), as the nominal slew does. The other copies' vibration
        energies are minimised; when the nominal copy is held at rest their hub's angle and rate
        at ``T_f`` are left free (their rigid rotation is the nominal copy's: the angular
        momentum ``int tau dt`` and the rigid inertia do not depend on the parameters)."""
        factors = [np.array(list(combo)) for combo in itertools.product(*(r.factors for r in self.robust))]
        at = [k for k, f in enumerate(factors) if np.allclose(f, 1.0, rtol=0, atol=1e-12)]
        return at[0] if at else None

    def held_coordinates(self) -> np.ndarray:
        """Indices in the optimiser's model's ``q`` of the coordinates the nominal copy
        (:meth:`nominal_copy`) holds at rest at ``T_f`` (with their rates) by
        :attr:`rest_deformation`: every beam's deformation (``"all"``) or its transverse
        coordinates; none with ``objective="time"`` or without a nominal copy."""
        if not self.rest_deformation or self.nominal_copy() is None or self.objective == "time":
            return np.zeros(0, dtype=int)
        model = self.optimiser_model
        q = np.arange(1, model.n)
        return q if self.rest_deformation == "all" else np.setdiff1d(q, model.axial_coordinates)

    def _check_controls(self) -> None:
        N = self.intervals
        held = self.held_coordinates().size
        conditions = 2 + 2 * held
        fixed = 2 if self.rest_torque and self.profile == "linear" else 0
        free = (N + 1 if self.profile == "linear" else N) - fixed
        if conditions > free:
            need = conditions + fixed - (1 if self.profile == "linear" else 0)
            raise bad_value("intervals", N, f"at least {need} for the {conditions} terminal conditions (the hub's angle "
                            f"and rate, and {held} coordinates of the optimiser's model held at rest, with their rates) "
                            f"that the {self.profile} torque's {free} free values must meet; or fewer modes, or no "
                            "terminal deformation conditions (terminal(False), --free-end)")

    def check_feasible(self) -> None:
        """Raise :class:`InfeasibleSlewError` if even a rigid system cannot make the slew.

        Without a rate bound and with a continuous-time torque the rigid bound is
        ``|dtheta| <= tau_max T_f^2 / (4 J)`` (bang-bang); :meth:`rigid_reach` gives the
        bound of the chosen parametrisation. The flexible system's reach differs from the
        rigid one only through the deformation, which vanishes at rest. A minimum-time problem
        is feasible at a long enough time: not checked.

        Also refused (``ValueError``): more terminal conditions than the torque has free values
        (the hub's angle and rate, and with :attr:`rest_deformation` each held coordinate of the
        optimiser's model and its rate): the torque cannot meet them all, and IPOPT would spend
        its iterations on an overconstrained problem.
        """
        if self.objective == "time":
            return
        self._check_controls()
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

    def solve(self, guess: str = "sine", check: bool = True, verbose: bool = False, ipopt: dict | None = None,
              max_iter: int = 300, max_time: float = 600.0, accept_unconverged: bool = False, progress=None):
        """Transcribe, solve with IPOPT and correct (see :func:`symbeam.control.optimize.solve.solve`; a
        minimum-time problem by :func:`symbeam.control.optimize.mintime.minimum_time`)."""
        if guess not in GUESSES:
            raise bad_value("guess", guess, f"one of {GUESSES}")
        finite_number(max_time, "max_time", "a finite wall-time limit > 0 (s)")
        if not (isinstance(max_iter, int) and not isinstance(max_iter, bool) and max_iter >= 1):
            raise bad_value("max_iter", max_iter, "an integer >= 1")
        if ipopt is not None and not (isinstance(ipopt, dict) and all(
                isinstance(k, str) and isinstance(v, (str, int, float)) and not isinstance(v, bool)
                for k, v in ipopt.items())):
            raise bad_value("ipopt", ipopt, "a dict of IPOPT option names and their values (str, int or float)")
        if self.objective == "time" and self.tau_max is None:
            raise bad_value("tau_max", self.tau_max, "a torque bound (N m) with objective='time'")
        if check:
            self.check_feasible()
        options = dict(guess=guess, verbose=verbose, ipopt=ipopt, max_iter=max_iter, max_time=max_time,
                       accept_unconverged=accept_unconverged)
        began = time.perf_counter()
        problem, tried = choose_kinematics(self, **options)
        chosen_s = time.perf_counter() - began
        options["started"] = began                # the progress lines count the optimisation's time
        if self.objective == "time":
            sol = minimum_time(problem, progress=progress, **options)
        elif problem.robust and problem.robust_exchange:     # started from the last round's torque, corrected
            sol = exchange(problem, lambda q, last: solve(q, progress=progress, corrected=last is not None,
                                                          **dict(options, guess=last or guess)), max_time=max_time)
        else:
            sol = solve(problem, progress=progress, **options)
        if tried:
            sol.stats["kinematics"] = dict(tried, seconds=chosen_s)
        return sol


def optimize_slew(model: HubBeamModel, dtheta: float, T_f: float, **options):
    """One call: ``Slew(model, dtheta, T_f, **problem_options).solve(**solve_options)``.

    ``guess``, ``check``, ``verbose``, ``ipopt``, ``max_iter``, ``max_time``,
    ``accept_unconverged`` and ``progress`` go to :meth:`Slew.solve`; the rest are
    :class:`Slew` fields.
    """
    solve_keys = ("guess", "check", "verbose", "ipopt", "max_iter", "max_time", "accept_unconverged", "progress")
    solve_opts = {k: options.pop(k) for k in solve_keys if k in options}
    return Slew(model, dtheta, T_f, **options).solve(**solve_opts)
