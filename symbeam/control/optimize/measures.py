"""What a slew is measured by: the rigid inertia about the hub axis, the paper's sine torque
for a slew, and the residual vibration energy."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ...model.hub_beam import HubBeamModel


def vibration_energy(model: HubBeamModel, parametric: bool = False) -> ca.Function:
    """``(q, qd) -> E_vib``: strain energy plus kinetic energy relative to the rigid rotation
    with the same angular momentum, ``V + T - H^2 / (2 M_00)``. ``parametric``: a third input
    ``p``, the model's parameters (:attr:`HubBeamModel.parameter_names`; empty for a model with
    its numbers baked in)."""
    e = model.symbolic if parametric else model.energies
    H = ca.gradient(e.T, e.qd)[0]
    M00 = ca.jacobian(H, e.qd)[0, 0]
    ins, names = [e.q, e.qd], ["q", "qd"]
    if parametric:
        ins, names = ins + [e.p], names + ["p"]
    return ca.Function("vibration_energy", ins, [e.V + e.T - H**2 / (2 * M00)], names, ["E_vib"])


def rigid_inertia(model: HubBeamModel) -> float:
    """Rotary inertia ``J_h + rho S ((a+L)^3 - a^3)/3`` of the undeformed system (kg m^2)."""
    z = np.zeros(model.n)
    return float(model.eom.mass_matrix(z, z)[0, 0])


def sine_tau0(model: HubBeamModel, dtheta: float, T_f: float) -> float:
    """Amplitude of the paper's sine torque ``tau0 sin(2 pi t / T_f)`` that slews a rigid
    system by ``dtheta``: ``tau0 = 2 pi J dtheta / T_f^2``."""
    return 2 * math.pi * rigid_inertia(model) * dtheta / T_f**2
