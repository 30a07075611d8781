"""The assembly stage: the model's equations become the DAE that ``casadi.integrator`` takes.

The equations are taken flat (one scalar expression graph, from the model) or assembled from
cells as a finite-element code assembles elements (:mod:`~symbeam.assembly.cells`,
:mod:`~symbeam.assembly.cell_data`, :mod:`~symbeam.assembly.compact`, the section's strains by
:mod:`~symbeam.assembly.section_cells`); :mod:`~symbeam.assembly.dae`
turns them into a :class:`~symbeam.assembly.dae.SystemDAE` (the implicit form, or the explicit
one, :mod:`~symbeam.assembly.explicit`), its algebraic variables in a banded order
(:mod:`~symbeam.assembly.ordering`).
"""
