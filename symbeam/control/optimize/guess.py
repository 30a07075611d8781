"""The initial guess of a transcription and the scales of its variables."""

from __future__ import annotations

import warnings

import numpy as np

from ...drive import SineTorque
from ...simulation.checks import validity_notes
from ...simulation.simulate import simulate
from .measures import rigid_inertia, sine_tau0


def initial_guess(p, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """States ``(2n x columns)`` on the collocation grid and control values of the initial
    guess ``kind`` of the slew ``p`` (see :meth:`Slew.solve <symbeam.control.optimize.Slew.solve>`):
    ``"sine"``, the optimiser's model under the paper's sine torque for the slew (clipped to
    ``tau_max``), or ``"rigid"``, the rigid minimum-effort motion with an undeformed beam."""
    model = p.optimiser_model
    n, t = model.n, p.scheme.grid(p.T_f, p.intervals)
    J = rigid_inertia(model)
    if kind == "sine":
        tau0 = sine_tau0(p.model, p.dtheta, p.T_f)
        if p.tau_max is not None:
            tau0 = float(np.clip(tau0, -p.tau_max, p.tau_max))
        if tau0 != 0.0:
            with warnings.catch_warnings():          # its notes are said below, of the reduction
                warnings.simplefilter("ignore", RuntimeWarning)
                res = simulate(model, SineTorque(tau0, p.T_f), t=t, progress=False)
            # said of the optimiser's reduction, not as if the user had chosen its kinematics
            reduction = (f"the optimiser's {p.reduction.transverse_modes}-mode reduction ('{model.coupling}' "
                         f"kinematics; the torque is verified on the '{p.model.coupling}' model)")
            for note in validity_notes(model, res, of=reduction, where="the sine torque's guess: "):
                warnings.warn(f"symbeam: {note}", RuntimeWarning, stacklevel=4)
            X = np.hstack([res.q, res.qd]).T
        else:
            X = np.zeros((2 * n, t.size))
        fn = lambda t: tau0 * np.sin(2 * np.pi * t / p.T_f)
    else:
        c = 6 * J * p.dtheta / p.T_f**2
        lim = p.tau_max or np.inf
        fn = lambda t: np.clip(c * (1 - 2 * t / p.T_f), -lim, lim)
        X = np.zeros((2 * n, t.size))
        X[0] = c / J * (t**2 / 2 - t**3 / (3 * p.T_f))
        X[n] = c / J * (t - t**2 / p.T_f)
    if p.profile == "constant":                    # interval means
        g, gw = np.polynomial.legendre.leggauss(4)
        e = np.linspace(0, p.T_f, p.intervals + 1)
        tm = 0.5 * (e[:-1, None] + e[1:, None]) + 0.5 * p.h * g[None, :]
        u = (fn(tm) * gw).sum(axis=1) / 2
    else:
        u = fn(np.linspace(0, p.T_f, p.intervals + 1))
    return X, u


def state_scales(p, X: np.ndarray) -> np.ndarray:
    """One scale a state: its largest magnitude in the guess, floored (deformation coordinates
    and rates differ by orders of magnitude: axial ~1e-5 m, transverse ~0.1 m)."""
    n = p.optimiser_model.n
    scale = np.max(np.abs(X), axis=1)
    angle = max(abs(p.dtheta), 1e-3)
    floor = np.full(2 * n, 1e-8)
    floor[0], floor[n] = angle, angle / p.T_f
    for group in (slice(1, n), slice(n + 1, 2 * n)):      # deformation, deformation rates
        top = scale[group].max(initial=0.0)
        floor[group] = max(1e-3 * top, 1e-9)
    return np.maximum(scale, floor)
