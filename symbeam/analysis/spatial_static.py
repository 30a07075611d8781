"""Static deflection of a non-rotating cantilever in space: a dead tip force in any direction.

The beam's frame: ``x`` along its axis, ``y`` lagwise (in the plane of rotation), ``z``
flapwise. A force ``F = (F_x, F_y, F_z)`` at ``x = L`` keeps its direction (a dead load):

* ``linear``: ``K B = F_y Phi2(L)``, ``K C = F_z Phi2(L)``, and the bar ``K_a A = F_x Phi1(L)``
  (``K`` the bending stiffness, smoothed for NS-PIM; one ``EI``: an isotropic section);
* ``exact``: the stationary point of ``V(A, B, C) - F . (u1, u2, u3)(L)``, ``V`` the exact strain
  energy in space (:meth:`~symbeam.bases.ShapeBasis.centreline_strains` with ``C``), by Newton's
  method under load steps. An isotropic cantilever bends in the plane of the force: the planar
  elastica turned about the axis.

Examples
--------
>>> from symbeam import HermiteFEM
>>> sol = solve_static_3d(HermiteFEM(8, 1.0), EI=2.0, force=(0.0, 0.0, 1.0))
>>> round(float(sol.w[-1]), 6), float(abs(sol.v[-1]))           # F L^3 / (3 EI), nothing lagwise
(0.166667, 0.0)
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from ..bases import ShapeBasis
from ..bases.base import sparse_dm
from ..errors import SymbeamError, bad_value, real_number
from .static import STATIC_MODELS, check_steps, checked_stiffness, equilibrium_solver


@dataclasses.dataclass(frozen=True)
class SpatialStaticSolution:
    """The displacements ``u`` (axial), ``v`` (lagwise) and ``w`` (flapwise) at ``x`` (the basis's
    sample points), and the coordinates ``A``, ``B``, ``C`` they come from."""

    basis: ShapeBasis
    EI: float
    force: tuple[float, float, float]
    model: str
    x: np.ndarray
    u: np.ndarray
    v: np.ndarray
    w: np.ndarray
    coordinates: tuple[np.ndarray, np.ndarray, np.ndarray]

    def to_dict(self) -> dict:
        return {"model": self.model, "EI": self.EI, "force": list(self.force), "x": self.x.tolist(),
                "u": self.u.tolist(), "v": self.v.tolist(), "w": self.w.tolist(), "basis": self.basis.describe()}


def solve_static_3d(basis: ShapeBasis, EI: float = 1.0, force=(0.0, 0.0, 1.0), model: str = "linear",
                    EA: float | None = None, steps: int = 20) -> SpatialStaticSolution:
    """The cantilever under the dead tip force ``force = (F_x, F_y, F_z)`` (N, beam frame).

    ``EA`` (exact model): the axial stiffness, default ``1e6 EI / L^2`` (stretching negligible);
    in the linear model the bar takes ``F_x`` with ``EA`` (default as well).
    """
    if model not in STATIC_MODELS:
        raise bad_value("model", model, f"one of {STATIC_MODELS}")
    try:
        F = tuple(real_number(v, f"force[{i}]") for i, v in enumerate(force))
    except TypeError:
        raise bad_value("force", force, "three numbers (F_x, F_y, F_z), N") from None
    if len(F) != 3:
        raise bad_value("force", force, "three numbers (F_x, F_y, F_z), N")
    K = checked_stiffness(basis, EI)
    basis = basis.for_coupling("exact") if model == "exact" else basis
    EA = 1e6 * EI / basis.length**2 if EA is None else real_number(EA, "EA", 0.0, strict=True)
    end = np.array([basis.length])
    r1, r2 = basis.axial(end)[0], basis.transverse(end)[0]
    if model == "linear":
        Ka = basis.axial_stiffness(EA)
        A = np.linalg.solve(Ka, F[0] * r1) if len(Ka) else np.zeros(0)
        B, C = (np.linalg.solve(K, f * r2) for f in F[1:])
    else:
        A, B, C = _exact(basis, EI, EA, F, steps)
    x = basis.sample_points
    return SpatialStaticSolution(basis, float(EI), F, model, x, basis.axial(x) @ A, basis.transverse(x) @ B,
                                 basis.transverse(x) @ C, (A, B, C))


def _exact(basis: ShapeBasis, EI: float, EA: float, F, steps: int):
    check_steps(steps)
    nA, nB = basis.n_axial, basis.n_transverse
    c, lam = ca.SX.sym("c", nA + 2 * nB), ca.SX.sym("lam")
    A, B, C = c[:nA], c[nA:nA + nB], c[nA + nB:]
    end = np.array([basis.length])
    tip = [ca.mtimes(sparse_dm(f(end)), v) for f, v in ((basis.axial_sparse, A), (basis.transverse_sparse, B),
                                                        (basis.transverse_sparse, C))]
    V = basis.centreline_strains(A, B, C).energy(EA, EI)
    work = sum(f * t for f, t in zip(F, tip))
    grad = ca.gradient(V - lam * work, c)
    solve = equilibrium_solver(ca.Function("g", [c, lam], [grad]), max(abs(f) for f in F) or 1.0, EA, EI,
                               basis.length)
    sol = np.zeros(nA + 2 * nB)
    for k in range(1, steps + 1):
        try:
            sol = np.array(solve(sol, k / steps)).ravel()
        except RuntimeError:
            raise SymbeamError(f"exact statics in space: Newton's method did not converge on load step {k} of "
                               f"{steps} ({basis.describe()}); try more --steps") from None
    return sol[:nA], sol[nA:nA + nB], sol[nA + nB:]
