"""The equations of a reduced model as the polynomial they are, for the optimiser's inner loop.

A few-mode reduction has few coordinates but long expressions: every mode spans the whole beam,
so its residual sums the energies' integrands over every quadrature point (thousands of
operations for 4 coordinates). The first-order and zero models' residuals are polynomials of
low degree in ``z = (q, qd, qdd, u)`` (the kinetic energy quadratic in the deformation, the hub
angle absent), and the full model's of degree 5 (:data:`DEGREES`), so the Taylor expansion at
``z = 0`` to that degree *is* the residual:

.. math:: R(z) = \\sum_{|\\alpha| \\le d} \\frac{\\partial^\\alpha R(0)}{\\alpha!} z^\\alpha

with the coefficients computed once by AD (at the parameter values of one copy) and a handful of
monomials left. The expansion is used only where it reproduces the residual at random states of
the problem's size to round-off; otherwise the residual stays as it is.
"""

from __future__ import annotations

import itertools
import math

import casadi as ca
import numpy as np

#: The degree of the expansion (the first-order and zero models' residuals have degree 3).
DEGREE = 3
#: The degree of each model's residual: the first-order and zero models' kinetic energies are
#: quadratic in the deformation; the full model's holds the foreshortening ``wc``, quadratic in
#: it, squared (degree 4 times the hub rate squared: residual of degree 5); the exact one's
#: strains hold square roots (no polynomial).
DEGREES = {"zero": 3, "first-order": 3, "full": 5}
#: Largest relative difference at the random test states that counts as the same residual.
EXACT = 1e-10


def polynomial_residual(residual: ca.Function, p_values, scale: np.ndarray, degree: int = DEGREE,
                        seed: int = 0, cache: dict | None = None) -> ca.Function | None:
    """``(q, qd, qdd, u, p) -> res`` rebuilt from the Taylor coefficients of ``residual`` at zero
    (the parameters fixed to ``p_values``: the input ``p`` is kept for the caller's layout and
    ignored), or ``None`` when that polynomial is not ``residual`` (a test at random states of
    the size ``scale`` of ``(q, qd)``, the accelerations and torque of a like size, fails).
    ``cache``: a dict of ``residual``'s model that keeps the polynomial of each ``p_values`` and
    ``degree`` (its expansion is most of a transcription's cost: 4.6 s of 4.9 s on two beams of
    NS-PIM 7 and FEM 3); the test at this ``scale`` is made each time."""
    key = (np.asarray(p_values, dtype=float).tobytes(), degree)
    candidate = cache.get(key) if cache is not None else None
    if candidate is None:
        candidate = _expansion(residual, p_values, degree)
        if cache is not None:
            cache[key] = candidate
    n, nu = residual.size1_in("q"), residual.size1_in("u")
    rng = np.random.default_rng(seed)
    for _ in range(5):
        x = rng.uniform(-1, 1, 2 * n) * scale
        a = rng.uniform(-1, 1, n) * scale[n:] * 10
        v = rng.uniform(-1, 1, nu) * 10
        ref = np.array(residual(x[:n], x[n:], a, v, p_values)).ravel()
        got = np.array(candidate(x[:n], x[n:], a, v, p_values)).ravel()
        if np.abs(got - ref).max() > EXACT * max(np.abs(ref).max(), 1e-300):
            return None
    return candidate


def _expansion(residual: ca.Function, p_values, degree: int) -> ca.Function:
    """The Taylor polynomial of ``residual`` at zero to ``degree``, its parameters ``p_values``."""
    n, nu = residual.size1_in("q"), residual.size1_in("u")
    z = ca.SX.sym("z", 3 * n + nu)
    q, qd, qdd, u = ca.vertsplit(z, [0, n, 2 * n, 3 * n, 3 * n + nu])
    r = residual(q, qd, qdd, u, ca.DM(p_values))
    derivatives, d = [r], r
    for _ in range(degree):
        d = ca.jacobian(ca.vec(d), z)
        derivatives.append(d)
    at_zero = ca.Function("taylor", [z], derivatives)(np.zeros(z.numel()))
    expansion = ca.SX.zeros(r.numel(), 1)
    m, nz = r.numel(), z.numel()
    for order, D in enumerate(at_zero):
        D = np.array(D).reshape((m,) + (nz,) * order, order="F") if order else np.array(D).ravel()
        if order == 0:
            expansion += ca.DM(D)
            continue
        for index in itertools.combinations_with_replacement(range(nz), order):
            coeff = D[(slice(None),) + index]
            if not np.any(coeff):
                continue
            # the monomial z^alpha with its multiplicity over alpha!: permutations / order!
            weight = _permutations(index) / math.factorial(order)
            expansion += ca.DM(coeff * weight) * math.prod(z[i] for i in index)
    p = ca.SX.sym("p", residual.size1_in("p"))
    return ca.Function("residual_polynomial", [q, qd, qdd, u, p], [expansion], ["q", "qd", "qdd", "u", "p"], ["res"])


def _permutations(index: tuple[int, ...]) -> int:
    """The number of distinct orderings of ``index`` (a multiset)."""
    out = math.factorial(len(index))
    for _, group in itertools.groupby(index):
        out //= math.factorial(len(list(group)))
    return out
