"""Feedback on the hub torque: a drive whose torque is a law of the state, simulated on the
nonlinear model (IDAS, CVODES, radau, generated C) like any other drive.

The law, with the state ``x = (q, q')`` of the model (hub angle and rate first)::

    tau = sat( tau_ff(t) - K (x - x_ref(t)) ),     x_ref = (theta_r(t), 0, ..., theta_r'(t), 0, ...)

``K`` is a gain row on every coordinate and rate: PD on the hub (:meth:`FeedbackTorque.pd`: only
the hub angle and rate) or full-state LQR designed on the linearisation at rest
(:func:`lqr`, :func:`symbeam.analysis.linear.linearize`). The reference ``theta_r(t)`` (a hub angle, or a
trajectory written with CasADi operations) and the feed-forward ``tau_ff(t)`` are optional; ``sat``
clips to ``+-tau_max``. The gains are parameters of the DAE (one derivation and one compiled
library serve every gain), the reference and feed-forward part of its structure.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import casadi as ca
import numpy as np
import scipy.linalg

from ..drive import law_of_t
from ..errors import bad_value
from ..analysis.linear import linearize
from ..model.hub_beam import HubBeamModel
from .optimize.measures import vibration_energy


@dataclasses.dataclass(frozen=True, eq=False)
class FeedbackTorque:
    """A hub torque that is a feedback law of the state (see the module notes).

    Parameters
    ----------
    gains : array_like
        ``K``, one gain a state ``(q, q')`` of the model (``2 n``; N m per unit of each).
    reference : float or callable
        ``theta_r(t)`` (rad): a constant target angle or a callable of the CasADi symbol ``t``.
    feedforward : float or callable
        ``tau_ff(t)`` (N m).
    tau_max : float or None
        Saturation ``|tau| <= tau_max``.

    Examples
    --------
    PD on the hub of a 4-node model, slewing to 1 rad:

    >>> from symbeam import HubBeamModel, simulate
    >>> model = HubBeamModel.build("nspim", 4)
    >>> pd = FeedbackTorque.pd(model, kp=40.0, kd=40.0, reference=1.0)
    >>> res = simulate(model, pd, t_end=20.0, dt=0.1)
    >>> bool(abs(res["theta"][-1] - 1.0) < 0.01)
    True
    """

    gains: tuple
    reference: float | Callable = 0.0
    feedforward: float | Callable = 0.0
    tau_max: float | None = None
    theta0: float = 0.0
    rate0: float = 0.0
    kind = "torque"

    def __post_init__(self):
        gains = np.asarray(self.gains, dtype=float).ravel()
        if gains.size < 2 or gains.size % 2 or not np.all(np.isfinite(gains)):
            raise bad_value("gains", self.gains, "2 n finite gains, one a coordinate and rate of the model")
        object.__setattr__(self, "gains", tuple(float(g) for g in gains))
        if self.tau_max is not None and not (isinstance(self.tau_max, (int, float)) and math.isfinite(self.tau_max)
                                             and self.tau_max > 0):
            raise bad_value("tau_max", self.tau_max, "None or a finite torque > 0 (N m)")
        for name in ("reference", "feedforward"):
            law_of_t(getattr(self, name), name)(ca.SX.sym("t"))      # a usable law of t

    @classmethod
    def pd(cls, model: HubBeamModel, kp: float, kd: float, reference=0.0, **options) -> "FeedbackTorque":
        """PD on the hub: ``tau = -kp (theta - theta_r) - kd (theta' - theta_r')``."""
        gains = np.zeros(2 * model.n)
        gains[0], gains[model.n] = kp, kd
        return cls(tuple(gains), reference, **options)

    @property
    def parameters(self) -> tuple[str, ...]:
        return tuple(f"K[{i}]" for i in range(len(self.gains)))

    def parameter_values(self) -> tuple[float, ...]:
        return self.gains

    def structure(self):
        return ("feedback", len(self.gains), self.reference, self.feedforward, self.tau_max)

    def expression(self, t):
        """The feed-forward torque (the law at the reference state)."""
        return law_of_t(self.feedforward, "feedforward")(t)

    def symbolic(self, t, p):
        return self.expression(t)

    def feedback(self, t, q, qd, p=None):
        """The torque at time ``t`` and state ``(q, qd)``, with the gains ``p`` (numbers or the
        DAE's symbols; default :attr:`gains`)."""
        K = self.gains if p is None or p.numel() == 0 else p
        n = q.numel()
        if len(self.gains) != 2 * n:
            raise bad_value("gains", f"{len(self.gains)} gains", f"{2 * n}: one a coordinate and rate of the model")
        s = ca.SX.sym("s")
        law = law_of_t(self.reference, "reference")(s)
        theta_r, rate_r = ca.Function("reference", [s], [law, ca.jacobian(law, s)])(t)
        x_ref = [theta_r] + [0] * (n - 1) + [rate_r] + [0] * (n - 1)
        x = ca.vertcat(q, qd)
        tau = self.expression(t) - sum(K[i] * (x[i] - x_ref[i]) for i in range(2 * n))
        if self.tau_max is not None:
            tau = ca.fmin(ca.fmax(tau, -self.tau_max), self.tau_max)
        return tau

    def describe(self) -> str:
        sat = f", |tau| <= {self.tau_max:g} N m" if self.tau_max else ""
        return f"feedback torque on {len(self.gains)} states{sat}"


def lqr(model: HubBeamModel, q_angle: float = 1.0, q_rate: float = 0.0, q_vibration: float = 1.0,
        r: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Full-state LQR gains on the linearisation of ``model`` at rest with the hub free: ``K``
    minimising ``int (x^T Q x + r tau^2) dt`` with ``Q`` the hub angle and rate weights plus
    ``q_vibration`` times the Hessian of the vibration energy (strain plus kinetic energy relative
    to the rigid rotation: it weighs every mode by its energy). Returns ``K`` and the closed
    loop's eigenvalues ``eig(A - B K)``."""
    lin = linearize(model)
    n = model.n
    e = model.energies
    x = ca.vertcat(e.q, e.qd)
    E = vibration_energy(model)(e.q, e.qd)
    H = np.array(ca.Function("H", [x], [ca.hessian(E, x)[0]])(np.zeros(2 * n)))
    Q = q_vibration * H
    Q[0, 0] += q_angle
    Q[n, n] += q_rate
    Q = 0.5 * (Q + Q.T)
    try:
        P = scipy.linalg.solve_continuous_are(lin.A, lin.B, Q, np.array([[r]]))
    except (np.linalg.LinAlgError, ValueError) as err:
        raise bad_value("weights", (q_angle, q_rate, q_vibration, r), f"weights for which the Riccati equation "
                        f"has a stabilising solution (scipy: {err})") from None
    K = (lin.B.T @ P / r).ravel()
    return K, np.linalg.eigvals(lin.A - lin.B @ K[None, :])
