"""The equations of one generic cell by AD, for the equations assembled from cells
(:mod:`symbeam.assembly.compact`): its kinetic energy, with the foreshortening its running integral, and
the exact model's strains in it (with their damping); in the plane or, with the flapwise field
and the precone, in space (:mod:`symbeam.model.spatial`), there with the section's frame too
(:mod:`symbeam.model.section`: the twist field, its kinetic energy and the section's strains)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..model.attachments import speed2
from ..model.spatial import to_mount


def cell_function(npc: int, ns: int, la: tuple, lb: tuple, with_wc: bool, sc=None, linear=None,
                  damped: bool = False, dims: int = 2, lt: tuple | None = None) -> tuple:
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
    ``2 R_j``, the power it takes, ends its outputs.

    ``dims=3``: the cell's flapwise coordinates ``f`` (on the transverse functions, ``lb`` of
    them) follow ``b`` in the coordinates, rates and accelerations, and their equations follow
    ``b``'s; the parameters are ``(rho S, a, cos beta, sin beta)`` (the precone's), the point
    ``to_mount((x + w1 + wc, w2, w3))`` and ``wc``'s squared slope ``w2'^2 + w3'^2``.

    ``lt = (kt, lt)``: the section's frame (exact model). The twist coordinates ``g`` (``lt`` of
    them, the kinetic energy sees the first ``kt``) follow ``f`` everywhere; the parameters end
    with ``rho I_p``, the data with the slopes of the axial and transverse functions and the twist
    functions at the points (for ``1/2 rho I_p w1^2``, :func:`spin_of_slope`);
    ``sc`` is a :class:`~symbeam.assembly.section_cells.SectionCells`, its data end with the rows
    of its twist matrices, and the strains' inputs are ``(E S, G J, E I_flap, E I, theta_p, k_p)``
    (then ``d_eps, d_K``)."""
    S = ca.SX.sym
    (ka, la), (kb, lb) = la, lb           # the kinetic energy sees the first ka, kb local coordinates
    thd, a, b, ad, bd, thdd, add, bdd = (S("thd"), S("a", la), S("b", lb), S("ad", la), S("bd", lb), S("thdd"),
                                         S("add", la), S("bdd", lb))
    spatial, sectioned = dims == 3, lt is not None
    params, x, w, P1, P2 = S("params", (4 + sectioned) if spatial else 2), S("x", npc), S("w", npc), \
        S("P1", npc * ka), S("P2", npc * kb)
    rhoS, hub = params[0], params[1]
    w1 = ca.mtimes(ca.reshape(P1, npc, ka), a[:ka])
    w2 = ca.mtimes(ca.reshape(P2, npc, kb), b[:kb])
    theta = S("theta")
    # the fields: axial, lagwise and (in space) flapwise, on the transverse functions
    fields, rates, accels, fnames = [a, b], [ad, bd], [add, bdd], ["a", "b"]
    if spatial:
        f, fd, fdd = S("f", lb), S("fd", lb), S("fdd", lb)
        fields, rates, accels, fnames = fields + [f], rates + [fd], accels + [fdd], fnames + ["f"]
    if sectioned:                        # the twist, on the twist functions
        kt, lt = lt
        g, gd, gdd = S("g", lt), S("gd", lt), S("gdd", lt)
        fields, rates, accels, fnames = fields + [g], rates + [gd], accels + [gdd], fnames + ["g"]
    Q, Qd, Qdd = ca.vertcat(theta, *fields), ca.vertcat(thd, *rates), ca.vertcat(thdd, *accels)
    ins = [thd, *fields, *rates, thdd, *accels]
    names = ["thd", *fnames, *[n + "d" for n in fnames], "thdd", *[n + "dd" for n in fnames]]
    n_base = len(ins)
    bend, bend_d = ca.vertcat(*fields[1:dims]), ca.vertcat(*rates[1:dims])       # the transverse fields
    if with_wc:
        cb, cbd, cbdd, sig = S("c"), S("cd"), S("cdd"), S("sigma")
        Sp, Wp, St, Wt = S("Sp", npc * ns * kb), S("Wp", npc * ns), S("St", ns * kb), S("Wt", ns)
        if spatial:                      # the squared slope of both transverse fields
            sq = lambda M: ca.mtimes(M, b[:kb]) ** 2 + ca.mtimes(M, f[:kb]) ** 2
        else:
            sq = lambda M: ca.mtimes(M, b[:kb]) ** 2
        part = ca.mtimes(ca.reshape(Wp * sq(ca.reshape(Sp, npc * ns, kb)), ns, npc).T, ca.DM.ones(ns))
        inc = ca.dot(Wt, sq(ca.reshape(St, ns, kb)))
        wc = -0.5 * (cb + part)
        Z, Zd = ca.vertcat(Q, cb, Qd, cbd), ca.vertcat(Qd, cbd, Qdd, cbdd)
        ins += [cb, cbd, cbdd, sig]
        names += ["c", "cd", "cdd", "sigma"]
        data, data_names = [x, w, P1, P2, Sp, Wp, St, Wt], ["x", "w", "P1", "P2", "Sp", "Wp", "St", "Wt"]
    else:
        wc, Z, Zd = 0, ca.vertcat(Q, Qd), ca.vertcat(Qd, Qdd)
        data, data_names = [x, w, P1, P2], ["x", "w", "P1", "P2"]
    vel = ca.vertcat(*rates, cbd) if with_wc else ca.vertcat(*rates)
    pos = ca.vertcat(*fields, cb) if with_wc else ca.vertcat(*fields)
    if spatial:                          # the point in the mount's frame (the precone's cos, sin)
        w3 = ca.mtimes(ca.reshape(P2, npc, kb), f[:kb])
        p = to_mount((x + w1 + wc, w2, w3), params[2], params[3], hub)
        pd = [ca.jtimes(e, pos, vel) for e in p]
        T = 0.5 * rhoS * ca.dot(w, speed2(thd, p[0], p[1], *pd))
        if sectioned:                    # the section's spin, 1/2 rho I_p w1^2
            D1, D2, Pt = S("D1", npc * ka), S("D2", npc * kb), S("Pt", npc * kt)
            at_points = lambda M, v, k: ca.mtimes(ca.reshape(M, npc, k), v[:k])
            slope = [1 + at_points(D1, a, ka), at_points(D2, b, kb), at_points(D2, f, kb)]
            rate = [at_points(D1, ad, ka), at_points(D2, bd, kb), at_points(D2, fd, kb)]
            spin = spin_of_slope(slope, rate, thd, params[2], params[3]) + at_points(Pt, gd, kt)
            T = T + 0.5 * params[4] * ca.dot(w, spin**2)
            data, data_names = data + [D1, D2, Pt], data_names + ["D1", "D2", "Pt"]
    else:
        px, py = hub + x + w1 + wc, w2
        pxd = ca.jtimes(px, pos, vel)
        pyd = ca.mtimes(ca.reshape(P2, npc, kb), bd[:kb])
        T = 0.5 * rhoS * ca.dot(w, speed2(thd, px, py, pxd, pyd))
    rq = ca.jtimes(ca.gradient(T, Qd), Z, Zd) - ca.gradient(T, Q)
    outs = []
    damped = damped and sc is not None and linear is None
    n_el = 6 if sectioned else 2        # the strains' parameters (then the damping's)
    stiff, sdata, snames, stiffness_data = S("stiff", (n_el + 2 * damped) if sc else 0), [], [], None
    power = []
    if sc:
        groups = [("a", len(sc.axial), sc.n_rows * la), ("b", len(sc.transverse), sc.n_rows * lb)] \
            + ([("t", len(sc.twist), len(sc.twist_rows[0]) * lt)] if sectioned else [])   # field, matrices, size
        snames = ["sd"] + [f"M{c}{k}" for c, m, _ in groups for k in range(m)]
        sdata = [S("sd", sc.data.shape[0])] + [S(f"M{c}{k}", size) for c, m, size in groups for k in range(m)]
        at = lambda M, v: ca.mtimes(ca.reshape(M, M.numel() // v.numel(), v.numel()), v)
        split = np.cumsum([1] + [m for _, m, _ in groups])
        on = lambda i, v: [at(M, v) for M in sdata[split[i]:split[i + 1]]]
        flap = [on(1, f)] if spatial else []                 # on the transverse rows
        twist = [on(2, g), stiff[4], stiff[5]] if sectioned else []
        strains = sc.strains(on(0, a), on(1, b), sdata[0], *flap, *twist)
        V = strains.energy(*[stiff[i] for i in range(n_el - 2 * sectioned)])
        if damped:                       # Kelvin-Voigt: the rates of the cell's own strains
            R = strains.dissipation(ca.vertcat(*fields), ca.vertcat(*rates), stiff[n_el], stiff[n_el + 1])
            rq = rq + ca.gradient(R, Qd)
            power = [2 * R]
        if linear is not None:           # the linear strains: the quadratic part at zero, its entries
            ab = ca.vertcat(*fields)     # per unit EA and EI the cells' data (``linear``: their strain data)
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
        dinc = ca.jtimes(inc, bend, bend_d)
        ddinc = ca.jtimes(dinc, ca.vertcat(bend, bend_d), ca.vertcat(bend_d, *accels[1:dims]))
        outs = [Ec, inc, dinc, ddinc]
    ci, d, co = ca.vertcat(*ins, params, stiff), ca.vertcat(*data, *sdata), ca.vertcat(rq, *outs, *power)
    opts = {"never_inline": True}
    cell = ca.Function("cell", [ci, d], [co], ["ci", "data"], ["co"], opts)
    J = ca.jacobian(co, ci)
    jac = ca.Function("cell_jacobian", [ci, d], [ca.vertcat(*J.nonzeros())], ["ci", "data"], ["nz"])
    # the readout's cell: T_j and its share of the angular momentum, dT_j/dtheta'
    n_pos = 1 + 2 * len(fields)          # the hub rate, the coordinates and their rates
    e_ins = ins[:n_pos] + (ins[n_base:n_base + 2] if with_wc else [])
    energy = [ca.Function("cell_energy", e_ins + [params] + data, [T, ca.gradient(T, thd)],
                          names[:n_pos] + (names[n_base:n_base + 2] if with_wc else []) + ["params"] + data_names,
                          ["T", "H"], opts)]
    if with_wc:
        energy.append(ca.Function("cell_increment", [*fields[1:dims], *rates[1:dims], St, Wt], [inc, dinc],
                                  [*fnames[1:dims], *[n + "d" for n in fnames[1:dims]], "St", "Wt"], ["inc", "dinc"],
                                  opts))
    if sc:                              # the strain energy of (E S, E I), or of the section's parameters
        elastic = S("elastic", n_el)
        energy.append(ca.Function("cell_strain", [*fields, elastic, *sdata], [ca.substitute(V, stiff[:n_el], elastic)],
                                  [*fnames, "stiff", *snames], ["V"], opts))
    return cell, jac, J.sparsity(), energy, stiffness_data


def spin_of_slope(dp, dpd, thd, cb, sb):
    """:func:`~symbeam.model.section.spin_rate` but the twist's rate, from the slope ``p'`` and its rate
    ``p'_dot`` (lists of three components): as ``t x t_dot = p' x p'_dot / |p'|^2``,
    ``w1 = (theta' (sb p'_1 + cb p'_3) - (p' x p'_dot)_1 / (|p'| + p'_1)) / |p'|``, without the
    derivatives of the unit tangent."""
    norm = ca.sqrt(dp[0] ** 2 + dp[1] ** 2 + dp[2] ** 2)
    return (thd * (sb * dp[0] + cb * dp[2]) - (dp[1] * dpd[2] - dp[2] * dpd[1]) / (norm + dp[0])) / norm
