"""The model stage: a beam and its basis become energies and Lagrange's equations.

:mod:`~symbeam.model.energies` writes the kinetic and strain energies of each coupling model,
:mod:`~symbeam.model.attachments` what tip bodies, gravity and damping add, and
:mod:`~symbeam.model.lagrange` derives the equations of motion from them for any basis;
:mod:`~symbeam.model.structure` (and its TOML reader :mod:`~symbeam.model.structure_file`)
puts several beams on one hub, and :class:`~symbeam.model.hub_beam.HubBeamModel` holds the
derivation. Imports only the vocabulary (:mod:`symbeam.beam`, :mod:`symbeam.bc`, ...) and
:mod:`symbeam.bases`.
"""
