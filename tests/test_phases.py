"""The phases of a run, called one by one as :func:`symbeam.simulate` calls them: each takes what
the one before it produced, and each holds on its own against something independent of it (the
DAE's own residual at the start, the balance of energy at the end, a hand-made failure)."""

from __future__ import annotations

import numpy as np
import pytest

from symbeam import HubBeamModel, SimulationError, SineTorque, SpinUp, simulate
from symbeam.assembly.dae import system, uses_cells
from symbeam.simulation.simulate import (Integration, build, check_inputs, consistent_start, integrate_run,
                                         read_out)


def phases(model, drive, **kwargs):
    request = check_inputs(model, **kwargs)
    built = build(model, drive, request)
    start = consistent_start(model, drive, request, built)
    return request, built, start, integrate_run(model, request, built, start)


def test_the_inputs_are_checked_before_anything_is_built():
    model = HubBeamModel.build("fem", 2)
    with pytest.raises(ValueError, match=r"^solver=.*'idas'"):
        check_inputs(model, solver="bdf")
    with pytest.raises(ValueError, match=rf"^q0=.*{model.n} finite numbers"):
        check_inputs(model, q0=[0.0, 1.0])
    assert "systems" not in model.cache                       # nothing built for a refused call
    request = check_inputs(model, t_end=1.0, dt=0.25, solver="cvodes")
    assert (request.solver, request.form) == ("cvodes", "explicit")
    assert np.allclose(request.grid, [0, 0.25, 0.5, 0.75, 1.0])
    assert check_inputs(model, compiled=False).solver == "idas"  # "auto" on the virtual machine


def test_the_build_is_kept_with_the_model_and_the_choice_of_cells_made_in_one_place():
    model = HubBeamModel.build("nspim", 5)
    drive = SpinUp(4.0, 15.0)
    request = check_inputs(model, t_end=0.5)
    first, again = build(model, drive, request), build(model, drive, check_inputs(model, t_end=2.0))
    assert first.sys_dae is again.sys_dae is system(model, drive)       # a second run builds nothing
    assert not first.sys_dae.cells and first.library is None
    # the virtual machine runs the flat equations; C comes from cells, the explicit form's run flat
    assert not uses_cells(model, "implicit", purpose="vm") and uses_cells(model, "implicit", purpose="run")
    assert not uses_cells(model, "explicit", purpose="run") and uses_cells(model, "explicit", purpose="sources")
    first_order = HubBeamModel.build("nspim", 5, coupling="first-order")       # not assembled from cells
    assert not uses_cells(first_order, "implicit", purpose="sources")
    with pytest.raises(ValueError, match="^purpose="):
        uses_cells(model, purpose="gpu")


@pytest.mark.parametrize("drive", [SpinUp(4.0, 15.0), SineTorque(10.0, 10.0)], ids=["prescribed", "torque"])
def test_the_start_satisfies_the_equations(drive):
    """The algebraic variables of the start make the DAE's own algebraic equations vanish (the
    start solves the mass matrix, the check evaluates the residual), from a deformed, moving state."""
    model = HubBeamModel.build("fem", 3)
    rng = np.random.default_rng(4)
    q0, qd0 = 1e-3 * rng.normal(size=model.n), 1e-2 * rng.normal(size=model.n)
    request = check_inputs(model, t_end=1.0, q0=q0, qd0=qd0)
    built = build(model, drive, request)
    start = consistent_start(model, drive, request, built)
    ode, alg, _, _ = built.sys_dae.function()(0.0, start.x0, start.z0, built.P, [])
    assert np.abs(np.asarray(alg)).max() < 1e-9 * np.abs(start.z0).max()
    assert np.allclose(start.q0[1:], q0[1:]) and np.allclose(start.qd0[1:], qd0[1:])
    if drive.kind == "prescribed":                       # the hub's rate is the drive's at t = 0
        assert start.qd0[0] == 0.0 and start.z0 is not None


def test_the_phases_one_by_one_are_simulate_and_balance_the_energy():
    """A sine torque from rest: the work the hub torque did is the kinetic plus the strain energy,
    at every output time (the readout's channels against each other, a conservation law)."""
    model = HubBeamModel.build("nspim", 5)
    drive = SineTorque(10.0, 10.0)
    request, built, start, run = phases(model, drive, t_end=3.0, dt=0.1, rtol=1e-9, atol=1e-11)
    res = read_out(model, request, built, run)
    ref = simulate(model, drive, t_end=3.0, dt=0.1, rtol=1e-9, atol=1e-11)
    for name in ("theta", "omega", "tip_uy", "torque", "work", "kinetic", "strain"):
        assert np.array_equal(res[name], ref[name]), name
    balance = res["kinetic"] + res["strain"] - res["work"]
    assert res["work"][-1] > 1.0 and np.abs(balance).max() < 1e-6 * res["work"].max()
    assert res.meta["status"] == "complete" and run.steps > 0 and run.error is None


def test_read_out_keeps_what_a_failed_integration_reached():
    model = HubBeamModel.build("fem", 2)
    drive = SpinUp(4.0, 15.0)
    request, built, start, run = phases(model, drive, t_end=1.0, dt=0.1)
    failed = Integration(run.X[:4], run.Z[:4], run.W[:4], (0.35, "a made-up failure"), run.steps, run.seconds)
    with pytest.raises(SimulationError, match="failed at t = 0.35 s.*a made-up failure") as info:
        read_out(model, request, built, failed)
    partial = info.value.partial
    assert np.allclose(partial.t, [0.0, 0.1, 0.2, 0.3]) and partial.meta["status"] == "failed"
    assert np.array_equal(partial["tip_uy"], read_out(model, request, built, run)["tip_uy"][:4])


@pytest.mark.parametrize("coupling", ["exact", "full"])
@pytest.mark.parametrize("drive", [SpinUp(4.0, 15.0), SineTorque(10.0, 10.0)], ids=["prescribed", "torque"])
def test_the_accelerations_and_only_they_get_the_roundoff_floor(drive, coupling):
    """IDAS's tolerances of the algebraic variables: the accelerations (every coordinate but a
    prescribed hub's, wherever the banded order put them) at least the exact strains' roundoff,
    the running sums of the foreshortening integrals (``full``) the plain floor; counted here
    from the model's own size."""
    from symbeam.simulation.tolerances import ALGEBRAIC_ATOL, absolute_tolerances
    model = HubBeamModel.build("nspim", 11, coupling=coupling)
    sys_dae = system(model, drive)
    atol = 1e-12
    ztol = absolute_tolerances(model, sys_dae, atol)[sys_dae.n_x:]
    n_a = model.n - (drive.kind == "prescribed")
    natural = np.asarray(sys_dae.z_order)                 # z[k] is natural variable z_order[k]
    floor = max(atol, ALGEBRAIC_ATOL, model.acceleration_roundoff)
    assert np.all(ztol[natural < n_a] == floor) and np.all(ztol[natural >= n_a] == ALGEBRAIC_ATOL)
    assert np.sum(natural < n_a) == n_a == sys_dae.n_accelerations
    if coupling == "exact":                               # the floor is the roundoff's, above the plain one
        assert floor > 5 * ALGEBRAIC_ATOL and sys_dae.n_z == n_a
    else:                                                 # the running sums follow the accelerations
        assert sys_dae.n_z > n_a


def test_a_compiled_library_is_the_code_of_its_source_and_found_without_building_it(tmp_path, monkeypatch):
    """``compiled_dae(..., source)`` compiles the source's code (the cells' DAE: a library other
    than the flat DAE's, of another size) under the run's layout; ``cached_dae`` then finds it,
    from memory or from the cache on disk, without generating anything; of the other kind of
    code it finds nothing."""
    from symbeam.codegen import generate
    if generate.find_compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setattr(generate, "_LOADED", {})
    model, drive = HubBeamModel.build("nspim", 11), SpinUp(4.0, 15.0)
    flat, cells = system(model, drive), system(model, drive, compact=True)
    assert generate.cached_dae(model, drive, flat, True, tmp_path) is None
    from_cells = generate.compiled_dae(model, drive, flat, cells, tmp_path)
    from_flat = generate.compiled_dae(model, drive, flat, flat, tmp_path)
    assert not from_cells.cached and not from_flat.cached and from_cells.library != from_flat.library
    assert from_cells.library.stat().st_size != from_flat.library.stat().st_size
    monkeypatch.setattr(generate, "_LOADED", {})
    monkeypatch.setattr(generate, "_build", lambda *a: pytest.fail("built again"))
    again = generate.cached_dae(model, drive, flat, True, tmp_path)
    assert again.cached and again.library == from_cells.library
    x0 = flat.initial_state(np.zeros(model.n), np.zeros(model.n))
    P = flat.parameters(model, drive)
    z = np.random.default_rng(2).normal(size=flat.n_z)
    ref = flat.function()(1.0, x0, z, P, [])
    for a, b in zip(again.dae(1.0, x0, z, P, []), ref):              # the same DAE either way
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-10, atol=1e-12)
