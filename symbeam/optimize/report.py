"""An optimised slew next to the paper's sine torque for the same slew, both verified: the
summary, the CLI's JSON and the figure."""

from __future__ import annotations

import dataclasses
import math

from ..drive import SineTorque
from .measures import sine_tau0
from .solution import SlewSolution
from .verify import Verification, verify_torque


@dataclasses.dataclass(frozen=True)
class SlewReport:
    """An optimised slew next to the paper's sine torque with the same slew, both verified."""

    solution: SlewSolution
    optimised: Verification
    baseline: Verification
    baseline_tau0: float

    @property
    def residual_amplitude(self) -> float:
        return self.optimised.residual_amplitude

    @property
    def baseline_residual_amplitude(self) -> float:
        return self.baseline.residual_amplitude

    @property
    def reduction(self) -> float:
        """Baseline residual amplitude over the optimised one."""
        a = self.residual_amplitude
        return self.baseline_residual_amplitude / a if a > 0 else math.inf

    def to_dict(self) -> dict:
        """The CLI's JSON: the verification simulation of the optimised torque, both residual
        amplitudes, and IPOPT's statistics."""
        sim = self.optimised.simulation
        st = self.solution.stats
        p = self.solution.problem
        return {"t": sim.t.tolist(), "tau": sim["torque"].tolist(), "theta": sim["theta"].tolist(),
                "tip_uy": sim["tip_uy"].tolist(),
                "residual_amplitude": self.residual_amplitude,
                "baseline_residual_amplitude": self.baseline_residual_amplitude,
                "status": st["status"], "iterations": st["iterations"],
                "solve_s": st["solve_s"], "build_s": st["build_s"],
                "reduction": self.reduction, "baseline_tau0": self.baseline_tau0,
                "control": {"profile": p.profile, "intervals": p.intervals,
                            "edges": self.solution.torque.edges.tolist(),
                            "values": self.solution.torque.values.tolist()},
                "dtheta": p.dtheta, "T_f": p.T_f, "tau_max": p.tau_max, "rate_max": p.rate_max,
                "objective": p.objective, "window": [p.T_f, p.T_f + self.optimised.after],
                "final_angle": self.optimised.final_angle,
                "baseline_final_angle": self.baseline.final_angle,
                "vibration_energy": self.optimised.vibration_energy,
                "baseline_vibration_energy": self.baseline.vibration_energy,
                "predicted_vibration_energy": st["vibration_energy"],
                "effort": st["effort"], "baseline_effort": self.baseline_tau0**2 * p.T_f / 2,
                "basis": p.model.basis.name, "dofs": p.model.dofs,
                "optimiser_model": p.optimiser_model.basis.describe(),
                "optimiser_dofs": p.optimiser_model.dofs, "scheme": p.scheme.describe(),
                "smoothing": p.smoothing}

    def summary(self) -> str:
        st, p = self.solution.stats, self.solution.problem
        return "\n".join([
            p.describe(),
            f"IPOPT: {st['status']}, {st['iterations']} iterations, {st['solve_s']:.1f} s "
            f"(build {st['build_s']:.1f} s, guess {st['guess_s']:.1f} s, {st['variables']} variables; "
            f"optimiser's model: {p.optimiser_model.dofs} DOFs, verified on {p.model.dofs} DOFs)",
            f"effort int tau^2 dt: optimised {st['effort']:.4g}, sine {self.baseline_tau0**2 * p.T_f / 2:.4g} "
            "N^2 m^2 s",
            f"verification (IDAS, {self.optimised.after:g} s after T_f): final angle optimised "
            f"{self.optimised.final_angle:.6f} rad, sine {self.baseline.final_angle:.6f} rad",
            f"residual tip u_y amplitude: optimised {self.residual_amplitude:.3e} m, sine "
            f"(tau0 = {self.baseline_tau0:.4g} N m) {self.baseline_residual_amplitude:.3e} m, "
            f"reduction {self.reduction:.0f}x",
        ])

    def plot(self, path=None):
        """Torque, hub angle and tip ``u_y`` of the optimised and the sine torque; the last
        panel zooms on the residual vibration after ``T_f``."""
        import matplotlib.pyplot as plt

        from ..plotting import save_figure
        T_f = self.solution.problem.T_f
        fig, axes = plt.subplots(4, 1, figsize=(7.5, 9.5))
        for v, style in ((self.baseline, dict(color="0.5", lw=1.2, ls="--")),
                         (self.optimised, dict(color="C0", lw=1.3))):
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
        for ax in axes[:3]:
            ax.axvline(T_f, color="k", lw=0.6, alpha=0.5)
        axes[-1].set_xlabel("t (s)")
        axes[0].set_title(f"rest-to-rest slew {self.solution.problem.dtheta:.4g} rad in {T_f:g} s "
                          f"(IDAS verification)", fontsize=10)
        return save_figure(fig, path, dpi=120)


def compare(solution: SlewSolution, after: float = 10.0, dt: float = 0.01, baseline_tau0: float | None = None,
            **kwargs) -> SlewReport:
    """Verify an optimised slew and the paper's sine torque ``tau0 sin(2 pi t/T_f)`` for the
    same slew (``tau0 = 2 pi J dtheta / T_f^2`` unless given) in the same way."""
    p = solution.problem
    tau0 = sine_tau0(p.model, p.dtheta, p.T_f) if baseline_tau0 is None else float(baseline_tau0)
    opt = solution.verify(after, dt, **kwargs)
    base = verify_torque(p.model, SineTorque(tau0, p.T_f), p.T_f, after, dt, label="sine", **kwargs)
    return SlewReport(solution=solution, optimised=opt, baseline=base, baseline_tau0=tau0)

