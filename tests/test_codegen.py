"""Generated C: the compiled library computes what the CasADi virtual machine computes."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from symbeam import HubBeamModel, SpinUp, SineTorque, cases, simulate
from symbeam.codegen.generate import compiled_dae, find_compiler, functions
from symbeam.assembly.dae import build_dae, system

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
GENERATED = Path(__file__).resolve().parent.parent / "generated"
SMALL = {"nspim": 5, "fem": 2, "amm": 1}   # AMM: many quadrature points, large code


@pytest.fixture(scope="module", autouse=True)
def private_cache(tmp_path_factory):
    """Compile into a cache of this test session, not the user's."""
    mp = pytest.MonkeyPatch()
    mp.setenv("SYMBEAM_CACHE", str(tmp_path_factory.mktemp("symbeam-cache")))
    yield
    mp.undo()


def _rel(a, b) -> float:
    a, b = np.asarray(ca.DM(a).full()), np.asarray(ca.DM(b).full())
    if b.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@needs_cc
@pytest.mark.parametrize("basis,form,drive,coupling", [
    ("nspim", "implicit", SpinUp(4.0, 15.0), "exact"), ("fem", "implicit", SpinUp(4.0, 15.0), "exact"),
    ("amm", "implicit", SpinUp(4.0, 15.0), "exact"), ("nspim", "explicit", SpinUp(4.0, 15.0), "exact"),
    ("fem", "explicit", SineTorque(10.0, 10.0), "exact"), ("nspim", "implicit", SpinUp(4.0, 15.0), "full"),
    ("fem", "explicit", SineTorque(10.0, 10.0), "full")])
def test_compiled_rhs_and_jacobian_match_the_virtual_machine(basis, form, drive, coupling):
    """The library (for the implicit form: of the equations assembled from cells, as
    simulate(compiled=True) builds it) and its Jacobian against the flat expressions on the VM."""
    model = HubBeamModel.build(basis, SMALL[basis], coupling=coupling)
    gen = functions(build_dae(model, drive, form))
    lib = compiled_dae(model, drive, system(model, drive, form, compact=form == "implicit"))
    jac_c = ca.external("jac_dae", str(lib.library))
    rng = np.random.default_rng(1)
    for _ in range(3):
        p = gen.sys_dae.parameters(model, drive) * rng.uniform(0.5, 1.5, len(gen.sys_dae.p_names))
        args = [rng.uniform(0, 15), rng.normal(0, 1e-2, gen.sys_dae.n_x), rng.normal(0, 1.0, gen.sys_dae.n_z),
                np.r_[rng.uniform(0, 2), p[1:]], []]
        for vm, cc in zip(gen.dae(*args), lib.dae(*args)):
            assert _rel(cc, vm) < 1e-12
        outs = gen.dae(*args)
        for vm, cc in zip(gen.jac(*args, *outs), jac_c(*args, *outs)):
            if vm.nnz():
                assert _rel(cc, vm) < 1e-12
        readout = ca.external("readout", str(lib.library))
        for vm, cc in zip(gen.sys_dae.readout(*args[:4]), readout(*args[:4])):
            assert _rel(cc, vm) < 1e-12


def test_explicit_jacobian_is_the_derivative_of_the_rhs():
    """The explicit Jacobian avoids differentiating the solve: check it against AD of F."""
    model = HubBeamModel.build("nspim", 4)
    gen = functions(build_dae(model, SpinUp(4.0, 15.0), "explicit"))
    x = ca.MX.sym("x", gen.sys_dae.n_x)
    ad = ca.Function("ad", [x], [ca.jacobian(gen.dae(0.7, x, ca.MX(0, 1), 0.3, ca.MX(0, 1))[0], x)])
    x0 = np.random.default_rng(2).normal(0, 1e-2, gen.sys_dae.n_x)
    ours = gen.helpers[1](0.7, x0, 0.3)
    assert _rel(ours, ad(x0)) < 1e-10


@needs_cc
def test_compiled_spinup_matches_the_virtual_machine():
    model = HubBeamModel.build("nspim", 6)       # a size not compiled by the tests above
    drive = SpinUp(3.0, 15.0)
    vm = simulate(model, drive, t_end=3.0, dt=0.05, progress=False)
    first = simulate(model, drive, t_end=3.0, dt=0.05, progress=False, compiled=True, solver="idas")
    again = simulate(model, drive, t_end=3.0, dt=0.05, progress=False, compiled=True, solver="idas")
    assert first.meta["compiled"] and first.meta["codegen_s"] > 0
    assert again.meta["codegen_s"] == 0.0                      # cached
    assert not vm.meta["compiled"] and vm.meta["codegen_s"] == 0.0 and vm.meta["solver"] == "idas"
    np.testing.assert_allclose(first["tip_uy"], vm["tip_uy"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(again["torque"], vm["torque"], rtol=1e-6, atol=1e-9)
    # the default solver of a compiled run is Radau IIA: the same trajectory to the tolerances
    auto = simulate(model, drive, t_end=3.0, dt=0.05, progress=False, compiled=True)
    assert auto.meta["solver"] == "radau" and auto.meta["compiled"]
    assert np.abs(auto["tip_uy"] - vm["tip_uy"]).max() < 1e-2 * np.abs(vm["tip_uy"]).max()
    with_options = simulate(model, drive, t_end=3.0, dt=0.05, progress=False, compiled=True,
                            options={"max_num_steps": 5000})                 # IDAS's options: IDAS
    assert with_options.meta["solver"] == "idas"
    chunked = simulate(model, drive, t_end=3.0, dt=0.05, progress=False, compiled=True, chunks=3)
    assert chunked.meta["solver"] == "idas"                                # restarts are IDAS's
    with pytest.raises(ValueError, match="chunks"):
        simulate(model, drive, t_end=3.0, dt=0.05, progress=False, solver="radau", chunks=3)


def test_missing_compiler_falls_back_with_a_warning(monkeypatch):
    monkeypatch.setattr("symbeam.codegen.generate.find_compiler", lambda: None)
    model = HubBeamModel.build("amm", 1)
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        res = simulate(model, SpinUp(4.0, 15.0), t_end=0.5, dt=0.05, progress=False, compiled=True)
    assert not res.meta["compiled"]


def test_library_key_names_the_model():
    """The cheap key of symbeam's own models: equal for equal models and for other parameter
    values (beam or drive: inputs of the library), different for another length, basis, drive
    law or form, and for baked numbers; a drive holding a callable falls back to the
    serialised equations."""
    from symbeam import PrescribedSpin
    from symbeam.codegen.generate import model_key
    from symbeam.assembly.dae import system
    drive = SpinUp(4.0, 15.0)
    key = lambda m, d=drive, form="implicit": model_key(m, d, system(m, d, form))
    a, b = HubBeamModel.build("nspim", 5), HubBeamModel.build("nspim", 5)
    assert key(a) is not None and key(a) == key(b)
    stiffer = HubBeamModel.build("nspim", 5, a.beam.replace(E=1e11, rho=3000.0))
    assert key(a) == key(stiffer) == key(a, SpinUp(5.0, 12.0)) == key(a.with_beam(stiffer.beam))
    longer = HubBeamModel.build("nspim", 5, a.beam.replace(length=9.0))
    baked = HubBeamModel.build("nspim", 5, parametric=False)
    baked_stiffer = HubBeamModel.build("nspim", 5, stiffer.beam, parametric=False)
    assert len({key(a), key(longer), key(a, SineTorque(1.0, 10.0)), key(a, form="explicit"),
                key(HubBeamModel.build("fem", 2)), key(baked), key(baked_stiffer),
                key(baked, SpinUp(5.0, 15.0))}) == 8
    assert key(a, PrescribedSpin(lambda t: 2 * t)) is None


@needs_cc
def test_one_library_serves_every_tip_body_damping_and_gravity():
    """The terms' parameters are inputs of the generated C: a library compiled for one payload,
    damping and gravity runs another (no code generation the second time) and gives what the
    virtual machine gives (to the integrator's tolerance), with the cells' code (implicit) and the
    explicit form's."""
    from symbeam import Beam
    beam = Beam.named("wu-haug").replace(tip_mass=1.0, tip_inertia=0.2, tip_offset=0.3, bending_damping=5.0,
                                         axial_damping=1e3, gravity=9.81)
    other = beam.replace(tip_mass=2.5, tip_inertia=0.05, bending_damping=9.0, gravity=1.6, gravity_angle=0.4)
    model = HubBeamModel.build("nspim", 5, beam)
    drive = SineTorque(5.0, 3.0)
    for solver in ("idas", "cvodes"):
        runs = []
        for b in (beam, other):
            m = model.with_beam(b)
            vm = simulate(m, drive, t_end=1.0, dt=0.1, progress=False, solver=solver, rtol=1e-8, atol=1e-10)
            cc = simulate(m, drive, t_end=1.0, dt=0.1, progress=False, solver=solver, compiled=True, rtol=1e-8,
                          atol=1e-10)
            # the same equations to round-off (test_compact): the runs to the integrator's tolerance,
            # its step sequence moved by round-off under gravity's load at t = 0 (1.1e-7 m measured)
            assert cc.meta["compiled"] and np.abs(cc["tip_uy"] - vm["tip_uy"]).max() < 1e-6
            assert np.abs(cc["dissipated"] - vm["dissipated"]).max() < 1e-6 * max(vm["dissipated"].max(), 1.0)
            runs.append(cc)
        assert runs[1].meta["codegen_s"] == 0.0 and np.abs(runs[1]["tip_uy"] - runs[0]["tip_uy"]).max() > 1e-3
