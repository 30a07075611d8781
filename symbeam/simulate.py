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
import sys
import time

import casadi as ca
import numpy as np

from .errors import SimulationError, bad_value
from .model import HubBeamModel
from .result import SimulationResult

SOLVERS = ("idas", "cvodes")


@dataclasses.dataclass(frozen=True)
class SystemDAE:
    """The DAE handed to ``casadi.integrator`` and the functions to read its states.

    ``dae`` has the keys ``x``, ``z`` (IDAS only), ``p``, ``t``, ``ode``, ``alg``, ``quad``;
    ``p = (t_shift,)``: the integrator runs on local time ``t`` and the drive sees
    ``t + t_shift``, so one integrator serves every chunk of a long run.

    The implicit form is built entirely of ``SX`` (the integrator's Jacobians are then plain
    scalar expression graphs); the explicit form is ``MX`` around a sparse LDL solve of the
    mass matrix, whose entries come from one ``SX`` function.
    """

    dae: dict
    form: str
    kind: str
    n_x: int
    full_state: ca.Function    # (x, t) -> (q, qd) of all coordinates
    accel: ca.Function         # (x, t) -> qdd of all coordinates
    torque: ca.Function        # (x, t) -> hub torque
    x_names: tuple[str, ...]
    n_z: int = 0
    hub_acceleration: ca.Function | None = None   # (t) -> theta'' of a prescribed drive

    def initial_state(self, q0: np.ndarray, qd0: np.ndarray) -> np.ndarray:
        if self.kind == "prescribed":
            return np.concatenate([q0, qd0[1:]])
        return np.concatenate([q0, qd0])

    def function(self) -> ca.Function:
        """The DAE as one Function ``(t, x, z, p, u) -> (ode, alg, quad, zero)``, the layout
        ``casadi.integrator`` accepts in place of the dict (used for code generation)."""
        d = self.dae
        X = ca.SX if isinstance(d["x"], ca.SX) else ca.MX
        z = d.get("z", X(0, 1))
        return ca.Function("dae", [d["t"], d["x"], z, d["p"], X(0, 1)],
                           [d["ode"], d.get("alg", X(0, 1)), d["quad"], X(0, 1)],
                           ["t", "x", "z", "p", "u"], ["ode", "alg", "quad", "zero"])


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


def build_dae(model: HubBeamModel, drive, form: str = "implicit") -> SystemDAE:
    """The integrator's DAE for ``model`` moved by ``drive``; ``form`` is ``"implicit"`` or ``"explicit"``."""
    if form not in ("implicit", "explicit"):
        raise bad_value("form", form, "'implicit' (IDAS) or 'explicit' (CVODES)")
    kind = getattr(drive, "kind", None)
    if kind not in ("prescribed", "torque"):
        raise bad_value("drive", drive, "a drive from symbeam.drive (PrescribedSpin, SpinUp, AppliedTorque, SineTorque)")
    eom, n = model.eom, model.n
    labels = (("theta",) + eom.labels[1:] + tuple("d" + s for s in eom.labels[1:]) if kind == "prescribed"
              else eom.labels + tuple("d" + s for s in eom.labels))
    # a drive written with MX operations cannot enter an SX graph
    probe = drive.expression(ca.SX.sym("t"))
    X = ca.SX if isinstance(probe, ca.SX) else ca.MX
    n_z = 0
    if form == "implicit":
        x, t, shift, drv, q, qd, alpha = _coordinates(model, drive, X)
        if kind == "prescribed":
            z = X.sym("a", n - 1)
            qdd = ca.vertcat(alpha, z)
            res = eom.residual(q, qd, qdd, 0)
            ode, alg, tq = ca.vertcat(drv, x[n:], z), res[1:], res[0]
        else:
            z = X.sym("a", n)
            qdd = z
            ode, alg, tq = ca.vertcat(qd, z), eom.residual(q, qd, z, drv), drv
        dae = {"x": x, "z": z, "p": shift, "t": t, "ode": ode, "alg": alg, "quad": tq * qd[0]}
        n_z = z.numel()
    # the explicit form (and the accelerations/torque read from the states) need M^-1: MX + sparse LDL
    xs, ts, shs, drvs, qs, qds, alphas = _coordinates(model, drive, X)
    M, f = eom.mass_matrix(qs, qds), eom.forcing(qs, qds, 0 if kind == "prescribed" else drvs)
    if kind == "prescribed":
        mats = ca.Function("mf", [xs, ts, shs], [M[1:, 1:], f[1:] - M[1:, 0] * alphas, alphas])
    else:
        mats = ca.Function("mf", [xs, ts, shs], [M, f, X(0, 1)])
    xm, tm, sm = ca.MX.sym("x", xs.numel()), ca.MX.sym("t"), ca.MX.sym("t_shift")
    Mm, fm, am = mats(xm, tm, sm)
    acc = ca.solve(Mm, fm, "ldl")
    state = ca.Function("state", [xs, ts, shs], [qs, qds, drvs])
    qm, qdm, drvm = state(xm, tm, sm)
    qddm = ca.vertcat(am, acc)
    if kind == "prescribed":
        torque = eom.residual(qm, qdm, qddm, 0)[0]
    else:
        torque = drvm
    if form == "explicit":
        ode = ca.vertcat(qdm[0], qdm[1:], acc) if kind == "prescribed" else ca.vertcat(qdm, acc)
        dae = {"x": xm, "p": sm, "t": tm, "ode": ode, "quad": torque * qdm[0]}
    fn = lambda name, out: ca.Function(name, [xm, tm, sm], out, ["x", "t", "t_shift"],
                                       ["q", "qd"] if len(out) == 2 else [name])
    hub_acc = None
    if kind == "prescribed":
        hub_acc = ca.Function("hub_acceleration", [ts], [ca.substitute(alphas, shs, 0)], ["t"], ["alpha"])
    return SystemDAE(dae=dae, form=form, kind=kind, n_x=xm.numel(),
                     full_state=fn("full_state", [qm, qdm]), accel=fn("accel", [qddm]),
                     torque=fn("torque", [torque]), x_names=labels, n_z=n_z,
                     hub_acceleration=hub_acc)


def _time_grid(t_end, dt, t) -> np.ndarray:
    if t is not None:
        grid = np.asarray(t, dtype=float)
        if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) <= 0) or not np.all(np.isfinite(grid)):
            raise bad_value("t", t if grid.size < 6 else "array", "an increasing array of at least 2 finite times")
        return grid
    for name, value in (("t_end", t_end), ("dt", dt)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise bad_value(name, value, "a finite number > 0")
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
             compiled: bool = False) -> SimulationResult:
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
        Integrator tolerances. The defaults keep the tip deflection of the paper's spin-up
        within 1e-4 m of a run at ``rtol = 1e-10``; the BDF order is capped at 2 (see below).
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

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        When the integrator fails or the solution stops being finite; its ``partial``
        attribute holds the trajectory up to that time.
    """
    if solver not in SOLVERS:
        raise bad_value("solver", solver, f"one of {SOLVERS}")
    for name, value in (("rtol", rtol), ("atol", atol)):
        if not (isinstance(value, (int, float)) and 0 < value < 1):
            raise bad_value(name, value, "a number in (0, 1)")
    grid = _time_grid(t_end, dt, t)
    start = time.perf_counter()
    sys_dae = build_dae(model, drive, "implicit" if solver == "idas" else "explicit")
    oracle, codegen_s = sys_dae.dae, 0.0
    if compiled:
        from .codegen import compiled_dae
        lib = compiled_dae(model, drive, sys_dae.form, sys_dae=sys_dae)
        if lib is not None:
            oracle, codegen_s = lib.dae, lib.codegen_s
    q0 = np.zeros(model.n) if q0 is None else np.asarray(q0, dtype=float).copy()
    qd0 = np.zeros(model.n) if qd0 is None else np.asarray(qd0, dtype=float).copy()
    for name, v in (("q0", q0), ("qd0", qd0)):
        if v.shape != (model.n,) or not np.all(np.isfinite(v)):
            raise bad_value(name, v, f"{model.n} finite numbers, ordered as {model.eom.labels}")
    if sys_dae.kind == "torque" and q0[0] == 0 and qd0[0] == 0:
        q0[0], qd0[0] = drive.theta0, drive.rate0
    elif sys_dae.kind == "prescribed":
        q0[0] = drive.theta0 if q0[0] == 0 else q0[0]
    x0 = sys_dae.initial_state(q0, qd0)
    # BDF orders 3-5 are not A-stable: the undamped axial and high bending modes (eigenvalues
    # near the imaginary axis, up to ~1e4 rad/s) make them collapse the step; BDF2 is A-stable.
    # The Newton matrix of IDAS, [[-cj I, 0, 0], [0, -cj I, I], [dr/dq, dr/dv, M]], is solved
    # by sparse LU (csparse): twice as fast as CasADi's default sparse QR on these blocks.
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 20000, "max_order": 2,
            "linear_solver": "csparse"}
    if solver == "idas":
        opts["suppress_algebraic"] = True
    opts.update(options or {})
    label = label or f"{model.basis.name} {solver}"
    # a deformation coordinate beyond 1000 beam lengths has left any meaning: stop as a failure
    X, W, err, steps = _integrate(sys_dae, oracle, solver, grid, x0, opts, _Progress(label, grid[-1], progress),
                                  n_q=model.n, diverged=1e3 * model.beam.length)
    simulate_s = time.perf_counter() - start - codegen_s
    res = _collect(model, sys_dae, grid[:len(X)], np.array(X), np.array(W), solver, rtol, atol, simulate_s)
    res.meta.update(codegen_s=codegen_s, compiled=oracle is not sys_dae.dae, steps=steps)
    if err is not None:
        t_fail, why = err
        raise SimulationError(
            f"{solver} failed at t = {t_fail:.6g} s ({model.basis.name}, {model.dofs} DOFs, coupling "
            f"{model.coupling}): {why}. The trajectory up to t = {res.t[-1]:.6g} s is in .partial. "
            "Hints: a diverging response (large deformation with coupling='zero' or too few modes) cannot "
            "be integrated; otherwise try tighter rtol/atol or the other solver.", t_fail, partial=res,
            reason=why)
    return res


def _integrate(sys_dae: SystemDAE, oracle, solver, grid, x0, opts, progress, n_q: int = 1,
               diverged: float = np.inf):
    """Integrate chunk by chunk; returns states, work, ``None`` or ``(t_fail, reason)``, and steps.

    One integrator serves every chunk (the drive's clock is shifted by ``p``). A restart costs
    the step-size history and the Newton matrix, so a run shown with progress has 10 chunks and
    a run with ``progress=False`` only one (the same results to the integrator's tolerance);
    IDAS restarts from the accelerations it ended with (consistent: no ``IDACalcIC``).
    """
    n_int = len(grid) - 1
    steps = np.diff(grid)
    uniform = np.allclose(steps, steps[0], rtol=1e-9, atol=0)
    chunk = max(1, math.ceil(n_int / 10)) if uniform and n_int > 40 and progress.enabled is not False else n_int
    cache: dict = {}
    n_steps = [0]
    if sys_dae.n_z:
        opts = {"calc_ic": False, **opts}

    def integrator(k: int, i0: int) -> ca.Function:
        key = k if uniform else (k, i0)
        if key not in cache:
            tout = grid[i0 + 1:i0 + k + 1] - grid[i0]
            cache[key] = ca.integrator("sim", solver, oracle, 0.0, tout.tolist(), opts)
        return cache[key]

    def run(k: int, i0: int):
        F = integrator(k, i0)
        args = {"x0": X[-1], "p": grid[i0]}
        if sys_dae.n_z:
            args["z0"] = z[0]
        out = F(**args)
        n_steps[0] += int(F.stats().get("nsteps", 0))
        xs = out["xf"].full().reshape(sys_dae.n_x, -1).T
        if sys_dae.n_z:
            z[0] = out["zf"].full().reshape(sys_dae.n_z, -1)[:, -1]
        return xs, out["qf"].full().ravel()

    X, W = [np.asarray(x0, dtype=float)], [0.0]
    z = [None]
    if sys_dae.n_z:
        z[0] = sys_dae.accel(X[0], 0.0, grid[0]).full().ravel()[_z_offset(sys_dae):]
    i, size, end = 0, chunk, n_int
    while i < n_int:
        k = min(size, end - i)
        z_start = z[0]
        try:
            xs, ws = run(k, i)
        except RuntimeError as err:
            z[0] = z_start
            if k == 1:
                progress.close()
                return X, W, (grid[i], _reason(err)), n_steps[0]
            # find where it fails: redo this chunk in chunks ten times shorter, down to one interval
            size, end = max(1, math.ceil(k / 10)), i + k
            continue
        finite = np.all(np.isfinite(xs), axis=1)
        bad = ~finite | (np.abs(np.where(finite[:, None], xs[:, 1:n_q], 0)).max(axis=1, initial=0) > diverged)
        if bad.any():
            first = int(np.argmax(bad))
            X.extend(xs[:first]), W.extend(W[-1] + ws[:first])
            progress.close()
            why = ("the solution is no longer finite (NaN or inf)" if not finite[first] else
                   f"the solution diverged (a deformation coordinate exceeds {diverged:g})")
            return X, W, (grid[i + first + 1], why), n_steps[0]
        X.extend(xs), W.extend(W[-1] + ws)
        i += k
        if i >= end:
            size, end = chunk, n_int
        progress.update(grid[i])
    progress.close()
    return X, W, None, n_steps[0]


def _z_offset(sys_dae: SystemDAE) -> int:
    """Index of the first acceleration that is an algebraic variable (1 with a prescribed hub)."""
    return 1 if sys_dae.kind == "prescribed" else 0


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


def _torque(model, sys_dae, q, qd, grid) -> np.ndarray:
    """Hub torque at the output points; with a prescribed rate it is ``residual[0]`` at the
    accelerations ``M^-1 f``, solved here in one batch (numpy) rather than point by point."""
    N, n = len(grid), model.n
    if sys_dae.kind == "torque":
        return np.array(sys_dae.torque.map(N)(np.c_[q, qd].T, grid[None, :], np.zeros((1, N)))).ravel()
    eom = model.eom
    M = np.array(eom.mass_matrix.map(N)(q.T, qd.T)).reshape(n, N, n).transpose(1, 0, 2)
    f = np.array(eom.forcing.map(N)(q.T, qd.T, np.zeros((1, N)))).T
    alpha = np.array(sys_dae.hub_acceleration.map(N)(grid[None, :])).ravel()
    rhs = f[:, 1:] - M[:, 1:, 0] * alpha[:, None]
    acc = np.linalg.solve(M[:, 1:, 1:], rhs[..., None])[..., 0]
    qdd = np.c_[alpha, acc]
    return np.array(eom.residual.map(N)(q.T, qd.T, qdd.T, np.zeros((1, N)))).ravel()[:N]


def _collect(model, sys_dae, grid, X, W, solver, rtol, atol, simulate_s) -> SimulationResult:
    N = len(grid)
    args = (X.T, grid[None, :], np.zeros((1, N)))
    q, qd = (np.array(v).T for v in sys_dae.full_state.map(N)(*args))
    torque = _torque(model, sys_dae, q, qd, grid)
    outs = model.outputs.map(N)(q.T, qd.T)
    names = model.outputs.name_out()
    channels = {"theta": q[:, 0], "omega": qd[:, 0], "torque": torque}
    channels.update({k: np.array(v).ravel() for k, v in zip(names, outs)})
    channels["work"] = W
    meta = {"basis": model.basis.name, "dofs": model.dofs, "raw_dofs": model.basis.raw_dofs,
            "coupling": model.coupling, "solver": solver, "rtol": rtol, "atol": atol,
            "derive_s": model.derive_s, "simulate_s": simulate_s, "labels": list(model.eom.labels)}
    return SimulationResult(t=grid, q=q, qd=qd, channels=channels, meta=meta)
