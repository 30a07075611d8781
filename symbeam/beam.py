"""Beam and hub parameters."""

from __future__ import annotations

import dataclasses
import math

from .errors import bad_value


@dataclasses.dataclass(frozen=True)
class Beam:
    """A uniform Euler-Bernoulli beam, optionally clamped to a rigid hub.

    Parameters
    ----------
    length : float
        Beam length ``L`` (m).
    E : float
        Young's modulus (Pa).
    S : float
        Cross-section area (m^2).
    I : float
        Second moment of area (m^4).
    rho : float
        Density (kg/m^3).
    hub_radius : float
        Hub radius ``a`` (m); the beam root sits at ``x = 0`` on the rim.
    hub_inertia : float
        Rotary inertia ``J_h`` of the hub (kg m^2).

    Examples
    --------
    >>> beam = Beam.named("wu-haug")
    >>> round(beam.EI, 3)
    566.71
    >>> beam.replace(E=50e9).E
    50000000000.0
    """

    length: float
    E: float
    S: float
    I: float
    rho: float
    hub_radius: float = 0.0
    hub_inertia: float = 1.0

    def __post_init__(self):
        for name in ("length", "E", "S", "I", "rho"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise bad_value(name, value, "a finite number > 0")
        for name in ("hub_radius", "hub_inertia"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise bad_value(name, value, "a finite number >= 0")
        # the derived quantities must be finite too (E I, E S, rho S ((a + L)^3 - a^3) / 3)
        for names, derive in ((("E", "I"), lambda: self.EI), (("E", "S"), lambda: self.ES),
                              (("rho", "S"), lambda: self.mass_per_length),
                              (("rho", "S", "length", "hub_radius"), lambda: self.beam_inertia)):
            try:
                finite = math.isfinite(derive())
            except OverflowError:
                finite = False
            if not finite:
                given = ", ".join(f"{n}={getattr(self, n)!r}" for n in names)
                raise bad_value(" and ".join(names), given, "values whose products are finite numbers "
                                "(these overflow a float)")

    @property
    def EI(self) -> float:
        """Bending stiffness (N m^2)."""
        return self.E * self.I

    @property
    def ES(self) -> float:
        """Axial stiffness (N)."""
        return self.E * self.S

    @property
    def mass_per_length(self) -> float:
        """``rho S`` (kg/m)."""
        return self.rho * self.S

    @property
    def beam_inertia(self) -> float:
        """Rotary inertia of the rigid beam about the hub axis, ``rho S ((a+L)^3 - a^3)/3``."""
        a, L = self.hub_radius, self.length
        return self.mass_per_length * ((a + L) ** 3 - a**3) / 3.0

    @property
    def omega_ref(self) -> float:
        """``sqrt(EI/(rho S L^4))`` (rad/s): the unit of the dimensionless frequencies."""
        return math.sqrt(self.EI / (self.mass_per_length * self.length**4))

    def parameter_values(self) -> tuple[float, ...]:
        """The values of :data:`PARAMETERS`, in that order."""
        return tuple(float(getattr(self, field)) for field in PARAMETERS.values())

    def replace(self, **changes) -> "Beam":
        """A copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def named(cls, name: str) -> "Beam":
        """One of the paper's beams: ``"unit"`` (static examples) or ``"wu-haug"`` (rotating)."""
        try:
            return cls(**NAMED_BEAMS[name])
        except KeyError:
            raise bad_value("name", name, f"one of {sorted(NAMED_BEAMS)}") from None


#: The parameters of a beam that enter a derived model as symbols (the inputs ``p`` of its
#: equations), in their documented order, with the :class:`Beam` field each one reads. The
#: length is structural: it fixes the mesh, so another length is another model.
PARAMETERS = {"E": "E", "rho": "rho", "S": "S", "I": "I", "J_h": "hub_inertia", "a": "hub_radius"}


@dataclasses.dataclass(frozen=True)
class BeamSymbols:
    """The parameters of a beam as CasADi symbols, with the derived quantities :class:`Beam` has
    (``EI``, ``ES``, ``mass_per_length``), so that the energies are written once for both."""

    length: float
    E: object
    rho: object
    S: object
    I: object
    hub_inertia: object
    hub_radius: object

    @classmethod
    def of(cls, length: float, p) -> "BeamSymbols":
        """Symbols ``p`` (ordered as :data:`PARAMETERS`) for a beam of ``length``."""
        return cls(length, *(p[i] for i in range(len(PARAMETERS))))

    EI = property(lambda self: self.E * self.I)
    ES = property(lambda self: self.E * self.S)
    mass_per_length = property(lambda self: self.rho * self.S)


#: The paper's beams. ``unit``: L = 1 m, EI = 1 N m^2 (S, rho of unit value);
#: ``wu-haug``: the rotating beam of Wu & Haug (1988), with J_h = 1 kg m^2; ``kane``: the
#: spin-up beam of Kane, Ryan & Banerjee (1987), L = 10 m, EI = 14 kN m^2.
NAMED_BEAMS = {
    "unit": dict(length=1.0, E=1.0, S=1.0, I=1.0, rho=1.0),
    "wu-haug": dict(length=8.0, E=68.952e9, S=7.2968e-5, I=8.2189e-9, rho=2766.7,
                    hub_radius=0.0, hub_inertia=1.0),
    # the classic spin-up beam of Kane, Ryan & Banerjee, J. Guid. Control Dyn. 10 (1987)
    "kane": dict(length=10.0, E=7e10, S=4e-4, I=2e-7, rho=3000.0, hub_radius=0.0, hub_inertia=1.0),
}
