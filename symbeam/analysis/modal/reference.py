"""References independent of every shape basis: the rotating cantilever by Chebyshev
collocation, and the frequency measured from a simulated signal."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ...errors import bad_value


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
