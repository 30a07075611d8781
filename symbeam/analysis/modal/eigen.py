"""Linearisation about the steady state (``M``, ``G``, ``K`` by AD) and the gyroscopic
eigenproblem: natural frequencies and modes about steady spin (see :mod:`symbeam.analysis.modal`)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg

from ...bases import ShapeBasis
from ...beam import Beam
from ...errors import bad_value
from ...model.hub_beam import HubBeamModel
from .spin import blas_threads, spin_functions, spin_rate
from .families import BENDING_SHARE, decoupled, normalise
from .steady import SteadyState, steady_state


# --------------------------------------------------------------------------------------
# 2. linearisation
@dataclasses.dataclass(frozen=True)
class Linearisation:
    """``M dy'' + G dy' + K dy = 0`` about a steady state (all in the coordinates ``y = (A, B)``).

    ``K_elastic`` is ``K`` at the same ``y`` with ``Omega = 0`` (the strain energy Hessian);
    ``K_softening = -Omega^2 M0`` with ``M0`` the mass matrix (exact at ``B_s = 0``);
    ``K_centrifugal = K - K_elastic - K_softening``, the geometric stiffening. ``G = dR/dy'`` is
    the gyroscopic matrix, skew, plus with structural damping the damping matrix :attr:`D`, its
    symmetric part (for the linear strains ``D = (d_eps / E S) K_axial + (d_K / E I) K_bending``).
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
    def D(self) -> np.ndarray:
        """The damping matrix, ``(G + G^T) / 2``: 0 up to round-off without damping."""
        return 0.5 * (self.G + self.G.T)

    @property
    def skew_defect(self) -> float:
        """``||G + G^T|| / ||G||``: 0 up to round-off for an undamped (conservative) system."""
        n = np.linalg.norm(self.G)
        return float(np.linalg.norm(self.G + self.G.T) / n) if n > 0 else 0.0


def linearise(model: HubBeamModel, Omega: float | None = None, *, gamma: float | None = None,
              steady: SteadyState | None = None) -> Linearisation:
    """Mass, gyroscopic and stiffness matrices about the steady state at ``Omega`` (by AD)."""
    W = spin_rate(model, Omega, gamma)
    if steady is None:
        steady = steady_state(model, W)
    elif not math.isclose(steady.Omega, W, rel_tol=1e-14, abs_tol=1e-14):
        raise bad_value("steady", f"state at Omega={steady.Omega}", f"the steady state at Omega={W}")
    fns = spin_functions(model)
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
        Natural frequencies (rad/s), ascending: ``Im lambda`` of ``lambda = growth + i omega``
        (damped: the damped frequencies; a mode damped past oscillation is left out).
    growth : ndarray
        ``Re lambda`` (1/s): 0 for an undamped stable mode, negative for a damped one.
    vectors : ndarray
        Complex mode vectors in ``y`` (one column a mode), scaled so that the larger field is
        1 (real, positive) where its magnitude is largest; the motion is ``Re(phi e^{i omega t})``.
    bending_share : ndarray
        Share of each mode's kinetic energy in the transverse field.
    gyroscopic : bool
        False when ``G`` was dropped on request.
    mounts, blocks : tuple
        The beams (:class:`~symbeam.model.structure.Mount`) and their axial and transverse coordinates
        in ``y`` (:attr:`HubBeamModel.field_blocks <symbeam.model.hub_beam.HubBeamModel.field_blocks>`).
    flap_share : ndarray or None
        A 3-D model's: the share of each mode's kinetic energy in the flapwise field (then
        ``bending_share`` holds both transverse fields, and :attr:`kinds` names the families
        ``"flap"``, ``"lag"`` and ``"axial"``); ``None`` for a planar model.
    flap_blocks : tuple
        A 3-D model's flapwise coordinates of each beam in ``y``.
    twist_share, twist_blocks :
        With the section's frame: the share of each mode's kinetic energy in the twist field and
        each beam's twist coordinates in ``y``; :attr:`kinds` then names the family holding the
        most of each mode's kinetic energy, ``"torsion"`` for the twist.
    """

    linearisation: Linearisation
    beam: Beam
    basis: ShapeBasis
    omega: np.ndarray
    growth: np.ndarray
    vectors: np.ndarray
    bending_share: np.ndarray
    gyroscopic: bool
    mounts: tuple = ()
    blocks: tuple = ()
    flap_share: np.ndarray | None = None
    flap_blocks: tuple = ()
    twist_share: np.ndarray | None = None
    twist_blocks: tuple = ()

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
        """No mode grows (``K`` positive definite, or gyroscopically stable; damped modes decay)."""
        return bool(np.all(self.growth <= 1e-9 * max(np.max(self.omega, initial=0.0), 1e-300)))

    @property
    def damping_ratio(self) -> np.ndarray:
        """``zeta = -Re lambda / |lambda|`` of each mode (0 undamped): a bending mode of the linear
        strains at rest has ``zeta = d_K omega_n / (2 E I)``."""
        return -self.growth / np.hypot(self.growth, self.omega)

    def damping_ratios(self, count: int | None = None, kind: str = "bending") -> np.ndarray:
        """:attr:`damping_ratio` of the first ``count`` modes of ``kind`` (see :meth:`frequencies`)."""
        idx = self.indices(kind)
        return self.damping_ratio[idx[:len(idx) if count is None else count]]

    # ---- classification -----------------------------------------------------------------
    @property
    def kinds(self) -> tuple[str, ...]:
        """Each mode's family: ``"bending"`` or ``"axial"`` (planar); ``"flap"``, ``"lag"`` or
        ``"axial"`` (3-D: the field that holds the most of its kinetic energy, the transverse
        ones together against the axial one first)."""
        if self.flap_share is None:
            return tuple("bending" if s >= BENDING_SHARE else "axial" for s in self.bending_share)
        if self.twist_share is not None:
            shares = np.vstack([1 - self.bending_share - self.twist_share, self.flap_share,
                                self.bending_share - self.flap_share, self.twist_share])
            return tuple(("axial", "flap", "lag", "torsion")[k] for k in np.argmax(shares, axis=0))
        return tuple("axial" if s < BENDING_SHARE else "flap" if 2 * f >= s else "lag"
                     for s, f in zip(self.bending_share, self.flap_share))

    @property
    def family_names(self) -> tuple[str, ...]:
        """The kinds :meth:`indices` takes: ``bending`` (3-D: ``flap`` and ``lag`` together),
        ``axial``, ``all`` and, in 3-D, ``flap`` and ``lag`` (and ``torsion`` with the section's frame)."""
        return ("bending", "axial", "all") + (("flap", "lag") if self.flap_share is not None else ()) \
            + (("torsion",) if self.twist_share is not None else ())

    def indices(self, kind: str = "bending") -> np.ndarray:
        """Mode numbers (indices into :attr:`omega`) of one kind, ascending in frequency."""
        if kind not in self.family_names:
            raise bad_value("kind", kind, " or ".join(repr(k) for k in self.family_names))
        match = lambda k: kind in ("all", k) or (kind == "bending" and k in ("flap", "lag"))
        return np.array([i for i, k in enumerate(self.kinds) if match(k)], dtype=int)

    def families(self, count: int | None = None) -> dict:
        """A 3-D model's ``omega_bar`` of each family, ascending (the first ``count`` of each, or all):
        ``flap``, ``lag``, ``axial`` (and ``torsion`` with the section's frame)."""
        if self.flap_share is None:
            raise bad_value("families", "of a planar model", "a 3-D model's (dims=3); a planar one has "
                            "frequencies(kind='bending') and frequencies(kind='axial')")
        kinds = ("flap", "lag", "axial") + (("torsion",) if self.twist_share is not None else ())
        return {k: self.omega_bar[self.indices(k)[:count]] for k in kinds}

    def frequencies(self, count: int | None = None, kind: str = "bending", dimensionless: bool = True) -> np.ndarray:
        """The first ``count`` frequencies of ``kind`` (``omega_bar``, or rad/s)."""
        idx = self.indices(kind)
        count = len(idx) if count is None else count
        if not (isinstance(count, (int, np.integer)) and not isinstance(count, bool) and 1 <= count <= len(idx)):
            raise bad_value("count", count, f"an integer in [1, {len(idx)}] (the {kind} modes of this model that "
                            "oscillate)" if len(idx) else f"none: no {kind} mode of this model oscillates (all "
                            "overdamped by its structural damping, or none in its basis)")
        values = self.omega_bar if dimensionless else self.omega
        return values[idx[:count]]

    # ---- shapes ---------------------------------------------------------------------------
    def shape(self, mode: int, x, kind: str = "bending", beam: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """``(w1(x), w2(x))`` of the ``mode``-th (0-based) mode of ``kind``, complex, on the beam
        of index ``beam`` (0: the first); a 3-D model's ``(w1, w2, w3)`` (and the twist ``phi``
        with the section's frame).

        Bending modes are real up to the small axial part that the gyroscopic coupling puts
        in quadrature (imaginary); ``w2`` of bending mode 0 is 1 at the tip (of the beam that
        moves most, of several).
        """
        i = self._index(mode, kind)
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if not (isinstance(beam, (int, np.integer)) and not isinstance(beam, bool) and 0 <= beam < len(self.blocks)):
            raise bad_value("beam", beam, f"an index in [0, {len(self.blocks) - 1}]")
        ia, ib = self.blocks[beam]
        basis, phi = self.mounts[beam].basis, self.vectors[:, i]
        flap = (basis.transverse(x) @ phi[self.flap_blocks[beam]],) if self.flap_blocks else ()
        twist = (basis.twist_sparse(x) @ phi[self.twist_blocks[beam]],) if self.twist_blocks else ()
        return (basis.axial(x) @ phi[ia], basis.transverse(x) @ phi[ib]) + flap + twist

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
        if not (isinstance(mode, (int, np.integer)) and not isinstance(mode, bool) and 0 <= mode < len(idx)):
            raise bad_value("mode", mode, f"an integer in [0, {len(idx) - 1}] ({kind} modes)")
        return int(idx[mode])

    def table(self, count: int = 6) -> str:
        count = min(count, len(self.omega))
        damped = bool(np.any(self.growth < 0))
        lines = [f"# gamma = {self.gamma:.4g} (Omega = {self.Omega:.6g} rad/s), delta = {self.delta:g}, "
                 f"{'gyroscopic' if self.gyroscopic else 'without gyroscopic matrix'}",
                 f"{'mode':>4} {'kind':>8} {'omega_bar':>12} {'omega rad/s':>12} {'bending share':>14}"
                 + (f" {'zeta':>10}" if damped else "")]
        for i in range(count):
            lines.append(f"{i + 1:4d} {self.kinds[i]:>8} {self.omega_bar[i]:12.5f} {self.omega[i]:12.5f} "
                         f"{self.bending_share[i]:14.6f}" + (f" {self.damping_ratio[i]:10.3e}" if damped else ""))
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
        instead: the common simplification, offered to measure what it changes (a damped model
        keeps its damping matrix). With damping the eigenproblem is
        ``(lambda^2 M + lambda G + K) phi = 0`` in state-space form: complex eigenvalues
        ``lambda = growth + i omega`` and the damping ratios :attr:`ModalAnalysis.damping_ratio`.
    linearisation : Linearisation, optional
        Reuse matrices already computed at this spin rate.

    Returns
    -------
    ModalAnalysis
    """
    W = spin_rate(model, Omega, gamma)
    lin = linearisation if linearisation is not None else linearise(model, W)
    if not math.isclose(lin.Omega, W, rel_tol=1e-14, abs_tol=1e-14):
        raise bad_value("linearisation", f"at Omega={lin.Omega}", f"a linearisation at Omega={W}")
    damped = np.abs(lin.D).max(initial=0.0) > 1e-12 * max(np.abs(lin.G).max(initial=0.0), 1e-300) \
        and getattr(model, "damped", False)
    def solve(M, G, D, K):
        with blas_threads(len(M)):
            if damped:                     # complex eigenvalues: the state-space form (the damping is kept)
                return _general_eig(M, G if gyroscopic else D, K)
            return _gyroscopic_eig(M, G, K) if gyroscopic else _symmetric_eig(M, K)

    blocks, mounts, flap_blocks = model.field_blocks, model.structure.mounts, model.flap_blocks
    twist_blocks = model.twist_blocks
    parts = decoupled(lin, [np.concatenate(b) for b in (flap_blocks, twist_blocks) if b]) if flap_blocks \
        else [np.arange(len(lin.M))]
    omega, growth, phi = np.zeros(0), np.zeros(0), np.zeros((len(lin.M), 0), dtype=complex)
    for idx in parts:                  # the flapwise block alone where nothing couples it
        sub = np.ix_(idx, idx)
        w, g, v = solve(lin.M[sub], lin.G[sub], lin.D[sub], lin.K[sub])
        full = np.zeros((len(lin.M), v.shape[1]), dtype=complex)
        full[idx] = v
        omega, growth, phi = np.r_[omega, w], np.r_[growth, g], np.hstack([phi, full])
    order = np.lexsort((growth, omega))
    omega, growth, phi = omega[order], growth[order], phi[:, order]
    ax, tr = (np.concatenate([b[f] for b in blocks]) for f in (0, 1))
    energy = lambda idx: np.real(np.einsum("ij,ik,kj->j", phi[idx].conj(), lin.M[np.ix_(idx, idx)], phi[idx]))
    eA, eB = energy(ax), energy(tr)
    eF = energy(np.concatenate(flap_blocks)) if flap_blocks else 0.0 * eB
    eT = energy(np.concatenate(twist_blocks)) if twist_blocks else 0.0 * eB
    total = np.where(eA + eB + eF + eT > 0, eA + eB + eF + eT, 1.0)
    share = (eB + eF) / total
    phi = normalise(mounts, blocks, phi, share, flap_blocks, twist_blocks, eT / total)
    return ModalAnalysis(linearisation=lin, beam=model.beam, basis=model.basis, omega=omega, growth=growth,
                         vectors=phi, bending_share=share, gyroscopic=bool(gyroscopic), mounts=mounts, blocks=blocks,
                         flap_share=eF / total if flap_blocks else None, flap_blocks=flap_blocks,
                         twist_share=eT / total if twist_blocks else None, twist_blocks=twist_blocks)
