"""Errors raised by symbeam."""

from __future__ import annotations

import contextlib
import math
import signal
import threading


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
