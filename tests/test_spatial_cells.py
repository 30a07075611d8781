"""The 3-D equations assembled from cells are the flat derivation's: flapwise field, precone, a tip
body turning with the end tangent, damping, gravity along the hub axis, several beams."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from test_compact import _compare, _rel
from symbeam import Beam, HubBeamModel, SineTorque, SpinUp
from symbeam.assembly.compact import compact_equations
from symbeam.assembly.dae import compactable, system, uses_cells
from symbeam.bases import make_basis
from symbeam.model.structure import COUPLINGS, Mount, Structure

#: every term on, out of the plane too: a payload with its inertia and offset, both dampings,
#: gravity turned off -Y and along the hub axis, a precone
LOADED = Beam.named("wu-haug").replace(tip_mass=2.0, tip_inertia=0.3, tip_offset=0.4, axial_damping=1e3,
                                       bending_damping=5.0, gravity=9.81, gravity_angle=0.3, gravity_z=-4.0,
                                       precone=0.15)
DRIVES = (SpinUp(4.0, 15.0), SineTorque(10.0, 10.0))


def _model(basis: str, sizes, coupling: str, dims: int = 3, bc="cantilever") -> HubBeamModel:
    """One loaded beam, or a second of its own size, parameters, precone and mount angle."""
    mounts = [Mount(LOADED if dims == 3 else LOADED.replace(gravity_z=0.0, precone=0.0),
                    make_basis(basis, sizes[0], 8.0, bc), coupling)]
    if len(sizes) > 1:
        mounts.append(Mount(LOADED.replace(E=5e10, tip_mass=0.5, hub_radius=0.3, bending_damping=2.0, precone=-0.2),
                            make_basis(basis, sizes[1], 8.0), coupling, 2.0))
    return HubBeamModel.of(Structure(tuple(mounts), hub_inertia=3.0, dims=dims))


def _states(model, seed: int = 5):
    rng = np.random.default_rng(seed)
    p = model.parameter_values * rng.uniform(0.8, 1.2, len(model.parameter_values))
    return rng, p, (rng.normal(0, 0.05, model.n) for _ in range(3))


def _compare_equations(model) -> None:
    """The residual (or the equations in running sums), every readout channel and the power the
    damping takes, at a random state, the cells' against the flat derivation's (the planar
    comparison of tests/test_compact.py, and the channels' names and the dissipation)."""
    _, p, (q, qd, _) = _states(model)
    _compare(model, model.coupling, p)
    ce = compact_equations(model.structure, model.layout)
    assert ce.outputs.name_out() == model.output_function.name_out()
    assert _rel(ce.dissipation(q, qd, p), model.dissipation_function(q, qd, p)) < 1e-13


def _compare_systems(model, drive) -> None:
    """The DAE ``(t, x, z, p) -> (ode, alg)`` built from cells, its algebraic variables in the same
    order as the flat one's, its readout and its assembled Jacobian, against the flat DAE's."""
    flat, cells = system(model, drive), system(model, drive, compact=True)
    assert cells.jacobian is not None and np.array_equal(flat.z_order, cells.z_order)
    assert cells.channels == flat.channels
    rng = np.random.default_rng(6)
    args = [1.7, rng.normal(0, 1e-2, flat.n_x), rng.normal(0, 1.0, flat.n_z), flat.parameters(model, drive)]
    f, g = flat.function(), cells.function()
    for a, b in zip(g(*args, []), f(*args, [])):
        assert _rel(a, b) < 1e-12
    for a, b in zip(cells.readout(*args), flat.readout(*args)):
        assert _rel(a, b) < 1e-12
    d = flat.dae
    y = ca.vertcat(d["t"], d["x"], d["z"], d["p"])
    J_flat = ca.Function("J", [d["t"], d["x"], d["z"], d["p"]], [ca.jacobian(ca.vertcat(d["ode"], d["alg"]), y)])
    alg = dict(zip(g.name_out(), g(*args, [])))["alg"]
    blocks = cells.jacobian(*args, alg)
    J = ca.vertcat(ca.horzcat(*blocks[:4]), ca.horzcat(*blocks[4:]))
    assert _rel(J, J_flat(*args)) < 1e-12
    # the Newton matrix as sparse as the flat one's (the cells' patterns, not a dense block)
    nnz_flat = ca.jacobian_sparsity(d["alg"], ca.vertcat(d["x"], d["z"])).nnz()
    assert J[flat.n_x:, 1:1 + flat.n_x + flat.n_z].nnz() <= 1.2 * nnz_flat


@pytest.mark.parametrize("basis,size,coupling,bc", [
    ("nspim", 6, "exact", "cantilever"), ("nspim", 6, "full", "cantilever"), ("fem", 3, "exact", "cantilever"),
    ("fem", 3, "full", "cantilever"), ("fem", 3, "zero", "cantilever"), ("amm", 2, "exact", "cantilever"),
    ("nspim", 6, "exact", ("clamped", "sliding"))])
def test_the_cells_give_the_3d_lagrange_equations(basis, size, coupling, bc):
    """NS-PIM's turning vectors (at an end that fixes the slope, the last cell's turn at its right
    node too) and FEM's point strains in the cells (AMM's one expression), the flapwise
    foreshortening in the running sums, a preconed tip body, both dampings, gravity."""
    _compare_equations(_model(basis, (size,), coupling, bc=bc))


@pytest.mark.parametrize("basis,sizes,coupling", [("nspim", (6,), "exact"), ("fem", (4,), "exact"), ("fem", (3,), "full"),
                                                  ("nspim", (5, 6), "exact"), ("fem", (4, 5), "full")])
def test_the_3d_dae_from_cells_is_the_flat_one(basis, sizes, coupling):
    """Under a prescribed spin-up and a sine torque: residual, readout (``tip_uz``, ``tip_vz``,
    ``beams``) and Jacobian; two beams at different mount angles and precones share the cell."""
    model = _model(basis, sizes, coupling)
    if len(sizes) > 1:
        _compare_equations(model)
    for drive in DRIVES:
        _compare_systems(model, drive)


def test_3d_models_take_the_cells_wherever_planar_ones_do():
    """``first-order`` (its truncation is of the whole kinetic energy) stays flat in both; a
    compiled run takes the cells for the others."""
    for coupling in COUPLINGS:
        planar, spatial = (_model("nspim", (4,), coupling, dims) for dims in (2, 3))
        assert compactable(spatial) == compactable(planar) == (coupling != "first-order")
        assert uses_cells(spatial, purpose="run") == uses_cells(planar, purpose="run")
        assert not uses_cells(spatial) and uses_cells(spatial, purpose="sources") == (coupling != "first-order")
