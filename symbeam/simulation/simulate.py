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

The DAE comes from :mod:`symbeam.assembly.dae` (kept with the model by :func:`~symbeam.assembly.dae.system`), its
compiled C, on request, from :func:`symbeam.codegen.generate.compiled_dae`; this module integrates it.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from . import radau
from ..codegen.generate import compiled_dae, find_compiler
from ..assembly.dae import READOUT, SystemDAE, build_dae, system  # noqa: F401 (READOUT, build_dae: importable from here, as before)
from ..errors import Interrupted, SimulationError, bad_value, watch_interrupts
from .checks import check_drive, check_tolerances, time_grid, validity_notes
from .integrate import INTERRUPTED, Progress, integrate
from ..model.hub_beam import HubBeamModel
from .start import initial_algebraic, start_accelerations
from .readout import collect
from .result import SimulationResult

SOLVERS = ("idas", "cvodes", "radau")
#: ``solver="auto"`` (the default): the fastest at equal accuracy on the paper's spin-ups
#: (``benchmarks/work_precision.py``): Radau IIA on a compiled model, IDAS on the virtual machine.
AUTO = "auto"
#: Default tolerances of :func:`simulate` (``atol`` in metres of beam displacement).
DEFAULT_RTOL, DEFAULT_ATOL = 1e-6, 1e-8
#: Least absolute tolerance of IDAS's algebraic variables (see :func:`simulate`).
ALGEBRAIC_ATOL = 1e-8
#: Factor on the roundoff of the accelerations for their least tolerance (:func:`~symbeam.model.hub_beam.acceleration_roundoff`).
ROUNDOFF_MARGIN = 1.0
#: Factor on ``atol`` for the rates of the axial coordinates (see :func:`simulate`).
AXIAL_RATE_TOLERANCE = 100.0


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
    start = time.perf_counter()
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
    # the virtual machine runs the flat scalar expressions (faster there); generated C comes
    # from the equations assembled from cells (compact code, quick to compile; compiled_dae)
    sys_dae = system(model, drive, form, running_sums)
    P = sys_dae.parameters(model, drive)
    drive_at = check_drive(drive, sys_dae, grid, P, model)
    oracle, readout, codegen_s = sys_dae.dae, sys_dae.readout, 0.0
    lib = compiled_dae(model, drive, sys_dae.form, sys_dae=sys_dae) if compiled or solver == "radau" else None
    if lib is not None:
        oracle, codegen_s = lib.dae, lib.codegen_s
        key = ("readout points", str(lib.library))      # the readout by one loop in C where it can be had
        if key not in sys_dae.cache:
            sys_dae.cache[key] = radau.points(lib.readout, lib.library, find_compiler()) or lib.readout
        readout = sys_dae.cache[key]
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
        if solver == "radau":                    # the C integrator of symbeam.simulation.radau on the library
            X, Z, W, err, steps = radau.run(sys_dae, lib.library, find_compiler(), grid, x0, z0, P, rtol,
                                            absolute_tolerances(model, sys_dae, atol), options,
                                            Progress(label, grid[-1], progress), model.n, 1e3 * model.beam.length,
                                            INTERRUPTED)
        else:
            X, Z, W, err, steps = integrate(sys_dae, oracle, solver, grid, x0, z0, opts,
                                            Progress(label, grid[-1], progress), P, n_q=model.n,
                                            diverged=1e3 * model.beam.length, chunks=chunks, xdot0=xdot0)
    integrate_s = time.perf_counter() - began
    res = collect(model, sys_dae, readout, grid[:len(X)], X, Z, W, solver, rtol, atol, P, drive_at[:, :len(X)])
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
