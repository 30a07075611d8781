"""The simulation stage: a DAE integrated into a :class:`~symbeam.simulation.result.SimulationResult`.

:func:`symbeam.simulate` (:mod:`~symbeam.simulation.simulate`) runs its phases in turn: the
inputs checked (:mod:`~symbeam.simulation.checks`), the DAE built, a consistent start
(:mod:`~symbeam.simulation.start`), the integration by SUNDIALS
(:mod:`~symbeam.simulation.integrate`) or by the Radau IIA integrator in C
(:mod:`~symbeam.simulation.radau`), and the readout of the named channels
(:mod:`~symbeam.simulation.readout`) into the result, which plots its tip
(:mod:`~symbeam.simulation.plotting`).
"""
