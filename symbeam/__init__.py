"""symbeam: symbolic dynamics of rigid-flexible hub-beam systems on CasADi.

Pipeline: :class:`Beam` + a :class:`ShapeBasis` -> symbolic energies ->
:class:`EquationsOfMotion` (one generic Lagrange derivation) -> CasADi
integrators -> :class:`SimulationResult`.
"""

from .bases import NSPIM, AssumedModes, HermiteFEM, ShapeBasis, make_basis, register_basis
from .bc import End, parse_bc
from .beam import Beam
from .drive import AppliedTorque, PrescribedSpin, SineTorque, SpinUp
from .equilibrium import static_equilibrium
from .errors import SimulationError, SymbeamError
from .lagrange import EquationsOfMotion, derive
from .model import HubBeamModel
from .result import SimulationResult
from .simulate import simulate
from .static import Load, natural_frequencies, solve_static
from .structure import Mount, Structure
from .version import __version__
from . import cases

__all__ = ["Beam", "End", "parse_bc", "ShapeBasis", "NSPIM", "HermiteFEM", "AssumedModes",
           "make_basis", "register_basis", "SimulationError", "SymbeamError", "Load", "solve_static",
           "natural_frequencies", "EquationsOfMotion", "derive", "HubBeamModel", "PrescribedSpin",
           "SpinUp", "AppliedTorque", "SineTorque", "simulate", "SimulationResult", "cases", "Structure", "Mount",
           "static_equilibrium"]
