"""The relative equilibrium of the deformation at constant spin (Newton on the AD Jacobian),
and the exact axial stretch of the spinning bar it is checked against."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg

from ...bases import ShapeBasis
from ...beam import Beam
from ...errors import SymbeamError, bad_value
from ...model.hub_beam import HubBeamModel
from .spin import blas_threads, spin_functions, spin_rate


@dataclasses.dataclass(frozen=True)
class SteadyState:
    """Relative equilibrium of the deformation at constant spin.

    Attributes
    ----------
    Omega : float
        Spin rate (rad/s).
    y : ndarray
        Deformation coordinates ``(A, B)`` (``q = (0, y)``, ``qd = (Omega, 0)``).
    iterations : int
        Newton iterations taken.
    residual : float
        ``max |R(y, 0, 0)|`` at the solution (N, the generalised forces).
    torque : float
        Hub torque that holds the spin (0 without gravity: the damping takes nothing at rest
        relative to the hub).
    """

    Omega: float
    y: np.ndarray
    n_axial: int
    basis: ShapeBasis
    iterations: int
    residual: float
    torque: float

    @property
    def A(self) -> np.ndarray:
        return self.y[:self.n_axial]

    @property
    def B(self) -> np.ndarray:
        return self.y[self.n_axial:]

    @property
    def q(self) -> np.ndarray:
        """All coordinates ``(theta = 0, A, B)``."""
        return np.concatenate([[0.0], self.y])

    @property
    def qd(self) -> np.ndarray:
        """All rates ``(Omega, 0, ...)``."""
        out = np.zeros(1 + self.y.size)
        out[0] = self.Omega
        return out

    def axial_stretch(self, x) -> np.ndarray:
        """``w1(x)`` (m)."""
        return self.basis.axial(np.atleast_1d(np.asarray(x, dtype=float))) @ self.A

    def bending_offset(self, x) -> np.ndarray:
        """``w2(x)`` (m): zero for a beam spinning in its plane, up to round-off."""
        return self.basis.transverse(np.atleast_1d(np.asarray(x, dtype=float))) @ self.B

    @property
    def tip_stretch(self) -> float:
        return float(self.axial_stretch(self.basis.length)[0])


def steady_state(model: HubBeamModel, Omega: float | None = None, *, gamma: float | None = None,
                 tol: float = 1e-12, max_iter: int = 30) -> SteadyState:
    """Newton solve of the relative equilibrium at the spin rate ``Omega`` (or ``gamma``).

    Parameters
    ----------
    model : HubBeamModel
    Omega : float, optional
        Spin rate (rad/s); or give the dimensionless ``gamma = Omega / beam.omega_ref``.
    tol : float
        Stop when the Newton step is below ``tol`` times the largest coordinate (or ``tol L``).
    max_iter : int

    Raises
    ------
    SymbeamError
        When the tangent stiffness is singular or Newton does not converge.

    Notes
    -----
    For ``a = 0`` the stretch tends to ``rho Omega^2 (L^2 x / 2 - x^3 / 6) / E`` (the guide's
    model page, the checks of a spinning beam) up to the centrifugal softening of the bar itself, of relative size
    ``(Omega L / c)^2`` with ``c = sqrt(E / rho)`` (:func:`exact_axial_stretch`).
    """
    W = spin_rate(model, Omega, gamma)
    if W != 0 and model.layout.gravity:
        raise bad_value("Omega", W, "0 for a model with gravity (gravity turns in the hub's frame: a spinning hub "
                                    "has no steady state; at rest the steady state is the sagged equilibrium)")
    fns = spin_functions(model)
    m, L = model.n - 1, model.beam.length
    y = np.zeros(m)
    for it in range(1, max_iter + 1):
        r, J = np.array(fns.residual(y, W)).ravel(), fns.K(y, W)
        try:
            with blas_threads(m):
                dy = scipy.linalg.solve(J, -r, assume_a="sym")
        except (np.linalg.LinAlgError, ValueError) as err:
            raise SymbeamError(f"steady state at Omega = {W:g} rad/s: singular tangent stiffness "
                               f"({err}); the spin rate may be at a divergence of this model") from err
        y = y + dy
        if np.max(np.abs(dy), initial=0.0) <= tol * max(np.max(np.abs(y), initial=0.0), L):
            break
    else:
        raise SymbeamError(f"steady state at Omega = {W:g} rad/s: Newton did not converge in "
                           f"{max_iter} iterations (last step {np.max(np.abs(dy)):.3e})")
    r = np.array(fns.residual(y, W)).ravel()
    tau = float(fns.torque(y, W))
    return SteadyState(Omega=W, y=y, n_axial=model.energies.n_axial, basis=model.basis,
                       iterations=it, residual=float(np.max(np.abs(r), initial=0.0)), torque=tau)


def exact_axial_stretch(beam: Beam, Omega: float, x) -> np.ndarray:
    """Exact steady stretch of the spinning bar, ``E S w1'' + rho S Omega^2 (a + x + w1) = 0``.

    With ``w1(0) = 0``, ``w1'(L) = 0`` and ``k = Omega sqrt(rho / E)``::

        w1 = a cos kx + (1 + a k sin kL) sin(kx) / (k cos kL) - (a + x)

    which tends to ``rho Omega^2 (L^2 x / 2 - x^3 / 6) / E`` for ``a = 0`` and small ``kL``.
    """
    x = np.asarray(x, dtype=float)
    a, L = beam.hub_radius, beam.length
    k = abs(Omega) * math.sqrt(beam.rho / beam.E)
    if k * L < 1e-4:  # series, to avoid cancellation
        c = beam.rho * Omega**2 / beam.E
        return c * (a * (L * x - x**2 / 2) + L**2 * x / 2 - x**3 / 6)
    return a * np.cos(k * x) + (1 + a * k * math.sin(k * L)) * np.sin(k * x) / (k * math.cos(k * L)) - (a + x)
