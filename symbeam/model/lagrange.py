"""One generic derivation of Lagrange's equations of the second kind with CasADi AD.

Optionally in *running-sum coordinates*: when ``T`` reaches far along the structure only
through running sums ``c = cumsum(increments(q))`` of local quantities (the foreshortening
integral of a beam is one), write ``T = T_aux(q, qd, c, cd)`` and the equations become

    E_q[T_aux] + (d increments/dq)^T sigma = Q,      sigma_j = sum_{k >= j} E_c[T_aux]_k,

with ``E_x[T] = d/dt(dT/dx') - dT/dx`` (the chain rule ``E_q[T] = E_q[T_aux] +
(dC/dq)^T E_c[T_aux]`` for ``c = C(q)``, summed in reverse). Every equation then involves a
few neighbouring coordinates, running sums and their recurrences: the Jacobian an implicit
integrator factorises is sparse where the dense mass matrix is not.
"""

from __future__ import annotations

import dataclasses
import functools

import casadi as ca


@dataclasses.dataclass(frozen=True)
class Cumulative:
    """``T`` written in running sums ``c = cumsum(increments(q))`` and their rates ``cd``.

    ``T`` is ``T_aux(q, qd, c, cd)``; substituting ``c = cumsum(increments)`` and
    ``cd = dc/dq qd`` gives the kinetic energy in ``(q, qd)`` alone. ``segments``: the lengths
    of the runs, one after the other in ``c`` (several beams: one a beam), each summed from its
    own start; by default one run.
    """

    c: ca.SX
    cd: ca.SX
    T: ca.SX
    increments: ca.SX
    segments: tuple[int, ...] | None = None

    @property
    def runs(self) -> tuple[int, ...]:
        """:attr:`segments`, or the one run of all of ``c``."""
        return self.segments if self.segments is not None else (self.c.numel(),)


@dataclasses.dataclass(frozen=True)
class EquationsOfMotion:
    """``M(q, qd) qdd = f(q, qd, u)`` derived from ``T(q, qd)``, ``V(q)`` and ``Q(q, qd, u)``.

    Every Function has named inputs ``q``, ``qd`` (``qdd``) and ``u`` (the inputs of
    the generalised forces, e.g. the hub torque), then ``p`` (the parameters of the energies)
    when the derivation was given parameter symbols, and named outputs.

    Attributes
    ----------
    mass_matrix : casadi.Function
        ``(q, qd) -> M``, the Hessian of ``T`` in ``qd``; formed on first use (a dense
        symbolic matrix: the costliest part of a derivation with many DOFs).
    mass_times : casadi.Function
        ``(q, qd, v) -> M v`` by forward AD (no dense ``M``).
    forcing : casadi.Function
        ``(q, qd, u) -> f = Q + dL/dq - (d^2 T/dqd dq) qd``.
    residual : casadi.Function
        ``(q, qd, qdd, u) -> res = d/dt(dT/dqd) - dL/dq - Q``, formed by forward AD
        (no dense ``M``).
    labels : tuple of str
        One name a coordinate.
    chained : casadi.Function or None
        With running sums (see the module notes): ``(q, qd, qdd, c, cd, cdd, sigma, u) ->
        (res, Ec, inc, dinc, ddinc)``: the equations given the sums ``c`` and their rates,
        ``E_c[T_aux]`` and the increments with their first and second time derivatives.
        ``res`` equals :attr:`residual` when ``c``, ``cd``, ``cdd`` are the running sums of
        ``inc``, ``dinc``, ``ddinc`` and ``sigma`` the reverse running sum of ``Ec``.

    Examples
    --------
    The equations of a hub-beam model (three NS-PIM nodes: hub angle, two axial and two
    transverse coordinates):

    >>> from symbeam import HubBeamModel
    >>> eom = HubBeamModel.build("nspim", 3).eom
    >>> eom.describe()
    '5 coordinates: theta, u[1], u[2], v[1], v[2]'
    >>> eom.mass_matrix(q=[0, 0, 0, 0, 0], qd=[0, 0, 0, 0, 0])["M"].shape
    (5, 5)
    """

    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    u: ca.SX
    T: ca.SX
    V: ca.SX
    labels: tuple[str, ...]
    momenta: ca.SX
    mass_times: ca.Function
    forcing: ca.Function
    residual: ca.Function
    chained: ca.Function | None = None
    p: ca.SX | None = None
    #: with running sums: the lengths of the runs of ``c`` (:attr:`Cumulative.runs`)
    runs: tuple[int, ...] | None = None

    @functools.cached_property
    def mass_matrix(self) -> ca.Function:
        M = ca.jacobian(self.momenta, self.qd)
        ins, names = [self.q, self.qd], ["q", "qd"]
        if self.p is not None:
            ins, names = ins + [self.p], names + ["p"]
        return ca.Function("mass_matrix", ins, [M], names, ["M"])

    @property
    def n(self) -> int:
        return self.q.numel()

    def describe(self) -> str:
        return f"{self.n} coordinates: " + ", ".join(self.labels)


def derive(T: ca.SX, V: ca.SX, q: ca.SX, qd: ca.SX, Q: ca.SX | None = None, u: ca.SX | None = None,
           labels=None, cumulative: Cumulative | None = None, p: ca.SX | None = None) -> EquationsOfMotion:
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
    cumulative : Cumulative, optional
        ``T`` written in running sums as well: adds :attr:`EquationsOfMotion.chained`.
    p : casadi.SX, optional
        Parameter symbols of ``T``, ``V`` and ``Q``: the last input ``p`` of every Function.

    Returns
    -------
    EquationsOfMotion

    Examples
    --------
    A pendulum of length 1 m and mass 1 kg: ``theta'' = -g sin(theta)``.

    >>> import casadi as ca
    >>> q, qd = ca.SX.sym("theta"), ca.SX.sym("omega")
    >>> eom = derive(T=0.5 * qd**2, V=-9.81 * ca.cos(q), q=q, qd=qd, labels=["theta"])
    >>> float(eom.forcing(q=0.5, qd=0.0, u=[])["f"])        # -g sin(0.5)
    -4.703...
    >>> float(eom.mass_matrix(q=0.5, qd=0.0)["M"])
    1.0
    """
    n, params = q.numel(), p
    u = ca.SX(0, 1) if u is None else u
    Q = ca.SX.zeros(n) if Q is None else Q
    labels = tuple(labels) if labels is not None else tuple(f"q{i}" for i in range(n))
    qdd = ca.SX.sym("qdd", n)
    p = ca.gradient(T, qd)                         # generalised momenta
    dLdq = ca.gradient(T - V, q)
    v = ca.SX.sym("v", n)
    velocity_terms = ca.jtimes(p, q, qd)           # (d p / d q) qd
    f = Q + dLdq - velocity_terms
    res = ca.jtimes(p, ca.vertcat(q, qd), ca.vertcat(qd, qdd)) - dLdq - Q
    extra = [] if params is None else [("p", params)]
    fun = lambda name, ins, outs: ca.Function(
        name, [v for _, v in ins + extra], outs[1], [k for k, _ in ins + extra], outs[0])
    chained = None
    if cumulative is not None:
        chained = fun("chained", *_chained(cumulative, V, q, qd, qdd, Q, u))
    return EquationsOfMotion(
        q=q, qd=qd, qdd=qdd, u=u, T=T, V=V, labels=labels,
        momenta=p, mass_times=fun("mass_times", [("q", q), ("qd", qd), ("v", v)], (["Mv"], [ca.jtimes(p, qd, v)])),
        forcing=fun("forcing", [("q", q), ("qd", qd), ("u", u)], (["f"], [f])),
        residual=fun("residual", [("q", q), ("qd", qd), ("qdd", qdd), ("u", u)], (["res"], [res])),
        chained=chained, p=params, runs=cumulative.runs if cumulative is not None else None,
    )


def _chained(cum: Cumulative, V, q, qd, qdd, Q, u):
    """Inputs and outputs of :attr:`EquationsOfMotion.chained`."""
    c, cd, Ta, inc = cum.c, cum.cd, cum.T, cum.increments
    cdd, sigma = ca.SX.sym("cdd", c.numel()), ca.SX.sym("sigma", c.numel())
    X, Xd = ca.vertcat(q, qd, c, cd), ca.vertcat(qd, qdd, cd, cdd)      # d/dt along the motion
    res = (ca.jtimes(ca.gradient(Ta, qd), X, Xd) - ca.gradient(Ta - V, q) - Q
           + ca.gradient(ca.dot(sigma, inc), q))
    Ec = ca.jtimes(ca.gradient(Ta, cd), X, Xd) - ca.gradient(Ta, c)
    dinc = ca.jtimes(inc, q, qd)
    ddinc = ca.jtimes(dinc, ca.vertcat(q, qd), ca.vertcat(qd, qdd))
    ins = [("q", q), ("qd", qd), ("qdd", qdd), ("c", c), ("cd", cd), ("cdd", cdd), ("sigma", sigma), ("u", u)]
    return ins, (["res", "Ec", "inc", "dinc", "ddinc"], [res, Ec, inc, dinc, ddinc])
