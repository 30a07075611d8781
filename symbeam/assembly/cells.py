"""The equations of one generic cell by AD, for the equations assembled from cells
(:mod:`symbeam.assembly.compact`): its kinetic energy, with the foreshortening its running integral, and
the exact model's strains in it (with their damping)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..model.attachments import speed2


def cell_function(npc: int, ns: int, la: tuple, lb: tuple, with_wc: bool, sc=None, linear=None,
                  damped: bool = False) -> tuple:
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
    cell's stiffness per unit ``E S`` and ``E I``, returned last (``None`` otherwise). ``damped``
    (exact strains in the cell): the inputs end with ``(E S, E I, d_eps, d_K)``, the damping
    force ``dR_j/d(theta', a', b')`` of the cell's Rayleigh function joins its equations and
    ``2 R_j``, the power it takes, ends its outputs."""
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
    T = 0.5 * rhoS * ca.dot(w, speed2(thd, px, py, pxd, pyd))
    rq = ca.jtimes(ca.gradient(T, Qd), Z, Zd) - ca.gradient(T, Q)
    outs, out_names = [], ["rq"]
    damped = damped and sc is not None and linear is None
    stiff, sdata, snames, stiffness_data = S("stiff", (4 if damped else 2) if sc else 0), [], [], None
    power = []
    if sc:
        nr, na = sc.n_rows, len(sc.axial)
        snames = ["sd"] + [f"Ma{k}" for k in range(na)] + [f"Mb{k}" for k in range(len(sc.transverse))]
        sdata = [S("sd", sc.data.shape[0])] + [S(nm, nr * (la if nm[1] == "a" else lb)) for nm in snames[1:]]
        at = lambda M, v: ca.mtimes(ca.reshape(M, nr, v.numel()), v)
        strains = sc.strains([at(M, a) for M in sdata[1:1 + na]], [at(M, b) for M in sdata[1 + na:]], sdata[0])
        V = strains.energy(stiff[0], stiff[1])
        if damped:                       # Kelvin-Voigt: the rates of the cell's own strains
            R = strains.dissipation(ca.vertcat(a, b), ca.vertcat(ad, bd), stiff[2], stiff[3])
            rq = rq + ca.gradient(R, Qd)
            power = [2 * R]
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
    ci, d, co = ca.vertcat(*ins, params, stiff), ca.vertcat(*data, *sdata), ca.vertcat(rq, *outs, *power)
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
    if sc:                              # the strain energy of (E S, E I)
        elastic = S("elastic", 2)
        energy.append(ca.Function("cell_strain", [a, b, elastic, *sdata], [ca.substitute(V, stiff[:2], elastic)],
                                  ["a", "b", "stiff", *snames], ["V"], opts))
    return cell, jac, J.sparsity(), energy, stiffness_data
