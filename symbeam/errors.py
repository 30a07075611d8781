"""Errors raised by symbeam."""

from __future__ import annotations

import contextlib
import math
import numbers
import re
import signal
import threading

import numpy as np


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


def option_complaints(err: BaseException) -> list[str]:
    """The lines of a CasADi error that speak of an option (its source-file prefixes removed):
    what a plugin (an integrator, IPOPT) said of an option it refused."""
    return [re.sub(r"^.*\.cpp:\d+:\s*", "", ln.strip()) for ln in str(err).splitlines() if "option" in ln.lower()]


#: The largest magnitude accepted for a physical input in SI units (a length, a modulus, a load,
#: a rate), and for one that must be > 0 the smallest: the equations multiply a few of them
#: (``E I / L^3``, ``q L^4 / (E I)``, ``rho S L^3 Omega^2``), and those products must stay well
#: inside the range of double precision (1e-308 to 1e308).
MAGNITUDE = 1e30


def is_real(value) -> bool:
    """Whether ``value`` is a real number: a Python or numpy integer or float, not a bool."""
    return isinstance(value, (numbers.Real, np.floating, np.integer)) and not isinstance(value, (bool, np.bool_))


def real_number(value, name: str, minimum: float | None = None, strict: bool = False,
                allowed: str | None = None) -> float:
    """``value`` as a float if it is a real number of physical size: finite, ``|value| <=``
    :data:`MAGNITUDE`, ``>= minimum`` (``> minimum`` when ``strict``; a value that must be > 0
    at least ``1 / MAGNITUDE``). Numpy's scalars count as numbers; booleans, strings, lists and
    None do not. Otherwise the :func:`bad_value` error naming ``name`` and what is allowed.

    Examples
    --------
    >>> import numpy as np
    >>> real_number(np.float32(2.5), "E", 0.0, strict=True)
    2.5
    >>> real_number(True, "E")
    Traceback (most recent call last):
    ...
    ValueError: E=True is not allowed: a real number (not a bool, string, list or None)
    >>> real_number(1e308, "q")
    Traceback (most recent call last):
    ...
    ValueError: q=1e+308 is not allowed: a number of physical size, |q| <= 1e+30 (products of such values must stay inside double precision)
    """
    if not is_real(value):
        raise bad_value(name, value, allowed or "a real number (not a bool, string, list or None)")
    x = float(value)
    bound = minimum is not None and (x < minimum or (strict and x <= minimum))
    if not math.isfinite(x) or bound:
        sign = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
        raise bad_value(name, value, allowed or f"a finite number{sign}")
    tiny = strict and minimum == 0 and x < 1 / MAGNITUDE
    if abs(x) > MAGNITUDE or tiny:
        size = f"{1 / MAGNITUDE:g} <= {name} <= {MAGNITUDE:g}" if strict and minimum == 0 else f"|{name}| <= {MAGNITUDE:g}"
        raise bad_value(name, value, f"a number of physical size, {size} (products of such values must stay "
                                     "inside double precision)")
    return x


def finite_number(value, name: str, allowed: str = "a finite number > 0", positive: bool = True) -> float:
    """``value`` as a float if it is a finite real number (and ``> 0`` when ``positive``) of
    physical size (:func:`real_number`); otherwise the :func:`bad_value` error naming ``name``."""
    if not is_real(value) or not math.isfinite(value) or (positive and value <= 0):
        raise bad_value(name, value, allowed)
    return real_number(value, name, 0.0 if positive else None, strict=positive)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a computation: a ``KeyboardInterrupt`` that carries what was computed.

    Attributes
    ----------
    partial : object or None
        The result up to the interrupt (a ``SimulationResult``, a ``SweepResult``, ...).
    where : str
        Where it stopped, e.g. ``"t = 4.2 s"``.
    """

    def __init__(self, where: str = "", partial=None):
        super().__init__(f"interrupted at {where}" if where else "interrupted")
        self.partial, self.where = partial, where


_SIGINT_SEEN = threading.Event()


@contextlib.contextmanager
def watch_interrupts():
    """Within this block a SIGINT still raises ``KeyboardInterrupt`` but is also recorded, so that
    :func:`reraise_interrupt` recognises an interrupt that CasADi turned into a ``RuntimeError``.
    Outside the main thread, or when another handler than Python's default is installed, it does
    nothing beyond the check of the message."""
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield
        return

    def handler(signum, frame):
        _SIGINT_SEEN.set()
        raise KeyboardInterrupt

    _SIGINT_SEEN.clear()
    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def raise_if_interrupted(where: str = "") -> None:
    """Raise :class:`Interrupted` when a SIGINT was seen inside :func:`watch_interrupts` (for a
    solver that stops on Ctrl-C with a status instead of an exception, as IPOPT does)."""
    if _SIGINT_SEEN.is_set():
        raise Interrupted(where)


def is_interrupt(err: BaseException) -> bool:
    """Whether ``err`` is (CasADi's rendering of) a Ctrl-C."""
    return isinstance(err, KeyboardInterrupt) or _SIGINT_SEEN.is_set() or "KeyboardInterrupt" in str(err)
