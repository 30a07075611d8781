"""How the hub moves: a prescribed angular velocity or an applied torque.

A drive gives a CasADi expression of time ``t`` (an ``SX`` symbol). User profiles are
callables of ``t`` written with CasADi operations (``casadi.sin``, ``casadi.if_else``,
...) so that they can be differentiated, compiled and generated as C.

The paper's drives have *parameters* (``SpinUp``: ``omega0, ts``; ``SineTorque``:
``tau0, tt``): ``parameters`` names them, ``parameter_values()`` gives their values and
``symbolic(t, p)`` the expression with symbols ``p`` in their place, so that one DAE (and one
compiled library) serves every value (:mod:`symbeam.assembly.dae`). ``structure()`` is what the DAE
depends on besides those values (the drive itself for a drive without parameters).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, ClassVar

import casadi as ca

from .errors import bad_value, is_real, real_number


def _checked(value: float, name: str, allowed: str = "a finite number > 0", minimum: float = 0.0,
             strict: bool = True) -> float:
    ok = is_real(value) and math.isfinite(value) and (value > minimum if strict else value >= minimum)
    if not ok:
        raise bad_value(name, value, allowed)
    return real_number(value, name)          # and of physical size


def law_of_t(fn: Callable | float, name: str) -> Callable[[ca.SX], ca.SX]:
    """A number or a callable of the CasADi symbol ``t`` as a law of ``t`` (a callable returning one
    scalar expression), checked: ``ValueError`` naming ``name`` for anything else."""
    if is_real(fn):                      # finite and of size: checked on the grid (symbeam.simulation.checks.check_drive)
        value = float(fn)
        return lambda t: ca.SX(value)
    if not callable(fn):
        raise bad_value(name, fn, "a number or a callable of t built from CasADi operations")

    def expr(t):
        try:
            out = fn(t)
        except Exception as err:  # numpy functions fail on CasADi symbols
            raise bad_value(name, fn, "a callable that accepts a CasADi symbol t (use casadi.sin, "
                            f"casadi.if_else, ... instead of numpy): calling it raised {err!r}") from None
        out = ca.SX(out) if isinstance(out, (int, float)) else out
        if not isinstance(out, (ca.SX, ca.MX)) or out.numel() != 1:
            raise bad_value(name, fn, "a callable returning one scalar CasADi expression")
        return out
    return expr


class _GivenByCallable:
    """A drive given by a callable of ``t``: no parameters of its own (the callable is part of
    the model's structure)."""

    parameters: ClassVar[tuple[str, ...]] = ()

    def parameter_values(self) -> tuple[float, ...]:
        return ()

    def symbolic(self, t, p):
        return self.expression(t)

    def structure(self):
        return self


class _Law:
    """A drive whose law has the named ``parameters`` (symbols of the derived equations)."""

    parameters: ClassVar[tuple[str, ...]]

    def expression(self, t):
        return self.symbolic(t, self.parameter_values())

    def parameter_values(self) -> tuple[float, ...]:
        return tuple(float(getattr(self, name)) for name in self.parameters)

    def structure(self):
        return (type(self).__name__,)


@dataclasses.dataclass(frozen=True)
class PrescribedSpin(_GivenByCallable):
    """Hub angular velocity ``Omega(t)`` given; the hub torque is whatever it takes.

    Parameters
    ----------
    omega : callable or float
        ``omega(t)`` in rad/s, with ``t`` a CasADi symbol.
    theta0 : float
        Initial hub angle (rad).

    Examples
    --------
    >>> import casadi as ca
    >>> drive = PrescribedSpin(lambda t: 2.0 * ca.tanh(t))
    """

    omega: Callable | float
    theta0: float = 0.0
    kind = "prescribed"

    def expression(self, t: ca.SX) -> ca.SX:
        return law_of_t(self.omega, "omega")(t)

    def describe(self) -> str:
        return "prescribed hub angular velocity"


@dataclasses.dataclass(frozen=True)
class SpinUp(_Law):
    """The paper's spin-up law, reaching ``omega0`` at ``ts`` and holding it.

    The law is::

        Omega(t) = omega0/ts * (t - ts/(2 pi) sin(2 pi t/ts))   for t < ts,   omega0 after.

    Examples
    --------
    >>> drive = SpinUp(omega0=4.0, ts=15.0)
    >>> drive.describe()
    'spin-up to 4.0 rad/s in 15.0 s'
    >>> t = ca.SX.sym("t")
    >>> omega = ca.Function("omega", [t], [drive.expression(t)])
    >>> round(float(omega(7.5)), 12), float(omega(20.0))     # half-way at ts/2; held after ts
    (2.0, 4.0)
    """

    omega0: float = 4.0
    ts: float = 15.0
    theta0: float = 0.0
    kind = "prescribed"
    parameters: ClassVar[tuple[str, ...]] = ("omega0", "ts")

    def __post_init__(self):
        _checked(self.omega0, "omega0", "a finite number >= 0", strict=False)
        _checked(self.ts, "ts")

    def symbolic(self, t, p):
        """The law with ``p = (omega0, ts)`` (numbers or symbols)."""
        w0, ts = p[0], p[1]
        return ca.if_else(t < ts, w0 / ts * (t - ts / (2 * math.pi) * ca.sin(2 * math.pi * t / ts)), w0)

    def describe(self) -> str:
        return f"spin-up to {self.omega0} rad/s in {self.ts} s"


@dataclasses.dataclass(frozen=True)
class AppliedTorque(_GivenByCallable):
    """Hub torque ``tau(t)`` (N m) given; the hub angle is free.

    Parameters
    ----------
    torque : callable or float
        ``torque(t)`` with ``t`` a CasADi symbol.
    theta0, rate0 : float
        Initial hub angle (rad) and rate (rad/s).

    Examples
    --------
    A torque pulse of 5 N m for the first second, written with CasADi operations:

    >>> import casadi as ca
    >>> drive = AppliedTorque(lambda t: ca.if_else(t < 1.0, 5.0, 0.0))
    >>> t = ca.SX.sym("t")
    >>> tau = ca.Function("tau", [t], [drive.expression(t)])
    >>> float(tau(0.5)), float(tau(2.0))
    (5.0, 0.0)
    """

    torque: Callable | float
    theta0: float = 0.0
    rate0: float = 0.0
    kind = "torque"

    def expression(self, t):
        return law_of_t(self.torque, "torque")(t)

    def describe(self) -> str:
        return "applied hub torque"


@dataclasses.dataclass(frozen=True)
class SineTorque(_Law):
    """The paper's torque, one sine period then nothing.

    The law is::

        tau(t) = tau0 sin(2 pi t / tt)   for t <= tt,   0 after.

    Examples
    --------
    >>> drive = SineTorque(tau0=10.0, tt=10.0)
    >>> t = ca.SX.sym("t")
    >>> tau = ca.Function("tau", [t], [drive.expression(t)])
    >>> float(tau(2.5)), float(tau(12.0))                # the peak a quarter period in; off after tt
    (10.0, 0.0)
    """

    tau0: float = 10.0
    tt: float = 10.0
    theta0: float = 0.0
    rate0: float = 0.0
    kind = "torque"
    parameters: ClassVar[tuple[str, ...]] = ("tau0", "tt")

    def __post_init__(self):
        _checked(self.tau0, "tau0", "a finite number", minimum=-math.inf)
        _checked(self.tt, "tt")

    def symbolic(self, t, p):
        """The torque with ``p = (tau0, tt)`` (numbers or symbols)."""
        tau0, tt = p[0], p[1]
        return ca.if_else(t <= tt, tau0 * ca.sin(2 * math.pi * t / tt), 0.0)

    def describe(self) -> str:
        return f"sine torque {self.tau0} N m for {self.tt} s"
