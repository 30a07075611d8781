"""Evaluating CasADi Functions on numpy arrays without copies, one point or many at a time."""

from __future__ import annotations

import casadi as ca
import numpy as np


def evaluate(fn: ca.Function, *args, stats: dict | None = None, out: list | None = None) -> list[np.ndarray]:
    """``fn`` on numpy arrays without copies through CasADi: an input of shape ``(r, c)`` is
    given as a C-ordered ``(c, r)`` array (or a vector when ``c = 1``); outputs come back
    likewise (``(c, r)``), dense. ``stats`` receives the evaluation's statistics, also when
    ``fn`` fails. ``out``: arrays of the outputs' non-zeros, written in place as ``fn`` writes
    them (what an integrator had stored before it failed stays there)."""
    buf, run = fn.buffer()
    keep = []
    for i, a in enumerate(args):
        a = np.ascontiguousarray(a, dtype=float)
        if a.size != fn.nnz_in(i):
            raise ValueError(f"{fn.name()}: input {fn.name_in(i)} has {a.size} values, expected {fn.nnz_in(i)}")
        keep.append(a)
        buf.set_arg(i, memoryview(a.reshape(-1)))
    outs = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())] if out is None else out
    for i, o in enumerate(outs):
        if o.dtype != float or o.size != fn.nnz_out(i) or not o.flags.c_contiguous:
            raise ValueError(f"{fn.name()}: output {fn.name_out(i)} needs {fn.nnz_out(i)} contiguous floats")
        buf.set_res(i, memoryview(o.reshape(-1)))
    try:
        run()
    finally:
        if stats is not None:
            stats.update(buf.stats())
    dense = []
    for i, o in enumerate(outs):
        sp = fn.sparsity_out(i)
        if sp.is_dense():
            dense.append(o.reshape(sp.size2(), sp.size1()))
        else:
            d = np.zeros((sp.size2(), sp.size1()))
            rows, cols = sp.get_triplet()
            d[cols, rows] = o
            dense.append(d)
    return dense


#: Columns a mapped call evaluates at once (creating a map costs ~9 us a column, once).
MAP_BLOCK = 64


def evaluate_columns(fn: ca.Function, *args, cache: dict) -> list[np.ndarray]:
    """``fn`` at each of ``N`` points: ``args[i]`` has one row a point, the outputs too.

    Evaluated ``MAP_BLOCK`` points at a time by one map of ``fn`` (kept in ``cache`` for the
    next call), the last block padded with copies of the last point.
    """
    N = len(args[0])
    rows = [np.asarray(a, dtype=float).reshape(N, np.size(a) // N) for a in args]
    B = min(MAP_BLOCK, N)
    key = ("map", fn.__hash__(), B)
    if key not in cache:
        cache[key] = (fn, fn.map(B))           # fn kept alive with it: its hash stays unique
    mapped = cache[key][1]
    pad = -N % B
    rows = [np.concatenate([r, np.repeat(r[-1:], pad, axis=0)]) if pad else r for r in rows]
    blocks = [evaluate(mapped, *(r[i:i + B] for r in rows)) for i in range(0, N + pad, B)]
    return [np.concatenate([b[k] for b in blocks])[:N] for k in range(fn.n_out())]
