"""The analysis stage: what is computed from models and simulations.

Statics (:mod:`~symbeam.analysis.static`, the sagged start :mod:`~symbeam.analysis.equilibrium`),
the closed-form references (:mod:`~symbeam.analysis.closed_form`: circular arc, elastica,
cantilever), linearisation (:mod:`~symbeam.analysis.linear`), modal analysis and the Campbell
diagram (:mod:`symbeam.analysis.modal`), parameter sweeps (:mod:`~symbeam.analysis.sweep`), and
the paper's cases and their comparisons (:mod:`~symbeam.analysis.cases`,
:mod:`~symbeam.analysis.compare`).
"""
