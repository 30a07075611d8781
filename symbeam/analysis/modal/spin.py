"""The equations of one model about steady spin, as CasADi Functions (built once a model).

About the constant hub rate ``theta' = Omega`` the deformation coordinates ``y = (A, B)`` obey
the rows ``1..n`` of the derived equations, ``R(y, y', y''; Omega) = 0``:
:func:`spin_functions` gives ``R`` at rest relative to the hub and its forward derivatives,
from which :mod:`~symbeam.analysis.modal.steady` solves the relative equilibrium and
:mod:`~symbeam.analysis.modal.eigen` forms ``M``, ``G`` and ``K``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import weakref

import casadi as ca
import numpy as np

from ...errors import bad_value
from ...simulation.checks import spin_limit
from ...model.hub_beam import HubBeamModel

#: Largest number of deformation coordinates whose dense eigenproblem runs on one BLAS thread.
SINGLE_THREAD_MAX = 600


def blas_threads(n: int):
    """One BLAS thread for small dense problems (with ``threadpoolctl``, if installed).

    OpenBLAS's threads make an eigenproblem of a few hundred unknowns slower, and on a
    loaded machine up to a hundred times slower (spinning threads competing for cores).
    """
    if n > SINGLE_THREAD_MAX:
        return contextlib.nullcontext()
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(1, user_api="blas")


@dataclasses.dataclass(frozen=True)
class SpinFunctions:
    """Residual of the deformation rows at steady spin and its forward derivative, of one model.

    ``tangent(y, Omega, s)`` is the directional derivative of ``R`` at ``(y, 0, 0)`` along the
    seed ``s = (dy, dy', dy'')`` (forward-mode AD); evaluated on the unit seeds (``map``) it
    gives the columns of ``[K | G | M]``. Cheaper to build than a symbolic Jacobian, and the
    same numbers: AD is exact.
    """

    residual: ca.Function        # (y, Omega) -> R(y, 0, 0)
    stiffness: ca.Function       # (y, Omega, I_n) -> dR/dy, columns by a map over the seeds
    tangent: ca.Function         # (y, Omega, I_3n) -> [K | G | M]
    torque: ca.Function          # (y, Omega) -> hub torque at the relative equilibrium
    n: int

    def K(self, y, W) -> np.ndarray:
        return np.array(self.stiffness(y, W, np.eye(self.n)))

    def MGK(self, y, W) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        J = np.array(self.tangent(y, W, np.eye(3 * self.n)))
        n = self.n
        return J[:, 2 * n:], J[:, n:2 * n], J[:, :n]


_FUNCTIONS: "weakref.WeakKeyDictionary[HubBeamModel, SpinFunctions]" = weakref.WeakKeyDictionary()


def spin_functions(model: HubBeamModel) -> SpinFunctions:
    """The :class:`SpinFunctions` of ``model``, derived on the first call and kept as long as
    the model lives."""
    if not isinstance(model, HubBeamModel):
        raise bad_value("model", model, "a symbeam HubBeamModel")
    fns = _FUNCTIONS.get(model)
    if fns is not None:
        return fns
    eom, m = model.eom, model.n - 1
    y, yd, ydd = ca.SX.sym("y", m), ca.SX.sym("yd", m), ca.SX.sym("ydd", m)
    W = ca.SX.sym("Omega")
    u = ca.SX.zeros(eom.u.numel())
    res = eom.residual(ca.vertcat(0, y), ca.vertcat(W, yd), ca.vertcat(0, ydd), u)
    R = res[1:]
    rates = ca.vertcat(yd, ydd)
    at_rest = lambda e: ca.substitute(e, rates, ca.SX.zeros(2 * m))
    seed = ca.SX.sym("seed", 3 * m)
    dR = at_rest(ca.jtimes(R, ca.vertcat(y, rates), seed))
    tangent = ca.Function("tangent", [y, W, seed], [dR], ["y", "Omega", "seed"], ["dR"])
    seed_y = ca.SX.sym("seed_y", m)
    dRy = ca.substitute(dR, seed, ca.vertcat(seed_y, ca.SX.zeros(2 * m)))
    stiffness = ca.Function("stiffness", [y, W, seed_y], [dRy], ["y", "Omega", "seed"], ["dR"])
    fns = SpinFunctions(
        residual=ca.Function("steady", [y, W], [at_rest(R)], ["y", "Omega"], ["r"]),
        stiffness=stiffness.map(m, "serial"), tangent=tangent.map(3 * m, "serial"),
        torque=ca.Function("hub_torque", [y, W], [at_rest(res[0])], ["y", "Omega"], ["tau"]), n=m)
    _FUNCTIONS[model] = fns
    return fns


def spin_rate(model: HubBeamModel, Omega, gamma) -> float:
    """The spin rate (rad/s) from exactly one of ``Omega`` (rad/s) or the dimensionless
    ``gamma = Omega / omega_ref`` of ``model``'s beam; ``ValueError`` otherwise."""
    if (Omega is None) == (gamma is None):
        raise bad_value("Omega/gamma", (Omega, gamma), "exactly one of Omega (rad/s) or gamma (dimensionless)")
    name, value = ("Omega", Omega) if Omega is not None else ("gamma", gamma)
    if not (isinstance(value, (int, float, np.number)) and math.isfinite(value)):
        raise bad_value(name, value, "a finite number")
    W = float(Omega) if Omega is not None else float(gamma) * model.beam.omega_ref
    top = min(spin_limit(b) for b in model.structure.beams)     # as a simulation's drive is held
    if abs(W) > top:
        scale = 1.0 if Omega is not None else model.beam.omega_ref
        raise bad_value(name, value, f"|{name}| <= {top / scale:.4g}{' rad/s' if Omega is not None else ''} (the "
                        "tip's speed at most the bar's wave speed sqrt(E / rho), where the root's centrifugal "
                        "strain reaches 1/2)")
    return W
