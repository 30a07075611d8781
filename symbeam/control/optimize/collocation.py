"""The collocation scheme of the transcription: its points and the derivative and end-value
coefficients of the Lagrange polynomial through them."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from ...errors import bad_value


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

    def grid(self, T_f: float, intervals: int) -> np.ndarray:
        """Times of a transcription's state columns on ``[0, T_f]`` split into ``intervals``
        control intervals of :attr:`substeps` sub-intervals: the start and the collocation points
        of every sub-interval (Radau's last point is the next start), then ``T_f``."""
        K, c = intervals * self.substeps, self.columns
        tau = self.coefficients()[0]
        local = tau[:c] if self.points == "legendre" else tau[1:]
        t = (np.repeat(np.arange(K), c) + np.tile(local, K)) * (T_f / K)
        return np.append(0.0, t) if self.points == "radau" else np.append(t, T_f)

    def point_times(self, T_f: float, intervals: int) -> np.ndarray:
        """The collocation points, where the equations hold: ``degree`` a sub-interval, in order."""
        K = intervals * self.substeps
        return ((np.arange(K)[:, None] + self.coefficients()[0][None, 1:]) * (T_f / K)).ravel()

    def describe(self) -> str:
        name = {"radau": "Radau IIA", "legendre": "Gauss-Legendre"}[self.points]
        return f"{name} collocation degree {self.degree} x {self.substeps} substeps"
