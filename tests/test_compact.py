"""Equations assembled from cells are the flat derivation's, with its sparse Jacobian."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from symbeam import Beam, HermiteFEM, HubBeamModel, SineTorque, SpinUp
from symbeam.bases import make_basis
from symbeam.model.structure import Mount, Structure
from symbeam.assembly.cell_data import linear_strains_match
from symbeam.assembly.compact import compact_equations
from symbeam.assembly.dae import system


WU_HAUG = Beam.named("wu-haug")


def _rel(a, b) -> float:
    a, b = ca.densify(ca.DM(a)).full(), ca.densify(ca.DM(b)).full()
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)) if b.size else 0.0


@pytest.mark.parametrize("basis,size,coupling", [("nspim", 6, "full"), ("fem", 3, "full"), ("amm", 3, "full"),
                                                 ("nspim", 6, "exact"), ("fem", 3, "exact"), ("amm", 3, "exact"),
                                                 ("amm", 3, "zero"), ("nspim", 6, "zero"), ("fem", 4, "zero"), ("fem", 4, "full")])
def test_cells_give_the_lagrange_equations_of_the_whole_beam(basis, size, coupling):
    """Residual (or the equations in running sums) and readout channels at random states, the
    cells' against the derivation on the whole kinetic energy (NS-PIM's and FEM's strains in
    the cells, AMM's one expression)."""
    _compare(HubBeamModel.build(basis, size, coupling=coupling), coupling)


class _StifferFEM(HermiteFEM):
    """A basis whose bending energy is not that of its points' strains (twice the stiffness)."""

    def bending_stiffness(self, EI: float = 1.0):
        return 2 * super().bending_stiffness(EI)


@pytest.mark.parametrize("coupling", ["full", "zero"])
def test_linear_strains_stay_products_where_the_cells_strains_are_not_the_stiffness(coupling):
    """The cells stand for the linear strain energy only when their strains' quadratic part is
    the basis's stiffness: a basis with another bending energy keeps the products (and the
    same equations as the flat derivation)."""
    basis = _StifferFEM(4, 1.0)
    assert not linear_strains_match(basis, basis.strain_cells())
    assert linear_strains_match(HermiteFEM(4, 1.0), HermiteFEM(4, 1.0).strain_cells())
    _compare(HubBeamModel(Beam.named("unit"), basis, coupling), coupling)


def _compare(model, coupling, p=None):
    ce = compact_equations(model.structure, model.layout)
    eq = model.equations
    p = model.parameter_values * np.r_[1.3, 0.8, 1.1, 0.9, 1.5, 1.0] + np.r_[0, 0, 0, 0, 0, 0.3] if p is None else p
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.normal(0, 0.05, model.n) for _ in range(3))
    if ce.chained is not None:
        m = eq.chained.size1_in("c")
        args = (q, qd, qdd, *(rng.normal(0, 0.01, m) for _ in range(4)), 0.3, p)
        assert max(_rel(a, b) for a, b in zip(ce.chained(*args), eq.chained(*args))) < 1e-13
    else:
        assert _rel(ce.residual(q, qd, qdd, 0.3, p), eq.residual(q, qd, qdd, 0.3, p)) < 1e-13
    assert max(_rel(a, b) for a, b in zip(ce.outputs(q, qd, p), model.output_function(q, qd, p))) < 1e-13
    return p


@pytest.mark.parametrize("coupling", ["exact", "full", "zero"])
@pytest.mark.parametrize("basis,size", [("nspim", 11), ("fem", 4), ("amm", 2)])
@pytest.mark.parametrize("drive", [SpinUp(4.0, 15.0), SineTorque(10.0, 10.0)], ids=["spinup", "torque"])
def test_the_assembled_jacobian_is_the_flat_one(basis, size, drive, coupling):
    """The Jacobian assembled from the cells' Jacobians equals AD of the flat DAE, on the same
    sparsity (the banded Newton matrix of the running sums), and so does the DAE, with its
    algebraic variables in the same order (the compiled library's layout is the VM's)."""
    _compare_systems(HubBeamModel.build(basis, size, coupling=coupling), drive)


#: every term on: a payload with its inertia and offset, both dampings, gravity turned off -Y
LOADED = WU_HAUG.replace(tip_mass=2.0, tip_inertia=0.3, tip_offset=0.4, axial_damping=1e3, bending_damping=5.0,
                         gravity=9.81, gravity_angle=0.3)


@pytest.mark.parametrize("basis,sizes,coupling", [("nspim", (6, 7), "exact"), ("fem", (4, 5), "full"),
                                                  ("amm", (3, 2), "zero"), ("fem", (4,), "exact"),
                                                  ("nspim", (6,), "full")])
def test_the_cells_carry_tip_bodies_damping_gravity_and_several_beams(basis, sizes, coupling):
    """With a tip body, damping and gravity, and with a second beam of its own size, parameters
    and mount angle (its cells beside the first's, one cell function): the residual (or the
    running-sum equations), the readout channels, the power the damping takes, the DAE and its
    assembled Jacobian equal the flat derivation's to round-off."""
    mounts = [Mount(LOADED, make_basis(basis, sizes[0], 8.0), coupling)]
    if len(sizes) > 1:
        mounts.append(Mount(LOADED.replace(E=5e10, tip_mass=0.5, hub_radius=0.3, bending_damping=2.0),
                            make_basis(basis, sizes[1], 8.0), coupling, 2.0))
    model = HubBeamModel.of(Structure(tuple(mounts), hub_inertia=3.0))
    p = _compare(model, coupling, model.parameter_values * np.random.default_rng(1).uniform(0.8, 1.2, len(model.parameter_values)))
    rng = np.random.default_rng(2)
    ce = compact_equations(model.structure, model.layout)
    q, qd = rng.normal(0, 0.05, model.n), rng.normal(0, 0.05, model.n)
    assert _rel(ce.dissipation(q, qd, p), model.dissipation_function(q, qd, p)) < 1e-13
    for drive in (SpinUp(4.0, 15.0), SineTorque(10.0, 10.0)):
        _compare_systems(model, drive)


def _compare_systems(model, drive):
    flat, cells = system(model, drive), system(model, drive, compact=True)
    assert cells.jacobian is not None and np.array_equal(flat.z_order, cells.z_order)
    f, g = flat.function(), cells.function()
    rng = np.random.default_rng(6)
    args = [1.7, rng.normal(0, 1e-2, flat.n_x), rng.normal(0, 1.0, flat.n_z), flat.parameters(model, drive)]
    for a, b in zip(g(*args, []), f(*args, [])):
        assert _rel(a, b) < 1e-13
    d = flat.dae
    y = ca.vertcat(d["t"], d["x"], d["z"], d["p"])
    J_flat = ca.Function("J", [d["t"], d["x"], d["z"], d["p"]], [ca.jacobian(ca.vertcat(d["ode"], d["alg"]), y)])
    alg = dict(zip(g.name_out(), g(*args, [])))["alg"]      # the nominal equations, as jac_dae takes them
    blocks = cells.jacobian(*args, alg)
    a, b = ca.vertcat(ca.horzcat(*blocks[:4]), ca.horzcat(*blocks[4:])), J_flat(*args)
    assert _rel(a, b) < 1e-12
    nnz_flat = ca.jacobian_sparsity(d["alg"], ca.vertcat(d["x"], d["z"])).nnz()
    cols = slice(1, 1 + flat.n_x + flat.n_z)
    assert a[flat.n_x:, cols].nnz() <= 1.2 * nnz_flat
