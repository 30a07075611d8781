"""Integration of the hub-beam equations with CasADi's SUNDIALS interface.

Two forms of the same equations:

* ``idas`` integrates the implicit form: states ``x = (q, qd)``, algebraic variables
  ``z = qdd`` and the residual ``M(q) qdd - f(q, qd, t) = 0`` (formed by AD, no dense
  mass matrix);
* ``cvodes`` integrates the explicit form ``qdd = M(q)^-1 f`` with a sparse LDL solve
  inside the right-hand side.

With a prescribed hub rate the states are ``x = (theta, A, B, dA, dB)`` and ``theta'``,
``theta''`` come from the drive; with an applied torque ``x = (theta, A, B, dtheta, dA, dB)``.
"""

from __future__ import annotations

import dataclasses
import math
import re
import sys
import time
import warnings
import weakref

import casadi as ca
import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import reverse_cuthill_mckee

from .errors import Interrupted, SimulationError, bad_value, is_interrupt, watch_interrupts
from .limits import MAX_OUTPUT_TIMES
from .model import HubBeamModel
from .result import SimulationResult

SOLVERS = ("idas", "cvodes")
#: Least absolute tolerance of IDAS's algebraic variables (see :func:`simulate`).
ALGEBRAIC_ATOL = 1e-8
#: Largest ``rtol`` and ``atol / L`` accepted, and above which a result is flagged as loose.
RTOL_MAX, RTOL_WARN = 1e-2, 1e-4
ATOL_MAX, ATOL_WARN = 1e-2, 1e-5
#: A small-slope model is flagged once ``max |tip u_y|`` exceeds this fraction of ``L``; a hub
#: radius beyond ``HUB_RADIUS_WARN L`` is flagged as far from the beam's scale.
DEFLECTION_WARN, HUB_RADIUS_WARN = 0.1, 100.0
#: Reason of a run stopped by Ctrl-C (``_integrate``).
INTERRUPTED = "interrupted (Ctrl-C)"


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


def _coordinates(model: HubBeamModel, drive, X):
    """Symbols ``x, t, t_shift`` and the coordinates, rates and drive terms expressed in them."""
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
    x, t, shift, drv, q, qd, alpha = _coordinates(model, drive, X)
    drive_terms = ca.Function("drive_terms", [t], [ca.substitute(e, shift, 0) for e in
                                                    (drv, alpha if alpha is not None else X(0))])
    n_a = n - 1 if kind == "prescribed" else n          # accelerations solved for
    if form == "implicit":
        a = X.sym("a", n_a)
        qdd = ca.vertcat(alpha, a) if kind == "prescribed" else a
        u = 0 if kind == "prescribed" else drv
        order = None
        if eom.chained is None or not running_sums:
            z, res = a, eom.residual(q, qd, qdd, u)
            alg = res[n - n_a:]
        else:
            z, res, alg = _chained_equations(eom, q, qd, qdd, a, u, n - n_a, X)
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


def _initial_acceleration(model: HubBeamModel, sys_dae: SystemDAE, q0, qd0, t0: float) -> np.ndarray:
    """The algebraic variables consistent with ``(q0, qd0)`` at ``t0``: the accelerations from
    ``M a = f`` (solved once), then the running sums (implicit form in running sums)."""
    drv, alpha = (float(v) for v in sys_dae.drive_terms(t0))
    eom = model.eom
    n = eom.n
    M = _evaluate_columns(eom.mass_times, np.tile(q0, (n, 1)), np.tile(qd0, (n, 1)), np.eye(n),
                          cache=sys_dae.cache)[0].T
    u = 0.0 if sys_dae.kind == "prescribed" else drv
    f = np.array(eom.forcing(q0, qd0, u)).ravel()
    _check_mass(model, M if sys_dae.kind == "torque" else M[1:, 1:])
    if sys_dae.kind == "prescribed":
        a = np.linalg.solve(M[1:, 1:], f[1:] - M[1:, 0] * alpha)
        qdd = np.r_[alpha, a]
    else:
        a = qdd = np.linalg.solve(M, f)
    if sys_dae.n_z == a.size:
        return a
    m = eom.chained.size1_in("c")
    zero = np.zeros(m)
    _, _, inc, dinc, ddinc = (np.array(v).ravel() for v in eom.chained(q0, qd0, qdd, zero, zero, zero, zero, u))
    c, cd, cdd = np.cumsum(inc), np.cumsum(dinc), np.cumsum(ddinc)
    Ec = np.array(eom.chained(q0, qd0, qdd, c, cd, cdd, zero, u)[1]).ravel()
    return np.concatenate([a, c, cd, cdd, np.cumsum(Ec[::-1])[::-1]])[sys_dae.z_order]


def _check_mass(model: HubBeamModel, M: np.ndarray) -> None:
    """Refuse a start whose mass matrix is singular (no consistent accelerations).

    The case met in practice: a torque-driven hub with ``J_h = 0`` and ``a = 0`` on NS-PIM. Its
    clamp acts on the curvature only, so the hub can turn while the beam's nodes counter-rotate
    by ``v = -x dtheta``: the beam does not move, that motion has no kinetic energy (FEM and AMM
    keep ``v'(0) = 0`` and have no such motion)."""
    w = np.linalg.eigvalsh(0.5 * (M + M.T))
    if w[0] > 1e-12 * w[-1]:
        return
    beam = model.beam
    if M.shape[0] == model.n and beam.hub_inertia < 1e-9 * beam.beam_inertia:
        raise bad_value("hub_inertia", beam.hub_inertia,
                        f"J_h > 0 for a torque-driven hub on {model.basis.name} (a hub radius of 0): the "
                        "mass matrix is singular, the hub can turn against a rigid counter-rotation of the "
                        "beam's nodes that has no inertia (the basis does not hold v'(0) = 0)")
    raise bad_value("model", model, f"a model with a regular mass matrix (its eigenvalues span "
                                    f"{w[0]:.3g} to {w[-1]:.3g} at the start)")


def _time_grid(t_end, dt, t) -> np.ndarray:
    if t is not None:
        grid = np.asarray(t, dtype=float)
        if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) <= 0) or not np.all(np.isfinite(grid)):
            raise bad_value("t", t if grid.size < 6 else "array", "an increasing array of at least 2 finite times")
        return grid
    for name, value in (("t_end", t_end), ("dt", dt)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise bad_value(name, value, "a finite number > 0")
    if t_end / dt > MAX_OUTPUT_TIMES:
        raise bad_value("t_end/dt", f"{t_end:g}/{dt:g}", f"a step giving at most {MAX_OUTPUT_TIMES} output times (t_end / dt = "
                                  f"{t_end / dt:.3g}; {8 * t_end / dt / 2**30:.3g} GiB a state): a larger "
                                  "dt, a shorter t_end, or an explicit grid t")
    n = int(round(t_end / dt))
    if n < 1 or abs(n * dt - t_end) > 1e-9 * t_end:
        raise bad_value("dt", dt, f"a step that divides t_end={t_end} into whole intervals")
    return np.linspace(0.0, t_end, n + 1)


class _Progress:
    """Prints ``t = ... / ... s`` to stderr once a run has taken more than ``after`` seconds."""

    def __init__(self, label: str, t_end: float, enabled: bool | None, after: float = 2.0):
        self.label, self.t_end, self.enabled, self.after = label, t_end, enabled, after
        self.start, self.shown = time.perf_counter(), False

    def update(self, t_now: float) -> None:
        elapsed = time.perf_counter() - self.start
        if self.enabled is False or (self.enabled is None and elapsed < self.after):
            return
        self.shown = True
        print(f"\r{self.label}: t = {t_now:7.2f} / {self.t_end:g} s ({100 * t_now / self.t_end:3.0f} %), "
              f"{elapsed:5.1f} s elapsed", end="", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.shown:
            print(file=sys.stderr, flush=True)


def simulate(model: HubBeamModel, drive, t_end: float = 20.0, dt: float = 0.01, t=None,
             solver: str = "idas", rtol: float = 1e-6, atol: float = 1e-8, q0=None, qd0=None,
             progress: bool | None = None, options: dict | None = None, label: str | None = None,
             compiled: bool = False, running_sums: bool = True, chunks: int | None = None) -> SimulationResult:
    """Integrate the hub-beam equations and collect the named outputs.

    Parameters
    ----------
    model : HubBeamModel
    drive : PrescribedSpin, SpinUp, AppliedTorque or SineTorque
    t_end, dt : float
        Output grid ``0, dt, ..., t_end`` (s); or give ``t``, any increasing grid.
    solver : {"idas", "cvodes"}
        IDAS on the implicit form ``M qdd = f``, or CVODES on the explicit form.
    rtol, atol : float
        Integrator tolerances. ``atol`` is in metres of beam displacement (m/s for the rates,
        rad for the hub angle): each coordinate gets ``atol`` divided by the largest
        displacement one unit of it gives (:meth:`ShapeBasis.coordinate_scales
        <symbeam.bases.base.ShapeBasis.coordinate_scales>`), so that nodal values, Hermite
        slopes and modal amplitudes are held to the same physical accuracy. The defaults keep
        the tip deflection of the paper's spin-up within 1e-4 m of a run at ``rtol = 1e-10``
        for every basis; the BDF order is capped at 2 (see below). IDAS's algebraic variables
        (outside its error test) get ``max(atol, ALGEBRAIC_ATOL)``. ``options={"abstolv": [...]}``
        sets the tolerance of every state (and algebraic variable) yourself: at ``rtol = 1e-10``
        fine meshes need floors (FEM 40: 1e-10 on the rates; NS-PIM 161: 1e-6 on the
        algebraic variables), as ``benchmarks/speed.py`` sets for its references.
    q0, qd0 : array_like, optional
        Initial coordinates and rates (all ``model.n`` of them; at rest by default). With a
        prescribed drive the hub rate is the drive's.
    progress : bool, optional
        Progress on stderr: ``None`` shows it once a run takes more than 2 s; ``False`` never.
    options : dict, optional
        Further options for ``casadi.integrator``.
    compiled : bool
        Run on the equations generated as C and compiled into a shared library
        (:mod:`symbeam.codegen`; cached, so only the first run pays ``meta["codegen_s"]``);
        without a C compiler this falls back to the CasADi virtual machine with a warning.
    running_sums : bool
        IDAS with the running foreshortening integrals as algebraic variables (sparse Newton
        matrix, the default; see :func:`build_dae`), or ``False`` for the accelerations alone.
        The same equations: the trajectories agree to the integrator's tolerance.
    chunks : int, optional
        Integrator calls the run is split into (one integrator, its clock shifted; the same
        results to the tolerance). Default: 10 when progress may be shown, else 1. After a
        failure or a Ctrl-C the result holds the chunks completed, so more chunks lose less.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        When the integrator fails or the solution stops being finite; its ``partial``
        attribute holds the trajectory up to that time.
    symbeam.errors.Interrupted
        On Ctrl-C (a ``KeyboardInterrupt``), with the trajectory up to then in ``partial``.
    ValueError
        A bad argument, tolerances beyond ``rtol <= 1e-2``, ``atol <= 1e-2 L``, a drive that is
        not finite on the grid, or a start with a singular mass matrix (``J_h = 0`` on NS-PIM).

    Warns
    -----
    RuntimeWarning
        Loose tolerances, or a result far outside the model's validity (tip deflection over
        ``0.1 L`` in a small-slope model, a hub radius over 100 L); also in ``meta["warnings"]``.

    Notes
    -----
    ``meta["simulate_s"]`` is the wall time of the call without code generation: building
    the DAE and the integrator, integrating and reading the channels out. The DAE, the
    integrators and the loaded library are kept with the model, so a second run of the same
    model and drive (a sweep, a repeated run) pays only the integration and the readout.
    """
    start = time.perf_counter()
    if solver not in SOLVERS:
        raise bad_value("solver", solver, f"one of {SOLVERS}")
    notes = _check_tolerances(rtol, atol, model.beam.length)
    grid = _time_grid(t_end, dt, t)
    q0 = np.zeros(model.n) if q0 is None else np.asarray(q0, dtype=float).copy()
    qd0 = np.zeros(model.n) if qd0 is None else np.asarray(qd0, dtype=float).copy()
    for name, v in (("q0", q0), ("qd0", qd0)):
        if v.shape != (model.n,) or not np.all(np.isfinite(v)):
            raise bad_value(name, v, f"{model.n} finite numbers, ordered as {model.eom.labels}")
    sys_dae = system(model, drive, "implicit" if solver == "idas" else "explicit", running_sums)
    _check_drive(drive, sys_dae, grid)
    oracle, readout, codegen_s = sys_dae.dae, sys_dae.readout, 0.0
    if compiled:
        from .codegen import compiled_dae
        lib = compiled_dae(model, drive, sys_dae.form, sys_dae=sys_dae)
        if lib is not None:
            oracle, readout, codegen_s = lib.dae, lib.readout, lib.codegen_s
    if sys_dae.kind == "torque" and q0[0] == 0 and qd0[0] == 0:
        q0[0], qd0[0] = drive.theta0, drive.rate0
    elif sys_dae.kind == "prescribed":
        q0[0] = drive.theta0 if q0[0] == 0 else q0[0]
        qd0[0] = float(sys_dae.drive_terms(grid[0])[0])
    x0 = sys_dae.initial_state(q0, qd0)
    z0 = _initial_acceleration(model, sys_dae, q0, qd0, grid[0]) if sys_dae.n_z else None
    # BDF orders 3-5 are not A-stable: the undamped axial and high bending modes (eigenvalues
    # near the imaginary axis, up to ~1e4 rad/s) make them collapse the step; BDF2 is A-stable.
    # The Newton matrix of IDAS, [[-cj I, 0, 0], [0, -cj I, I], [dr/dq, dr/dv, M]], is solved
    # by sparse LU (csparse): twice as fast as CasADi's default sparse QR on these blocks.
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 20000, "max_order": 2,
            "linear_solver": "csparse"}
    if solver == "idas":
        # The algebraic variables (accelerations, running sums, their recurrences) are kept out
        # of the error test; their tolerance enters only IDAS's Newton convergence test, where
        # at tight tolerances the roundoff of the stiff axial forces in them exceeds atol and
        # the corrector never converges (NS-PIM 41 at rtol 1e-10, atol 1e-12: 15331 convergence
        # failures, 37 s for 5 s of spin-up; with 1e-10 or more on them: none, 0.3 s, the same
        # result). A floor, so that the default tolerances keep their accuracy. The roundoff
        # grows with the mesh: NS-PIM 161 at rtol 1e-10 needs 1e-6 on the accelerations
        # (options={"abstolv": [...]}, as benchmarks/speed.py does for its references).
        opts["suppress_algebraic"] = True
        # atol is in metres (m/s) of beam displacement: a coordinate moving the beam by s metres
        # a unit (a Hermite slope, a normalised mode) gets atol / s (ShapeBasis.coordinate_scales)
        opts["abstolv"] = list(atol / sys_dae.x_scale) + [max(atol, ALGEBRAIC_ATOL)] * sys_dae.n_z
    else:
        opts["abstol"] = atol / sys_dae.x_scale.max()      # CVODES takes one: the strictest
    opts.update(options or {})
    label = label or f"{model.basis.name} {solver}"
    # a deformation coordinate beyond 1000 beam lengths has left any meaning: stop as a failure
    with watch_interrupts():
        X, Z, W, err, steps = _integrate(sys_dae, oracle, solver, grid, x0, z0, opts,
                                         _Progress(label, grid[-1], progress), n_q=model.n,
                                         diverged=1e3 * model.beam.length, chunks=chunks)
    res = _collect(model, sys_dae, readout, grid[:len(X)], X, Z, W, solver, rtol, atol)
    res.meta.update(codegen_s=codegen_s, compiled=oracle is not sys_dae.dae, steps=steps,
                    simulate_s=time.perf_counter() - start - codegen_s,
                    warnings=notes + _validity(model, res), status="complete" if err is None else "failed")
    for note in res.meta["warnings"]:
        warnings.warn(f"symbeam: {note}", RuntimeWarning, stacklevel=2)
    if err is not None and err[1] == INTERRUPTED:
        res.meta.update(status="interrupted", error=f"interrupted at t = {err[0]:.6g} s")
        raise Interrupted(f"t = {err[0]:.6g} s of {grid[-1]:g} s", partial=res)
    if err is not None:
        t_fail, why = err
        raise SimulationError(
            f"{solver} failed at t = {t_fail:.6g} s ({model.basis.name}, {model.dofs} DOFs, coupling "
            f"{model.coupling}): {why}. The trajectory up to t = {res.t[-1]:.6g} s is in .partial. "
            "Hints: a diverging response (large deformation with coupling='zero' or too few modes) cannot "
            "be integrated; otherwise try tighter rtol/atol or the other solver.", t_fail, partial=res,
            reason=why)
    return res


def _check_tolerances(rtol, atol, length: float) -> list[str]:
    """Refuse tolerances that leave no accuracy; the notes of loose ones."""
    for name, value, top, unit in (("rtol", rtol, RTOL_MAX, ""), ("atol", atol, ATOL_MAX * length, " m")):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and 0 < value <= top):
            extra = f" ({ATOL_MAX:g} of the beam length {length:g} m; atol is in metres)" if name == "atol" else ""
            raise bad_value(name, value, f"a number in (0, {top:g}]{extra}")
    notes = []
    if rtol > RTOL_WARN:
        notes.append(f"rtol={rtol:g} is loose (above {RTOL_WARN:g}): expect errors of that order")
    if atol > ATOL_WARN * length:
        notes.append(f"atol={atol:g} m is loose against the beam length {length:g} m (above {ATOL_WARN:g} L)")
    return notes


def _check_drive(drive, sys_dae: SystemDAE, grid: np.ndarray) -> None:
    """The drive's value (hub rate or torque) finite at every output time, its start finite."""
    for name in ("theta0", "rate0"):
        value = getattr(drive, name, 0.0)
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise bad_value(f"drive.{name}", value, "a finite number")
    values = np.vstack([np.asarray(v, dtype=float).ravel() for v in sys_dae.drive_terms.map(len(grid))(grid)])
    bad = ~np.all(np.isfinite(values), axis=0)
    if bad.any():
        what = "hub rate" if sys_dae.kind == "prescribed" else "hub torque"
        raise bad_value("drive", drive, f"a drive whose {what} (and its rate) is finite: it is "
                                        f"{values[0, np.argmax(bad)]!r} at t = {grid[np.argmax(bad)]:g} s")


def _validity(model: HubBeamModel, res: SimulationResult) -> list[str]:
    """Notes on a result far outside the model's range of validity."""
    L, notes = model.beam.length, []
    peak = float(np.max(np.abs(res["tip_uy"]))) if len(res.t) else 0.0
    if model.coupling != "exact" and peak > DEFLECTION_WARN * L:
        notes.append(f"max |tip u_y| = {peak:.3g} m is {peak / L:.2g} of the beam length: beyond the "
                     f"small-slope kinematics of the '{model.coupling}' model")
    if model.beam.hub_radius > HUB_RADIUS_WARN * L:
        notes.append(f"hub radius {model.beam.hub_radius:g} m is over {HUB_RADIUS_WARN:g} beam lengths")
    return notes


def _integrate(sys_dae: SystemDAE, oracle, solver, grid, x0, z0, opts, progress, n_q: int = 1,
               diverged: float = np.inf, chunks: int | None = None):
    """Integrate chunk by chunk; returns states, accelerations (IDAS), work, ``None`` or
    ``(t_fail, reason)``, and the number of steps.

    One integrator serves every chunk (the drive's clock is shifted by ``p``) and is kept in
    ``sys_dae.cache`` for the next run. A restart costs the step-size history and the Newton
    matrix, so a run shown with progress has 10 chunks and a run with ``progress=False`` only
    one (the same results to the integrator's tolerance, and never dependent on timing); IDAS
    restarts from the accelerations it ended with (consistent: no ``IDACalcIC``).
    """
    n_int = len(grid) - 1
    steps = np.diff(grid)
    uniform = np.allclose(steps, steps[0], rtol=1e-9, atol=0)
    if chunks is None:
        chunks = 10 if uniform and n_int > 40 and progress.enabled is not False else 1
    elif not (isinstance(chunks, int) and chunks >= 1):
        raise bad_value("chunks", chunks, "an integer >= 1 or None")
    chunk = max(1, math.ceil(n_int / chunks))
    n_steps = [0]
    if sys_dae.n_z:
        opts = {"calc_ic": False, **opts}
    opts_key = repr(sorted(opts.items()))

    def integrator(k: int, i0: int) -> ca.Function:
        key = (id(oracle), solver, opts_key, k) + ((steps[0],) if uniform else (i0,))
        if key not in sys_dae.cache:
            tout = grid[i0 + 1:i0 + k + 1] - grid[i0]
            try:
                F = ca.integrator("sim", solver, oracle, 0.0, tout.tolist(), opts)
            except RuntimeError as err:
                lines = [re.sub(r"^.*\.cpp:\d+:\s*", "", ln.strip())
                         for ln in str(err).splitlines() if "option" in ln.lower()]
                raise ValueError(f"options: casadi.integrator('{solver}') rejects them: "
                                 f"{lines[0] if lines else _reason(err)} (see casadi.integrator's "
                                 f"documentation for the {solver.upper()} options)") from None
            sys_dae.cache[key] = (oracle, F)
        return sys_dae.cache[key][1]

    def run(k: int, i0: int):
        F = integrator(k, i0)
        given = {"x0": X[-1], "p": [grid[i0]], "z0": Z[-1]}
        stats: dict = {}
        try:
            out = _evaluate(F, *(given.get(nm, np.zeros(F.nnz_in(nm))) for nm in F.name_in()), stats=stats)
        finally:
            n_steps[0] += int(stats.get("nsteps", 0))
        out = dict(zip(F.name_out(), out))
        xs, zs = out["xf"].reshape(k, sys_dae.n_x), out["zf"].reshape(k, sys_dae.n_z)
        ws = xs[:, -1] if sys_dae.work_in_state else W[-1] + out["qf"].ravel()
        return xs, zs, ws

    X, Z, W = [np.asarray(x0, dtype=float)], [np.zeros(0) if z0 is None else np.asarray(z0, dtype=float)], [0.0]
    i, size, end = 0, chunk, n_int
    while i < n_int:
        k = min(size, end - i)
        try:
            xs, zs, ws = run(k, i)
        except (RuntimeError, KeyboardInterrupt) as err:
            if is_interrupt(err):               # CasADi turns Ctrl-C into a RuntimeError: never retried
                progress.close()
                return X, Z, W, (grid[i], INTERRUPTED), n_steps[0]
            if k == 1:
                progress.close()
                return X, Z, W, (grid[i], _reason(err)), n_steps[0]
            # find where it fails: redo this chunk in chunks ten times shorter, down to one interval
            size, end = max(1, math.ceil(k / 10)), i + k
            continue
        finite = np.all(np.isfinite(xs), axis=1)
        bad = ~finite | (np.abs(np.where(finite[:, None], xs[:, 1:n_q], 0)).max(axis=1, initial=0) > diverged)
        if bad.any():
            first = int(np.argmax(bad))
            X.extend(xs[:first]), Z.extend(zs[:first]), W.extend(ws[:first])
            progress.close()
            why = ("the solution is no longer finite (NaN or inf)" if not finite[first] else
                   f"the solution diverged (a deformation coordinate exceeds {diverged:g})")
            return X, Z, W, (grid[i + first + 1], why), n_steps[0]
        X.extend(xs), Z.extend(zs), W.extend(ws)
        i += k
        if i >= end:
            size, end = chunk, n_int
        progress.update(grid[i])
    progress.close()
    return X, Z, W, None, n_steps[0]


def _evaluate(fn: ca.Function, *args, stats: dict | None = None) -> list[np.ndarray]:
    """``fn`` on numpy arrays without copies through CasADi: an input of shape ``(r, c)`` is
    given as a C-ordered ``(c, r)`` array (or a vector when ``c = 1``); outputs come back
    likewise (``(c, r)``), dense. ``stats`` receives the evaluation's statistics."""
    buf, run = fn.buffer()
    keep = []
    for i, a in enumerate(args):
        a = np.ascontiguousarray(a, dtype=float)
        if a.size != fn.nnz_in(i):
            raise ValueError(f"{fn.name()}: input {fn.name_in(i)} has {a.size} values, expected {fn.nnz_in(i)}")
        keep.append(a)
        buf.set_arg(i, memoryview(a.reshape(-1)))
    outs = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
    for i, o in enumerate(outs):
        buf.set_res(i, memoryview(o))
    run()
    if stats is not None:
        stats.update(buf.stats())
    dense = []
    for i, o in enumerate(outs):
        sp = fn.sparsity_out(i)
        if sp.is_dense():
            dense.append(o.reshape(sp.size2(), sp.size1()))
        else:
            d = np.zeros((sp.size2(), sp.size1()))
            rows, cols = sp.get_triplet()
            d[cols, rows] = o
            dense.append(d)
    return dense


#: Columns a mapped call evaluates at once (creating a map costs ~9 us a column, once).
MAP_BLOCK = 64


def _evaluate_columns(fn: ca.Function, *args, cache: dict) -> list[np.ndarray]:
    """``fn`` at each of ``N`` points: ``args[i]`` has one row a point, the outputs too.

    Evaluated ``MAP_BLOCK`` points at a time by one map of ``fn`` (kept in ``cache`` for the
    next call), the last block padded with copies of the last point.
    """
    N = len(args[0])
    rows = [np.asarray(a, dtype=float).reshape(N, -1) for a in args]
    B = min(MAP_BLOCK, N)
    key = ("map", fn.__hash__(), B)
    if key not in cache:
        cache[key] = (fn, fn.map(B))           # fn kept alive with it: its hash stays unique
    mapped = cache[key][1]
    pad = -N % B
    rows = [np.concatenate([r, np.repeat(r[-1:], pad, axis=0)]) if pad else r for r in rows]
    blocks = [_evaluate(mapped, *(r[i:i + B] for r in rows)) for i in range(0, N + pad, B)]
    return [np.concatenate([b[k] for b in blocks])[:N] for k in range(fn.n_out())]


def _reason(err: Exception) -> str:
    text = str(err)
    for flag in ("TOO_MUCH_WORK", "CONV_FAIL", "ERR_FAIL", "TOO_CLOSE", "LSETUP_FAIL", "LSOLVE_FAIL",
                 "REP_RES_ERR", "RES_FAIL", "CONSTR_FAIL", "FIRST_RES_FAIL", "LINESEARCH_FAIL", "NO_RECOVERY"):
        if flag in text:
            return {"TOO_MUCH_WORK": "too much work (step size collapsed)",
                    "CONV_FAIL": "the corrector did not converge (the step size collapsed)",
                    "ERR_FAIL": "repeated error-test failures (the step size collapsed)"}.get(flag, flag) \
                + f" [{flag}]"
    return text.strip().splitlines()[-1][:300] if text.strip() else type(err).__name__


def _collect(model, sys_dae, readout, grid, X, Z, W, solver, rtol, atol) -> SimulationResult:
    """The named channels at the output times, from mapped calls of ``readout``."""
    N = len(grid)
    X, Z = np.array(X), np.array(Z).reshape(N, sys_dae.n_z)
    q, qd, *channels = _evaluate_columns(readout, grid, X, Z, np.zeros(N), cache=sys_dae.cache)
    named = dict(zip(READOUT, (c.ravel() for c in channels)))
    named = {"theta": q[:, 0], "omega": qd[:, 0], "torque": named.pop("torque"), **named,
             "work": np.asarray(W, dtype=float)}
    meta = {"basis": model.basis.name, "dofs": model.dofs, "raw_dofs": model.basis.raw_dofs,
            "coupling": model.coupling, "solver": solver, "rtol": rtol, "atol": atol,
            "derive_s": model.derive_s, "labels": list(model.eom.labels)}
    return SimulationResult(t=grid, q=q, qd=qd, channels=named, meta=meta)
