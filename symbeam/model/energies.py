"""Symbolic kinematics and energies of the planar hub-beam system (the guide's 'The model' page;
a 3-D structure's beams are :mod:`symbeam.model.spatial`'s, their energies added here alike).

The beam point at material coordinate ``x`` sits, in the floating frame, at
``p = (a + x + w1 + wc, w2)`` with ``w1 = Phi1 A``, ``w2 = Phi2 B`` and the
foreshortening ``wc(x) = -1/2 int_0^x (w2')^2``; in the geometrically exact model at
``p = (a + x + u1, u2)``, the foreshortening carried by ``u1``. All spatial integrals are
Gauss rules on the basis's cells, chosen to be exact for polynomial bases.

The hierarchy of models (``coupling``):

=================  ==========================================  =============================
model              kinetic energy                              strain energy
=================  ==========================================  =============================
``zero``           ``p = (a + x + w1, w2)``                    linear
``first-order``    ``full``'s, truncated after second order    linear
``full``           ``p = (a + x + w1 + wc, w2)``               linear
``exact``          ``p = (a + x + u1, u2)``                    exact strain and curvature
=================  ==========================================  =============================

linear: ``1/2 int ES w1'^2 + 1/2 int EI w2''^2`` (NS-PIM: its smoothed curvature).
``exact``: ``V = 1/2 int EA eps^2 + 1/2 int EI kappa^2`` with the axial strain of the centre
line ``eps = |p'| - 1`` and its material curvature ``kappa = (p'_x p''_y - p'_y p''_x) / |p'|^2``
(the rotation of the tangent per unit of reference length; ``|p'|^3`` in the denominator gives
the spatial curvature, which differs at the order ``eps kappa``, negligible for a slender beam;
established ANCF cable elements use ``|p'|^2``). The energy is invariant under rigid rotations
of the beam and equals the linear one to second order in the deformation
(:meth:`~symbeam.bases.ShapeBasis.centreline_strains`, smoothed node by node for NS-PIM).
``full`` keeps ``wc`` to all orders in ``T`` but its strain linear: its centrifugal potential
holds a negative quartic term (about ``-1/2 Omega^2 rho S int wc^2``) that the quadratic bending
energy cannot bound, so it softens as the slopes grow and runs away at large deflection.

A structure (:class:`~symbeam.model.structure.Structure`) adds to these, beam by beam, a tip body,
Kelvin-Voigt damping (Rayleigh's dissipation function ``R``, the generalised force
``Q = -dR/dq'``) and gravity (:mod:`symbeam.model.attachments`); its beams' energies add.
"""

from __future__ import annotations

import dataclasses
import functools

import casadi as ca
import numpy as np

from . import attachments, spatial
from ..bases.base import ShapeBasis, sparse_dm
from ..beam import Beam
from ..errors import bad_value
from .integrals import Foreshortening, Quadrature, cumulative_sum, quadrature, truncate
from .lagrange import Cumulative
from .structure import COUPLINGS, DEFAULT_COUPLING, PAPER_COUPLING, ParameterLayout, Structure

__all__ = ["COUPLINGS", "DEFAULT_COUPLING", "PAPER_COUPLING", "Quadrature", "Foreshortening", "quadrature",
           "cumulative_sum", "HubBeamEnergies", "hub_beam_energies", "structure_energies"]


@dataclasses.dataclass(frozen=True)
class HubBeamEnergies:
    """Symbols and symbolic energies of the hub and its beams.

    Coordinates ``q = (theta, A, B)``: hub angle, axial and transverse basis coordinates (of
    each beam in turn, for several); ``p`` the parameters as symbols, named by
    :attr:`parameter_names` (:class:`~symbeam.model.structure.ParameterLayout`; for one bare beam
    ``E, rho, S, I, J_h, a``, :data:`symbeam.beam.PARAMETERS`), or empty when the numbers are
    baked in. ``V = strain + potential`` (the elastic energy and gravity's), ``Q`` the hub
    torque ``tau`` and the damping force ``-dR/dq'`` of Rayleigh's function ``R``; ``tips``
    each beam's ``(tip_ux, tip_uy, tip_vy)`` in its own frame (``tip_*`` the first beam's).
    """

    q: ca.SX
    qd: ca.SX
    tau: ca.SX
    T: ca.SX
    V: ca.SX
    Q: ca.SX
    tip_ux: ca.SX
    tip_uy: ca.SX
    tip_vy: ca.SX
    labels: tuple[str, ...]
    n_axial: int
    n_transverse: int
    cumulative: Cumulative | None = None
    p: ca.SX = dataclasses.field(default_factory=lambda: ca.SX(0, 1))
    strain: ca.SX | None = None
    potential: ca.SX | float = 0.0
    R: ca.SX | float = 0.0
    tips: tuple = ()
    layout: ParameterLayout | None = None

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return self.layout.names if self.p.numel() else ()


def hub_beam_energies(beam: Beam, basis: ShapeBasis, coupling: str = DEFAULT_COUPLING,
                      parametric: bool = False, terms=()) -> HubBeamEnergies:
    """Kinetic and strain energy of a hub with a beam clamped to its rim.

    Parameters
    ----------
    beam : Beam
    basis : ShapeBasis
        Must be clamped at x = 0 and have the beam's length.
    coupling : {"exact", "full", "first-order", "zero"}
        ``exact``: geometrically exact kinematics and strains (see the module notes; the
        basis is ``basis.for_coupling("exact")``); ``full``: ``wc`` kept in full in the
        kinetic energy, strains linear; ``first-order`` (the paper's model): the kinetic
        energy truncated after the terms of second order in the deformation (linear
        equations of the deformation that keep the dynamic stiffening); ``zero``: no
        foreshortening term ``wc`` (the classic model that softens at high spin).
    parametric : bool
        The parameters (:class:`~symbeam.model.structure.ParameterLayout`) enter as the symbols
        ``p`` instead of numbers (``beam`` gives only the length and which terms there are);
        one derivation then serves every value of them.
    terms : sequence of str
        Terms of :data:`symbeam.beam.TERMS` to include whatever their values (``"tip"``,
        ``"damping"``, ``"gravity"``); the beam's non-zero values bring theirs anyway.

    With ``full`` coupling the energies also come written in the running foreshortening
    integrals ``c`` (``cumulative``): the only long-range dependence of ``T`` on ``B``, which
    :func:`symbeam.model.lagrange.derive` turns into equations local in the cells.
    """
    if coupling not in COUPLINGS:
        raise bad_value("coupling", coupling, f"one of {COUPLINGS}")
    return structure_energies(Structure.single(beam, basis, coupling), parametric, terms)


def structure_energies(structure: Structure, parametric: bool = False, terms=()) -> HubBeamEnergies:
    """The energies of a :class:`~symbeam.model.structure.Structure`: the hub's ``1/2 J_h theta'^2``
    and each beam's (:func:`hub_beam_energies` for one beam), added."""
    layout = ParameterLayout.of(structure, terms)
    n = structure.n
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    tau = ca.SX.sym("tau")
    p = ca.SX.sym("p", len(layout.names)) if parametric else ca.SX(0, 1)
    beams = layout.symbols(structure, p) if parametric else structure.beams
    part = functools.partial(spatial.beam_part, sectioned=structure.sectioned) if structure.dims == 3 else _beam_part
    parts = [part(k, beams[k], m, q, qd, structure.first_index(k), layout.terms[k], layout.gravity)
             for k, m in enumerate(structure.mounts)]
    hub = 0.5 * beams[0].hub_inertia * qd[0] ** 2
    T = hub + sum(part["T"] for part in parts)
    strain = sum(part["strain"] for part in parts)
    potential = sum(part["gravity"] for part in parts) if layout.gravity else 0.0
    R = sum(part["R"] for part in parts) if any("damping" in t for t in layout.terms) else 0.0
    Q = ca.vertcat(tau, ca.SX.zeros(n - 1))
    if not isinstance(R, float):
        Q = Q - ca.gradient(R, qd)
    cumulative = None
    chained = [part for part in parts if part["cumulative"] is not None]
    if chained:
        cumulative = Cumulative(c=ca.vertcat(*[pt["cumulative"].c for pt in chained]),
                                cd=ca.vertcat(*[pt["cumulative"].cd for pt in chained]),
                                T=hub + sum(pt["cumulative"].T if pt["cumulative"] else pt["T"] for pt in parts),
                                increments=ca.vertcat(*[pt["cumulative"].increments for pt in chained]),
                                segments=tuple(pt["cumulative"].c.numel() for pt in chained))
    several = len(parts) > 1
    labels = ("theta",) + tuple(f"{label}@{k + 1}" if several else label for k, m in enumerate(structure.mounts)
                                for label in field_labels(m.basis, structure.dims, structure.sectioned))
    tips = tuple(part["tip"] for part in parts)
    V = strain + potential if layout.gravity else strain
    first = structure.mounts[0].basis
    return HubBeamEnergies(q=q, qd=qd, tau=tau, T=T, V=V, Q=Q, tip_ux=tips[0][0], tip_uy=tips[0][1],
                           tip_vy=tips[0][2], labels=labels, n_axial=first.n_axial, n_transverse=first.n_transverse,
                           cumulative=cumulative, p=p, strain=strain, potential=potential, R=R, tips=tips,
                           layout=layout)


def field_labels(basis: ShapeBasis, dims: int = 2, sectioned: bool = False) -> list[str]:
    """The labels of a beam's coordinates: the basis's axial and transverse ones and, in 3-D, the
    flapwise ones (``w[1]`` for a transverse ``v[1]``, else ``flap`` before the label), then the
    twist's (:attr:`~symbeam.bases.ShapeBasis.twist_labels`) with the section's frame."""
    flap = [("w" + s[1:] if s.startswith("v") else "flap " + s) for s in basis.transverse_labels] if dims == 3 else []
    twist = list(basis.twist_labels) if sectioned else []
    return list(basis.axial_labels) + list(basis.transverse_labels) + flap + twist


def _beam_part(k: int, beam, mount, q, qd, first: int, terms: frozenset, gravity: bool) -> dict:
    """One beam's kinetic energy (``T`` in the coordinates; with ``wc``, ``cumulative`` in its
    running integrals too), strain energy, gravity's potential, ``R`` and tip motion."""
    basis, coupling, with_wc = mount.basis, mount.coupling, mount.with_wc
    quad = quadrature(basis, with_wc)
    nA, nB = basis.n_axial, basis.n_transverse
    A, B = q[first:first + nA], q[first + nA:first + nA + nB]
    thd, Ad, Bd = qd[0], qd[first:first + nA], qd[first + nA:first + nA + nB]
    phi1, phi2 = sparse_dm(basis.axial_sparse(quad.x)), sparse_dm(basis.transverse_sparse(quad.x))
    w1, w2 = ca.mtimes(phi1, A), ca.mtimes(phi2, B)
    end = np.array([basis.length])
    w1_tip = ca.mtimes(sparse_dm(basis.axial_sparse(end)), A)
    w2_tip = ca.mtimes(sparse_dm(basis.transverse_sparse(end)), B)
    vy_tip = ca.mtimes(sparse_dm(basis.transverse_sparse(end)), Bd)
    fs = quad.foreshortening
    n_cells = fs.total.size1()
    c, cd = ca.SX.sym(f"c{k}" if k else "c", n_cells), ca.SX.sym(f"cd{k}" if k else "cd", n_cells)
    wc = -0.5 * fs.at_points(B, c) if with_wc else ca.SX.zeros(len(quad.x))
    X, Xd = ca.vertcat(q, c), ca.vertcat(qd, cd)
    px = beam.hub_radius + quad.x + w1 + wc
    py = w2
    pxd = ca.jtimes(px, X, Xd)
    pyd = ca.mtimes(phi2, Bd)
    T_aux = 0.5 * beam.mass_per_length * ca.dot(ca.DM(quad.w), attachments.speed2(thd, px, py, pxd, pyd))
    if "tip" in terms:
        P, t = attachments.tip_centre(beam, basis, coupling, A, B, -0.5 * c[-1] if with_wc else 0)
        T_aux = T_aux + attachments.tip_kinetic(beam, thd, P, t, X, Xd)
    strains = basis.centreline_strains(A, B) if coupling == "exact" else None
    if strains is not None:
        strain = strains.energy(beam.ES, beam.EI)
    else:
        # a number goes into the matrix as before; a symbol multiplies the unit-stiffness matrix
        stiffness = lambda K, s: sparse_dm(K(s)) if isinstance(s, (int, float)) else s * sparse_dm(K(1.0))
        K1 = stiffness(basis.axial_stiffness, beam.ES)
        K2 = stiffness(basis.bending_stiffness, beam.EI)
        strain = 0.5 * ca.dot(A, ca.mtimes(K1, A)) + 0.5 * ca.dot(B, ca.mtimes(K2, B))
    R = attachments.dissipation(beam, basis, coupling, Ad, Bd, strains, q, qd) if "damping" in terms else 0.0
    potential = 0.0
    if gravity:
        angle = q[0] + mount.angle - beam.gravity_angle
        potential = attachments.beam_gravity(beam, basis, coupling, A, B, angle)
        if "tip" in terms:
            P, _ = attachments.tip_centre(beam, basis, coupling, A, B,
                                          attachments.wc_at_end(basis, B) if with_wc else 0)
            potential = potential + attachments.gravity_potential(beam.tip_mass, beam.gravity, P, angle)
    tip_ux = w1_tip - 0.5 * c[-1] if with_wc else w1_tip
    cumulative = None
    T = T_aux
    if with_wc:
        increments = fs.increments(B)
        C = cumulative_sum(increments)
        aux, value = ca.vertcat(c, cd), ca.vertcat(C, ca.jtimes(C, q, qd))
        T, tip_ux = ca.substitute([T_aux, tip_ux], [aux], [value])
        cumulative = Cumulative(c=c, cd=cd, T=T_aux, increments=increments)
    if coupling == "first-order":
        T, cumulative = truncate(T, q, qd, range(first, first + nA + nB), order=2), None
    return {"T": T, "strain": strain, "gravity": potential, "R": R, "tip": (tip_ux, w2_tip, vy_tip),
            "cumulative": cumulative}
