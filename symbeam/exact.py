"""Closed-form references of MODEL.md section 1: static deflections and cantilever frequencies.

The deflections solve ``EI v'''' = q`` (or ``EI v'''' = 0`` with the moment ``Me`` at
``x = L``, ``EI v''(L) = Me``) and are polynomials in ``xi = x / L``:

=================  ====================================  =================================
end conditions     uniform ``q``: ``v = q L^4/EI * p``   end moment: ``v = Me L^2/EI * p``
=================  ====================================  =================================
cantilever         ``xi^2 (6 - 4 xi + xi^2) / 24``       ``xi^2 / 2``
simply-simply      ``xi (1 - 2 xi^2 + xi^3) / 24``       ``xi (xi^2 - 1) / 6``
clamped-simply     ``xi^2 (3 - 5 xi + 2 xi^2) / 48``     ``xi^2 (xi - 1) / 4``
=================  ====================================  =================================

The end-moment cases on a simply supported end at ``x = L`` are not in MODEL.md; they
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
from scipy.optimize import brentq

from .bc import End, parse_bc
from .errors import bad_value
from .static import LOAD_KINDS

_C, _S, _F = End.CLAMPED, End.SIMPLY, End.FREE
#: Dimensionless deflection polynomials (coefficients of xi^0, xi^1, ...).
_SHAPES = {
    ((_C, _F), "uniform"): np.array([0, 0, 6, -4, 1]) / 24,
    ((_S, _S), "uniform"): np.array([0, 1, 0, -2, 1]) / 24,
    ((_C, _S), "uniform"): np.array([0, 0, 3, -5, 2]) / 48,
    ((_C, _F), "tip-moment"): np.array([0, 0, 1]) / 2,
    ((_S, _S), "tip-moment"): np.array([0, -1, 0, 1]) / 6,
    ((_C, _S), "tip-moment"): np.array([0, 0, -1, 1]) / 4,
}


def exact_polynomial(bc, load: str, *, q: float = 1.0, EI: float = 1.0, L: float = 1.0,
                     Me: float = 1.0) -> Polynomial | None:
    """The exact deflection as a polynomial in ``x`` on ``[0, L]``, or ``None`` without a closed form here.

    Parameters
    ----------
    bc : str or pair
        End conditions (``"cantilever"``, ``"simply-simply"``, ``"clamped-simply"``, ...).
    load : str
        ``"uniform"`` (load ``q``) or ``"tip-moment"`` (moment ``Me`` at ``x = L``).
    q, EI, L, Me : float
        Load (N/m), bending stiffness (N m^2), length (m), end moment (N m).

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
    scale = q * L**4 / EI if load == "uniform" else Me * L**2 / EI
    return Polynomial(scale * coef, domain=[0.0, L], window=[0.0, 1.0])


def exact_deflection(bc, load: str, x, *, q: float = 1.0, EI: float = 1.0, L: float = 1.0,
                     Me: float = 1.0) -> np.ndarray | None:
    """The exact deflection at ``x`` (see :func:`exact_polynomial`), or ``None``."""
    p = exact_polynomial(bc, load, q=q, EI=EI, L=L, Me=Me)
    return None if p is None else p(np.asarray(x, dtype=float))


def cantilever_roots(count: int) -> np.ndarray:
    """The first ``count`` roots ``b_i = beta_i L`` of ``1 + cos b cosh b = 0`` (clamped-free).

    Solved as ``cos b + 1/cosh b = 0``, which has one root in each interval
    ``((i-1) pi, i pi)`` and stays well scaled for any ``i``.
    """
    if not (isinstance(count, (int, np.integer)) and count >= 1):
        raise bad_value("count", count, "an integer >= 1")
    f = lambda b: np.cos(b) + 1.0 / np.cosh(b)
    return np.array([brentq(f, (i - 1) * np.pi, i * np.pi, xtol=1e-15, rtol=1e-15)
                     for i in range(1, count + 1)])


def cantilever_frequency_coefficients(count: int) -> np.ndarray:
    """``c_i = b_i^2``: ``omega_i = c_i sqrt(EI / (rho S L^4))`` (3.5160, 22.0345, 61.6972, ...)."""
    return cantilever_roots(count) ** 2
