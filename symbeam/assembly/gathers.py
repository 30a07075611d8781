"""Gathers and scatters between a model's coordinates and its cells' local ones, Functions
whose copied and constant entries come by one gather, and the cells' evaluations staged between
such Functions (:class:`Stages`; :mod:`symbeam.assembly.compact`)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse as sp


def gathering(name: str, inputs: list, outputs: list) -> ca.Function:
    """``outputs`` (``SX`` of ``inputs``) as an ``MX`` Function whose entries that are an
    input's entry or a constant come by one gather (an index loop in C, not a line an entry:
    the copies of states, the ones of a Jacobian), the others from one ``SX`` Function.

    >>> x = ca.SX.sym("x", 3)
    >>> f = gathering("f", [x], [ca.vertcat(x[2], 1, 2 * x[0])])
    >>> print(f([1, 2, 3]).T)
    [[3, 1, 2]]
    """
    where = {e.element_hash(): i for i, e in enumerate(ca.vertcat(*[ca.vec(v) for v in inputs]).nonzeros())}
    computed, constants, perms = {}, {}, []
    for out in outputs:
        perm = []
        for e in out.nonzeros():
            if e.is_symbolic() and e.element_hash() in where:
                perm.append(("in", where[e.element_hash()]))
            elif e.is_constant():
                perm.append(("const", constants.setdefault(float(e), len(constants))))
            else:                          # an expression repeated (a parameter in every cell): once
                perm.append(("rest", computed.setdefault(e.element_hash(), (len(computed), e))[0]))
        perms.append(perm)
    insm = [ca.MX.sym(f"i{j}", v.sparsity()) for j, v in enumerate(inputs)]
    rest = ca.Function(f"{name}_rest", inputs, [ca.vertcat(*[e for _, e in computed.values()])]).call(insm) \
        if computed else []
    src = ca.vertcat(*[ca.vec(v).nz[:] for v in insm], *rest, ca.DM(list(constants)))
    start = {"in": 0, "rest": len(where), "const": len(where) + len(computed)}
    return ca.Function(name, insm, [ca.MX(out.sparsity(), _picked(src, [start[k] + i for k, i in perm]))
                                    for out, perm in zip(outputs, perms)])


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


def _picked(src: ca.MX, index: list[int], run: int = 8) -> ca.MX:
    """``src.nz[index]``, its runs of ``run`` or more consecutive entries as slices (a loop
    each in C) and the rest by index arrays."""
    index = np.asarray(index, dtype=int)
    if index.size == 0:
        return ca.MX(0, 1)
    breaks = np.flatnonzero(np.diff(index) != 1) + 1
    pieces, loose = [], []
    for seg in np.split(index, breaks):
        if len(seg) >= run:
            if loose:
                pieces.append(src.nz[loose])
                loose = []
            pieces.append(src.nz[int(seg[0]):int(seg[-1]) + 1])
        else:
            loose += seg.tolist()
    if loose:
        pieces.append(src.nz[loose])
    return ca.vertcat(*pieces)


def local_dofs(mats: list[np.ndarray], rows: list[np.ndarray], first=None) -> list[np.ndarray]:
    """For each cell, the columns (coordinates) that are non-zero on any of its rows; with
    ``first`` (a cell's columns padded with ``-1``), those columns first and then the others."""
    cols = [np.flatnonzero(np.any(np.vstack([np.abs(m[r]) for m, r in zip(mats, rr)]) > 0, axis=0))
            for rr in rows]
    if first is None:
        return cols
    extra = [np.setdiff1d(c, f) for c, f in zip(cols, first)]
    width = max(len(e) for e in extra)
    return [np.r_[f, padded(e, width)] for f, e in zip(first, extra)]


def padded(cols: list[np.ndarray] | np.ndarray, n: int | None = None):
    """Columns padded with ``-1`` (no coordinate) to ``n`` (a list: by default to the longest)."""
    if not isinstance(cols, np.ndarray):
        n = max(len(c) for c in cols) if n is None else n
        return [padded(c, n) for c in cols]
    return np.r_[cols, -np.ones(n - len(cols), int)].astype(int)


def gather_matrix(cols: list[np.ndarray], n_loc: int, n: int) -> sp.csc_matrix:
    """``G`` with ``G q`` the local coordinates of every cell, stacked (``n_loc`` a cell; ``-1``
    a padding)."""
    r, c = [], []
    for j, cc in enumerate(cols):
        at = np.flatnonzero(cc >= 0)
        r += list(j * n_loc + at)
        c += list(cc[at])
    return sp.csc_matrix((np.ones(len(r)), (r, c)), shape=(n_loc * len(cols), n))


def local_rows(mat: np.ndarray, rows: np.ndarray, cols: np.ndarray, n_loc: int) -> np.ndarray:
    """``mat[rows]`` on a cell's local coordinates ``cols`` (``-1`` a padding; the first
    ``n_loc`` of them), flattened column by column: a cell's data for a generic cell function."""
    out = np.zeros((len(rows), n_loc))
    at = np.flatnonzero(cols[:n_loc] >= 0)
    out[:, at] = mat[np.ix_(rows, cols[at])]
    return out.ravel(order="F")


def run_shift(runs) -> sp.csc_matrix:
    """``(S v)_j = v_{j-1}`` within each run of ``runs`` (their lengths, one after the other),
    0 at a run's start: the step of a running sum that starts again with each beam."""
    n = int(sum(runs))
    S = sp.eye(n, k=-1, format="lil")
    for start in np.cumsum(runs)[:-1]:
        S[int(start), int(start) - 1] = 0
    return S.tocsc()
