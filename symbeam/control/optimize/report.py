"""An optimised slew next to its baselines, every one verified alike on the same model: the
paper's sine torque and the ZV, ZVD and EI input-shaped commands for the same slew
(:mod:`~symbeam.control.optimize.shaping`); the summary, the CLI's JSON and the figure."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ...drive import SineTorque
from ...analysis.linear import linearize
from .measures import rigid_inertia, sine_tau0
from .reduction import EXACT_REDUCED
from .shaping import SHAPERS, shaped_slew, shaper
from .solution import SlewSolution
from .verify import Verification, verify_torque

BASELINES = ("sine",) + SHAPERS
#: An optimum whose residual is not this many times below the sine torque's is explained
#: (:meth:`SlewReport.limits`).
POOR = 10.0
#: A manoeuvre time within this factor of the rigid minimum time for ``tau_max`` is named as
#: what limits the optimum (and ``--min-time`` suggested).
NEAR_MINIMUM_TIME = 1.3
#: A torque bound active over more than this share of the slew is named as a limit.
BOUND_SHARE = 0.3


@dataclasses.dataclass(frozen=True)
class Baseline:
    """A baseline command for the slew: its verification (``None`` when it cannot make the slew
    within the bounds: ``reason`` says why), its peak torque (N m) and its design."""

    name: str
    verification: Verification | None
    peak_torque: float
    design: dict
    reason: str = ""

    @property
    def residual_amplitude(self) -> float:
        return self.verification.residual_amplitude if self.verification is not None else math.nan

    def to_dict(self) -> dict:
        v = self.verification
        out = {"residual_amplitude": self.residual_amplitude if v is not None else None,
               "peak_torque": self.peak_torque, "design": self.design}
        if v is None:
            return dict(out, reason=self.reason)
        sim = v.simulation
        return dict(out, final_angle=v.final_angle, vibration_energy=v.vibration_energy, t=sim.t.tolist(),
                    tau=sim["torque"].tolist(), tip_uy=sim["tip_uy"].tolist())


def baselines(model, dtheta: float, T_f: float, tau_max: float | None, after: float = 10.0, dt: float = 0.01,
              names=BASELINES, baseline_tau0: float | None = None, shaped_modes: int = 3,
              **kwargs) -> dict[str, Baseline]:
    """The baselines ``names`` for a slew of ``model`` by ``dtheta`` in ``T_f``, verified like the
    optimum: the sine torque ``tau0 sin(2 pi t / T_f)`` with ``tau0 = 2 pi J dtheta / T_f^2``
    (unless given), and the shapers designed for ``model``'s first ``shaped_modes`` free-hub
    modes at rest (:func:`symbeam.analysis.linear.linearize`: their frequencies and damping ratios; one
    shaper a mode, convolved), on a bang-bang command."""
    out = {}
    J = rigid_inertia(model)
    if any(n in SHAPERS for n in names):
        omega, zeta = (v[:shaped_modes] for v in linearize(model).modes())
        zeta = np.clip(zeta, 0.0, None)
    for name in names:
        if name == "sine":
            tau0 = sine_tau0(model, dtheta, T_f) if baseline_tau0 is None else float(baseline_tau0)
            v = verify_torque(model, SineTorque(tau0, T_f), T_f, after, dt, label="sine", **kwargs)
            out[name] = Baseline(name, v, abs(tau0), {"tau0": tau0})
            continue
        s = shaper(name, omega, zeta)
        design = dict(s.to_dict(), omega=omega.tolist(), zeta=zeta.tolist(), base="bang-bang",
                      base_duration=T_f - s.duration)
        try:
            drive, peak = shaped_slew(s, J, dtheta, T_f)
        except ValueError as err:
            out[name] = Baseline(name, None, math.nan, design, reason=str(err))
            continue
        if tau_max is not None and peak > tau_max * (1 + 1e-9):
            out[name] = Baseline(name, None, peak, design, reason=f"its peak torque {peak:.4g} N m exceeds "
                                 f"tau_max = {tau_max:g} N m in T_f = {T_f:g} s")
            continue
        v = verify_torque(model, drive, T_f, after, dt, label=name, **kwargs)
        out[name] = Baseline(name, v, peak, design)
    return out


@dataclasses.dataclass(frozen=True)
class SlewReport:
    """An optimised slew next to its baselines (:data:`BASELINES`), all verified."""

    solution: SlewSolution
    optimised: Verification
    baselines: dict

    @property
    def baseline(self) -> Verification:
        """The sine torque's verification."""
        return self.baselines["sine"].verification

    @property
    def baseline_tau0(self) -> float:
        return self.baselines["sine"].design["tau0"]

    @property
    def residual_amplitude(self) -> float:
        return self.optimised.residual_amplitude

    @property
    def baseline_residual_amplitude(self) -> float:
        return self.baseline.residual_amplitude

    @property
    def reduction(self) -> float:
        """The sine torque's residual amplitude over the optimised one's."""
        a = self.residual_amplitude
        return self.baseline_residual_amplitude / a if a > 0 else math.inf

    def limits(self) -> dict | None:
        """Why the optimum is poor, when its residual is not :data:`POOR` times below the sine
        torque's (else ``None``): the manoeuvre time against the rigid minimum time for
        ``tau_max`` (``2 sqrt(|dtheta| J / tau_max)``, bang-bang, ``J`` the rigid inertia), the
        share of the slew with the torque at its bound, how the corrections' passes ended, and
        in ``why`` what of these limits it (``suggest``: ``--min-time`` where the time does)."""
        if not self.reduction < POOR:
            return None
        sol, p = self.solution, self.solution.problem
        passes = sol.stats.get("passes", [])
        out = {"reduction": self.reduction, "poor_below": POOR, "passes": len(passes) or 1,
               "stopped": next((r["stopped"] for r in reversed(passes) if r.get("stopped")), None),
               "rigid_minimum_time": None, "time_over_rigid_minimum": None, "torque_bound_share": None,
               "why": [], "suggest": None}
        if p.tau_max is not None:
            t_min = 2 * math.sqrt(abs(p.dtheta) * rigid_inertia(p.model) / p.tau_max)
            t = np.linspace(0.0, sol.T_f, 2001)
            share = float(np.mean(np.abs(sol.torque(t)) >= 0.99 * p.tau_max))
            out.update(rigid_minimum_time=t_min, time_over_rigid_minimum=sol.T_f / t_min, torque_bound_share=share)
            if sol.T_f < NEAR_MINIMUM_TIME * t_min:
                out["why"].append(f"the time {sol.T_f:.4g} s is only {100 * (sol.T_f / t_min - 1):.0f} % above the "
                                  f"rigid minimum time {t_min:.4g} s for tau_max = {p.tau_max:g} N m")
                out["suggest"] = "--min-time"
            if share > BOUND_SHARE:
                out["why"].append(f"the torque is at its bound over {100 * share:.0f} % of the slew")
        if out["stopped"]:
            out["why"].append(f"the corrections' passes ended: {out['stopped']} ({out['passes']} passes)")
        if not out["why"]:
            out["why"].append(f"the optimiser's {p.reduction.transverse_modes}-mode reduction sees too little of "
                              "the model's vibration (try --modes 5)" if p.reduction is not None
                              else "the optimum found leaves this much")
        return out

    def to_dict(self) -> dict:
        """The CLI's JSON: the verification simulation of the optimised torque, the residual
        amplitudes, IPOPT's statistics and the baselines (``baselines``: one entry a baseline
        with ``residual_amplitude``, ``peak_torque``, its design and history ``t``, ``tau``).
        Several beams: ``tip_uy`` is the first beam's, ``beam_tip_uy`` every beam's."""
        sim = self.optimised.simulation
        st = self.solution.stats
        p = self.solution.problem
        return {"t": sim.t.tolist(), "tau": sim["torque"].tolist(), "theta": sim["theta"].tolist(),
                "tip_uy": sim["tip_uy"].tolist(),
                "residual_amplitude": self.residual_amplitude,
                "peak_torque": float(abs(self.solution.torque.values).max()),
                "baseline_residual_amplitude": self.baseline_residual_amplitude,
                "status": st["status"], "iterations": st["iterations"],
                "solve_s": st["solve_s"], "build_s": st["build_s"], "simulate_s": st["simulate_s"],
                "passes": st.get("passes", []), "probes": st.get("probes", []),
                "reduction": self.reduction if math.isfinite(self.reduction) else None,
                "limits": self.limits(), "baseline_tau0": self.baseline_tau0,
                "control": {"profile": p.profile, "intervals": p.intervals,
                            "edges": self.solution.torque.edges.tolist(),
                            "values": self.solution.torque.values.tolist()},
                "dtheta": p.dtheta, "T_f": self.solution.T_f, "tau_max": p.tau_max, "rate_max": p.rate_max,
                "objective": p.objective, "window": [self.solution.T_f, self.solution.T_f + self.optimised.after],
                "final_angle": self.optimised.final_angle,
                "baseline_final_angle": self.baseline.final_angle,
                "vibration_energy": self.optimised.vibration_energy,
                "baseline_vibration_energy": self.baseline.vibration_energy,
                "predicted_vibration_energy": st.get("model_vibration_energy", st["vibration_energy"]),
                "effort": st["effort"], "baseline_effort": self.baseline_tau0**2 * p.T_f / 2,
                "basis": p.model.basis.name, "dofs": p.model.dofs, "model": p.model.coupling,
                "beams": len(p.model.structure.mounts),
                **({"beam_tip_uy": [sim[f"tip_uy[{k + 1}]"].tolist() for k in range(len(p.model.structure.mounts))]}
                   if len(p.model.structure.mounts) > 1 else {}),
                "optimiser_model": "; ".join(m.basis.describe() for m in p.optimiser_model.structure.mounts),
                "optimiser_dofs": p.optimiser_model.dofs, "optimiser_coupling": p.optimiser_model.coupling,
                "kinematics": st.get("kinematics") or None, "scheme": p.scheme.describe(),
                "smoothing": p.smoothing,
                "baselines": {k: b.to_dict() for k, b in self.baselines.items()}}

    def summary(self) -> str:
        st, p = self.solution.stats, self.solution.problem
        lines = [
            p.describe(),
            f"IPOPT: {st['status']}, {st['iterations']} iterations in {len(st.get('passes', [])) or 1} pass(es), "
            f"{st['solve_s']:.1f} s (build {st['build_s']:.1f} s, guess {st['guess_s']:.1f} s, the model's "
            f"simulations {st['simulate_s']:.1f} s; {st['variables']} variables; optimiser's model: "
            f"{p.optimiser_model.dofs} DOFs, verified on {p.model.dofs} DOFs)"
            + (lambda k: f"; the reduction's kinematics: {k['chosen']} (the model's vibration energy after the "
               "better of each one's first two passes: "
               + ", ".join(f"{name} {k[name]:.3g} J" for name in EXACT_REDUCED if name in k)
               + f"; {k['seconds']:.1f} s)" if k else "")(st.get("kinematics")),
            (f"minimum time: {self.solution.T_f:.6g} s ({len(st['probes'])} times tried; the reduction's own "
             f"estimate {st['estimate_T_f']:.6g} s; vibration bound {st['vibration_bound']:.3g} J)"
             if "probes" in st else f"manoeuvre time {self.solution.T_f:.6g} s") + f"; effort int tau^2 dt: optimised {st['effort']:.4g}, "
            f"sine {self.baseline_tau0**2 * p.T_f / 2:.4g} N^2 m^2 s",
            f"verification ({self.optimised.simulation.meta['solver']}, {self.optimised.after:g} s after T_f): "
            f"final angle optimised "
            f"{self.optimised.final_angle:.6f} rad, sine {self.baseline.final_angle:.6f} rad",
            f"residual tip {'u_y, u_z' if p.model.dims == 3 else 'u_y'} amplitude: optimised {self.residual_amplitude:.3e} m, sine "
            f"(tau0 = {self.baseline_tau0:.4g} N m) {self.baseline_residual_amplitude:.3e} m, "
            f"reduction {self.reduction:.0f}x"]
        if (why := self.limits()) is not None:
            lines.append(f"the optimum is poor (less than {POOR:g}x below the sine): " + "; ".join(why["why"])
                         + (f"; try {why['suggest']}" if why["suggest"] else ""))
        for name, b in self.baselines.items():
            if name != "sine":
                lines.append(f"  {name.upper():4s} shaper: " + (
                    f"residual {b.residual_amplitude:.3e} m, peak torque {b.peak_torque:.4g} N m"
                    if b.verification is not None else f"not feasible: {b.reason}"))
        return "\n".join(lines)

    def plot(self, path=None):
        """Torque, hub angle and tip ``u_y`` of the optimised torque and the baselines; the last
        panel zooms on the residual vibration after ``T_f``."""
        import matplotlib.pyplot as plt

        from ...simulation.plotting import save_figure
        T_f = self.solution.T_f
        fig, axes = plt.subplots(4, 1, figsize=(7.5, 10))
        styles = {"sine": dict(color="0.5", lw=1.1, ls="--"), "zv": dict(color="C2", lw=0.9),
                  "zvd": dict(color="C3", lw=0.9), "ei": dict(color="C4", lw=0.9)}
        shown = [(b.verification, styles.get(k, {})) for k, b in self.baselines.items() if b.verification is not None]
        for v, style in shown + [(self.optimised, dict(color="C0", lw=1.4))]:
            r = v.simulation
            name = f"{v.label}: residual {v.residual_amplitude:.2e} m"
            axes[0].plot(r.t, r["torque"], label=v.label, **style)
            axes[1].plot(r.t, r["theta"], label=v.label, **style)
            axes[2].plot(r.t, r["tip_uy"], label=name, **style)
            m = r.window(T_f, T_f + v.after)
            axes[3].plot(r.t[m], r["tip_uy"][m] * 1e3, label=name, **style)
        axes[0].plot(self.solution.t, self.solution["torque"], ".", ms=2, color="C1",
                     label="optimiser's collocation points")
        for ax, ylab in zip(axes, (r"hub torque $\tau$ (N m)", r"hub angle $\theta$ (rad)",
                                   r"tip $u_y$ (m)", r"tip $u_y$ after $T_f$ (mm)")):
            ax.set_ylabel(ylab)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        axes[3].set_yscale("symlog", linthresh=1e-2)
        for ax in axes[:3]:
            ax.axvline(T_f, color="k", lw=0.6, alpha=0.5)
        axes[-1].set_xlabel("t (s)")
        axes[0].set_title(f"rest-to-rest slew {self.solution.problem.dtheta:.4g} rad in {T_f:.4g} s "
                          f"({self.optimised.simulation.meta['solver']} verification)", fontsize=10)
        return save_figure(fig, path, dpi=120)


def compare(solution: SlewSolution, after: float = 10.0, dt: float = 0.01, baseline_tau0: float | None = None,
            names=BASELINES, shaped_modes: int | None = None, **kwargs) -> SlewReport:
    """Verify an optimised slew and its baselines ``names`` (see :func:`baselines`; the sine
    always) on the problem's model, for the same slew in the optimum's manoeuvre time; the
    shapers for as many modes as the optimiser's reduction has (``shaped_modes``; its modes of
    every beam)."""
    p = solution.problem
    if shaped_modes is None:           # as many as the reduction has: its modes of every beam
        shaped_modes = (p.reduction.transverse_modes if p.reduction is not None else 3) * len(p.model.structure.mounts)
    opt = solution.verify(after, dt, **kwargs)
    base = baselines(p.model, p.dtheta, solution.T_f, p.tau_max, after, dt,
                     tuple(dict.fromkeys(("sine",) + tuple(names))), baseline_tau0, shaped_modes, **kwargs)
    return SlewReport(solution=solution, optimised=opt, baselines=base)
