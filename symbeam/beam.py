"""Beam and hub parameters."""

from __future__ import annotations

import dataclasses
import math

from .errors import bad_value, real_number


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
    tip_mass, tip_inertia : float
        A rigid body fixed to the free end: its mass ``m_t`` (kg) and rotary inertia ``J_t``
        about its centre (kg m^2); 0 (no body) by default.
    tip_offset : float
        ``d_t`` (m): the body's centre lies at this distance from the beam's end along the end
        tangent (0: at the end).
    axial_damping, bending_damping : float
        Kelvin-Voigt damping of the strains: ``d_eps`` (N s) of the axial strain, ``d_K``
        (N m^2 s) of the curvature (a bending mode of frequency ``omega`` gets the damping ratio
        ``d_K omega / (2 E I)`` at rest); 0 (undamped) by default.
    gravity : float
        ``g`` (m/s^2), uniform, in the plane of motion; 0 (none) by default.
    gravity_angle : float
        Direction of gravity (rad): 0 is ``-Y`` of the inertial frame (the hub angle 0 puts
        the beam along ``+X``, horizontal), turned counter-clockwise by this angle.
    precone : float
        ``beta`` (rad): the undeformed axis raised from the plane of rotation towards the hub
        axis ``+Z`` (a 3-D model only; 0 by default).
    gravity_z : float
        The component of gravity along the hub axis ``+Z`` (m/s^2, of either sign; a 3-D model
        only): gravity is the vector ``(g sin(gravity_angle), -g cos(gravity_angle), gravity_z)``
        of the inertial frame. A vertical hub axis with the beam sagging is ``gravity_z = -9.81``.

    A tip body, damping or gravity of non-zero value adds its terms to the energies of a
    model (:data:`TERMS`; each term's values are then parameters of the derivation, like ``E``).

    Examples
    --------
    >>> beam = Beam.named("wu-haug")
    >>> round(beam.EI, 3)
    566.71
    >>> beam.replace(E=50e9).E
    50000000000.0
    >>> sorted(beam.replace(tip_mass=2.0, gravity=9.81).terms)
    ['gravity', 'tip']
    """

    length: float
    E: float
    S: float
    I: float
    rho: float
    hub_radius: float = 0.0
    hub_inertia: float = 1.0
    tip_mass: float = 0.0
    tip_inertia: float = 0.0
    tip_offset: float = 0.0
    axial_damping: float = 0.0
    bending_damping: float = 0.0
    gravity: float = 0.0
    gravity_angle: float = 0.0
    precone: float = 0.0
    gravity_z: float = 0.0

    def __post_init__(self):
        for names, minimum, strict in ((("length", "E", "S", "I", "rho"), 0.0, True),
                                       (("hub_radius", "hub_inertia", "tip_mass", "tip_inertia", "axial_damping",
                                         "bending_damping", "gravity"), 0.0, False),
                                       (("tip_offset", "gravity_angle", "precone", "gravity_z"), None, False)):
            for name in names:
                object.__setattr__(self, name, real_number(getattr(self, name), name, minimum, strict))
        if abs(self.precone) >= math.pi / 2:
            raise bad_value("precone", self.precone, "an angle in rad with |precone| < pi/2 (the axis raised "
                            "from the plane of rotation, not past the hub axis)")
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
    def terms(self) -> frozenset[str]:
        """The terms of :data:`TERMS` whose values are not zero: what a model of this beam has
        besides the bare beam on its hub."""
        own = {term for term, fields in TERMS.items()
               if any(getattr(self, field) != 0 for field in list(fields.values())[:ACTIVE[term]])}
        return frozenset(own | ({"gravity"} if self.gravity_z != 0 else set()))

    @property
    def omega_ref(self) -> float:
        """``sqrt(EI/(rho S L^4))`` (rad/s): the unit of the dimensionless frequencies."""
        return math.sqrt(self.EI / (self.mass_per_length * self.length**4))

    def parameter_values(self) -> tuple[float, ...]:
        """The values of :data:`PARAMETERS`, in that order."""
        return tuple(float(getattr(self, field)) for field in PARAMETERS.values())

    def term_values(self, term: str) -> tuple[float, ...]:
        """The values of the parameters of one of :data:`TERMS`, in their order."""
        return tuple(float(getattr(self, field)) for field in TERMS[term].values())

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

#: What else a model may hold, each with its parameters (symbol -> :class:`Beam` field), in
#: their documented order: a tip body, Kelvin-Voigt damping of the strains, gravity. A term is
#: in a model when its values are not zero (:attr:`Beam.terms`) or when it is asked for (a
#: sweep from zero); its parameters then follow the beam's in ``p``.
TERMS = {"tip": {"m_t": "tip_mass", "J_t": "tip_inertia", "d_t": "tip_offset"},
         "damping": {"d_eps": "axial_damping", "d_K": "bending_damping"},
         "gravity": {"g": "gravity", "g_angle": "gravity_angle"}}
#: How many of a term's parameters give it an effect when not zero (an offset without a body,
#: a direction without gravity have none).
ACTIVE = {"tip": 2, "damping": 2, "gravity": 1}
#: The parameters a 3-D model adds (:class:`~symbeam.model.structure.ParameterLayout`): each
#: beam's precone after its ``a``, and gravity's component along the hub axis after ``g_angle``.
SPATIAL = {"beta": "precone", "g_z": "gravity_z"}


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
    tip_mass: object = 0.0
    tip_inertia: object = 0.0
    tip_offset: object = 0.0
    axial_damping: object = 0.0
    bending_damping: object = 0.0
    gravity: object = 0.0
    gravity_angle: object = 0.0
    precone: object = 0.0
    gravity_z: object = 0.0

    @classmethod
    def of(cls, length: float, p, **terms) -> "BeamSymbols":
        """Symbols ``p`` (ordered as :data:`PARAMETERS`) for a beam of ``length``; ``terms`` the
        symbols of the fields of :data:`TERMS` (0 for a term the model does not have)."""
        return cls(length, *(p[i] for i in range(len(PARAMETERS))), **terms)

    EI = property(lambda self: self.E * self.I)
    ES = property(lambda self: self.E * self.S)
    mass_per_length = property(lambda self: self.rho * self.S)


def gravity_fields(gx: float, gy: float, gz: float) -> dict:
    """The :class:`Beam` fields of the gravity vector ``(gx, gy, gz)`` of the inertial frame (m/s^2,
    ``Z`` the hub axis): ``gravity`` (its size in the plane of rotation), ``gravity_angle`` and
    ``gravity_z``.

    >>> gravity_fields(0.0, -9.81, 0.0)                  # the planar default direction, -Y
    {'gravity': 9.81, 'gravity_angle': 0.0, 'gravity_z': 0.0}
    >>> gravity_fields(0.0, 0.0, -9.81)["gravity_z"]     # along the hub axis, downwards
    -9.81
    """
    gx, gy, gz = (real_number(v, n) for v, n in zip((gx, gy, gz), ("gx", "gy", "gz")))
    g = math.hypot(gx, gy)
    return {"gravity": g, "gravity_angle": math.atan2(gx, -gy) if g > 0 else 0.0, "gravity_z": gz}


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
