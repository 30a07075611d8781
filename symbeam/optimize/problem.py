"""The optimisation problem: a rest-to-rest slew built step by step (:class:`Slew`), its
feasibility and its solution by IPOPT (see :mod:`symbeam.optimize`)."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..errors import SymbeamError, bad_value, finite_number, raise_if_interrupted, watch_interrupts
from ..model import HubBeamModel
from .collocation import Collocation
from .measures import rigid_inertia
from .profile import PROFILES, TorqueProfile
from .reduction import Reduction
from .transcription import Transcription, initial_guess, state_scales
from .verify import SlewSolution

OBJECTIVES = ("effort", "vibration", "mixed")
GUESSES = ("sine", "rigid")


class InfeasibleSlewError(SymbeamError, ValueError):
    """The requested slew cannot be made within the bounds (decided upfront or by IPOPT)."""


class OptimizationError(SymbeamError, RuntimeError):
    """IPOPT stopped without a solution; ``stats`` holds its statistics."""

    def __init__(self, message: str, stats: dict | None = None):
        super().__init__(message)
        self.stats = stats or {}


@dataclasses.dataclass(frozen=True)
class Slew:
    """A rest-to-rest slew of the hub by ``dtheta`` (rad) in ``T_f`` (s), torque as control.

    Build it step by step (every step returns a new problem) and call :meth:`solve`.

    Parameters
    ----------
    model : HubBeamModel
    dtheta, T_f : float
        Slew angle (rad) and manoeuvre time (s). The system starts at rest, undeformed.
    profile : {"constant", "linear"}
        Piecewise-constant torque, or continuous piecewise-linear (smoother: excites the
        high modes far less).
    intervals : int
        Control intervals ``N``.
    tau_max : float or None
        Torque bound ``|tau| <= tau_max`` (N m); None: unbounded.
    rate_max : float or None
        Bound on ``|tau'|`` (N m/s): on the slopes (linear) or on the jumps between intervals
        divided by the interval length (constant).
    objective : {"effort", "vibration", "mixed"}
    weight : float
        Weight of the normalised vibration energy in ``mixed``.
    smoothing : float
        Weight of the normalised torque rate ``T_f int tau'^2 dt / tau_ref^2`` added to any
        objective (default 0.01; 0 for the pure objectives). A little gives a smooth torque that excites the
        modes the optimiser's reduced model leaves out far less, and a better conditioned NLP.
    rest_deformation : bool or {"transverse", "all"}
        Also require zero deformation and deformation rates (of the optimiser's model) at
        ``T_f``: the transverse coordinates (``True`` or ``"transverse"``) or all of them
        (``"all"``, the default).
    rest_torque : bool
        ``tau(0) = tau(T_f) = 0`` (linear profile only): no torque step at either end, so
        that the beam, at rest at ``T_f``, stays at rest when the torque is removed.
    reduction : Reduction or None
        The model the optimiser works on (default: 3 free-hub bending modes of ``model``'s
        basis, no axial mode); ``None``: ``model`` itself (large, dense NLP: slow).
        The verification always simulates ``model``.
    scheme : Collocation
    """

    model: HubBeamModel
    dtheta: float
    T_f: float
    profile: str = "constant"
    intervals: int = 50
    tau_max: float | None = None
    rate_max: float | None = None
    objective: str = "mixed"
    weight: float = 1e4
    smoothing: float = 0.01
    rest_deformation: bool | str = "all"
    rest_torque: bool = True
    reduction: Reduction | None = Reduction()
    scheme: Collocation = Collocation()

    def __post_init__(self):
        if not isinstance(self.model, HubBeamModel):
            raise bad_value("model", self.model, "a HubBeamModel")
        if len(self.model.structure.mounts) > 1:
            raise bad_value("model", self.model, "a hub with one beam (the slew's reduction is of one beam's modes)")
        finite_number(self.dtheta, "dtheta", "a finite angle (rad)", positive=False)
        finite_number(self.T_f, "T_f")
        if self.profile not in PROFILES:
            raise bad_value("profile", self.profile, f"one of {PROFILES}")
        if not (isinstance(self.intervals, int) and not isinstance(self.intervals, bool)
                and 2 <= self.intervals <= 2000):
            raise bad_value("intervals", self.intervals, "an integer in 2..2000")
        for name in ("tau_max", "rate_max"):
            if getattr(self, name) is not None:
                finite_number(getattr(self, name), name, "None or a finite number > 0")
        if self.objective not in OBJECTIVES:
            raise bad_value("objective", self.objective, f"one of {OBJECTIVES}")
        finite_number(self.weight, "weight", "a finite number >= 0", positive=False)
        if self.weight < 0:
            raise bad_value("weight", self.weight, "a finite number >= 0")
        if self.rest_deformation not in (False, True, "transverse", "all"):
            raise bad_value("rest_deformation", self.rest_deformation, "False, True, 'transverse' or 'all'")
        finite_number(self.smoothing, "smoothing", "a finite number >= 0", positive=False)
        if self.smoothing < 0:
            raise bad_value("smoothing", self.smoothing, "a finite number >= 0")
        if self.rest_torque not in (False, True):
            raise bad_value("rest_torque", self.rest_torque, "True or False")
        if self.reduction is not None and not isinstance(self.reduction, Reduction):
            raise bad_value("reduction", self.reduction, "None or a Reduction")
        if not isinstance(self.scheme, Collocation):
            raise bad_value("scheme", self.scheme, "a Collocation")

    # ---- the builder grammar
    def control(self, profile: str = "constant", intervals: int = 50, tau_max: float | None = None,
                rate_max: float | None = None) -> "Slew":
        """The torque parametrisation and its bounds."""
        return dataclasses.replace(self, profile=profile, intervals=intervals, tau_max=tau_max,
                                   rate_max=rate_max)

    def minimize(self, objective: str = "mixed", weight: float | None = None,
                 smoothing: float | None = None) -> "Slew":
        """``effort``, ``vibration`` or ``mixed`` (``effort + weight * vibration``), plus
        ``smoothing`` times the normalised torque rate ``T_f int tau'^2 dt / tau_ref^2``."""
        return dataclasses.replace(self, objective=objective,
                                   weight=self.weight if weight is None else weight,
                                   smoothing=self.smoothing if smoothing is None else smoothing)

    def terminal(self, deformation: bool | str = "all", torque: bool = True) -> "Slew":
        """Require (or not) a beam at rest relative to the hub and undeformed at ``T_f``:
        ``True`` or ``"transverse"`` fixes the transverse coordinates and rates, ``"all"``
        the axial ones too (on the full model their modes are barely controllable:
        ill-conditioned; a reduction without axial modes has none). ``torque``:
        ``tau(0) = tau(T_f) = 0`` (linear profile)."""
        return dataclasses.replace(self, rest_deformation=deformation, rest_torque=torque)

    def reduce(self, transverse_modes: int | None = 3, axial_modes: int = 0, hub: str = "free") -> "Slew":
        """Optimise on ``transverse_modes`` bending and ``axial_modes`` axial modes of the
        model (see :class:`Reduction`); ``None``: on the model itself."""
        red = None if transverse_modes is None else Reduction(transverse_modes, axial_modes, hub)
        return dataclasses.replace(self, reduction=red)

    @property
    def optimiser_model(self) -> HubBeamModel:
        """The model the optimiser's collocation uses (:attr:`reduction` of :attr:`model`)."""
        return self.model if self.reduction is None else self.reduction.apply(self.model)

    def method(self, scheme: Collocation) -> "Slew":
        return dataclasses.replace(self, scheme=scheme)

    # ---- derived quantities
    @property
    def h(self) -> float:
        """Control interval length (s)."""
        return self.T_f / self.intervals

    @property
    def inertia(self) -> float:
        return rigid_inertia(self.model)

    def describe(self) -> str:
        bounds = f"|tau| <= {self.tau_max:g} N m" if self.tau_max else "unbounded torque"
        if self.rate_max:
            bounds += f", |tau'| <= {self.rate_max:g} N m/s"
        return (f"rest-to-rest slew by {self.dtheta:g} rad in {self.T_f:g} s; {self.profile} torque on "
                f"{self.intervals} intervals, {bounds}; minimise {self.objective}"
                + (f" (weight {self.weight:g})" if self.objective == "mixed" else "")
                + (f" + {self.smoothing:g} x torque rate" if self.smoothing else "")
                + ("; undeformed at T_f" if self.rest_deformation else "")
                + ("; tau(0) = tau(T_f) = 0" if self.rest_torque and self.profile == "linear" else "")
                + (f"; optimised on {self.reduction.describe()}" if self.reduction else "")
                + f"; {self.scheme.describe()}; "
                + f"{self.model!r}")

    def rigid_reach(self) -> float:
        """The largest slew a rigid system of the same inertia makes, at rest at ``T_f``,
        within the torque and rate bounds of this parametrisation (a linear programme).
        ``inf`` when the torque is unbounded."""
        if self.tau_max is None:
            return math.inf
        from scipy.optimize import linprog
        N, kind, h, T = self.intervals, self.profile, self.h, self.T_f
        g, gw = np.polynomial.legendre.leggauss(3)
        s = np.tile(0.5 * (g + 1), N)
        index = np.repeat(np.arange(N), g.size)
        w = np.tile(0.5 * gw * h, N)
        B = TorqueProfile.basis(kind, N, index, s)
        t = (index + s) * h
        J = self.inertia
        reach = (w * (T - t)) @ B / J          # theta(T) = int (T - t) tau dt / J
        rest = (w @ B) / J                     # theta'(T) = int tau dt / J
        n = B.shape[1]
        A_ub = b_ub = None
        if self.rate_max is not None and n > 1:
            D = np.diff(np.eye(n), axis=0)
            A_ub = np.vstack([D, -D])
            b_ub = np.full(2 * (n - 1), self.rate_max * h)
        bounds = [(-self.tau_max, self.tau_max)] * n
        if self.rest_torque and kind == "linear":
            bounds[0] = bounds[-1] = (0.0, 0.0)
        lp = linprog(-reach, A_ub=A_ub, b_ub=b_ub, A_eq=rest[None, :], b_eq=[0.0],
                     bounds=bounds, method="highs")
        return float(-lp.fun) if lp.status == 0 else 0.0

    def check_feasible(self) -> None:
        """Raise :class:`InfeasibleSlewError` if even a rigid system cannot make the slew.

        Without a rate bound and with a continuous-time torque the rigid bound is
        ``|dtheta| <= tau_max T_f^2 / (4 J)`` (bang-bang); :meth:`rigid_reach` gives the
        bound of the chosen parametrisation. The flexible system's reach differs from the
        rigid one only through the deformation, which vanishes at rest.
        """
        reach = self.rigid_reach()
        if abs(self.dtheta) <= reach * (1 + 1e-9):
            return
        J = self.inertia
        bang = self.tau_max * self.T_f**2 / (4 * J)
        need = 4 * J * abs(self.dtheta) / self.T_f**2
        raise InfeasibleSlewError(
            f"dtheta={self.dtheta!r} rad in T_f={self.T_f!r} s is not reachable with tau_max={self.tau_max!r} N m"
            + (f" and rate_max={self.rate_max!r} N m/s" if self.rate_max is not None else "")
            + f": a rigid system of inertia J = {J:.6g} kg m^2 reaches at most {reach:.6g} rad with this "
            f"{self.profile} torque on {self.intervals} intervals (bang-bang bound tau_max T_f^2/(4 J) = "
            f"{bang:.6g} rad). Allow tau_max >= {need:.6g} N m, a longer T_f "
            f"(>= {math.sqrt(4 * J * abs(self.dtheta) / self.tau_max):.6g} s) or a smaller angle.")

    # ---- solving
    def solve(self, guess: str = "sine", check: bool = True, verbose: bool = False,
              ipopt: dict | None = None, max_iter: int = 300, max_time: float = 600.0,
              accept_unconverged: bool = False) -> "SlewSolution":
        """Transcribe and solve with IPOPT.

        Parameters
        ----------
        guess : {"sine", "rigid"}
            Initial guess: the flexible response to the paper's sine torque for this slew
            (simulated with IDAS, clipped to ``tau_max``), or the rigid minimum-effort motion
            with an undeformed beam. The guess also sets the variables' scales.
        check : bool
            Decide feasibility upfront with :meth:`check_feasible`.
        verbose : bool
            Show IPOPT's iterations.
        ipopt : dict, optional
            Further IPOPT options (``tol``, ...).
        max_iter, max_time : int, float
            IPOPT's iteration and wall-time (s) limits.
        accept_unconverged : bool
            Return IPOPT's last iterate when it stops at an iteration or time limit (its
            ``stats["status"]`` says so) instead of raising; the verification simulation
            measures what that torque really does.

        Raises
        ------
        InfeasibleSlewError
            The slew cannot be made (upfront check, or IPOPT found the constraints infeasible).
        OptimizationError
            IPOPT stopped for another reason (iteration limit, restoration failure, ...).
        """
        if guess not in GUESSES:
            raise bad_value("guess", guess, f"one of {GUESSES}")
        if check:
            self.check_feasible()
        start = time.perf_counter()
        X0, u0 = initial_guess(self, guess)
        guess_s = time.perf_counter() - start
        tr = Transcription(self, state_scales(self, X0))
        opts = {"ipopt.print_level": 5 if verbose else 0, "print_time": bool(verbose),
                "ipopt.sb": "yes", "ipopt.max_iter": int(max_iter), "ipopt.tol": 1e-9,
                "ipopt.acceptable_tol": 1e-8, "ipopt.acceptable_iter": 5,
                "ipopt.max_wall_time": float(max_time)}
        opts.update({k if k.startswith("ipopt.") else "ipopt." + k: v for k, v in (ipopt or {}).items()})
        solver = tr.solver(opts)
        build_s = time.perf_counter() - start - guess_s
        t0 = time.perf_counter()
        with watch_interrupts():                 # IPOPT ends on Ctrl-C with a status: raise it
            out = solver(x0=tr.pack(X0, np.clip(u0, tr.lbx[tr.nX:], tr.ubx[tr.nX:])),
                         lbx=tr.lbx, ubx=tr.ubx, lbg=tr.lbg, ubg=tr.ubg)
            solve_s = time.perf_counter() - t0
            st = solver.stats()
            raise_if_interrupted(f"IPOPT iteration {st.get('iter_count', '?')}")
        stats = {"status": st.get("return_status", "unknown"), "success": bool(st.get("success", False)),
                 "iterations": int(st.get("iter_count", -1)), "solve_s": solve_s, "build_s": build_s,
                 "guess_s": guess_s, "guess": guess, "variables": tr.nw, "constraints": tr.ng,
                 "objective": float(out["f"])}
        status = stats["status"]
        limits = ("Maximum_Iterations_Exceeded", "Maximum_WallTime_Exceeded", "Maximum_CpuTime_Exceeded")
        if not stats["success"] and not (accept_unconverged and status in limits):
            if status == "Infeasible_Problem_Detected" or (
                    status in ("Restoration_Failed", "Error_In_Step_Computation", "Maximum_Iterations_Exceeded")
                    and self._near_reach_limit()):
                raise InfeasibleSlewError(
                    f"IPOPT found no torque that makes the slew ({status} after {stats['iterations']} "
                    f"iterations): {self.describe()}. A rigid system reaches at most "
                    f"{self.rigid_reach():.6g} rad within these bounds; allow a larger tau_max or rate_max, "
                    "a longer T_f, or drop the terminal deformation condition.")
            raise OptimizationError(
                f"IPOPT stopped without a solution: {status} after {stats['iterations']} iterations "
                f"({solve_s:.1f} s): {self.describe()}. Hints: more iterations (max_iter), the other "
                "guess, more intervals or substeps, or looser bounds.", stats)
        return tr.solution(np.array(out["x"]).ravel(), stats)

    def _near_reach_limit(self) -> bool:
        reach = self.rigid_reach()
        return math.isfinite(reach) and abs(self.dtheta) > 0.98 * reach


def optimize_slew(model: HubBeamModel, dtheta: float, T_f: float, **options) -> SlewSolution:
    """One call: ``Slew(model, dtheta, T_f, **problem_options).solve(**solve_options)``.

    ``guess``, ``check``, ``verbose``, ``ipopt``, ``max_iter``, ``max_time`` and
    ``accept_unconverged`` go to :meth:`Slew.solve`;
    the rest are :class:`Slew` fields.
    """
    solve_keys = ("guess", "check", "verbose", "ipopt", "max_iter", "max_time", "accept_unconverged")
    solve_opts = {k: options.pop(k) for k in solve_keys if k in options}
    return Slew(model, dtheta, T_f, **options).solve(**solve_opts)
