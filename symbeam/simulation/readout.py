"""The named channels of a run read out of its states at the output times."""

from __future__ import annotations

import numpy as np

from .evaluation import evaluate_columns
from .radau import Points
from .result import SimulationResult, beam_channels


def collect(model, sys_dae, readout, grid, X, Z, W, solver, rtol, atol, P, drive_at) -> SimulationResult:
    """The named channels at the output times, from mapped calls of ``readout`` (a CasADi
    Function) or one loop in C (``readout`` a :class:`symbeam.simulation.radau.Points`); ``drive_at``: the
    drive's values at ``grid`` (:func:`symbeam.simulation.checks.drive_values`)."""
    N = len(grid)
    X, Z = np.array(X), np.array(Z).reshape(N, sys_dae.n_z)
    if isinstance(readout, Points):
        q, qd, *channels = readout(N, grid, X, Z, P)
    else:
        q, qd, *channels = evaluate_columns(readout, grid, X, Z, np.tile(P, (N, 1)), cache=sys_dae.cache)
    named = dict(zip(sys_dae.channels, channels))
    beams = named.pop("beams", None)            # several beams: each one's tip, in its own frame
    named = {k: v.ravel() for k, v in named.items()}
    named = {"theta": q[:, 0], "omega": qd[:, 0], "torque": named.pop("torque"), **named,
             "work": np.asarray(W, dtype=float), **beam_channels(beams, model.dims == 3, model.sectioned)}
    meta = {"basis": model.basis.name, "dofs": model.dofs, "raw_dofs": model.basis.raw_dofs,
            "coupling": model.coupling, "solver": solver, "rtol": rtol, "atol": atol,
            "derive_s": model.derive_s, "labels": list(model.equations.labels)}   # (eom would derive again)
    if model.dims == 3:
        meta["dims"] = 3
    if beams is not None:
        meta["mounts"] = [{"basis": m.basis.name, "dofs": model.structure.mount_size(k), "coupling": m.coupling,
                           "angle": m.angle} for k, m in enumerate(model.structure.mounts)]
    qdd = accelerations(model, sys_dae, grid, X, Z, P, drive_at)
    return SimulationResult(t=grid, q=q, qd=qd, qdd=qdd, channels=named, meta=meta, structure=model.structure)


def accelerations(model, sys_dae, grid, X, Z, P, drive_at) -> np.ndarray:
    """``qdd`` at the output times: the accelerations among the algebraic variables (implicit
    form; ``z`` is ``(a, ...)`` permuted by ``z_order``) or from the right-hand side (explicit),
    after the hub's acceleration of a prescribed drive (row 1 of ``drive_at``)."""
    n, N, n_a = model.n, len(grid), sys_dae.n_accelerations
    if sys_dae.n_z:
        a = Z[:, np.argsort(sys_dae.z_order)][:, :n_a] if sys_dae.z_order is not None else Z[:, :n_a]
    else:
        ode = evaluate_columns(sys_dae.function(), grid, X, Z, np.tile(P, (N, 1)), np.zeros((N, 0)),
                               cache=sys_dae.cache)[0]
        a = ode[:, n:n + n_a]
    if sys_dae.kind == "torque":
        return a
    return np.hstack([np.asarray(drive_at[1], dtype=float).reshape(N, 1), a])
