"""Input shaping, the industrial baseline of vibration-free slews: ZV, ZVD and EI shapers
designed from the model's own first frequency, convolved with a rigid rest-to-rest command.

A shaper is a sequence of impulses ``A_i`` at times ``t_i`` (``sum A_i = 1``); a command
convolved with it excites a mode of frequency ``omega`` and damping ratio ``zeta`` with the
fraction (Singer & Seering 1990)

.. math:: V(\\omega) = e^{-\\zeta \\omega t_n} \\sqrt{\\Bigl(\\sum_i A_i e^{\\zeta \\omega t_i}
          \\cos \\omega_d t_i\\Bigr)^2 + \\Bigl(\\sum_i A_i e^{\\zeta \\omega t_i} \\sin \\omega_d t_i\\Bigr)^2},
          \\qquad \\omega_d = \\omega \\sqrt{1 - \\zeta^2}

of the vibration the command alone leaves. With ``K = exp(-zeta pi / sqrt(1 - zeta^2))`` and
the damped period ``T_d = 2 pi / omega_d``:

* ZV (zero vibration): ``A = (1, K) / (1 + K)`` at ``(0, T_d/2)``; ``V(omega) = 0``.
* ZVD (zero vibration and derivative): ``A = (1, 2K, K^2) / (1 + K)^2`` at ``(0, T_d/2, T_d)``;
  ``V`` and ``dV/domega`` vanish at the design frequency: insensitive to its error.
* EI (extra insensitive, tolerance ``V_tol``): three impulses at ``(0, T_d/2, T_d)`` with
  ``V(omega) = V_tol`` and ``dV/domega = 0`` at the design frequency (undamped:
  ``A = ((1 + V_tol)/4, (1 - V_tol)/2, (1 + V_tol)/4)``; with damping the amplitudes solve the
  two conditions): zero vibration at two frequencies around it, a wider insensitive band.

Several modes (the first ``k`` of the model) are shaped by convolving one shaper a mode
(:func:`shaper` with arrays of frequencies): the impulse sequence that cancels each of them.

The shaped slew: a rigid rest-to-rest bang-bang torque ``+-4 J dtheta / T_b^2`` of duration
``T_b = T_f - t_n`` (so that the shaped slew ends at ``T_f``), convolved with the shaper; its
peak is the bang-bang's (the impulses are positive), so it is feasible when that is within
``tau_max``.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np

from ...drive import AppliedTorque
from ...errors import bad_value

SHAPERS = ("zv", "zvd", "ei")
#: The EI shaper's vibration tolerance at its design frequency.
EI_TOLERANCE = 0.05


@dataclasses.dataclass(frozen=True)
class Shaper:
    """Impulses ``amplitudes`` at ``times`` (s), designed for ``omega`` (rad/s) and ``zeta``."""

    name: str
    times: np.ndarray
    amplitudes: np.ndarray
    omega: float
    zeta: float = 0.0

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def residual(self, omega, zeta: float | None = None) -> np.ndarray:
        """``V(omega)``: the share of a mode's vibration that the shaped command leaves."""
        zeta = self.zeta if zeta is None else zeta
        return _residual(self.times, self.amplitudes, np.asarray(omega, dtype=float), zeta)

    def to_dict(self) -> dict:
        return {"name": self.name, "times": self.times.tolist(), "amplitudes": self.amplitudes.tolist()}


def _residual(t, A, omega, zeta):
    wd = omega[..., None] * math.sqrt(1 - zeta**2)
    e = np.exp(zeta * omega[..., None] * (t - t[-1]))
    return np.hypot((A * e * np.cos(wd * t)).sum(-1), (A * e * np.sin(wd * t)).sum(-1))


def shaper(name: str, omega, zeta=0.0) -> Shaper:
    """The ``name`` (``"zv"``, ``"zvd"``, ``"ei"``) shaper for a mode of ``omega`` (rad/s) and
    damping ratio ``zeta``; for several modes (``omega`` and ``zeta`` arrays) the convolution
    of one shaper a mode.

    >>> s = shaper("zvd", 2 * 3.141592653589793)          # a 1 Hz mode
    >>> s.times.round(3).tolist(), s.amplitudes.tolist()
    ([0.0, 0.5, 1.0], [0.25, 0.5, 0.25])
    >>> float(s.residual(2 * 3.141592653589793)) < 1e-12
    True
    >>> two = shaper("zv", [6.0, 20.0])                   # two modes: 4 impulses
    >>> bool(two.residual(6.0) < 1e-12 and two.residual(20.0) < 1e-12), two.amplitudes.size
    (True, 4)
    """
    if name not in SHAPERS:
        raise bad_value("shaper", name, f"one of {SHAPERS}")
    omegas = np.atleast_1d(np.asarray(omega, dtype=float))
    zetas = np.broadcast_to(np.asarray(zeta, dtype=float), omegas.shape)
    if omegas.size > 1:
        parts = [shaper(name, float(w), float(z)) for w, z in zip(omegas, zetas)]
        t, A = np.zeros(1), np.ones(1)
        for part in parts:
            t = (t[:, None] + part.times[None, :]).ravel()
            A = (A[:, None] * part.amplitudes[None, :]).ravel()
        order = np.argsort(t, kind="stable")
        return Shaper(name, t[order], A[order], float(omegas[0]), float(zetas[0]))
    omega, zeta = float(omegas[0]), float(zetas[0])
    if not (math.isfinite(omega) and omega > 0):
        raise bad_value("omega", omega, "a finite frequency > 0 (rad/s)")
    if not (0 <= zeta < 1):
        raise bad_value("zeta", zeta, "a damping ratio in [0, 1)")
    Td = 2 * math.pi / (omega * math.sqrt(1 - zeta**2))
    K = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    if name == "zv":
        return Shaper(name, np.array([0.0, Td / 2]), np.array([1.0, K]) / (1 + K), omega, zeta)
    t = np.array([0.0, Td / 2, Td])
    if name == "zvd":
        return Shaper(name, t, np.array([1.0, 2 * K, K * K]) / (1 + K) ** 2, omega, zeta)
    V = EI_TOLERANCE
    A = np.array([(1 + V) / 4, (1 - V) / 2, (1 + V) / 4])
    if zeta > 0:                  # the amplitudes that keep V = V_tol and dV/domega = 0 at omega
        import scipy.optimize     # here: it takes 0.1 s to import
        dw = 1e-6 * omega

        def conditions(a):
            amp = np.array([a[0], 1 - a[0] - a[1], a[1]])
            v = lambda w: float(_residual(t, amp, np.array(w), zeta))
            return [v(omega) - V, (v(omega + dw) - v(omega - dw)) / (2 * dw) * omega]
        a = scipy.optimize.fsolve(conditions, [A[0], A[2]], xtol=1e-13)
        A = np.array([a[0], 1 - a[0] - a[1], a[1]])
    return Shaper(name, t, A, omega, zeta)


def shaped_slew(s: Shaper, inertia: float, dtheta: float, T_f: float) -> tuple[AppliedTorque, float]:
    """The rigid bang-bang rest-to-rest command of ``T_f - s.duration`` convolved with ``s``, as a
    drive, and its peak torque (N m). ``ValueError`` when the shaper is longer than ``T_f``."""
    Tb = T_f - s.duration
    if Tb <= 0:
        raise bad_value("T_f", T_f, f"longer than the {s.name} shaper ({s.duration:.4g} s)")
    tau_b = 4 * inertia * dtheta / Tb**2
    times, amps = [float(v) for v in s.times], [float(v) for v in s.amplitudes]

    def torque(t):
        out = 0
        for ti, ai in zip(times, amps):
            local = t - ti
            out = out + ai * tau_b * (ca.if_else(local >= 0, 1, 0) * ca.if_else(local < Tb / 2, 1, 0)
                                      - ca.if_else(local >= Tb / 2, 1, 0) * ca.if_else(local < Tb, 1, 0))
        return out

    return AppliedTorque(torque), abs(tau_b)
