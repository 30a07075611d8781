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
reduced coordinates; the given model's equations are never collocated, only simulated
(:func:`respond`: Radau IIA on the model compiled to C), so its size and stiffness do not enter the
NLP.
"""

from __future__ import annotations

import time

import numpy as np

from ...codegen.compiler import find_compiler
from ...simulation.result import SimulationResult
from ...simulation.simulate import simulate
from .measures import vibration_energy
from .profile import TorqueProfile

#: The integrator of the given model's simulations, the corrections' and the verifications', by
#: whether the model runs compiled to C (with a C compiler), and its tolerances ``(solver, rtol,
#: atol)`` (``atol`` in metres of beam displacement, :func:`symbeam.simulate`): Radau IIA in C, or
#: IDAS (its BDF order capped at 2) on the virtual machine. On the slow slew's 20 s verification
#: (NS-PIM 11, exact) against Radau at ``rtol = 1e-12``: IDAS at 1e-7 took 107,946 steps, 1.4 s,
#: its residual amplitude 2.7 % off and ``q`` 3.8e-6 off; Radau at 1e-7 5,957 steps, 0.11 s,
#: 0.09 % and 1.4e-7; at 1e-9 13,514 steps, 0.21 s, 4e-5 and 9e-9.
INTEGRATORS = {True: ("radau", 1e-9, 1e-11), False: ("idas", 1e-7, 1e-9)}


#: Responses kept with a model by :func:`respond` (the oldest dropped first), under this key of its cache.
KEPT_RESPONSES, RESPONSES = 32, "optimiser responses"


def integrator(compiled: bool = True, rtol: float | None = None, atol: float | None = None) -> tuple[str, float, float]:
    """``(solver, rtol, atol)`` of :data:`INTEGRATORS` for a model run compiled or not (compiled
    needs a C compiler: without one, IDAS's), ``rtol`` and ``atol`` given taking the place of its own."""
    solver, r, a = INTEGRATORS[bool(compiled) and find_compiler() is not None]
    return solver, r if rtol is None else rtol, a if atol is None else atol


def respond(model, profile: TorqueProfile, t) -> SimulationResult:
    """``model``'s response to the torque ``profile`` at the times ``t``, simulated as the
    corrections are: on the model compiled to C (its cached library) by :func:`integrator`'s
    solver at its tolerances (IDAS on the virtual machine without a C compiler).

    The response is kept in ``model.cache``, which the model's copies with other parameter
    values share: asked again for the same parameters, torque and times (the exchange's check
    points and the last solve's copies, when the solve that adds them starts corrected from that
    torque), it is not simulated again."""
    t = np.asarray(t, dtype=float)
    kept, key = model.cache.setdefault(RESPONSES, {}), _response_key(model, profile, t)
    if key not in kept:
        solver, rtol, atol = integrator()
        kept[key] = simulate(model, profile.drive(), t=t, solver=solver, rtol=rtol, atol=atol,
                             compiled=solver == "radau", progress=False)
        while len(kept) > KEPT_RESPONSES:
            del kept[next(iter(kept))]
    return kept[key]


def kept_response(model, profile: TorqueProfile, t) -> SimulationResult | None:
    """The response :func:`respond` keeps of ``model`` (or of a copy with its parameters) to
    ``profile`` at the times ``t``; ``None`` when it has not simulated it."""
    return model.cache.get(RESPONSES, {}).get(_response_key(model, profile, np.asarray(t, dtype=float)))


def _response_key(model, profile: TorqueProfile, t: np.ndarray) -> tuple:
    return (np.asarray(model.parameter_values, dtype=float).tobytes(), profile.kind, profile.T_f,
            profile.values.tobytes(), t.tobytes())


def response_times(p, T_f: float) -> np.ndarray:
    """The times the corrections of the slew ``p`` simulate a torque of ``T_f`` at: ``0``, the
    collocation points and ``T_f``."""
    return np.unique(np.r_[0.0, p.scheme.point_times(T_f, p.intervals), T_f])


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
        grid = response_times(p, T)
        at = np.searchsorted(grid, points)
        tau = profile(points)
        D, model_energy, modal_energy = [], [], []
        for model, pm in zip(self.models, self.copies):
            res = respond(model, profile, grid)
            q, qd, qdd = (np.asarray(v) @ self.P.T for v in (res.q, res.qd, res.qdd))
            R = self.residual.map(len(points))(q[at].T, qd[at].T, qdd[at].T, tau[None, :], pm)
            D.append(np.array(R).ravel(order="F"))
            model_energy.append(float(self.full_energy(res.q[-1], res.qd[-1], model.parameter_values)))
            modal_energy.append(float(self.reduced_energy(q[-1], qd[-1], pm)))
        return {"D": np.concatenate(D), "model_energy": np.array(model_energy),
                "modal_energy": np.array(modal_energy), "simulate_s": time.perf_counter() - start}


class Steps:
    """The corrections of the next pass, from those of the passes made: a safeguarded fixed-point
    iteration of ``D_{k+1} = G(D_k)`` (``G(D)``: the corrections along the given model's response
    to the torque the reduced model corrected by ``D`` gives).

    Plain iteration converges linearly, slowly where the reduced model misses much that depends
    on the torque (a heavy payload, a slew near its minimum time: the modal energy fell 2x a
    pass, 13 passes to 5e-5 J), and not at all where the mismatch grows with the correction
    (a payload with a rotary inertia: pass 1 left 7x pass 0's energy, and so did every
    fraction of its step). So:

    * after a pass better than the best, Anderson's acceleration (:class:`Anderson`): the next
      ``D`` from the last few pairs ``(D_j, G_j)``, the linear part of ``G`` taken from them;
    * after a pass worse than the best, first the same step through it (the secant that a
      growing mismatch needs), then half the step from the best pass's ``D``, at most
      :data:`RETRIES` passes in a row; then the passes end, as they do once a pass differs from
      the best by less than :data:`SETTLED` of its energy, better or worse (a robust slew's
      passes after the first stayed within 2 % of the best, four of them, 14 s of its 65).
    """

    def __init__(self, depth: int = 3):
        self.anderson, self.best, self.retries, self.settled = Anderson(depth), None, 0, False

    def __call__(self, D: np.ndarray, G: np.ndarray, energy: float) -> np.ndarray | None:
        """The next corrections after a pass with corrections ``D`` gave ``G = G(D)`` and left
        ``energy``; ``None`` when the passes should end: settled (a pass within :data:`SETTLED`
        of the best's energy, either side) or :data:`RETRIES` passes in a row worse than the best."""
        if self.best is None or energy < self.best[2]:
            self.settled = self.best is not None and energy > (1 - SETTLED) * self.best[2]
            self.best, self.retries = (D, G, energy), 0
            return None if self.settled else self.anderson(D, G)
        if energy < (1 + SETTLED) * self.best[2]:   # worse, but by less than SETTLED: settled too
            self.settled = True
            return None
        self.retries += 1
        if self.retries > RETRIES:
            return None
        if self.retries == 1:
            return self.anderson(D, G)
        self.anderson = Anderson(self.anderson.depth)
        self.anderson(self.best[0], self.best[1])
        return 0.5 * (self.best[0] + D)


#: Passes in a row worse than the best (one secant step, then halved steps) before the passes end.
RETRIES = 3
#: A pass that differs from the best by less than this share of its energy ends the passes: the
#: corrections have settled (their fixed point, or the floor the reduction's modes can see).
SETTLED = 0.05


class Anderson:
    """Anderson's acceleration of the fixed-point iteration of the corrections, ``D_{k+1} =
    G(D_k)`` (``G(D)``: the corrections along the given model's response to the torque the
    corrected reduced model gives for ``D``).

    Plain iteration converges linearly, slowly where the reduced model misses much that depends
    on the torque (a heavy payload, a slew near its minimum time: the corrected modal energy fell
    2x a pass, 13 passes to 5e-5 J). With the last ``depth`` pairs ``(D_j, G_j)`` the next ``D``
    is ``G_k - dG gamma``, ``gamma`` the least-squares fit of the residual ``f_k = G_k - D_k`` by
    its differences ``df`` (Walker & Ni 2011), which takes the linear part of ``G`` from the
    passes already made.
    """

    def __init__(self, depth: int = 3):
        self.depth, self.D, self.G = depth, [], []

    def __call__(self, D: np.ndarray, G: np.ndarray) -> np.ndarray:
        """The next corrections after ``G = G(D)``."""
        self.D, self.G = (self.D + [D])[-self.depth - 1:], (self.G + [G])[-self.depth - 1:]
        if len(self.D) < 2:
            return G
        f = [g - d for g, d in zip(self.G, self.D)]
        df = np.stack([b - a for a, b in zip(f[:-1], f[1:])], axis=1)
        dG = np.stack([b - a for a, b in zip(self.G[:-1], self.G[1:])], axis=1)
        gamma = np.linalg.lstsq(df, f[-1], rcond=None)[0]
        return G - dG @ gamma
