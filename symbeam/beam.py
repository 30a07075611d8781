"""Beam and hub parameters."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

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
    I_flap : float or None
        The second moment (m^4) for flapwise bending, about the section's axis ``g2`` (the
        displacement along ``g3``: out of the plane of rotation at pitch 0); ``None`` (default):
        ``I``, a section of equal bending stiffnesses. ``I`` is then the lagwise one (about
        ``g3``, bending in the plane of rotation at pitch 0).
    J, G : float
        The torsion constant (m^4) and the shear modulus (Pa): the torsional stiffness ``G J``.
        A beam with ``J > 0`` or unequal bending stiffnesses has a twist field (a 3-D model with
        the section's frame, :mod:`symbeam.model.section`); 0 (none) by default.
    I_p : float or None
        The polar moment of the section (m^4), its torsional inertia ``rho I_p`` per length;
        ``None`` (default): ``I + I_flap``, the polar moment about the centroid.
    pitch : float
        ``theta_p`` (rad): the root section's principal axes ``g2, g3`` turned about the beam's
        axis from ``e2, e3`` (positive from ``e2`` towards ``e3``); 0 by default.
    pretwist : float
        A linear pretwist (rad/m): the principal axes turn by ``pretwist x`` more at ``x``.
    tip_polar_inertia, tip_inertia_33, tip_inertia_12, tip_inertia_13, tip_inertia_23 : float
        With the twist field, the tip body's inertia tensor (kg m^2) in the end section's axes
        ``d1`` (the tangent), ``d2``, ``d3``: ``J_11 = tip_polar_inertia``, ``J_22 = tip_inertia``,
        ``J_33 = tip_inertia_33`` (``None``: ``tip_inertia``) and the products ``J_12``, ``J_13``,
        ``J_23`` (0 by default); positive semi-definite.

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
    I_flap: float | None = None
    J: float = 0.0
    G: float = 0.0
    I_p: float | None = None
    pitch: float = 0.0
    pretwist: float = 0.0
    tip_polar_inertia: float = 0.0
    tip_inertia_33: float | None = None
    tip_inertia_12: float = 0.0
    tip_inertia_13: float = 0.0
    tip_inertia_23: float = 0.0

    def __post_init__(self):
        for names, minimum, strict in ((("length", "E", "S", "I", "rho"), 0.0, True),
                                       (("hub_radius", "hub_inertia", "tip_mass", "tip_inertia", "axial_damping",
                                         "bending_damping", "gravity", "J", "G", "tip_polar_inertia"), 0.0, False),
                                       (("tip_offset", "gravity_angle", "precone", "gravity_z", "pitch", "pretwist",
                                         "tip_inertia_12", "tip_inertia_13", "tip_inertia_23"), None, False),
                                       (("I_flap", "I_p"), 0.0, True), (("tip_inertia_33",), 0.0, False)):
            for name in names:
                if getattr(self, name) is not None or name not in OPTIONAL:     # None: their defaults
                    object.__setattr__(self, name, real_number(getattr(self, name), name, minimum, strict))
        if abs(self.precone) >= math.pi / 2:
            raise bad_value("precone", self.precone, "an angle in rad with |precone| < pi/2 (the axis raised "
                            "from the plane of rotation, not past the hub axis)")
        if min(np.linalg.eigvalsh(self.tip_tensor)) < -1e-12 * max(abs(self.tip_tensor).max(), 1e-300):
            raise bad_value("tip_polar_inertia, tip_inertia, tip_inertia_33, tip_inertia_12, tip_inertia_13 and "
                            "tip_inertia_23", self.tip_tensor.tolist(), "a positive semi-definite inertia tensor")
        # the derived quantities must be finite too (E I, E S, rho S ((a + L)^3 - a^3) / 3)
        for names, derive in ((("E", "I"), lambda: self.EI), (("E", "S"), lambda: self.ES),
                              (("rho", "S"), lambda: self.mass_per_length),
                              (("E", "I_flap"), lambda: self.EI_flap), (("G", "J"), lambda: self.GJ),
                              (("rho", "I_p"), lambda: self.torsional_inertia),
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

    EI_lag = EI

    @property
    def EI_flap(self) -> float:
        """Flapwise bending stiffness (N m^2): ``E I_flap`` (``E I`` for an equal one)."""
        return self.E * self.value("I_flap")

    @property
    def GJ(self) -> float:
        """Torsional stiffness (N m^2)."""
        return self.G * self.J

    @property
    def torsional_inertia(self) -> float:
        """``rho I_p`` (kg m): the section's rotary inertia about the beam's axis per length."""
        return self.rho * self.value("I_p")

    @property
    def sectioned(self) -> bool:
        """Whether the beam needs the section's frame: a torsional stiffness or unequal bending
        stiffnesses (a twist field, :mod:`symbeam.model.section`)."""
        return self.J > 0 or self.value("I_flap") != self.I

    @property
    def tip_tensor(self) -> np.ndarray:
        """The tip body's inertia tensor in the end section's axes (kg m^2; with the twist field)."""
        j12, j13, j23 = self.tip_inertia_12, self.tip_inertia_13, self.tip_inertia_23
        return np.array([[self.tip_polar_inertia, j12, j13], [j12, self.tip_inertia, j23],
                         [j13, j23, self.value("tip_inertia_33")]])

    def value(self, field: str) -> float:
        """A field's value, the defaults of ``I_flap`` (``I``), ``I_p`` (``I + I_flap``) and
        ``tip_inertia_33`` (``tip_inertia``) resolved."""
        v = getattr(self, field)
        if v is None:
            return {"I_flap": lambda: self.I, "I_p": lambda: self.I + self.value("I_flap"),
                    "tip_inertia_33": lambda: self.tip_inertia}[field]()
        return v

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
        tensor = any(getattr(self, f) not in (0, None) for f in TIP_TENSOR.values())
        return frozenset(own | ({"gravity"} if self.gravity_z != 0 else set()) | ({"tip"} if tensor else set()))

    @property
    def omega_ref(self) -> float:
        """``sqrt(EI/(rho S L^4))`` (rad/s): the unit of the dimensionless frequencies."""
        return math.sqrt(self.EI / (self.mass_per_length * self.length**4))

    def parameter_values(self) -> tuple[float, ...]:
        """The values of :data:`PARAMETERS`, in that order."""
        return tuple(float(self.value(field)) for field in PARAMETERS.values())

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
#: The parameters of a beam with the section's frame (:attr:`Beam.sectioned`), after its ``beta``:
#: the flapwise second moment, the torsional stiffness and inertia, the pitch and the pretwist.
SECTION = {"I_flap": "I_flap", "G": "G", "J": "J", "I_p": "I_p", "theta_p": "pitch", "k_p": "pretwist"}
#: A tip body's inertia with the section's frame beside its ``J_t`` (``J_22``): the tensor's other entries.
TIP_TENSOR = {"J_t1": "tip_polar_inertia", "J_t33": "tip_inertia_33", "J_t12": "tip_inertia_12",
              "J_t13": "tip_inertia_13", "J_t23": "tip_inertia_23"}
#: The fields whose ``None`` stands for a default of other fields (:meth:`Beam.value`).
OPTIONAL = ("I_flap", "I_p", "tip_inertia_33")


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
    I_flap: object = None
    G: object = 0.0
    J: object = 0.0
    I_p: object = None
    pitch: object = 0.0
    pretwist: object = 0.0
    tip_polar_inertia: object = 0.0
    tip_inertia_33: object = None
    tip_inertia_12: object = 0.0
    tip_inertia_13: object = 0.0
    tip_inertia_23: object = 0.0

    @classmethod
    def of(cls, length: float, p, **terms) -> "BeamSymbols":
        """Symbols ``p`` (ordered as :data:`PARAMETERS`) for a beam of ``length``; ``terms`` the
        symbols of the fields of :data:`TERMS` (0 for a term the model does not have)."""
        return cls(length, *(p[i] for i in range(len(PARAMETERS))), **terms)

    EI = property(lambda self: self.E * self.I)
    EI_lag = EI
    ES = property(lambda self: self.E * self.S)
    mass_per_length = property(lambda self: self.rho * self.S)
    EI_flap = property(lambda self: self.E * (self.I if self.I_flap is None else self.I_flap))
    GJ = property(lambda self: self.G * self.J)
    torsional_inertia = property(lambda self: self.rho * (self.I_p if self.I_p is not None else
                                                          self.I + (self.I if self.I_flap is None else self.I_flap)))

    @property
    def tip_tensor(self) -> list:
        """The tip body's inertia tensor in the end section's axes, as nested lists of the symbols."""
        j33 = self.tip_inertia if self.tip_inertia_33 is None else self.tip_inertia_33
        j12, j13, j23 = self.tip_inertia_12, self.tip_inertia_13, self.tip_inertia_23
        return [[self.tip_polar_inertia, j12, j13], [j12, self.tip_inertia, j23], [j13, j23, j33]]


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
