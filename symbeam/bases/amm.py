"""Assumed modes: eigenfunctions of the non-rotating beam and bar."""

from __future__ import annotations

import numpy as np

from ..bc import End, parse_bc
from ..errors import bad_value
from .base import ShapeBasis

# Beam eigenfunctions v = c1 e^(z-b) + c2 e^(-z) + c3 cos z + c4 sin z, z = beta x, b = beta L.
# This exponential form stays well scaled on [0, b] for any mode number, where the
# textbook cosh/sinh form loses every digit beyond about mode 10.


def _terms(z: np.ndarray, b: float, d: int) -> np.ndarray:
    """The four terms' d-th derivatives (in units of beta^d) at z."""
    ep, em = np.exp(z - b), np.exp(-z)
    c, s = np.cos(z), np.sin(z)
    trig = [(c, s), (-s, c), (-c, -s), (s, -c)][d % 4]
    return np.stack([ep, (-1) ** d * em, trig[0], trig[1]], axis=-1)


def _conditions(end: End, z: float, b: float) -> np.ndarray:
    orders = {End.CLAMPED: (0, 1), End.SIMPLY: (0, 2), End.SLIDING: (1, 3), End.FREE: (2, 3)}[end]
    return np.array([_terms(np.array(z), b, d) for d in orders])


def _bc_matrix(bc: tuple[End, End], b: float) -> np.ndarray:
    return np.vstack([_conditions(bc[0], 0.0, b), _conditions(bc[1], b, b)])


def beam_eigenvalues(bc: tuple[End, End], count: int) -> np.ndarray:
    """The first ``count`` roots ``b = beta L`` of the frequency equation, e.g. 1.8751... (clamped-free)."""
    from scipy.optimize import brentq          # here: scipy.optimize takes 0.1 s to import

    f = lambda b: np.linalg.det(_bc_matrix(bc, b))
    roots, step, lo = [], 0.05, 0.3
    flo = f(lo)
    while len(roots) < count:
        hi = lo + step
        fhi = f(hi)
        if np.sign(fhi) != np.sign(flo) and fhi != 0.0:
            roots.append(brentq(f, lo, hi, xtol=1e-14, rtol=1e-15))
        lo, flo = hi, fhi
    return np.array(roots)


class AssumedModes(ShapeBasis):
    """Non-rotating beam modes for bending and bar modes for the axial field.

    Works for every well-posed pair of end conditions (clamped-free, pinned-pinned,
    clamped-pinned, ...). The transverse modes are normalised to ``int phi^2 dx = L``;
    the axial modes are ``sin((2i-1) pi x / 2L)`` for a bar fixed at x = 0 and free at
    x = L (and the matching sines/cosines for other ends: an axial end is fixed where
    the deflection is).

    Parameters
    ----------
    modes : int
        Number of transverse modes (and of axial modes, unless ``axial_modes`` is given).
    length : float
        Beam length.
    bc : str or pair
        End conditions.
    axial_modes : int, optional
        Number of axial functions (default ``modes``).
    axial : {"bar", "complete"}
        ``bar``: the bar's modes. ``complete`` (a beam axially fixed at x = 0 and free at
        x = L): the bar's modes and the uniform strain ``u1 = x``, so that the strain at the
        free end need not vanish. Every bar mode has ``u1'(L) = 0``; under exact kinematics,
        where ``u1`` carries the foreshortening ``-1/2 int v'^2`` (whose slope at the tip is
        ``-v'(L)^2/2``), a turned tip tangent then means axial strain and the beam locks (a tip
        moment of ``EI pi/(2L)`` bent the beam 0.03 L instead of 0.64 L with 8 bar modes, and
        3 modes at 4 rad/s deflected 0.20 m instead of 0.53 m). The exact model takes
        ``complete`` (:meth:`for_coupling`).

    Examples
    --------
    >>> b = AssumedModes(3, length=8.0)
    >>> np.round(b.beta * 8.0, 4)
    array([1.8751, 4.6941, 7.8548])
    """

    name = "amm"
    degree = None

    def __init__(self, modes: int, length: float, bc=("clamped", "free"), axial_modes: int | None = None,
                 axial: str = "bar"):
        if not (isinstance(modes, (int, np.integer)) and not isinstance(modes, bool) and modes >= 1):
            raise bad_value("modes", modes, "an integer >= 1")
        if axial not in ("bar", "complete"):
            raise bad_value("axial", axial, "'bar' or 'complete'")
        if axial == "complete" and not (parse_bc(bc)[0].fixes_deflection and not parse_bc(bc)[1].fixes_deflection):
            raise bad_value("axial", axial, "'bar' for these end conditions ('complete' is for a beam "
                            "axially fixed at x = 0 and free at x = L)")
        self.axial_kind = axial
        axial_modes = modes if axial_modes is None else axial_modes
        if not (isinstance(axial_modes, (int, np.integer)) and not isinstance(axial_modes, bool) and axial_modes >= 0):
            raise bad_value("axial_modes", axial_modes, "an integer >= 0")
        super().__init__(length, bc)
        self.modes, self._n_axial = int(modes), int(axial_modes)
        self.beta = beam_eigenvalues(self.bc, self.modes) / self.length
        coeffs = []
        for b in self.beta * self.length:
            _, _, vt = np.linalg.svd(_bc_matrix(self.bc, b))
            coeffs.append(vt[-1])
        self._coeffs = np.array(coeffs)
        # normalise: int phi^2 = L, sign so that phi is positive near x = 0+ (first extremum)
        x, w, _ = self.quadrature(0)
        phi = self._raw(x, 0)
        scale = np.sqrt(self.length / (w @ phi**2))
        first = self._raw(np.array([self.length * 1e-3]), 0)[0]
        self._coeffs *= (scale * np.where(first < 0, -1.0, 1.0))[:, None]
        fixed = (self.bc[0].fixes_deflection, self.bc[1].fixes_deflection)
        i = np.arange(1, self._n_axial + 1)
        if fixed == (True, False):
            self._axial = ("sin", (2 * i - 1) * np.pi / (2 * self.length))
        elif fixed == (False, True):
            self._axial = ("cos", (2 * i - 1) * np.pi / (2 * self.length))
        elif fixed == (True, True):
            self._axial = ("sin", i * np.pi / self.length)
        else:
            self._axial = ("cos", i * np.pi / self.length)  # both ends axially free: non-rigid modes

    def for_coupling(self, coupling: str) -> "AssumedModes":
        if coupling == "exact" and self.axial_kind == "bar":
            fixed_free = self.bc[0].fixes_deflection and not self.bc[1].fixes_deflection
            if fixed_free:
                return AssumedModes(self.modes, self.length, self.bc, self._n_axial, axial="complete")
        return self

    @property
    def breakpoints(self) -> np.ndarray:
        return np.linspace(0.0, self.length, self.modes + 3)

    @property
    def raw_dofs(self) -> int:
        return self.modes

    @property
    def transverse_labels(self) -> list[str]:
        return [f"mode {i + 1}" for i in range(self.modes)]

    @property
    def axial_labels(self) -> list[str]:
        return [f"axial mode {i + 1}" for i in range(self._n_axial)] + (["axial x"] if self.axial_kind == "complete" else [])

    def _raw(self, x: np.ndarray, d: int) -> np.ndarray:
        out = np.empty((len(x), self.modes))
        for k, (beta, c) in enumerate(zip(self.beta, self._coeffs)):
            out[:, k] = beta**d * (_terms(beta * x, beta * self.length, d) @ c)
        return out

    def transverse(self, x, d: int = 0) -> np.ndarray:
        return self._raw(self._check_x(x), d)

    def axial(self, x, d: int = 0) -> np.ndarray:
        x = self._check_x(x)
        kind, k = self._axial
        arg = np.outer(x, k)
        if kind == "sin":
            vals = [np.sin(arg), np.cos(arg), -np.sin(arg), -np.cos(arg)][d % 4]
        else:
            vals = [np.cos(arg), -np.sin(arg), -np.cos(arg), np.sin(arg)][d % 4]
        vals = vals * k**d
        if self.axial_kind == "complete":          # and the uniform strain u1 = x
            vals = np.column_stack([vals, x if d == 0 else np.full_like(x, 1.0 if d == 1 else 0.0)])
        return vals
