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
    """

    dae: dict
    form: str
    kind: str
    n_x: int
    full_state: ca.Function    # (x, t) -> (q, qd) of all coordinates
    accel: ca.Function         # (x, t) -> qdd of all coordinates
    torque: ca.Function        # (x, t) -> hub torque
    x_names: tuple[str, ...]

    def initial_state(self, q0: np.ndarray, qd0: np.ndarray) -> np.ndarray:
        if self.kind == "prescribed":
            return np.concatenate([q0, qd0[1:]])
        return np.concatenate([q0, qd0])


def build_dae(model: HubBeamModel, drive, form: str = "implicit") -> SystemDAE:
    """The integrator's DAE for ``model`` moved by ``drive``; ``form`` is ``"implicit"`` or ``"explicit"``."""
    if form not in ("implicit", "explicit"):
        raise bad_value("form", form, "'implicit' (IDAS) or 'explicit' (CVODES)")
    kind = getattr(drive, "kind", None)
    if kind not in ("prescribed", "torque"):
        raise bad_value("drive", drive, "a drive from symbeam.drive (PrescribedSpin, SpinUp, AppliedTorque, SineTorque)")
    eom, n = model.eom, model.n
    t, shift = ca.MX.sym("t"), ca.MX.sym("t_shift")
    drv = drive.expression(t + shift)
    if kind == "prescribed":
        theta, qf, vf = ca.MX.sym("theta"), ca.MX.sym("qf", n - 1), ca.MX.sym("vf", n - 1)
        x = ca.vertcat(theta, qf, vf)
        q, qd = ca.vertcat(theta, qf), ca.vertcat(drv, vf)
        alpha = ca.jacobian(drv, t)
        M, f = eom.mass_matrix(q, qd), eom.forcing(q, qd, 0)
        acc_f = ca.solve(M[1:, 1:], f[1:] - M[1:, 0] * alpha, "ldl")
        qdd = ca.vertcat(alpha, acc_f)
        torque = eom.residual(q, qd, qdd, 0)[0]
        labels = ("theta",) + eom.labels[1:] + tuple("d" + s for s in eom.labels[1:])
    else:
        q, qd = ca.MX.sym("q", n), ca.MX.sym("qd", n)
        x = ca.vertcat(q, qd)
        M, f = eom.mass_matrix(q, qd), eom.forcing(q, qd, drv)
        qdd = ca.solve(M, f, "ldl")
        torque = drv
        labels = eom.labels + tuple("d" + s for s in eom.labels)
    rate = qd[0]
    fn = lambda name, out: ca.Function(name, [x, t, shift], out, ["x", "t", "t_shift"],
                                       ["q", "qd"] if len(out) == 2 else [name])
    if form == "explicit":
        ode = ca.vertcat(qd[0], qd[1:], qdd[1:]) if kind == "prescribed" else ca.vertcat(qd, qdd)
        dae = {"x": x, "p": shift, "t": t, "ode": ode, "quad": torque * rate}
    else:
        if kind == "prescribed":
            z = ca.MX.sym("a", n - 1)
            res = eom.residual(q, qd, ca.vertcat(alpha, z), 0)
            ode, alg, tq = ca.vertcat(drv, vf, z), res[1:], res[0]
        else:
            z = ca.MX.sym("a", n)
            ode, alg, tq = ca.vertcat(qd, z), eom.residual(q, qd, z, drv), drv
        dae = {"x": x, "z": z, "p": shift, "t": t, "ode": ode, "alg": alg, "quad": tq * rate}
    return SystemDAE(dae=dae, form=form, kind=kind, n_x=x.numel(),
                     full_state=fn("full_state", [q, qd]), accel=fn("accel", [qdd]),
                     torque=fn("torque", [torque]), x_names=labels)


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
             progress: bool | None = None, options: dict | None = None, label: str | None = None
             ) -> SimulationResult:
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
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 200000, "max_order": 2}
    if solver == "idas":
        opts["suppress_algebraic"] = True
    opts.update(options or {})
    label = label or f"{model.basis.name} {solver}"
    X, W, err = _integrate(sys_dae, solver, grid, x0, opts, _Progress(label, grid[-1], progress))
    simulate_s = time.perf_counter() - start
    res = _collect(model, sys_dae, grid[:len(X)], np.array(X), np.array(W), solver, rtol, atol, simulate_s)
    if err is not None:
        t_fail, why = err
        raise SimulationError(
            f"{solver} failed at t = {t_fail:.6g} s ({model.basis.name}, {model.dofs} DOFs, coupling "
            f"{model.coupling}): {why}. The trajectory up to t = {res.t[-1]:.6g} s is in .partial. "
            "Hints: a diverging response (large deformation with coupling='zero' or too few modes) cannot "
            "be integrated; otherwise try tighter rtol/atol or the other solver.", t_fail, partial=res)
    return res


def _integrate(sys_dae: SystemDAE, solver, grid, x0, opts, progress):
    """Integrate chunk by chunk; returns states, work and ``None`` or ``(t_fail, reason)``."""
    n_int = len(grid) - 1
    steps = np.diff(grid)
    uniform = np.allclose(steps, steps[0], rtol=1e-9, atol=0)
    chunk = max(1, math.ceil(n_int / 20)) if uniform and n_int > 40 else n_int
    cache: dict[int, ca.Function] = {}

    def integrator(k: int, i0: int) -> ca.Function:
        key = k if uniform else (k, i0)
        if key not in cache:
            tout = grid[i0 + 1:i0 + k + 1] - grid[i0]
            cache[key] = ca.integrator("sim", solver, sys_dae.dae, 0.0, tout.tolist(), opts)
        return cache[key]

    X, W = [np.asarray(x0, dtype=float)], [0.0]
    i = 0
    while i < n_int:
        k = min(chunk, n_int - i)
        try:
            xs, ws = _call(integrator(k, i), X[-1], grid[i], sys_dae.n_x)
        except RuntimeError as err:
            # redo the chunk interval by interval to find where it fails
            for j in range(k):
                try:
                    xs, ws = _call(integrator(1, i + j), X[-1], grid[i + j], sys_dae.n_x)
                except RuntimeError as err2:
                    progress.close()
                    return X, W, (grid[i + j], _reason(err2))
                X.append(xs[0]), W.append(W[-1] + ws[0])
            progress.close()
            return X, W, (grid[i + k], _reason(err))
        bad = ~np.all(np.isfinite(xs), axis=1)
        if bad.any():
            first = int(np.argmax(bad))
            X.extend(xs[:first]), W.extend(W[-1] + ws[:first])
            progress.close()
            return X, W, (grid[i + first + 1], "the solution is no longer finite (NaN or inf)")
        X.extend(xs), W.extend(W[-1] + ws)
        i += k
        progress.update(grid[i])
    progress.close()
    return X, W, None


def _call(F: ca.Function, x0, t0, n_x):
    out = F(x0=x0, p=t0)
    xs = np.array(out["xf"]).reshape(n_x, -1).T
    ws = np.array(out["qf"]).ravel()
    return xs, ws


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


def _collect(model, sys_dae, grid, X, W, solver, rtol, atol, simulate_s) -> SimulationResult:
    N = len(grid)
    args = (X.T, grid[None, :], np.zeros((1, N)))
    q, qd = (np.array(v).T for v in sys_dae.full_state.map(N)(*args))
    torque = np.array(sys_dae.torque.map(N)(*args)).ravel()
    outs = model.outputs.map(N)(q.T, qd.T)
    names = model.outputs.name_out()
    channels = {"theta": q[:, 0], "omega": qd[:, 0], "torque": torque}
    channels.update({k: np.array(v).ravel() for k, v in zip(names, outs)})
    channels["work"] = W
    meta = {"basis": model.basis.name, "dofs": model.dofs, "raw_dofs": model.basis.raw_dofs,
            "coupling": model.coupling, "solver": solver, "rtol": rtol, "atol": atol,
            "derive_s": model.derive_s, "simulate_s": simulate_s, "labels": list(model.eom.labels)}
    return SimulationResult(t=grid, q=q, qd=qd, channels=channels, meta=meta)
