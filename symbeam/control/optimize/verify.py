"""The verification of a torque on the full model: a simulation on a fine grid (Radau IIA on the
model compiled to C, IDAS on the virtual machine) and the residual vibration after the manoeuvre."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ...errors import finite_number
from ...model.hub_beam import HubBeamModel
from ...simulation.result import SimulationResult
from ...simulation.simulate import simulate
from .correction import integrator
from .measures import vibration_energy


@dataclasses.dataclass(frozen=True)
class Verification:
    """A simulation of a torque on a fine grid and the residual vibration after ``T_f``.

    Attributes
    ----------
    simulation : SimulationResult
        From ``t = 0`` to ``T_f + after`` on a fine grid.
    residual_amplitude : float
        ``(max - min)/2`` of the tip ``u_y`` over ``[T_f, T_f + after]`` (m); of several beams,
        the largest of their tips'.
    final_angle : float
        Hub angle at ``T_f`` (rad).
    vibration_energy : float
        ``E_vib`` at ``T_f`` from the simulation (J).
    """

    label: str
    simulation: SimulationResult
    T_f: float
    after: float
    residual_amplitude: float
    final_angle: float
    final_rate: float
    vibration_energy: float
    simulate_s: float


def verify_torque(model: HubBeamModel, drive, T_f: float, after: float = 10.0, dt: float = 0.01,
                  rtol: float | None = None, atol: float | None = None, label: str = "",
                  compiled: bool = False) -> Verification:
    """Simulate ``drive`` on ``[0, T_f + after]`` (step ``dt``, ``T_f`` on the grid) and measure
    the residual tip vibration after ``T_f`` (the largest amplitude of a tip's ``u_y``, of a 3-D
    model's ``u_z`` too). The integrator is the corrections'
    (:data:`~symbeam.control.optimize.correction.INTEGRATORS`): Radau IIA on the model compiled to
    C (``compiled``), IDAS on the virtual machine; ``rtol``, ``atol`` default to its tolerances."""
    finite_number(after, "after")
    finite_number(dt, "dt")
    n1, n2 = max(1, round(T_f / dt)), max(1, round(after / dt))
    grid = np.concatenate([np.linspace(0.0, T_f, n1 + 1), T_f + np.linspace(0.0, after, n2 + 1)[1:]])
    start = time.perf_counter()
    solver, rtol, atol = integrator(compiled, rtol, atol)
    res = simulate(model, drive, t=grid, solver=solver, rtol=rtol, atol=atol, progress=False,
                   label=label or None, compiled=compiled)
    elapsed = time.perf_counter() - start
    i_f = n1
    E = float(vibration_energy(model)(res.q[i_f], res.qd[i_f]))
    return Verification(label=label, simulation=res, T_f=T_f, after=after,
                        residual_amplitude=residual_amplitude(model, res, T_f, after),
                        final_angle=float(res["theta"][i_f]), final_rate=float(res["omega"][i_f]),
                        vibration_energy=E, simulate_s=elapsed)


def residual_after(model: HubBeamModel, drive, q, qd, T_f: float, after: float = 10.0, dt: float = 0.01,
                   rtol: float | None = None, atol: float | None = None, label: str = "",
                   compiled: bool = False) -> float:
    """The residual amplitude :func:`verify_torque` measures, from the state ``q, qd`` the model
    reaches at ``T_f`` under ``drive`` (by the same integrator at the same tolerances: the
    corrections' response, :func:`~symbeam.control.optimize.correction.respond`): only
    ``[T_f, T_f + after]`` is simulated, on the same output times."""
    finite_number(after, "after")
    finite_number(dt, "dt")
    grid = T_f + np.linspace(0.0, after, max(1, round(after / dt)) + 1)
    solver, rtol, atol = integrator(compiled, rtol, atol)
    res = simulate(model, drive, t=grid, solver=solver, rtol=rtol, atol=atol, q0=q, qd0=qd,
                   progress=False, label=label or None, compiled=compiled)
    return residual_amplitude(model, res, T_f, after)


def residual_amplitude(model: HubBeamModel, res: SimulationResult, T_f: float, after: float) -> float:
    """The largest amplitude ``(max - min)/2`` of a tip's ``u_y`` (a 3-D model's ``u_z`` too) in
    ``res`` over ``[T_f, T_f + after]`` (m)."""
    k = len(model.structure.mounts)
    planes = ("tip_uy", "tip_uz") if model.dims == 3 else ("tip_uy",)     # a 3-D model's flap as well
    tips = [f"{c}[{i + 1}]" for c in planes for i in range(k)] if k > 1 else list(planes)
    return max(res.amplitude(c, T_f, T_f + after) for c in tips)
