"""Integration of the hub-beam equations: CasADi's SUNDIALS interface, or symbeam's Radau IIA in C.

Two forms of the same equations, three solvers:

* ``idas`` integrates the implicit form: states ``x = (q, qd)``, algebraic variables
  ``z = qdd`` and the residual ``M(q) qdd - f(q, qd, t) = 0`` (formed by AD, no dense
  mass matrix);
* ``cvodes`` integrates the explicit form ``qdd = M(q)^-1 f`` with a sparse LDL solve
  inside the right-hand side;
* ``radau`` integrates the implicit form, compiled, by the Radau IIA method in C of
  :mod:`symbeam.simulation.radau`.

With a prescribed hub rate the states are ``x = (theta, A, B, dA, dB)`` and ``theta'``,
``theta''`` come from the drive; with an applied torque ``x = (theta, A, B, dtheta, dA, dB)``.

:func:`simulate` runs five phases, each a function of this module a reader can call on its own,
each taking what the one before it produced: :func:`check_inputs` (a :class:`Request`),
:func:`build` (a :class:`Built`: the DAE of :mod:`symbeam.assembly.dae`, kept with the model, and
on request its compiled C from :func:`symbeam.codegen.generate.compiled_dae`),
:func:`consistent_start` (a :class:`Start`), :func:`integrate_run` (an :class:`Integration`) and
:func:`read_out` (the :class:`~symbeam.simulation.result.SimulationResult`).
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from pathlib import Path

import numpy as np

from . import radau
from ..codegen.generate import cached_dae, compiled_dae, find_compiler
from ..assembly.dae import SystemDAE, system, uses_cells
from ..errors import Interrupted, SimulationError, bad_value, watch_interrupts
from .checks import check_drive, check_tolerances, time_grid, validity_notes
from .integrate import INTERRUPTED, Progress, integrate
from ..model.hub_beam import HubBeamModel
from .start import initial_algebraic, start_accelerations
from .readout import collect
from .tolerances import DEFAULT_ATOL, DEFAULT_RTOL, absolute_tolerances, integrator_options
from .result import SimulationResult

SOLVERS = ("idas", "cvodes", "radau")
#: ``solver="auto"`` (the default): the fastest at equal accuracy on the paper's spin-ups
#: (``benchmarks/work_precision.py``): Radau IIA on a compiled model, IDAS on the virtual machine.
AUTO = "auto"


def simulate(model: HubBeamModel, drive, t_end: float = 20.0, dt: float = 0.01, t=None,
             solver: str = AUTO, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, q0=None, qd0=None,
             progress: bool | None = None, options: dict | None = None, label: str | None = None,
             compiled: bool = False, running_sums: bool = True, chunks: int | None = None) -> SimulationResult:
    """Integrate the hub-beam equations and collect the named outputs.

    Parameters
    ----------
    model : HubBeamModel
    drive : PrescribedSpin, SpinUp, AppliedTorque or SineTorque
    t_end, dt : float
        Output grid ``0, dt, ..., t_end`` (s); or give ``t``, any increasing grid.
    solver : {"auto", "idas", "cvodes", "radau"}
        IDAS on the implicit form ``M qdd = f``, CVODES on the explicit form, or the Radau IIA
        integrator of :mod:`symbeam.simulation.radau` (C, on the compiled implicit form: implies
        ``compiled=True``; its ``options`` are :data:`symbeam.simulation.radau.OPTIONS`). ``"auto"`` (the
        default) is the fastest at equal accuracy: Radau with ``compiled=True`` (a tenth of
        IDAS's steps on the paper's spin-ups, about twice as fast: the guide's Performance
        page), IDAS otherwise and wherever ``options`` are not Radau's or ``chunks`` are asked
        for; ``meta["solver"]`` says which ran.
    rtol, atol : float
        Integrator tolerances. ``atol`` is in metres of beam displacement (m/s for the rates,
        rad for the hub angle): each coordinate gets ``atol`` divided by the largest
        displacement one unit of it gives (:meth:`ShapeBasis.coordinate_scales
        <symbeam.bases.base.ShapeBasis.coordinate_scales>`), so that nodal values, Hermite
        slopes and modal amplitudes are held to the same physical accuracy. The defaults keep
        the tip deflection of the paper's spin-up within 1e-4 m of a run at ``rtol = 1e-10``
        for every basis; the BDF order is capped at 2 (see below). IDAS's algebraic variables
        (outside its error test) get ``max(atol, ALGEBRAIC_ATOL)``, the exact model's accelerations
        at least ``ROUNDOFF_MARGIN`` times their roundoff (:func:`symbeam.model.hub_beam.acceleration_roundoff`:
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
        (:mod:`symbeam.codegen.generate`; cached, so only the first run pays ``meta["codegen_s"]``);
        without a C compiler this falls back to the CasADi virtual machine with a warning.
    running_sums : bool
        IDAS with the running foreshortening integrals as algebraic variables (sparse Newton
        matrix, the default; see :func:`symbeam.assembly.dae.build_dae`), or ``False`` for the accelerations alone.
        The same equations: the trajectories agree to the integrator's tolerance.
    chunks : int, optional
        Integrator calls the run is split into (one integrator, its clock shifted; the same
        results to the tolerance, but every restart begins again at small steps). Default: one
        call. A failure or a Ctrl-C keeps what was computed either way: the integrator records
        each output time as it reaches it (:func:`symbeam.simulation.integrate.integrate`). Only the run's
        first call is given the start's state derivatives: a restart under load (a torque at
        the chunk's start) begins from zero ones, which IDAS's error test may refuse at tight
        tolerances (a constant 10 N m on FEM 3 in 3 chunks at ``rtol = 1e-8``: failed at the
        first restart; in one call: complete). IDAS and CVODES only (``"auto"`` then runs IDAS).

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
    began = time.perf_counter()
    request = check_inputs(model, t_end, dt, t, solver, rtol, atol, q0, qd0, progress, options, label, compiled,
                           running_sums, chunks)
    built = build(model, drive, request)
    state = consistent_start(model, drive, request, built)
    run = integrate_run(model, request, built, state)
    return read_out(model, request, built, run, began)


@dataclasses.dataclass(frozen=True)
class Request:
    """What :func:`simulate` was asked for, checked (:func:`check_inputs`)."""

    solver: str                  # "auto" resolved (radau may still fall back to IDAS in build)
    form: str                    # "implicit" or "explicit"
    grid: np.ndarray             # the output times
    q0: np.ndarray               # the initial coordinates and rates asked for (zeros by default)
    qd0: np.ndarray
    rtol: float
    atol: float
    options: dict | None
    compiled: bool
    running_sums: bool
    chunks: int | None
    progress: bool | None
    label: str | None
    notes: tuple[str, ...]       # warnings of the tolerances, for the result's meta


@dataclasses.dataclass(frozen=True)
class Built:
    """The run's DAE and what integrates it (:func:`build`)."""

    sys_dae: SystemDAE
    P: np.ndarray                # the DAE's parameter values
    drive_at: np.ndarray         # the drive's values at the output times (checked finite)
    solver: str                  # the solver that runs
    oracle: object               # the DAE the integrator is given: a dict, or the compiled Function
    readout: object              # the readout: a Function, or the loop in C over the library
    library: Path | None         # the compiled library, or None on the virtual machine
    codegen_s: float             # the time generating and compiling took (0 from the cache)


@dataclasses.dataclass(frozen=True)
class Start:
    """A consistent start (:func:`consistent_start`)."""

    q0: np.ndarray               # all coordinates and rates, the hub's from the drive
    qd0: np.ndarray
    x0: np.ndarray               # the states
    z0: np.ndarray | None        # the algebraic variables (implicit form), consistent with x0
    xdot0: np.ndarray | None     # the states' rates given to IDAS (None: it starts from 0)


@dataclasses.dataclass(frozen=True)
class Integration:
    """What the integrator returned (:func:`integrate_run`)."""

    X: list                      # states at the output times reached
    Z: list                      # algebraic variables there
    W: list                      # the work of the hub torque there
    error: tuple | None          # (t, reason) of a failure or an interrupt, else None
    steps: int
    seconds: float


def check_inputs(model: HubBeamModel, t_end: float = 20.0, dt: float = 0.01, t=None, solver: str = AUTO,
                 rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, q0=None, qd0=None,
                 progress: bool | None = None, options: dict | None = None, label: str | None = None,
                 compiled: bool = False, running_sums: bool = True, chunks: int | None = None) -> Request:
    """The first phase of :func:`simulate`: its arguments checked (a ``ValueError`` naming a bad
    one), ``solver="auto"`` resolved, the output grid and the start's coordinates formed."""
    if solver not in SOLVERS + (AUTO,):
        raise bad_value("solver", solver, f"one of {SOLVERS + (AUTO,)}")
    solver = _chosen(solver, compiled, options, chunks)
    notes = check_tolerances(rtol, atol, model.beam.length)
    grid = time_grid(t_end, dt, t)
    q0 = np.zeros(model.n) if q0 is None else np.asarray(q0, dtype=float).copy()
    qd0 = np.zeros(model.n) if qd0 is None else np.asarray(qd0, dtype=float).copy()
    for name, v in (("q0", q0), ("qd0", qd0)):
        if v.shape != (model.n,) or not np.all(np.isfinite(v)):
            raise bad_value(name, v, f"{model.n} finite numbers, ordered as {model.equations.labels}")
    form = "explicit" if solver == "cvodes" else "implicit"
    return Request(solver, form, grid, q0, qd0, rtol, atol, options, compiled or solver == "radau", running_sums,
                   chunks, progress, label, tuple(notes))


def build(model: HubBeamModel, drive, request: Request) -> Built:
    """The second phase of :func:`simulate`: the run's DAE (kept with the model, so a second run
    builds nothing), the drive checked on the grid and, for a compiled run, the library (from
    the cache, or generated from the DAE :func:`~symbeam.assembly.dae.uses_cells` chooses)."""
    form, running_sums = request.form, request.running_sums
    sys_dae = system(model, drive, form, running_sums)
    P = sys_dae.parameters(model, drive)
    drive_at = check_drive(drive, sys_dae, request.grid, P, model)
    solver, lib = request.solver, None
    if request.compiled:
        cells = uses_cells(model, form, running_sums, "run")
        lib = cached_dae(model, drive, sys_dae, cells)
        if lib is None:                          # the DAE the C is generated from, built only then
            source = system(model, drive, form, running_sums, compact=True) if cells else sys_dae
            lib = compiled_dae(model, drive, sys_dae, source)
    if lib is None:
        if solver == "radau":                    # radau is C: without a compiler, IDAS
            warnings.warn("symbeam: the radau solver needs a C compiler; running IDAS", RuntimeWarning, stacklevel=3)
            solver = "idas"
        return Built(sys_dae, P, drive_at, solver, sys_dae.dae, sys_dae.readout, None, 0.0)
    key = ("readout points", str(lib.library))      # the readout by one loop in C where it can be had
    if key not in sys_dae.cache:
        sys_dae.cache[key] = radau.points(lib.readout, lib.library, find_compiler()) or lib.readout
    return Built(sys_dae, P, drive_at, solver, lib.dae, sys_dae.cache[key], lib.library, lib.codegen_s)


def consistent_start(model: HubBeamModel, drive, request: Request, built: Built) -> Start:
    """The third phase of :func:`simulate`: the hub's start from the drive, the states, the
    algebraic variables consistent with them (the start's mass matrix checked) and, under a
    load at ``t0``, the states' rates for IDAS."""
    sys_dae, P, grid = built.sys_dae, built.P, request.grid
    q0, qd0 = request.q0.copy(), request.qd0.copy()
    if sys_dae.kind == "torque" and q0[0] == 0 and qd0[0] == 0:
        q0[0], qd0[0] = drive.theta0, drive.rate0
    elif sys_dae.kind == "prescribed":
        q0[0] = drive.theta0 if q0[0] == 0 else q0[0]
        qd0[0] = float(sys_dae.drive_terms(grid[0], np.zeros(sys_dae.drive_terms.nnz_in("x")), P)[0])
    x0 = sys_dae.initial_state(q0, qd0)
    z0 = initial_algebraic(model, sys_dae, q0, qd0, grid[0], P) if sys_dae.n_z else None
    if z0 is None:                     # the explicit form: its start's mass matrix checked as the implicit's
        start_accelerations(model, sys_dae, q0, qd0, grid[0], P)
    # IDAS starts from x0' = 0 unless told: right from rest, not under a load at t0 (a torque that
    # starts at a finite value), where its error test then fails at once at tight tolerances
    xdot0 = None
    if built.solver == "idas" and z0 is not None and np.any(z0 != 0):
        xdot0 = np.array(sys_dae.function()(grid[0], x0, z0, np.r_[grid[0], P[1:]], [])[0]).ravel()
    return Start(q0, qd0, x0, z0, xdot0)


def integrate_run(model: HubBeamModel, request: Request, built: Built, start: Start) -> Integration:
    """The fourth phase of :func:`simulate`: the integration, by Radau IIA in C on the library or
    by SUNDIALS, each output time kept as it is reached (a failure or a Ctrl-C ends it with
    ``error`` set, not with an exception); progress on stderr for a long run."""
    sys_dae, grid = built.sys_dae, request.grid
    progress = Progress(request.label or f"{model.basis.name} {built.solver}", grid[-1], request.progress)
    # a deformation coordinate beyond 1000 beam lengths has left any meaning: stop as a failure
    diverged = 1e3 * model.beam.length
    began = time.perf_counter()
    with watch_interrupts():
        if built.solver == "radau":              # the C integrator of symbeam.simulation.radau on the library
            X, Z, W, err, steps = radau.run(sys_dae, built.library, find_compiler(), grid, start.x0, start.z0,
                                            built.P, request.rtol, absolute_tolerances(model, sys_dae, request.atol),
                                            request.options, progress, model.n, diverged, INTERRUPTED)
        else:
            X, Z, W, err, steps = integrate(sys_dae, built.oracle, built.solver, grid, start.x0, start.z0,
                                            integrator_options(model, request, built, start), progress, built.P,
                                            n_q=model.n, diverged=diverged, chunks=request.chunks,
                                            xdot0=start.xdot0)
    return Integration(X, Z, W, err, steps, time.perf_counter() - began)


def read_out(model: HubBeamModel, request: Request, built: Built, run: Integration,
             began: float | None = None) -> SimulationResult:
    """The last phase of :func:`simulate`: the named channels at the output times reached, the
    run's meta data and warnings; a failure or an interrupt raised with the result as its
    ``partial``. ``began``: the ``time.perf_counter()`` of the call, for ``meta["simulate_s"]``."""
    sys_dae, grid, n = built.sys_dae, request.grid, len(run.X)
    res = collect(model, sys_dae, built.readout, grid[:n], run.X, run.Z, run.W, built.solver, request.rtol,
                  request.atol, built.P, built.drive_at[:, :n])
    spent = time.perf_counter() - began - built.codegen_s if began is not None else float("nan")
    res.meta.update(codegen_s=built.codegen_s, compiled=built.library is not None, steps=run.steps,
                    integrate_s=run.seconds, simulate_s=spent,
                    warnings=list(request.notes) + validity_notes(model, res),
                    status="complete" if run.error is None else "failed")
    for note in res.meta["warnings"]:
        warnings.warn(f"symbeam: {note}", RuntimeWarning, stacklevel=3)
    if run.error is not None and run.error[1] == INTERRUPTED:
        res.meta.update(status="interrupted", error=f"interrupted at t = {run.error[0]:.6g} s")
        raise Interrupted(f"t = {run.error[0]:.6g} s of {grid[-1]:g} s", partial=res)
    if run.error is not None:
        t_fail, why = run.error
        raise SimulationError(
            f"{built.solver} failed at t = {t_fail:.6g} s ({model.basis.name}, {model.dofs} DOFs, coupling "
            f"{model.coupling}): {why}. The trajectory up to t = {res.t[-1]:.6g} s is kept (the error's "
            ".partial; on the command line, the files asked for). "
            "Hints: a diverging response (large deformation with coupling='zero' or too few modes) cannot "
            "be integrated; otherwise try tighter rtol/atol or the other solver.", t_fail, partial=res,
            reason=why)
    return res


def _chosen(solver: str, compiled: bool, options, chunks) -> str:
    """The solver that runs: ``"auto"`` resolved as :func:`simulate` says, Radau's limits checked."""
    chunked = chunks is not None and chunks != 1
    if solver == AUTO:
        radau_options = not options or (isinstance(options, dict) and set(options) <= set(radau.OPTIONS))
        solver = "radau" if compiled and radau_options and not chunked and find_compiler() else "idas"
    if solver == "radau" and chunked:
        raise bad_value("chunks", chunks, "None with solver='radau' (one integration, each output kept as it is reached)")
    return solver
