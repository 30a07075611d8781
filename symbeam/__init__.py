"""symbeam: symbolic dynamics of rigid-flexible hub-beam systems on CasADi.

Pipeline: :class:`Beam` + a :class:`ShapeBasis` -> symbolic energies ->
:class:`EquationsOfMotion` (one generic Lagrange derivation) -> CasADi
integrators -> :class:`SimulationResult`.
"""

from .bases import NSPIM, AssumedModes, HermiteFEM, ShapeBasis, make_basis, register_basis
from .bc import End, parse_bc
from .beam import Beam
from .drive import AppliedTorque, PrescribedSpin, SineTorque, SpinUp
from .analysis.equilibrium import static_equilibrium
from .errors import SimulationError, SymbeamError
from .model.lagrange import EquationsOfMotion, derive
from .model.hub_beam import HubBeamModel
from .simulation.result import SimulationResult
from .simulation.simulate import simulate
from .analysis.static import Load, natural_frequencies, solve_static
from .model.structure import Mount, Structure
from .version import __version__
from .analysis import cases

__all__ = ["Beam", "End", "parse_bc", "ShapeBasis", "NSPIM", "HermiteFEM", "AssumedModes",
           "make_basis", "register_basis", "SimulationError", "SymbeamError", "Load", "solve_static",
           "natural_frequencies", "EquationsOfMotion", "derive", "HubBeamModel", "PrescribedSpin",
           "SpinUp", "AppliedTorque", "SineTorque", "simulate", "SimulationResult", "cases", "Structure", "Mount",
           "static_equilibrium"]
