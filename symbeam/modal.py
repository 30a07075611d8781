"""Modal analysis about steady spin: relative equilibrium, linearisation, Campbell diagram.

With the hub turning at the constant rate ``theta' = Omega`` (``theta'' = 0``), the
deformation coordinates ``y = (A, B)`` of :class:`~symbeam.model.HubBeamModel` obey the
rows ``1..n`` of the derived equations, ``R(y, y', y''; Omega) = 0``.

1. **Steady state** (relative equilibrium): ``R(y_s, 0, 0; Omega) = 0``, solved by Newton's
   method on the CasADi expressions (exact Jacobian by AD). For a beam spinning in its own
   plane this is the axial stretch ``w1`` under the centrifugal load and no bending offset
   (``B_s = 0`` by the symmetry ``w2 -> -w2``; the solve does not assume it).
2. **Linearisation** by AD about ``y_s``::

       M dy'' + G dy' + K dy = 0,   M = dR/dy'',  G = dR/dy',  K = dR/dy

   ``M`` is the mass matrix, ``G = -G^T`` the gyroscopic (Coriolis) matrix, which couples the
   axial and in-plane bending motions, and ``K = K_e + K_c - Omega^2 M_0`` the stiffness:
   elastic, centrifugal (geometric) stiffening from the foreshortening term ``wc`` (the
   tension ``rho S Omega^2 int_x^L (a + xi + w1) dxi``), and the spin softening
   ``-Omega^2 M_0`` of in-plane motion (:attr:`Linearisation.K_elastic`,
   :attr:`~Linearisation.K_centrifugal`, :attr:`~Linearisation.K_softening`).
3. **Natural frequencies** from the quadratic (gyroscopic) eigenproblem
   ``(-omega^2 M + i omega G + K) phi = 0`` in the state-space form
   ``[[M, 0], [0, K]] lambda z = [[-G, -K], [K, 0]] z``, ``z = (lambda phi, phi)``. With ``M`` and
   ``K`` positive definite the Cholesky-scaled matrix is real skew-symmetric, so the
   eigenvalues ``lambda = +-i omega`` come out exactly imaginary and accurate to
   ``eps * omega_max`` (``scipy.linalg.eigh`` of a Hermitian matrix). Otherwise (a spin rate
   beyond a divergence, or the ``coupling="zero"`` model) the general eigenproblem is solved
   and :attr:`ModalAnalysis.stable` is False. ``gyroscopic=False`` drops ``G`` on request:
   ``K phi = omega^2 M phi``.

Dimensionless form of the literature (Hodges & Rutkowski 1981, Wright et al. 1982, Yoo &
Shin 1998): ``gamma = Omega / omega_ref``, ``omega_bar = omega / omega_ref`` with
``omega_ref = sqrt(E I / (rho S L^4))`` (:attr:`Beam.omega_ref`), hub radius ratio
``delta = a / L``. The model is extensible, so ``omega_bar(gamma, delta)`` also depends
(weakly) on the slenderness ``L sqrt(S / I)`` (754 for the Wu-Haug beam):
:func:`reference_frequencies` is the inextensible limit without the axial coupling.

Modes are classified by where their kinetic energy is: ``"bending"`` when the transverse
field holds at least half of it, else ``"axial"``. The Campbell diagram shows the first
``k`` bending modes (for a fine mesh the first axial mode lies between bending modes 10 and
11 of the Wu-Haug beam).

Examples
--------
>>> from symbeam.sweep import ModelSpec, model_for
>>> m = modal_analysis(model_for(ModelSpec("fem", 10)), gamma=0.0)
>>> np.round(m.frequencies(3), 3)
array([ 3.516, 22.035, 61.713])
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import weakref
from pathlib import Path
from typing import Sequence

import casadi as ca
import numpy as np
import scipy.linalg

from .bases import ShapeBasis
from .beam import Beam
from .errors import Interrupted, SymbeamError, bad_value
from .model import HubBeamModel
from .sweep import ModelSpec, SweepResult, grid, model_for, sweep

#: Share of the kinetic energy in the transverse field above which a mode is "bending".
BENDING_SHARE = 0.5

#: Largest number of deformation coordinates whose dense eigenproblem runs on one BLAS thread.
SINGLE_THREAD_MAX = 600


def _blas_threads(n: int):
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


# --------------------------------------------------------------------------------------
# CasADi functions of one model (built once, kept as long as the model lives)
@dataclasses.dataclass(frozen=True)
class _Functions:
    """Residual of the deformation rows and its forward derivative, of one model.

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


_FUNCTIONS: "weakref.WeakKeyDictionary[HubBeamModel, _Functions]" = weakref.WeakKeyDictionary()


def _functions(model: HubBeamModel) -> _Functions:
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
    fns = _Functions(
        residual=ca.Function("steady", [y, W], [at_rest(R)], ["y", "Omega"], ["r"]),
        stiffness=stiffness.map(m, "serial"), tangent=tangent.map(3 * m, "serial"),
        torque=ca.Function("hub_torque", [y, W], [at_rest(res[0])], ["y", "Omega"], ["tau"]), n=m)
    _FUNCTIONS[model] = fns
    return fns


def _spin(model: HubBeamModel, Omega, gamma) -> float:
    if (Omega is None) == (gamma is None):
        raise bad_value("Omega/gamma", (Omega, gamma), "exactly one of Omega (rad/s) or gamma (dimensionless)")
    name, value = ("Omega", Omega) if Omega is not None else ("gamma", gamma)
    if not (isinstance(value, (int, float, np.number)) and math.isfinite(value)):
        raise bad_value(name, value, "a finite number")
    return float(Omega) if Omega is not None else float(gamma) * model.beam.omega_ref


# --------------------------------------------------------------------------------------
# 1. steady state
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
        Hub torque that holds the spin (0 for this undamped system).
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
    For ``a = 0`` the stretch tends to ``rho Omega^2 (L^2 x / 2 - x^3 / 6) / E`` (MODEL.md
    section 4) up to the centrifugal softening of the bar itself, of relative size
    ``(Omega L / c)^2`` with ``c = sqrt(E / rho)`` (:func:`exact_axial_stretch`).
    """
    W = _spin(model, Omega, gamma)
    fns = _functions(model)
    m, L = model.n - 1, model.beam.length
    y = np.zeros(m)
    for it in range(1, max_iter + 1):
        r, J = np.array(fns.residual(y, W)).ravel(), fns.K(y, W)
        try:
            with _blas_threads(m):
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


# --------------------------------------------------------------------------------------
# 2. linearisation
@dataclasses.dataclass(frozen=True)
class Linearisation:
    """``M dy'' + G dy' + K dy = 0`` about a steady state (all in the coordinates ``y = (A, B)``).

    ``K_elastic`` is ``K`` at the same ``y`` with ``Omega = 0`` (the strain energy Hessian);
    ``K_softening = -Omega^2 M0`` with ``M0`` the mass matrix (exact at ``B_s = 0``);
    ``K_centrifugal = K - K_elastic - K_softening``, the geometric stiffening.
    """

    steady: SteadyState
    M: np.ndarray
    G: np.ndarray
    K: np.ndarray
    K_elastic: np.ndarray

    @property
    def Omega(self) -> float:
        return self.steady.Omega

    @property
    def K_softening(self) -> np.ndarray:
        return -self.Omega**2 * self.M

    @property
    def K_centrifugal(self) -> np.ndarray:
        return self.K - self.K_elastic - self.K_softening

    @property
    def skew_defect(self) -> float:
        """``||G + G^T|| / ||G||``: 0 up to round-off for this conservative system."""
        n = np.linalg.norm(self.G)
        return float(np.linalg.norm(self.G + self.G.T) / n) if n > 0 else 0.0


def linearise(model: HubBeamModel, Omega: float | None = None, *, gamma: float | None = None,
              steady: SteadyState | None = None) -> Linearisation:
    """Mass, gyroscopic and stiffness matrices about the steady state at ``Omega`` (by AD)."""
    W = _spin(model, Omega, gamma)
    if steady is None:
        steady = steady_state(model, W)
    elif not math.isclose(steady.Omega, W, rel_tol=1e-14, abs_tol=1e-14):
        raise bad_value("steady", f"state at Omega={steady.Omega}", f"the steady state at Omega={W}")
    fns = _functions(model)
    M, G, K = fns.MGK(steady.y, W)
    K_e = fns.K(steady.y, 0.0)
    sym = lambda a: 0.5 * (a + a.T)
    return Linearisation(steady=steady, M=sym(M), G=G, K=sym(K), K_elastic=sym(K_e))


# --------------------------------------------------------------------------------------
# 3. eigenproblem
def _gyroscopic_eig(M, G, K):
    """Eigenpairs of ``(lambda^2 M + lambda G + K) phi = 0``: ``(omega, growth, phi)`` with ``lambda = growth + i omega``.

    With ``M = L_M L_M^T`` and ``K = L_K L_K^T``, the scaled state matrix is the real skew matrix
    ``S = [[-L_M^-1 G L_M^-T, -L_M^-1 L_K], [L_K^T L_M^-T, 0]]`` (formed from the factors, never
    from ``L_K^-1 K``), and ``i S`` is Hermitian.
    """
    n = len(M)
    Gs = 0.5 * (G - G.T)
    try:
        LM = scipy.linalg.cholesky(M, lower=True)
        LK = scipy.linalg.cholesky(K, lower=True)
    except np.linalg.LinAlgError:
        return _general_eig(M, G, K)
    X = scipy.linalg.solve_triangular(LM, Gs, lower=True)
    S11 = scipy.linalg.solve_triangular(LM, X.T, lower=True).T          # L_M^-1 G L_M^-T
    S12 = scipy.linalg.solve_triangular(LM, LK, lower=True)             # L_M^-1 L_K
    S = np.block([[-S11, -S12], [S12.T, np.zeros((n, n))]])
    S = 0.5 * (S - S.T)
    mu, U = scipy.linalg.eigh(1j * S)                                   # S u = lambda u, lambda = -i mu
    keep = mu > 0
    mu, U = mu[keep], U[:, keep]
    z2 = scipy.linalg.solve_triangular(LK, U[n:], lower=True, trans="T")   # phi (smaller residual than z1 / lambda)
    phi = np.conj(z2)                                                   # the pair lambda = +i mu
    return mu, np.zeros(mu.size), phi


def _general_eig(M, G, K):
    n = len(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -G]])
    B = scipy.linalg.block_diag(np.eye(n), M)
    lam, Z = scipy.linalg.eig(A, B)
    ok = np.isfinite(lam)
    lam, Z = lam[ok], Z[:, ok]
    scale = max(np.max(np.abs(lam), initial=0.0), 1e-300)
    keep = (lam.imag > 1e-12 * scale) | ((np.abs(lam.imag) <= 1e-12 * scale) & (lam.real >= 0))
    return lam.imag[keep], lam.real[keep], Z[:n, keep]


def _symmetric_eig(M, K):
    w2, phi = scipy.linalg.eigh(K, M)
    return np.sqrt(np.clip(w2, 0, None)), np.sqrt(np.clip(-w2, 0, None)), phi.astype(complex)


@dataclasses.dataclass(frozen=True)
class ModalAnalysis:
    """Natural frequencies and modes about steady spin.

    Attributes
    ----------
    linearisation : Linearisation
    omega : ndarray
        Natural frequencies (rad/s), ascending: ``Im lambda`` of ``lambda = growth + i omega``.
    growth : ndarray
        ``Re lambda`` (1/s): 0 for a stable mode.
    vectors : ndarray
        Complex mode vectors in ``y`` (one column a mode), scaled so that the larger field is
        1 (real, positive) where its magnitude is largest; the motion is ``Re(phi e^{i omega t})``.
    bending_share : ndarray
        Share of each mode's kinetic energy in the transverse field.
    gyroscopic : bool
        False when ``G`` was dropped on request.
    """

    linearisation: Linearisation
    beam: Beam
    basis: ShapeBasis
    omega: np.ndarray
    growth: np.ndarray
    vectors: np.ndarray
    bending_share: np.ndarray
    gyroscopic: bool

    # ---- spin and units ---------------------------------------------------------------
    @property
    def Omega(self) -> float:
        return self.linearisation.Omega

    @property
    def omega_ref(self) -> float:
        """``sqrt(E I / (rho S L^4))`` (rad/s)."""
        return self.beam.omega_ref

    @property
    def gamma(self) -> float:
        return self.Omega / self.omega_ref

    @property
    def delta(self) -> float:
        return self.beam.hub_radius / self.beam.length

    @property
    def omega_bar(self) -> np.ndarray:
        return self.omega / self.omega_ref

    @property
    def steady(self) -> SteadyState:
        return self.linearisation.steady

    @property
    def stable(self) -> bool:
        """All modes oscillate without growth (``K`` positive definite, or gyroscopically stable)."""
        return bool(np.all(np.abs(self.growth) <= 1e-9 * max(np.max(self.omega, initial=0.0), 1e-300)))

    # ---- classification -----------------------------------------------------------------
    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple("bending" if s >= BENDING_SHARE else "axial" for s in self.bending_share)

    def indices(self, kind: str = "bending") -> np.ndarray:
        """Mode numbers (indices into :attr:`omega`) of one kind, ascending in frequency."""
        if kind not in ("bending", "axial", "all"):
            raise bad_value("kind", kind, "'bending', 'axial' or 'all'")
        return np.array([i for i, k in enumerate(self.kinds) if kind in ("all", k)], dtype=int)

    def frequencies(self, count: int | None = None, kind: str = "bending", dimensionless: bool = True) -> np.ndarray:
        """The first ``count`` frequencies of ``kind`` (``omega_bar``, or rad/s)."""
        idx = self.indices(kind)
        count = len(idx) if count is None else count
        if not (isinstance(count, (int, np.integer)) and 1 <= count <= len(idx)):
            raise bad_value("count", count, f"an integer in [1, {len(idx)}] ({kind} modes of this basis)")
        values = self.omega_bar if dimensionless else self.omega
        return values[idx[:count]]

    # ---- shapes ---------------------------------------------------------------------------
    def shape(self, mode: int, x, kind: str = "bending") -> tuple[np.ndarray, np.ndarray]:
        """``(w1(x), w2(x))`` of the ``mode``-th (0-based) mode of ``kind``, complex.

        Bending modes are real up to the small axial part that the gyroscopic coupling puts
        in quadrature (imaginary); ``w2`` of bending mode 0 is 1 at the tip.
        """
        i = self._index(mode, kind)
        x = np.atleast_1d(np.asarray(x, dtype=float))
        nA = self.steady.n_axial
        phi = self.vectors[:, i]
        return self.basis.axial(x) @ phi[:nA], self.basis.transverse(x) @ phi[nA:]

    def initial_state(self, mode: int, amplitude: float, kind: str = "bending") -> tuple[np.ndarray, np.ndarray]:
        """``(q0, qd0)`` of the model: the steady state plus ``amplitude * Re(phi e^{i omega t})`` at ``t = 0``.

        ``amplitude`` is in metres of the mode's larger field at its maximum.
        """
        i = self._index(mode, kind)
        phi = amplitude * self.vectors[:, i]
        q = self.steady.q + np.concatenate([[0.0], phi.real])
        qd = self.steady.qd + np.concatenate([[0.0], (1j * self.omega[i] * phi).real])
        return q, qd

    def _index(self, mode: int, kind: str) -> int:
        idx = self.indices(kind)
        if not (isinstance(mode, (int, np.integer)) and 0 <= mode < len(idx)):
            raise bad_value("mode", mode, f"an integer in [0, {len(idx) - 1}] ({kind} modes)")
        return int(idx[mode])

    def table(self, count: int = 6) -> str:
        count = min(count, len(self.omega))
        lines = [f"# gamma = {self.gamma:.4g} (Omega = {self.Omega:.6g} rad/s), delta = {self.delta:g}, "
                 f"{'gyroscopic' if self.gyroscopic else 'without gyroscopic matrix'}",
                 f"{'mode':>4} {'kind':>8} {'omega_bar':>12} {'omega rad/s':>12} {'bending share':>14}"]
        for i in range(count):
            lines.append(f"{i + 1:4d} {self.kinds[i]:>8} {self.omega_bar[i]:12.5f} {self.omega[i]:12.5f} "
                         f"{self.bending_share[i]:14.6f}")
        return "\n".join(lines)


def modal_analysis(model: HubBeamModel, Omega: float | None = None, *, gamma: float | None = None,
                   gyroscopic: bool = True, linearisation: Linearisation | None = None) -> ModalAnalysis:
    """Natural frequencies and modes of ``model`` about steady spin at ``Omega`` (or ``gamma``).

    Parameters
    ----------
    model : HubBeamModel
        Its beam's ``hub_radius`` sets ``delta = a / L``.
    Omega, gamma : float
        Spin rate in rad/s, or dimensionless (exactly one of them).
    gyroscopic : bool
        Keep the gyroscopic matrix (default). ``False`` solves ``K phi = omega^2 M phi``
        instead: the common simplification, offered to measure what it changes.
    linearisation : Linearisation, optional
        Reuse matrices already computed at this spin rate.

    Returns
    -------
    ModalAnalysis
    """
    W = _spin(model, Omega, gamma)
    lin = linearisation if linearisation is not None else linearise(model, W)
    if not math.isclose(lin.Omega, W, rel_tol=1e-14, abs_tol=1e-14):
        raise bad_value("linearisation", f"at Omega={lin.Omega}", f"a linearisation at Omega={W}")
    with _blas_threads(len(lin.M)):
        if gyroscopic:
            omega, growth, phi = _gyroscopic_eig(lin.M, lin.G, lin.K)
        else:
            omega, growth, phi = _symmetric_eig(lin.M, lin.K)
    order = np.lexsort((growth, omega))
    omega, growth, phi = omega[order], growth[order], phi[:, order]
    nA = lin.steady.n_axial
    MA, MB = lin.M[:nA, :nA], lin.M[nA:, nA:]
    eA = np.real(np.einsum("ij,ik,kj->j", phi[:nA].conj(), MA, phi[:nA]))
    eB = np.real(np.einsum("ij,ik,kj->j", phi[nA:].conj(), MB, phi[nA:]))
    share = eB / np.where(eA + eB > 0, eA + eB, 1.0)
    phi = _normalise(model.basis, phi, nA, share)
    return ModalAnalysis(linearisation=lin, beam=model.beam, basis=model.basis, omega=omega, growth=growth,
                         vectors=phi, bending_share=share, gyroscopic=bool(gyroscopic))


def _normalise(basis: ShapeBasis, phi: np.ndarray, nA: int, share: np.ndarray) -> np.ndarray:
    x = np.linspace(0.0, basis.length, 401)
    w1, w2 = basis.axial(x) @ phi[:nA], basis.transverse(x) @ phi[nA:]
    out = phi.copy()
    for j in range(phi.shape[1]):
        w = w2[:, j] if share[j] >= BENDING_SHARE else w1[:, j]
        k = int(np.argmax(np.abs(w)))
        if abs(w[k]) > 0:
            out[:, j] = phi[:, j] / w[k]
    return out


# --------------------------------------------------------------------------------------
# references and measurement
def _cheb(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev points on [-1, 1] (x_0 = 1) and the differentiation matrix (Trefethen)."""
    x = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.hstack([2.0, np.ones(n - 1), 2.0]) * (-1.0) ** np.arange(n + 1)
    dX = x[:, None] - x[None, :]
    D = np.outer(c, 1 / c) / (dX + np.eye(n + 1))
    return x, D - np.diag(D.sum(axis=1))


def reference_frequencies(gamma: float, delta: float = 0.0, count: int = 3, inplane: bool = True,
                          n: int | None = None) -> np.ndarray:
    """``omega_bar`` of the linear, inextensible rotating cantilever, by Chebyshev collocation.

    Solves, on ``xi = x / L``, with ``w(0) = w'(0) = w''(1) = w'''(1) = 0``::

        w'''' - (T w')' - s gamma^2 w = omega_bar^2 w,   T = gamma^2 (delta (1 - xi) + (1 - xi^2) / 2)

    ``s = 1`` for in-plane (chordwise) bending, the motion of this planar model, ``s = 0``
    for out-of-plane (flapwise) bending: the in-plane values are ``sqrt(flap^2 - gamma^2)``.
    This is the model of the classical tables (flapwise, delta = 0: 3.6816 at gamma = 1,
    11.2023 at gamma = 10), without the axial stretch and the gyroscopic axial coupling
    that :func:`modal_analysis` includes; it is independent of every shape basis.

    ``n`` Chebyshev intervals (default ``max(24, 4 count + 8)``): the first modes are then
    accurate to about 1e-9 relative (checked against shooting with a tight ODE solver); more
    points do not help, the round-off of the fourth-derivative matrix grows like ``n^8``.
    """
    n = max(24, 4 * count + 8) if n is None else n
    x, D = _cheb(n)
    xi = (x + 1) / 2
    D1 = 2 * D
    D2, D3 = D1 @ D1, D1 @ D1 @ D1
    T = gamma**2 * (delta * (1 - xi) + (1 - xi**2) / 2)
    A = D2 @ D2 - D1 @ (T[:, None] * D1) - (gamma**2 if inplane else 0.0) * np.eye(n + 1)
    B = np.eye(n + 1)
    # x_0 = 1 is the free end (xi = 1), x_n = -1 the clamped root (xi = 0)
    for row, cond in ((n, np.eye(n + 1)[n]), (n - 1, D1[n]), (0, D2[0]), (1, D3[0])):
        A[row], B[row] = cond, 0.0
    lam = scipy.linalg.eigvals(A, B)
    lam = np.sort(lam[np.isfinite(lam) & (np.abs(lam.imag) < 1e-6 * np.abs(lam))].real)
    lam = lam[lam > 0]
    return np.sqrt(lam[:count])


def measured_frequency(t, y) -> float:
    """Angular frequency (rad/s) of an oscillating signal from its upward zero crossings.

    The crossings of ``y - (max + min)/2`` are located by linear interpolation and their
    times fitted by a straight line ``t_k = t_0 + k T`` (least squares); returns ``2 pi / T``.
    Needs at least three crossings.
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    y = y - 0.5 * (y.max() + y.min())
    i = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    if len(i) < 3:
        raise bad_value("y", f"{len(i)} upward zero crossings", "a signal with at least 3 periods' crossings")
    tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    period = np.polyfit(np.arange(len(tc)), tc, 1)[0]
    return float(2 * np.pi / period)


# --------------------------------------------------------------------------------------
# 4. Campbell diagram and convergence study (written with symbeam.sweep)
def _campbell_point(spec: ModelSpec, gamma: float, modes: int, gyroscopic: bool) -> dict:
    model = model_for(spec)
    m = modal_analysis(model, gamma=float(gamma), gyroscopic=gyroscopic)
    axial = m.indices("axial")
    return {"omega_bar": m.frequencies(modes).tolist(), "dofs": model.dofs, "raw_dofs": model.basis.raw_dofs,
            "first_axial": float(m.omega_bar[axial[0]]) if len(axial) else None,
            "tip_stretch": m.steady.tip_stretch, "stable": m.stable}


@dataclasses.dataclass(frozen=True)
class CampbellDiagram:
    """Frequencies of the first ``k`` bending modes over spin rates.

    Attributes
    ----------
    gamma : ndarray
        Dimensionless spin rates.
    omega_bar : ndarray
        Shape ``(len(gamma), k)``.
    spec : ModelSpec
    dofs, raw_dofs : int
        Deformation coordinates of the model (axial + transverse) and the basis's raw DOFs.
    gyroscopic : bool
    sweep : SweepResult
        Where and how long the points ran.
    """

    gamma: np.ndarray
    omega_bar: np.ndarray
    spec: ModelSpec
    dofs: int
    raw_dofs: int
    gyroscopic: bool
    first_axial: np.ndarray
    stable: np.ndarray
    sweep: SweepResult
    errors: tuple = ()      # None, or why the point at that gamma has no frequencies (NaN)

    @property
    def omega_ref(self) -> float:
        return self.spec.beam.omega_ref

    @property
    def Omega(self) -> np.ndarray:
        """Spin rates (rad/s)."""
        return self.gamma * self.omega_ref

    @property
    def omega(self) -> np.ndarray:
        """Frequencies (rad/s)."""
        return self.omega_bar * self.omega_ref

    @property
    def label(self) -> str:
        return f"{self.spec.label()} ({self.dofs} DOFs)"

    def table(self) -> str:
        k = self.omega_bar.shape[1]
        coupling = "" if self.spec.coupling == "full" else f", coupling {self.spec.coupling}"
        head = [f"# Campbell diagram, {self.label}{coupling}, delta = {self.spec.delta:g}, "
                + ("gyroscopic" if self.gyroscopic else "without gyroscopic matrix")
                + f"; omega_bar = omega / {self.omega_ref:.6g} rad/s",
                f"{'gamma':>7} " + " ".join(f"{f'mode {i + 1}':>10}" for i in range(k))]
        rows = [f"{g:7.3f} " + " ".join(f"{w:10.4f}" for w in ws) for g, ws in zip(self.gamma, self.omega_bar)]
        return "\n".join(head + rows)

    def to_dict(self) -> dict:
        """The CLI's JSON: ``gamma``, ``omega_bar`` (a list of modes per gamma), ``basis``, ``dofs``, ..."""
        return {"gamma": self.gamma.tolist(), "omega_bar": self.omega_bar.tolist(),
                "basis": self.spec.basis, "size": self.spec.size, "dofs": self.dofs, "raw_dofs": self.raw_dofs,
                "delta": self.spec.delta, "gyroscopic": self.gyroscopic, "coupling": self.spec.coupling,
                "omega_ref": self.omega_ref, "stable": self.stable.tolist(),
                "first_axial_omega_bar": [None if np.isnan(v) else float(v) for v in self.first_axial],
                "sweep": {"executor": self.sweep.executor, "seconds": self.sweep.seconds,
                          "workers": len(self.sweep.workers)},
                "errors": [None if e is None else str(e) for e in self.errors]}

    def save_json(self, path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=1))
        return path

    def plot(self, path=None, reference: bool = False):
        """The diagram as a figure (saved as PNG when ``path`` is given)."""
        return plot_campbell([self], path, reference=reference)


def campbell(spec: ModelSpec, gamma: Sequence[float], modes: int = 3, *, gyroscopic: bool = True,
             executor=None) -> CampbellDiagram:
    """Campbell diagram of the first ``modes`` bending modes over the spin rates ``gamma``.

    Parameters
    ----------
    spec : ModelSpec
        The model (``spec.with_delta(delta)`` for a hub of radius ``delta L``).
    gamma : sequence of float
        Dimensionless spin rates ``Omega / omega_ref``.
    modes : int
        Number of bending modes.
    gyroscopic : bool
        Keep the gyroscopic matrix (default).
    executor : concurrent.futures.Executor, optional
        See :func:`symbeam.sweep.sweep`; each worker derives the model once.
    """
    if not isinstance(spec, ModelSpec):
        raise bad_value("spec", spec, "a symbeam.sweep.ModelSpec, e.g. ModelSpec('nspim', 41)")
    if not (isinstance(modes, (int, np.integer)) and modes >= 1):
        raise bad_value("modes", modes, "an integer >= 1")
    gamma = np.atleast_1d(np.asarray(gamma, dtype=float))
    if gamma.ndim != 1 or gamma.size == 0 or not np.all(np.isfinite(gamma)):
        raise bad_value("gamma", gamma, "a non-empty sequence of finite spin rates")
    try:     # a failing gamma keeps the others: NaN frequencies there, the reason in .errors
        res = sweep(_campbell_point, grid(gamma=gamma.tolist()), on_error="keep", executor=executor,
                    fixed={"spec": spec, "modes": int(modes), "gyroscopic": bool(gyroscopic)})
    except Interrupted as err:
        err.partial = _diagram(spec, gamma, modes, gyroscopic, err.partial)
        raise
    return _diagram(spec, gamma, modes, gyroscopic, res)


def _diagram(spec, gamma, modes, gyroscopic, res: SweepResult) -> CampbellDiagram:
    if len(res.failed) == len(res.points) and not isinstance(res.errors[0], KeyboardInterrupt):
        res.raise_errors()
    gap = {"omega_bar": [np.nan] * modes, "first_axial": None, "stable": False, "dofs": 0, "raw_dofs": 0}
    values = [gap if v is None else v for v in res.values]
    some = next((v for v in values if v is not gap), gap)
    return CampbellDiagram(
        gamma=gamma, omega_bar=np.array([v["omega_bar"] for v in values]), spec=spec, dofs=some["dofs"],
        raw_dofs=some["raw_dofs"], gyroscopic=bool(gyroscopic),
        first_axial=np.array([np.nan if v["first_axial"] is None else v["first_axial"] for v in values]),
        stable=np.array([v["stable"] for v in values]), sweep=res, errors=res.errors)


def plot_campbell(diagrams: Sequence[CampbellDiagram], path=None, labels: Sequence[str] | None = None,
                  reference: bool = False):
    """Campbell diagrams on one axes; ``reference`` adds :func:`reference_frequencies` (dotted)."""
    from matplotlib.figure import Figure

    from .plotting import save_figure

    fig = Figure(figsize=(6.4, 4.8))
    ax = fig.add_subplot()
    styles = ["-", "--", "-.", ":"]
    labels = labels or [d.label for d in diagrams]
    for j, (d, lab) in enumerate(zip(diagrams, labels)):
        for i in range(d.omega_bar.shape[1]):
            ax.plot(d.gamma, d.omega_bar[:, i], styles[j % 4], color=f"C{i}", marker="o", ms=3,
                    label=f"{lab}" if i == 0 else None)
    if diagrams:
        g = np.linspace(min(d.gamma.min() for d in diagrams), max(d.gamma.max() for d in diagrams), 101)
        if reference:
            d0 = diagrams[0]
            ref = np.array([reference_frequencies(x, d0.spec.delta, d0.omega_bar.shape[1]) for x in g])
            for i in range(ref.shape[1]):
                ax.plot(g, ref[:, i], ":", color="k", lw=0.9, label="inextensible reference" if i == 0 else None)
        ax.plot(g, g, color="0.6", lw=0.8, label=r"$\bar\omega = \gamma$ (1/rev)")
    ax.set_xlabel(r"spin rate $\gamma = \Omega L^2 \sqrt{\rho S / E I}$")
    ax.set_ylabel(r"$\bar\omega = \omega L^2 \sqrt{\rho S / E I}$")
    ax.set_title("Campbell diagram: in-plane bending modes about steady spin", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path, dpi=120)


def _convergence_point(basis: str, size, gamma: float, beam: Beam, coupling: str, modes: int,
                       gyroscopic: bool) -> dict:
    spec = ModelSpec(basis, size, beam, coupling)
    m = modal_analysis(model_for(spec), gamma=float(gamma), gyroscopic=gyroscopic)
    return {"omega_bar": m.frequencies(modes).tolist(), "dofs": model_for(spec).dofs}


@dataclasses.dataclass(frozen=True)
class ConvergenceStudy:
    """Bending frequencies of one basis under refinement, at several spin rates.

    ``omega_bar`` has shape ``(len(sizes), len(gamma), modes)``; ``reference`` (``(len(gamma), modes)``)
    is :func:`reference_frequencies`, the inextensible limit (exact at ``gamma = 0``).
    """

    basis: str
    sizes: tuple
    dofs: tuple
    gamma: np.ndarray
    omega_bar: np.ndarray
    reference: np.ndarray
    sweep: SweepResult

    @property
    def relative_error(self) -> np.ndarray:
        return self.omega_bar / self.reference[None] - 1.0

    def table(self) -> str:
        k = self.omega_bar.shape[2]
        lines = [f"# convergence of {self.basis}: omega_bar and (relative difference to the inextensible reference)",
                 f"{'gamma':>6} {'size':>5} {'dofs':>5} " + " ".join(f"{f'mode {i + 1}':>22}" for i in range(k))]
        for j, g in enumerate(self.gamma):
            for s, d, w, e in zip(self.sizes, self.dofs, self.omega_bar[:, j], self.relative_error[:, j]):
                lines.append(f"{g:6.2f} {s:5d} {d:5d} " + " ".join(f"{a:10.5f} ({b:+9.2e})" for a, b in zip(w, e)))
            lines.append(f"{g:6.2f} {'ref':>5} {'':>5} " + " ".join(f"{a:10.5f} {'':11}" for a in self.reference[j]))
        return "\n".join(lines)


def convergence_study(basis: str, sizes: Sequence[int], gamma: Sequence[float] = (0.0,), modes: int = 3, *,
                      beam: Beam | str = "wu-haug", delta: float | None = None, coupling: str = "full",
                      gyroscopic: bool = True, executor=None) -> ConvergenceStudy:
    """Frequencies of ``basis`` for every size and spin rate, one sweep over the grid ``size x gamma``."""
    beam = Beam.named(beam) if isinstance(beam, str) else beam
    if delta is not None:
        beam = ModelSpec(basis, int(sizes[0]), beam).with_delta(delta).beam
    sizes = tuple(int(s) for s in sizes)
    gamma = np.atleast_1d(np.asarray(gamma, dtype=float))
    res = sweep(_convergence_point, grid(size=list(sizes), gamma=gamma.tolist()),
                fixed={"basis": basis, "beam": beam, "coupling": coupling, "modes": int(modes),
                       "gyroscopic": bool(gyroscopic)}, executor=executor)
    w = np.array([v["omega_bar"] for v in res.values]).reshape(len(sizes), len(gamma), modes)
    dofs = tuple(res.values[i * len(gamma)]["dofs"] for i in range(len(sizes)))
    ref = np.array([reference_frequencies(g, beam.hub_radius / beam.length, modes) for g in gamma])
    return ConvergenceStudy(basis=basis, sizes=sizes, dofs=dofs, gamma=gamma, omega_bar=w, reference=ref, sweep=res)
