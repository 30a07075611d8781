"""The DAE that ``casadi.integrator`` takes, built from a :class:`~symbeam.model.hub_beam.HubBeamModel`.

Two forms of the same equations:

* ``implicit`` (IDAS): states ``x = (q, qd, work)``, algebraic variables ``z = qdd`` (and, in
  running sums, the running foreshortening integrals), residual ``M(q) qdd - f(q, qd, t) = 0``
  formed by AD, no dense mass matrix;
* ``explicit`` (CVODES): ``qdd = M(q)^-1 f`` with a sparse LDL solve inside the right-hand
  side, the work of the hub torque as a quadrature.

With a prescribed hub rate the states are ``x = (theta, A, B, dA, dB)`` and ``theta'``,
``theta''`` come from the drive; with an applied torque ``x = (theta, A, B, dtheta, dA, dB)``.

:func:`build_dae` builds a :class:`SystemDAE`, :func:`system` keeps it with the model, and
:func:`uses_cells` is the one place where the flat or the cell-assembled equations are chosen;
:mod:`symbeam.simulation.simulate` integrates the product and :mod:`symbeam.codegen.generate`
writes it as C, neither going back to the model for a piece of it.
"""

from __future__ import annotations

import dataclasses
import functools

import casadi as ca
import numpy as np

from .cell_data import alike
from .compact import COMPACT_COUPLINGS, GivenCells, closed_dae, compact_equations
from .gathers import run_shift
from ..errors import bad_value
from .explicit import flat_jacobian, solved_explicit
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
    #: assembled from cells: ``(t, x, z, p, alg) -> jac_ode_t, ..., jac_alg_p``, the blocks of
    #: ``d(ode, alg)/d(t, x, z, p)``, ``alg`` the nominal algebraic equations (see :meth:`blocks`)
    jacobian: ca.Function | None = None
    #: the flat explicit form: what forms its Jacobian blocks on first use (:meth:`blocks`)
    later_jacobian: object = dataclasses.field(default=None, compare=False, repr=False)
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

    @property
    def cells(self) -> bool:
        """Assembled from cells (``compact``, :mod:`symbeam.assembly.compact`: the cells' Jacobian
        blocks come with it), else the flat expressions."""
        return self.jacobian is not None

    def blocks(self) -> ca.Function | None:
        """The Jacobian blocks with :attr:`jacobian`'s signature: the cells' (:attr:`jacobian`), the
        flat explicit form's (formed by :func:`~symbeam.assembly.explicit.flat_jacobian` without
        differentiating the solve, on first use: it costs as much again as the form, which a run
        on the virtual machine never needs), or ``None`` where CasADi's own AD of
        :meth:`function` is the Jacobian (the flat implicit form)."""
        if self.jacobian is not None or self.later_jacobian is None:
            return self.jacobian
        if "blocks" not in self.cache:
            self.cache["blocks"] = self.later_jacobian(self)
        return self.cache["blocks"]

    @property
    def n_accelerations(self) -> int:
        """The accelerations among the algebraic variables (all coordinates but a prescribed hub's)."""
        n = self.n_x - len(self.energy_states) - (1 if self.work_in_state else 0)
        return (n - 1) // 2 if self.kind == "prescribed" else n // 2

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


#: What a DAE is built for (:func:`uses_cells`): ``"vm"`` a run on CasADi's virtual machine, ``"run"`` a
#: compiled run of :func:`symbeam.simulate`, ``"sources"`` C sources to keep (``symbeam codegen``, the FMU).
PURPOSES = ("vm", "run", "sources")


def uses_cells(model: HubBeamModel, form: str = "implicit", running_sums: bool = True, purpose: str = "vm") -> bool:
    """Whether the DAE of ``model`` built for ``purpose`` is assembled from cells (``compact``): the
    one place where the flat and the cell-assembled equations are chosen.

    * ``"vm"``: flat; the virtual machine runs the scalar expressions faster than the cells' maps.
    * ``"run"``: cells for the implicit form where the model allows them (:func:`compactable`:
      compact code, quick to compile). The explicit form stays flat: solved from the cells'
      implicit form it evaluates the implicit form's Jacobian in every right-hand side (CVODES,
      NS-PIM 21: 1.49 s a run against 0.38 s).
    * ``"sources"``: cells wherever the model allows them (the code the size of one cell).
    """
    if purpose not in PURPOSES:
        raise bad_value("purpose", purpose, f"one of {PURPOSES}")
    if purpose == "vm" or purpose == "run" and form != "implicit":
        return False
    return compactable(model, form, running_sums)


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
            given = GivenCells(ce.given_cells, CO)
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
            dae, jacobian, readout = closed_dae(dae, ce, CO, CI, [q, qd, tau], (q, qd, pm), (s, scale), spent,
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
    # the Jacobian blocks, formed on first use from the flat equations in the symbols above
    later = functools.partial(flat_jacobian, eom, (x, t, P, pm, drv, q, qd, alpha),
                              dissipation=model.dissipation_function if spent else None) if X is ca.SX else None
    return SystemDAE(dae=dae, form=form, kind=kind, n_x=xm.numel(), readout=readout, drive_terms=drive_terms,
                     x_names=labels, x_scale=x_scale, later_jacobian=later, **layout)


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
