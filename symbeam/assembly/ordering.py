"""The order of the implicit form's algebraic variables: a narrow band for the integrator's LU
factors (:mod:`symbeam.assembly.dae`)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import reverse_cuthill_mckee


def banded_order(alg, z, qv, n_a: int, cells=None) -> np.ndarray:
    """A permutation of the algebraic variables (and their equations) that keeps the LU factors
    of the integrator's Newton matrix narrow: reverse Cuthill-McKee on the pattern the matrix
    has once the states are eliminated (``dalg/dz``, with ``dalg/dq`` and ``dalg/dq'`` folded
    onto the accelerations). ``cells = (CO, CI, blocks)`` when ``alg`` sees the cells through
    the symbols ``CO`` of their outputs: their inputs ``CI`` and the pattern of ``dCO/dCI``."""
    def pattern(v):
        S = _pattern(ca.jacobian_sparsity(alg, v))
        if cells is not None:
            CO, CI, blocks = cells
            through = _pattern(ca.jacobian_sparsity(alg, CO)) @ _pattern(blocks) \
                @ _pattern(ca.jacobian_sparsity(ca.vec(CI), v))
            S = S + through
        return S
    S, Sqv = pattern(z), pattern(qv)
    fold = Sqv[:, :n_a] + Sqv[:, n_a:]           # onto the accelerations, the first n_a columns
    S = S + scipy.sparse.hstack([fold, scipy.sparse.csr_matrix((S.shape[0], S.shape[1] - n_a))]).tocsr()
    S = (S + S.T).tocsr()
    S.sum_duplicates()                            # sorted indices: the search's ties broken as always
    # the hub's acceleration (an applied torque) couples to every other one: a node adjacent
    # to all would put them all in one level of the breadth-first search, and the band is lost
    # (FEM 120: factors 8.6 times the matrix instead of 1.5). It goes last, out of the search.
    degree = np.diff(S.indptr)
    dense = np.flatnonzero(degree > max(16, 10 * np.sqrt(S.shape[0])))
    keep = np.setdiff1d(np.arange(S.shape[0]), dense)
    order = keep[reverse_cuthill_mckee(S[keep][:, keep].tocsr(), symmetric_mode=True)]
    return np.r_[order, dense].astype(int)


def _pattern(sp: ca.Sparsity):
    rows, cols = sp.get_triplet()
    return scipy.sparse.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=sp.shape)
