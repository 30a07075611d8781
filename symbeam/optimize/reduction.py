"""The model the optimiser works on: a Rayleigh-Ritz reduction of the given one to a few modes
(:class:`~symbeam.bases.projected.ProjectedBasis`, through the same Lagrange derivation)."""

from __future__ import annotations

import dataclasses
import weakref

import numpy as np
import scipy.linalg

from ..bases.projected import ProjectedBasis
from ..energies import PAPER_COUPLING
from ..errors import bad_value
from ..model import HubBeamModel


@dataclasses.dataclass(frozen=True)
class Reduction:
    """The model the optimiser works on: a few modes of the given model's basis.

    The optimiser's model is ``HubBeamModel(beam, ProjectedBasis(basis, k, m, ...), coupling)``
    (a Rayleigh-Ritz reduction derived by the same generic Lagrange code), with the bending
    modes of the beam on the free hub (``hub="free"``: the reduced model has exactly the
    given model's first ``k`` hub-coupled frequencies at rest) or clamped to a fixed hub
    (``hub="clamped"``). The verification still simulates the given, full model.

    ``transverse_modes`` larger than the basis has are capped at what it has (the command line
    refuses them).

    Of an ``exact`` model the reduction is the ``first-order`` model of the reduced basis (the
    paper's; within 1 % of the exact one at small deformation), which the given model's own
    simulations then correct (:mod:`symbeam.optimize.correction`): a reduced exact model needs
    axial functions that carry the foreshortening (:class:`~symbeam.bases.projected.ProjectedBasis`
    with ``foreshortening=True``), whose axial stiffness makes the collocation problem stiff
    (2 modes with their 3 foreshortening shapes: IPOPT did not converge in 300 iterations
    where the first-order reduction converges in a few seconds).
    """

    transverse_modes: int = 3
    axial_modes: int = 0
    hub: str = "free"

    def __post_init__(self):
        if not (isinstance(self.transverse_modes, int) and self.transverse_modes >= 1):
            raise bad_value("transverse_modes", self.transverse_modes, "an integer >= 1")
        if not (isinstance(self.axial_modes, int) and self.axial_modes >= 0):
            raise bad_value("axial_modes", self.axial_modes, "an integer >= 0")
        if self.hub not in ("free", "clamped"):
            raise bad_value("hub", self.hub, "'free' or 'clamped'")

    def apply(self, model: HubBeamModel) -> HubBeamModel:
        """The reduced model of ``model`` (cached per model)."""
        cache = _REDUCED.setdefault(model, {})
        if self not in cache:
            b, beam = model.basis, model.beam
            hub = beam.hub_inertia / beam.mass_per_length if self.hub == "free" else None
            basis = ProjectedBasis(b, min(self.transverse_modes, b.n_transverse),
                                   min(self.axial_modes, b.n_axial), hub_inertia=hub,
                                   hub_radius=beam.hub_radius)
            coupling = PAPER_COUPLING if model.coupling == "exact" else model.coupling
            cache[self] = HubBeamModel(beam, basis, coupling)
        return cache[self]

    def projector(self, model: HubBeamModel) -> np.ndarray:
        """The matrix taking ``model``'s coordinates ``(theta, A, B)`` to the reduced model's: the
        hub angle as it is, each field by its least-squares (L2) projection onto the reduced
        functions, ``P = (int Phi_r^T Phi_r)^-1 int Phi_r^T Phi``."""
        reduced = self.apply(model).basis
        full = model.basis
        x, w, _ = full.quadrature(2 * max(full.degree or 0, reduced.degree or 0) + 2)
        blocks = [np.ones((1, 1))]
        for field in ("axial", "transverse"):
            r = getattr(reduced, field)(x)
            f = getattr(full, field + "_sparse")(x).toarray()
            if r.shape[1] == 0:
                blocks.append(np.zeros((0, f.shape[1])))
                continue
            blocks.append(np.linalg.solve((r * w[:, None]).T @ r, (r * w[:, None]).T @ f))
        return scipy.linalg.block_diag(*blocks)

    def describe(self) -> str:
        return f"{self.transverse_modes} bending ({self.hub}-hub) + {self.axial_modes} axial modes"


_REDUCED: "weakref.WeakKeyDictionary[HubBeamModel, dict]" = weakref.WeakKeyDictionary()
