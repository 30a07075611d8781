"""Static deflection of a non-rotating cantilever in space: a dead tip force in any direction.

The beam's frame: ``x`` along its axis, ``y`` lagwise (in the plane of rotation), ``z``
flapwise. A force ``F = (F_x, F_y, F_z)`` at ``x = L`` keeps its direction (a dead load):

* ``linear``: ``K B = F_y Phi2(L)``, ``K C = F_z Phi2(L)``, and the bar ``K_a A = F_x Phi1(L)``
  (``K`` the bending stiffness, smoothed for NS-PIM; one ``EI``: an isotropic section);
* ``exact``: the stationary point of ``V(A, B, C) - F . (u1, u2, u3)(L)``, ``V`` the exact strain
  energy in space (:meth:`~symbeam.bases.ShapeBasis.centreline_strains` with ``C``), by Newton's
  method under load steps. An isotropic cantilever bends in the plane of the force: the planar
  elastica turned about the axis.

With a torsional stiffness ``GJ`` the section's frame is carried (:mod:`symbeam.model.section`):
``EI`` is the lagwise stiffness, ``EI_flap`` the flapwise one, ``pitch`` turns both about the
axis, and the twist ``phi`` is solved with the displacements (``V(A, B, C, Phi)`` of
:meth:`~symbeam.bases.ShapeBasis.section_strains`; linear: the pitch-turned stiffness and no twist,
the force applying no torque). A thin strip loaded in its stiff plane buckles sideways and
twists past Prandtl's load (:func:`stability`).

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
    coordinates: tuple
    phi: np.ndarray | None = None
    section: dict | None = None

    def to_dict(self) -> dict:
        out = {"model": self.model, "EI": self.EI, "force": list(self.force), "x": self.x.tolist(),
               "u": self.u.tolist(), "v": self.v.tolist(), "w": self.w.tolist(), "basis": self.basis.describe()}
        if self.phi is not None:
            out.update(self.section, phi=self.phi.tolist())
        return out


def solve_static_3d(basis: ShapeBasis, EI: float = 1.0, force=(0.0, 0.0, 1.0), model: str = "linear",
                    EA: float | None = None, steps: int = 20, *, EI_flap: float | None = None,
                    GJ: float | None = None, pitch: float = 0.0) -> SpatialStaticSolution:
    """The cantilever under the dead tip force ``force = (F_x, F_y, F_z)`` (N, beam frame).

    ``EA`` (exact model): the axial stiffness, default ``1e6 EI / L^2`` (stretching negligible);
    in the linear model the bar takes ``F_x`` with ``EA`` (default as well). ``GJ`` (N m^2): the
    section's frame with the twist (``EI`` lagwise, ``EI_flap`` flapwise, default ``EI``; ``pitch``
    in rad), see the module notes.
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
    section = None
    if GJ is not None:
        section = {"EI_flap": float(EI if EI_flap is None else real_number(EI_flap, "EI_flap", 0.0, strict=True)),
                   "GJ": real_number(GJ, "GJ", 0.0, strict=True), "pitch": real_number(pitch, "pitch")}
    elif EI_flap is not None or pitch != 0:
        raise bad_value("GJ", GJ, "the torsional stiffness (N m^2) with EI_flap or pitch: the section's frame")
    basis = basis.for_coupling("exact") if model == "exact" else basis
    EA = 1e6 * EI / basis.length**2 if EA is None else real_number(EA, "EA", 0.0, strict=True)
    end = np.array([basis.length])
    r1, r2 = basis.axial(end)[0], basis.transverse(end)[0]
    nT = basis.n_twist if section else 0
    if model == "linear":
        Ka = basis.axial_stiffness(EA)
        A = np.linalg.solve(Ka, F[0] * r1) if len(Ka) else np.zeros(0)
        if section:
            c, s = np.cos(section["pitch"]), np.sin(section["pitch"])
            lag, flap = EI, section["EI_flap"]
            Ks = np.kron([[lag * c**2 + flap * s**2, (lag - flap) * c * s], [(lag - flap) * c * s, lag * s**2 + flap * c**2]],
                         K / EI)
            B, C = np.split(np.linalg.solve(Ks, np.r_[F[1] * r2, F[2] * r2]), 2)
        else:
            B, C = (np.linalg.solve(K, f * r2) for f in F[1:])
        coords = (A, B, C) + ((np.zeros(nT),) if section else ())
    else:
        energy = _energy(basis, EI, EA, section)
        coords = _exact(basis, energy, EI, EA, F, steps, nT)
    x = basis.sample_points
    phi = basis.twist_sparse(x) @ coords[3] if section else None
    return SpatialStaticSolution(basis, float(EI), F, model, x, basis.axial(x) @ coords[0],
                                 basis.transverse(x) @ coords[1], basis.transverse(x) @ coords[2], coords, phi, section)


def _energy(basis: ShapeBasis, EI: float, EA: float, section: dict | None):
    """``(A, B, C, Phi) -> V``: the exact strain energy, isotropic or with the section's frame."""
    if section is None:
        return lambda A, B, C, Phi: basis.centreline_strains(A, B, C).energy(EA, EI)
    return lambda A, B, C, Phi: basis.section_strains(A, B, C, Phi, section["pitch"]).energy(
        EA, section["GJ"], section["EI_flap"], EI)


def _split(basis: ShapeBasis, c, nT: int):
    nA, nB = basis.n_axial, basis.n_transverse
    return c[:nA], c[nA:nA + nB], c[nA + nB:nA + 2 * nB], c[nA + 2 * nB:nA + 2 * nB + nT]


def _tip_work(basis: ShapeBasis, F, A, B, C):
    end = np.array([basis.length])
    tip = [ca.mtimes(sparse_dm(f(end)), v) for f, v in ((basis.axial_sparse, A), (basis.transverse_sparse, B),
                                                        (basis.transverse_sparse, C))]
    return sum(f * t for f, t in zip(F, tip))


def _exact(basis: ShapeBasis, energy, EI: float, EA: float, F, steps: int, nT: int):
    check_steps(steps)
    n = basis.n_axial + 2 * basis.n_transverse + nT
    c, lam = ca.SX.sym("c", n), ca.SX.sym("lam")
    A, B, C, Phi = _split(basis, c, nT)
    grad = ca.gradient(energy(A, B, C, Phi) - lam * _tip_work(basis, F, A, B, C), c)
    solve = equilibrium_solver(ca.Function("g", [c, lam], [grad]), max(abs(f) for f in F) or 1.0, EA, EI,
                               basis.length)
    sol, lam, step = np.zeros(n), 0.0, 1.0 / steps
    while lam < 1.0:                      # a step Newton cannot take is halved, down to 1/64 of one
        try:
            sol, lam = np.array(solve(sol, min(lam + step, 1.0))).ravel(), min(lam + step, 1.0)
        except RuntimeError:
            step /= 2
            if step < 1.0 / (64 * steps):
                raise SymbeamError(f"exact statics in space: Newton's method did not converge beyond {lam:.4g} of "
                                   f"the load in steps of 1/{steps} and their halves ({basis.describe()}); try more "
                                   "--steps") from None
    return tuple(np.asarray(v) for v in _split(basis, sol, nT))


def stability(solution: SpatialStaticSolution, EA: float | None = None) -> float:
    """The smallest eigenvalue of the total potential's Hessian at an exact solution (N m, per unit
    of the coordinates): positive where the equilibrium is stable, zero at a buckling load."""
    basis, F, EI = solution.basis, solution.force, solution.EI
    EA = 1e6 * EI / basis.length**2 if EA is None else EA
    nT = basis.n_twist if solution.section else 0
    c = ca.SX.sym("c", basis.n_axial + 2 * basis.n_transverse + nT)
    A, B, C, Phi = _split(basis, c, nT)
    total = _energy(basis, EI, EA, solution.section)(A, B, C, Phi) - _tip_work(basis, F, A, B, C)
    H = np.array(ca.Function("h", [c], [ca.hessian(total, c)[0]])(np.concatenate(solution.coordinates)))
    return float(np.linalg.eigvalsh(0.5 * (H + H.T))[0])
