"""The optimiser's solution: the torque, its trajectory on the collocation grid, the statistics."""

from __future__ import annotations

import dataclasses

import numpy as np

from .profile import TorqueProfile
from .verify import Verification, verify_torque


@dataclasses.dataclass(frozen=True)
class SlewSolution:
    """The optimised torque, the optimiser's trajectory (on its collocation grid; of the first
    copy of a robust problem) and the statistics: ``status``, ``success``, ``iterations``
    (IPOPT's, all passes), ``solve_s``, ``build_s``, ``guess_s``, ``objective``, ``effort``,
    ``vibration_energy`` (the optimiser's own prediction at ``T_f``, J), ``T_f`` (the manoeuvre
    time, a result of a minimum-time problem), and with corrections (see
    :mod:`symbeam.control.optimize.correction`) ``passes`` (one dict a pass: IPOPT's status, iterations
    and time, the given model's vibration energy at ``T_f``, ``model_vibration_energy``, and the
    reduced coordinates' ``modal_vibration_energy``), ``model_vibration_energy`` of the torque
    returned and ``simulate_s``."""

    problem: object
    torque: TorqueProfile
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    channels: dict
    stats: dict

    def __getitem__(self, name: str) -> np.ndarray:
        return self.t if name == "t" else self.channels[name]

    @property
    def T_f(self) -> float:
        """The manoeuvre time (s)."""
        return self.torque.T_f

    def verify(self, after: float = 10.0, dt: float = 0.01, model=None, **kwargs) -> Verification:
        """Re-simulate the optimised torque on the problem's model (or ``model``, e.g. a
        copy with other parameters; see :func:`verify_torque`)."""
        return verify_torque(self.problem.model if model is None else model, self.torque.drive(), self.T_f,
                             after, dt, label="optimised", **kwargs)
