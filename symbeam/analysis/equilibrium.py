"""The static equilibrium of a structure under gravity: the sagged start of a run.

At rest (``q' = q'' = 0``) the equations of motion reduce to ``dV/dq = 0``: the strain energy
balances gravity's potential. With the hub held at the angle ``theta`` the deformation
coordinates ``y`` solve ``dV/dy (theta, y) = 0`` (:func:`static_equilibrium`), by Newton's method
on the sparse AD Jacobian (the tangent stiffness), the load (gravity's ``g``) raised in steps
that halve where Newton does not converge. Damping has no effect on it (its force vanishes at
rest). A run started there (``simulate(..., q0=q0)``) stays at rest until the drive moves the hub.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..errors import SymbeamError, bad_value
from ..model.hub_beam import HubBeamModel


def _functions(model: HubBeamModel):
    """``(y, theta, p) -> (dV/dy, d^2V/dy^2)`` of ``model``, built once a model."""
    key = "static_equilibrium"
    if key not in model.cache:
        eq = model.equations
        y, theta = ca.SX.sym("y", model.n - 1), ca.SX.sym("theta")
        p = ca.SX.sym("p", eq.p.numel() if eq.p is not None else 0)
        zero = ca.SX.zeros(model.n)
        r = eq.residual(ca.vertcat(theta, y), zero, zero, ca.SX.zeros(eq.u.numel()), p)[1:]
        model.cache[key] = ca.Function("static", [y, theta, p], [r, ca.jacobian(r, y)], ["y", "theta", "p"],
                                       ["r", "K"])
    return model.cache[key]


def static_equilibrium(model: HubBeamModel, theta: float = 0.0, tol: float = 1e-12, max_iter: int = 30,
                       max_halvings: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """``(q0, qd0)``: the structure at rest in static equilibrium under gravity, the hub at ``theta``.

    Parameters
    ----------
    model : HubBeamModel
        With gravity (a model without has its equilibrium at ``y = 0``, returned as it is).
    theta : float
        The hub angle (rad) it is held at (the hub itself is not in equilibrium unless gravity's
        moment about its axis vanishes: it is held for the start, then moved by the drive).
    tol : float
        Newton stops when its step is below ``tol`` times the largest displacement (or ``tol L``).
    max_iter, max_halvings : int
        Newton iterations a load step, and how often a load step may be halved.

    Returns
    -------
    q0, qd0 : ndarray
        The coordinates (``theta`` first) and the rates (zero).

    Raises
    ------
    SymbeamError
        When Newton's method does not converge (a structure that buckles under its weight).

    Examples
    --------
    The sag of the Wu-Haug beam under gravity (linear: ``rho S g L^4 / (8 E I) = 1.79 m``; the
    exact model a little less):

    >>> from symbeam import Beam, HubBeamModel
    >>> model = HubBeamModel.build("fem", 6, Beam.named("wu-haug").replace(gravity=9.81))
    >>> q0, _ = static_equilibrium(model)
    >>> round(float(model.outputs(q0, 0 * q0)[1]), 2)              # tip u_y (m)
    -1.72
    """
    if not isinstance(model, HubBeamModel):
        raise bad_value("model", model, "a symbeam HubBeamModel")
    if not (isinstance(theta, (int, float)) and np.isfinite(theta)):
        raise bad_value("theta", theta, "a finite hub angle in rad")
    n, L = model.n, max(b.length for b in model.structure.beams)
    q0 = np.r_[float(theta), np.zeros(n - 1)]
    if not model.layout.gravity:
        return q0, np.zeros(n)
    fns = _functions(model)
    p = np.asarray(model.parameter_values, dtype=float)
    g_at = model.layout.names.index("g") if model.parametric else None
    y, done, step, halvings = np.zeros(n - 1), 0.0, 1.0, 0
    while done < 1.0:
        load = min(1.0, done + step) if g_at is not None else 1.0
        pk = p.copy()
        if g_at is not None:
            pk[g_at] = p[g_at] * load
        trial = _newton(fns, y, float(theta), pk, tol, max_iter, L)
        if trial is None:
            if g_at is None or halvings >= max_halvings:
                raise SymbeamError(f"static equilibrium under gravity: Newton's method did not converge at "
                                   f"{100 * load:.3g} % of the load ({model!r}); the structure may buckle under "
                                   "its weight")
            step, halvings = step / 2, halvings + 1
            continue
        y, done = trial, load
    q0[1:] = y
    return q0, np.zeros(n)


def _newton(fns, y, theta, p, tol, max_iter, L):
    for _ in range(max_iter):
        r, K = fns(y, theta, p)
        r = np.array(r).ravel()
        try:
            dy = scipy.sparse.linalg.spsolve(scipy.sparse.csc_matrix(K.sparse()), -r)
        except RuntimeError:
            return None
        if not np.all(np.isfinite(dy)):
            return None
        y = y + dy
        if np.max(np.abs(dy), initial=0.0) <= tol * max(np.max(np.abs(y), initial=0.0), L):
            return y
    return None
