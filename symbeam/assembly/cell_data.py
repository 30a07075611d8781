"""The cells of a structure's beams as the data of one generic cell (:mod:`symbeam.assembly.compact`):
each cell's points, weights and shape functions on its local coordinates, and the gathers
between the structure's coordinates and the cells'.

The cells of all beams are columns side by side, beam after beam; a beam's local coordinates
are padded to the widest cell of any beam, so that one cell function serves every beam of one
basis kind and model. In 3-D a cell's flapwise coordinates are its transverse ones' pattern in
the beam's ``C`` (a third gather).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp

from ..bases.base import ShapeBasis, sparse_dm
from ..bases.strains import quadratic_stiffness
from ..model.energies import quadrature
from .gathers import gather_matrix, local_dofs, local_rows, padded


@dataclasses.dataclass
class BeamCells:
    """One beam's cells: its quadrature by cell and the strains in its cells (``sc``, or ``None``)."""

    basis: ShapeBasis
    quad: object
    n_cells: int
    npc: int
    ns: int
    pts: list
    tot_subs: list
    part_subs: list
    slope: np.ndarray
    total: sp.csr_matrix
    partial: sp.csr_matrix
    sc: object
    kin1: list
    kin2: list

    @classmethod
    def of(cls, basis: ShapeBasis, coupling: str) -> "BeamCells":
        with_wc = coupling == "full"
        quad = quadrature(basis, with_wc)
        fs = quad.foreshortening
        n_cells = len(basis.breakpoints) - 1
        npc = len(quad.x) // n_cells
        # through scipy.sparse: a DM converted entry by entry to numpy takes seconds on a fine mesh
        slope = fs.slope.sparse().toarray()
        total, partial = (sp.csr_matrix(m.sparse()) for m in (fs.total, fs.partial))
        for m in (total, partial):
            m.eliminate_zeros()                  # the entries a dense matrix would show
        pts = [np.arange(j * npc, (j + 1) * npc) for j in range(n_cells)]
        tot_subs = [total[j].indices for j in range(n_cells)]
        part_subs = [np.concatenate([partial[k].indices for k in r]) for r in pts]
        # the strains in the cells (a basis's StrainCells: the linear ones their quadratic part, when
        # that is the basis's stiffness), or one expression of all coordinates
        sc = basis.strain_cells()
        if sc is not None and coupling != "exact" and not linear_strains_match(basis, sc):
            sc = None
        phi1, phi2 = basis.axial(quad.x), basis.transverse(quad.x)
        kin1 = local_dofs([phi1], [[r] for r in pts])
        kin2 = local_dofs([phi2, slope, slope], [[r, t, s] for r, t, s in zip(pts, tot_subs, part_subs)])
        return cls(basis, quad, n_cells, npc, total[0].nnz, pts, tot_subs, part_subs, slope, total, partial, sc,
                   kin1, kin2)


@dataclasses.dataclass
class CellLayout:
    """The cells of all beams as one generic cell's columns: ``ka``, ``kb`` local coordinates of
    the kinetic energy, ``la``, ``lb`` in all (the strains may see more), the data stacked
    (``data``: points, weights, functions, foreshortening rules; ``strain_data``), and the
    gathers ``G1``, ``G2`` from ``y = q[1:]`` to the stacked local axial and transverse
    coordinates (``G3``, in 3-D, to the flapwise ones; ``None`` in the plane)."""

    n_cells: int
    runs: tuple
    npc: int
    ns: int
    ka: int
    kb: int
    la: int
    lb: int
    data: list
    strain_data: list
    G1: object
    G2: object
    sc: object
    beams: list
    G3: object = None

    def local(self, G, v, m):
        """``G v`` as a matrix of ``m`` rows, a column a cell."""
        import casadi as ca
        return ca.reshape(ca.mtimes(G, v), m, self.n_cells)

    def fields(self, v) -> list:
        """``v`` (``q[1:]`` or its rates) on the cells' local coordinates, field by field: axial,
        transverse and, in 3-D, flapwise."""
        gathers = [(self.G1, self.la), (self.G2, self.lb)] + ([(self.G3, self.lb)] if self.G3 is not None else [])
        return [self.local(G, v, m) for G, m in gathers]

    def kinetic_parameters(self, beam) -> tuple:
        """A beam's parameters of the cells' kinetic energy: ``(rho S, a)``, and in 3-D the cosine
        and sine of its precone."""
        import casadi as ca
        cone = (ca.cos(beam.precone), ca.sin(beam.precone)) if self.G3 is not None else ()
        return (beam.mass_per_length, beam.hub_radius) + cone


def cell_layout(mounts, coupling: str, dims: int = 2) -> CellLayout:
    """The :class:`CellLayout` of the beams of ``mounts`` (one basis kind, one ``coupling``) of a
    structure in ``dims`` dimensions."""
    with_wc = coupling == "full"
    beams = [BeamCells.of(m.basis, coupling) for m in mounts]
    first = beams[0]
    if any(b.npc != first.npc or b.ns != first.ns or (b.sc is None) != (first.sc is None) for b in beams):
        raise ValueError("beams whose cells differ (their bases are not of one kind) cannot share a cell function")
    ka = max(len(c) for b in beams for c in b.kin1)
    kb = max(len(c) for b in beams for c in b.kin2)
    cols = []
    for b in beams:
        kin1, kin2 = padded(b.kin1, ka), padded(b.kin2, kb)
        if b.sc is not None:
            Ma, Mb = ([m.toarray() for m in ms] for ms in (b.sc.axial, b.sc.transverse))
            kin1 = local_dofs(Ma, [[t] * len(Ma) for t in b.sc.rows], kin1)
            kin2 = local_dofs(Mb, [[t] * len(Mb) for t in b.sc.rows], kin2)
        cols.append((kin1, kin2))
    la = max(len(c) for c1, _ in cols for c in c1)
    lb = max(len(c) for _, c2 in cols for c in c2)
    cols = [(padded(c1, la), padded(c2, lb)) for c1, c2 in cols]
    data, strain_data = [], []
    for b, (c1, c2) in zip(beams, cols):
        phi1, phi2 = b.basis.axial(b.quad.x), b.basis.transverse(b.quad.x)
        d = [np.stack([b.quad.x[r] for r in b.pts], 1), np.stack([b.quad.w[r] for r in b.pts], 1),
             np.stack([local_rows(phi1, r, c, ka) for r, c in zip(b.pts, c1)], 1),
             np.stack([local_rows(phi2, r, c, kb) for r, c in zip(b.pts, c2)], 1)]
        if with_wc:
            d += [np.stack([local_rows(b.slope, s, c, kb) for s, c in zip(b.part_subs, c2)], 1),
                  np.stack([np.concatenate([b.partial[k].data for k in r]) for r in b.pts], 1),
                  np.stack([local_rows(b.slope, s, c, kb) for s, c in zip(b.tot_subs, c2)], 1),
                  np.stack([b.total[j].data for j in range(b.n_cells)], 1)]
        data.append(d)
        if b.sc is not None:
            Ma, Mb = ([m.toarray() for m in ms] for ms in (b.sc.axial, b.sc.transverse))
            strain_data.append([b.sc.data] + [np.stack([local_rows(m, r, c, n) for r, c in zip(b.sc.rows, cs)], 1)
                                              for ms, cs, n in ((Ma, c1, la), (Mb, c2, lb)) for m in ms])
    # the gathers on y = q[1:]: beam k's axial coordinates after the beams before it, then its
    # transverse (and, in 3-D, its flapwise)
    offsets, at = [], 0
    for m in mounts:
        offsets.append((at, at + m.basis.n_axial, at + m.n))
        at += m.n + (m.basis.n_transverse if dims == 3 else 0)
    shift = lambda c, o: np.where(c >= 0, c + o, -1)
    cells1 = [shift(c, o[0]) for (c1, _), o in zip(cols, offsets) for c in c1]
    cells2 = [shift(c, o[1]) for (_, c2), o in zip(cols, offsets) for c in c2]
    cells3 = [shift(c, o[2]) for (_, c2), o in zip(cols, offsets) for c in c2] if dims == 3 else None
    stack = lambda parts: [np.hstack(rows) for rows in zip(*parts)]
    return CellLayout(n_cells=sum(b.n_cells for b in beams), runs=tuple(b.n_cells for b in beams), npc=first.npc,
                      ns=first.ns, ka=ka, kb=kb, la=la, lb=lb, data=stack(data),
                      strain_data=stack(strain_data) if strain_data else [],
                      G1=sparse_dm(gather_matrix(cells1, la, at)), G2=sparse_dm(gather_matrix(cells2, lb, at)),
                      sc=first.sc, beams=beams,
                      G3=sparse_dm(gather_matrix(cells3, lb, at)) if cells3 is not None else None)


def alike(mounts) -> bool:
    """Whether the beams of ``mounts`` can share one cell function: one model, one basis kind."""
    first = mounts[0]
    if len(mounts) == 1:
        return True
    cells = (first.basis.strain_cells() is None)
    return all(m.coupling == first.coupling and type(m.basis) is type(first.basis)
               and m.basis.degree == first.basis.degree and (m.basis.strain_cells() is None) == cells
               for m in mounts[1:])


def linear_strains_match(basis: ShapeBasis, sc) -> bool:
    """Whether the quadratic part of ``sc`` is the basis's axial and bending stiffness."""
    K1, K2 = (np.asarray(k) for k in (basis.axial_stiffness(1.0), basis.bending_stiffness(1.0)))
    want = [sp.block_diag([K1, np.zeros_like(K2)]), sp.block_diag([np.zeros_like(K1), K2])]
    got = quadratic_stiffness(sc)
    return all(abs(g - w).max() <= 1e-9 * abs(w).max() for g, w in zip(got, want))
