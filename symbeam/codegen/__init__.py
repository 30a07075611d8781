"""The code-generation stage: a :class:`~symbeam.assembly.dae.SystemDAE` written as C.

:mod:`~symbeam.codegen.generate` writes the DAE, its Jacobian and its readout as self-contained
C and keeps the compiled libraries in a cache, :mod:`~symbeam.codegen.compiler` finds and runs
the C compiler, :mod:`~symbeam.codegen.fmu` packs a model as a co-simulation FMU.
"""
