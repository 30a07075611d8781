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
    from ..assembly.dae import SystemDAE
    from ..model.hub_beam import HubBeamModel


def initial_algebraic(model: HubBeamModel, sys_dae: SystemDAE, q0, qd0, t0: float, P) -> np.ndarray:
    """The algebraic variables consistent with ``(q0, qd0)`` at ``t0``: the accelerations from
    ``M a = f`` (solved once; a singular ``M`` is refused, :func:`symbeam.simulation.checks.check_mass`),
    then the running sums (implicit form in running sums); ``P`` the DAE's parameters."""
    eom, pm = model.equations, P[1:1 + sys_dae.n_model_p]
    a, qdd, u = start_accelerations(model, sys_dae, q0, qd0, t0, P)
    if sys_dae.n_z == a.size:
        return a[sys_dae.z_order]
    m = eom.chained.size1_in("c")
    zero = np.zeros(m)
    _, _, inc, dinc, ddinc = (np.array(v).ravel() for v in eom.chained(q0, qd0, qdd, zero, zero, zero, zero, u, pm))
    runs = np.cumsum(eom.runs or (m,))[:-1]         # each beam's sums from its own start
    total = lambda v, back=False: np.concatenate([np.cumsum(r[::-1])[::-1] if back else np.cumsum(r)
                                                  for r in np.split(v, runs)])
    c, cd, cdd = total(inc), total(dinc), total(ddinc)
    Ec = np.array(eom.chained(q0, qd0, qdd, c, cd, cdd, zero, u, pm)[1]).ravel()
    return np.concatenate([a, c, cd, cdd, total(Ec, back=True)])[sys_dae.z_order]


def start_accelerations(model: HubBeamModel, sys_dae: SystemDAE, q0, qd0, t0: float, P):
    """``(a, qdd, u)`` at the start: the accelerations of the free coordinates from ``M a = f``
    (a singular ``M`` refused, :func:`symbeam.simulation.checks.check_mass`), all of them, and the hub torque.
    Every solver's start goes through it: the explicit form (CVODES) too, whose own solve of
    ``M`` would not tell a singular matrix from a stiff one and stalls at t = 0."""
    x0 = sys_dae.initial_state(q0, qd0)[:sys_dae.drive_terms.nnz_in("x")]
    drv, alpha = (float(v) for v in sys_dae.drive_terms(t0, x0, P))
    eom, pm = model.equations, P[1:1 + sys_dae.n_model_p]
    M = mass_matrix_at(eom, q0, qd0, pm, sys_dae.cache)
    u = 0.0 if sys_dae.kind == "prescribed" else drv
    f = np.array(eom.forcing(q0, qd0, u, pm)).ravel()
    if sys_dae.kind == "prescribed":
        a = check_mass(model, M[1:, 1:]).solve(f[1:] - M[1:, [0]].toarray().ravel() * alpha)
        return a, np.r_[alpha, a], u
    a = check_mass(model, M).solve(f)
    return a, a, u


def mass_matrix_at(eom, q0, qd0, pm, cache: dict) -> scipy.sparse.csc_matrix:
    """``M(q0, qd0)``, sparse, from a few products ``M v``: the columns of ``M`` that share no
    row are found together (a greedy colouring of its pattern). ``M`` is symmetric, so its
    first row, the hub's, dense, is read from its first column and kept out of the colouring:
    the exact model's ``M``, banded but for the hub, takes a few dozen products instead of one a
    column (the wc models' dense ``M`` still takes one a column)."""
    n = eom.n
    key = ("mass_colouring", eom.mass_times.__hash__())
    if key not in cache:
        cache[key] = _colouring(eom.mass_times, n)
    if cache[key] is None:                   # dense (the wc models): one product a column
        return scipy.sparse.csc_matrix(_products(eom, q0, qd0, pm, np.eye(n), cache).T)
    rows, cols, colour = cache[key]
    seeds = np.zeros((colour.max() + 1, n))
    seeds[colour, np.arange(n)] = 1.0
    products = _products(eom, q0, qd0, pm, seeds, cache)          # row c: M @ seed c
    below = rows >= 1
    values = products[colour[cols[below]], rows[below]]
    first = products[colour[0]]                        # column 0, and by symmetry row 0
    return scipy.sparse.csc_matrix((np.r_[values, first], (np.r_[rows[below], np.zeros(n, int)],
                                                           np.r_[cols[below], np.arange(n)])), shape=(n, n))


def _products(eom, q0, qd0, pm, seeds: np.ndarray, cache: dict) -> np.ndarray:
    """``M(q0, qd0) @ seed`` for every row of ``seeds``, a row each, in blocks of 256."""
    blocks = [seeds[j:j + 256] for j in range(0, len(seeds), 256)]
    return np.vstack([evaluate_columns(eom.mass_times, np.tile(q0, (len(b), 1)), np.tile(qd0, (len(b), 1)), b,
                                       np.tile(pm, (len(b), 1)), cache=cache)[0] for b in blocks])


def _colouring(mass_times: ca.Function, n: int):
    """The pattern of ``M`` (rows, columns) and a colour a column, no two columns of one colour
    sharing a row below the first; ``None`` for a dense ``M`` (over a quarter of its entries),
    whose pattern and colouring would cost more than the products."""
    ins = [ca.SX.sym(name, mass_times.sparsity_in(i)) for i, name in enumerate(mass_times.name_in())]
    pattern = ca.jacobian_sparsity(mass_times(*ins), ins[2])
    if pattern.nnz() > n * n // 4:
        return None
    rows, cols = pattern.get_triplet()
    S = scipy.sparse.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    rest = S[1:]
    conflicts = (rest.T @ rest).tocsr()
    colour = np.full(n, -1)
    for j in range(n):
        taken = set(colour[conflicts.indices[conflicts.indptr[j]:conflicts.indptr[j + 1]]])
        colour[j] = next(c for c in range(n) if c not in taken)
    return np.asarray(rows), np.asarray(cols), colour
