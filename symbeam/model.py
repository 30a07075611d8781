"""The hub-beam model: beam + basis + coupling -> equations of motion (derived on construction)."""

from __future__ import annotations

import copy
import functools
import time

import casadi as ca
import numpy as np

from .bases import ShapeBasis, make_basis
from .bc import End
from .beam import Beam, BeamSymbols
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
    parametric : bool
        ``True`` (default): the beam's parameters ``E, rho, S, I, J_h, a``
        (:data:`symbeam.beam.PARAMETERS`) are symbols, the inputs ``p`` of
        :attr:`equations`; ``beam`` gives their values (:attr:`parameter_values`), and
        :meth:`with_beam` gives the model of another beam of the same length without deriving
        again. ``False``: the numbers are baked into the expressions (as a reference).

    Attributes
    ----------
    equations : EquationsOfMotion
        The derivation, every Function with the parameters as its last input ``p``.
    eom : EquationsOfMotion
        The same equations at this model's parameter values, without ``p`` (derived on first
        use; what :mod:`symbeam.modal`, :mod:`symbeam.optimize` and :mod:`symbeam.static` use).

    Examples
    --------
    >>> from symbeam import Beam, NSPIM
    >>> beam = Beam.named("wu-haug")
    >>> model = HubBeamModel(beam, NSPIM(5, beam.length))
    >>> model.eom.n
    9
    """

    def __init__(self, beam: Beam, basis: ShapeBasis, coupling: str = DEFAULT_COUPLING, parametric: bool = True):
        if basis.bc[0] is not End.CLAMPED:
            raise bad_value("basis.bc", basis.bc, "a basis clamped at x = 0 (the hub rim)")
        basis = basis.for_coupling(coupling)
        _check_size(basis)
        self.beam, self.basis, self.coupling, self.parametric = beam, basis, coupling, bool(parametric)
        start = time.perf_counter()
        e = hub_beam_energies(beam, basis, coupling, parametric)
        self.symbolic = e
        self.equations: EquationsOfMotion = derive(e.T, e.V, e.q, e.qd, e.Q, e.tau, e.labels,
                                                   cumulative=e.cumulative, p=e.p)
        self.output_function = _outputs(e, [e.p])
        self.derive_s = time.perf_counter() - start
        #: what is built from the derivation (DAEs, integrators, libraries): shared by :meth:`with_beam`
        self.cache: dict = {}

    @property
    def stiffness_scale(self) -> float:
        """The stiffness the implicit form divides its algebraic equations by
        (:func:`stiffness_scale` of this model's beam; a parametric model's DAE divides by the
        same expression of its parameters, so that one DAE serves every beam)."""
        return stiffness_scale(self.beam, self.basis)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the inputs ``p`` of :attr:`equations`, in order (empty if not parametric)."""
        return self.symbolic.parameter_names

    @property
    def parameter_values(self) -> np.ndarray:
        """This model's values of :attr:`parameter_names`."""
        return np.array(self.beam.parameter_values()[:len(self.parameter_names)])

    def with_beam(self, beam: Beam) -> "HubBeamModel":
        """This model for another beam of the same length: the same derivation (and the same
        DAEs, integrators and compiled libraries), other parameter values."""
        if not isinstance(beam, Beam):
            raise bad_value("beam", beam, "a symbeam.Beam")
        if not self.parametric and beam != self.beam:
            raise bad_value("beam", beam, "this model's beam (its numbers are baked in: build it with parametric=True)")
        if abs(beam.length - self.beam.length) > 1e-12 * self.beam.length:
            raise bad_value("beam.length", beam.length, f"{self.beam.length} (the length is structural: "
                            "another length needs another model)")
        other = copy.copy(self)
        other.beam = beam
        for name in ("energies", "eom", "outputs"):
            other.__dict__.pop(name, None)
        return other

    @functools.cached_property
    def energies(self):
        """The energies with this model's parameter values as numbers (no symbols ``p``; derived
        anew, so that everything built on them is what a model with baked numbers gives)."""
        return self.symbolic if not self.parametric else hub_beam_energies(self.beam, self.basis, self.coupling)

    @functools.cached_property
    def eom(self) -> EquationsOfMotion:
        e = self.energies
        return derive(e.T, e.V, e.q, e.qd, e.Q, e.tau, e.labels)

    @functools.cached_property
    def outputs(self) -> ca.Function:
        """``(q, qd) -> tip_ux, tip_uy, tip_vy, kinetic, strain, angular_momentum`` at this
        model's parameter values (:attr:`output_function` takes them as a third input ``p``)."""
        return _outputs(self.energies, [])

    @classmethod
    def build(cls, basis: str, size, beam: Beam | str = "wu-haug", coupling: str = DEFAULT_COUPLING,
              parametric: bool = True) -> "HubBeamModel":
        """Model of a named basis on a clamped-free beam: ``HubBeamModel.build("nspim", 21)``."""
        beam = Beam.named(beam) if isinstance(beam, str) else beam
        return cls(beam, make_basis(basis, size, beam.length, "cantilever"), coupling, parametric)

    @property
    def n(self) -> int:
        """Number of coordinates including the hub angle."""
        return self.equations.n

    @property
    def flexible(self) -> slice:
        """Index range of the deformation coordinates in ``q``."""
        return slice(1, self.n)

    @property
    def dofs(self) -> int:
        """Deformation DOFs (axial + transverse) after boundary conditions."""
        return self.n - 1

    def describe(self) -> str:
        names = ", ".join(self.parameter_names) or "none (numbers baked in)"
        return (f"hub-beam model, coupling {self.coupling}, {self.basis.describe()}\n"
                f"q = (theta, A[{self.symbolic.n_axial}], B[{self.symbolic.n_transverse}]): "
                + ", ".join(self.equations.labels) + f"\np = ({names})")

    def __repr__(self) -> str:
        return f"<HubBeamModel {self.basis.name} {self.dofs} DOFs coupling={self.coupling}>"


def _outputs(e, p: list) -> ca.Function:
    momentum = ca.gradient(e.T, e.qd)[0]        # angular momentum about the hub axis
    return ca.Function("outputs", [e.q, e.qd, *p], [e.tip_ux, e.tip_uy, e.tip_vy, e.T, e.V, momentum],
                       ["q", "qd", *(["p"] if p else [])],
                       ["tip_ux", "tip_uy", "tip_vy", "kinetic", "strain", "angular_momentum"])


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


def stiffness_scale(beam: Beam | BeamSymbols, basis: ShapeBasis):
    """The largest of ``E S / h`` and ``E I / h^3`` on the shortest cell ``h``: the order of the
    largest entry of ``dalg/dq``, by which the implicit form (:mod:`symbeam.dae`) divides its
    algebraic equations.

    A scaling of equations changes no solution, only the Newton matrix of IDAS,
    ``[[-cj I, I, 0], [0, -cj I, I], [dalg/dq, dalg/dq', dalg/dz]]``, which CasADi's csparse
    factorises in its natural order, preferring the diagonal unless it is below ``1e-8`` of its
    column: unscaled, a column of ``q`` whose stiffness exceeds ``1e8 cj`` pivots off its
    diagonal and the factors fill in (FEM 800 elements at ``cj = 10``: 27 s a factorisation
    instead of 2 ms; a 0.1 s spin-up on FEM 2,000 elements did not end in 40 minutes, scaled it
    takes 30 s). Any value within a few orders of this one does as well. Of
    :class:`~symbeam.beam.BeamSymbols`, the same expression of the parameters (a parametric
    model's DAE, whose scale follows the values it is given).

    >>> from symbeam import Beam, HermiteFEM
    >>> f"{stiffness_scale(Beam.named('wu-haug'), HermiteFEM(10, 8.0)):.3g}"   # E S / h, h = 0.8 m
    '6.29e+06'
    """
    h = float(np.diff(basis.breakpoints).min())
    axial, bending = beam.E * beam.S / h, beam.E * beam.I / h**3
    if isinstance(axial, (ca.SX, ca.MX)):       # BeamSymbols: the same expression of the parameters
        return ca.fmax(ca.fmax(axial, bending), 1.0)
    return max(axial, bending, 1.0)


def acceleration_roundoff(beam: Beam, basis: ShapeBasis) -> float:
    """The roundoff of an acceleration of the exact model solved from the stiffest cell's
    equation, in m/s^2: ``eps s L / (rho S h)``, the rounding of forces of order ``s L``
    (:func:`stiffness_scale` ``s`` on positions of order ``L``: its strains are formed from
    them, ``|r'| - 1``) over the cell's mass. The linear strains of the other models round off
    with the displacements instead, far less.

    IDAS's Newton iteration cannot bring the accelerations closer than this, so their
    tolerance (:func:`symbeam.simulate.simulate`) never falls below it: it grows as ``1/h^2``
    (axial) or ``1/h^4`` (bending) with the mesh, and only shows at small steps, where the mass
    rather than the stiffness sets the Newton matrix (a restart of a fine mesh).

    >>> from symbeam import Beam, HermiteFEM
    >>> f"{acceleration_roundoff(Beam.named('wu-haug'), HermiteFEM(40, 8.0)):.2g}"   # m/s^2
    '1.1e-06'
    """
    h = float(np.diff(basis.breakpoints).min())
    return float(np.finfo(float).eps) * stiffness_scale(beam, basis) * beam.length / (beam.rho * beam.S * h)
