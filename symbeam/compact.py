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
equations with the signatures of :class:`~symbeam.lagrange.EquationsOfMotion`'s ``residual``
and ``chained`` (``MX`` Functions; the same equations to roundoff).
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import scipy.sparse as sp

from .bases.base import ShapeBasis, sparse_dm
from .bases.strains import quadratic_stiffness
from .beam import PARAMETERS, BeamSymbols
from .energies import quadrature
from .gathers import gather_matrix, local_rows, local_dofs, padded, gathering


@dataclasses.dataclass(frozen=True)
class CompactEquations:
    """``residual(q, qd, qdd, u, p)`` or, with the foreshortening (in running sums only),
    ``chained(q, qd, qdd, c, cd, cdd, sigma, u, p)``, as
    :class:`~symbeam.lagrange.EquationsOfMotion` has them (``MX``)."""

    residual: ca.Function | None
    chained: ca.Function | None
    #: ``(q, qd, p) -> tip_ux, tip_uy, tip_vy, kinetic, strain, angular_momentum``, as
    #: :attr:`HubBeamModel.output_function <symbeam.model.HubBeamModel.output_function>`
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


class Stages:
    """Cell evaluations inside scalar expressions: :meth:`apply` stands for one Function mapped
    over the cells by symbols (its outputs, one column a cell), :meth:`lower` turns the
    expressions into an ``MX`` Function that evaluates, stage by stage, the stages' inputs
    (one ``SX`` Function), the map, and finally the outputs (one ``SX`` Function): a few
    ``MX`` nodes around scalar code without the cells in it."""

    def __init__(self, n_cells: int):
        self.n_cells, self.calls, self.arguments = n_cells, [], {}

    def add(self, fun: ca.Function, args: list, outs: list) -> list:
        self.calls.append((fun, args, outs))
        return outs

    def apply(self, fun: ca.Function, args: list) -> list:
        k = len(self.calls)
        outs = [ca.SX.sym(f"{fun.name()}{k}_{i}", fun.size1_out(i), self.n_cells) for i in range(fun.n_out())]
        return self.add(fun, args, outs)

    def lower(self, name: str, inputs: list, outputs: list, names_in: list, names_out: list) -> ca.Function:
        insm = [ca.MX.sym(nm, v.sparsity()) for nm, v in zip(names_in, inputs)]
        known, values = [], []
        for k, (fun, args, outs) in enumerate(self.calls):
            if not any(ca.depends_on(ca.vec(o), ca.vec(s)) for o in outputs if o.numel() for s in outs):
                continue
            key = (k, len(known))               # one Function a stage's inputs, shared by every lowering
            if key not in self.arguments:
                expr = [a for a in args if not isinstance(a, ca.DM)]
                shared = [a if a.size2() == self.n_cells else ca.repmat(a, 1, self.n_cells) for a in expr]
                self.arguments[key] = gathering(f"cell_inputs{k}", inputs + known, shared)
            gathered = self.arguments[key].call(insm + values)
            it = iter(gathered)
            vals = fun.map(self.n_cells).call([a if isinstance(a, ca.DM) else next(it) for a in args])
            known, values = known + outs, values + vals
        glue = gathering(f"{name}_glue", inputs + known, outputs)
        return ca.Function(name, insm, glue.call(insm + values), names_in, names_out)


#: The couplings whose equations can be assembled from cells (``first-order``'s Taylor
#: truncation of ``T`` is formed on the whole expression).
COMPACT_COUPLINGS = ("exact", "full", "zero")


def compact_equations(basis: ShapeBasis, length: float, coupling: str) -> CompactEquations:
    """The equations of a parametric hub-beam model of ``coupling`` (one of
    :data:`COMPACT_COUPLINGS`) on ``basis`` assembled from cells; their last input ``p`` the
    parameters ordered as :data:`symbeam.beam.PARAMETERS`."""
    with_wc = coupling == "full"
    quad = quadrature(basis, with_wc)
    fs = quad.foreshortening
    nA, nB = basis.n_axial, basis.n_transverse
    n = 1 + nA + nB
    n_cells = len(basis.breakpoints) - 1
    npc = len(quad.x) // n_cells
    phi1, phi2 = basis.axial(quad.x), basis.transverse(quad.x)
    slope = np.array(fs.slope)
    total, partial = sp.csr_matrix(np.array(fs.total)), sp.csr_matrix(np.array(fs.partial))
    ns = total[0].nnz
    pts = [np.arange(j * npc, (j + 1) * npc) for j in range(n_cells)]
    tot_subs = [total[j].indices for j in range(n_cells)]
    part_subs = [np.concatenate([partial[k].indices for k in r]) for r in pts]
    # the strains in the cells (a basis's StrainCells: the linear ones their quadratic part, when
    # that is the basis's stiffness), or one expression of all coordinates
    sc = basis.strain_cells()
    if sc is not None and coupling != "exact" and not _linear_strains_match(basis, sc):
        sc = None
    Ma, Mb = ([m.toarray() for m in ms] for ms in (sc.axial, sc.transverse)) if sc else ([], [])
    srows = sc.rows if sc else [np.zeros(0, int)] * n_cells
    # a cell's local coordinates: first those of its kinetic energy (``ka``, ``kb`` of them), then
    # those only its strains see, so that its mass and gyroscopic blocks stay as narrow
    kin1 = padded(local_dofs([phi1], [[r] for r in pts]))
    kin2 = padded(local_dofs([phi2, slope, slope], [[r, t, s] for r, t, s in zip(pts, tot_subs, part_subs)]))
    ka, kb = len(kin1[0]), len(kin2[0])
    cols1 = local_dofs(Ma, [[t] * len(Ma) for t in srows], kin1) if sc else kin1
    cols2 = local_dofs(Mb, [[t] * len(Mb) for t in srows], kin2) if sc else kin2
    la, lb = len(cols1[0]), len(cols2[0])
    data = [np.stack([quad.x[r] for r in pts], 1), np.stack([quad.w[r] for r in pts], 1),
            np.stack([local_rows(phi1, r, c, ka) for r, c in zip(pts, cols1)], 1),
            np.stack([local_rows(phi2, r, c, kb) for r, c in zip(pts, cols2)], 1)]
    if with_wc:
        data += [np.stack([local_rows(slope, s, c, kb) for s, c in zip(part_subs, cols2)], 1),
                 np.stack([np.concatenate([partial[k].data for k in r]) for r in pts], 1),
                 np.stack([local_rows(slope, s, c, kb) for s, c in zip(tot_subs, cols2)], 1),
                 np.stack([total[j].data for j in range(n_cells)], 1)]
    strain_data = [sc.data] + [np.stack([local_rows(m, r, c, n_loc) for r, c in zip(srows, cols)], 1)
                               for ms, cols, n_loc in ((Ma, cols1, la), (Mb, cols2, lb)) for m in ms] if sc else []
    cell, cell_jac, cell_jac_sp, energy, stiffness_data = _cell_function(
        npc, ns, (ka, la), (kb, lb), with_wc, sc, linear=np.vstack(strain_data) if sc and coupling != "exact" else None)
    strain_data = stiffness_data if stiffness_data is not None else strain_data
    G1, G2 = sparse_dm(gather_matrix(cols1, la, nA)), sparse_dm(gather_matrix(cols2, lb, nB))

    X = ca.SX
    q, qd, qdd, u = X.sym("q", n), X.sym("qd", n), X.sym("qdd", n), X.sym("u", 1)
    P = X.sym("p", len(PARAMETERS))
    beam = BeamSymbols.of(length, P)
    local = lambda G, v, m: ca.reshape(ca.mtimes(G, v), m, n_cells)
    A, B = q[1:1 + nA], q[1 + nA:]
    ins = [qd[0], local(G1, A, la), local(G2, B, lb), local(G1, qd[1:1 + nA], la), local(G2, qd[1 + nA:], lb),
           qdd[0], local(G1, qdd[1:1 + nA], la), local(G2, qdd[1 + nA:], lb)]
    params = ca.vertcat(beam.mass_per_length, beam.hub_radius)
    args = [q, qd, qdd]
    if with_wc:
        c, cd, cdd, sigma = (X.sym(s, n_cells) for s in ("c", "cd", "cdd", "sigma"))
        before = lambda v: ca.vertcat(0, v[:-1]).T
        ins += [before(c), before(cd), before(cdd), sigma.T]
        args += [c, cd, cdd, sigma]
    args += [u, P]
    names = ["q", "qd", "qdd"] + (["c", "cd", "cdd", "sigma"] if with_wc else []) + ["u", "p"]
    stiffness = [ca.vertcat(beam.ES, beam.EI)] if sc else []
    CI = ca.vertcat(*[v if v.size2() == n_cells else ca.repmat(v, 1, n_cells) for v in ins + [params] + stiffness])
    DATA = ca.DM(np.vstack(data + strain_data))
    CO = X.sym("co", cell.nnz_out(0), n_cells)
    rq = CO[:1 + la + lb, :]
    res = ca.vertcat(ca.sum2(rq[0, :]), ca.mtimes(G1.T, ca.vec(rq[1:1 + la, :])),
                     ca.mtimes(G2.T, ca.vec(rq[1 + la:, :])))
    res[0] += beam.hub_inertia * qdd[0]
    if not sc:
        res = res + _strain_gradient(basis, coupling, A, B, beam)
    res = res - ca.vertcat(u, X(nA + nB, 1))
    outs, out_names = [res], ["res"]
    if with_wc:
        k = 1 + la + lb
        outs += [ca.vertcat(CO[k, 1:].T, 0), CO[k + 1, :].T, CO[k + 2, :].T, CO[k + 3, :].T]   # cell j's E_c is c_{j-1}'s
        out_names += ["Ec", "inc", "dinc", "ddinc"]
    given = ca.Function("given_cells", args + [CO], outs + [CI], names + ["co"], out_names + ["ci"])
    cells = cell.map(n_cells)
    closed = given.call(args + [_each(cell, [CI, DATA], n_cells)[0]])[:-1]
    equations = ca.Function("chained" if with_wc else "residual", args, closed, names, out_names)
    layout = (G1, G2, la, lb, n_cells, strain_data)
    outputs = _outputs(basis, coupling, energy, q, qd, P, beam, local, layout, data)
    staged = lambda q, qd, P, stages: _outputs(basis, coupling, energy, q, qd, P, BeamSymbols.of(length, P), local,
                                               layout, data, stages)
    return CompactEquations(staged_outputs=staged, residual=None if with_wc else equations, chained=equations if with_wc else None,
                            outputs=outputs, given_cells=given, cells=cells, cell=cell, cell_jacobian=cell_jac.map(n_cells),
                            blocks=ca.diagcat(*[cell_jac_sp] * n_cells), data=DATA)


def _each(fun: ca.Function, args: list, n_cells: int) -> list:
    """``fun`` on every cell: the columns of ``args`` (a single column is shared by all cells),
    outputs side by side; by one call node a cell in an ``SX`` graph (the cell's code is
    written once)."""
    col = lambda a, j: a[:, j] if a.shape[1] == n_cells else a
    outs = [fun.call([col(a, j) for a in args]) for j in range(n_cells)]
    return [ca.horzcat(*[o[k] for o in outs]) for k in range(fun.n_out())]


def _outputs(basis, coupling, energy, q, qd, P, beam, local, layout, data, stages=None):
    """The readout channels from cells: ``T`` and the angular momentum summed over the cells
    (the running integrals from the cells' increments), ``V`` and the tip motion; as a
    Function (cells by call nodes), or with ``stages`` the expressions with the cells staged."""
    G1, G2, la, lb, n_cells, strain_data = layout
    each = (lambda f, args, n: stages.apply(f, args)) if stages is not None else _each
    nA = basis.n_axial
    A, B, Ad, Bd = q[1:1 + nA], q[1 + nA:], qd[1:1 + nA], qd[1 + nA:]
    ins = [qd[0], local(G1, A, la), local(G2, B, lb), local(G1, Ad, la), local(G2, Bd, lb)]
    params = ca.vertcat(beam.mass_per_length, beam.hub_radius)
    dm = [ca.DM(d) for d in data]
    end = np.array([basis.length])
    tip_ux = ca.mtimes(sparse_dm(basis.axial(end)), A)
    if coupling == "full":
        inc, dinc = each(energy[1], [ins[2], ins[4], *dm[-2:]], n_cells)
        c, cd = ca.cumsum(inc.T), ca.cumsum(dinc.T)
        ins += [ca.vertcat(0, c[:-1]).T, ca.vertcat(0, cd[:-1]).T]
        tip_ux = tip_ux - 0.5 * c[-1]
    T, H = each(energy[0], ins + [params] + dm, n_cells)
    kinetic = 0.5 * beam.hub_inertia * qd[0] ** 2 + ca.sum2(T)
    momentum = beam.hub_inertia * qd[0] + ca.sum2(H)
    tip = sparse_dm(basis.transverse(end))
    if not strain_data:
        strain = _strain_energy(basis, coupling, A, B, beam)
    else:                                # the exact strains in the cells (the last cell function)
        strain = ca.sum2(each(energy[-1], [ins[1], ins[2], ca.vertcat(beam.ES, beam.EI)]
                              + [ca.DM(d) for d in strain_data], n_cells)[0])
    outs = [tip_ux, ca.mtimes(tip, B), ca.mtimes(tip, Bd), kinetic, strain, momentum]
    if stages is not None:
        return outs
    return ca.Function("outputs", [q, qd, P], outs,
                       ["q", "qd", "p"], ["tip_ux", "tip_uy", "tip_vy", "kinetic", "strain", "angular_momentum"])


def _exact_strain(basis: ShapeBasis) -> ca.Function:
    """``(A, B, p) -> (V, dV/dq)`` of the exact model's strains, one ``SX`` Function."""
    a, b, ps = ca.SX.sym("A", basis.n_axial), ca.SX.sym("B", basis.n_transverse), ca.SX.sym("p", len(PARAMETERS))
    sym = BeamSymbols.of(basis.length, ps)
    V = basis.centreline_strains(a, b).energy(sym.ES, sym.EI)
    return ca.Function("exact_strain", [a, b, ps], [V, ca.vertcat(0, ca.gradient(V, ca.vertcat(a, b)))],
                       ["A", "B", "p"], ["V", "dVdq"])


def _stiffness(basis: ShapeBasis):
    return sparse_dm(basis.axial_stiffness(1.0)), sparse_dm(basis.bending_stiffness(1.0))


def _strain_gradient(basis: ShapeBasis, coupling: str, A, B, beam):
    """``dV/dq``: sparse products for the linear strains, one ``SX`` Function for the exact ones."""
    if coupling == "exact":
        return _exact_strain(basis)(A, B, ca.vertcat(beam.E, beam.rho, beam.S, beam.I, beam.hub_inertia,
                                                     beam.hub_radius))[1]
    K1, K2 = _stiffness(basis)
    return ca.vertcat(0, beam.ES * ca.mtimes(K1, A), beam.EI * ca.mtimes(K2, B))


def _strain_energy(basis: ShapeBasis, coupling: str, A, B, beam):
    if coupling == "exact":
        return _exact_strain(basis)(A, B, ca.vertcat(beam.E, beam.rho, beam.S, beam.I, beam.hub_inertia,
                                                     beam.hub_radius))[0]
    K1, K2 = _stiffness(basis)
    return 0.5 * beam.ES * ca.dot(A, ca.mtimes(K1, A)) + 0.5 * beam.EI * ca.dot(B, ca.mtimes(K2, B))


def _linear_strains_match(basis: ShapeBasis, sc) -> bool:
    """Whether the quadratic part of ``sc`` is the basis's axial and bending stiffness."""
    K1, K2 = (np.asarray(k) for k in (basis.axial_stiffness(1.0), basis.bending_stiffness(1.0)))
    want = [sp.block_diag([K1, np.zeros_like(K2)]), sp.block_diag([np.zeros_like(K1), K2])]
    got = quadratic_stiffness(sc)
    return all(abs(g - w).max() <= 1e-9 * abs(w).max() for g, w in zip(got, want))


def _cell_function(npc: int, ns: int, la: tuple, lb: tuple, with_wc: bool, sc=None, linear=None) -> tuple:
    """Lagrange's equations of one generic cell (its kinetic energy ``T_j`` and, with ``sc``
    (:class:`~symbeam.bases.strains.StrainCells`), the exact model's strain energy ``V_j``), by AD.

    Inputs: the hub rate and acceleration, the cell's local coordinates, rates and
    accelerations, (with ``wc``) the running integral at the cell's start with its two rates
    and the cell's ``sigma``, the parameters ``(rho S, a)`` and the cell's data (points,
    weights, axial and transverse functions there, and the Gauss rules of the foreshortening).
    Outputs: ``E_(theta, a, b)[T_j]`` (plus ``d(sigma inc_j)/d(a, b)``) and, with ``wc``,
    ``E_c[T_j]``, the increment ``inc_j`` and its two rates. Also returns the readout's cell
    functions: ``T_j`` with ``dT_j/dtheta'`` and (with ``wc``) ``inc_j`` with its rate.
    With ``sc``: the inputs end with ``(E S, E I)``, the data with the cell's strain data and
    its rows of the strain matrices in local coordinates (axial, then transverse); with
    ``linear`` (those data, for the linear strains) the data are instead the entries of the
    cell's stiffness per unit ``E S`` and ``E I``, returned last (``None`` otherwise)."""
    S = ca.SX.sym
    (ka, la), (kb, lb) = la, lb           # the kinetic energy sees the first ka, kb local coordinates
    thd, a, b, ad, bd, thdd, add, bdd = (S("thd"), S("a", la), S("b", lb), S("ad", la), S("bd", lb), S("thdd"),
                                         S("add", la), S("bdd", lb))
    params, x, w, P1, P2 = S("params", 2), S("x", npc), S("w", npc), S("P1", npc * ka), S("P2", npc * kb)
    rhoS, hub = params[0], params[1]
    w1 = ca.mtimes(ca.reshape(P1, npc, ka), a[:ka])
    w2 = ca.mtimes(ca.reshape(P2, npc, kb), b[:kb])
    theta = S("theta")
    Q, Qd, Qdd = ca.vertcat(theta, a, b), ca.vertcat(thd, ad, bd), ca.vertcat(thdd, add, bdd)
    ins = [thd, a, b, ad, bd, thdd, add, bdd]
    names = ["thd", "a", "b", "ad", "bd", "thdd", "add", "bdd"]
    if with_wc:
        cb, cbd, cbdd, sig = S("c"), S("cd"), S("cdd"), S("sigma")
        Sp, Wp, St, Wt = S("Sp", npc * ns * kb), S("Wp", npc * ns), S("St", ns * kb), S("Wt", ns)
        part = ca.mtimes(ca.reshape(Wp * ca.mtimes(ca.reshape(Sp, npc * ns, kb), b[:kb]) ** 2, ns, npc).T,
                         ca.DM.ones(ns))
        inc = ca.dot(Wt, ca.mtimes(ca.reshape(St, ns, kb), b[:kb]) ** 2)
        wc = -0.5 * (cb + part)
        Z, Zd = ca.vertcat(Q, cb, Qd, cbd), ca.vertcat(Qd, cbd, Qdd, cbdd)
        ins += [cb, cbd, cbdd, sig]
        names += ["c", "cd", "cdd", "sigma"]
        data, data_names = [x, w, P1, P2, Sp, Wp, St, Wt], ["x", "w", "P1", "P2", "Sp", "Wp", "St", "Wt"]
    else:
        wc, Z, Zd = 0, ca.vertcat(Q, Qd), ca.vertcat(Qd, Qdd)
        data, data_names = [x, w, P1, P2], ["x", "w", "P1", "P2"]
    px, py = hub + x + w1 + wc, w2
    vel = ca.vertcat(ad, bd, cbd) if with_wc else ca.vertcat(ad, bd)
    pos = ca.vertcat(a, b, cb) if with_wc else ca.vertcat(a, b)
    pxd = ca.jtimes(px, pos, vel)
    pyd = ca.mtimes(ca.reshape(P2, npc, kb), bd[:kb])
    speed2 = thd**2 * (px**2 + py**2) + 2 * thd * (px * pyd - py * pxd) + pxd**2 + pyd**2
    T = 0.5 * rhoS * ca.dot(w, speed2)
    rq = ca.jtimes(ca.gradient(T, Qd), Z, Zd) - ca.gradient(T, Q)
    outs, out_names = [], ["rq"]
    stiff, sdata, snames, stiffness_data = S("stiff", 2 if sc else 0), [], [], None
    if sc:
        nr, na = sc.n_rows, len(sc.axial)
        snames = ["sd"] + [f"Ma{k}" for k in range(na)] + [f"Mb{k}" for k in range(len(sc.transverse))]
        sdata = [S("sd", sc.data.shape[0])] + [S(nm, nr * (la if nm[1] == "a" else lb)) for nm in snames[1:]]
        at = lambda M, v: ca.mtimes(ca.reshape(M, nr, v.numel()), v)
        V = sc.energy([at(M, a) for M in sdata[1:1 + na]], [at(M, b) for M in sdata[1 + na:]], sdata[0],
                      stiff[0], stiff[1])
        if linear is not None:           # the linear strains: the quadratic part at zero, its entries
            ab = ca.vertcat(a, b)        # per unit EA and EI the cells' data (``linear``: their strain data)
            H = ca.Function("h", [stiff, *sdata], [ca.vec(ca.substitute(ca.hessian(V, ab)[0], ab, ca.DM.zeros(ab.numel())))])
            split = np.vsplit(linear, np.cumsum([v.numel() for v in sdata])[:-1])
            per_unit = [np.array(H.map(linear.shape[1])(np.tile(e, (linear.shape[1], 1)).T, *split))
                        for e in ((1.0, 0.0), (0.0, 1.0))]
            used = np.flatnonzero(np.abs(per_unit[0]).max(axis=1) + np.abs(per_unit[1]).max(axis=1) >
                                  1e-12 * max(np.abs(h).max() for h in per_unit))
            stiffness_data = [h[used] for h in per_unit]
            sdata, snames = [S("K1", len(used)), S("K2", len(used))], ["K1", "K2"]
            products = ca.vec(ca.mtimes(ab, ab.T))[used.tolist()]
            V = 0.5 * (stiff[0] * ca.dot(sdata[0], products) + stiff[1] * ca.dot(sdata[1], products))
        rq = rq + ca.gradient(V, Q)
    if with_wc:
        rq = rq + ca.gradient(sig * inc, Q)
        Ec = ca.jtimes(ca.gradient(T, cbd), Z, Zd) - ca.gradient(T, cb)
        dinc = ca.jtimes(inc, b, bd)
        ddinc = ca.jtimes(dinc, ca.vertcat(b, bd), ca.vertcat(bd, bdd))
        outs, out_names = [Ec, inc, dinc, ddinc], ["rq", "Ec", "inc", "dinc", "ddinc"]
    ci, d, co = ca.vertcat(*ins, params, stiff), ca.vertcat(*data, *sdata), ca.vertcat(rq, *outs)
    opts = {"never_inline": True}
    cell = ca.Function("cell", [ci, d], [co], ["ci", "data"], ["co"], opts)
    J = ca.jacobian(co, ci)
    jac = ca.Function("cell_jacobian", [ci, d], [ca.vertcat(*J.nonzeros())], ["ci", "data"], ["nz"])
    # the readout's cell: T_j and its share of the angular momentum, dT_j/dtheta'
    e_ins = ins[:5] + (ins[8:10] if with_wc else [])
    energy = [ca.Function("cell_energy", e_ins + [params] + data, [T, ca.gradient(T, thd)],
                          names[:5] + (names[8:10] if with_wc else []) + ["params"] + data_names, ["T", "H"], opts)]
    if with_wc:
        energy.append(ca.Function("cell_increment", [b, bd, St, Wt], [inc, dinc], ["b", "bd", "St", "Wt"],
                                  ["inc", "dinc"], opts))
    if sc:
        energy.append(ca.Function("cell_strain", [a, b, stiff, *sdata], [V], ["a", "b", "stiff", *snames], ["V"], opts))
    return cell, jac, J.sparsity(), energy, stiffness_data
