"""The direct transcription of a slew into an NLP for ``casadi.nlpsol``: the states of every
copy of the dynamics at every collocation point, the shared torque, the manoeuvre time; the
constraints and their derivatives assembled from blocks of one interval."""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse as sp

from .measures import rigid_inertia, vibration_energy
from .polynomial import DEGREES, polynomial_residual
from .profile import TorqueProfile, effort_integral

#: The key of the optimiser's model's cache under which its residual polynomials are kept, by the
#: parameter values of each copy (:func:`~symbeam.control.optimize.polynomial.polynomial_residual`).
POLYNOMIALS = "residual polynomials"
#: Weight of the effort term that regularises the pure vibration objective.
VIBRATION_REGULARIZATION = 1e-6
#: Weight of the effort and smoothing terms that regularise the minimum-time objective.
TIME_REGULARIZATION = 1e-3


class Transcription:
    """The NLP of a slew (``problem``, a :class:`~symbeam.control.optimize.Slew`) for ``casadi.nlpsol``.

    Variables ``w = (vec(X_1 / x_scale), ..., vec(X_C / x_scale), U / tau_ref, T / T_f, s)``:
    ``X_c`` holds the state ``x = (q, qd)`` of copy ``c`` of the optimiser's model (one copy a
    parameter set of a robust problem, else one) at the collocation grid's columns; ``U`` the
    control values; ``T`` the manoeuvre time (fixed to ``T_f`` unless the time is minimised);
    ``s`` the bound on the copies' vibration energies, times ``s_scale`` (a worst-case or
    minimum-time problem; fixed otherwise). Every variable is of order one, and so is the
    objective's gradient: with the torque in N m its curvature in the objective (``~h /
    (tau_ref^2 T_f)``, 2.5e-5 at 40 N m; the bound's weight 1e4 made IPOPT scale the objective
    by another 1e-2) was below the regularisation IPOPT adds to the Hessian where the dynamics'
    multipliers make it indefinite (~1e-4), and a robust problem crawled in steps of that
    regularisation (300 iterations unconverged, 1 rad in 3 s, 3 copies; scaled: 33).
    Constraints: the collocation equations of every copy, interval by interval (``Xd[:n] = qd``
    and ``res(q, qd, Xd[n:], tau) = D`` at every point, ``D`` the corrections of the equations:
    the NLP's parameters, zero by default), the rate bounds, and the copies' vibration energies
    below ``s``; the initial and terminal conditions (the angle and rest of the nominal copy,
    :meth:`Slew.nominal_copy <symbeam.control.optimize.Slew.nominal_copy>`) and the torque
    bounds are bounds on ``w``.

    The equations of one interval are one small ``SX`` Function whose Jacobian and Lagrangian
    Hessian are derived once and mapped over the intervals and copies; the NLP's sparse
    derivatives are assembled from the blocks (differentiating the whole mapped graph instead
    costs a full sweep per colour and is ~10-50x slower).
    """

    def __init__(self, p, x_scale: np.ndarray, copies: np.ndarray):
        self.p = p
        model = p.optimiser_model
        n = model.n
        d, sub, N = p.scheme.degree, p.scheme.substeps, p.intervals
        K = N * sub
        self.K, self.d, self.n, self.N = K, d, n, N
        tau_c = p.scheme.coefficients()[0]
        c = p.scheme.columns                  # state columns a sub-interval owns
        nl = d + 2 if p.scheme.points == "legendre" else d + 1   # columns a sub-interval reads
        self.x_scale = sx = np.asarray(x_scale, dtype=float)
        self.copies = copies = np.atleast_2d(np.asarray(copies, dtype=float))
        C = self.C = len(copies)
        nv = 1 if p.profile == "constant" else 2
        self.nu = nu = TorqueProfile.n_values(p.profile, N)
        self.t = p.scheme.grid(p.T_f, N)     # times of the columns at T = T_f
        J = rigid_inertia(model)
        self.tau_ref = tau_ref = p.tau_max or max(6 * J * abs(p.dtheta) / p.T_f**2, 1e-12)

        # --- one collocation interval, in SX: the equations, their Jacobian and Lagrangian Hessian
        generic = _residual(model)
        degree = DEGREES.get(model.coupling) if len(set(m.coupling for m in model.structure.mounts)) == 1 else None
        kept = model.cache.setdefault(POLYNOMIALS, {})        # shared by the copies: by their values
        polys = [polynomial_residual(generic, pk, sx, degree, cache=kept) if degree else None for pk in copies]
        self.polynomial = all(f is not None for f in polys)     # else the residual as derived, shared
        blocks = ([_interval(p, f, n, copies.shape[1], sx, tau_ref) for f in polys] if self.polynomial
                  else [_interval(p, generic, n, copies.shape[1], sx, tau_ref)] * C)
        ne = blocks[0][0].size1_out(0)

        # --- global variables and the index maps of the intervals
        nX = 2 * n * (K * c + 1)
        self.nX = nX
        iU, iT = C * nX, C * nX + nu
        self.iU, self.iT, self.iS = iU, iT, iT + 1
        self.nw = nw = iT + 2
        w = ca.MX.sym("w", nw)
        U, wT, ws = w[iU:iT], w[iT], w[iT + 1]
        cols = (np.arange(K)[:, None] * c + np.arange(nl)[None, :]).ravel()         # K nl
        ctrl = np.arange(K) // sub
        vidx = (ctrl[:, None] + np.arange(nv)[None, :]).ravel()                    # K nv
        Sall = ca.DM(((np.arange(K)[None, :] % sub) + tau_c[1:, None]) / sub)       # d x K
        Vall = ca.reshape(U[vidx.tolist()], nv, K)
        self.n_correction = n * d * K * C
        corr = ca.MX.sym("correction", self.n_correction)
        Dall = ca.horzsplit(ca.reshape(corr, n, d * K * C), d * K)
        local = (cols.reshape(K, nl)[:, :, None] * 2 * n + np.arange(2 * n)).reshape(K, -1)
        g_coll, Jnz, Hcalls, Ik = [], [], [], []
        for k, (F, JF, HF) in enumerate(blocks):
            Xh = ca.reshape(w[k * nX:(k + 1) * nX], 2 * n, K * c + 1)
            Pall = Xh[:, cols.tolist()]
            args = (Pall, Vall, Sall, Dall[k], ca.DM(copies[k]), wT)
            Hcalls.append((HF, args))
            g_coll.append(ca.vec(F.map(K)(*args)))
            Jnz.append(JF.map(K)(*args).nz[:])
            # global index of every local variable of every interval (K x nz, increasing in a row)
            Ik.append(np.hstack([k * nX + local, iU + vidx.reshape(K, nv), np.full((K, 1), iT)]))
        ng_coll = ne * K * C

        # rate bounds: |jumps or slopes| <= rate_max, linear rows in (U, T)
        rows, lbg, ubg, lin = list(g_coll), [np.zeros(ng_coll)], [np.zeros(ng_coll)], None
        if p.rate_max is not None and nu > 1:
            Dm = np.diff(np.eye(nu), axis=0)
            lin = np.zeros((2 * (nu - 1), nw))
            lin[:, iU:iT] = np.vstack([Dm, -Dm])
            lin[:, iT] = -p.rate_max * p.T_f / N / tau_ref
            rows.append(ca.mtimes(ca.DM(lin), w))
            lbg.append(np.full(2 * (nu - 1), -np.inf))
            ubg.append(np.zeros(2 * (nu - 1)))

        # --- objective and the copies' vibration energies, from the last columns, U, T and s
        self.E_ref = max(J * p.dtheta**2 / p.T_f**2, 1e-12)
        xf_h, Us, Ts, ss = ca.SX.sym("xf", 2 * n, C), ca.SX.sym("U", nu), ca.SX.sym("T"), ca.SX.sym("s")
        xf = xf_h * ca.repmat(ca.DM(sx), 1, C)
        vib = vibration_energy(model, parametric=True)
        energies = ca.vertcat(*[vib(xf[:n, k], xf[n:, k], copies[k]) for k in range(C)]) / self.E_ref
        hc = Ts * p.T_f / N
        effort = effort_integral(p.profile, Us, hc) / p.T_f
        smooth = p.smoothing * ca.sumsqr(ca.diff(Us)) / hc * p.T_f if nu > 1 else 0
        bounded = p.objective == "time" or (C > 1 and p.robust_measure == "worst")
        # the bound in the objective's units: its gradient 1, not the weight (IPOPT would scale
        # the whole objective down by the weight, and the torque's curvature with it)
        self.s_scale = p.weight if p.objective == "mixed" and p.weight > 0 else 1.0
        shared = ss / self.s_scale if bounded else ca.sum1(energies) / C
        fo = {"effort": effort + smooth, "vibration": VIBRATION_REGULARIZATION * effort + smooth + shared,
              "mixed": effort + smooth + p.weight * shared,
              "time": Ts + TIME_REGULARIZATION * (effort + smooth)}[p.objective]
        gt = energies * self.s_scale - ss if bounded else ca.SX(0, 1)
        zt = ca.vertcat(ca.vec(xf_h), Us, Ts, ss)
        lam_t, lam_f = ca.SX.sym("lam_t", gt.numel()), ca.SX.sym("lam_f")
        tins = [xf_h, Us, Ts, ss]
        Fo = ca.Function("terminal", tins, [fo, gt, effort, ca.mmax(energies)])
        Jo = ca.Function("terminal_jac", tins, [ca.jacobian(gt, zt)])
        Ho = ca.Function("terminal_hess", tins + [lam_f, lam_t],
                         [ca.triu(ca.hessian(lam_f * fo + ca.dot(lam_t, gt), zt)[0])])
        last = np.concatenate([k * nX + nX - 2 * n + np.arange(2 * n) for k in range(C)])
        iz = np.concatenate([last, iU + np.arange(nu), [iT, iT + 1]])
        targs = [ca.reshape(w[last.tolist()], 2 * n, C), U, wT, ws]
        f, g_term, eff, vmax = Fo(*targs)
        self.parts = ca.Function("parts", [w], [eff, vmax])
        if bounded:
            rows.append(g_term)
            lbg.append(np.full(C, -np.inf))
            ubg.append(np.zeros(C))
        g = ca.vertcat(*rows)
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)

        # --- derivatives assembled from blocks
        parts = []
        for k, (F, JF, HF) in enumerate(blocks):
            jr, jc = (np.array(a) for a in JF.sparsity_out(0).get_triplet())
            parts.append(_assemble(Jnz[k], (k * K * ne + np.arange(K)[:, None] * ne + jr[None, :]).ravel(),
                                   Ik[k][:, jc].ravel(), ng_coll, nw))
        Jg = sum(parts[1:], parts[0])
        if lin is not None:
            Jg = ca.vertcat(Jg, ca.DM(_csc(lin)))
        if bounded:
            tr_, tc_ = (np.array(a) for a in Jo.sparsity_out(0).get_triplet())
            Jg = ca.vertcat(Jg, _assemble(Jo(*targs).nz[:], tr_, iz[tc_], C, nw))
        self.jac_g = ca.Function("nlp_jac_g", [w, corr], [g, Jg], ["x", "p"], ["g", "jac_g_x"])
        lam_g = ca.MX.sym("lam_g", g.numel())
        lam_fm = ca.MX.sym("lam_f")
        H = ca.MX(nw, nw)
        if p.scheme.hessian == "exact":
            for k, (HF, args) in enumerate(Hcalls):
                hr, hc_ = (np.array(a) for a in HF.sparsity_out(0).get_triplet())
                Lk = ca.reshape(lam_g[k * K * ne:(k + 1) * K * ne], ne, K)
                H = H + _assemble(HF.map(K)(*args, Lk).nz[:], Ik[k][:, hr].ravel(), Ik[k][:, hc_].ravel(), nw, nw)
        orr, occ = (np.array(a) for a in Ho.sparsity_out(0).get_triplet())
        lam_term = lam_g[g.numel() - C:] if bounded else ca.MX(0, 1)
        if orr.size:
            H = H + _assemble(Ho(*targs, lam_fm, lam_term).nz[:], iz[orr], iz[occ], nw, nw)
        self.hess_lag = ca.Function("nlp_hess_l", [w, corr, lam_fm, lam_g], [ca.triu(H)],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        self.nlp = {"x": w, "p": corr, "f": f, "g": g}
        self.lbx, self.ubx = self._bounds(p)
        self.ng = g.numel()

    def _bounds(self, p) -> tuple[np.ndarray, np.ndarray]:
        n, nX, sx = self.n, self.nX, self.x_scale
        lbx, ubx = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)
        held = p.held_coordinates()       # every beam's deformation, or its transverse coordinates
        for k in range(self.C):
            o, last = k * nX, k * nX + nX - 2 * n
            lbx[o:o + 2 * n] = ubx[o:o + 2 * n] = 0.0                     # at rest, undeformed
            if held.size and k != p.nominal_copy():     # the nominal copy at rest: the others vibrate
                continue
            lbx[last] = ubx[last] = p.dtheta / sx[0]
            lbx[last + n] = ubx[last + n] = 0.0
            if held.size:
                lbx[last + held] = ubx[last + held] = 0.0
                lbx[last + n + held] = ubx[last + n + held] = 0.0
        U = slice(self.iU, self.iT)
        if p.tau_max is not None:
            lbx[U], ubx[U] = -p.tau_max / self.tau_ref, p.tau_max / self.tau_ref
        if p.rest_torque and p.profile == "linear":
            lbx[self.iU] = ubx[self.iU] = lbx[self.iT - 1] = ubx[self.iT - 1] = 0.0
        if p.objective == "time":
            lo, hi = p.time_bounds()
            lbx[self.iT], ubx[self.iT] = lo / p.T_f, hi / p.T_f
            lbx[self.iS] = ubx[self.iS] = p.vibration_bound() / self.E_ref * self.s_scale
        else:
            lbx[self.iT] = ubx[self.iT] = 1.0
            worst = self.C > 1 and p.robust_measure == "worst"
            lbx[self.iS], ubx[self.iS] = (0.0, np.inf) if worst else (0.0, 0.0)
        return lbx, ubx

    def solver(self, opts: dict) -> ca.Function:
        return ca.nlpsol("slew", "ipopt", self.nlp, dict(opts, jac_g=self.jac_g, hess_lag=self.hess_lag))

    def pack(self, X: np.ndarray, u: np.ndarray, T: float | None = None, s: float | None = None) -> np.ndarray:
        """The variables of states ``X`` (``2n x columns``, the same for every copy), controls
        ``u``, time ``T`` (default ``T_f``) and bound ``s`` (default: the copies' largest
        vibration energy at these states, so that the bound starts feasible)."""
        x = (X / self.x_scale[:, None]).ravel(order="F")
        T = self.p.T_f if T is None else T
        w = np.concatenate([np.tile(x, self.C), np.asarray(u) / self.tau_ref, [T / self.p.T_f, 0.0]])
        w[self.iS] = (float(self.parts(w)[1]) if s is None else s) * self.s_scale
        return np.clip(w, self.lbx, self.ubx)

    def unpack(self, w: np.ndarray) -> tuple[list[np.ndarray], np.ndarray, float]:
        """States of every copy (``2n x columns``), controls and the manoeuvre time."""
        w = np.asarray(w, dtype=float).ravel()
        X = [w[k * self.nX:(k + 1) * self.nX].reshape(2 * self.n, -1, order="F") * self.x_scale[:, None]
             for k in range(self.C)]
        return X, w[self.iU:self.iT] * self.tau_ref, float(w[self.iT] * self.p.T_f)


def _interval(p, res: ca.Function, n: int, n_p: int, sx: np.ndarray, tau_ref: float):
    """The equations of one collocation sub-interval as ``SX`` Functions of its columns ``P``, its
    control values ``v`` (in units of ``tau_ref``), its local times ``s``, the corrections ``D``,
    the parameters ``pm`` and ``tT = T / T_f``: the equations, their Jacobian and the upper
    triangle of their Lagrangian's Hessian in ``z = (vec(P), v, tT)``."""
    d = p.scheme.degree
    K = p.intervals * p.scheme.substeps
    _, Cm, E = p.scheme.coefficients()
    nl = d + 2 if p.scheme.points == "legendre" else d + 1   # columns it reads
    nv = 1 if p.profile == "constant" else 2
    P, v, S = ca.SX.sym("P", 2 * n, nl), ca.SX.sym("v", nv), ca.SX.sym("s", d)
    D, pm, tT = ca.SX.sym("D", n, d), ca.SX.sym("pm", n_p), ca.SX.sym("tT")
    h = tT * p.T_f / K
    Pr = P * ca.repmat(ca.DM(sx), 1, nl)
    eqs = []
    for j in range(1, d + 1):
        Xd = sum((Cm[r, j] / h) * Pr[:, r] for r in range(d + 1))
        u = tau_ref * (v[0] if nv == 1 else v[0] * (1 - S[j - 1]) + v[1] * S[j - 1])
        eqs += [(Xd[:n] - Pr[n:, j]) / ca.DM(sx[n:]), res(Pr[:n, j], Pr[n:, j], Xd[n:], u, pm) - D[:, j - 1]]
    if nl == d + 2:                         # continuity: the next start is x(1)
        eqs.append(P[:, d + 1] - sum(E[r] * P[:, r] for r in range(d + 1)))
    e = ca.vertcat(*eqs)
    z = ca.vertcat(ca.vec(P), v, tT)
    lam = ca.SX.sym("lam", e.numel())
    ins, names = [P, v, S, D, pm, tT], ["P", "v", "s", "D", "pm", "tT"]
    return (ca.Function("interval", ins, [e], names, ["e"]),
            ca.Function("interval_jac", ins, [ca.jacobian(e, z)], names, ["jac"]),
            ca.Function("interval_hess", ins + [lam], [ca.triu(ca.hessian(ca.dot(lam, e), z)[0])],
                        names + ["lam"], ["hess"]))


def _residual(model) -> ca.Function:
    """``(q, qd, qdd, u, p) -> res`` of the optimiser's model (``p`` empty when its numbers are
    baked in)."""
    eq = model.equations
    if eq.p is not None:
        return eq.residual
    args = [ca.SX.sym(name, eq.residual.size1_in(name)) for name in ("q", "qd", "qdd", "u")]
    return ca.Function("residual", args + [ca.SX.sym("p", 0)], [eq.residual(*args)],
                       ["q", "qd", "qdd", "u", "p"], ["res"])


def _csc(a: np.ndarray):
    m = sp.csc_matrix(a)
    m.eliminate_zeros()
    return m


def _assemble(nz: ca.MX, rows: np.ndarray, cols: np.ndarray, nrow: int, ncol: int) -> ca.MX:
    """The sparse ``nrow x ncol`` matrix with ``nz[t]`` added at ``(rows[t], cols[t])``."""
    nz = ca.vec(nz)
    T = rows.size
    key = sp.csc_matrix((np.ones(T), (rows, cols)), shape=(nrow, ncol))
    key.sum_duplicates()
    key.sort_indices()
    sparsity = ca.Sparsity(nrow, ncol, key.indptr.tolist(), key.indices.tolist())
    # position of each triplet among the nonzeros of the (column-major) result
    order = np.lexsort((rows, cols))
    pos = np.empty(T, dtype=int)
    first = np.r_[True, (np.diff(cols[order]) != 0) | (np.diff(rows[order]) != 0)]
    pos[order] = np.cumsum(first) - 1
    if key.nnz == T:          # a permutation
        inv = np.empty(T, dtype=int)
        inv[pos] = np.arange(T)
        return ca.MX(sparsity, nz[inv.tolist()])
    A = sp.csc_matrix((np.ones(T), (pos, np.arange(T))), shape=(key.nnz, T))
    return ca.MX(sparsity, ca.mtimes(ca.DM(A), nz))
