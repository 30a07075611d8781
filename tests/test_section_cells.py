"""The equations of the section's frame assembled from cells are the whole expression's: the twist
as a fourth field, its kinetic energy, NS-PIM's node frames and the point strains of FEM in the
cells (AMM's one expression), their damping, the tip body's spin, gravity, precone, pitch and
pretwist, several beams; at large deformation (slopes and twist about 0.5)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from test_compact import _rel
from symbeam import Beam, HubBeamModel, SineTorque, SpinUp, simulate
from symbeam.assembly.compact import compact_equations
from symbeam.assembly.dae import compactable, system, uses_cells
from symbeam.bases import make_basis
from symbeam.codegen.compiler import find_compiler
from symbeam.model.structure import Mount, Structure

#: a pitched, pretwisted blade section with every term: a payload spinning about the end tangent
#: (``J_t1``), both dampings, gravity off -Y and along the hub axis, a precone
BLADE = Beam.named("wu-haug").replace(I_flap=3e-9, J=1e-8, G=26e9, I_p=5e-9, pitch=0.3, pretwist=0.05,
                                      tip_mass=2.0, tip_inertia=0.3, tip_offset=0.4, tip_polar_inertia=0.02,
                                      axial_damping=1e3, bending_damping=5.0, gravity=9.81, gravity_angle=0.3,
                                      gravity_z=-4.0, precone=0.15)
#: the size of each basis, and the amplitudes of its coordinates that give slopes and twist of about
#: 0.5 (displacements, twist)
SIZES = {"nspim": 6, "fem": 4, "amm": 2}
AMPLITUDE = {"nspim": (0.5, 0.6), "fem": (0.5, 0.6), "amm": (1.5, 0.3)}


def _model(basis: str, sizes=None, bc="cantilever", coupling="exact", beam=BLADE) -> HubBeamModel:
    """One blade, or a second of its own size, parameters, precone and mount angle."""
    sizes = sizes or (SIZES[basis],)
    mounts = [Mount(beam, make_basis(basis, sizes[0], 8.0, bc), coupling)]
    if len(sizes) > 1:
        mounts.append(Mount(BLADE.replace(E=5e10, G=20e9, pitch=-0.2, pretwist=-0.03, tip_mass=0.5, hub_radius=0.3,
                                          bending_damping=2.0, precone=-0.2),
                            make_basis(basis, sizes[1], 8.0), coupling, 2.0))
    return HubBeamModel.of(Structure(tuple(mounts), hub_inertia=3.0, dims=3))


def _large(model, rng, basis: str, n: int = 0):
    """Parameters within 20 % and coordinates (then ``n`` other states) of slopes and twist about
    0.5, their rates and accelerations of the same numbers."""
    p = model.parameter_values * rng.uniform(0.8, 1.2, len(model.parameter_values))
    scale = np.full(model.n, AMPLITUDE[basis][0])
    scale[1 + np.concatenate(model.twist_blocks)] = AMPLITUDE[basis][1]
    return p, [rng.normal(0, 1, model.n) * scale for _ in range(3)] + [rng.normal(0, 0.5, n)]


@pytest.mark.parametrize("basis,sizes,bc", [("nspim", None, "cantilever"), ("fem", None, "cantilever"),
                                            ("amm", None, "cantilever"), ("nspim", None, ("clamped", "sliding")),
                                            ("nspim", (5, 6), "cantilever"), ("fem", (4, 5), "cantilever")])
def test_the_cells_give_the_section_equations(basis, sizes, bc):
    """The residual, every readout channel (``tip_phi``, ``tip_phi_rate``, ``beams``) and the power
    the damping takes, at random states of large deformation."""
    model = _model(basis, sizes, bc)
    assert compactable(model)
    ce = compact_equations(model.structure, model.layout)
    assert ce.outputs.name_out() == model.output_function.name_out()
    assert {"tip_phi", "tip_phi_rate"} <= set(ce.outputs.name_out())
    rng = np.random.default_rng(5)
    for _ in range(3):
        p, (q, qd, qdd, _) = _large(model, rng, basis)
        assert _rel(ce.residual(q, qd, qdd, 0.3, p), model.equations.residual(q, qd, qdd, 0.3, p)) < 1e-10
        for a, b in zip(ce.outputs(q, qd, p), model.output_function(q, qd, p)):
            assert _rel(a, b) < 1e-10
        assert _rel(ce.dissipation(q, qd, p), model.dissipation_function(q, qd, p)) < 1e-10


@pytest.mark.parametrize("basis,sizes", [("nspim", None), ("fem", None), ("amm", None), ("nspim", (5, 6))])
def test_the_section_dae_from_cells_is_the_flat_one(basis, sizes):
    """Under a prescribed spin-up and a sine torque: the DAE, its readout and its assembled
    Jacobian (as sparse as the flat one's), the algebraic variables in the same order."""
    model = _model(basis, sizes)
    rng = np.random.default_rng(6)
    for drive in (SpinUp(4.0, 15.0), SineTorque(10.0, 10.0)):
        flat, cells = system(model, drive), system(model, drive, compact=True)
        assert cells.jacobian is not None and np.array_equal(flat.z_order, cells.z_order)
        assert cells.channels == flat.channels
        _, (q, qd, _, rest) = _large(model, rng, basis, flat.n_x - 2 * model.n + (drive.kind == "prescribed"))
        x = np.r_[q, qd[drive.kind == "prescribed":], rest]         # with the energy dissipated and the work
        args = [1.7, x, rng.normal(0, 1.0, flat.n_z), flat.parameters(model, drive)]
        pairs = list(zip(cells.function()(*args, []), flat.function()(*args, [])))
        pairs += list(zip(cells.readout(*args), flat.readout(*args))) + [_jacobians(flat, cells, args)]
        assert max(_rel(a, b) for a, b in pairs) < 1e-10
        newton = ca.jacobian_sparsity(flat.dae["alg"], ca.vertcat(flat.dae["x"], flat.dae["z"]))
        assert pairs[-1][0][flat.n_x:, 1:1 + flat.n_x + flat.n_z].nnz() <= 1.2 * newton.nnz()


def _jacobians(flat, cells, args) -> tuple:
    """``d(ode, alg)/d(t, x, z, p)`` at ``args``: assembled from the cells' Jacobians, and by AD of
    the flat DAE."""
    dae = flat.dae
    ins = [dae[k] for k in ("t", "x", "z", "p")]
    by_ad = ca.Function("by_ad", ins, [ca.jacobian(ca.vertcat(dae["ode"], dae["alg"]), ca.vertcat(*ins))])
    closed = cells.function()
    blocks = cells.jacobian(*args, dict(zip(closed.name_out(), closed(*args, [])))["alg"])
    return ca.blockcat([blocks[:4], blocks[4:]]), by_ad(*args)


def test_the_exact_section_takes_the_cells_and_the_first_order_one_stays_flat():
    """A compiled run and the sources take the cells for the exact model with the section's frame;
    ``first-order`` (its kinetic energy truncated as a whole) stays one expression."""
    exact, first = _model("nspim"), _model("nspim", coupling="first-order", beam=BLADE.replace(pretwist=0.0))
    assert uses_cells(exact, purpose="run") and uses_cells(exact, purpose="sources") and not uses_cells(exact)
    assert not compactable(first) and not uses_cells(first, purpose="sources")


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_a_compiled_run_of_the_cells_is_the_whole_expressions_run():
    """The spin-up compiled from the cells against IDAS on the whole expression on the virtual
    machine: under IDAS too the same run to the relative tolerance; the compiled run's default
    integrator (Radau IIA) within the integrators' errors (``rtol = 1e-6`` a step)."""
    model = _model("nspim", (5,), beam=BLADE.replace(gravity=0.0, gravity_z=0.0))
    vm = simulate(model, SpinUp(4.0, 15.0), t_end=2.0, progress=False)
    idas = simulate(model, SpinUp(4.0, 15.0), t_end=2.0, progress=False, compiled=True, solver="idas")
    radau = simulate(model, SpinUp(4.0, 15.0), t_end=2.0, progress=False, compiled=True)
    assert not vm.meta["compiled"] and vm.meta["solver"] == "idas" and radau.meta["solver"] == "radau"
    for channel in ("tip_ux", "tip_uy", "tip_uz", "tip_phi", "tip_phi_rate"):
        scale = np.abs(vm[channel]).max()
        assert np.abs(idas[channel] - vm[channel]).max() < 1e-6 * scale, channel
        assert np.abs(radau[channel] - vm[channel]).max() < 1e-3 * scale, channel
