"""Checks of a simulation's inputs and results: the output grid, the tolerances, the drive,
the start's mass matrix, and notes on results far outside a model's range of validity."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ..errors import bad_value, is_real
from .evaluation import evaluate_columns
from ..limits import MAX_OUTPUT_TIMES

if TYPE_CHECKING:
    from ..assembly.dae import SystemDAE
    from ..model.hub_beam import HubBeamModel
    from .result import SimulationResult

#: Largest ``rtol`` and ``atol / L`` accepted, and above which a result is flagged as loose.
RTOL_MAX, RTOL_WARN = 1e-2, 1e-4
ATOL_MAX, ATOL_WARN = 1e-2, 1e-5
#: Smallest ``atol / L`` accepted: below the roundoff of a displacement of the beam's size
#: (``eps L``, ``eps = 2.2e-16``) the error test asks for more digits than double precision holds
#: once the beam deflects (``atol = 1e-300`` stalls the corrector at t = 0).
ATOL_MIN = 1e-16
#: A small-slope model is flagged once ``max |tip u_y|`` exceeds this fraction of ``L``; a hub
#: radius beyond ``HUB_RADIUS_WARN L`` is flagged as far from the beam's scale.
DEFLECTION_WARN, HUB_RADIUS_WARN = 0.1, 100.0

#: Least ratio of the smallest to the largest eigenvalue of the start's mass matrix.
MASS_CONDITION = 1e-12
#: Up to this many coordinates the mass matrix's spectrum is computed whole (as cheap as the rest).
DENSE_SPECTRUM = 200


def check_mass(model: HubBeamModel, M) -> "MassFactors":
    """The factors of the start's mass matrix ``M`` (scipy.sparse), for solving with it; a ``M``
    that is not positive definite, or so ill-conditioned that it might as well not be (no
    consistent accelerations), is refused.

    ``M`` is accepted when its eigenvalues are positive and the smallest exceeds
    ``MASS_CONDITION`` times the largest. Beyond ``DENSE_SPECTRUM`` coordinates without the
    spectrum: the factorisation ``M = P L D L^T P^T`` (sparse, in a fill-reducing symmetric order;
    dense Cholesky for a dense ``M``) has as many negative pivots in ``D`` as ``M`` has negative
    eigenvalues (Sylvester's law of inertia), and the two extreme eigenvalues come from a few
    Lanczos iterations, the smallest by inverse iteration on the factors. The work grows with the
    factors, linearly on the banded mass matrices of NS-PIM and FEM (a dense spectrum of NS-PIM
    1000's took 3.8 s).

    The case met in practice: a torque-driven hub with ``J_h = 0`` and ``a = 0`` on NS-PIM. Its
    clamp acts on the curvature only, so the hub can turn while the beam's nodes counter-rotate
    by ``v = -x dtheta``: the beam does not move, that motion has no kinetic energy (FEM and AMM
    keep ``v'(0) = 0`` and have no such motion)."""
    M = scipy.sparse.csc_matrix(M)
    factors = MassFactors.of(M)
    lo, hi = _extreme_eigenvalues(0.5 * (M + M.T), factors)       # M is symmetric to roundoff
    if factors.positive and lo > MASS_CONDITION * hi:
        return factors
    span = f"its eigenvalues span {lo:.3g} to {hi:.3g}" + ("" if factors.solve is not None else ", exactly singular")
    beam = model.beam
    if M.shape[0] == model.n and beam.hub_inertia < 1e-9 * beam.beam_inertia:
        raise bad_value("hub_inertia", beam.hub_inertia,
                        f"J_h > 0 for a torque-driven hub on {model.basis.name} (a hub radius of 0): the "
                        "mass matrix is singular, the hub can turn against a rigid counter-rotation of the "
                        "beam's nodes that has no inertia (the basis does not hold v'(0) = 0)")
    hub = float(M[0, 0]) if M.shape[0] == model.n else 0.0
    if factors.positive and hub >= 0.5 * hi and beam.hub_inertia >= 0.5 * hub:
        # the hub's row dwarfs the rest: its eigenvalue ~ M_00 = J_h + the beam's rigid inertia
        most = lo / MASS_CONDITION - (hub - beam.hub_inertia)
        raise bad_value("hub_inertia", beam.hub_inertia,
                        f"J_h at most about {most:.3g} kg m^2 ({most / beam.beam_inertia:.2g} times the beam's "
                        f"rigid inertia {beam.beam_inertia:.3g} kg m^2): the hub's row of the mass matrix, "
                        f"J_h + the beam's, dwarfs the beam's ({span} at the start, a ratio below "
                        f"{MASS_CONDITION:g}), so the beam's accelerations are lost to roundoff beside the hub's")
    raise bad_value("model", model, f"a model with a regular mass matrix ({span} at the start)")


class MassFactors:
    """``M = P L D L^T P^T`` of a symmetric matrix: ``solve(b)`` and whether every pivot of ``D``
    is positive (``positive``); ``solve`` is ``None`` for an exactly singular ``M``."""

    def __init__(self, solve, positive: bool):
        self.solve, self.positive = solve, positive

    @classmethod
    def of(cls, M: scipy.sparse.csc_matrix) -> "MassFactors":
        n = M.shape[0]
        if M.nnz > n * n // 4:                   # dense (the wc models' M): LAPACK's Cholesky
            A = M.toarray()
            try:
                c = scipy.linalg.cho_factor(A)
                return cls(lambda b: scipy.linalg.cho_solve(c, b), True)
            except np.linalg.LinAlgError:        # not positive definite: factors for the spectrum only
                lu = scipy.linalg.lu_factor(A)
                return cls(lambda b: scipy.linalg.lu_solve(lu, b), False)
        try:                                     # diagonal pivots, symmetric order: U's diagonal is D
            lu = scipy.sparse.linalg.splu(M, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                          options={"SymmetricMode": True})
        except RuntimeError:                     # exactly singular
            return cls(None, False)
        symmetric = np.array_equal(lu.perm_r, lu.perm_c)
        return cls(lu.solve, symmetric and bool(np.all(lu.U.diagonal() > 0)))


def _extreme_eigenvalues(M: scipy.sparse.csc_matrix, factors: MassFactors) -> tuple[float, float]:
    """The smallest and the largest eigenvalue of ``M`` (to about 1e-3): whole spectrum up to
    ``DENSE_SPECTRUM``; else Lanczos (``eigsh``), the smallest by shift-invert at 0 on the
    factors when ``M`` is positive definite, else the smallest algebraic."""
    n = M.shape[0]
    if n <= DENSE_SPECTRUM:
        w = np.linalg.eigvalsh(M.toarray())
        return float(w[0]), float(w[-1])
    eigsh, kw = scipy.sparse.linalg.eigsh, dict(k=1, tol=1e-3, return_eigenvectors=False)
    hi = float(eigsh(M, which="LA", **kw)[0])
    if factors.positive:
        inverse = scipy.sparse.linalg.LinearOperator(M.shape, matvec=factors.solve, dtype=float)
        return float(eigsh(M, sigma=0.0, which="LM", OPinv=inverse, **kw)[0]), hi
    try:
        return float(eigsh(M, which="SA", maxiter=20 * n, **kw)[0]), hi
    except scipy.sparse.linalg.ArpackNoConvergence as err:
        return float(np.min(err.eigenvalues, initial=0.0)), hi


def time_grid(t_end, dt, t) -> np.ndarray:
    if t is not None:
        grid = np.asarray(t, dtype=float)
        if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) <= 0) or not np.all(np.isfinite(grid)):
            raise bad_value("t", t if grid.size < 6 else "array", "an increasing array of at least 2 finite times")
        return grid
    for name, value in (("t_end", t_end), ("dt", dt)):
        if not (is_real(value) and math.isfinite(value) and value > 0):
            raise bad_value(name, value, "a finite number > 0")
    if t_end / dt > MAX_OUTPUT_TIMES:
        raise bad_value("t_end/dt", f"{t_end:g}/{dt:g}", f"a step giving at most {MAX_OUTPUT_TIMES} output times (t_end / dt = "
                                  f"{t_end / dt:.3g}; {8 * t_end / dt / 2**30:.3g} GiB a state): a larger "
                                  "dt, a shorter t_end, or an explicit grid t")
    n = int(round(t_end / dt))
    if n < 1 or abs(n * dt - t_end) > 1e-9 * t_end:
        raise bad_value("dt", dt, f"a step that divides t_end={t_end} into whole intervals")
    return np.linspace(0.0, t_end, n + 1)


def check_tolerances(rtol, atol, length: float) -> list[str]:
    """Refuse tolerances that leave no accuracy; the notes of loose ones."""
    for name, value, low, top in (("rtol", rtol, 0.0, RTOL_MAX), ("atol", atol, ATOL_MIN * length, ATOL_MAX * length)):
        if not (is_real(value) and math.isfinite(value) and low < value <= top):
            extra = (f" ({ATOL_MIN:g} to {ATOL_MAX:g} of the beam length {length:g} m; atol is in metres, and "
                     "below the roundoff of a displacement of the beam's size no step can meet it)") if name == "atol" else ""
            raise bad_value(name, value, f"a number in ({low:g}, {top:g}]{extra}")
    notes = []
    if rtol > RTOL_WARN:
        notes.append(f"rtol={rtol:g} is loose (above {RTOL_WARN:g}): expect errors of that order")
    if atol > ATOL_WARN * length:
        notes.append(f"atol={atol:g} m is loose against the beam length {length:g} m (above {ATOL_WARN:g} L)")
    return notes


def drive_values(sys_dae: SystemDAE, grid: np.ndarray, P) -> np.ndarray:
    """The drive's value (hub rate or torque, at zero states) and a prescribed drive's hub
    acceleration at every time of ``grid``: rows 0 and 1."""
    key = ("drive of t",)
    if key not in sys_dae.cache:               # drive_terms at x = 0 (a prescribed drive does not see x)
        dt = sys_dae.drive_terms
        t, p = ca.SX.sym("t"), ca.SX.sym("p", dt.nnz_in("p"))
        sys_dae.cache[key] = ca.Function("drive_of_t", [t, p], dt(t, ca.SX.zeros(dt.nnz_in("x")), p))
    fn = sys_dae.cache[key]
    values = evaluate_columns(fn, grid, np.tile(np.asarray(P, dtype=float), (len(grid), 1)), cache=sys_dae.cache)
    return np.vstack([v.reshape(len(grid)) for v in values])


def check_drive(drive, sys_dae: SystemDAE, grid: np.ndarray, P=None, model: HubBeamModel | None = None) -> np.ndarray:
    """The drive's value (hub rate or torque) finite at every output time, its start finite;
    with ``model``, the hub rate it asks for (or a torque's rigid-body rate) within
    :func:`spin_limit`. Returns :func:`drive_values`."""
    for name in ("theta0", "rate0"):
        value = getattr(drive, name, 0.0)
        if not (is_real(value) and math.isfinite(value)):
            raise bad_value(f"drive.{name}", value, "a finite number")
    values = drive_values(sys_dae, grid, np.zeros(len(sys_dae.p_names)) if P is None else P)
    bad = ~np.all(np.isfinite(values), axis=0)
    if bad.any():
        what = "hub rate" if sys_dae.kind == "prescribed" else "hub torque"
        raise bad_value("drive", drive, f"a drive whose {what} (and its rate) is finite: it is "
                                        f"{values[0, np.argmax(bad)]!r} at t = {grid[np.argmax(bad)]:g} s")
    if model is None:
        return values
    limits = [spin_limit(b) for b in model.structure.beams]        # every beam's: the least binds
    k = int(np.argmin(limits))
    limit, which = limits[k], f" (beam {k + 1}'s)" if len(limits) > 1 else ""
    if sys_dae.kind == "prescribed":
        rate, how = float(np.abs(values[0]).max()), "its hub rate reaches"
    else:                                 # the rate the torque's impulse gives the rigid system
        z = np.zeros(model.n)
        J = float(model.eom.mass_matrix(z, z)[0, 0])
        rate = abs(getattr(drive, "rate0", 0.0)) + float(np.sum(np.diff(grid) * (np.abs(values[0, 1:]) + np.abs(values[0, :-1])) / 2)) / J
        how = "its torque would spin the rigid system up to"
    if rate > limit:
        raise bad_value("drive", drive, f"a hub rate at most {limit:.4g} rad/s{which} ({how} {rate:.4g} rad/s): "
                                        "beyond it the tip moves faster than the bar's wave speed sqrt(E / rho), and the "
                                        "centrifugal strain rho Omega^2 (a + L)^2 / (2 E) exceeds 1/2")
    return values


def spin_limit(beam) -> float:
    """The largest hub rate accepted (rad/s) for ``beam`` (in a structure, the least of its
    beams' binds): the tip's speed ``Omega (a + L)`` at most the bar's wave speed
    ``sqrt(E / rho)``; there the centrifugal strain ``rho Omega^2 (a + L)^2 / (2 E)``
    of the root reaches 1/2, far past the elastic beam (4 rad/s on the Wu & Haug beam is 1/150 of it)."""
    return math.sqrt(beam.E / beam.rho) / (beam.hub_radius + beam.length)


def validity_notes(model: HubBeamModel, res: SimulationResult, of: str | None = None, where: str = "") -> list[str]:
    """Notes on a result far outside the model's range of validity; ``of`` names the model in
    them (default ``the '<coupling>' model``), ``where`` says which run the deflection is of."""
    L, notes = model.beam.length, []
    for channel in ("tip_uy", "tip_uz"):          # in the plane, and out of it (3-D)
        if channel not in res.channels:
            continue
        peak = float(np.max(np.abs(res[channel]))) if len(res.t) else 0.0
        if model.coupling != "exact" and peak > DEFLECTION_WARN * L:
            notes.append(f"{where}max |tip u_{channel[-1]}| = {peak:.3g} m is {peak / L:.2g} of the beam length: beyond "
                         f"the small-slope kinematics of {of or f'the {model.coupling!r} model'}")
    if model.beam.hub_radius > HUB_RADIUS_WARN * L:
        notes.append(f"hub radius {model.beam.hub_radius:g} m is over {HUB_RADIUS_WARN:g} beam lengths")
    return notes
