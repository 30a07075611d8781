"""Evaluating CasADi Functions on numpy arrays without copies, one point or many at a time."""

from __future__ import annotations

import collections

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
    layout = _layout(fn)
    outs = [np.zeros(nnz) for _, _, nnz in layout] if out is None else out
    for i, (o, (_, _, nnz)) in enumerate(zip(outs, layout)):
        if o.dtype != float or o.size != nnz or not o.flags.c_contiguous:
            raise ValueError(f"{fn.name()}: output {fn.name_out(i)} needs {nnz} contiguous floats")
        buf.set_res(i, memoryview(o.reshape(-1)))
    try:
        run()
    finally:
        if stats is not None:
            stats.update(buf.stats())
    dense = []
    for o, (shape, entries, _) in zip(outs, layout):
        if entries is None:
            dense.append(o.reshape(shape))
        else:
            d = np.zeros(shape)
            d[entries] = o
            dense.append(d)
    return dense


#: The output layouts of the Functions evaluated last (:func:`_layout`), at most ``LAYOUTS`` of them.
_LAYOUTS: collections.OrderedDict = collections.OrderedDict()
LAYOUTS = 256


def _layout(fn: ca.Function) -> list:
    """Each output's ``(c, r)`` shape, where its non-zeros go when it is sparse, and how many
    there are (read from the
    Function once: CasADi's sparsity queries cost microseconds each, a readout of 2,001 output
    times made 2,900 of them)."""
    key = fn.__hash__()
    if key in _LAYOUTS and _LAYOUTS[key][0] is fn:
        _LAYOUTS.move_to_end(key)
        return _LAYOUTS[key][1]
    out = []
    for i in range(fn.n_out()):
        sp = fn.sparsity_out(i)
        rows, cols = sp.get_triplet()
        out.append(((sp.size2(), sp.size1()), None if sp.is_dense() else (np.array(cols, dtype=int), np.array(rows, dtype=int)), sp.nnz()))
    _LAYOUTS[key] = (fn, out)                    # fn kept alive with it: its hash stays unique
    while len(_LAYOUTS) > LAYOUTS:
        _LAYOUTS.popitem(last=False)
    return out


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
