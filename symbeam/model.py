"""The hub-beam model: beam + basis + coupling -> equations of motion (derived on construction)."""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from .bases import ShapeBasis, make_basis
from .bc import End
from .beam import Beam
from .energies import DEFAULT_COUPLING, hub_beam_energies
from .errors import bad_value
from .lagrange import EquationsOfMotion, derive
from .limits import MAX_AMM_MODES, check_memory, model_bytes


class HubBeamModel:
    """Equations of motion of a rigid hub with a flexible beam clamped to its rim.

    Coordinates ``q = (theta, A, B)``: hub angle, axial coordinates ``A`` and transverse
    coordinates ``B`` of the basis. The equations ``M(q, qd) qdd = f(q, qd, tau)`` are
    derived once, on construction, by :func:`symbeam.lagrange.derive`.

    Parameters
    ----------
    beam : Beam
    basis : ShapeBasis
        Clamped at x = 0 (the hub), usually free at x = L. The model keeps
        ``basis.for_coupling(coupling)`` (Hermite FEM takes Hermite axial functions under
        ``"exact"``).
    coupling : {"exact", "full", "first-order", "zero"}
        The model of the hierarchy (see :mod:`symbeam.energies`): ``exact`` kinematics and
        strains (the default), ``full`` and ``first-order`` (the paper's) foreshortening, or
        ``zero``.

    Examples
    --------
    >>> from symbeam import Beam, NSPIM
    >>> beam = Beam.named("wu-haug")
    >>> model = HubBeamModel(beam, NSPIM(5, beam.length))
    >>> model.eom.n
    9
    """

    def __init__(self, beam: Beam, basis: ShapeBasis, coupling: str = DEFAULT_COUPLING):
        if basis.bc[0] is not End.CLAMPED:
            raise bad_value("basis.bc", basis.bc, "a basis clamped at x = 0 (the hub rim)")
        basis = basis.for_coupling(coupling)
        _check_size(basis)
        self.beam, self.basis, self.coupling = beam, basis, coupling
        start = time.perf_counter()
        e = hub_beam_energies(beam, basis, coupling)
        self.energies = e
        self.eom: EquationsOfMotion = derive(e.T, e.V, e.q, e.qd, e.Q, e.tau, e.labels,
                                             cumulative=e.cumulative)
        q, qd = e.q, e.qd
        momentum = ca.gradient(e.T, qd)[0]        # angular momentum about the hub axis
        self.outputs = ca.Function(
            "outputs", [q, qd], [e.tip_ux, e.tip_uy, e.tip_vy, e.T, e.V, momentum],
            ["q", "qd"], ["tip_ux", "tip_uy", "tip_vy", "kinetic", "strain", "angular_momentum"])
        self.derive_s = time.perf_counter() - start

    @classmethod
    def build(cls, basis: str, size, beam: Beam | str = "wu-haug", coupling: str = DEFAULT_COUPLING) -> "HubBeamModel":
        """Model of a named basis on a clamped-free beam: ``HubBeamModel.build("nspim", 21)``."""
        beam = Beam.named(beam) if isinstance(beam, str) else beam
        return cls(beam, make_basis(basis, size, beam.length, "cantilever"), coupling)

    @property
    def n(self) -> int:
        """Number of coordinates including the hub angle."""
        return self.eom.n

    @property
    def flexible(self) -> slice:
        """Index range of the deformation coordinates in ``q``."""
        return slice(1, self.n)

    @property
    def dofs(self) -> int:
        """Deformation DOFs (axial + transverse) after boundary conditions."""
        return self.n - 1

    def describe(self) -> str:
        return (f"hub-beam model, coupling {self.coupling}, {self.basis.describe()}\n"
                f"q = (theta, A[{self.energies.n_axial}], B[{self.energies.n_transverse}]): "
                + ", ".join(self.eom.labels))

    def __repr__(self) -> str:
        return f"<HubBeamModel {self.basis.name} {self.dofs} DOFs coupling={self.coupling}>"


def _check_size(basis: ShapeBasis) -> None:
    """Refuse up front a model too large to derive and integrate (see :mod:`symbeam.limits`)."""
    dofs = basis.n_axial + basis.n_transverse
    if basis.degree is None and basis.n_transverse > MAX_AMM_MODES:
        raise bad_value("modes", basis.n_transverse,
                        f"at most {MAX_AMM_MODES} global functions (the equations couple every pair at "
                        f"every point: about {0.0125 * basis.n_transverse**2:.0f} s to derive, more to "
                        "integrate); for more DOFs use nspim or fem")
    check_memory(f"size of {basis.name}", f"{basis.raw_dofs} raw DOFs ({dofs} coordinates)", model_bytes(dofs),
                 "use fewer nodes, elements or modes")


def rigid_state(model: HubBeamModel, theta: float = 0.0, omega: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``(q, qd)`` of the undeformed beam at hub angle ``theta`` and rate ``omega``."""
    q, qd = np.zeros(model.n), np.zeros(model.n)
    q[0], qd[0] = theta, omega
    return q, qd
