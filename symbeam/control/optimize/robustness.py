"""How well torques tolerate parameters off their nominal values: the parameters a robust slew
tolerates (:class:`RobustParameter`), the exchange that adds copies where a robust torque leaves
more than its copies (:func:`exchange`), and the residual vibration of each torque, verified
at parameter values across the robust problem's ranges (between its copies too)."""

from __future__ import annotations

import dataclasses
import itertools
import math
import time

import numpy as np

from ...errors import bad_value, finite_number
from .correction import integrator, kept_response, respond, response_times
from .measures import vibration_energy
from .verify import residual_after, verify_torque

#: At most this many parameter points are checked (a grid over several parameters is thinned).
MAX_POINTS = 25
#: At most this many copies of the dynamics in a robust problem.
MAX_COPIES = 27
#: The exchange adds a check point as a copy when the given model's vibration energy at T_f there
#: exceeds the copies' largest by more than this factor (ten times their residual amplitude).
EXCHANGE_FACTOR = 100.0
#: A solve after an addition, started from the last torque, is corrected at most this many times
#: (the first along the model's response to that torque).
EXCHANGE_CORRECTIONS = 2


@dataclasses.dataclass(frozen=True)
class RobustParameter:
    """A parameter of the model that the torque must tolerate: ``count`` values from ``low`` to
    ``high`` times its nominal value (one copy of the dynamics each), and the factors ``added``
    between them by :func:`exchange`."""

    name: str
    low: float
    high: float
    count: int
    added: tuple = ()

    def __post_init__(self):
        for key in ("low", "high"):
            finite_number(getattr(self, key), key, "a finite factor > 0 of the nominal value")
        if self.low > self.high:
            raise bad_value("low", self.low, f"at most high = {self.high}")
        if not (isinstance(self.count, int) and not isinstance(self.count, bool) and 1 <= self.count <= MAX_COPIES):
            raise bad_value("count", self.count, f"an integer in 1..{MAX_COPIES}")
        if self.count > 1 and self.low == self.high:        # copies at one value are one copy
            raise bad_value("high", self.high, f"above low = {self.low} for {self.count} copies (or count = 1)")
        if not all(isinstance(f, float) and self.low <= f <= self.high for f in self.added):
            raise bad_value("added", self.added, f"a tuple of factors (float) in {self.low}..{self.high}")

    @property
    def factors(self) -> np.ndarray:
        """The copies' factors: the ``count`` spread over the range and the ``added``, in order."""
        return np.union1d(np.linspace(self.low, self.high, self.count), self.added)

    @classmethod
    def parse(cls, text: str) -> "RobustParameter":
        """``NAME=LO:HI:COUNT``, e.g. ``E=0.9:1.1:3``."""
        form = "NAME=LO:HI:COUNT, e.g. E=0.9:1.1:3 (factors of the nominal value)"
        try:
            name, rng = text.split("=")
            lo, hi, count = rng.split(":")
            lo, hi, count = float(lo), float(hi), int(count)
        except ValueError:
            raise bad_value("robust", text, form) from None
        try:
            return cls(name.strip(), lo, hi, count)
        except ValueError as err:              # said of the text given, its part named as in the form
            part = {"low": "LO", "high": "HI", "count": "COUNT"}[str(err).partition("=")[0]]
            raise bad_value("robust", text, f"{form}, {part} {str(err).partition('is not allowed: ')[2]}") from None


@dataclasses.dataclass(frozen=True)
class RobustCheck:
    """Residual tip vibration amplitudes (m) of torques at parameter values.

    Attributes
    ----------
    names : tuple of str
        The parameters varied.
    factors : ndarray
        ``(points, len(names))``: each point's values as factors of the nominal ones.
    residuals : dict
        Label (``"robust"``, ``"nominal"``, ...) -> residual amplitude at each point.
    """

    names: tuple[str, ...]
    factors: np.ndarray
    residuals: dict

    def worst(self, label: str) -> float:
        """The largest residual amplitude of ``label``'s torque over the points (m)."""
        return float(np.max(self.residuals[label]))

    def to_dict(self) -> dict:
        return {"parameters": list(self.names), "factors": self.factors.tolist(),
                "residual_amplitude": {k: np.asarray(v).tolist() for k, v in self.residuals.items()},
                "worst": {k: self.worst(k) for k in self.residuals}}

    def plot(self, path=None):
        """Residual amplitude against the (first) parameter's factor, one line a torque."""
        import matplotlib.pyplot as plt

        from ...simulation.plotting import save_figure
        fig, ax = plt.subplots(figsize=(6.5, 3.6))
        x = self.factors[:, 0]
        order = np.argsort(x, kind="stable")
        for label, r in self.residuals.items():
            ax.semilogy(x[order], np.asarray(r)[order], "o-", ms=4, label=f"{label}: worst {self.worst(label):.2e} m")
        ax.set_xlabel(f"{self.names[0]} / nominal")
        ax.set_ylabel("residual tip $u_y$ amplitude (m)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        return save_figure(fig, path, dpi=120)


def check_points(robust, points: int | None = None) -> tuple[tuple[str, ...], np.ndarray]:
    """Parameter points across the ranges of ``robust`` (a tuple of
    :class:`~symbeam.control.optimize.RobustParameter`): ``points`` values of each, by default
    ``2 count - 1`` (its copies and the midpoints between them; at least 5), every combination,
    thinned to :data:`MAX_POINTS`."""
    if points is not None and not (isinstance(points, int) and not isinstance(points, bool)
                                   and 2 <= points <= MAX_POINTS):
        raise bad_value("points", points, f"an integer in 2..{MAX_POINTS} (values of each parameter checked)")
    names = tuple(r.name for r in robust)
    grids = [np.linspace(r.low, r.high, points or max(2 * r.count - 1, 5)) for r in robust]
    points = np.array(list(itertools.product(*grids)))
    if len(points) > MAX_POINTS:
        points = points[np.unique(np.linspace(0, len(points) - 1, MAX_POINTS).round().astype(int))]
    return names, points


def robust_check(problem, torques: dict, after: float = 10.0, dt: float = 0.01, points: int | None = None,
                 verified: dict | None = None, **kwargs) -> RobustCheck:
    """The residual vibration of each of ``torques`` (label -> :class:`TorqueProfile`) on
    ``problem.model`` (a robust :class:`~symbeam.control.optimize.Slew`) at the points of
    :func:`check_points` (``points`` values of each parameter), verified by
    :func:`~symbeam.control.optimize.verify_torque`. ``verified``: label ->
    :class:`~symbeam.control.optimize.Verification` of that torque on ``problem.model`` itself
    (the same ``after``, ``dt`` and ``kwargs``), taken for the nominal point's. Where the
    corrections or the exchange simulated a torque to ``T_f`` at a point
    (:func:`~symbeam.control.optimize.correction.kept_response`, by the verifications'
    integrator at their tolerances), only the vibration after ``T_f`` is simulated, from its end
    (:func:`~symbeam.control.optimize.verify.residual_after`)."""
    names, points = check_points(problem.robust, points)
    model, verified = problem.model, verified or {}
    nominal = dict(zip(model.parameter_names, model.parameter_values))
    # the verifications' integrator and tolerances the corrections'?
    alike = integrator(kwargs.get("compiled", False), kwargs.get("rtol"), kwargs.get("atol")) == integrator()
    residuals = {label: [] for label in torques}
    for point in points:
        at_nominal = np.allclose(point, 1.0, rtol=0, atol=1e-12)
        other = model.with_parameters({n: f * nominal[n] for n, f in zip(names, point)})
        for label, torque in torques.items():
            slew = kept_response(other, torque, response_times(problem, torque.T_f)) if alike else None
            if at_nominal and label in verified:
                r = verified[label].residual_amplitude
            elif slew is not None:
                r = residual_after(other, torque.drive(), slew.q[-1], slew.qd[-1], torque.T_f, after, dt, label=label,
                                   **kwargs)
            else:
                r = verify_torque(other, torque.drive(), torque.T_f, after, dt, label=label,
                                  **kwargs).residual_amplitude
            residuals[label].append(r)
    return RobustCheck(names=names, factors=points, residuals={k: np.array(v) for k, v in residuals.items()})


def exchange(problem, run, max_time: float = float("inf"), factor: float = EXCHANGE_FACTOR):
    """Solve the robust slew ``problem`` as a semi-infinite problem, by exchange: its copies
    are the first discretisation of the ranges; after each solve (``run(problem, guess)``: the
    solution of ``problem`` started from the torque ``guess``, None at first) the given model is
    simulated under the torque at the points of :func:`check_points`, and those whose vibration
    energy at T_f exceeds the copies' largest by more than ``factor`` become copies (the
    factors of each parameter added to its ``added``) and it is solved again, started from the
    last torque and corrected at most :data:`EXCHANGE_CORRECTIONS` times (by :meth:`Slew.solve
    <symbeam.control.optimize.Slew.solve>`'s ``run`` the first time along the model's response to
    that torque: ``solve(..., corrected=True)``). It stops when no point exceeds, when the
    copies would be more than :data:`MAX_COPIES`, or after ``max_time`` (s).
    Returns the last solution, with ``stats["exchange"]``: each round's copies, check points,
    their energies, the copies' largest (``bound``) and the points added, and what stopped it."""
    start, rounds = time.perf_counter(), []
    sol = run(problem, None)
    solved_s = time.perf_counter() - start
    while True:
        points = check_points(problem.robust)[1]
        copies = np.array(list(itertools.product(*(r.factors for r in problem.robust))))
        points = points[[not np.isclose(copies, x, rtol=0, atol=1e-9).all(axis=1).any() for x in points]]
        bound = sol.stats.get("model_vibration_energy")      # the copies' largest, of the corrections
        if bound is None and len(points):
            bound = model_energies(problem, sol.torque, copies).max()
        energy = model_energies(problem, sol.torque, points)
        order = np.argsort(-energy, kind="stable")           # the worst first
        new = points[order][energy[order] > factor * bound] if len(points) else points
        added = _add(problem.robust, new)
        rounds.append({"copies": len(copies), "points": points.tolist(), "energy": energy.tolist(),
                       "bound": None if bound is None else float(bound), "added": new.tolist(), "solve_s": solved_s})
        if not len(new):
            stopped = f"no check point between the copies leaves more than {factor:g} x their largest energy"
        elif math.prod(len(r.factors) for r in added) > MAX_COPIES:
            stopped, rounds[-1]["added"] = f"the copies would be more than {MAX_COPIES}", []
        elif time.perf_counter() - start > max_time:
            stopped, rounds[-1]["added"] = f"the wall-time limit ({max_time:g} s)", []
        else:
            problem = dataclasses.replace(problem, robust=added,
                                          corrections=min(problem.corrections, EXCHANGE_CORRECTIONS))
            began = time.perf_counter()
            sol = run(problem, sol.torque)
            solved_s = time.perf_counter() - began
            continue
        sol.stats["exchange"] = {"rounds": rounds, "stopped": stopped, "factor": factor,
                                 "added": [p for r in rounds for p in r["added"]]}
        return sol


def model_energies(problem, torque, factors: np.ndarray) -> np.ndarray:
    """The vibration energy (J) at T_f of ``problem.model`` with its robust parameters at each
    row of ``factors`` (factors of the nominal values) under ``torque``, simulated as the
    corrections are (:func:`~symbeam.control.optimize.correction.respond`)."""
    model, names = problem.model, [r.name for r in problem.robust]
    nominal = dict(zip(model.parameter_names, model.parameter_values))
    energy = vibration_energy(model, parametric=True)
    out = []
    for point in factors:
        other = model.with_parameters({n: f * nominal[n] for n, f in zip(names, point)})
        res = respond(other, torque, response_times(problem, torque.T_f))
        out.append(float(energy(res.q[-1], res.qd[-1], other.parameter_values)))
    return np.array(out)


def _add(robust: tuple, points: np.ndarray) -> tuple:
    """``robust`` with each parameter's factors of ``points`` that are not its copies' added."""
    out = []
    for r, column in zip(robust, np.asarray(points).reshape(-1, len(robust)).T):
        new = {float(f) for f in column if not np.isclose(r.factors, f, rtol=0, atol=1e-9).any()}
        out.append(dataclasses.replace(r, added=tuple(sorted({*r.added, *new}))))
    return tuple(out)
