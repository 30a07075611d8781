"""Solving a slew: IPOPT on the transcription of the optimiser's model, corrected by the model
the torque is for (:mod:`~symbeam.control.optimize.correction`), pass after pass.

Pass 0 solves the reduced model as it is (or, from a torque the model corrected, ``corrected``,
corrected along the model's response to it). Each further pass simulates the given model (every
copy of a robust problem) under the last torque, computes the corrections from that response and
solves again, warm-started, with the corrections of :class:`~symbeam.control.optimize.correction.Steps`
(accelerated while the passes improve on the best, halved steps from the best when they do
not). It stops after ``corrections`` passes, when the corrections no longer change, or when
passes in a row leave more of the vibration the optimiser can see (the given model's terminal
state in the reduced coordinates, ``modal_vibration_energy``) than the best; the torque returned
is the pass whose response by the given model ends with the least of it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import sys
import time
import warnings

import numpy as np

from ...errors import Interrupted, SimulationError, SymbeamError, bad_value, option_complaints, raise_if_interrupted, watch_interrupts
from ...simulation.simulate import simulate
from .correction import RETRIES, Corrector, Steps, respond, response_times
from .measures import vibration_energy
from .guess import initial_guess, state_scales
from .profile import TorqueProfile
from .reduction import EXACT_REDUCED
from .solution import SlewSolution
from .transcription import Transcription

GUESSES = ("sine", "rigid")
#: IPOPT's limits that still leave a usable iterate.
LIMITS = ("Maximum_Iterations_Exceeded", "Maximum_WallTime_Exceeded", "Maximum_CpuTime_Exceeded")
#: MUMPS without its own row and column scaling (the variables are scaled already): on these
#: KKT systems its scaling made IPOPT take 112 iterations instead of 8 (NS-PIM 21, 1 rad in 3 s),
#: and a robust problem of three copies did not converge in 600 s instead of 15 s.
LINEAR_SOLVER = {"ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0}
#: IPOPT's options of a pass that starts from the last pass's solution and multipliers: a few
#: iterations where the corrections changed little; when it has not converged in
#: WARM_ITERATIONS, the pass starts again from the last solution alone (RESTART).
WARM_START = {"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-9,
              "ipopt.warm_start_mult_bound_push": 1e-9, "ipopt.warm_start_slack_bound_push": 1e-9,
              "ipopt.mu_init": 1e-6}
WARM_ITERATIONS = 30
RESTART = {"ipopt.mu_init": 1e-4}


class InfeasibleSlewError(SymbeamError, ValueError):
    """The requested slew cannot be made within the bounds (decided upfront or by IPOPT)."""


class OptimizationError(SymbeamError, RuntimeError):
    """IPOPT stopped without a solution; ``stats`` holds its statistics."""

    def __init__(self, message: str, stats: dict | None = None):
        super().__init__(message)
        self.stats = stats or {}


def solve(p, guess: str = "sine", verbose: bool = False, ipopt: dict | None = None, max_iter: int = 300,
          max_time: float = 600.0, accept_unconverged: bool = False, progress: bool | None = None,
          corrected: bool = False, started: float | None = None) -> SlewSolution:
    """Transcribe the slew ``p`` (a :class:`~symbeam.control.optimize.Slew`), solve with IPOPT and correct.

    Parameters
    ----------
    guess : {"sine", "rigid"} or TorqueProfile
        Initial guess: the flexible response to the paper's sine torque for this slew
        (simulated with IDAS, clipped to ``tau_max``), the rigid minimum-effort motion
        with an undeformed beam, or the optimiser's model's response to a torque of the slew's
        parametrisation. The guess also sets the variables' scales.
    verbose : bool
        Show IPOPT's iterations.
    ipopt : dict, optional
        Further IPOPT options (``tol``, ...).
    max_iter, max_time : int, float
        IPOPT's iteration limit (a pass) and the wall-time limit of all passes (s).
    accept_unconverged : bool
        Return IPOPT's last iterate when it stops at an iteration or time limit (its
        ``stats["status"]`` says so) instead of raising; the verification simulation
        measures what that torque really does.
    progress : bool, optional
        One line a pass on stderr: ``None`` once the optimisation has taken 2 s.
    corrected : bool
        ``guess`` (a TorqueProfile) is a corrected optimum, of this slew or of one with other
        copies: pass 0 solves the reduction corrected along the model's response to it, the
        first of the ``corrections`` (the reduction alone otherwise, or when the model cannot
        follow it).
    started : float, optional
        The ``time.perf_counter()`` the optimisation began at (:meth:`Slew.solve
        <symbeam.control.optimize.Slew.solve>`: before its choice of the kinematics), from which
        the progress lines count their time; this call's start by default.

    Raises
    ------
    InfeasibleSlewError
        IPOPT found the constraints infeasible.
    OptimizationError
        IPOPT stopped for another reason (iteration limit, restoration failure, ...).
    symbeam.errors.Interrupted
        On Ctrl-C; its ``partial`` holds the best solution of the passes completed (or None).
    """
    start = time.perf_counter()
    try:
        X0, u0 = _torque_guess(p, guess) if isinstance(guess, TorqueProfile) else initial_guess(p, guess)
    except Interrupted as err:               # in the guess's simulation: nothing optimised yet
        raise Interrupted("the initial guess", partial=None) from err
    guess_s = time.perf_counter() - start
    reduced = p.optimiser_model
    copies = np.array([[c[k] for k in reduced.parameter_names] for c in p.copies()]).reshape(len(p.copies()), -1)
    tr = Transcription(p, state_scales(p, X0), copies)
    opts = {"ipopt.print_level": 5 if verbose else 0, "print_time": bool(verbose), "ipopt.sb": "yes",
            "ipopt.max_iter": int(max_iter), "ipopt.tol": 1e-9, "ipopt.acceptable_tol": 1e-8,
            "ipopt.acceptable_iter": 5, "ipopt.max_wall_time": float(max_time), **LINEAR_SOLVER}
    opts.update({k if k.startswith("ipopt.") else "ipopt." + k: v for k, v in (ipopt or {}).items()})
    corrector = Corrector(p, copies) if p.reduction is not None and p.corrections > 0 else None
    try:
        solvers = {"cold": tr.solver(opts)}
    except RuntimeError as err:              # IPOPT refuses an option: name it
        lines = option_complaints(err)
        raise bad_value("ipopt", ipopt, f"options IPOPT knows ({lines[-1] if lines else 'see its documentation'})") \
            from None
    if corrector is not None:                # the passes after the first start from the last one
        solvers["warm"] = tr.solver(dict(opts, **WARM_START, **{"ipopt.max_iter": WARM_ITERATIONS}))
        solvers["restart"] = tr.solver(dict(opts, **RESTART))
    build_s = time.perf_counter() - start - guess_s
    w = tr.pack(X0, u0)
    D, warm, passes, best, k = np.zeros(tr.n_correction), {}, [], None, 0
    step = Steps()
    stats = {"guess": guess if isinstance(guess, str) else "a torque",
             "guess_s": guess_s, "build_s": build_s, "variables": tr.nw, "constraints": tr.ng,
             "copies": tr.C, "solve_s": 0.0, "simulate_s": 0.0, "iterations": 0, "passes": passes}
    count = p.corrections + 1 if corrector is not None else 1
    since = start if started is None else started
    try:
        if corrected and corrector is not None and isinstance(guess, TorqueProfile):
            with contextlib.suppress(SimulationError), watch_interrupts():
                c = corrector(guess)
                raise_if_interrupted("the corrections of the guess")
                D, count, stats["simulate_s"] = c["D"], count - 1, c["simulate_s"]
        for k in range(count):
            if k > 0 and time.perf_counter() - start > max_time:
                break
            try:
                out, st, solve_s = _ipopt(tr, solvers["warm" if k else "cold"], w, D, warm, where=f"pass {k}")
                if k and not st["success"]:
                    tried = st["iterations"]
                    out, st, more = _ipopt(tr, solvers["restart"], w, D, {}, where=f"pass {k}")
                    st["iterations"] += tried
                    solve_s += more
            except Interrupted as err:
                err.partial = best and _solution(tr, *best, stats)
                raise
            stats["solve_s"] += solve_s
            stats["iterations"] += st["iterations"]
            if not st["success"]:
                if k > 0 and best is not None:        # keep the passes that worked
                    passes.append(dict(st, solve_s=solve_s, stopped="IPOPT failed; the best pass kept"))
                    break
                _raise(p, st, solve_s, accept_unconverged)
            w = np.array(out["x"]).ravel()
            warm = {"lam_x0": out["lam_x"], "lam_g0": out["lam_g"]}
            X, U, T = tr.unpack(w)
            torque = TorqueProfile(p.profile, T, U)
            record = dict(st, index=k, solve_s=solve_s)
            if corrector is None:
                best = (w, st, None)
                break
            try:
                with watch_interrupts():
                    c = corrector(torque)
                    raise_if_interrupted(f"the corrections of pass {k}")
            except KeyboardInterrupt as err:
                raise Interrupted(f"the corrections of pass {k}", partial=best and _solution(tr, *best, stats)) from err
            except SimulationError as err:          # the model cannot follow this torque: keep what we have
                passes.append(dict(record, stopped=f"the model's simulation failed: {' '.join(str(err).split())}"))
                best = best or (w, st, None)
                break
            stats["simulate_s"] += c["simulate_s"]
            record.update(model_vibration_energy=float(c["model_energy"].max()),
                          modal_vibration_energy=float(c["modal_energy"].max()), simulate_s=c["simulate_s"])
            passes.append(record)
            last = best[2]["modal_vibration_energy"] if best is not None else math.inf
            if best is None or record["modal_vibration_energy"] < last:
                best = (w, st, record)
            _show(progress, since, k, record)      # after best: a Ctrl-C on seeing it keeps this pass
            used, D = D, step(D, c["D"], record["modal_vibration_energy"])
            if D is None:
                record["stopped"] = ("the corrections settled" if step.settled
                                     else f"{RETRIES} passes in a row left more than the best pass")
                break
            if np.allclose(c["D"], used, rtol=1e-6, atol=0):       # a fixed point of the corrections
                break
        return _solution(tr, *best, stats)
    except KeyboardInterrupt as err:            # a Ctrl-C between the solves and the corrections, or after
        if isinstance(err, Interrupted):
            raise
        raise Interrupted(f"pass {k}", partial=best and _solution(tr, *best, stats)) from err


def choose_kinematics(p, **options) -> tuple:
    """``p`` with the kinematics of its reduction chosen (an exact model's, ``kinematics="auto"``,
    see :class:`~symbeam.control.optimize.Reduction`), and what was tried: ``{kinematics: the
    vibration energy (J) the model is left with at T_f by the better of that reduction's first
    two passes, ..., "chosen": kinematics}`` (``{}`` when there was nothing to choose). Each
    candidate's pass 0 is solved, its torque simulated on the (nominal) model and the reduction
    corrected once along that response (pass 1); the one that leaves less is corrected on (of a
    robust slew, the nominal slew's passes: how well a reduction follows the model needs no
    copies, which cost as many times more); a candidate whose pass 0 stopped at IPOPT's limit
    only when no other converged, one IPOPT cannot solve not at all.

    The uncorrected optimum alone does not tell which corrections converge: on two beams on a
    free hub (1 rad in 6 s) first-order's left 4.6e-6 J and full's 3.4e-5 J, but full's first
    correction left 4.4e-8 J (its passes went on to 4.2e-9 J) where first-order's left more than
    its pass 0, as did every later one (8.0e-4 m of residual vibration against 1.2e-6 m)."""
    red = p.reduction
    if red is None or red.kinematics != "auto" or p.corrections == 0 or p.objective == "time" or \
            all(m.coupling != "exact" for m in p.model.structure.mounts) or p.model.structure.sectioned:
        return p, {}                           # (with the section's frame: first-order, the one it has)
    energy, tried, best = vibration_energy(p.model, parametric=True), {}, None
    for kinematics in EXACT_REDUCED:
        q = dataclasses.replace(p, reduction=dataclasses.replace(red, kinematics=kinematics), robust=())
        try:
            with warnings.catch_warnings():         # the candidates' guesses: said by the solve that follows
                warnings.simplefilter("ignore", RuntimeWarning)
                sol = solve(dataclasses.replace(q, corrections=0), progress=False, **options)
                res = respond(p.model, sol.torque, response_times(q, sol.T_f))
                tried[kinematics] = float(energy(res.q[-1], res.qd[-1], p.model.parameter_values))
                with contextlib.suppress(SymbeamError, ValueError):     # pass 1, corrected along res
                    once = solve(dataclasses.replace(q, corrections=1), progress=False, **dict(
                        options, guess=sol.torque, corrected=True))
                    tried[kinematics] = min(tried[kinematics], once.stats.get("model_vibration_energy", math.inf))
        except (SymbeamError, ValueError):
            continue
        # a converged optimum before an iterate at IPOPT's limit, then the one that leaves less
        rank = (not sol.stats["success"], tried[kinematics])
        if best is None or rank < best[2]:
            best = (kinematics, dataclasses.replace(q, robust=p.robust), rank)
    if best is None:
        return p, {}
    return best[1], dict(tried, chosen=best[0])


def _torque_guess(p, torque: TorqueProfile) -> tuple[np.ndarray, np.ndarray]:
    """The states of the optimiser's model under ``torque`` on the collocation grid, and its values
    (the reduction's notes on its validity unsaid: the torque was verified on the model already)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = simulate(p.optimiser_model, torque.drive(), t=p.scheme.grid(p.T_f, p.intervals), progress=False)
    return np.hstack([res.q, res.qd]).T, torque.values


def _ipopt(tr: Transcription, solver, w0, D, warm: dict, where: str):
    """One IPOPT solve: its output, its statistics (``status``, ``success``, ``iterations``,
    ``objective``) and wall time; Ctrl-C raises :class:`~symbeam.errors.Interrupted`."""
    t0 = time.perf_counter()
    with watch_interrupts():                 # IPOPT ends on Ctrl-C with a status: raise it
        out = solver(x0=w0, lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg, p=D, **warm)
        st = solver.stats()
        raise_if_interrupted(f"IPOPT iteration {st.get('iter_count', '?')} of {where}")
    return out, {"status": st.get("return_status", "unknown"), "success": bool(st.get("success", False)),
                 "iterations": int(st.get("iter_count", -1)), "objective": float(out["f"])}, time.perf_counter() - t0


def _raise(p, st: dict, solve_s: float, accept_unconverged: bool) -> None:
    status = st["status"]
    if accept_unconverged and status in LIMITS:
        return
    reach = p.rigid_reach() if p.objective != "time" else math.inf
    near = math.isfinite(reach) and abs(p.dtheta) > 0.98 * reach
    if status == "Infeasible_Problem_Detected" or (
            status in ("Restoration_Failed", "Error_In_Step_Computation", "Maximum_Iterations_Exceeded") and near):
        raise InfeasibleSlewError(
            f"IPOPT found no torque that makes the slew ({status} after {st['iterations']} iterations): "
            f"{p.describe()}. A rigid system reaches at most {reach:.6g} rad within these bounds; allow a "
            "larger tau_max or rate_max, a longer T_f, or drop the terminal deformation condition.")
    raise OptimizationError(
        f"IPOPT stopped without a solution: {status} after {st['iterations']} iterations ({solve_s:.1f} s): "
        f"{p.describe()}. Hints: more iterations (max_iter), the other guess, more intervals or substeps, "
        "or looser bounds.", st)


def _show(progress, start: float, k: int, record: dict) -> None:
    elapsed = time.perf_counter() - start
    if progress is False or (progress is None and elapsed < 2.0):
        return
    print(f"optimise: pass {k}: IPOPT {record['status']} ({record['iterations']} iterations, "
          f"{record['solve_s']:.1f} s); the model's vibration energy at T_f {record['model_vibration_energy']:.3e} J "
          f"({record['modal_vibration_energy']:.3e} J in the reduced coordinates); {elapsed:.1f} s elapsed",
          file=sys.stderr, flush=True)


def _solution(tr: Transcription, w, st: dict, record: dict | None, stats: dict) -> SlewSolution:
    p, n = tr.p, tr.n
    X, U, T = tr.unpack(w)
    profile = TorqueProfile(p.profile, T, U)
    eff, vib = (float(v) for v in tr.parts(w))
    stats = dict(stats, status=st["status"], success=st["success"], objective=st["objective"],
                 effort=profile.effort(), vibration_energy=vib * tr.E_ref, T_f=T)
    if record is not None:
        stats.update(model_vibration_energy=record["model_vibration_energy"],
                     modal_vibration_energy=record["modal_vibration_energy"], best_pass=record["index"])
    t = tr.t * (T / p.T_f)
    q, qd = X[0][:n].T, X[0][n:].T
    outputs = p.optimiser_model.outputs
    outs = outputs.map(len(t))(q.T, qd.T)
    channels = {"theta": q[:, 0], "omega": qd[:, 0]}
    channels.update({k: np.array(v).ravel() for k, v in zip(outputs.name_out(), outs)})
    channels["torque"] = profile(np.minimum(t, T * (1 - 1e-12)))
    return SlewSolution(problem=p, torque=profile, t=t, q=q, qd=qd, channels=channels, stats=stats)
