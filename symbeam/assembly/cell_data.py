"""The cells of a structure's beams as the data of one generic cell (:mod:`symbeam.assembly.compact`):
each cell's points, weights and shape functions on its local coordinates, and the gathers
between the structure's coordinates and the cells'.

The cells of all beams are columns side by side, beam after beam; a beam's local coordinates
are padded to the widest cell of any beam, so that one cell function serves every beam of one
basis kind and model. In 3-D a cell's flapwise coordinates are its transverse ones' pattern in
the beam's ``C`` (a third gather); with the section's frame its twist coordinates, those of the
twist functions, are a fourth field (:mod:`symbeam.assembly.section_cells`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp

from ..bases.base import ShapeBasis, sparse_dm
from ..bases.strains import quadratic_stiffness
from ..model.energies import quadrature
from .gathers import gather_matrix, local_dofs, local_rows, padded
from .section_cells import SectionCells, section_cells


@dataclasses.dataclass
class BeamCells:
    """One beam's cells: its quadrature by cell and the strains in its cells (``sc``, or ``None``);
    with the section's frame (``kin4``, the twist's local coordinates) the kinetic energy's local
    coordinates are those of the functions and their slopes, and ``sc`` the
    :class:`~symbeam.assembly.section_cells.SectionCells`."""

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
    kin4: list | None = None

    @classmethod
    def of(cls, basis: ShapeBasis, coupling: str, sectioned: bool = False) -> "BeamCells":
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
        sc = section_cells(basis) if sectioned else basis.strain_cells()
        if sc is not None and coupling != "exact" and not linear_strains_match(basis, sc):
            sc = None
        d1, d2 = ([f(quad.x, 1)] if sectioned else [] for f in (basis.axial, basis.transverse))
        phi1, phi2 = basis.axial(quad.x), basis.transverse(quad.x)
        kin1 = local_dofs([phi1, *d1], [[r] * (1 + len(d1)) for r in pts])
        kin2 = local_dofs([phi2, slope, slope, *d2],
                          [[r, t, s] + [r] * len(d2) for r, t, s in zip(pts, tot_subs, part_subs)])
        kin4 = local_dofs([basis.twist_sparse(quad.x).toarray()], [[r] for r in pts]) if sectioned else None
        return cls(basis, quad, n_cells, npc, total[0].nnz, pts, tot_subs, part_subs, slope, total, partial, sc,
                   kin1, kin2, kin4)


@dataclasses.dataclass
class CellLayout:
    """The cells of all beams as one generic cell's columns: ``ka``, ``kb`` local coordinates of
    the kinetic energy, ``la``, ``lb`` in all (the strains may see more), the data stacked
    (``data``: points, weights, functions, foreshortening rules; ``strain_data``), and the
    gathers ``G1``, ``G2`` from ``y = q[1:]`` to the stacked local axial and transverse
    coordinates (``G3``, in 3-D, to the flapwise ones; ``None`` in the plane; ``G4`` to the
    twist's, ``kt`` and ``lt`` of them, with the section's frame)."""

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
    kt: int = 0
    lt: int = 0
    G4: object = None

    def local(self, G, v, m):
        """``G v`` as a matrix of ``m`` rows, a column a cell."""
        import casadi as ca
        return ca.reshape(ca.mtimes(G, v), m, self.n_cells)

    def fields(self, v) -> list:
        """``v`` (``q[1:]`` or its rates) on the cells' local coordinates, field by field: axial,
        transverse and, in 3-D, flapwise, then the twist."""
        gathers = [(self.G1, self.la), (self.G2, self.lb)] + ([(self.G3, self.lb)] if self.G3 is not None else []) \
            + ([(self.G4, self.lt)] if self.G4 is not None else [])
        return [self.local(G, v, m) for G, m in gathers]

    def kinetic_parameters(self, beam) -> tuple:
        """A beam's parameters of the cells' kinetic energy: ``(rho S, a)``, and in 3-D the cosine
        and sine of its precone, with the section's frame ``rho I_p``."""
        import casadi as ca
        cone = (ca.cos(beam.precone), ca.sin(beam.precone)) if self.G3 is not None else ()
        spin = (beam.torsional_inertia,) if self.G4 is not None else ()
        return (beam.mass_per_length, beam.hub_radius) + cone + spin

    def stiffness(self, beam) -> tuple:
        """A beam's parameters of the strains in the cells: ``(E S, E I)``, with the section's frame
        ``(E S, G J, E I_flap, E I, theta_p, k_p)``."""
        if self.G4 is None:
            return beam.ES, beam.EI
        return beam.ES, beam.GJ, beam.EI_flap, beam.EI_lag, beam.pitch, beam.pretwist


def cell_layout(mounts, coupling: str, dims: int = 2, sectioned: bool = False) -> CellLayout:
    """The :class:`CellLayout` of the beams of ``mounts`` (one basis kind, one ``coupling``) of a
    structure in ``dims`` dimensions (``sectioned``: with the section's frame)."""
    with_wc = coupling == "full"
    beams = [BeamCells.of(m.basis, coupling, sectioned) for m in mounts]
    first = beams[0]
    if any(b.npc != first.npc or b.ns != first.ns or (b.sc is None) != (first.sc is None) for b in beams):
        raise ValueError("beams whose cells differ (their bases are not of one kind) cannot share a cell function")
    # each field's local coordinates (axial, transverse, the twist): the kinetic energy's, then the strains'
    kinetic = [[b.kin1, b.kin2] + ([b.kin4] if sectioned else []) for b in beams]
    ks = [max(len(c) for kin in kinetic for c in kin[i]) for i in range(len(kinetic[0]))]
    cols = []
    for b, kin in zip(beams, kinetic):
        own = [padded(c, k) for c, k in zip(kin, ks)]
        if b.sc is not None:
            own = [local_dofs(ms, [[t] * len(ms) for t in rows], c) for (ms, rows), c in zip(_strain_rows(b.sc), own)]
        cols.append(own)
    ls = [max(len(c) for own in cols for c in own[i]) for i in range(len(ks))]
    cols = [[padded(c, n) for c, n in zip(own, ls)] for own in cols]
    (ka, kb), (la, lb) = ks[:2], ls[:2]
    data, strain_data = [], []
    for b, own in zip(beams, cols):
        c1, c2 = own[:2]
        at_points = lambda f, cs, k: np.stack([local_rows(f, r, c, k) for r, c in zip(b.pts, cs)], 1)
        d = [np.stack([b.quad.x[r] for r in b.pts], 1), np.stack([b.quad.w[r] for r in b.pts], 1),
             at_points(b.basis.axial(b.quad.x), c1, ka), at_points(b.basis.transverse(b.quad.x), c2, kb)]
        if with_wc:
            d += [np.stack([local_rows(b.slope, s, c, kb) for s, c in zip(b.part_subs, c2)], 1),
                  np.stack([np.concatenate([b.partial[k].data for k in r]) for r in b.pts], 1),
                  np.stack([local_rows(b.slope, s, c, kb) for s, c in zip(b.tot_subs, c2)], 1),
                  np.stack([b.total[j].data for j in range(b.n_cells)], 1)]
        if sectioned:                   # the slopes of the tangent and the twist at the points
            d += [at_points(b.basis.axial(b.quad.x, 1), c1, ka), at_points(b.basis.transverse(b.quad.x, 1), c2, kb),
                  at_points(b.basis.twist_sparse(b.quad.x).toarray(), own[2], ks[2])]
        data.append(d)
        if b.sc is not None:
            strain_data.append([b.sc.data] + [np.stack([local_rows(m, r, c, n) for r, c in zip(rows, cs)], 1)
                                              for (ms, rows), cs, n in zip(_strain_rows(b.sc), own, ls) for m in ms])
    # the gathers on y = q[1:]: beam k's axial coordinates after the beams before it, then its
    # transverse (and, in 3-D, its flapwise, then its twist)
    offsets, at = [], 0
    for m in mounts:
        offsets.append((at, at + m.basis.n_axial, at + m.n, at + m.n + m.basis.n_transverse))
        at += m.n + (m.basis.n_transverse if dims == 3 else 0) + (m.basis.n_twist if sectioned else 0)
    shift = lambda c, o: np.where(c >= 0, c + o, -1)
    gather = lambda field, at_offset, n: sparse_dm(gather_matrix(
        [shift(c, o[at_offset]) for own, o in zip(cols, offsets) for c in own[field]], n, at))
    stack = lambda parts: [np.hstack(rows) for rows in zip(*parts)]
    return CellLayout(n_cells=sum(b.n_cells for b in beams), runs=tuple(b.n_cells for b in beams), npc=first.npc,
                      ns=first.ns, ka=ka, kb=kb, la=la, lb=lb, data=stack(data),
                      strain_data=stack(strain_data) if strain_data else [],
                      G1=gather(0, 0, la), G2=gather(1, 1, lb), sc=first.sc, beams=beams,
                      G3=gather(1, 2, lb) if dims == 3 else None,
                      **(dict(kt=ks[2], lt=ls[2], G4=gather(2, 3, ls[2])) if sectioned else {}))


def _strain_rows(sc) -> list:
    """The strain matrices of ``sc`` (dense) with the rows each cell sees, field by field: axial,
    transverse and, with the section's frame, the twist."""
    twist = [(sc.twist, sc.twist_rows)] if isinstance(sc, SectionCells) else []
    parts = [(sc.axial, sc.rows), (sc.transverse, sc.rows)] + twist
    return [([m.toarray() for m in ms], rows) for ms, rows in parts]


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
