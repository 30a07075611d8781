"""How the modes of a 3-D model fall into families: the fields solved apart where nothing couples
them, and each mode scaled by the field that holds it (used by :mod:`~symbeam.analysis.modal.eigen`)."""

from __future__ import annotations

import numpy as np

#: Share of the kinetic energy in the transverse field above which a mode is "bending".
BENDING_SHARE = 0.5



def decoupled(lin, fields: list[np.ndarray]) -> list[np.ndarray]:
    """The coordinates in blocks, the flapwise (and the twist's) apart from the rest where no
    matrix couples them (an isotropic beam without precone or gravity along the hub axis:
    ``u3 -> -u3`` is a symmetry), the coupled ones together. Solved apart, the families cannot mix
    where their frequencies meet (at rest a lag and a flap mode of equal frequency would come
    out in any combination)."""
    groups = [np.setdiff1d(np.arange(len(lin.M)), np.concatenate(fields))] + list(fields)
    scale = {id(A): max(np.abs(A).max(), 1e-300) for A in (lin.M, lin.G, lin.K)}
    coupled = lambda a, b: max(np.abs(A[np.ix_(a, b)]).max(initial=0.0) / scale[id(A)]
                               for A in (lin.M, lin.G, lin.K)) >= 1e-13
    merged = True
    while merged:
        merged = False
        for i in range(len(groups)):
            for j in range(i + 1, len(groups)):
                if coupled(groups[i], groups[j]):
                    groups[i] = np.sort(np.r_[groups[i], groups.pop(j)])
                    merged = True
                    break
            if merged:
                break
    return groups


def normalise(mounts, blocks, phi: np.ndarray, share: np.ndarray, flap_blocks=(), twist_blocks=(),
               twist_share=None) -> np.ndarray:
    """Each mode divided by its larger field's value where that is largest on any beam (the
    transverse fields: lag and flap together; the twist for a mode mostly of torsion)."""
    fields = []
    for k, (m, (ia, ib)) in enumerate(zip(mounts, blocks)):
        x = np.linspace(0.0, m.basis.length, 401)
        transverse = [m.basis.transverse(x) @ phi[ib]] + ([m.basis.transverse(x) @ phi[flap_blocks[k]]]
                                                           if flap_blocks else [])
        twist = m.basis.twist_sparse(x) @ phi[twist_blocks[k]] if twist_blocks else np.zeros((len(x), phi.shape[1]))
        fields.append((m.basis.axial(x) @ phi[ia], np.vstack(transverse), twist))
    w1, w2, wt = (np.vstack([f[k] for f in fields]) for k in (0, 1, 2))
    out = phi.copy()
    for j in range(phi.shape[1]):
        w = w2[:, j] if share[j] >= BENDING_SHARE else w1[:, j]
        if twist_share is not None and twist_share[j] >= max(share[j], 1 - share[j] - twist_share[j]):
            w = wt[:, j]
        k = int(np.argmax(np.abs(w)))
        if abs(w[k]) > 0:
            out[:, j] = phi[:, j] / w[k]
    return out
