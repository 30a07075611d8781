"""Integration of the hub-beam equations: CasADi's SUNDIALS interface, or symbeam's Radau IIA in C.

Two forms of the same equations, three solvers:

* ``idas`` integrates the implicit form: states ``x = (q, qd)``, algebraic variables
  ``z = qdd`` and the residual ``M(q) qdd - f(q, qd, t) = 0`` (formed by AD, no dense
  mass matrix);
* ``cvodes`` integrates the explicit form ``qdd = M(q)^-1 f`` with a sparse LDL solve
  inside the right-hand side;
* ``radau`` integrates the implicit form, compiled, by the Radau IIA method in C of
  :mod:`symbeam.radau`.

With a prescribed hub rate the states are ``x = (theta, A, B, dA, dB)`` and ``theta'``,
``theta''`` come from the drive; with an applied torque ``x = (theta, A, B, dtheta, dA, dB)``.

The DAE comes from :mod:`symbeam.dae` (kept with the model by :func:`~symbeam.dae.system`), its
compiled C, on request, from :func:`symbeam.codegen.compiled_dae`; this module integrates it.
"""

from __future__ import annotations

import math
import re
import sys
import time
import warnings

import casadi as ca
import numpy as np

from . import radau
from .codegen import compiled_dae, find_compiler
from .dae import READOUT, SystemDAE, build_dae, system  # noqa: F401 (READOUT, build_dae: importable from here, as before)
from .errors import Interrupted, SimulationError, bad_value, is_interrupt, watch_interrupts
from .checks import check_drive, check_tolerances, time_grid, validity_notes
from .evaluation import evaluate
from .model import HubBeamModel
from .start import initial_algebraic, start_accelerations
from .readout import collect
from .result import SimulationResult

SOLVERS = ("idas", "cvodes", "radau")
#: Default tolerances of :func:`simulate` (``atol`` in metres of beam displacement).
DEFAULT_RTOL, DEFAULT_ATOL = 1e-6, 1e-8
#: Least absolute tolerance of IDAS's algebraic variables (see :func:`simulate`).
ALGEBRAIC_ATOL = 1e-8
#: Factor on the roundoff of the accelerations for their least tolerance (:func:`~symbeam.model.acceleration_roundoff`).
ROUNDOFF_MARGIN = 1.0
#: Factor on ``atol`` for the rates of the axial coordinates (see :func:`simulate`).
AXIAL_RATE_TOLERANCE = 100.0
#: Reason of a run stopped by Ctrl-C (``_integrate``).
INTERRUPTED = "interrupted (Ctrl-C)"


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
             solver: str = "idas", rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, q0=None, qd0=None,
             progress: bool | None = None, options: dict | None = None, label: str | None = None,
             compiled: bool = False, running_sums: bool = True, chunks: int | None = None) -> SimulationResult:
    """Integrate the hub-beam equations and collect the named outputs.

    Parameters
    ----------
    model : HubBeamModel
    drive : PrescribedSpin, SpinUp, AppliedTorque or SineTorque
    t_end, dt : float
        Output grid ``0, dt, ..., t_end`` (s); or give ``t``, any increasing grid.
    solver : {"idas", "cvodes", "radau"}
        IDAS on the implicit form ``M qdd = f``, CVODES on the explicit form, or the Radau IIA
        integrator of :mod:`symbeam.radau` (C, on the compiled implicit form: implies
        ``compiled=True``; its ``options`` are :data:`symbeam.radau.OPTIONS`).
    rtol, atol : float
        Integrator tolerances. ``atol`` is in metres of beam displacement (m/s for the rates,
        rad for the hub angle): each coordinate gets ``atol`` divided by the largest
        displacement one unit of it gives (:meth:`ShapeBasis.coordinate_scales
        <symbeam.bases.base.ShapeBasis.coordinate_scales>`), so that nodal values, Hermite
        slopes and modal amplitudes are held to the same physical accuracy. The defaults keep
        the tip deflection of the paper's spin-up within 1e-4 m of a run at ``rtol = 1e-10``
        for every basis; the BDF order is capped at 2 (see below). IDAS's algebraic variables
        (outside its error test) get ``max(atol, ALGEBRAIC_ATOL)``, the exact model's accelerations
        at least ``ROUNDOFF_MARGIN`` times their roundoff (:func:`symbeam.model.acceleration_roundoff`:
        below it IDAS's Newton iteration cannot converge at the small steps of a restart).
        ``options={"abstolv": [...]}``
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
        matrix, the default; see :func:`symbeam.dae.build_dae`), or ``False`` for the accelerations alone.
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
    the DAE and the integrator, integrating and reading the channels out;
    ``meta["integrate_s"]`` that of the integration alone. The DAE, the
    integrators and the loaded library are kept with the model, so a second run of the same
    model and drive (a sweep, a repeated run) pays only the integration and the readout.

    Examples
    --------
    The paper's spin-up on a coarse NS-PIM model for 2 s; the tip lags the hub (``u_y < 0``):

    >>> from symbeam import HubBeamModel, SpinUp
    >>> model = HubBeamModel.build("nspim", 5)
    >>> res = simulate(model, SpinUp(omega0=4.0, ts=15.0), t_end=2.0, dt=0.1)
    >>> res.meta["solver"], len(res.t)
    ('idas', 21)
    >>> bool(res["tip_uy"][-1] < 0)
    True
    """
    start = time.perf_counter()
    if solver not in SOLVERS:
        raise bad_value("solver", solver, f"one of {SOLVERS}")
    notes = check_tolerances(rtol, atol, model.beam.length)
    grid = time_grid(t_end, dt, t)
    q0 = np.zeros(model.n) if q0 is None else np.asarray(q0, dtype=float).copy()
    qd0 = np.zeros(model.n) if qd0 is None else np.asarray(qd0, dtype=float).copy()
    for name, v in (("q0", q0), ("qd0", qd0)):
        if v.shape != (model.n,) or not np.all(np.isfinite(v)):
            raise bad_value(name, v, f"{model.n} finite numbers, ordered as {model.eom.labels}")
    form = "explicit" if solver == "cvodes" else "implicit"
    # the virtual machine runs the flat scalar expressions (faster there); generated C comes
    # from the equations assembled from cells (compact code, quick to compile; compiled_dae)
    sys_dae = system(model, drive, form, running_sums)
    P = sys_dae.parameters(model, drive)
    check_drive(drive, sys_dae, grid, P, model)
    oracle, readout, codegen_s = sys_dae.dae, sys_dae.readout, 0.0
    lib = compiled_dae(model, drive, sys_dae.form, sys_dae=sys_dae) if compiled or solver == "radau" else None
    if lib is not None:
        oracle, readout, codegen_s = lib.dae, lib.readout, lib.codegen_s
    elif solver == "radau":                      # radau is C: without a compiler, IDAS
        warnings.warn("symbeam: the radau solver needs a C compiler; running IDAS", RuntimeWarning, stacklevel=2)
        solver = "idas"
    if sys_dae.kind == "torque" and q0[0] == 0 and qd0[0] == 0:
        q0[0], qd0[0] = drive.theta0, drive.rate0
    elif sys_dae.kind == "prescribed":
        q0[0] = drive.theta0 if q0[0] == 0 else q0[0]
        qd0[0] = float(sys_dae.drive_terms(grid[0], np.zeros(sys_dae.drive_terms.nnz_in("x")), P)[0])
    x0 = sys_dae.initial_state(q0, qd0)
    z0 = initial_algebraic(model, sys_dae, q0, qd0, grid[0], P) if sys_dae.n_z else None
    if z0 is None:                     # the explicit form: its start's mass matrix checked as the implicit's
        start_accelerations(model, sys_dae, q0, qd0, grid[0], P)
    # BDF orders 3-5 are not A-stable: the undamped axial and high bending modes (eigenvalues
    # near the imaginary axis, up to ~1e4 rad/s) make them collapse the step; BDF2 is A-stable.
    # The Newton matrix of IDAS, [[-cj I, 0, 0], [0, -cj I, I], [dr/dq, dr/dv, M]], is solved
    # by sparse LU (csparse): twice as fast as CasADi's default sparse QR on these blocks.
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 20000, "max_order": 2,
            "linear_solver": "csparse",
            # SUNDIALS's own messages on stderr ("At t = ..., mxstep steps taken ...") repeat what
            # the SimulationError says, once per retried chunk
            "disable_internal_warnings": True}
    if solver == "idas":
        opts["suppress_algebraic"] = True
        opts["abstolv"] = list(absolute_tolerances(model, sys_dae, atol))
        if model.layout.gravity and z0 is not None:
            # gravity loads the structure at once at t = 0 (a sagged start: its hub): IDAS's own
            # first step is then too long at tight tolerances (the error test fails down to
            # 1e-11 s); a thousandth of the time the start's largest acceleration takes to move by atol
            n_a = model.n - 1 if sys_dae.kind == "prescribed" else model.n
            accelerations = np.arange(sys_dae.n_z) if sys_dae.z_order is None else sys_dae.z_order
            a0 = float(np.abs(z0[accelerations < n_a]).max(initial=0.0))
            if a0 > 0:
                opts["step0"] = min(1e-3 * math.sqrt(2 * atol / a0), 1e-3 * (grid[1] - grid[0]))
    else:
        opts["abstol"] = atol / sys_dae.x_scale.max()      # CVODES takes one: the strictest
    opts.update(options or {} if solver != "radau" else {})
    label = label or f"{model.basis.name} {solver}"
    # a deformation coordinate beyond 1000 beam lengths has left any meaning: stop as a failure
    # IDAS starts from x0' = 0 unless told: right from rest, not under a load at t0 (a torque that
    # starts at a finite value), where its error test then fails at once at tight tolerances
    xdot0 = None
    if solver == "idas" and z0 is not None and np.any(z0 != 0):
        xdot0 = np.array(sys_dae.function()(grid[0], x0, z0, np.r_[grid[0], P[1:]], [])[0]).ravel()
    began = time.perf_counter()
    with watch_interrupts():
        if solver == "radau":                    # the C integrator of symbeam.radau on the library
            X, Z, W, err, steps = radau.run(sys_dae, lib.library, find_compiler(), grid, x0, z0, P, rtol,
                                            absolute_tolerances(model, sys_dae, atol), options,
                                            _Progress(label, grid[-1], progress), model.n, 1e3 * model.beam.length,
                                            INTERRUPTED)
        else:
            X, Z, W, err, steps = _integrate(sys_dae, oracle, solver, grid, x0, z0, opts,
                                             _Progress(label, grid[-1], progress), P, n_q=model.n,
                                             diverged=1e3 * model.beam.length, chunks=chunks, xdot0=xdot0)
    integrate_s = time.perf_counter() - began
    res = collect(model, sys_dae, readout, grid[:len(X)], X, Z, W, solver, rtol, atol, P)
    res.meta.update(codegen_s=codegen_s, compiled=oracle is not sys_dae.dae, steps=steps, integrate_s=integrate_s,
                    simulate_s=time.perf_counter() - start - codegen_s,
                    warnings=notes + validity_notes(model, res), status="complete" if err is None else "failed")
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


def absolute_tolerances(model: HubBeamModel, sys_dae: SystemDAE, atol: float) -> np.ndarray:
    """The absolute tolerance of every state and algebraic variable of the implicit form.

    The algebraic variables (accelerations, running sums, their recurrences) are kept out of
    the error test; their tolerance enters only the Newton iterations' convergence test, where
    at tight tolerances the roundoff of the stiff axial forces in them exceeds atol and the
    corrector never converges (NS-PIM 41 at rtol 1e-10, atol 1e-12: 15331 convergence failures
    of IDAS, 37 s for 5 s of spin-up; with 1e-10 or more on them: none, 0.3 s, the same result).
    A floor, so that the default tolerances keep their accuracy. The roundoff grows with the
    mesh: NS-PIM 161 at rtol 1e-10 needs 1e-6 on the accelerations (options={"abstolv": [...]},
    as benchmarks/speed.py does for its references).
    """
    # atol is in metres (m/s) of beam displacement: a coordinate moving the beam by s metres
    # a unit (a Hermite slope, a normalised mode) gets atol / s (ShapeBasis.coordinate_scales)
    tol = atol / sys_dae.x_scale
    # the axial rates move at the axial frequencies (~1e4 rad/s): a rate error dv there
    # displaces the beam by about dv / omega_axial, so they get AXIAL_RATE_TOLERANCE x atol
    # (the exact model, whose u1 carries the foreshortening, excites them: 3235 instead of
    # 9880 steps for FEM 10 at 4 rad/s, the tip as accurate; other models: no change)
    first = model.n if sys_dae.kind == "prescribed" else model.n + 1
    tol[first - 1 + model.axial_coordinates] *= AXIAL_RATE_TOLERANCE
    ztol = np.full(sys_dae.n_z, max(atol, ALGEBRAIC_ATOL))
    accelerations = np.arange(sys_dae.n_z) if sys_dae.z_order is None else sys_dae.z_order
    n_a = model.n - 1 if sys_dae.kind == "prescribed" else model.n
    # the exact model forms its strains from positions (|r'| - 1, of order L): their roundoff
    # is acceleration_roundoff; the linear strains of the others round off with the displacements
    floor = ROUNDOFF_MARGIN * model.acceleration_roundoff
    ztol[accelerations < n_a] = max(atol, ALGEBRAIC_ATOL, floor)
    return np.r_[tol, ztol]


def _integrate(sys_dae: SystemDAE, oracle, solver, grid, x0, z0, opts, progress, P, n_q: int = 1,
               diverged: float = np.inf, chunks: int | None = None, xdot0=None):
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
        start = xdot0 if i0 == 0 and xdot0 is not None else None        # the run's start only
        key = (id(oracle), solver, opts_key, k) + ((steps[0],) if uniform else (i0,)) \
            + ((start.tobytes(),) if start is not None else ())
        if key not in sys_dae.cache:
            tout = grid[i0 + 1:i0 + k + 1] - grid[i0]
            try:
                F = ca.integrator("sim", solver, oracle, 0.0, tout.tolist(),
                                  opts if start is None else dict(opts, init_xdot=start.tolist()))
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
        given = {"x0": X[-1], "p": np.r_[grid[i0], P[1:]], "z0": Z[-1]}
        stats: dict = {}
        try:
            out = evaluate(F, *(given.get(nm, np.zeros(F.nnz_in(nm))) for nm in F.name_in()), stats=stats)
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
