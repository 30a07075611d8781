"""The DAE that ``casadi.integrator`` takes, built from a :class:`~symbeam.model.hub_beam.HubBeamModel`.

Two forms of the same equations:

* ``implicit`` (IDAS): states ``x = (q, qd, work)``, algebraic variables ``z = qdd`` (and, in
  running sums, the running foreshortening integrals), residual ``M(q) qdd - f(q, qd, t) = 0``
  formed by AD, no dense mass matrix;
* ``explicit`` (CVODES): ``qdd = M(q)^-1 f`` with a sparse LDL solve inside the right-hand
  side, the work of the hub torque as a quadrature.

With a prescribed hub rate the states are ``x = (theta, A, B, dA, dB)`` and ``theta'``,
``theta''`` come from the drive; with an applied torque ``x = (theta, A, B, dtheta, dA, dB)``.

:func:`build_dae` builds a :class:`SystemDAE`, :func:`system` keeps it with the model;
:mod:`symbeam.simulation.simulate` integrates it and :mod:`symbeam.codegen.generate` writes it as C.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import scipy.sparse

from .cell_data import alike
from .compact import COMPACT_COUPLINGS, Stages, compact_equations
from .gathers import gathering, run_shift
from ..errors import bad_value
from .explicit import solved_explicit
from ..model.hub_beam import HubBeamModel
from .ordering import banded_order


@dataclasses.dataclass(frozen=True)
class SystemDAE:
    """The DAE handed to ``casadi.integrator`` and the functions to read its states.

    ``dae`` has the keys ``x``, ``z`` (IDAS only), ``p``, ``t``, ``ode``, ``alg`` and, in the
    explicit form, ``quad``. The parameters ``p`` (named by :attr:`p_names`) are
    ``(t_shift, *model parameters, *drive parameters)``: the integrator runs on local time
    ``t`` and the drive sees ``t + t_shift``, so one integrator serves every chunk of a long
    run; then the beam's ``E, rho, S, I, J_h, a`` (:data:`symbeam.beam.PARAMETERS`, for a
    parametric model) and the drive's (``omega0, ts`` of a spin-up, ``tau0, tt`` of the sine
    torque, the values of a torque profile), so that one DAE, one integrator and one compiled
    library serve every value of them (:meth:`parameters` gives them for a model and a drive).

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
    drive_terms: ca.Function   # (t, x, p) -> (hub rate or torque, hub acceleration of a prescribed drive)
    x_names: tuple[str, ...]
    #: metres of displacement per unit of each state (1 for the hub angle and the work): the
    #: integrators' absolute tolerance is ``atol / x_scale``
    x_scale: np.ndarray = dataclasses.field(compare=False)
    n_z: int = 0
    z_order: np.ndarray | None = None   # how the algebraic variables are ordered (see symbeam.assembly.ordering)
    cache: dict = dataclasses.field(default_factory=dict, compare=False, repr=False)
    p_names: tuple[str, ...] = ("t_shift",)
    n_model_p: int = 0
    #: assembled from cells (``compact``): ``(t, x, z, p, alg) -> jac_ode_t, ..., jac_alg_p``, the
    #: blocks of ``d(ode, alg)/d(t, x, z, p)``, ``alg`` the nominal algebraic equations
    jacobian: ca.Function | None = None
    #: states after the coordinates and rates (before the implicit form's work), from 0:
    #: ``("dissipated",)``, the energy the damping took, for a damped model
    energy_states: tuple[str, ...] = ()

    def parameters(self, model: HubBeamModel, drive, t_shift: float = 0.0) -> np.ndarray:
        """The values of ``p`` for ``model`` moved by ``drive`` (which must have the structure of
        the drive the DAE was built for)."""
        values = np.r_[t_shift, model.parameter_values[:self.n_model_p],
                       drive.parameter_values() if len(self.p_names) > 1 + self.n_model_p else []]
        if values.size != len(self.p_names):
            raise bad_value("drive", drive, f"a drive with the parameters {self.p_names[1 + self.n_model_p:]}")
        return values

    def describe(self) -> str:
        """The layout of the states, algebraic variables and parameters."""
        return (f"{self.form} DAE ({self.kind} hub): x[{self.n_x}] = ({', '.join(self.x_names)}); "
                f"z[{self.n_z}]; p[{len(self.p_names)}] = ({', '.join(self.p_names)})")

    @property
    def work_in_state(self) -> bool:
        return "quad" not in self.dae

    @property
    def channels(self) -> tuple[str, ...]:
        """The outputs of :attr:`readout` after ``q`` and ``qd``: :data:`READOUT`, then the
        model's own (:attr:`HubBeamModel.channels <symbeam.model.hub_beam.HubBeamModel.channels>`) and
        :attr:`energy_states`."""
        return tuple(self.readout.name_out()[2:])

    def initial_state(self, q0: np.ndarray, qd0: np.ndarray) -> np.ndarray:
        x0 = np.concatenate([q0, qd0[1:]] if self.kind == "prescribed" else [q0, qd0])
        x0 = np.append(x0, np.zeros(len(self.energy_states)))
        return np.append(x0, 0.0) if self.work_in_state else x0

    def function(self) -> ca.Function:
        """The DAE as one Function ``(t, x, z, p, u) -> (ode, alg, quad, zero)``, the layout
        ``casadi.integrator`` accepts in place of the dict (used for code generation)."""
        d = self.dae
        X = ca.SX if isinstance(d["x"], ca.SX) else ca.MX
        z = d.get("z", X(0, 1))
        return ca.Function("dae", [d["t"], d["x"], z, d["p"], X(0, 1)],
                           [d["ode"], d.get("alg", X(0, 1)), d.get("quad", X(0, 1)), X(0, 1)],
                           ["t", "x", "z", "p", "u"], ["ode", "alg", "quad", "zero"],
                           {"max_num_dir": int(__import__("os").environ.get("MAXDIR", "64"))} if X is ca.MX else {})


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
    x, t, p
        The states (``(theta, q_f, v_f)`` prescribed, ``(q, qd)`` under a torque), the local
        time and the parameters ``(t_shift, *model parameters, *drive parameters)`` (the drive
        sees ``t + t_shift``; its parameters are symbols when the model is parametric).
    pm
        The model's parameters, ``p[1:1 + len(model.parameter_names)]``.
    drv
        The drive's expression at ``t + t_shift``: the hub rate or the torque.
    q, qd
        All coordinates and rates in terms of ``x`` (and ``drv``).
    alpha
        The prescribed hub acceleration ``d drv / dt``; ``None`` under a torque.
    """
    n = model.n
    names = parameter_names(model, drive)
    t, p = X.sym("t"), X.sym("p", len(names))
    nm = len(model.parameter_names)
    pm, pd = p[1:1 + nm], p[1 + nm:]
    law = drive.symbolic(t + p[0], pd) if len(names) > 1 + nm else drive.expression(t + p[0])
    if drive.kind == "prescribed":
        theta, qf, vf = X.sym("theta"), X.sym("qf", n - 1), X.sym("vf", n - 1)
        x = ca.vertcat(theta, qf, vf)
        q, qd = ca.vertcat(theta, qf), ca.vertcat(law, vf)
        return x, t, p, pm, law, q, qd, ca.jacobian(law, t)
    q, qd = X.sym("q", n), X.sym("qd", n)
    # a feedback law of the state (symbeam.control.feedback) sees the coordinates and rates as well
    drv = drive.feedback(t + p[0], q, qd, pd) if hasattr(drive, "feedback") else law
    return ca.vertcat(q, qd), t, p, pm, drv, q, qd, None


def parameter_names(model: HubBeamModel, drive) -> tuple[str, ...]:
    """Names of the DAE's parameters: ``t_shift``, the model's, and the drive's when the model
    is parametric (a model with baked numbers gets a drive with baked numbers too)."""
    own = tuple(getattr(drive, "parameters", ())) if model.parametric else ()
    return ("t_shift",) + tuple(model.parameter_names) + own


def structure(model: HubBeamModel, drive):
    """What the DAE of ``model`` under ``drive`` depends on besides the values of its parameters."""
    return drive.structure() if model.parametric and hasattr(drive, "structure") else drive


def system(model: HubBeamModel, drive, form: str = "implicit", running_sums: bool = True,
           compact: bool = False) -> SystemDAE:
    """:func:`build_dae`, kept with the model's derivation: a model simulated again under a drive
    of the same structure (any parameter values) reuses its DAE, its integrators and
    (``compiled=True``) its library; so do the models of :meth:`HubBeamModel.with_beam`."""
    per_model = model.cache.setdefault("systems", {})
    try:
        key = (structure(model, drive), form, running_sums, compact)
        hash(key)
    except TypeError:                      # a drive that cannot be hashed is built anew
        return build_dae(model, drive, form, running_sums, compact)
    if key not in per_model:
        per_model[key] = build_dae(model, drive, form, running_sums, compact)
    return per_model[key]


def build_dae(model: HubBeamModel, drive, form: str = "implicit", running_sums: bool = True,
              compact: bool = False) -> SystemDAE:
    """The integrator's DAE for ``model`` moved by ``drive``; ``form`` is ``"implicit"`` or ``"explicit"``.

    ``running_sums``: the implicit form of a model whose equations come in running sums
    (:attr:`symbeam.model.lagrange.EquationsOfMotion.chained`; full coupling) takes the running
    foreshortening integrals as algebraic variables: a sparse, banded Newton matrix whose
    work grows linearly with the DOFs. ``False``: the accelerations alone (dense Jacobian).

    ``compact``: the implicit form's equations assembled from cells by one cell function mapped
    over them (:mod:`symbeam.assembly.compact`; ``MX``), for a parametric model of a coupling in
    :data:`~symbeam.assembly.compact.COMPACT_COUPLINGS` (in running sums when it has the
    foreshortening); otherwise the flat ``SX`` expressions. The same equations to roundoff.
    """
    if form not in ("implicit", "explicit"):
        raise bad_value("form", form, "'implicit' (IDAS) or 'explicit' (CVODES)")
    kind = getattr(drive, "kind", None)
    if kind not in ("prescribed", "torque"):
        raise bad_value("drive", drive, "a drive from symbeam.drive (PrescribedSpin, SpinUp, AppliedTorque, SineTorque)")
    if form == "explicit" and compact and compactable(model, form):   # solved from the implicit form
        implicit = build_dae(model, drive, "implicit", running_sums, True)
        return dataclasses.replace(implicit, form=form, **solved_explicit(implicit))
    n, eom, outputs = model.n, model.equations, model.output_function
    labels = (("theta",) + eom.labels[1:] + tuple("d" + s for s in eom.labels[1:]) if kind == "prescribed"
              else eom.labels + tuple("d" + s for s in eom.labels))
    scale = model.coordinate_scales()
    x_scale = np.r_[scale, scale[1:]] if kind == "prescribed" else np.r_[scale, scale]
    energy = ("dissipated",) if model.damped else ()
    channels = READOUT + model.channels + energy
    labels, x_scale = labels + energy, np.r_[x_scale, np.ones(len(energy))]
    # a drive written with MX operations cannot enter an SX graph
    probe = drive.expression(ca.SX.sym("t"))
    X = ca.SX if isinstance(probe, ca.SX) else ca.MX
    ce = None
    if compact and compactable(model, form, running_sums):
        ce = compact_equations(model.structure, model.layout)
        outputs = ce.outputs
    x, t, P, pm, drv, q, qd, alpha = coordinates(model, drive, X)
    drive_terms = ca.Function("drive_terms", [t, x, P], [drv, alpha if alpha is not None else X(0)], ["t", "x", "p"],
                              ["drive", "alpha"])
    layout = dict(p_names=parameter_names(model, drive), n_model_p=pm.numel(), energy_states=energy)
    spent = [X.sym(name) for name in energy]            # the energy the damping took
    n_a = n - 1 if kind == "prescribed" else n          # accelerations solved for
    if form == "implicit":
        a = X.sym("a", n_a)
        qdd = ca.vertcat(alpha, a) if kind == "prescribed" else a
        u = 0 if kind == "prescribed" else drv
        order, CO, CI = None, None, None
        if ce is not None:                 # the cells' outputs as symbols CO, their inputs CI
            CO = X.sym("co", ce.given_cells.sparsity_in("co"))
            given = _GivenCells(ce.given_cells, CO)
            eom = dataclasses.replace(eom, residual=given if ce.residual is not None else None,
                                      chained=given if ce.chained is not None else None)
        if eom.chained is None or not running_sums:
            z, res = a, eom.residual(q, qd, qdd, u, pm)
            syms = [a]
            alg = res[n - n_a:]
        else:
            z, res, alg, syms = _chained_equations(eom, q, qd, qdd, a, u, pm, n - n_a, X)
        # see HubBeamModel.stiffness_scale; a parametric model's is that expression of its
        # parameters; assembled from cells, the symbol ``s`` until the DAE is closed (_assembled
        # differentiates around it)
        scale = X(model.scale_of(pm) if pm.numel() else model.stiffness_scale)
        s = X.sym("s") if ce is not None else scale
        alg = alg / s
        # the basis orders its coordinates field by field (A, then B): banded once interleaved
        cells = (CO, given.ci, ce.blocks) if ce is not None else None
        order = banded_order(alg, z, ca.vertcat(q[n - n_a:], qd[n - n_a:]), n_a, cells)
        z, alg = z[order], alg[order]
        if ce is not None:
            CI = given.ci
        if X is ca.MX:                     # an MX input must be one symbol: the permuted z
            zs = X.sym("z", z.numel())
            sizes = np.cumsum([0] + [v.numel() for v in syms]).tolist()
            res, alg, a, *CI = ca.substitute([res, alg, a] + ([CI] if CI is not None else []), syms,
                                             ca.vertsplit(zs[np.argsort(order)], sizes))
            CI, z = (CI[0] if CI else None), zs
        tau = res[0] if kind == "prescribed" else drv
        work = X.sym("work")
        xw = ca.vertcat(x, *spent, work)
        power = [given.power if ce is not None else model.dissipation_function(q, qd, pm)] if spent else []
        dae = {"x": xw, "z": z, "p": P, "t": t, "alg": alg,
               "ode": ca.vertcat(qd, a, *power, tau * qd[0])}
        jacobian = None
        if ce is None:
            readout = ca.Function("readout", [t, xw, z, P], [q, qd, tau, *outputs(q, qd, pm), *spent],
                                  ["t", "x", "z", "p"], ["q", "qd", *channels])
        else:
            dae, jacobian, readout = _assembled(dae, ce, CO, CI, [q, qd, tau], (q, qd, pm), (s, scale), spent,
                                                channels)
        return SystemDAE(dae=dae, form=form, kind=kind, n_x=xw.numel(), readout=readout,
                         drive_terms=drive_terms, x_names=labels + ("work",), n_z=z.numel(), z_order=order,
                         x_scale=np.r_[x_scale, 1.0], jacobian=jacobian, **layout)
    # the explicit form needs M^-1: MX around a sparse LDL solve of the SX mass matrix
    M, f = eom.mass_matrix(q, qd, pm), eom.forcing(q, qd, 0 if kind == "prescribed" else drv, pm)
    if kind == "prescribed":
        mats = ca.Function("mf", [x, t, P], [M[1:, 1:], f[1:] - M[1:, 0] * alpha, alpha])
    else:
        mats = ca.Function("mf", [x, t, P], [M, f, X(0, 1)])
    xm, tm, sm = ca.MX.sym("x", x.numel() + len(spent)), ca.MX.sym("t"), ca.MX.sym("p", P.numel())
    Mm, fm, am = mats(xm[:x.numel()], tm, sm)
    acc = ca.solve(Mm, fm, "ldl")
    qm, qdm, drvm, pmm = ca.Function("state", [x, t, P], [q, qd, drv, pm])(xm[:x.numel()], tm, sm)
    qddm = ca.vertcat(am, acc)
    torque = eom.residual(qm, qdm, qddm, 0, pmm)[0] if kind == "prescribed" else drvm
    power = [model.dissipation_function(qm, qdm, pmm)] if spent else []
    dae = {"x": xm, "p": sm, "t": tm, "ode": ca.vertcat(qdm, acc, *power), "quad": torque * qdm[0]}
    zm = ca.MX(0, 1)
    readout = ca.Function("readout", [tm, xm, zm, sm], [qm, qdm, torque, *model.output_function(qm, qdm, pmm),
                                                        *ca.vertsplit(xm[x.numel():])],
                          ["t", "x", "z", "p"], ["q", "qd", *channels])
    return SystemDAE(dae=dae, form=form, kind=kind, n_x=xm.numel(), readout=readout,
                     drive_terms=drive_terms, x_names=labels, x_scale=x_scale, **layout)


class _GivenCells:
    """:attr:`symbeam.assembly.compact.CompactEquations.given_cells` called as ``eom.residual`` or
    ``eom.chained`` are, the cells' outputs the symbols ``CO``; keeps the cells' inputs ``ci``."""

    def __init__(self, given: ca.Function, CO):
        self.given, self.CO, self.ci, self.power = given, CO, None, None

    def size1_in(self, name: str) -> int:
        return self.given.size1_in(name)

    def __call__(self, *args):
        outs = dict(zip(self.given.name_out(), self.given(*args, self.CO)))
        self.ci = self.given(*args, ca.DM.zeros(self.CO.sparsity()))[-1]     # not a function of CO
        self.power = outs.pop("power", None)          # of a damped model: the power the damping takes
        outs.pop("ci")
        return outs["res"] if len(outs) == 1 else list(outs.values())


def _assembled(dae: dict, ce, CO, CI, read: list, qqp, scaling, spent: list, names_out: tuple):
    """The DAE, its Jacobian and its readout with the cells evaluated by one mapped Function
    (:class:`symbeam.assembly.compact.Stages`). The Jacobian is assembled as a finite-element code
    assembles a stiffness matrix, ``dF/dy = dF/dy|_co + dF/dco blockdiag(d co_j/d ci_j) dci/dy``
    (``y = (t, x, z, p)``; the glue's derivatives by AD on its scalar expressions, the cells'
    from one mapped Function). ``read``: ``q``, ``qd`` and the hub torque; ``qqp = (q, qd, p)``
    for the readout's channels. ``scaling = (s, scale)``: the algebraic equations are divided by
    the symbol ``s``, to be ``scale(p)``; the glue is differentiated at fixed ``s`` and the
    scale's own derivative, ``-alg ds/dp / s``, added from the nominal ``alg`` (an input of
    the Jacobian, as of CasADi's ``jac_dae``): the glue's code is not repeated for it.
    ``spent``: the states of the energy the damping took, read out last (``names_out``)."""
    s, scale = scaling
    ins, names = [dae["t"], dae["x"], dae["z"], dae["p"]], ["t", "x", "z", "p"]
    stages = Stages(ce.data.shape[1])
    stages.add(ce.cell, [CI, ce.data], [CO])
    raw = ca.substitute(dae["alg"], s, 1)                # divided by the scale in MX, one operation
    closed = stages.lower("dae_cells", ins, [dae["ode"], raw], names, ["ode", "alg"])
    channels = ce.staged_outputs(*qqp, stages)
    readout = stages.lower("readout", ins, read + channels + spent, names, ["q", "qd", *names_out])
    y, ci = ca.vertcat(*ins), ca.vec(CI)
    F = [dae["ode"], raw]
    glue = gathering("glue_jacobians", ins + [CO], [ca.jacobian(f, v) for f in F for v in ins]
                     + [ca.jacobian(f, CO) for f in F] + [ca.jacobian(ci, v) for v in ins])
    insm = [ca.MX.sym(nm, v.sparsity()) for nm, v in zip(names, ins)]
    alg_nominal = ca.MX.sym("alg", dae["alg"].sparsity())
    cim = stages.arguments[0, 0](*insm)
    sv, dsdp = ca.Function("scale", ins, [scale, ca.jacobian(scale, dae["p"])])(*insm)
    out = glue(*insm, ce.cells(cim, ce.data))
    Fy, Fco, ciy = out[:8], out[8:10], out[10:]
    blocks = ca.MX(ce.blocks, ca.vec(ce.cell_jacobian(cim, ce.data)))
    cells = [ca.mtimes(blocks, c) for c in ciy]          # d co / d(t, x, z, p)
    J = [Fy[4 * k + i] + ca.mtimes(Fco[k], cells[i]) for k in range(2) for i in range(4)]
    J[4:] = [j / sv for j in J[4:]]                       # the algebraic equations are divided by s
    J[7] = J[7] - ca.mtimes(alg_nominal, dsdp) / sv
    jac = ca.Function("jacobian", insm + [alg_nominal], J, names + ["alg"],
                      [f"jac_{o}_{i}" for o in ("ode", "alg") for i in names])
    ode, alg = closed(*insm)
    alg = alg / sv
    return {"t": insm[0], "x": insm[1], "z": insm[2], "p": insm[3], "ode": ode, "alg": alg}, jac, readout


def compactable(model: HubBeamModel, form: str = "implicit", running_sums: bool = True) -> bool:
    """Whether :func:`build_dae` can assemble this DAE from cells (``compact=True``)."""
    return (model.parametric and model.coupling in COMPACT_COUPLINGS and alike(model.structure.mounts)
            and (model.equations.chained is None or form == "implicit" and running_sums))


def _chained_equations(eom, q, qd, qdd, a, u, pm, skip: int, X):
    """Algebraic variables and equations of the implicit form in running sums.

    ``z = (a, c, c', c'', sigma)``: the accelerations, the running sums of the increments, their
    two rates and the reverse running sum of ``E_c``, tied by one recurrence each
    (``c_j = c_{j-1} + inc_j``, ``sigma_j = sigma_{j+1} + Ec_j``). Returns ``z``, the residual of
    all coordinates and the algebraic equations (the residual without its first ``skip`` rows).
    """
    m = eom.chained.size1_in("c")
    c, cd, cdd, sigma = (X.sym(name, m) for name in ("c", "cd", "cdd", "sigma"))
    res, Ec, inc, dinc, ddinc = eom.chained(q, qd, qdd, c, cd, cdd, sigma, u, pm)
    shift = ca.DM(run_shift(eom.runs or (m,)))     # (shift v)_j = v_{j-1}, 0 at the start of a run
    before, after = (lambda v: ca.mtimes(shift, v)), (lambda v: ca.mtimes(shift.T, v))
    alg = ca.vertcat(res[skip:], c - before(c) - inc, cd - before(cd) - dinc, cdd - before(cdd) - ddinc,
                     sigma - after(sigma) - Ec)
    return ca.vertcat(a, c, cd, cdd, sigma), res, alg, [a, c, cd, cdd, sigma]
