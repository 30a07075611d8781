"""One integrator call over the output grid, its outputs recorded as they are produced.

:func:`integrate` runs a ``casadi.integrator`` (IDAS or CVODES) over every output time at once,
its outputs written into arrays that are this module's (``Function.buffer``): the integrator
stores the state at each output time as it reaches it, so when it fails, or Ctrl-C stops it,
the rows before hold the trajectory up to then, with nothing re-run. A progress line is drawn
from the same arrays by a thread while the integrator runs (CasADi releases the interpreter
lock during the call). A run split into several calls (``chunks``) restarts the integrator at
every chunk, which costs its step-size history: a restart begins again at small steps.
"""

from __future__ import annotations

import math
import sys
import threading
import time

import casadi as ca
import numpy as np

from ..errors import bad_value, is_interrupt, option_complaints
from .evaluation import evaluate

#: Reason of a run stopped by Ctrl-C.
INTERRUPTED = "interrupted (Ctrl-C)"
#: Seconds between two looks of the progress thread at the recorded outputs.
PROGRESS_PERIOD = 0.25


class Progress:
    """Prints the time reached to stderr once a run has taken more than ``after`` seconds
    (``enabled``: ``None`` then, ``True`` always, ``False`` never)."""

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

    def watch(self, rows: np.ndarray, times: np.ndarray) -> "_Watcher":
        """A context in which a thread shows the time of the last row of ``rows`` (prefilled with
        NaN, written in order by the integrator) every :data:`PROGRESS_PERIOD` seconds."""
        return _Watcher(self, rows, times)


class _Watcher:
    def __init__(self, progress: Progress, rows: np.ndarray, times: np.ndarray):
        self.progress, self.rows, self.times = progress, rows, times
        self.stop = threading.Event()
        self.thread = None if progress.enabled is False else threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        done = 0
        while not self.stop.wait(PROGRESS_PERIOD):
            done = written(self.rows, done)
            if done:
                self.progress.update(self.times[done - 1])

    def __enter__(self) -> "_Watcher":
        if self.thread is not None:
            self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop.set()
        if self.thread is not None:
            self.thread.join()


def written(rows: np.ndarray, start: int = 0) -> int:
    """The number of leading rows of ``rows`` (prefilled with NaN) that hold a value, looking
    from row ``start`` on (the rows before are known to)."""
    empty = np.isnan(rows[start:]).all(axis=1)
    return start + (int(np.argmax(empty)) if empty.any() else len(empty))


def integrate(sys_dae, oracle, solver: str, grid: np.ndarray, x0, z0, opts: dict, progress: Progress, P,
              n_q: int = 1, diverged: float = np.inf, chunks: int | None = None, xdot0=None):
    """Integrate over ``grid``; returns the states, the algebraic variables (IDAS) and the work
    at the output times reached, ``None`` or ``(t_fail, reason)``, and the number of steps.

    One integrator call over the whole grid (``chunks=None`` or 1), or ``chunks`` calls of one
    integrator, its clock shifted by ``p``; the integrator is kept in ``sys_dae.cache`` for the
    next run. IDAS restarts a chunk from the accelerations it ended with (consistent: no
    ``IDACalcIC``). A failure or Ctrl-C keeps the rows the integrator had written; a solution
    that stops being finite, or whose deformation coordinates (``x[1:n_q]``) exceed
    ``diverged``, is cut before its first bad row. ``xdot0``: the state derivatives at the
    run's start (IDAS's ``init_xdot``; IDAS starts from zero otherwise, right from rest but not
    under a load at ``t0``, where its error test then fails at once at tight tolerances).
    """
    n_int = len(grid) - 1
    steps = np.diff(grid)
    uniform = np.allclose(steps, steps[0], rtol=1e-9, atol=0)
    if chunks is None:
        chunks = 1
    elif not (isinstance(chunks, int) and not isinstance(chunks, bool) and chunks >= 1):
        raise bad_value("chunks", chunks, "an integer >= 1 or None")
    chunk = max(1, math.ceil(n_int / chunks))
    if sys_dae.n_z:
        opts = {"calc_ic": False, **opts}
    opts_key = repr(sorted(opts.items()))

    def integrator(k: int, i0: int) -> ca.Function:
        start = xdot0 if i0 == 0 and xdot0 is not None else None        # the run's start only
        key = (id(oracle), solver, opts_key, k) + ((steps[0],) if uniform else (i0,)) \
            + ((start.tobytes(),) if start is not None else ())
        if key not in sys_dae.cache:
            tout = grid[i0 + 1:i0 + k + 1] - grid[i0]
            try:
                F = ca.integrator("sim", solver, oracle, 0.0, tout.tolist(),
                                  opts if start is None else dict(opts, init_xdot=start.tolist()))
            except RuntimeError as err:
                lines = option_complaints(err)
                raise ValueError(f"options: casadi.integrator('{solver}') rejects them: "
                                 f"{lines[0] if lines else reason(err)} (see casadi.integrator's "
                                 f"documentation for the {solver.upper()} options)") from None
            sys_dae.cache[key] = (oracle, F)
        return sys_dae.cache[key][1]

    X, Z, W = [np.asarray(x0, dtype=float)], [np.zeros(0) if z0 is None else np.asarray(z0, dtype=float)], [0.0]
    n_steps, i = 0, 0
    while i < n_int:
        k = min(chunk, n_int - i)
        F = integrator(k, i)
        given = {"x0": X[-1], "p": np.r_[grid[i], P[1:]], "z0": Z[-1]}
        out = {nm: np.full(F.nnz_out(nm), np.nan) for nm in F.name_out()}
        xs, zs = out["xf"].reshape(k, sys_dae.n_x), out["zf"].reshape(k, sys_dae.n_z)
        stats: dict = {}
        failure = None
        with progress.watch(xs, grid[i + 1:i + k + 1]):
            try:
                evaluate(F, *(given.get(nm, np.zeros(F.nnz_in(nm))) for nm in F.name_in()), stats=stats,
                         out=[out[nm] for nm in F.name_out()])
            except (RuntimeError, KeyboardInterrupt) as err:   # CasADi turns Ctrl-C into a RuntimeError
                failure = err
        n_steps += int(stats.get("nsteps", 0))
        done = k if failure is None else written(xs)
        ws = xs[:done, -1] if sys_dae.work_in_state else W[-1] + out["qf"][:done]
        finite = np.all(np.isfinite(xs[:done]), axis=1)
        bad = ~finite | (np.abs(np.where(finite[:, None], xs[:done, 1:n_q], 0)).max(axis=1, initial=0) > diverged)
        if bad.any():
            first = int(np.argmax(bad))
            X.extend(xs[:first]), Z.extend(zs[:first]), W.extend(ws[:first])
            progress.close()
            why = ("the solution is no longer finite (NaN or inf)" if not finite[first] else
                   f"the solution diverged (a deformation coordinate exceeds {diverged:g})")
            return X, Z, W, (grid[i + first + 1], why), n_steps
        X.extend(xs[:done]), Z.extend(zs[:done]), W.extend(ws[:done])
        if failure is not None:
            progress.close()
            t_now = grid[i] + float(stats.get("tcur", 0.0))     # the chunk's clock starts at 0
            t_fail = t_now if grid[i + done] <= t_now <= grid[min(i + done + 1, n_int)] else grid[i + done]
            return X, Z, W, (t_fail, INTERRUPTED if is_interrupt(failure) else reason(failure)), n_steps
        i += k
        progress.update(grid[i])
    progress.close()
    return X, Z, W, None, n_steps


def reason(err: Exception) -> str:
    """What SUNDIALS reported, in short (its flag and what it means)."""
    text = str(err)
    for flag in ("TOO_MUCH_WORK", "CONV_FAIL", "ERR_FAIL", "TOO_CLOSE", "LSETUP_FAIL", "LSOLVE_FAIL",
                 "REP_RES_ERR", "RES_FAIL", "CONSTR_FAIL", "FIRST_RES_FAIL", "LINESEARCH_FAIL", "NO_RECOVERY"):
        if flag in text:
            return {"TOO_MUCH_WORK": "too much work (step size collapsed)",
                    "CONV_FAIL": "the corrector did not converge (the step size collapsed)",
                    "ERR_FAIL": "repeated error-test failures (the step size collapsed)"}.get(flag, flag) \
                + f" [{flag}]"
    return text.strip().splitlines()[-1][:300] if text.strip() else type(err).__name__
