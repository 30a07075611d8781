"""Sweeps: one API over in-process, process-pool and Dask executors, with models built once per worker."""

import concurrent.futures
import functools

import numpy as np
import pytest

from symbeam.beam import Beam
from symbeam.analysis.modal import campbell, convergence_study
from symbeam.analysis.sweep import ModelSpec, cache_stats, grid, model_for, process_pool, sweep

GAMMA = [0.0, 2.5, 5.0, 7.5, 10.0]
SPEC = ModelSpec("fem", 6)


def _power(x, p=2):
    return x**p


def _fails(x):
    if x == 2:
        raise ArithmeticError("point 2")
    return x


def test_grid_is_the_cartesian_product_in_order():
    pts = grid(a=[1, 2], b=["x", "y", "z"])
    assert len(pts) == 6 and pts[0] == {"a": 1, "b": "x"} and pts[1] == {"a": 1, "b": "y"} and pts[-1] == {"a": 2, "b": "z"}
    with pytest.raises(ValueError, match="b"):
        grid(a=[1], b=[])


def test_sweep_collects_in_point_order_with_fixed_arguments():
    res = sweep(_power, {"x": [3, 1, 2]}, fixed={"p": 3})
    assert res.values == (27, 1, 8) and res.column("x") == [3, 1, 2] and res.executor == "in-process"
    with concurrent.futures.ThreadPoolExecutor(2) as ex:              # any Executor
        assert sweep(functools.partial(_power, p=3), [{"x": 3}, {"x": 1}], executor=ex).values == (27, 1)
    with pytest.raises(ArithmeticError, match="point 2"):
        sweep(_fails, {"x": [1, 2, 3]})
    with pytest.raises(ValueError, match="fixed"):
        sweep(_power, {"x": [1]}, fixed={"x": 2})
    with pytest.raises(ValueError, match="executor"):
        sweep(_power, {"x": [1]}, executor="processes")
    with pytest.raises(ValueError, match="points"):
        sweep(_power, [])


def test_model_spec_is_a_cache_key_and_models_are_built_once():
    a, b = ModelSpec("fem", 3), ModelSpec("fem", 3, Beam.named("wu-haug"))
    assert a == b and hash(a) == hash(b)
    assert ModelSpec("nspim", np.linspace(0, 8, 5)).size == (0.0, 2.0, 4.0, 6.0, 8.0)
    assert a.with_delta(0.5).beam.hub_radius == 4.0 and a.with_delta(0.5) != a
    before = cache_stats()["builds"]
    m1, m2 = model_for(a), model_for(b)
    assert m1 is m2 and cache_stats()["builds"] - before <= 1
    with pytest.raises(ValueError, match="basis"):
        ModelSpec("spline", 3)
    with pytest.raises(ValueError, match="size"):
        ModelSpec("fem", 2.5)


@pytest.fixture(scope="module")
def serial():
    return campbell(SPEC, GAMMA, 3), convergence_study("nspim", (6, 11), gamma=(0.0, 10.0), modes=2)


def _check_identical(serial, diagram, study):
    np.testing.assert_array_equal(diagram.omega_bar, serial[0].omega_bar)
    np.testing.assert_array_equal(study.omega_bar, serial[1].omega_bar)
    # built once per worker: each process derived the one Campbell model, not one per point
    workers = diagram.sweep.models_built
    assert 1 <= len(workers) <= 2 and set(workers.values()) == {1}, workers
    # the convergence study has two models (6 and 11 nodes): at most two builds in any worker
    assert max(study.sweep.models_built.values()) <= 3


def test_sweep_is_identical_in_a_process_pool(serial):
    with process_pool(2) as ex:
        diagram = campbell(SPEC, GAMMA, 3, executor=ex)
        study = convergence_study("nspim", (6, 11), gamma=(0.0, 10.0), modes=2, executor=ex)
    assert diagram.sweep.executor == "ProcessPoolExecutor"
    _check_identical(serial, diagram, study)


def test_sweep_is_identical_on_a_dask_local_cluster(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster, distributed.Client(cluster) as client:
        ex = client.get_executor()
        diagram = campbell(SPEC, GAMMA, 3, executor=ex)
        study = convergence_study("nspim", (6, 11), gamma=(0.0, 10.0), modes=2, executor=ex)
    _check_identical(serial, diagram, study)


def _tip_history(spec, E, compiled):
    from symbeam import SpinUp, simulate
    model = model_for(ModelSpec(spec.basis, spec.size, spec.beam.replace(E=E), spec.coupling))
    res = simulate(model, SpinUp(4.0, 15.0), t_end=1.0, dt=0.05, rtol=1e-8, atol=1e-10, progress=False,
                   compiled=compiled, solver="idas")      # as the baked models' runs: one integrator
    return res["tip_uy"], res.meta["compiled"]


def test_a_sweep_over_E_derives_and_compiles_once(tmp_path, monkeypatch):
    """Five values of E: one derivation, one compiled library, and the trajectories of models
    with each E baked into their expressions (1e-10 m)."""
    from symbeam import HubBeamModel, SpinUp, simulate
    from symbeam.codegen.generate import find_compiler
    monkeypatch.setenv("SYMBEAM_CACHE", str(tmp_path))
    spec, values = ModelSpec("nspim", 7, coupling="full"), [30e9, 45e9, 60e9, 68.952e9, 80e9]   # 7: compiled nowhere else
    before = cache_stats()["builds"]
    res = sweep(_tip_history, {"E": values}, fixed={"spec": spec, "compiled": find_compiler() is not None})
    assert cache_stats()["builds"] - before <= 1
    if find_compiler() is not None:
        models = [p for p in tmp_path.glob("symbeam_*.so") if not p.name.startswith("symbeam_radau_")]
        assert all(c for _, c in res.values) and len(models) == 1
    for E, (tip, _) in zip(values, res.values):
        baked = HubBeamModel.build("nspim", 7, spec.beam.replace(E=E), "full", parametric=False)
        ref = simulate(baked, SpinUp(4.0, 15.0), t_end=1.0, dt=0.05, rtol=1e-8, atol=1e-10, progress=False)
        assert np.abs(tip - ref["tip_uy"]).max() < 1e-10
