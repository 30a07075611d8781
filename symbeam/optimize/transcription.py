"""The direct transcription of a :class:`~symbeam.optimize.problem.Slew` into an NLP for
``casadi.nlpsol``: the collocation grid, the initial guess and the variables' scales, the
constraints and their derivatives assembled from blocks of one interval."""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..drive import SineTorque
from ..simulate import simulate
from .measures import rigid_inertia, sine_tau0, vibration_energy
from .profile import TorqueProfile, effort_integral
from .verify import SlewSolution

if TYPE_CHECKING:
    from .problem import Slew

#: Weight of the effort term that regularises the pure vibration objective.
VIBRATION_REGULARIZATION = 1e-6


def _grid(p: Slew) -> np.ndarray:
    """Times of the state columns: the start and the collocation points of every sub-interval
    (Radau's last point is the next start), then ``T_f``."""
    K, c = p.intervals * p.scheme.substeps, p.scheme.columns
    tau_c = p.scheme.coefficients()[0]
    local = tau_c[:c] if p.scheme.points == "legendre" else tau_c[1:]
    t = (np.repeat(np.arange(K), c) + np.tile(local, K)) * (p.T_f / K)
    return np.append(0.0, t) if p.scheme.points == "radau" else np.append(t, p.T_f)


def initial_guess(p: Slew, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """States ``(2n x columns)`` on the collocation grid and control values of the initial
    guess ``kind`` (see :meth:`Slew.solve <symbeam.optimize.problem.Slew.solve>`)."""
    model = p.optimiser_model
    n, t = model.n, _grid(p)
    J = rigid_inertia(model)
    if kind == "sine":
        tau0 = sine_tau0(p.model, p.dtheta, p.T_f)
        if p.tau_max is not None:
            tau0 = float(np.clip(tau0, -p.tau_max, p.tau_max))
        if tau0 != 0.0:
            res = simulate(model, SineTorque(tau0, p.T_f), t=t, progress=False)
            X = np.hstack([res.q, res.qd]).T
        else:
            X = np.zeros((2 * n, t.size))
        fn = lambda t: tau0 * np.sin(2 * np.pi * t / p.T_f)
    else:
        c = 6 * J * p.dtheta / p.T_f**2
        lim = p.tau_max or np.inf
        fn = lambda t: np.clip(c * (1 - 2 * t / p.T_f), -lim, lim)
        X = np.zeros((2 * n, t.size))
        X[0] = c / J * (t**2 / 2 - t**3 / (3 * p.T_f))
        X[n] = c / J * (t - t**2 / p.T_f)
    if p.profile == "constant":                    # interval means
        g, gw = np.polynomial.legendre.leggauss(4)
        e = np.linspace(0, p.T_f, p.intervals + 1)
        tm = 0.5 * (e[:-1, None] + e[1:, None]) + 0.5 * p.h * g[None, :]
        u = (fn(tm) * gw).sum(axis=1) / 2
    else:
        u = fn(np.linspace(0, p.T_f, p.intervals + 1))
    return X, u


def state_scales(p: Slew, X: np.ndarray) -> np.ndarray:
    """One scale a state: its largest magnitude in the guess, floored (deformation coordinates
    and rates differ by orders of magnitude: axial ~1e-5 m, transverse ~0.1 m)."""
    n = p.optimiser_model.n
    scale = np.max(np.abs(X), axis=1)
    angle = max(abs(p.dtheta), 1e-3)
    floor = np.full(2 * n, 1e-8)
    floor[0], floor[n] = angle, angle / p.T_f
    for group in (slice(1, n), slice(n + 1, 2 * n)):      # deformation, deformation rates
        top = scale[group].max(initial=0.0)
        floor[group] = max(1e-3 * top, 1e-9)
    return np.maximum(scale, floor)


class Transcription:
    """The NLP of a :class:`Slew` for ``casadi.nlpsol``: states at every collocation point.

    Variables ``w = (vec(X / x_scale), U)``: ``X`` holds ``x = (q, qd)`` at ``t = 0`` and at
    the ``degree`` Radau points of each of the ``K`` collocation intervals (the last point
    of an interval is the first of the next); ``U`` the control values. Constraints: the
    collocation equations, interval by interval (``Xd[:n] = qd`` and the residual
    ``res(q, qd, Xd[n:], tau) = 0`` at every point), and the rate bounds; the initial and
    terminal conditions and the torque bounds are bounds on ``w``.

    The equations of one interval are one small ``SX`` Function whose Jacobian and
    Lagrangian Hessian are derived once and mapped over the intervals; the NLP's sparse
    derivatives are assembled from the blocks (differentiating the whole mapped graph
    instead costs a full sweep per colour and is ~10-50x slower).
    """

    def __init__(self, p: Slew, x_scale: np.ndarray):
        self.p = p
        model = p.optimiser_model
        n = model.n
        d, s, N = p.scheme.degree, p.scheme.substeps, p.intervals
        K = N * s
        self.K, self.d, self.n, self.N = K, d, n, N
        self.h = h = p.T_f / K
        tau_c, C, E = p.scheme.coefficients()
        c = p.scheme.columns                  # state columns a sub-interval owns
        nl = d + 2 if p.scheme.points == "legendre" else d + 1   # columns it reads
        self.x_scale = sx = np.asarray(x_scale, dtype=float)
        nv = 1 if p.profile == "constant" else 2
        nu = TorqueProfile.n_values(p.profile, N)
        self.nu = nu
        # times of the columns of X
        self.t = _grid(p)

        # --- one collocation interval, in SX
        P = ca.SX.sym("P", 2 * n, nl)
        v = ca.SX.sym("v", nv)
        S = ca.SX.sym("s", d)
        Pr = P * ca.repmat(ca.DM(sx), 1, nl)
        res = model.eom.residual
        eqs = []
        for j in range(1, d + 1):
            Xd = sum((C[r, j] / h) * Pr[:, r] for r in range(d + 1))
            u = v[0] if nv == 1 else v[0] * (1 - S[j - 1]) + v[1] * S[j - 1]
            eqs += [(Xd[:n] - Pr[n:, j]) / ca.DM(sx[n:]), res(Pr[:n, j], Pr[n:, j], Xd[n:], u)]
        if nl == d + 2:                         # continuity: the next start is x(1)
            eqs.append(P[:, d + 1] - sum(E[r] * P[:, r] for r in range(d + 1)))
        e = ca.vertcat(*eqs)
        z = ca.vertcat(ca.vec(P), v)
        lam = ca.SX.sym("lam", e.numel())
        F = ca.Function("interval", [P, v, S], [e], ["P", "v", "s"], ["e"])
        JF = ca.Function("interval_jac", [P, v, S], [ca.jacobian(e, z)], ["P", "v", "s"], ["jac"])
        HF = ca.Function("interval_hess", [P, v, S, lam], [ca.triu(ca.hessian(ca.dot(lam, e), z)[0])],
                         ["P", "v", "s", "lam"], ["hess"])
        ne, nz = e.numel(), z.numel()

        # --- global variables and the index maps of the intervals
        nX = 2 * n * (K * c + 1)
        self.nX, self.nw = nX, nX + nu
        w = ca.MX.sym("w", self.nw)
        Xh = ca.reshape(w[:nX], 2 * n, K * c + 1)
        U = w[nX:]
        cols = (np.arange(K)[:, None] * c + np.arange(nl)[None, :]).ravel()         # K nl
        ctrl = np.arange(K) // s
        vidx = (ctrl[:, None] + np.arange(nv)[None, :]).ravel()                    # K nv
        Sall = ca.DM(((np.arange(K)[None, :] % s) + tau_c[1:, None]) / s)         # d x K
        Pall = Xh[:, cols.tolist()]
        Vall = ca.reshape(U[vidx.tolist()], nv, K)
        # global index of every local variable of every interval (K x nz, increasing in a row)
        Ik = np.hstack([(cols.reshape(K, nl)[:, :, None] * 2 * n + np.arange(2 * n)).reshape(K, -1),
                        nX + vidx.reshape(K, nv)])
        g_coll = ca.vec(F.map(K)(Pall, Vall, Sall))
        ng_coll = ne * K

        # rate bounds: linear rows D U
        rows = [g_coll]
        self.lbg, self.ubg = [np.zeros(ng_coll)], [np.zeros(ng_coll)]
        D = None
        if p.rate_max is not None:
            D = np.diff(np.eye(nu), axis=0)
            rows.append(ca.mtimes(ca.DM(D), U))
            self.lbg.append(np.full(nu - 1, -p.rate_max * p.h))
            self.ubg.append(np.full(nu - 1, p.rate_max * p.h))
        g = ca.vertcat(*rows)
        self.lbg, self.ubg = np.concatenate(self.lbg), np.concatenate(self.ubg)

        # --- objective: effort (quadratic in U) and vibration energy at T_f
        J = rigid_inertia(model)
        tau_ref = p.tau_max or max(6 * J * abs(p.dtheta) / p.T_f**2, 1e-12)
        self.E_ref = max(J * p.dtheta**2 / p.T_f**2, 1e-12)
        xf_h, Us = ca.SX.sym("xf", 2 * n), ca.SX.sym("U", nu)
        xf = xf_h * ca.DM(sx)
        self.vib = vibration_energy(model)
        effort = effort_integral(p.profile, Us, p.h) / (tau_ref**2 * p.T_f)
        vib = self.vib(xf[:n], xf[n:]) / self.E_ref
        wf, wv = {"effort": (1.0, 0.0), "vibration": (VIBRATION_REGULARIZATION, 1.0),
                  "mixed": (1.0, p.weight)}[p.objective]
        fo = wf * effort + wv * vib
        if p.smoothing > 0 and nu > 1:          # int tau'^2 dt (linear) or sum of jumps^2 / h
            fo = fo + p.smoothing * ca.sumsqr(ca.diff(Us)) / p.h * p.T_f / tau_ref**2
        zf = ca.vertcat(xf_h, Us)
        Fo = ca.Function("objective", [xf_h, Us], [fo, effort, vib])
        Ho = ca.Function("objective_hess", [xf_h, Us], [ca.triu(ca.hessian(fo, zf)[0])])
        iof = np.concatenate([nX - 2 * n + np.arange(2 * n), nX + np.arange(nu)])
        f_all = Fo(w[nX - 2 * n:nX], U)
        f = f_all[0]
        self.parts = ca.Function("parts", [w], [f_all[1], f_all[2]])

        # --- derivatives assembled from blocks
        jsp = JF.sparsity_out(0)
        jr, jc = jsp.get_triplet()
        jr, jc = np.array(jr), np.array(jc)
        g_rows = (np.arange(K)[:, None] * ne + jr[None, :]).ravel()
        g_cols = Ik[:, jc].ravel()
        Jnz = JF.map(K)(Pall, Vall, Sall).nz[:]
        Jcoll = _assemble(Jnz, g_rows, g_cols, ng_coll, self.nw)
        if D is not None:
            Dg = np.zeros((nu - 1, self.nw))
            Dg[:, nX:] = D
            Jg = ca.vertcat(Jcoll, ca.DM(_csc(Dg)))
        else:
            Jg = Jcoll
        self.jac_g = ca.Function("nlp_jac_g", [w, ca.MX(0, 1)], [g, Jg], ["x", "p"], ["g", "jac_g_x"])
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
        hsp = HF.sparsity_out(0)
        hr, hc = (np.array(a) for a in hsp.get_triplet())
        Lall = ca.reshape(lam_g[:ng_coll], ne, K)
        Hnz = HF.map(K)(Pall, Vall, Sall, Lall).nz[:]
        H = _assemble(Hnz, Ik[:, hr].ravel(), Ik[:, hc].ravel(), self.nw, self.nw)
        if p.scheme.hessian == "objective":
            H = ca.MX(self.nw, self.nw)
        osp = Ho.sparsity_out(0)
        orr, occ = (np.array(a) for a in osp.get_triplet())
        if orr.size:
            H = H + lam_f * _assemble(Ho(w[nX - 2 * n:nX], U).nz[:], iof[orr], iof[occ], self.nw, self.nw)
        self.hess_lag = ca.Function("nlp_hess_l", [w, ca.MX(0, 1), lam_f, lam_g], [ca.triu(H)],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        self.nlp = {"x": w, "f": f, "g": g}

        # --- bounds
        lbx, ubx = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)
        lbx[:2 * n] = ubx[:2 * n] = 0.0                       # at rest, undeformed
        last = nX - 2 * n
        lbx[last] = ubx[last] = p.dtheta / sx[0]
        lbx[last + n] = ubx[last + n] = 0.0
        if p.rest_deformation:
            first = 1 if p.rest_deformation == "all" else 1 + model.energies.n_axial
            lbx[last + first:last + n] = ubx[last + first:last + n] = 0.0
            lbx[last + n + first:nX] = ubx[last + n + first:nX] = 0.0
        if p.tau_max is not None:
            lbx[nX:], ubx[nX:] = -p.tau_max, p.tau_max
        if p.rest_torque and p.profile == "linear":
            lbx[nX] = ubx[nX] = lbx[-1] = ubx[-1] = 0.0
        self.lbx, self.ubx = lbx, ubx
        self.ng = g.numel()

    def solver(self, opts: dict) -> ca.Function:
        return ca.nlpsol("slew", "ipopt", self.nlp, dict(opts, jac_g=self.jac_g, hess_lag=self.hess_lag))

    def pack(self, X: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.concatenate([(X / self.x_scale[:, None]).ravel(order="F"), u])

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = np.asarray(w, dtype=float).ravel()
        X = w[:self.nX].reshape(2 * self.n, -1, order="F") * self.x_scale[:, None]
        return X, w[self.nX:]

    def solution(self, w, stats: dict) -> "SlewSolution":
        p, n = self.p, self.n
        X, u = self.unpack(w)
        profile = TorqueProfile(p.profile, p.T_f, u)
        eff, vib = (float(v) for v in self.parts(w))
        stats = dict(stats, effort=profile.effort(), vibration_energy=vib * self.E_ref)
        q, qd = X[:n].T, X[n:].T
        outputs = p.optimiser_model.outputs
        outs = outputs.map(len(self.t))(q.T, qd.T)
        channels = {"theta": q[:, 0], "omega": qd[:, 0]}
        channels.update({k: np.array(v).ravel() for k, v in zip(outputs.name_out(), outs)})
        channels["torque"] = profile(np.minimum(self.t, p.T_f * (1 - 1e-12)))
        return SlewSolution(problem=p, torque=profile, t=self.t.copy(), q=q, qd=qd, channels=channels,
                            stats=stats)


def _csc(a: np.ndarray):
    import scipy.sparse as sp
    m = sp.csc_matrix(a)
    m.eliminate_zeros()
    return m


def _assemble(nz: ca.MX, rows: np.ndarray, cols: np.ndarray, nrow: int, ncol: int) -> ca.MX:
    """The sparse ``nrow x ncol`` matrix with ``nz[t]`` added at ``(rows[t], cols[t])``."""
    import scipy.sparse as sp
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
