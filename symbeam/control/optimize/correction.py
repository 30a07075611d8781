"""The correction of the optimiser's reduced model by the model the torque is for.

A reduced model (a few modes, :class:`~symbeam.control.optimize.Reduction`) is a small, well-conditioned
NLP, but it is not the given model: its kinematics may be another model of the hierarchy (the
first-order reduction of an exact model) and it leaves out the higher modes. Along the given
model's own response to a torque, ``x(t)``, the reduced equations do not hold; what they miss,

.. math:: D(t) = R_r\\bigl(P q(t), P q'(t), P q''(t), \\tau(t)\\bigr),

(``R_r`` the reduced residual, ``P`` the least-squares projection onto the reduced coordinates,
:meth:`~symbeam.control.optimize.Reduction.projector`) is the generalised force that makes the projected
response a solution of the reduced model. The optimiser then solves the reduced model with
``R_r = D`` at its collocation points: for the torque it was computed from, its trajectory is
the given model's, projected. Repeated (the corrections of the next pass from the new torque's
response), the torque converges to one whose response by the given model ends at rest in the
reduced coordinates; the given model's equations are never collocated, only simulated (IDAS),
so its size and stiffness do not enter the NLP.
"""

from __future__ import annotations

import time

import numpy as np

from ...simulation.simulate import simulate
from .measures import vibration_energy
from .profile import TorqueProfile

#: Tolerances of the given model's simulations that compute the corrections.
CORRECTION_RTOL, CORRECTION_ATOL = 1e-7, 1e-9


class Corrector:
    """Computes the corrections of a slew ``p``'s transcription from the given model's response
    to a torque, for every copy of the dynamics (:meth:`Slew.copies <symbeam.control.optimize.Slew.copies>`)."""

    def __init__(self, p, copies: np.ndarray):
        self.p = p
        self.models = p.copy_models()
        self.reduced = p.optimiser_model
        self.P = p.reduction.projector(p.model)
        self.copies = copies
        self.residual = self.reduced.equations.residual
        self.full_energy = vibration_energy(p.model, parametric=True)
        self.reduced_energy = vibration_energy(self.reduced, parametric=True)

    def __call__(self, profile: TorqueProfile) -> dict:
        """``D`` (the NLP's parameters, copy by copy) for the torque ``profile``, with each copy's
        vibration energy at its end by the given model (``model_energy``, J) and in the reduced
        coordinates (``modal_energy``: the part the optimiser sees), and the time simulated."""
        start = time.perf_counter()
        p = self.p
        T = profile.T_f
        points = p.scheme.point_times(T, p.intervals)
        grid = np.unique(np.r_[0.0, points, T])
        at = np.searchsorted(grid, points)
        tau = profile(points)
        D, model_energy, modal_energy = [], [], []
        for model, pm in zip(self.models, self.copies):
            res = simulate(model, profile.drive(), t=grid, rtol=CORRECTION_RTOL, atol=CORRECTION_ATOL,
                           progress=False)
            q, qd, qdd = (np.asarray(v) @ self.P.T for v in (res.q, res.qd, res.qdd))
            R = self.residual.map(len(points))(q[at].T, qd[at].T, qdd[at].T, tau[None, :], pm)
            D.append(np.array(R).ravel(order="F"))
            model_energy.append(float(self.full_energy(res.q[-1], res.qd[-1], model.parameter_values)))
            modal_energy.append(float(self.reduced_energy(q[-1], qd[-1], pm)))
        return {"D": np.concatenate(D), "model_energy": np.array(model_energy),
                "modal_energy": np.array(modal_energy), "simulate_s": time.perf_counter() - start}
