"""The hub torque the optimiser controls: piecewise constant or continuous piecewise linear
on equal intervals, evaluated in numpy and as a CasADi expression (a drive for the integrator)."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from ...errors import bad_value

PROFILES = ("constant", "linear")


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

    def expression(self, t, values=None):
        """The torque as a CasADi expression of ``t`` (``SX`` or ``MX``): a sum of interval
        indicators, so it enters the integrator's graph exactly (no interpolant). ``values``:
        symbols (or numbers) in place of :attr:`values`, e.g. the parameters of a DAE."""
        edges, h = self.edges, self.T_f / self.intervals
        v = self.values if values is None else values
        terms = []
        for i in range(self.intervals):
            a = v[i]
            b = (v[i + 1] - v[i]) / h if self.kind == "linear" else 0.0
            if values is None and a == 0.0 and b == 0.0:
                continue
            piece = a + b * (t - edges[i]) if values is not None or b != 0.0 else a
            terms.append(((t >= edges[i]) * (t < edges[i + 1])) * piece)
        return sum(terms[1:], terms[0]) if terms else 0.0 * t

    def drive(self) -> "ProfileTorque":
        """This torque as a drive for :func:`symbeam.simulate`, its values parameters."""
        return ProfileTorque(self)

    def effort(self) -> float:
        """``int_0^T_f tau^2 dt`` (N^2 m^2 s)."""
        return float(effort_integral(self.kind, self.values, self.T_f / self.intervals))

    def rate(self) -> np.ndarray:
        """Jumps (constant) or slopes (linear) between neighbouring values, per second."""
        return np.diff(self.values) / (self.T_f / self.intervals)

    def replace(self, values) -> "TorqueProfile":
        """The same profile with other values (e.g. a perturbed optimum)."""
        values = np.asarray(values, dtype=float).ravel()
        if values.size != self.values.size:
            raise bad_value("values", values.size, f"{self.values.size} values")
        return dataclasses.replace(self, values=values)


class ProfileTorque:
    """A :class:`TorqueProfile` as the hub torque (an applied-torque drive), its values the
    drive's parameters ``tau[0], tau[1], ...``: one DAE serves every profile of the same kind,
    ``T_f`` and size."""

    kind = "torque"

    def __init__(self, profile: TorqueProfile, theta0: float = 0.0, rate0: float = 0.0):
        self.torque, self.theta0, self.rate0 = profile, float(theta0), float(rate0)

    @property
    def parameters(self) -> tuple[str, ...]:
        return tuple(f"tau[{i}]" for i in range(self.torque.values.size))

    def parameter_values(self) -> tuple[float, ...]:
        return tuple(float(v) for v in self.torque.values)

    def expression(self, t):
        return self.torque.expression(t)

    def symbolic(self, t, p):
        return self.torque.expression(t, p)

    def structure(self):
        return ("profile", self.torque.kind, self.torque.T_f, self.torque.values.size)

    def describe(self) -> str:
        return f"{self.torque.kind} torque profile on {self.torque.intervals} intervals of [0, {self.torque.T_f}] s"


def effort_integral(kind, v, h):
    """``int tau^2 dt`` of a profile of ``kind`` with values ``v`` on intervals of length ``h``:
    exact for both kinds, as a float for numpy values, as an expression for CasADi ones."""
    if kind == "constant":
        return h * ca.sumsqr(v) if not isinstance(v, np.ndarray) else h * float(v @ v)
    a, b = v[:-1], v[1:]
    if isinstance(v, np.ndarray):
        return h / 3.0 * float(np.sum(a * a + a * b + b * b))
    return h / 3.0 * (ca.sumsqr(a) + ca.dot(a, b) + ca.sumsqr(b))

