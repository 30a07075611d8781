"""The consistent start of an implicit run: the mass matrix at the initial state, the
accelerations it gives, and the running sums that go with them."""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
import scipy.sparse

from .checks import check_mass
from .evaluation import evaluate_columns

if TYPE_CHECKING:
    from .dae import SystemDAE
    from .model import HubBeamModel


def initial_algebraic(model: HubBeamModel, sys_dae: SystemDAE, q0, qd0, t0: float, P) -> np.ndarray:
    """The algebraic variables consistent with ``(q0, qd0)`` at ``t0``: the accelerations from
    ``M a = f`` (solved once; a singular ``M`` is refused, :func:`symbeam.checks.check_mass`),
    then the running sums (implicit form in running sums); ``P`` the DAE's parameters."""
    drv, alpha = (float(v) for v in sys_dae.drive_terms(t0, P))
    eom, pm = model.equations, P[1:1 + sys_dae.n_model_p]
    M = mass_matrix_at(eom, q0, qd0, pm, sys_dae.cache)
    u = 0.0 if sys_dae.kind == "prescribed" else drv
    f = np.array(eom.forcing(q0, qd0, u, pm)).ravel()
    if sys_dae.kind == "prescribed":
        Mf = M[1:, 1:]
        a = check_mass(model, Mf).solve(f[1:] - M[1:, [0]].toarray().ravel() * alpha)
        qdd = np.r_[alpha, a]
    else:
        a = qdd = check_mass(model, M).solve(f)
    if sys_dae.n_z == a.size:
        return a[sys_dae.z_order]
    m = eom.chained.size1_in("c")
    zero = np.zeros(m)
    _, _, inc, dinc, ddinc = (np.array(v).ravel() for v in eom.chained(q0, qd0, qdd, zero, zero, zero, zero, u, pm))
    c, cd, cdd = np.cumsum(inc), np.cumsum(dinc), np.cumsum(ddinc)
    Ec = np.array(eom.chained(q0, qd0, qdd, c, cd, cdd, zero, u, pm)[1]).ravel()
    return np.concatenate([a, c, cd, cdd, np.cumsum(Ec[::-1])[::-1]])[sys_dae.z_order]


def mass_matrix_at(eom, q0, qd0, pm, cache: dict) -> scipy.sparse.csc_matrix:
    """``M(q0, qd0)``, sparse: from the symbolic Jacobian of ``M v`` when ``M`` is sparse (the
    exact and zero models: banded but for the hub, so a few directional derivatives), otherwise
    column by column, one mapped ``M v`` a column (the wc models' ``M`` is dense, and forming it
    symbolically costs seconds on fine meshes)."""
    n = eom.n
    key = ("mass_matrix", eom.mass_times.__hash__())
    if key not in cache:
        f = eom.mass_times
        ins = [ca.SX.sym(name, f.sparsity_in(i)) for i, name in enumerate(f.name_in())]
        Mv, v = f(*ins), ins[2]
        sparse = ca.jacobian_sparsity(Mv, v).nnz() < 0.2 * n * n
        fn = ca.Function("M", [ins[0], ins[1], ins[3]], [ca.jacobian(Mv, v)]) if sparse else None
        cache[key] = (f, fn)                    # f kept alive with it: its hash stays unique
    fn = cache[key][1]
    if fn is not None:
        return scipy.sparse.csc_matrix(fn(q0, qd0, pm).sparse())
    cols = evaluate_columns(eom.mass_times, np.tile(q0, (n, 1)), np.tile(qd0, (n, 1)), np.eye(n),
                            np.tile(pm, (n, 1)), cache=cache)[0].T
    return scipy.sparse.csc_matrix(cols)
