"""symbeam: symbolic dynamics of rigid-flexible hub-beam systems on CasADi.

Pipeline: :class:`Beam` + a :class:`ShapeBasis` -> symbolic energies ->
:class:`EquationsOfMotion` (one generic Lagrange derivation) -> CasADi
integrators -> :class:`SimulationResult`.
"""

import importlib

from .version import __version__

#: Where each public name is defined: imported on first use, so that ``import symbeam.cli`` (the
#: command line's entry point) loads no numerical library before its handling of Ctrl-C is in place.
_EXPORTS = {**dict.fromkeys(("NSPIM", "AssumedModes", "HermiteFEM", "ShapeBasis", "make_basis", "register_basis"),
                            "bases"),
            "End": "bc", "parse_bc": "bc", "Beam": "beam",
            **dict.fromkeys(("AppliedTorque", "PrescribedSpin", "SineTorque", "SpinUp"), "drive"),
            "static_equilibrium": "analysis.equilibrium", "SimulationError": "errors", "SymbeamError": "errors",
            "EquationsOfMotion": "model.lagrange", "derive": "model.lagrange", "HubBeamModel": "model.hub_beam",
            "SimulationResult": "simulation.result", "simulate": "simulation.simulate",
            **dict.fromkeys(("Load", "natural_frequencies", "solve_static"), "analysis.static"),
            "Mount": "model.structure", "Structure": "model.structure"}
_MODULES = {"cases": "analysis.cases"}


def __getattr__(name: str):
    if name in _MODULES:
        value = importlib.import_module(f"{__name__}.{_MODULES[name]}")
    elif name in _EXPORTS:
        value = getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    else:
        raise AttributeError(f"module 'symbeam' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS) | set(_MODULES))


__all__ = ["Beam", "End", "parse_bc", "ShapeBasis", "NSPIM", "HermiteFEM", "AssumedModes",
           "make_basis", "register_basis", "SimulationError", "SymbeamError", "Load", "solve_static",
           "natural_frequencies", "EquationsOfMotion", "derive", "HubBeamModel", "PrescribedSpin",
           "SpinUp", "AppliedTorque", "SineTorque", "simulate", "SimulationResult", "cases", "Structure", "Mount",
           "static_equilibrium"]
