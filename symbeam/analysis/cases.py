"""The paper's cases as canned models, shared by examples, tests and benchmarks.

Examples
--------
>>> from symbeam import cases
>>> c = cases.get("spinup-slow")
>>> c.drive
SpinUp(omega0=4.0, ts=15.0, theta0=0.0)
>>> c.run("nspim", 21, t_end=1.0)               # NS-PIM 21 nodes, the first second
<SimulationResult nspim 101 points t=[0, 1] s>
"""

from __future__ import annotations

import dataclasses

from ..beam import Beam
from ..drive import SineTorque, SpinUp
from ..model.energies import PAPER_COUPLING
from ..errors import bad_value
from ..model.hub_beam import HubBeamModel
from ..simulation.result import SimulationResult
from ..simulation.simulate import simulate

#: The discretisations the paper compares (NS-PIM nodes, FEM elements, AMM modes).
PAPER_SIZES = {"nspim": 21, "fem": 10, "amm": 3}


@dataclasses.dataclass(frozen=True)
class Case:
    """One case of the paper: a beam, a hub drive, a time span and where to look.

    Attributes
    ----------
    window : tuple of float
        The span the paper's figures zoom on and its tables measure (after the manoeuvre).
    """

    name: str
    beam: Beam
    drive: object
    t_end: float
    window: tuple[float, float]
    description: str

    def model(self, basis: str, size=None, coupling: str = PAPER_COUPLING) -> HubBeamModel:
        """The derived model of this case for a named basis (paper size and the paper's
        ``first-order`` model by default)."""
        size = PAPER_SIZES.get(basis) if size is None else size
        if size is None:
            raise bad_value("size", size, f"a basis size (no default for basis {basis!r})")
        return HubBeamModel.build(basis, size, self.beam, coupling)

    def run(self, basis: str | HubBeamModel, size=None, coupling: str = PAPER_COUPLING, **kwargs) -> SimulationResult:
        """Simulate this case; ``kwargs`` go to :func:`symbeam.simulate` (``t_end`` defaults to the case's)."""
        model = basis if isinstance(basis, HubBeamModel) else self.model(basis, size, coupling)
        kwargs.setdefault("t_end", self.t_end)
        return simulate(model, self.drive, **kwargs)


_WU_HAUG = Beam.named("wu-haug")

CASES = {
    c.name: c for c in (
        Case("spinup-slow", _WU_HAUG, SpinUp(4.0, 15.0), 20.0, (15.0, 20.0),
             "spin-up to 4 rad/s in 15 s, E = 68.952 GPa (Figs 7-8, Table 4)"),
        Case("spinup-fast", _WU_HAUG.replace(E=50e9), SpinUp(20.0, 15.0), 20.0, (15.0, 20.0),
             "spin-up to 20 rad/s in 15 s, E = 50 GPa (Figs 9-10, Table 5)"),
        Case("large-deformation", _WU_HAUG.replace(E=20e9), SpinUp(20.0, 15.0), 20.0, (15.0, 20.0),
             "spin-up to 20 rad/s in 15 s, E = 20 GPa (Fig 11)"),
        Case("torque-10", _WU_HAUG, SineTorque(10.0, 10.0), 20.0, (10.0, 20.0),
             "sine hub torque 10 N m for 10 s, J_h = 1 kg m^2 (Fig 12)"),
        Case("torque-50", _WU_HAUG, SineTorque(50.0, 10.0), 20.0, (10.0, 20.0),
             "sine hub torque 50 N m for 10 s, J_h = 1 kg m^2 (Fig 13)"),
        Case("kane", Beam.named("kane"), SpinUp(6.0, 15.0), 20.0, (15.0, 20.0),
             "Kane, Ryan & Banerjee (1987): spin-up to 6 rad/s in 15 s, L = 10 m"),
    )
}


def get(name: str) -> Case:
    """A case by name: one of :data:`CASES`."""
    try:
        return CASES[name]
    except KeyError:
        raise bad_value("case", name, f"one of {sorted(CASES)}") from None
