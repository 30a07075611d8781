"""Errors raised by symbeam."""

from __future__ import annotations

import math


class SymbeamError(Exception):
    """Base class of symbeam's own errors.

    Examples
    --------
    >>> from symbeam import SimulationError
    >>> issubclass(SimulationError, SymbeamError)
    True
    """


class SimulationError(SymbeamError, RuntimeError):
    """An integration failed.

    Attributes
    ----------
    t_fail : float
        Time (s) at which the integrator stopped.
    partial : SimulationResult or None
        The part of the trajectory computed before the failure.
    reason : str
        What the integrator reported, in short.

    Examples
    --------
    :func:`symbeam.simulate` raises it with the trajectory computed so far; a caller keeps
    that part:

    >>> err = SimulationError("the corrector failed at t = 6.4 s", t_fail=6.4, reason="corrector failed")
    >>> try:
    ...     raise err
    ... except SimulationError as e:
    ...     print(e.t_fail, e.reason, e.partial)
    6.4 corrector failed None
    """

    def __init__(self, message: str, t_fail: float, partial=None, reason: str = ""):
        super().__init__(message)
        self.t_fail = t_fail
        self.partial = partial
        self.reason = reason


def bad_value(name: str, value, allowed: str) -> ValueError:
    """A ``ValueError`` naming the argument, its value and what is allowed."""
    return ValueError(f"{name}={value!r} is not allowed: {allowed}")


def finite_number(value, name: str, allowed: str = "a finite number > 0", positive: bool = True) -> float:
    """``value`` as a float if it is a finite real number (and ``> 0`` when ``positive``);
    otherwise the :func:`bad_value` error naming ``name`` and ``allowed``. Booleans are refused."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or (positive and value <= 0):
        raise bad_value(name, value, allowed)
    return float(value)
