"""One generic derivation of Lagrange's equations of the second kind with CasADi AD."""

from __future__ import annotations

import dataclasses

import casadi as ca


@dataclasses.dataclass(frozen=True)
class EquationsOfMotion:
    """``M(q, qd) qdd = f(q, qd, u)`` derived from ``T(q, qd)``, ``V(q)`` and ``Q(q, qd, u)``.

    Every Function has named inputs ``q``, ``qd`` (``qdd``) and ``u`` (the inputs of
    the generalised forces, e.g. the hub torque) and named outputs.

    Attributes
    ----------
    mass_matrix : casadi.Function
        ``(q, qd) -> M``, the Hessian of ``T`` in ``qd``.
    forcing : casadi.Function
        ``(q, qd, u) -> f = Q + dL/dq - (d^2 T/dqd dq) qd``.
    residual : casadi.Function
        ``(q, qd, qdd, u) -> res = d/dt(dT/dqd) - dL/dq - Q``, formed by forward AD
        (no dense ``M``).
    labels : tuple of str
        One name a coordinate.
    """

    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    u: ca.SX
    T: ca.SX
    V: ca.SX
    labels: tuple[str, ...]
    mass_matrix: ca.Function
    forcing: ca.Function
    residual: ca.Function

    @property
    def n(self) -> int:
        return self.q.numel()

    def describe(self) -> str:
        return f"{self.n} coordinates: " + ", ".join(self.labels)


def derive(T: ca.SX, V: ca.SX, q: ca.SX, qd: ca.SX, Q: ca.SX | None = None, u: ca.SX | None = None,
           labels=None) -> EquationsOfMotion:
    """Lagrange's equations ``d/dt(dT/dqd) - dT/dq + dV/dq = Q`` by automatic differentiation.

    Parameters
    ----------
    T, V : casadi.SX
        Kinetic energy ``T(q, qd)`` and potential energy ``V(q)`` (scalars).
    q, qd : casadi.SX
        Coordinates and their rates (column symbols of equal length).
    Q : casadi.SX, optional
        Generalised forces (length ``n``), functions of ``q``, ``qd`` and ``u``.
    u : casadi.SX, optional
        Symbols of the external inputs in ``Q``.

    Returns
    -------
    EquationsOfMotion
    """
    n = q.numel()
    u = ca.SX(0, 1) if u is None else u
    Q = ca.SX.zeros(n) if Q is None else Q
    labels = tuple(labels) if labels is not None else tuple(f"q{i}" for i in range(n))
    qdd = ca.SX.sym("qdd", n)
    p = ca.gradient(T, qd)                         # generalised momenta
    dLdq = ca.gradient(T - V, q)
    M = ca.jacobian(p, qd)
    velocity_terms = ca.jtimes(p, q, qd)           # (d p / d q) qd
    f = Q + dLdq - velocity_terms
    res = ca.jtimes(p, ca.vertcat(q, qd), ca.vertcat(qd, qdd)) - dLdq - Q
    fun = lambda name, ins, outs: ca.Function(
        name, [v for _, v in ins], outs[1], [k for k, _ in ins], outs[0])
    return EquationsOfMotion(
        q=q, qd=qd, qdd=qdd, u=u, T=T, V=V, labels=labels,
        mass_matrix=fun("mass_matrix", [("q", q), ("qd", qd)], (["M"], [M])),
        forcing=fun("forcing", [("q", q), ("qd", qd), ("u", u)], (["f"], [f])),
        residual=fun("residual", [("q", q), ("qd", qd), ("qdd", qdd), ("u", u)], (["res"], [res])),
    )
