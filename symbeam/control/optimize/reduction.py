"""The model the optimiser works on: a Rayleigh-Ritz reduction of the given one to a few modes
(:class:`~symbeam.bases.projected.ProjectedBasis`, through the same Lagrange derivation)."""

from __future__ import annotations

import dataclasses
import weakref

import numpy as np

from ...bases.projected import ProjectedBasis, tip_mass
from ...errors import bad_value
from ...model.hub_beam import HubBeamModel
from ...model.structure import Structure


#: The models of the hierarchy an ``exact`` model may be reduced to, the first the default (see
#: :class:`Reduction`); ``kinematics="auto"`` chooses between them slew by slew.
EXACT_REDUCED = ("full", "first-order")
#: What :attr:`Reduction.kinematics` may be.
KINEMATICS = EXACT_REDUCED + ("auto",)


@dataclasses.dataclass(frozen=True)
class Reduction:
    """The model the optimiser works on: a few modes of the given model's basis.

    The optimiser's model is ``HubBeamModel(beam, ProjectedBasis(basis, k, m, ...), coupling)``
    (a Rayleigh-Ritz reduction derived by the same generic Lagrange code), with the bending
    modes of the beam on the free hub (``hub="free"``: the reduced model has exactly the
    given model's first ``k`` hub-coupled frequencies at rest) or clamped to a fixed hub
    (``hub="clamped"``). The verification still simulates the given, full model. Of several
    beams on the hub (:meth:`HubBeamModel.of <symbeam.model.hub_beam.HubBeamModel.of>`) each beam is
    reduced to its own modes, on a free hub that carries the other beams as rigid bodies (their
    rotary inertia added to the hub's) or clamped.

    ``transverse_modes`` larger than the basis has are capped at what it has (the command line
    refuses them).

    Of an ``exact`` model the reduction is the ``full`` model of the reduced basis (the
    foreshortening kept in full, the strains linear) or the paper's ``first-order`` one
    (``kinematics``), which the given model's own simulations then correct
    (:mod:`symbeam.control.optimize.correction`). Neither is the better surrogate of the exact
    model for every slew: with a payload at 8 % of the length the first-order model is off by
    3e-2 m in the tip's response where ``full`` is off by 1.5e-2 m, and its corrections stop
    converging (1 kg at the tip of the Wu-Haug beam, 1 rad in 6 s: first-order 3.1e-3 m after
    six passes, full 6.1e-5 m), while on a fast slew of two beams ``full`` softens and its
    corrections diverge (0.5 rad in 4 s: full 1.5e-2 m, first-order 7.0e-4 m). So by default
    (``"auto"``) each is solved uncorrected and corrected once, and the one whose torque of
    these two passes the exact model ends with less vibration is corrected on (the uncorrected
    optimum alone chose first-order for two beams on a free hub, whose corrections then never
    improved on it: 8.0e-4 m against full's 1.2e-6 m). A reduced exact model needs
    axial functions that carry the foreshortening (:class:`~symbeam.bases.projected.ProjectedBasis`
    with ``foreshortening=True``), whose axial stiffness makes the collocation problem stiff
    (2 modes with their 3 foreshortening shapes: IPOPT did not converge in 300 iterations
    where the first-order reduction converges in a few seconds).
    """

    transverse_modes: int = 3
    axial_modes: int = 0
    hub: str = "free"
    #: of an exact model: one of :data:`EXACT_REDUCED`, or ``"auto"``, the one whose first two
    #: passes' better torque the model itself leaves with less vibration (:meth:`Slew.solve
    #: <symbeam.control.optimize.Slew.solve>` tries each)
    kinematics: str = "auto"

    def __post_init__(self):
        if not (isinstance(self.transverse_modes, int) and self.transverse_modes >= 1):
            raise bad_value("transverse_modes", self.transverse_modes, "an integer >= 1")
        if not (isinstance(self.axial_modes, int) and self.axial_modes >= 0):
            raise bad_value("axial_modes", self.axial_modes, "an integer >= 0")
        if self.hub not in ("free", "clamped"):
            raise bad_value("hub", self.hub, "'free' or 'clamped'")
        if self.kinematics not in KINEMATICS:
            raise bad_value("kinematics", self.kinematics, f"one of {KINEMATICS}")

    def apply(self, model: HubBeamModel) -> HubBeamModel:
        """The reduced model of ``model`` (cached per model): each beam's basis reduced to its
        modes, the hub, the mount angles and the parameters as they are."""
        cache = _REDUCED.setdefault(model, {})
        if self not in cache:
            s = model.structure
            exact = EXACT_REDUCED[0] if self.kinematics == "auto" else self.kinematics
            if s.sectioned and exact == "full":      # no section's frame in 'full': the twist linear
                if self.kinematics != "auto":
                    raise bad_value("kinematics", exact, "'first-order' or 'auto' for beams with the section's frame "
                                    "(torsion or unequal bending stiffnesses: 'full' has no section's frame)")
                exact = "first-order"
            coupling = lambda c: exact if c == "exact" else c
            mounts = [dataclasses.replace(m, basis=self._basis(model, k), coupling=coupling(m.coupling))
                      for k, m in enumerate(s.mounts)]
            if len(mounts) == 1:
                cache[self] = HubBeamModel(model.beam, mounts[0].basis, mounts[0].coupling, dims=model.dims)
            else:
                cache[self] = HubBeamModel.of(Structure(tuple(mounts), s.hub_inertia, s.gravity, s.gravity_angle,
                                                        s.gravity_z, dims=s.dims), parametric=model.parametric)
        return cache[self]

    def _basis(self, model: HubBeamModel, k: int) -> ProjectedBasis:
        """Beam ``k``'s reduced basis: its modes, with its tip body, clamped or on a free hub whose
        inertia is the hub's and the other beams' (taken rigid, with their tip bodies)."""
        m = model.structure.mounts[k]
        b, beam = m.basis, m.beam
        hub = None
        if self.hub == "free":
            others = sum(_rigid_inertia(o.beam) for j, o in enumerate(model.structure.mounts) if j != k)
            hub = (beam.hub_inertia + others) / beam.mass_per_length
        rho_s = beam.mass_per_length              # the modes carry the beam's tip body
        tip = (beam.tip_mass / rho_s, beam.tip_inertia / rho_s, beam.tip_offset)
        return ProjectedBasis(b, min(self.transverse_modes, b.n_transverse), min(self.axial_modes, b.n_axial),
                              hub_inertia=hub, hub_radius=beam.hub_radius, tip=tip)

    def projector(self, model: HubBeamModel) -> np.ndarray:
        """The matrix taking ``model``'s coordinates ``(theta, A_1, B_1, ...)`` to the reduced
        model's: the hub angle as it is, each field of each beam by its least-squares projection
        onto the reduced functions in the inner product of the mass at rest,
        ``P = (int Phi_r^T Phi_r + T_rr)^-1 (int Phi_r^T Phi + T_r)``, ``T`` the tip body's mass
        (:func:`~symbeam.bases.projected.tip_mass`; bending only): the reduced state moves the
        body as the given one does, not only the beam (of a bare beam, the L2 projection). A 3-D
        model's flapwise field is projected as its transverse one (the same functions)."""
        reduced = self.apply(model)
        P = np.zeros((reduced.n, model.n))
        P[0, 0] = 1.0
        blocks = lambda mdl: [f + ((mdl.flap_blocks[k],) if mdl.dims == 3 else ()) for k, f in enumerate(mdl.field_blocks)]
        pairs = zip(model.structure.mounts, reduced.structure.mounts, blocks(model), blocks(reduced))
        for m, r, fields, rfields in pairs:
            full, red = m.basis, r.basis
            x, w, _ = full.quadrature(2 * max(full.degree or 0, red.degree or 0) + 2)
            for field, cols, rows in zip(("axial", "transverse", "transverse"), fields, rfields):
                phi_r = getattr(red, field)(x)
                if phi_r.shape[1] == 0:
                    continue
                phi = getattr(full, field + "_sparse")(x).toarray()
                gram, cross = (phi_r * w[:, None]).T @ phi_r, (phi_r * w[:, None]).T @ phi
                if field == "transverse":             # the tip body moves with the bending
                    gram, cross = gram + tip_mass(red.tip, red, red), cross + tip_mass(red.tip, red, full)
                P[np.ix_(1 + rows, 1 + cols)] = np.linalg.solve(gram, cross)
        return P

    def describe(self) -> str:
        kinematics = "" if self.kinematics == "auto" else f", {self.kinematics} kinematics"
        return f"{self.transverse_modes} bending ({self.hub}-hub) + {self.axial_modes} axial modes{kinematics}"


_REDUCED: "weakref.WeakKeyDictionary[HubBeamModel, dict]" = weakref.WeakKeyDictionary()


def _rigid_inertia(beam) -> float:
    """A beam's rotary inertia about the hub axis, undeformed, with its tip body."""
    arm = beam.hub_radius + beam.length + beam.tip_offset
    return beam.beam_inertia + beam.tip_mass * arm**2 + beam.tip_inertia
