"""The hub-beam model: beam + basis + coupling (or a structure of several beams) -> equations of
motion (derived on construction)."""

from __future__ import annotations

import copy
import functools
import time

import casadi as ca
import numpy as np

from ..bases import ShapeBasis, model_basis
from ..beam import Beam, BeamSymbols
from .energies import DEFAULT_COUPLING, structure_energies
from ..errors import bad_value
from .lagrange import EquationsOfMotion, derive
from ..limits import check_amm_modes, check_memory, model_bytes
from .structure import Structure


class HubBeamModel:
    """Equations of motion of a rigid hub with a flexible beam clamped to its rim (or several:
    :meth:`of` a :class:`~symbeam.model.structure.Structure`).

    Coordinates ``q = (theta, A, B)``: hub angle, axial coordinates ``A`` and transverse
    coordinates ``B`` of the basis (then those of each further beam). The equations
    ``M(q, qd) qdd = f(q, qd, tau)`` are derived once, on construction, by
    :func:`symbeam.model.lagrange.derive`.

    Parameters
    ----------
    beam : Beam
        Its non-zero tip body, damping or gravity (:data:`symbeam.beam.TERMS`) add their terms
        to the energies.
    basis : ShapeBasis
        Clamped at x = 0 (the hub), usually free at x = L. The model keeps
        ``basis.for_coupling(coupling)`` (Hermite FEM takes Hermite axial functions under
        ``"exact"``).
    coupling : {"exact", "full", "first-order", "zero"}
        The model of the hierarchy (see :mod:`symbeam.model.energies`): ``exact`` kinematics and
        strains (the default), ``full`` and ``first-order`` (the paper's) foreshortening, or
        ``zero``.
    parametric : bool
        ``True`` (default): the parameters ``E, rho, S, I, J_h, a``
        (:data:`symbeam.beam.PARAMETERS`, then those of its terms:
        :class:`~symbeam.model.structure.ParameterLayout`) are symbols, the inputs ``p`` of
        :attr:`equations`; ``beam`` gives their values (:attr:`parameter_values`), and
        :meth:`with_beam` gives the model of another beam of the same length without deriving
        again. ``False``: the numbers are baked into the expressions (as a reference).
    terms : sequence of str
        Terms to include whatever their values (``"tip"``, ``"damping"``, ``"gravity"``): a
        model for a sweep that starts from zero.
    dims : {2, 3}
        ``2``: the planar model; ``3``: the beam bends out of the plane of rotation as well
        (:mod:`symbeam.model.spatial`; coordinates ``q = (theta, A, B, C)``, ``C`` flapwise), with
        the beam's ``precone`` and gravity's ``gravity_z``.

    Attributes
    ----------
    equations : EquationsOfMotion
        The derivation, every Function with the parameters as its last input ``p``.
    eom : EquationsOfMotion
        The same equations at this model's parameter values, without ``p`` (derived on first
        use; what :mod:`symbeam.analysis.modal`, :mod:`symbeam.control.optimize` and :mod:`symbeam.analysis.static` use).
    structure : Structure
        The hub and its beams (one, at the mount angle 0, for this constructor); ``beam``,
        ``basis`` and ``coupling`` are the first beam's.

    Examples
    --------
    >>> from symbeam import Beam, NSPIM
    >>> beam = Beam.named("wu-haug")
    >>> model = HubBeamModel(beam, NSPIM(5, beam.length))
    >>> model.eom.n
    9
    >>> HubBeamModel(beam.replace(tip_mass=2.0), NSPIM(5, beam.length)).parameter_names[6:]
    ('m_t', 'J_t', 'd_t')
    """

    def __init__(self, beam: Beam, basis: ShapeBasis, coupling: str = DEFAULT_COUPLING, parametric: bool = True,
                 terms=(), dims: int = 2):
        self._derive(Structure.single(beam, basis, coupling, dims), parametric, terms)

    @classmethod
    def of(cls, structure: Structure, parametric: bool = True, terms=()) -> "HubBeamModel":
        """The model of a hub with several beams (:class:`~symbeam.model.structure.Structure`); its
        parameters named by :class:`~symbeam.model.structure.ParameterLayout`."""
        if not isinstance(structure, Structure):
            raise bad_value("structure", structure, "a symbeam.model.structure.Structure")
        model = cls.__new__(cls)
        model._derive(structure, parametric, terms)
        return model

    def _derive(self, structure: Structure, parametric: bool, terms) -> None:
        for mount in structure.mounts:
            _check_size(mount.basis)
        first = structure.mounts[0]
        self.structure, self.parametric = structure, bool(parametric)
        self.beam, self.basis, self.coupling = first.beam, first.basis, first.coupling
        start = time.perf_counter()
        e = structure_energies(structure, parametric, terms)
        self.terms = tuple(sorted(set(terms) if not isinstance(terms, str) else {terms}))
        self.symbolic, self.layout = e, e.layout
        self.equations: EquationsOfMotion = derive(e.T, e.V, e.q, e.qd, e.Q, e.tau, e.labels,
                                                   cumulative=e.cumulative, p=e.p)
        self.output_function = _outputs(e, [e.p])
        #: ``(q, qd, p) -> power``: the power the damping takes, ``2 R = -Q_d . q'`` (``None`` undamped)
        self.dissipation_function = ca.Function("dissipation", [e.q, e.qd, e.p], [2 * e.R], ["q", "qd", "p"],
                                                ["power"]) if not isinstance(e.R, float) else None
        self.derive_s = time.perf_counter() - start
        #: what is built from the derivation (DAEs, integrators, libraries): shared by :meth:`with_beam`
        self.cache: dict = {}

    @property
    def stiffness_scale(self) -> float:
        """The stiffness the implicit form divides its algebraic equations by
        (:func:`stiffness_scale` of this model's beam, the largest of its beams'; a parametric
        model's DAE divides by the same expression of its parameters, :meth:`scale_of`, so that
        one DAE serves every beam)."""
        return max(stiffness_scale(m.beam, m.basis) for m in self.structure.mounts)

    def scale_of(self, pm):
        """:attr:`stiffness_scale` as an expression of the parameter symbols ``pm``."""
        beams = self.layout.symbols(self.structure, pm)
        scales = [stiffness_scale(b, m.basis) for b, m in zip(beams, self.structure.mounts)]
        return functools.reduce(ca.fmax, scales)

    @property
    def acceleration_roundoff(self) -> float:
        """The largest :func:`acceleration_roundoff` of its exact-model beams (0 without one)."""
        return max([acceleration_roundoff(m.beam, m.basis) for m in self.structure.mounts
                    if m.coupling == "exact"], default=0.0)

    def coordinate_scales(self) -> np.ndarray:
        """Metres of displacement a unit of each coordinate gives (1 for the hub angle; each
        beam's :meth:`~symbeam.bases.ShapeBasis.coordinate_scales`, its transverse ones again for
        its flapwise coordinates in 3-D)."""
        flap = lambda b: b.coordinate_scales()[b.n_axial:] if self.dims == 3 else []   # as the transverse ones
        twist = lambda b: b.coordinate_scales()[:b.n_twist] if self.structure.sectioned else []  # radians, as the axial ones
        return np.concatenate([[1.0]] + [np.r_[m.basis.coordinate_scales(), flap(m.basis), twist(m.basis)]
                                         for m in self.structure.mounts])

    @property
    def field_blocks(self) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        """Each beam's axial and transverse coordinates, as indices into the deformation
        coordinates ``y = q[1:]``."""
        s = self.structure
        return tuple((s.first_index(k) - 1 + np.arange(m.basis.n_axial), s.first_index(k) - 1 + m.basis.n_axial
                      + np.arange(m.basis.n_transverse)) for k, m in enumerate(s.mounts))

    @property
    def axial_coordinates(self) -> np.ndarray:
        """Indices in ``q`` of every beam's axial coordinates."""
        return 1 + np.concatenate([a for a, _ in self.field_blocks])

    @property
    def damped(self) -> bool:
        """Whether a beam has the damping term (the DAE then integrates the energy dissipated)."""
        return any("damping" in t for t in self.layout.terms)

    @property
    def channels(self) -> tuple[str, ...]:
        """The outputs of :attr:`output_function` after the six of every model: ``potential``
        (gravity's) with gravity, ``tip_uz, tip_vz`` in 3-D, ``tip_phi, tip_phi_rate`` with the section's
        frame, ``beams`` (each beam's ``tip_ux, tip_uy, tip_vy`` and those of space) for several."""
        return ((("potential",) if self.layout.gravity else ()) + (("tip_uz", "tip_vz") if self.dims == 3 else ())
                + (("tip_phi", "tip_phi_rate") if self.structure.sectioned else ())
                + (("beams",) if len(self.structure.mounts) > 1 else ()))

    @property
    def dims(self) -> int:
        """``2``: the planar model; ``3``: out of the plane too (:mod:`symbeam.model.spatial`)."""
        return self.structure.dims

    #: whether its beams carry the section's frame and a twist field (:mod:`symbeam.model.section`)
    sectioned = property(lambda self: self.structure.sectioned)

    def _after(self, offset, size) -> tuple[np.ndarray, ...]:
        s = self.structure
        return tuple(s.first_index(k) - 1 + m.n + offset(m.basis) + np.arange(size(m.basis)) for k, m in enumerate(s.mounts))

    @property
    def flap_blocks(self) -> tuple[np.ndarray, ...]:
        """Each beam's flapwise coordinates, as indices into the deformation coordinates ``y = q[1:]``
        (as :attr:`field_blocks`; none for a planar model)."""
        return self._after(lambda b: 0, lambda b: b.n_transverse) if self.dims == 3 else ()

    @property
    def twist_blocks(self) -> tuple[np.ndarray, ...]:
        """Each beam's twist coordinates in ``y`` (none without the section's frame, :mod:`symbeam.model.section`)."""
        return self._after(lambda b: b.n_transverse, lambda b: b.n_twist) if self.structure.sectioned else ()

    @property
    def flap_coordinates(self) -> np.ndarray:
        """Indices in ``q`` of every beam's flapwise coordinates (none for a planar model)."""
        return 1 + np.concatenate(self.flap_blocks) if self.flap_blocks else np.zeros(0, dtype=int)

    def structure_key(self) -> tuple:
        """What the derivation depends on, picklable (a compiled library's name): each beam's
        length (its whole :class:`~symbeam.beam.Beam` if the numbers are baked in), basis,
        model and mount angle, and the parameters' names (the terms)."""
        key = (tuple((m.beam.length if self.parametric else m.beam, m.basis, m.coupling, m.angle)
                     for m in self.structure.mounts), self.layout.names, self.layout.terms, self.layout.gravity)
        return key + ((3,) if self.dims == 3 else ())

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the inputs ``p`` of :attr:`equations`, in order (empty if not parametric)."""
        return self.symbolic.parameter_names

    @property
    def parameter_values(self) -> np.ndarray:
        """This model's values of :attr:`parameter_names`."""
        return self.layout.values(self.structure) if self.parametric else np.zeros(0)

    def with_beam(self, beam: Beam) -> "HubBeamModel":
        """This model for another beam of the same length (the first, of several): the same
        derivation (and the same DAEs, integrators and compiled libraries), other parameter values."""
        if not isinstance(beam, Beam):
            raise bad_value("beam", beam, "a symbeam.Beam")
        return self.with_structure(self.structure.replaced([beam] + list(self.structure.beams[1:])))

    def with_parameters(self, values: dict) -> "HubBeamModel":
        """This model with some of its named parameters (:attr:`parameter_names`: ``E``,
        ``J_h``, ``m_t``, or ``E[2]`` of a structure's second beam, ...) set to other values,
        without deriving again (:meth:`with_structure`).

        >>> m = HubBeamModel.build("nspim", 5)
        >>> m.with_parameters({"E": 1e9, "J_h": 2.0}).beam.E
        1000000000.0
        """
        names, beams = self.parameter_names, list(self.structure.beams)
        for name, value in dict(values).items():
            if name not in names:
                raise bad_value("values", name, f"a parameter of this model, one of {names}" if names else
                                "a parameter of a parametric model (this one has its numbers baked in)")
            k, field = self.layout.fields[names.index(name)]
            beams[k] = beams[k].replace(**{field: float(value)})
        return self.with_structure(self.structure.replaced(beams))

    def with_structure(self, structure: Structure) -> "HubBeamModel":
        """This model for other parameter values of its beams (:meth:`Structure.replaced
        <symbeam.model.structure.Structure.replaced>`), without deriving again."""
        beam = structure.beams[0]
        if not self.parametric and structure.beams != self.structure.beams:
            raise bad_value("beam", beam, "this model's beam (its numbers are baked in: build it with parametric=True)")
        if len(structure.mounts) != len(self.structure.mounts) or any(
                (a.basis is not b.basis and a.basis.describe() != b.basis.describe()) or a.coupling != b.coupling
                or a.angle != b.angle for a, b in zip(structure.mounts, self.structure.mounts)) \
                or structure.dims != self.structure.dims or structure.sectioned != self.structure.sectioned:
            raise bad_value("structure", structure.describe(), "this model's beams, bases, models and mount angles")
        for a, b in zip(structure.beams, self.structure.beams):
            if abs(a.length - b.length) > 1e-12 * b.length:
                raise bad_value("beam.length", a.length, f"{b.length} (the length is structural: "
                                "another length needs another model)")
        if not self.layout.covers(structure):
            have = ", ".join(self.layout_terms) or "none"
            raise bad_value("beam", beam, f"values this model's terms hold (it has: {have}); derive a model with the "
                            "others too (terms=('tip', 'damping', 'gravity'))")
        other = copy.copy(self)
        other.structure = structure
        other.beam = beam
        for name in ("energies", "eom", "outputs"):
            other.__dict__.pop(name, None)
        return other

    @functools.cached_property
    def energies(self):
        """The energies with this model's parameter values as numbers (no symbols ``p``; derived
        anew, so that everything built on them is what a model with baked numbers gives)."""
        return self.symbolic if not self.parametric else structure_energies(self.structure, False, self.layout_terms)

    @property
    def layout_terms(self) -> tuple[str, ...]:
        """The terms this model's derivation holds, as ``terms`` for another derivation of it."""
        return tuple(sorted(set().union(*self.layout.terms) | ({"gravity"} if self.layout.gravity else set())))

    @functools.cached_property
    def eom(self) -> EquationsOfMotion:
        e = self.energies
        return derive(e.T, e.V, e.q, e.qd, e.Q, e.tau, e.labels, cumulative=None)

    @functools.cached_property
    def outputs(self) -> ca.Function:
        """``(q, qd) -> tip_ux, tip_uy, tip_vy, kinetic, strain, angular_momentum`` (and
        :attr:`channels`) at this model's parameter values (:attr:`output_function` takes them
        as a third input ``p``)."""
        return _outputs(self.energies, [])

    @classmethod
    def build(cls, basis: str, size, beam: Beam | str = "wu-haug", coupling: str = DEFAULT_COUPLING,
              parametric: bool = True, terms=(), dims: int = 2) -> "HubBeamModel":
        """Model of a named basis on a clamped-free beam: ``HubBeamModel.build("nspim", 21)``."""
        beam = Beam.named(beam) if isinstance(beam, str) else beam
        return cls(beam, model_basis(basis, size, beam.length, "cantilever"), coupling, parametric, terms, dims)

    @property
    def n(self) -> int:
        """Number of coordinates including the hub angle."""
        return self.equations.n

    flexible = property(lambda self: slice(1, self.n), doc="Index range of the deformation coordinates in ``q``.")

    @property
    def dofs(self) -> int:
        """Deformation DOFs (axial + transverse) after boundary conditions."""
        return self.n - 1

    def describe(self) -> str:
        names = ", ".join(self.parameter_names) or "none (numbers baked in)"
        if len(self.structure.mounts) > 1:
            return (f"hub with {len(self.structure.mounts)} beams, {self.dofs} DOFs\n{self.structure.describe()}\n"
                    f"p = ({names})")
        flap = (f", C[{self.symbolic.n_transverse}]" if self.dims == 3 else "") + (
            f", Phi[{self.basis.n_twist}]" if self.structure.sectioned else "")
        return (f"hub-beam model{', 3-D' if self.dims == 3 else ''}, coupling {self.coupling}, {self.basis.describe()}\n"
                f"q = (theta, A[{self.symbolic.n_axial}], B[{self.symbolic.n_transverse}]{flap}): "
                + ", ".join(self.equations.labels) + f"\np = ({names})")

    def __repr__(self) -> str:
        if len(self.structure.mounts) > 1:
            return f"<HubBeamModel {len(self.structure.mounts)} beams {self.dofs} DOFs>"
        return f"<HubBeamModel {self.basis.name} {self.dofs} DOFs coupling={self.coupling}>"


def _outputs(e, p: list) -> ca.Function:
    momentum = ca.gradient(e.T, e.qd)[0]        # angular momentum about the hub axis
    extra, names = [], []
    if e.layout.gravity:
        extra, names = extra + [e.potential], names + ["potential"]
    if len(e.tips[0]) > 3:                      # 3-D: the flapwise displacement and its rate
        extra, names = extra + list(e.tips[0][3:5]), names + ["tip_uz", "tip_vz"]
    if len(e.tips[0]) > 5:                      # the section's frame: the tip's twist and its rate
        extra, names = extra + list(e.tips[0][5:]), names + ["tip_phi", "tip_phi_rate"]
    if len(e.tips) > 1:
        extra, names = extra + [ca.vertcat(*[v for tip in e.tips for v in tip])], names + ["beams"]
    return ca.Function("outputs", [e.q, e.qd, *p], [e.tip_ux, e.tip_uy, e.tip_vy, e.T, e.strain, momentum, *extra],
                       ["q", "qd", *(["p"] if p else [])],
                       ["tip_ux", "tip_uy", "tip_vy", "kinetic", "strain", "angular_momentum", *names])


def _check_size(basis: ShapeBasis) -> None:
    """Refuse up front a model too large to derive and integrate (see :mod:`symbeam.limits`)."""
    dofs = basis.n_axial + basis.n_transverse
    if basis.degree is None:
        check_amm_modes(basis.n_transverse)
    check_memory(f"size of {basis.name}", f"{basis.raw_dofs} raw DOFs ({dofs} coordinates)", model_bytes(dofs),
                 "use fewer nodes, elements or modes")


def rigid_state(model: HubBeamModel, theta: float = 0.0, omega: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``(q, qd)`` of the undeformed beam at hub angle ``theta`` and rate ``omega``."""
    return np.r_[theta, np.zeros(model.n - 1)], np.r_[omega, np.zeros(model.n - 1)]


def stiffness_scale(beam: Beam | BeamSymbols, basis: ShapeBasis):
    """The largest of ``E S / h`` and ``E I / h^3`` on the shortest cell ``h``: the order of the
    largest entry of ``dalg/dq``, by which the implicit form (:mod:`symbeam.assembly.dae`) divides its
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
    tolerance (:func:`symbeam.simulate`) never falls below it: it grows as ``1/h^2``
    (axial) or ``1/h^4`` (bending) with the mesh, and only shows at small steps, where the mass
    rather than the stiffness sets the Newton matrix (a restart of a fine mesh).

    >>> from symbeam import Beam, HermiteFEM
    >>> f"{acceleration_roundoff(Beam.named('wu-haug'), HermiteFEM(40, 8.0)):.2g}"   # m/s^2
    '1.1e-06'
    """
    h = float(np.diff(basis.breakpoints).min())
    return float(np.finfo(float).eps) * stiffness_scale(beam, basis) * beam.length / (beam.rho * beam.S * h)
