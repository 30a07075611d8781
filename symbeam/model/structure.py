"""What goes on the hub: the beams clamped to it (:class:`Mount`), the hub itself, and the
parameters of their derivation (:class:`ParameterLayout`).

A :class:`Structure` is one hub turning about the inertial ``Z`` axis with ``N`` beams on it.
Beam ``k`` is clamped at the hub radius ``a_k`` (its :class:`~symbeam.beam.Beam`'s
``hub_radius``) with the mount angle ``alpha_k``: its points are ``r = Rot(theta + alpha_k) p_k``,
``p_k`` the point in the beam's own floating frame. Each beam has its own parameters, shape basis,
model of the hierarchy, tip body and damping; the hub's inertia and gravity are the structure's.
The energies of the beams add (:func:`symbeam.model.energies.structure_energies`): the beams are
blocks of the equations coupled only through the hub.

Examples
--------
Two Wu-Haug beams on opposite sides of a hub of 5 kg m^2, one carrying a 2 kg payload:

>>> from symbeam import Beam, NSPIM
>>> beam = Beam.named("wu-haug")
>>> s = Structure((Mount(beam.replace(tip_mass=2.0), NSPIM(5, 8.0)), Mount(beam, NSPIM(5, 8.0), angle=3.14159)),
...               hub_inertia=5.0)
>>> ParameterLayout.of(s).names[:7]
('E[1]', 'rho[1]', 'S[1]', 'I[1]', 'J_h', 'a[1]', 'm_t[1]')
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..bases import ShapeBasis
from ..bc import End
from ..beam import PARAMETERS, SECTION, SPATIAL, TERMS, TIP_TENSOR, Beam, BeamSymbols
from ..errors import bad_value

COUPLINGS = ("exact", "full", "first-order", "zero")
#: The library's default: the model to trust at large deflection, and as fast as ``full``.
DEFAULT_COUPLING = "exact"
#: The paper's model (Du et al. 2018), on which :mod:`symbeam.analysis.cases` reproduces its tables.
PAPER_COUPLING = "first-order"
#: The terms of :data:`~symbeam.beam.TERMS` each beam has for itself; gravity is the hub's.
BEAM_TERMS = ("tip", "damping")
#: The fields of a beam that are the hub's in a structure (one hub, one gravity).
HUB_FIELDS = ("hub_inertia", "gravity", "gravity_angle", "gravity_z")
#: The models that carry the section's frame (torsion, unequal bending stiffnesses).
SECTION_COUPLINGS = ("exact", "first-order")
#: The models of space: ``2`` the plane of rotation, ``3`` out of it too (a flapwise field).
DIMS = (2, 3)


@dataclasses.dataclass(frozen=True)
class Mount:
    """A beam clamped to the hub.

    Parameters
    ----------
    beam : Beam
        Its parameters; ``hub_radius`` is the radius ``a_k`` of its root, the tip body and
        damping fields its own (the hub's inertia and gravity are the :class:`Structure`'s).
    basis : ShapeBasis
        Clamped at ``x = 0``, of the beam's length; kept as ``basis.for_coupling(coupling)``.
    coupling : {"exact", "full", "first-order", "zero"}
        Its model of the hierarchy (:mod:`symbeam.model.energies`).
    angle : float
        The mount angle ``alpha_k`` (rad) of its undeformed axis from the hub's reference
        line (counter-clockwise). Only gravity sees it: without gravity the beams' equations
        do not depend on where they sit round the hub.

    Examples
    --------
    >>> from symbeam import Beam, HermiteFEM
    >>> m = Mount(Beam.named("wu-haug"), HermiteFEM(4, 8.0), "exact", angle=1.5)
    >>> m.basis.describe()                     # the exact model's basis: Hermite axial functions
    'fem: 10 raw DOFs, 8 transverse + 9 axial coordinates, bc clamped-free, Hermite axial'
    """

    beam: Beam
    basis: ShapeBasis
    coupling: str = DEFAULT_COUPLING
    angle: float = 0.0

    def __post_init__(self):
        if not isinstance(self.beam, Beam):
            raise bad_value("beam", self.beam, "a symbeam.Beam")
        if not isinstance(self.basis, ShapeBasis):
            raise bad_value("basis", self.basis, "a ShapeBasis (e.g. NSPIM(21, length))")
        if self.coupling not in COUPLINGS:
            raise bad_value("coupling", self.coupling, f"one of {COUPLINGS}")
        if self.basis.bc[0] is not End.CLAMPED:
            raise bad_value("basis.bc", self.basis.bc, "a basis clamped at x = 0 (the hub rim)")
        if abs(self.basis.length - self.beam.length) > 1e-9 * self.beam.length:
            raise bad_value("basis.length", self.basis.length, f"the beam length {self.beam.length}")
        if not (isinstance(self.angle, (int, float)) and math.isfinite(self.angle)):
            raise bad_value("angle", self.angle, "a finite mount angle in rad")
        object.__setattr__(self, "basis", self.basis.for_coupling(self.coupling))
        object.__setattr__(self, "angle", float(self.angle))

    @property
    def with_wc(self) -> bool:
        """Whether its model carries the foreshortening ``wc`` (``full`` and ``first-order``)."""
        return self.coupling in ("full", "first-order")

    @property
    def n(self) -> int:
        """Its coordinates (axial and transverse)."""
        return self.basis.n_axial + self.basis.n_transverse


@dataclasses.dataclass(frozen=True)
class Structure:
    """A rigid hub with the beams of ``mounts`` clamped to it (see the module notes).

    Parameters
    ----------
    mounts : sequence of Mount
        The beams, in order; their coordinates follow the hub angle in this order,
        ``q = (theta, A_1, B_1, A_2, B_2, ...)`` (3-D: ``(theta, A_1, B_1, C_1, ...)``, ``C`` the
        flapwise coordinates).
    hub_inertia, gravity, gravity_angle, gravity_z : float, optional
        The hub's ``J_h`` (kg m^2) and the gravity ``g`` (m/s^2), its direction (rad) and its
        component along the hub axis (m/s^2, 3-D; see :class:`~symbeam.beam.Beam`); by default
        the first beam's. They are written into every mount's beam, so that each beam reads as
        the structure's.
    dims : {2, 3}
        ``2``: the planar model (the beams bend in the plane of rotation only); ``3``: they
        bend out of it as well (:mod:`symbeam.model.spatial`), each with its own precone.

    Examples
    --------
    Three alike beams 120 degrees apart on a hub of 2 kg m^2 (a rotor), the model of them:

    >>> import math
    >>> from symbeam import Beam, HubBeamModel, NSPIM
    >>> beam = Beam.named("wu-haug")
    >>> rotor = Structure(tuple(Mount(beam, NSPIM(5, 8.0), angle=2 * math.pi * k / 3) for k in range(3)),
    ...                   hub_inertia=2.0)
    >>> rotor.n, rotor.beams[2].hub_inertia
    (25, 2.0)
    >>> HubBeamModel.of(rotor).dofs
    24
    """

    mounts: tuple
    hub_inertia: float | None = None
    gravity: float | None = None
    gravity_angle: float | None = None
    gravity_z: float | None = None
    dims: int = 2

    def __post_init__(self):
        mounts = tuple(self.mounts) if isinstance(self.mounts, (list, tuple)) else None
        if not mounts or not all(isinstance(m, Mount) for m in mounts):
            raise bad_value("mounts", self.mounts, "a non-empty sequence of symbeam.model.structure.Mount")
        if self.dims not in DIMS or isinstance(self.dims, bool):
            raise bad_value("dims", self.dims, "2 (the plane of rotation) or 3 (out of it too)")
        first = mounts[0].beam
        hub = {f: getattr(first, f) if getattr(self, f) is None else getattr(self, f) for f in HUB_FIELDS}
        mounts = tuple(dataclasses.replace(m, beam=m.beam.replace(**hub)) if any(
            getattr(m.beam, f) != v for f, v in hub.items()) else m for m in mounts)
        object.__setattr__(self, "mounts", mounts)
        for field, value in hub.items():
            object.__setattr__(self, field, float(getattr(mounts[0].beam, field)))
        if self.dims == 2:
            for k, m in enumerate(mounts):
                for field, what in (("precone", "a precone"), ("gravity_z", "gravity along the hub axis")):
                    if getattr(m.beam, field) != 0:
                        name = f"beam[{k}].{field}" if len(mounts) > 1 else field
                        raise bad_value(name, getattr(m.beam, field), f"0 in a planar model: {what} needs the "
                                        "3-D model (dims=3)")
        if self.sectioned:
            _check_sections(mounts, self.dims)
        else:
            for k, m in enumerate(mounts):
                for field in ("pitch", "pretwist") + tuple(TIP_TENSOR.values()):
                    if getattr(m.beam, field) not in (0, None):
                        name = f"beam[{k}].{field}" if len(mounts) > 1 else field
                        raise bad_value(name, getattr(m.beam, field), "0 for a section of equal bending stiffnesses "
                                        "without torsion (give the torsion constant J and the shear modulus G, or "
                                        "unequal I_flap and I, for the section's frame)")

    @classmethod
    def single(cls, beam: Beam, basis: ShapeBasis, coupling: str = DEFAULT_COUPLING, dims: int = 2) -> "Structure":
        """One beam at the mount angle 0: the hub-beam system of :class:`~symbeam.model.hub_beam.HubBeamModel`."""
        return cls((Mount(beam, basis, coupling),), dims=dims)

    @property
    def fields(self) -> int:
        """Fields a beam has: axial and lagwise (2), flapwise (3), the twist (4)."""
        return self.dims + self.sectioned

    @property
    def sectioned(self) -> bool:
        """Whether the beams carry the section's frame and a twist field (any beam's
        :attr:`Beam.sectioned <symbeam.beam.Beam.sectioned>`: then every beam's)."""
        return any(m.beam.sectioned for m in self.mounts)

    def mount_size(self, k: int) -> int:
        """Beam ``k``'s coordinates: axial and transverse, flapwise in 3-D, twist with the section."""
        m = self.mounts[k]
        return m.n + (m.basis.n_transverse if self.dims == 3 else 0) + (m.basis.n_twist if self.sectioned else 0)

    @property
    def beams(self) -> tuple[Beam, ...]:
        return tuple(m.beam for m in self.mounts)

    def first_index(self, k: int) -> int:
        """Where beam ``k``'s coordinates start in ``q`` (after the hub angle and the beams before)."""
        return 1 + sum(self.mount_size(j) for j in range(k))

    @property
    def n(self) -> int:
        """All coordinates, the hub angle included."""
        return self.first_index(len(self.mounts))

    def terms(self, extra=()) -> tuple[tuple[frozenset, ...], bool]:
        """Each beam's terms (of :data:`BEAM_TERMS`) and whether gravity is in: those its values
        need (:attr:`Beam.terms <symbeam.beam.Beam.terms>`) and those of ``extra``, for every beam."""
        extra = frozenset(_checked_terms(extra))
        own = tuple(frozenset((m.beam.terms | extra) & set(BEAM_TERMS)) for m in self.mounts)
        return own, "gravity" in extra or any("gravity" in b.terms for b in self.beams)

    def replaced(self, beams) -> "Structure":
        """The same structure with other beams (each of the length of the one it replaces); the
        hub's fields are the first new beam's."""
        beams = list(beams)
        if len(beams) != len(self.mounts) or not all(isinstance(b, Beam) for b in beams):
            raise bad_value("beams", beams, f"{len(self.mounts)} symbeam.Beam (one a mount)")
        for k, (m, b) in enumerate(zip(self.mounts, beams)):
            if abs(b.length - m.beam.length) > 1e-12 * m.beam.length:
                raise bad_value(f"beam[{k}].length" if len(beams) > 1 else "beam.length", b.length, f"{m.beam.length} (the length is structural: "
                                "another length needs another model)")
        return Structure(tuple(dataclasses.replace(m, beam=b) for m, b in zip(self.mounts, beams)), dims=self.dims)

    def describe(self) -> str:
        lines = [f"hub: J_h = {self.hub_inertia:g} kg m^2" + (f", gravity {self.gravity:g} m/s^2 at "
                                                               f"{self.gravity_angle:g} rad" if self.gravity else "")
                 + (f", gravity along the hub axis {self.gravity_z:g} m/s^2" if self.gravity_z else "")
                 + (", 3-D" if self.dims == 3 else "")]
        for k, m in enumerate(self.mounts):
            cone = f", precone {m.beam.precone:g} rad" if m.beam.precone else ""
            lines.append(f"beam {k + 1} at {m.angle:g} rad, radius {m.beam.hub_radius:g} m{cone}: {m.coupling}, "
                         f"{m.basis.describe()}")
        return "\n".join(lines)


def _check_sections(mounts, dims: int) -> None:
    """A structure with the section's frame: 3-D, every beam with a torsional stiffness, a model
    that carries the frame (``exact``; ``first-order`` at a uniform pitch)."""
    for k, m in enumerate(mounts):
        name = (lambda f: f"beam[{k}].{f}") if len(mounts) > 1 else (lambda f: f)
        if dims != 3:
            raise bad_value("dims", dims, "3: torsion and unequal bending stiffnesses (the section's frame) need "
                            f"the 3-D model (beam {k + 1}: J = {m.beam.J:g}, I_flap = {m.beam.value('I_flap'):g}, "
                            f"I = {m.beam.I:g})")
        for field in ("J", "G"):
            if not getattr(m.beam, field) > 0:
                raise bad_value(name(field), getattr(m.beam, field), "a positive value: a beam with the section's "
                                "frame (unequal bending stiffnesses or torsion) needs its torsional stiffness G J")
        if m.coupling not in SECTION_COUPLINGS:
            raise bad_value("coupling", m.coupling, f"one of {SECTION_COUPLINGS} for torsion or unequal bending "
                            "stiffnesses (the 'full' and 'zero' models have no section's frame: use 'exact')")
        if m.coupling == "first-order" and m.beam.pretwist != 0:
            raise bad_value(name("pretwist"), m.beam.pretwist, "0 in the 'first-order' model (its bending "
                            "stiffness is turned by a uniform pitch): a pretwist needs 'exact'")


def _checked_terms(terms) -> tuple[str, ...]:
    terms = (terms,) if isinstance(terms, str) else tuple(terms)
    for t in terms:
        if t not in TERMS:
            raise bad_value("terms", terms, f"names from {tuple(TERMS)}")
    return terms


@dataclasses.dataclass(frozen=True)
class ParameterLayout:
    """The parameters ``p`` of a structure's derivation: names, and the field each one reads.

    One beam: ``E, rho, S, I, J_h, a`` (:data:`symbeam.beam.PARAMETERS`; 3-D: and the precone
    ``beta``; with the section's frame: ``I_flap, G, J, I_p, theta_p, k_p``, :data:`symbeam.beam.SECTION`),
    then its terms' (tip ``m_t, J_t, d_t``, and with the section ``J_t1, J_t33, J_t12, J_t13, J_t23``,
    :data:`symbeam.beam.TIP_TENSOR`; damping ``d_eps, d_K``), then gravity's
    ``g, g_angle`` (3-D: and ``g_z``; :data:`symbeam.beam.TERMS`, :data:`symbeam.beam.SPATIAL`).
    Several beams: the same, the beams' names numbered from 1 (``E[1], ..., E[2], ...``); the
    hub's ``J_h`` in the first beam's place only.
    """

    names: tuple[str, ...]
    #: ``(mount index, Beam field)`` of each name (the hub's fields read from the first beam)
    fields: tuple[tuple[int, str], ...]
    terms: tuple[frozenset, ...]
    gravity: bool

    @classmethod
    def of(cls, structure: Structure, extra=()) -> "ParameterLayout":
        own, gravity = structure.terms(extra)
        several = len(structure.mounts) > 1
        names, fields = [], []
        for k, terms in enumerate(own):
            entries = [(n, f) for n, f in PARAMETERS.items() if k == 0 or f != "hub_inertia"]
            entries += [("beta", SPATIAL["beta"])] if structure.dims == 3 else []
            entries += list(SECTION.items()) if structure.sectioned else []
            entries += [e for t in BEAM_TERMS if t in terms for e in TERMS[t].items()]
            entries += list(TIP_TENSOR.items()) if structure.sectioned and "tip" in terms else []
            for name, field in entries:
                names.append(f"{name}[{k + 1}]" if several and field not in HUB_FIELDS else name)
                fields.append((k, field))
        if gravity:
            entries = list(TERMS["gravity"].items()) + ([("g_z", SPATIAL["g_z"])] if structure.dims == 3 else [])
            names += [n for n, _ in entries]
            fields += [(0, f) for _, f in entries]
        return cls(tuple(names), tuple(fields), own, gravity)

    def values(self, structure: Structure) -> np.ndarray:
        """The values of :attr:`names` of ``structure`` (beams of the same terms or fewer)."""
        return np.array([float(structure.mounts[k].beam.value(f)) for k, f in self.fields])

    def symbols(self, structure: Structure, p) -> list[BeamSymbols]:
        """Each mount's parameters as the entries of ``p`` (:class:`~symbeam.beam.BeamSymbols`;
        a term a beam does not have reads 0); the hub's fields are the same symbols in every one."""
        at = {kf: p[i] for i, kf in enumerate(self.fields)}
        hub = {f: at[(0, f)] for f in HUB_FIELDS if (0, f) in at}
        out = []
        for k, m in enumerate(structure.mounts):
            base = [at[(k, f)] if f != "hub_inertia" else hub["hub_inertia"] for f in PARAMETERS.values()]
            extra = {f: at[(k, f)] for t in BEAM_TERMS if t in self.terms[k] for f in TERMS[t].values()}
            extra.update({f: v for f, v in hub.items() if f != "hub_inertia"})
            if (k, SPATIAL["beta"]) in at:
                extra["precone"] = at[(k, SPATIAL["beta"])]
            extra.update({f: at[(k, f)] for f in list(SECTION.values()) + list(TIP_TENSOR.values()) if (k, f) in at})
            out.append(BeamSymbols.of(m.beam.length, base, **extra))
        return out

    def covers(self, structure: Structure) -> bool:
        """Whether every term ``structure``'s values need is in this layout."""
        own, gravity = structure.terms()
        return (self.gravity or not gravity) and all(t <= mine for t, mine in zip(own, self.terms))
