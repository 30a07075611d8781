"""Closed-form references: static deflections and cantilever frequencies (the guide's model page),
and the large deflections of the cantilever under an end moment (a circular arc) and an end
force (the elastica).

The deflections solve ``EI v'''' = q`` (or ``EI v'''' = 0`` with the moment ``Me`` at
``x = L``, ``EI v''(L) = Me``) and are polynomials in ``xi = x / L``:

=================  ====================================  =================================
end conditions     uniform ``q``: ``v = q L^4/EI * p``   end moment: ``v = Me L^2/EI * p``
=================  ====================================  =================================
cantilever         ``xi^2 (6 - 4 xi + xi^2) / 24``       ``xi^2 / 2``
simply-simply      ``xi (1 - 2 xi^2 + xi^3) / 24``       ``xi (xi^2 - 1) / 6``
clamped-simply     ``xi^2 (3 - 5 xi + 2 xi^2) / 48``     ``xi^2 (xi - 1) / 4``
=================  ====================================  =================================

The end-moment cases on a simply supported end at ``x = L`` are not among the specified references; they
follow from the same strong form and are checked in the tests like the others.

Examples
--------
>>> float(exact_deflection("cantilever", "uniform", 1.0))     # q L^4 / (8 EI)
0.125
>>> np.round(cantilever_frequency_coefficients(3), 4)
array([ 3.516 , 22.0345, 61.6972])
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import Polynomial

from ..bc import End, parse_bc
from ..errors import bad_value
from .static import LOAD_KINDS

_C, _S, _F = End.CLAMPED, End.SIMPLY, End.FREE
#: Dimensionless deflection polynomials (coefficients of xi^0, xi^1, ...).
_SHAPES = {
    ((_C, _F), "uniform"): np.array([0, 0, 6, -4, 1]) / 24,
    ((_S, _S), "uniform"): np.array([0, 1, 0, -2, 1]) / 24,
    ((_C, _S), "uniform"): np.array([0, 0, 3, -5, 2]) / 48,
    ((_C, _F), "tip-moment"): np.array([0, 0, 1]) / 2,
    ((_C, _F), "tip-force"): np.array([0, 0, 3, -1]) / 6,
    ((_S, _S), "tip-moment"): np.array([0, -1, 0, 1]) / 6,
    ((_C, _S), "tip-moment"): np.array([0, 0, -1, 1]) / 4,
}


def exact_polynomial(bc, load: str, *, q: float = 1.0, EI: float = 1.0, L: float = 1.0,
                     Me: float = 1.0, P: float = 1.0) -> Polynomial | None:
    """The exact deflection as a polynomial in ``x`` on ``[0, L]``, or ``None`` without a closed form here.

    Parameters
    ----------
    bc : str or pair
        End conditions (``"cantilever"``, ``"simply-simply"``, ``"clamped-simply"``, ...).
    load : str
        ``"uniform"`` (load ``q``), ``"tip-moment"`` (moment ``Me`` at ``x = L``) or
        ``"tip-force"`` (transverse force ``P`` at ``x = L``; cantilever only).
    q, EI, L, Me, P : float
        Load (N/m), bending stiffness (N m^2), length (m), end moment (N m), end force (N).

    Returns
    -------
    numpy.polynomial.Polynomial or None
        ``p(x)``; ``p.deriv(k)`` gives the ``k``-th derivative. ``None`` for end
        conditions without a formula in this module (e.g. ``"simply-sliding"``).
    """
    pair = parse_bc(bc)
    if load not in LOAD_KINDS:
        raise bad_value("load", load, f"one of {list(LOAD_KINDS)}")
    for name, value in (("EI", EI), ("L", L)):
        if not (np.isfinite(value) and value > 0):
            raise bad_value(name, value, "a finite number > 0")
    coef = _SHAPES.get((pair, load))
    if coef is None:
        return None
    scale = {"uniform": q * L**4, "tip-moment": Me * L**2, "tip-force": P * L**3}[load] / EI
    return Polynomial(scale * coef, domain=[0.0, L], window=[0.0, 1.0])


def exact_deflection(bc, load: str, x, *, q: float = 1.0, EI: float = 1.0, L: float = 1.0,
                     Me: float = 1.0, P: float = 1.0) -> np.ndarray | None:
    """The exact deflection at ``x`` (see :func:`exact_polynomial`), or ``None``."""
    p = exact_polynomial(bc, load, q=q, EI=EI, L=L, Me=Me, P=P)
    return None if p is None else p(np.asarray(x, dtype=float))


def circular_arc(x, M: float, EI: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Displacements ``(u, v)`` of an inextensible cantilever (clamped at x = 0) under an end
    moment ``M``: the circular arc of radius ``EI/M``, ``x + u = (EI/M) sin(M x/EI)``,
    ``v = (EI/M)(1 - cos(M x/EI))``. (The axial force vanishes, so the arc holds for any ``EA``.)

    Examples
    --------
    >>> u, v = circular_arc(1.0, np.pi / 2)
    >>> float(np.round(1 + u, 6)), float(np.round(v, 6))
    (0.63662, 0.63662)
    """
    x = np.asarray(x, dtype=float)
    if M == 0:
        return np.zeros_like(x), np.zeros_like(x)
    k = M / EI
    return np.sin(k * x) / k - x, (1 - np.cos(k * x)) / k


def elastica(x, P: float, EI: float = 1.0, L: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Displacements ``(u, v)`` of an inextensible cantilever under a transverse dead force
    ``P > 0`` at ``x = L`` (Euler's elastica, in elliptic integrals).

    With the tangent angle ``theta`` and ``1 + sin theta = 2 k^2 sin^2 phi``, the equilibrium
    ``EI theta'' = -P cos theta``, ``theta(0) = 0``, ``theta'(L) = 0`` gives
    ``sqrt(alpha) = K(k) - F(phi0, k)`` with ``alpha = P L^2 / EI`` and
    ``sin phi0 = 1/(k sqrt 2)``; along the beam ``phi = am(F(phi0, k) + x sqrt(P/EI))`` and

    .. math:: x + u = \\sqrt{EI/P}\\, 2k(\\cos\\phi_0 - \\cos\\phi), \\qquad
              v = \\sqrt{EI/P}\\,[F(\\phi, k) - F(\\phi_0, k) - 2(E(\\phi, k) - E(\\phi_0, k))].

    Examples
    --------
    >>> u, v = elastica(1.0, P=1.0)          # Mattiasson (1981): u/L = -0.05643, v/L = 0.30172
    >>> float(np.round(u, 5)), float(np.round(v, 5))
    (-0.05643, 0.30172)
    """
    x = np.asarray(x, dtype=float)
    for name, value in (("P", P), ("EI", EI), ("L", L)):
        if not (np.isfinite(value) and value > 0):
            raise bad_value(name, value, "a finite number > 0")
    from scipy.optimize import brentq          # here: scipy.optimize and .special take 0.15 s to import
    from scipy.special import ellipeinc, ellipj, ellipk, ellipkinc
    alpha = P * L**2 / EI
    phi0 = lambda m: np.arcsin(1 / np.sqrt(2 * m))
    # m = k^2 in (1/2, 1): the tip angle theta_L = asin(2m - 1) from 0 to pi/2
    gap = lambda m: ellipk(m) - ellipkinc(phi0(m), m) - np.sqrt(alpha)
    top = 1 - 1e-15
    if not gap(top) > 0:          # the tip angle is pi/2 to double precision: no modulus resolves it
        limit = (ellipk(top) - ellipkinc(phi0(top), top)) ** 2
        raise bad_value("P", P, f"a force with P L^2 / EI <= {limit:.4g} (here {alpha:.4g}): beyond it the elastica's "
                                "tip angle is pi/2 to double precision")
    m = brentq(gap, 0.5 + 1e-15, top, xtol=1e-16, rtol=1e-15)
    p0, k, s = phi0(m), np.sqrt(m), np.sqrt(P / EI)
    F0, E0 = ellipkinc(p0, m), ellipeinc(p0, m)
    phi = ellipj(F0 + x * s, m)[3]
    X = 2 * k * (np.cos(p0) - np.cos(phi)) / s
    v = (ellipkinc(phi, m) - F0 - 2 * (ellipeinc(phi, m) - E0)) / s
    return X - x, v


def cantilever_roots(count: int) -> np.ndarray:
    """The first ``count`` roots ``b_i = beta_i L`` of ``1 + cos b cosh b = 0`` (clamped-free).

    Solved as ``cos b + 1/cosh b = 0``, which has one root in each interval
    ``((i-1) pi, i pi)`` and stays well scaled for any ``i``.
    """
    if not (isinstance(count, (int, np.integer)) and not isinstance(count, bool) and count >= 1):
        raise bad_value("count", count, "an integer >= 1")
    from scipy.optimize import brentq          # here: scipy.optimize takes 0.1 s to import
    f = lambda b: np.cos(b) + 1.0 / np.cosh(b)
    return np.array([brentq(f, (i - 1) * np.pi, i * np.pi, xtol=1e-15, rtol=1e-15)
                     for i in range(1, count + 1)])


def cantilever_frequency_coefficients(count: int) -> np.ndarray:
    """``c_i = b_i^2``: ``omega_i = c_i sqrt(EI / (rho S L^4))`` (3.5160, 22.0345, 61.6972, ...)."""
    return cantilever_roots(count) ** 2
