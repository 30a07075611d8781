"""An independent geometrically exact model of the spinning beam: a chain of rigid links.

A second formulation and discretisation of the large-deflection beam, sharing no code with
symbeam's energies, bases or integrator set-up: ``N`` inextensible uniform links of length
``h = L/N`` whose coordinates are their absolute angles ``alpha_k`` in the floating frame (not
displacements), joined by rotational springs of the discrete elastica (``EI/h`` at the joints,
``2 EI/h`` at the clamp, whose turning is shared by half a link). The kinetic energy of each
link is exact for a rigid uniform rod: ``rho S h / 6 (|v_a|^2 + v_a . v_b + |v_b|^2)`` from the
velocities of its ends, ``v = theta' J r + r'`` in the frame turning with the hub. It converges
to the inextensible elastica as ``N`` grows (order 2); the symbeam exact model is extensible,
which moves the Wu-Haug beam's tip by about its stretch, a few millimetres at 20 rad/s.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.linalg import solve_banded


def chain_spinup(beam, omega, t, links: int = 40, rtol: float = 1e-7, atol: float = 1e-9):
    """Tip displacement ``(u_x, u_y)`` in the floating frame at the times ``t`` (from rest at
    ``t[0] = 0``) of a chain clamped to a hub turning at the rate ``omega(t)`` (CasADi callable)."""
    N, L = links, beam.length
    h, m = L / N, beam.mass_per_length * L / N
    tt = ca.SX.sym("t")
    al, w, acc = ca.SX.sym("al", N), ca.SX.sym("w", N), ca.SX.sym("acc", N)
    Om = omega(tt)
    Omd = ca.jacobian(Om, tt)
    # node positions and velocities in the floating frame (node 0 on the hub axis, a = 0)
    cx, cy = ca.cumsum(h * ca.cos(al)), ca.cumsum(h * ca.sin(al))
    rx, ry = ca.vertcat(0, cx), ca.vertcat(0, cy)
    drx, dry = ca.jtimes(rx, al, w), ca.jtimes(ry, al, w)
    vx, vy = drx - Om * ry, dry + Om * rx
    v2 = vx**2 + vy**2
    T = m / 6 * ca.sum1(v2[:-1] + vx[:-1] * vx[1:] + vy[:-1] * vy[1:] + v2[1:])
    turn = ca.vertcat(al[0], al[1:] - al[:-1])
    stiff = ca.DM(np.r_[2.0, np.ones(N - 1)] * beam.EI / h)
    V = 0.5 * ca.dot(stiff, turn**2)
    p = ca.gradient(T, w)
    # d/dt p along the motion (theta' enters through Om(t)) minus dL/dalpha
    res = ca.jtimes(p, ca.vertcat(al, w, tt), ca.vertcat(w, acc, 1)) - ca.gradient(T - V, al)
    dae = {"x": ca.vertcat(al, w), "z": acc, "t": tt, "ode": ca.vertcat(w, acc), "alg": res}
    F = ca.integrator("chain", "idas", dae, float(t[0]), list(np.asarray(t[1:], dtype=float)),
                      {"reltol": rtol, "abstol": atol, "max_order": 2, "max_num_steps": 100000, "linear_solver": "csparse"})
    x0 = np.zeros(2 * N)
    sol = F(x0=x0, z0=np.zeros(N))
    X = np.hstack([x0[:, None], np.array(sol["xf"])])
    tip = ca.Function("tip", [al], [cx[-1] - L, cy[-1]])
    ux, uy = (np.array(v).ravel() for v in tip.map(X.shape[1])(X[:N]))
    return ux, uy


def chain_sag(length, EI, rhoS, g, links: int = 200, tip_mass: float = 0.0, tip_offset: float = 0.0,
              steps: int = 8):
    """Tip displacement ``(u_x, u_y)`` of a horizontal cantilever sagging under gravity (``-y``),
    a tip body of mass ``tip_mass`` whose centre is ``tip_offset`` beyond the tip along the end
    tangent: the same chain of rigid links (the links' absolute angles ``alpha_k``, springs of
    the discrete elastica), at the minimum of its potential, by Newton's method on the exact
    gradient and Hessian (numpy only) under ``steps`` load increments. The end tangent's angle
    is the last link's extrapolated to the tip, ``(3 alpha_N - alpha_{N-1}) / 2`` (second order,
    as the chain)."""
    N, h = links, length / links
    k = np.r_[2.0, np.ones(N - 1)] * EI / h
    # the weight below each link's start: the links beyond it, half its own, the tip body
    lever = rhoS * h * (N - np.arange(N) - 0.5) + tip_mass
    c = np.zeros(N)
    c[-2:] = (-0.5, 1.5)                    # the end tangent's angle from the last two links

    def grad_hess(al, gk):
        """The gradient and the tridiagonal Hessian (rows: above, diagonal, below the diagonal)."""
        turn = np.diff(np.r_[0.0, al])
        f = k * turn
        end = c @ al
        gs = f - np.r_[f[1:], 0.0] + gk * h * lever * np.cos(al) + gk * tip_mass * tip_offset * np.cos(end) * c
        tip = gk * tip_mass * tip_offset * np.sin(end)
        H = np.zeros((3, N))
        H[1] = k + np.r_[k[1:], 0.0] - gk * h * lever * np.sin(al) - tip * c**2
        H[0, 1:] = H[2, :-1] = -k[1:]
        H[0, -1] -= tip * c[-2] * c[-1]
        H[2, -2] -= tip * c[-2] * c[-1]
        return gs, H

    al = np.zeros(N)
    for s in range(1, steps + 1):
        for _ in range(50):
            gs, H = grad_hess(al, g * s / steps)
            d = solve_banded((1, 1), H, -gs)
            al = al + d
            if np.abs(d).max() < 1e-14:
                break
    return float(h * np.cos(al).sum() - length), float(h * np.sin(al).sum())
