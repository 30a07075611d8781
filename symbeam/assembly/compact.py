"""The equations of motion assembled from cells, as a finite-element code assembles elements.

The kinetic energy of the beam is a sum over the basis's cells, ``T = 1/2 J_h theta'^2 +
sum_j T_j``, and each ``T_j`` depends on the hub rate, on the few coordinates whose functions
do not vanish on cell ``j`` and (with the foreshortening, in running sums) on the running
integral ``c_{j-1}`` up to the cell's start. So Lagrange's equations are sums of the
equations of one cell, ``res = sum_j G_j^T r(y_j, d_j)``: ``r`` is derived once, by AD, for a
*generic* cell whose geometry (points, weights, the values of the shape functions there) is
the data ``d_j``; one small ``SX`` Function mapped over the cells evaluates all of them, and
constant sparse matrices gather the cells' coordinates ``y_j = G_j q`` and add their
equations up. The generated C holds that one cell function, not one expression a cell: its
size does not grow with the mesh.

The strain energy is quadratic (``dV/dq = K q``, a sparse product) except in the exact model,
whose strains go in the cells as the basis states them
(:meth:`~symbeam.bases.ShapeBasis.strain_cells`), or else
(:meth:`~symbeam.bases.ShapeBasis.centreline_strains`, global functions) enter as one ``SX``
Function of their gradient. :func:`compact_equations` gives the residual and the running-sum
equations with the signatures of :class:`~symbeam.model.lagrange.EquationsOfMotion`'s ``residual``
and ``chained`` (``MX`` Functions; the same equations to roundoff).

Several beams of one basis kind and model share the cell function: their cells are columns
side by side (:mod:`symbeam.assembly.cell_data`). A tip body, gravity and the damping of the linear
strains are a few terms of the tip's and the beam's coordinates, added to the assembled
equations as glue (:mod:`symbeam.model.attachments`); the damping of the exact strains goes in the
cells, with the strains. A 3-D structure's cells carry the flapwise coordinates too, and their
point the precone (:mod:`symbeam.assembly.cells`); its glue is :mod:`symbeam.model.spatial`'s. With
the section's frame (exact model) they carry the twist as well, its kinetic energy and the section's
strains (:mod:`symbeam.assembly.section_cells`); the tip body's spin and the tip's twist are glue.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from ..model import attachments, section, spatial
from ..bases.base import ShapeBasis, sparse_dm
from .cell_data import CellLayout, cell_layout
from .cells import cell_function
from .gathers import Stages, gathering, run_shift


@dataclasses.dataclass(frozen=True)
class CompactEquations:
    """``residual(q, qd, qdd, u, p)`` or, with the foreshortening (in running sums only),
    ``chained(q, qd, qdd, c, cd, cdd, sigma, u, p)``, as
    :class:`~symbeam.model.lagrange.EquationsOfMotion` has them (``MX``)."""

    residual: ca.Function | None
    chained: ca.Function | None
    #: ``(q, qd, p) -> tip_ux, tip_uy, tip_vy, kinetic, strain, angular_momentum``, as
    #: :attr:`HubBeamModel.output_function <symbeam.model.hub_beam.HubBeamModel.output_function>`
    outputs: ca.Function
    #: the equations given the cells' outputs ``co`` (``(n_out x n_cells)``, an extra last input),
    #: and the cells' inputs ``ci`` (an extra last output), for the assembly of the Jacobian
    given_cells: ca.Function
    #: ``(ci, data) -> co``: the cell function mapped over the cells
    cells: ca.Function
    cell: ca.Function
    #: ``(ci, data) -> nz``: the non-zeros of every cell's Jacobian ``d co_j / d ci_j``
    cell_jacobian: ca.Function
    #: the block-diagonal pattern of ``d co / d ci`` (cell by cell) those non-zeros fill
    blocks: ca.Sparsity
    data: ca.DM
    #: ``(q, qd, p, stages) -> outputs`` with the cells of the readout staged (:class:`Stages`)
    staged_outputs: object = None
    #: with damping: ``(q, qd, p) -> power``, the power the damping takes (``given_cells`` has it
    #: as its output ``power``)
    dissipation: ca.Function | None = None


#: The couplings whose equations can be assembled from cells (``first-order``'s Taylor
#: truncation of ``T`` is formed on the whole expression).
COMPACT_COUPLINGS = ("exact", "full", "zero")


def compact_equations(structure, layout) -> CompactEquations:
    """The equations of a parametric model of a :class:`~symbeam.model.structure.Structure` (its beams
    of one basis kind and one model of :data:`COMPACT_COUPLINGS`) assembled from cells; their
    last input ``p`` the parameters of ``layout`` (:class:`~symbeam.model.structure.ParameterLayout`)."""
    coupling, dims = structure.mounts[0].coupling, structure.dims
    with_wc = coupling == "full"
    cl = cell_layout(structure.mounts, coupling, dims, structure.sectioned)
    damped = any("damping" in t for t in layout.terms)
    in_cells = damped and coupling == "exact" and cl.sc is not None       # the exact strains' damping
    linear = np.vstack(cl.strain_data) if cl.sc and coupling != "exact" else None
    cell, cell_jac, cell_jac_sp, energy, stiffness_data = cell_function(
        cl.npc, cl.ns, (cl.ka, cl.la), (cl.kb, cl.lb), with_wc, cl.sc, linear, in_cells, dims,
        (cl.kt, cl.lt) if structure.sectioned else None)
    strain_data = stiffness_data if stiffness_data is not None else cl.strain_data
    G1, G2, la, lb, N, n = cl.G1, cl.G2, cl.la, cl.lb, cl.n_cells, structure.n

    X = ca.SX
    q, qd, qdd, u = X.sym("q", n), X.sym("qd", n), X.sym("qdd", n), X.sym("u", 1)
    P = X.sym("p", len(layout.names))
    beams = layout.symbols(structure, P)
    ins = [qd[0], *cl.fields(q[1:]), *cl.fields(qd[1:]), qdd[0], *cl.fields(qdd[1:])]
    per_cell = lambda f: ca.horzcat(*[ca.repmat(ca.vertcat(*f(b)), 1, r) for b, r in zip(beams, cl.runs)])
    params = per_cell(cl.kinetic_parameters)
    args = [q, qd, qdd]
    c = cd = cdd = None
    if with_wc:
        c, cd, cdd, sigma = (X.sym(s, N) for s in ("c", "cd", "cdd", "sigma"))
        shift = ca.DM(run_shift(cl.runs))        # each beam's integrals from its own root
        before = lambda v: ca.mtimes(shift, v).T
        ins += [before(c), before(cd), before(cdd), sigma.T]
        args += [c, cd, cdd, sigma]
    args += [u, P]
    names = ["q", "qd", "qdd"] + (["c", "cd", "cdd", "sigma"] if with_wc else []) + ["u", "p"]
    stiffness = [per_cell(lambda b: cl.stiffness(b) + ((b.axial_damping, b.bending_damping) if in_cells else ()))] \
        if cl.sc else []
    CI = ca.vertcat(*[v if v.size2() == N else ca.repmat(v, 1, N) for v in ins + [params] + stiffness])
    DATA = ca.DM(np.vstack(cl.data + strain_data))
    CO = X.sym("co", cell.nnz_out(0), N)
    k = 1 + la + lb * (dims - 1) + cl.lt      # the cell's equations of its coordinates, then E_c, ...
    rq = CO[:k, :]
    res = ca.vertcat(ca.sum2(rq[0, :]), ca.mtimes(G1.T, ca.vec(rq[1:1 + la, :]))
                     + ca.mtimes(G2.T, ca.vec(rq[1 + la:1 + la + lb, :])))
    if dims == 3:                              # the flapwise equations, through their own gather
        res = res + ca.vertcat(0, ca.mtimes(cl.G3.T, ca.vec(rq[1 + la + lb:1 + la + 2 * lb, :])))
    if structure.sectioned:                    # the twist's
        res = res + ca.vertcat(0, ca.mtimes(cl.G4.T, ca.vec(rq[1 + la + 2 * lb:, :])))
    res[0] += beams[0].hub_inertia * qdd[0]
    terms = _terms(structure, layout, cl, q, qd, beams, c, cd)
    Z = ca.vertcat(q, qd, *([c, cd] if with_wc else []))
    Zd = ca.vertcat(qd, qdd, *([cd, cdd] if with_wc else []))
    T_tip = sum(t["T"] for t in terms)
    outside = sum(t["V"] for t in terms) + (sum(t["strain"] for t in terms) if cl.sc is None else 0)
    res = res + ca.jtimes(ca.gradient(T_tip, qd), Z, Zd) - ca.gradient(T_tip, q) + ca.gradient(outside, q) \
        + ca.gradient(sum(t["R"] for t in terms), qd)
    res = res - ca.vertcat(u, X(n - 1, 1))
    outs, out_names = [res], ["res"]
    if with_wc:
        starts = np.cumsum((0,) + cl.runs)     # cell j's E_c is c_{j-1}'s; a beam's last c is its tip's
        Ec = ca.vertcat(*[ca.vertcat(CO[k, a + 1:b].T, 0) for a, b in zip(starts[:-1], starts[1:])])
        Ec = Ec + ca.jtimes(ca.gradient(T_tip, cd), Z, Zd) - ca.gradient(T_tip, c)
        outs += [Ec, CO[k + 1, :].T, CO[k + 2, :].T, CO[k + 3, :].T]
        out_names += ["Ec", "inc", "dinc", "ddinc"]
    if damped:
        power = 2 * sum(t["R"] for t in terms) + (ca.sum2(CO[-1, :]) if in_cells else 0)
        outs, out_names = outs + [power], out_names + ["power"]
    given = ca.Function("given_cells", args + [CO], outs + [CI], names + ["co"], out_names + ["ci"])
    closed = given.call(args + [_each(cell, [CI, DATA], N)[0]])[:-1]
    equations = ca.Function("chained" if with_wc else "residual", args, closed[:len(closed) - damped], names,
                            out_names[:len(out_names) - damped])
    dissipation = ca.Function("dissipation", [q, qd, P], [ca.substitute(closed[-1], ca.vertcat(qdd, *args[3:-2]),
                              ca.DM.zeros(n + (4 * N if with_wc else 0)))], ["q", "qd", "p"], ["power"]) \
        if damped else None
    parts = (structure, layout, cl, energy, strain_data)
    outputs = _outputs(parts, q, qd, P)
    return CompactEquations(staged_outputs=lambda q, qd, P, stages: _outputs(parts, q, qd, P, stages),
                            residual=None if with_wc else equations, chained=equations if with_wc else None,
                            outputs=outputs, given_cells=given, cells=cell.map(N), cell=cell,
                            cell_jacobian=cell_jac.map(N), blocks=ca.diagcat(*[cell_jac_sp] * N), data=DATA,
                            dissipation=dissipation)


class GivenCells:
    """:attr:`symbeam.assembly.compact.CompactEquations.given_cells` called as ``eom.residual`` or
    ``eom.chained`` are, the cells' outputs the symbols ``CO``; keeps the cells' inputs ``ci``."""

    def __init__(self, given: ca.Function, CO):
        self.given, self.CO, self.ci, self.power = given, CO, None, None

    def size1_in(self, name: str) -> int:
        return self.given.size1_in(name)

    def __call__(self, *args):
        outs = dict(zip(self.given.name_out(), self.given(*args, self.CO)))
        self.ci = self.given(*args, ca.DM.zeros(self.CO.sparsity()))[-1]     # not a function of CO
        self.power = outs.pop("power", None)          # of a damped model: the power the damping takes
        outs.pop("ci")
        return outs["res"] if len(outs) == 1 else list(outs.values())


def closed_dae(dae: dict, ce, CO, CI, read: list, qqp, scaling, spent: list, names_out: tuple):
    """The DAE, its Jacobian and its readout with the cells evaluated by one mapped Function
    (:class:`symbeam.assembly.gathers.Stages`). The Jacobian is assembled as a finite-element code
    assembles a stiffness matrix, ``dF/dy = dF/dy|_co + dF/dco blockdiag(d co_j/d ci_j) dci/dy``
    (``y = (t, x, z, p)``; the glue's derivatives by AD on its scalar expressions, the cells'
    from one mapped Function). ``read``: ``q``, ``qd`` and the hub torque; ``qqp = (q, qd, p)``
    for the readout's channels. ``scaling = (s, scale)``: the algebraic equations are divided by
    the symbol ``s``, to be ``scale(p)``; the glue is differentiated at fixed ``s`` and the
    scale's own derivative, ``-alg ds/dp / s``, added from the nominal ``alg`` (an input of
    the Jacobian, as of CasADi's ``jac_dae``): the glue's code is not repeated for it.
    ``spent``: the states of the energy the damping took, read out last (``names_out``)."""
    s, scale = scaling
    ins, names = [dae["t"], dae["x"], dae["z"], dae["p"]], ["t", "x", "z", "p"]
    stages = Stages(ce.data.shape[1])
    stages.add(ce.cell, [CI, ce.data], [CO])
    raw = ca.substitute(dae["alg"], s, 1)                # divided by the scale in MX, one operation
    closed = stages.lower("dae_cells", ins, [dae["ode"], raw], names, ["ode", "alg"])
    channels = ce.staged_outputs(*qqp, stages)
    readout = stages.lower("readout", ins, read + channels + spent, names, ["q", "qd", *names_out])
    ci = ca.vec(CI)
    F = [dae["ode"], raw]
    glue = gathering("glue_jacobians", ins + [CO], [ca.jacobian(f, v) for f in F for v in ins]
                     + [ca.jacobian(f, CO) for f in F] + [ca.jacobian(ci, v) for v in ins])
    insm = [ca.MX.sym(nm, v.sparsity()) for nm, v in zip(names, ins)]
    alg_nominal = ca.MX.sym("alg", dae["alg"].sparsity())
    cim = stages.arguments[0, 0](*insm)
    sv, dsdp = ca.Function("scale", ins, [scale, ca.jacobian(scale, dae["p"])])(*insm)
    out = glue(*insm, ce.cells(cim, ce.data))
    Fy, Fco, ciy = out[:8], out[8:10], out[10:]
    blocks = ca.MX(ce.blocks, ca.vec(ce.cell_jacobian(cim, ce.data)))
    cells = [ca.mtimes(blocks, c) for c in ciy]          # d co / d(t, x, z, p)
    J = [Fy[4 * k + i] + ca.mtimes(Fco[k], cells[i]) for k in range(2) for i in range(4)]
    J[4:] = [j / sv for j in J[4:]]                       # the algebraic equations are divided by s
    J[7] = J[7] - ca.mtimes(alg_nominal, dsdp) / sv
    jac = ca.Function("jacobian", insm + [alg_nominal], J, names + ["alg"],
                      [f"jac_{o}_{i}" for o in ("ode", "alg") for i in names])
    ode, alg = closed(*insm)
    alg = alg / sv
    return {"t": insm[0], "x": insm[1], "z": insm[2], "p": insm[3], "ode": ode, "alg": alg}, jac, readout


def _each(fun: ca.Function, args: list, n_cells: int) -> list:
    """``fun`` on every cell: the columns of ``args`` (a single column is shared by all cells),
    outputs side by side; by one call node a cell in an ``SX`` graph (the cell's code is
    written once)."""
    col = lambda a, j: a[:, j] if a.shape[1] == n_cells else a
    outs = [fun.call([col(a, j) for a in args]) for j in range(n_cells)]
    return [ca.horzcat(*[o[k] for o in outs]) for k in range(fun.n_out())]


def _terms(structure, layout, cl: CellLayout, q, qd, beams, c=None, cd=None) -> list[dict]:
    """Each beam's terms outside the cells: the tip body's kinetic energy ``T`` (in the running
    integral at the tip, with ``wc``), gravity's potential ``V``, Rayleigh's ``R`` of the damping
    the cells do not hold, the strain energy ``strain`` when the cells do not hold it, and the
    beam's tip motion ``tip``."""
    out, end = [], np.cumsum(cl.runs) - 1
    for k, (m, beam) in enumerate(zip(structure.mounts, beams)):
        basis, coupling, terms = m.basis, m.coupling, layout.terms[k]
        first, nA = structure.first_index(k), basis.n_axial
        A, B, Ad, Bd = q[first:first + nA], q[first + nA:first + m.n], qd[first:first + nA], qd[first + nA:first + m.n]
        wc = -0.5 * c[end[k]] if c is not None else 0
        X, Xd = (ca.vertcat(q, c), ca.vertcat(qd, cd)) if c is not None else (q, qd)
        if structure.dims == 3:
            out.append(_spatial_terms(m, beam, terms, layout.gravity, cl.sc is None, q, qd, first, wc, X, Xd,
                                      structure.sectioned))
            continue
        T = V = R = 0.0
        if "tip" in terms:
            P, t = attachments.tip_centre(beam, basis, coupling, A, B, wc)
            T = attachments.tip_kinetic(beam, qd[0], P, t, X, Xd)
        if layout.gravity:
            angle = q[0] + m.angle - beam.gravity_angle
            V = attachments.beam_gravity(beam, basis, coupling, A, B, angle)
            if "tip" in terms:
                P, _ = attachments.tip_centre(beam, basis, coupling, A, B,
                                              attachments.wc_at_end(basis, B) if m.with_wc else 0)
                V = V + attachments.gravity_potential(beam.tip_mass, beam.gravity, P, angle)
        strains = exact_strains(basis)(A, B, Ad, Bd, beam.ES, beam.EI, beam.axial_damping, beam.bending_damping) \
            if coupling == "exact" and cl.sc is None else None
        if "damping" in terms and not (coupling == "exact" and cl.sc is not None):
            R = strains[1] if strains is not None else attachments.dissipation(beam, basis, coupling, Ad, Bd)
        if cl.sc is not None:
            strain = None
        elif strains is not None:
            strain = strains[0]
        else:
            K1, K2 = (sparse_dm(K(1.0)) for K in (basis.axial_stiffness, basis.bending_stiffness))
            strain = 0.5 * beam.ES * ca.dot(A, ca.mtimes(K1, A)) + 0.5 * beam.EI * ca.dot(B, ca.mtimes(K2, B))
        end_rows = [sparse_dm(f(np.array([basis.length]))) for f in (basis.axial, basis.transverse)]
        tip = (ca.mtimes(end_rows[0], A) + wc, ca.mtimes(end_rows[1], B), ca.mtimes(end_rows[1], Bd))
        out.append({"T": T, "V": V, "R": R, "strain": strain, "tip": tip})
    return out


def _spatial_terms(m, beam, terms, gravity: bool, outside: bool, q, qd, first: int, wc, X, Xd,
                   sectioned: bool = False) -> dict:
    """:func:`_terms` of a beam in 3-D (:mod:`symbeam.model.spatial`'s tip body, gravity and tip
    motion; with the section's frame, ``sectioned``, the tip body's spin about the end tangent and the
    tip's twist, :mod:`symbeam.model.section`); ``outside``: its strains are not in the cells."""
    basis, coupling = m.basis, m.coupling
    nA, nB, nT = basis.n_axial, basis.n_transverse, basis.n_twist if sectioned else 0
    A, B, C, Phi, Ad, Bd, Cd, Phid = (v[first + s:first + s + k] for v in (q, qd)
                                      for s, k in ((0, nA), (nA, nB), (nA + nB, nB), (nA + 2 * nB, nT)))
    T = V = R = 0.0
    if "tip" in terms:
        P, t = spatial.tip_centre(beam, basis, coupling, A, B, C, wc)
        T = spatial.tip_kinetic(beam, qd[0], P, t, X, Xd)
        if sectioned:                  # the body's turn with the end section
            T = T + section.tip_kinetic(beam, basis, False, (A, B, C, Phi), (Ad, Bd, Cd, Phid), qd[0], X, Xd)
    if gravity:
        angle = q[0] + m.angle - beam.gravity_angle
        V = spatial.beam_gravity(beam, basis, m.with_wc, A, B, C, angle)
        if "tip" in terms:
            P, _ = spatial.tip_centre(beam, basis, coupling, A, B, C, spatial.wc_at_end(basis, B, C) if m.with_wc else 0)
            V = V + spatial.potential(beam.tip_mass, beam, P, angle)
    strains = None
    if coupling == "exact" and outside and sectioned:
        frame = section.exact_strains(beam, basis, A, B, C, Phi)
        strains = (frame.energy(beam.ES, beam.GJ, beam.EI_flap, beam.EI_lag),
                   frame.dissipation(q, qd, beam.axial_damping, beam.bending_damping) if "damping" in terms else 0)
    elif coupling == "exact" and outside:
        strains = exact_strains(basis, 3)(A, B, C, Ad, Bd, Cd, beam.ES, beam.EI, beam.axial_damping,
                                          beam.bending_damping)
    K1, K2 = (sparse_dm(K(1.0)) for K in (basis.axial_stiffness, basis.bending_stiffness))
    quadratic = lambda k1, k2, a, b, c: 0.5 * k1 * ca.dot(a, ca.mtimes(K1, a)) \
        + 0.5 * k2 * (ca.dot(b, ca.mtimes(K2, b)) + ca.dot(c, ca.mtimes(K2, c)))
    if "damping" in terms and (coupling != "exact" or outside):
        R = strains[1] if strains is not None else quadratic(beam.axial_damping, beam.bending_damping, Ad, Bd, Cd)
    strain = None if not outside else strains[0] if strains is not None else quadratic(beam.ES, beam.EI, A, B, C)
    (d1, d2, d3), _ = spatial.end_frame(basis, "zero", A, B, C)      # the end's displacement, any model
    ux, uy, uz = spatial.to_mount((d1 + wc, d2, d3), ca.cos(beam.precone), ca.sin(beam.precone))
    tip = (ux, uy, ca.jtimes(uy, X, Xd), uz, ca.jtimes(uz, X, Xd)) + (section.tip_twist(basis, Phi, Phid)
                                                                       if sectioned else ())
    return {"T": T, "V": V, "R": R, "strain": strain, "tip": tip}


def _outputs(parts, q, qd, P, stages=None):
    """The readout channels from cells: ``T`` and the angular momentum summed over the cells
    (the running integrals from the cells' increments, beam by beam) and the tip bodies, ``V``,
    gravity's potential and the tip motion; as a Function (cells by call nodes), or with
    ``stages`` the expressions with the cells staged."""
    structure, layout, cl, energy, strain_data = parts
    beams = layout.symbols(structure, P)
    N, nf = cl.n_cells, structure.fields        # the cells, the fields
    each = (lambda f, args, n: stages.apply(f, args)) if stages is not None else _each
    ins = [qd[0], *cl.fields(q[1:]), *cl.fields(qd[1:])]
    params = ca.horzcat(*[ca.repmat(ca.vertcat(*cl.kinetic_parameters(b)), 1, r) for b, r in zip(beams, cl.runs)])
    dm = [ca.DM(d) for d in cl.data]
    c = cd = None
    if structure.mounts[0].coupling == "full":
        inc, dinc = each(energy[1], [*ins[2:1 + nf], *ins[2 + nf:1 + 2 * nf], *dm[-2:]], N)
        starts = np.cumsum((0,) + cl.runs)
        sums = lambda v: ca.vertcat(*[ca.cumsum(v.T[a:b]) for a, b in zip(starts[:-1], starts[1:])])
        c, cd = sums(inc), sums(dinc)
        shift = ca.DM(run_shift(cl.runs))
        ins += [ca.mtimes(shift, c).T, ca.mtimes(shift, cd).T]
    T, H = each(energy[0], ins + [params] + dm, N)
    # the terms outside the cells on symbols of their own (q, qd may be expressions of a DAE's
    # states), then of q, qd and the tips' running integrals, the cells' sums
    n = structure.n
    qs, qds, cs, cds = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("c", N), ca.SX.sym("cd", N)
    wc = c is not None
    terms = _terms(structure, layout, cl, qs, qds, beams, cs if wc else None, cds if wc else None)
    T_tip = sum(t["T"] for t in terms)
    glue = [T_tip, ca.gradient(T_tip, qds)[0], sum(t["V"] for t in terms),
            sum(t["strain"] for t in terms) if not strain_data else 0, *[v for t in terms for v in t["tip"]]]
    glue = ca.substitute(glue, [qs, qds] + ([cs, cds] if wc else []), [q, qd] + ([c, cd] if wc else []))
    width = len(terms[0]["tip"])               # tip_ux, tip_uy, tip_vy (and tip_uz, tip_vz in 3-D, ...)
    tips = [tuple(glue[4 + width * k:4 + width * (k + 1)]) for k in range(len(terms))]
    kinetic = 0.5 * beams[0].hub_inertia * qd[0] ** 2 + ca.sum2(T) + glue[0]
    momentum = beams[0].hub_inertia * qd[0] + ca.sum2(H) + glue[1]
    if not strain_data:
        strain = glue[3]
    else:                                # the strains in the cells (the last cell function)
        stiff = ca.horzcat(*[ca.repmat(ca.vertcat(*cl.stiffness(b)), 1, r) for b, r in zip(beams, cl.runs)])
        strain = ca.sum2(each(energy[-1], [*ins[1:1 + nf], stiff] + [ca.DM(d) for d in strain_data], N)[0])
    outs = [*tips[0][:3], kinetic, strain, momentum]
    names = ["tip_ux", "tip_uy", "tip_vy", "kinetic", "strain", "angular_momentum"]
    if layout.gravity:
        outs, names = outs + [glue[2]], names + ["potential"]
    if structure.dims == 3:
        outs, names = outs + list(tips[0][3:5]), names + ["tip_uz", "tip_vz"]
    if structure.sectioned:
        outs, names = outs + list(tips[0][5:]), names + ["tip_phi", "tip_phi_rate"]
    if len(terms) > 1:
        outs, names = outs + [ca.vertcat(*[v for tip in tips for v in tip])], names + ["beams"]
    if stages is not None:
        return outs
    return ca.Function("outputs", [q, qd, P], outs, ["q", "qd", "p"], names)


def exact_strains(basis: ShapeBasis, dims: int = 2) -> ca.Function:
    """``(A, B, A', B', E S, E I, d_eps, d_K) -> (V, R)``: the exact model's strain energy and
    Rayleigh's function of its strains' damping, one ``SX`` Function (a basis of global
    functions, whose strains are not in cells); ``dims=3``: ``(A, B, C, A', B', C', ...)``."""
    S = ca.SX.sym
    a, b, ad, bd, k = S("A", basis.n_axial), S("B", basis.n_transverse), S("Ad", basis.n_axial), \
        S("Bd", basis.n_transverse), S("k", 4)
    pos, vel, names = [a, b], [ad, bd], ["A", "B"]
    if dims == 3:
        pos, vel, names = pos + [S("C", basis.n_transverse)], vel + [S("Cd", basis.n_transverse)], names + ["C"]
    strains = basis.centreline_strains(*pos)
    ab, abd = ca.vertcat(*pos), ca.vertcat(*vel)
    return ca.Function("exact_strains", [*pos, *vel, k[0], k[1], k[2], k[3]],
                       [strains.energy(k[0], k[1]), strains.dissipation(ab, abd, k[2], k[3])],
                       [*names, *[n + "d" for n in names], "ES", "EI", "d_eps", "d_K"], ["V", "R"])
