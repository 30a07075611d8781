"""The verification of a torque on the full model (an independent IDAS simulation on a fine
grid, the residual vibration after the manoeuvre) and the optimiser's solution it verifies."""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING

import numpy as np

from ..errors import finite_number
from ..model import HubBeamModel
from ..result import SimulationResult
from ..simulate import simulate
from .measures import vibration_energy
from .profile import TorqueProfile

if TYPE_CHECKING:
    from .problem import Slew


@dataclasses.dataclass(frozen=True)
class Verification:
    """An independent IDAS simulation of a torque and the residual vibration after ``T_f``.

    Attributes
    ----------
    simulation : SimulationResult
        From ``t = 0`` to ``T_f + after`` on a fine grid.
    residual_amplitude : float
        ``(max - min)/2`` of the tip ``u_y`` over ``[T_f, T_f + after]`` (m).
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
                  rtol: float = 1e-7, atol: float = 1e-9, label: str = "") -> Verification:
    """Simulate ``drive`` with IDAS on ``[0, T_f + after]`` (step ``dt``, ``T_f`` on the grid)
    and measure the residual tip vibration after ``T_f``."""
    finite_number(after, "after")
    finite_number(dt, "dt")
    n1, n2 = max(1, round(T_f / dt)), max(1, round(after / dt))
    grid = np.concatenate([np.linspace(0.0, T_f, n1 + 1), T_f + np.linspace(0.0, after, n2 + 1)[1:]])
    start = time.perf_counter()
    res = simulate(model, drive, t=grid, solver="idas", rtol=rtol, atol=atol, progress=False,
                   label=label or None)
    elapsed = time.perf_counter() - start
    i_f = n1
    E = float(vibration_energy(model)(res.q[i_f], res.qd[i_f]))
    return Verification(label=label, simulation=res, T_f=T_f, after=after,
                        residual_amplitude=res.amplitude("tip_uy", T_f, T_f + after),
                        final_angle=float(res["theta"][i_f]), final_rate=float(res["omega"][i_f]),
                        vibration_energy=E, simulate_s=elapsed)


@dataclasses.dataclass(frozen=True)
class SlewSolution:
    """The optimised torque, the optimiser's trajectory (on its collocation grid) and IPOPT's
    statistics (``status``, ``success``, ``iterations``, ``solve_s``, ``build_s``, ``objective``,
    ``effort``, ``vibration_energy``: the optimiser's own prediction at ``T_f``)."""

    problem: Slew
    torque: TorqueProfile
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    channels: dict
    stats: dict

    def __getitem__(self, name: str) -> np.ndarray:
        return self.t if name == "t" else self.channels[name]

    def verify(self, after: float = 10.0, dt: float = 0.01, **kwargs) -> Verification:
        """Re-simulate the optimised torque with IDAS (see :func:`verify_torque`)."""
        return verify_torque(self.problem.model, self.torque.drive(), self.problem.T_f, after, dt,
                             label="optimised", **kwargs)
