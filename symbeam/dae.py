"""The DAE that ``casadi.integrator`` takes, built from a :class:`~symbeam.model.HubBeamModel`.

Two forms of the same equations:

* ``implicit`` (IDAS): states ``x = (q, qd, work)``, algebraic variables ``z = qdd`` (and, in
  running sums, the running foreshortening integrals), residual ``M(q) qdd - f(q, qd, t) = 0``
  formed by AD, no dense mass matrix;
* ``explicit`` (CVODES): ``qdd = M(q)^-1 f`` with a sparse LDL solve inside the right-hand
  side, the work of the hub torque as a quadrature.

With a prescribed hub rate the states are ``x = (theta, A, B, dA, dB)`` and ``theta'``,
``theta''`` come from the drive; with an applied torque ``x = (theta, A, B, dtheta, dA, dB)``.

:func:`build_dae` builds a :class:`SystemDAE`, :func:`system` keeps it with the model;
:mod:`symbeam.simulate` integrates it and :mod:`symbeam.codegen` writes it as C.
"""

from __future__ import annotations

import dataclasses
import weakref

import casadi as ca
import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import reverse_cuthill_mckee

from .checks import check_mass
from .errors import bad_value
from .evaluation import evaluate_columns
from .model import HubBeamModel


@dataclasses.dataclass(frozen=True)
class SystemDAE:
    """The DAE handed to ``casadi.integrator`` and the functions to read its states.

    ``dae`` has the keys ``x``, ``z`` (IDAS only), ``p``, ``t``, ``ode``, ``alg`` and, in the
    explicit form, ``quad``; ``p = (t_shift,)``: the integrator runs on local time ``t`` and
    the drive sees ``t + t_shift``, so one integrator serves every chunk of a long run.

    The implicit form is built entirely of ``SX`` (the integrator's Jacobians are then plain
    scalar expression graphs) and carries the work of the hub torque as its last state (one
    evaluation of the equations a step, no separate quadrature); the explicit form is ``MX``
    around a sparse LDL solve of the mass matrix, whose entries come from one ``SX`` function,
    with the work as a quadrature.
    """

    dae: dict
    form: str
    kind: str
    n_x: int
    readout: ca.Function       # (t, x, z, p) -> q, qd and the named channels of READOUT
    drive_terms: ca.Function   # (t) -> (hub rate or torque, hub acceleration of a prescribed drive)
    x_names: tuple[str, ...]
    #: metres of displacement per unit of each state (1 for the hub angle and the work): the
    #: integrators' absolute tolerance is ``atol / x_scale``
    x_scale: np.ndarray = dataclasses.field(compare=False)
    n_z: int = 0
    z_order: np.ndarray | None = None   # how the algebraic variables are ordered (see _banded_order)
    cache: dict = dataclasses.field(default_factory=dict, compare=False, repr=False)

    @property
    def work_in_state(self) -> bool:
        return "quad" not in self.dae

    def initial_state(self, q0: np.ndarray, qd0: np.ndarray) -> np.ndarray:
        x0 = np.concatenate([q0, qd0[1:]] if self.kind == "prescribed" else [q0, qd0])
        return np.append(x0, 0.0) if self.work_in_state else x0

    def function(self) -> ca.Function:
        """The DAE as one Function ``(t, x, z, p, u) -> (ode, alg, quad, zero)``, the layout
        ``casadi.integrator`` accepts in place of the dict (used for code generation)."""
        d = self.dae
        X = ca.SX if isinstance(d["x"], ca.SX) else ca.MX
        z = d.get("z", X(0, 1))
        return ca.Function("dae", [d["t"], d["x"], z, d["p"], X(0, 1)],
                           [d["ode"], d.get("alg", X(0, 1)), d.get("quad", X(0, 1)), X(0, 1)],
                           ["t", "x", "z", "p", "u"], ["ode", "alg", "quad", "zero"])


#: Channels computed from the states by :attr:`SystemDAE.readout` (after ``q`` and ``qd``).
READOUT = ("torque", "tip_ux", "tip_uy", "tip_vy", "kinetic", "strain", "angular_momentum")


def coordinates(model: HubBeamModel, drive, X):
    """The symbols of the integrator's states and time, and what the equations see in them.

    Parameters
    ----------
    model : HubBeamModel
    drive : a drive of :mod:`symbeam.drive`
        ``"prescribed"`` (the hub rate is the drive's) or ``"torque"``.
    X : casadi.SX or casadi.MX
        The symbol class.

    Returns
    -------
    x, t, t_shift
        The states (``(theta, q_f, v_f)`` prescribed, ``(q, qd)`` under a torque), the local
        time and the clock shift of the drive (it sees ``t + t_shift``).
    drv
        The drive's expression at ``t + t_shift``: the hub rate or the torque.
    q, qd
        All coordinates and rates in terms of ``x`` (and ``drv``).
    alpha
        The prescribed hub acceleration ``d drv / dt``; ``None`` under a torque.
    """
    n = model.n
    t, shift = X.sym("t"), X.sym("t_shift")
    drv = drive.expression(t + shift)
    if drive.kind == "prescribed":
        theta, qf, vf = X.sym("theta"), X.sym("qf", n - 1), X.sym("vf", n - 1)
        x = ca.vertcat(theta, qf, vf)
        q, qd = ca.vertcat(theta, qf), ca.vertcat(drv, vf)
        alpha = ca.jacobian(drv, t)
    else:
        q, qd = X.sym("q", n), X.sym("qd", n)
        x, alpha = ca.vertcat(q, qd), None
    return x, t, shift, drv, q, qd, alpha


_SYSTEMS: "weakref.WeakKeyDictionary[HubBeamModel, dict]" = weakref.WeakKeyDictionary()


def system(model: HubBeamModel, drive, form: str = "implicit", running_sums: bool = True) -> SystemDAE:
    """:func:`build_dae`, kept with the model: a model simulated again under the same drive
    reuses its DAE, its integrators and (``compiled=True``) its library."""
    per_model = _SYSTEMS.setdefault(model, {})
    try:
        key = (drive, form, running_sums)
        hash(key)
    except TypeError:                      # a drive that cannot be hashed is built anew
        return build_dae(model, drive, form, running_sums)
    if key not in per_model:
        per_model[key] = build_dae(model, drive, form, running_sums)
    return per_model[key]


def build_dae(model: HubBeamModel, drive, form: str = "implicit", running_sums: bool = True) -> SystemDAE:
    """The integrator's DAE for ``model`` moved by ``drive``; ``form`` is ``"implicit"`` or ``"explicit"``.

    ``running_sums``: the implicit form of a model whose equations come in running sums
    (:attr:`symbeam.lagrange.EquationsOfMotion.chained`; full coupling) takes the running
    foreshortening integrals as algebraic variables: a sparse, banded Newton matrix whose
    work grows linearly with the DOFs. ``False``: the accelerations alone (dense Jacobian).
    """
    if form not in ("implicit", "explicit"):
        raise bad_value("form", form, "'implicit' (IDAS) or 'explicit' (CVODES)")
    kind = getattr(drive, "kind", None)
    if kind not in ("prescribed", "torque"):
        raise bad_value("drive", drive, "a drive from symbeam.drive (PrescribedSpin, SpinUp, AppliedTorque, SineTorque)")
    eom, n = model.eom, model.n
    labels = (("theta",) + eom.labels[1:] + tuple("d" + s for s in eom.labels[1:]) if kind == "prescribed"
              else eom.labels + tuple("d" + s for s in eom.labels))
    scale = np.r_[1.0, model.basis.coordinate_scales()]
    x_scale = np.r_[scale, scale[1:]] if kind == "prescribed" else np.r_[scale, scale]
    # a drive written with MX operations cannot enter an SX graph
    probe = drive.expression(ca.SX.sym("t"))
    X = ca.SX if isinstance(probe, ca.SX) else ca.MX
    x, t, shift, drv, q, qd, alpha = coordinates(model, drive, X)
    drive_terms = ca.Function("drive_terms", [t], [ca.substitute(e, shift, 0) for e in
                                                    (drv, alpha if alpha is not None else X(0))])
    n_a = n - 1 if kind == "prescribed" else n          # accelerations solved for
    if form == "implicit":
        a = X.sym("a", n_a)
        qdd = ca.vertcat(alpha, a) if kind == "prescribed" else a
        u = 0 if kind == "prescribed" else drv
        if eom.chained is None or not running_sums:
            z, res = a, eom.residual(q, qd, qdd, u)
            alg = res[n - n_a:]
        else:
            z, res, alg = _chained_equations(eom, q, qd, qdd, a, u, n - n_a, X)
        # the basis orders its coordinates field by field (A, then B): banded once interleaved
        order = _banded_order(alg, z, ca.vertcat(q[n - n_a:], qd[n - n_a:]), n_a)
        z, alg = z[order], alg[order]
        tau = res[0] if kind == "prescribed" else drv
        work = X.sym("work")
        xw = ca.vertcat(x, work)
        dae = {"x": xw, "z": z, "p": shift, "t": t, "alg": alg,
               "ode": ca.vertcat(qd, a, tau * qd[0])}
        readout = ca.Function("readout", [t, xw, z, shift], [q, qd, tau, *model.outputs(q, qd)],
                              ["t", "x", "z", "p"], ["q", "qd", *READOUT])
        return SystemDAE(dae=dae, form=form, kind=kind, n_x=xw.numel(), readout=readout,
                         drive_terms=drive_terms, x_names=labels + ("work",), n_z=z.numel(), z_order=order,
                         x_scale=np.r_[x_scale, 1.0])
    # the explicit form needs M^-1: MX around a sparse LDL solve of the SX mass matrix
    M, f = eom.mass_matrix(q, qd), eom.forcing(q, qd, 0 if kind == "prescribed" else drv)
    if kind == "prescribed":
        mats = ca.Function("mf", [x, t, shift], [M[1:, 1:], f[1:] - M[1:, 0] * alpha, alpha])
    else:
        mats = ca.Function("mf", [x, t, shift], [M, f, X(0, 1)])
    xm, tm, sm = ca.MX.sym("x", x.numel()), ca.MX.sym("t"), ca.MX.sym("t_shift")
    Mm, fm, am = mats(xm, tm, sm)
    acc = ca.solve(Mm, fm, "ldl")
    qm, qdm, drvm = ca.Function("state", [x, t, shift], [q, qd, drv])(xm, tm, sm)
    qddm = ca.vertcat(am, acc)
    torque = eom.residual(qm, qdm, qddm, 0)[0] if kind == "prescribed" else drvm
    dae = {"x": xm, "p": sm, "t": tm, "ode": ca.vertcat(qdm, acc), "quad": torque * qdm[0]}
    zm = ca.MX(0, 1)
    readout = ca.Function("readout", [tm, xm, zm, sm], [qm, qdm, torque, *model.outputs(qm, qdm)],
                          ["t", "x", "z", "p"], ["q", "qd", *READOUT])
    return SystemDAE(dae=dae, form=form, kind=kind, n_x=xm.numel(), readout=readout,
                     drive_terms=drive_terms, x_names=labels, x_scale=x_scale)


def _chained_equations(eom, q, qd, qdd, a, u, skip: int, X):
    """Algebraic variables and equations of the implicit form in running sums.

    ``z = (a, c, c', c'', sigma)``: the accelerations, the running sums of the increments, their
    two rates and the reverse running sum of ``E_c``, tied by one recurrence each
    (``c_j = c_{j-1} + inc_j``, ``sigma_j = sigma_{j+1} + Ec_j``). Returns ``z``, the residual of
    all coordinates and the algebraic equations (the residual without its first ``skip`` rows).
    """
    m = eom.chained.size1_in("c")
    c, cd, cdd, sigma = (X.sym(name, m) for name in ("c", "cd", "cdd", "sigma"))
    res, Ec, inc, dinc, ddinc = eom.chained(q, qd, qdd, c, cd, cdd, sigma, u)
    shift = ca.DM(scipy.sparse.eye(m, k=-1, format="csc"))     # (shift v)_j = v_{j-1}, 0 for j = 0
    before, after = (lambda v: ca.mtimes(shift, v)), (lambda v: ca.mtimes(shift.T, v))
    alg = ca.vertcat(res[skip:], c - before(c) - inc, cd - before(cd) - dinc, cdd - before(cdd) - ddinc,
                     sigma - after(sigma) - Ec)
    return ca.vertcat(a, c, cd, cdd, sigma), res, alg


def _banded_order(alg, z, qv, n_a: int) -> np.ndarray:
    """A permutation of the algebraic variables (and their equations) that keeps the LU factors
    of the integrator's Newton matrix narrow: reverse Cuthill-McKee on the pattern the matrix
    has once the states are eliminated (``dalg/dz``, with ``dalg/dq`` and ``dalg/dq'`` folded
    onto the accelerations)."""
    S = _pattern(ca.jacobian_sparsity(alg, z))
    Sqv = _pattern(ca.jacobian_sparsity(alg, qv))
    S[:, :n_a] = S[:, :n_a] + Sqv[:, :n_a] + Sqv[:, n_a:]
    S = (S + S.T).tocsr()
    return np.asarray(reverse_cuthill_mckee(S, symmetric_mode=True), dtype=int)


def _pattern(sp: ca.Sparsity):
    rows, cols = sp.get_triplet()
    return scipy.sparse.csc_matrix((np.ones(len(rows)), (rows, cols)), shape=sp.shape).tolil()


def initial_algebraic(model: HubBeamModel, sys_dae: SystemDAE, q0, qd0, t0: float) -> np.ndarray:
    """The algebraic variables consistent with ``(q0, qd0)`` at ``t0``: the accelerations from
    ``M a = f`` (solved once; a singular ``M`` is refused, :func:`symbeam.checks.check_mass`),
    then the running sums (implicit form in running sums)."""
    drv, alpha = (float(v) for v in sys_dae.drive_terms(t0))
    eom = model.eom
    n = eom.n
    M = evaluate_columns(eom.mass_times, np.tile(q0, (n, 1)), np.tile(qd0, (n, 1)), np.eye(n),
                          cache=sys_dae.cache)[0].T
    u = 0.0 if sys_dae.kind == "prescribed" else drv
    f = np.array(eom.forcing(q0, qd0, u)).ravel()
    check_mass(model, M if sys_dae.kind == "torque" else M[1:, 1:])
    if sys_dae.kind == "prescribed":
        a = np.linalg.solve(M[1:, 1:], f[1:] - M[1:, 0] * alpha)
        qdd = np.r_[alpha, a]
    else:
        a = qdd = np.linalg.solve(M, f)
    if sys_dae.n_z == a.size:
        return a[sys_dae.z_order]
    m = eom.chained.size1_in("c")
    zero = np.zeros(m)
    _, _, inc, dinc, ddinc = (np.array(v).ravel() for v in eom.chained(q0, qd0, qdd, zero, zero, zero, zero, u))
    c, cd, cdd = np.cumsum(inc), np.cumsum(dinc), np.cumsum(ddinc)
    Ec = np.array(eom.chained(q0, qd0, qdd, c, cd, cdd, zero, u)[1]).ravel()
    return np.concatenate([a, c, cd, cdd, np.cumsum(Ec[::-1])[::-1]])[sys_dae.z_order]
