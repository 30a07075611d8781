"""symbeam: symbolic dynamics of rigid-flexible hub-beam systems on CasADi.

Pipeline: :class:`Beam` + a :class:`ShapeBasis` -> symbolic energies ->
:class:`EquationsOfMotion` (one generic Lagrange derivation) -> CasADi
integrators -> :class:`SimulationResult`.
"""

from .bases import NSPIM, AssumedModes, HermiteFEM, ShapeBasis, make_basis, register_basis
from .bc import End, parse_bc
from .beam import Beam
from .errors import SimulationError, SymbeamError

__version__ = "0.1.0"

__all__ = ["Beam", "End", "parse_bc", "ShapeBasis", "NSPIM", "HermiteFEM", "AssumedModes",
           "make_basis", "register_basis", "SimulationError", "SymbeamError"]
