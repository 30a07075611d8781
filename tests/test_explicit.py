"""The explicit form solved from the implicit form assembled from cells (symbeam.assembly.explicit)."""

from __future__ import annotations

import numpy as np
import pytest

from symbeam import HubBeamModel, SineTorque, SpinUp
from symbeam.codegen.generate import functions
from symbeam.assembly.dae import system

DRIVES = {"spin-up": SpinUp(4.0, 15.0), "torque": SineTorque(10.0, 10.0)}


def _state(sys_dae, rng, scale=2e-2):
    """A deformed, moving state: displacements of a few cm, rates of a few cm/s."""
    return rng.normal(0, scale, sys_dae.n_x)


@pytest.mark.parametrize("basis,size,drive,coupling", [
    ("nspim", 6, "spin-up", "exact"), ("fem", 3, "torque", "exact"), ("nspim", 5, "torque", "zero")])
def test_explicit_form_is_the_flat_mass_matrix_solve(basis, size, drive, coupling):
    """F = (q', M^-1 f) from the cells' implicit form against the flat derivation's own mass
    matrix and forcing (an independent LDL solve of the SX mass matrix), in every output."""
    model = HubBeamModel.build(basis, size, coupling=coupling)
    d = DRIVES[drive]
    compact, flat = system(model, d, "explicit", compact=True), system(model, d, "explicit")
    assert compact.jacobian is not None and flat.jacobian is None and compact.cells and not flat.cells
    assert compact.x_names == flat.x_names and np.array_equal(compact.x_scale, flat.x_scale)
    gc, gf = functions(compact), functions(flat)
    rng = np.random.default_rng(3)
    P = compact.parameters(model, d) * rng.uniform(0.7, 1.3, len(compact.p_names))
    for _ in range(3):
        t, x = rng.uniform(0, 12), _state(compact, rng)
        for c, f in zip(gc.dae(t, x, [], P, []), gf.dae(t, x, [], P, [])):
            c, f = np.asarray(c).ravel(), np.asarray(f).ravel()
            if f.size:
                assert np.abs(c - f).max() <= 1e-11 * np.abs(f).max()
        for c, f in zip(gc.helpers[-1](t, x, [], P), gf.helpers[-1](t, x, [], P)):
            c, f = np.asarray(c).ravel(), np.asarray(f).ravel()
            assert np.abs(c - f).max() <= 1e-11 * max(np.abs(f).max(), 1e-30)


@pytest.mark.parametrize("cells", [True, False], ids=["solved-from-cells", "flat"])
@pytest.mark.parametrize("basis,size,drive", [("nspim", 6, "spin-up"), ("fem", 3, "torque")])
def test_explicit_jacobian_against_finite_differences(basis, size, drive, cells):
    """dF/dx, dF/dt and dF/dp from the implicit form's blocks and one factorisation (solved from
    the cells), or from the flat equations by da/dy = -M^-1 dr/dy, against central differences
    of F itself (fourth-order Richardson, step by the variable's size)."""
    model = HubBeamModel.build(basis, size)
    d = DRIVES[drive]
    sys_dae = system(model, d, "explicit", compact=cells)
    assert sys_dae.cells == cells
    gen = functions(sys_dae)
    rng = np.random.default_rng(5)
    P = sys_dae.parameters(model, d)
    t, x = 3.3, _state(sys_dae, rng)
    F = lambda t, x, p: np.asarray(gen.dae(t, x, [], p, [])[0]).ravel()
    outs = gen.dae(t, x, [], P, [])
    jac = dict(zip(gen.jac.name_out(), gen.jac(t, x, [], P, [], *outs)))

    def central(g, v0, h):
        d1 = (g(v0 + h) - g(v0 - h)) / (2 * h)
        d2 = (g(v0 + 2 * h) - g(v0 - 2 * h)) / (4 * h)
        return (4 * d1 - d2) / 3

    Jx = np.array(jac["jac_ode_x"])
    for j in range(sys_dae.n_x):
        e = np.zeros(sys_dae.n_x)
        e[j] = 1.0
        col = central(lambda s: F(t, x + s * e, P), 0.0, 1e-4 * sys_dae.x_scale.max() / sys_dae.x_scale[j])
        assert np.abs(col - Jx[:, j]).max() <= 1e-6 * max(np.abs(Jx).max(), 1.0), j
    Jt = np.array(jac["jac_ode_t"]).ravel()
    assert np.abs(central(lambda s: F(t + s, x, P), 0.0, 1e-3) - Jt).max() <= 1e-6 * np.abs(Jt).max()
    Jp = np.array(jac["jac_ode_p"])
    for k, name in enumerate(sys_dae.p_names):
        e = np.zeros(len(P))
        e[k] = 1.0
        h = 1e-4 * abs(P[k]) if P[k] else 1e-3      # t_shift (s) and the hub radius a (m) are 0
        col = central(lambda s: F(t, x, P + s * e), 0.0, h)
        assert np.abs(col - Jp[:, k]).max() <= 1e-6 * max(np.abs(col).max(), np.abs(Jp[:, k]).max(), 1e-9), name


def test_the_solved_explicit_form_carries_the_terms_and_several_beams():
    """Two damped beams with a payload on one hub under gravity: the explicit form solved from the
    cells' implicit one (the energy the damping took among its states) is the flat explicit
    form, and its Jacobian (the energy's row included) that of central differences of F."""
    from symbeam import Beam, Mount, Structure
    from symbeam.bases import make_basis
    beam = Beam.named("wu-haug").replace(tip_mass=0.5, tip_inertia=0.1, bending_damping=5.0, axial_damping=1e3,
                                         gravity=9.81)
    model = HubBeamModel.of(Structure((Mount(beam, make_basis("nspim", 5, 8.0)),
                                       Mount(beam.replace(tip_mass=0.2), make_basis("nspim", 6, 8.0), angle=2.0))))
    d = DRIVES["torque"]
    compact, flat = system(model, d, "explicit", compact=True), system(model, d, "explicit")
    assert compact.x_names == flat.x_names and compact.x_names[-1] == "dissipated"
    gc, gf = functions(compact), functions(flat)
    rng = np.random.default_rng(7)
    P = compact.parameters(model, d)
    t, x = 2.1, _state(compact, rng)
    for c, f in zip(gc.dae(t, x, [], P, []), gf.dae(t, x, [], P, [])):
        c, f = np.asarray(c).ravel(), np.asarray(f).ravel()
        if f.size:
            assert np.abs(c - f).max() <= 1e-11 * np.abs(f).max()
    F = lambda x: np.asarray(gc.dae(t, x, [], P, [])[0]).ravel()
    Jx = np.array(dict(zip(gc.jac.name_out(), gc.jac(t, x, [], P, [], *gc.dae(t, x, [], P, []))))["jac_ode_x"])
    for j in range(compact.n_x):
        e = np.zeros(compact.n_x)
        e[j] = 1e-5 * compact.x_scale.max() / compact.x_scale[j]
        col = (4 * (F(x + e) - F(x - e)) / 2 - (F(x + 2 * e) - F(x - 2 * e)) / 4) / 3 / e[j]
        assert np.abs(col - Jx[:, j]).max() <= 1e-6 * max(np.abs(Jx).max(), 1.0), j
