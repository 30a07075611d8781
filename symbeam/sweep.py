"""Parameter sweeps on any :class:`concurrent.futures.Executor`, with models built once per worker.

A sweep maps a function of named parameters over a list of points and collects the
results in the order of the points::

    from symbeam.sweep import ModelSpec, grid, model_for, process_pool, sweep

    def tip_stretch(spec, omega):                 # a module-level function: it is pickled
        from symbeam.modal import steady_state
        return steady_state(model_for(spec), omega).tip_stretch

    spec = ModelSpec("nspim", 41)
    res = sweep(tip_stretch, grid(omega=[0, 2, 4]), fixed={"spec": spec})            # in-process
    with process_pool(2) as ex:
        res = sweep(tip_stretch, grid(omega=[0, 2, 4]), fixed={"spec": spec}, executor=ex)
    # Dask (``pip install "symbeam[distributed]"``): any cluster, here a local one
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        res = sweep(tip_stretch, grid(omega=[0, 2, 4]), fixed={"spec": spec},
                    executor=client.get_executor())

The executor only needs ``submit``; ``None`` runs the points one after the other in this
process. With a process pool or a cluster, ``fn`` and every argument must be picklable
(a module-level function, ``functools.partial`` of one, frozen dataclasses such as
:class:`ModelSpec`; CasADi objects are not sent, they are rebuilt where they are used).

Models are derived once per worker process: :func:`model_for` keeps a per-process cache
keyed by the :class:`ModelSpec`, so a worker that evaluates many points of one model
derives its equations once. :func:`cache_stats` tells a process's builds and hits.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import itertools
import math
import multiprocessing
import os
import socket
import time
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from .bases import BASES
from .beam import Beam
from .energies import DEFAULT_COUPLING
from .errors import bad_value
from .model import HubBeamModel


@dataclasses.dataclass(frozen=True)
class ModelSpec:
    """What defines a :class:`~symbeam.model.HubBeamModel`: the cache key of :func:`model_for`.

    Parameters
    ----------
    basis : str
        A registered basis name: ``"nspim"`` (``size`` = nodes), ``"fem"`` (elements) or
        ``"amm"`` (assumed modes).
    size : int or tuple of float
        The basis size, or node coordinates (stored as a tuple so that the spec is hashable).
    beam : Beam or str
        The beam (a named one is looked up); ``"wu-haug"`` by default.
    coupling : {"exact", "full", "first-order", "zero"}
        The model of the hierarchy (default :data:`symbeam.energies.DEFAULT_COUPLING`).

    Examples
    --------
    >>> spec = ModelSpec("fem", 20).with_delta(0.5)
    >>> spec.beam.hub_radius
    4.0
    """

    basis: str
    size: Any
    beam: Beam | str = "wu-haug"
    coupling: str = DEFAULT_COUPLING

    def __post_init__(self):
        if self.basis not in BASES:
            raise bad_value("basis", self.basis, f"one of {sorted(BASES)}")
        if isinstance(self.beam, str):
            object.__setattr__(self, "beam", Beam.named(self.beam))
        elif not isinstance(self.beam, Beam):
            raise bad_value("beam", self.beam, "a Beam or a beam name such as 'wu-haug'")
        if np.ndim(self.size) == 1:
            object.__setattr__(self, "size", tuple(float(v) for v in self.size))
        elif isinstance(self.size, (int, np.integer)) and not isinstance(self.size, bool):
            object.__setattr__(self, "size", int(self.size))
        else:
            raise bad_value("size", self.size, "an integer (nodes, elements or modes) or node coordinates")

    @property
    def delta(self) -> float:
        """Hub radius ratio ``a / L``."""
        return self.beam.hub_radius / self.beam.length

    def with_delta(self, delta: float) -> "ModelSpec":
        """The same spec on a hub of radius ``a = delta L``."""
        if not (isinstance(delta, (int, float, np.floating)) and math.isfinite(delta) and delta >= 0):
            raise bad_value("delta", delta, "a finite number >= 0 (hub radius / beam length)")
        return dataclasses.replace(self, beam=self.beam.replace(hub_radius=float(delta) * self.beam.length))

    def build(self) -> HubBeamModel:
        """Derive the model (uncached; see :func:`model_for`)."""
        size = np.asarray(self.size) if isinstance(self.size, tuple) else self.size
        return HubBeamModel.build(self.basis, size, self.beam, self.coupling)

    def label(self) -> str:
        unit = {"nspim": "nodes", "fem": "elements", "amm": "modes"}.get(self.basis, "")
        size = self.size if isinstance(self.size, int) else f"{len(self.size)} given"
        return f"{self.basis} {size} {unit}".strip()


@functools.lru_cache(maxsize=32)
def _cached_model(spec: ModelSpec) -> HubBeamModel:
    return spec.build()


def model_for(spec: ModelSpec) -> HubBeamModel:
    """The model of ``spec``, derived at most once in this process (an LRU cache of 32 models)."""
    if not isinstance(spec, ModelSpec):
        raise bad_value("spec", spec, "a symbeam.sweep.ModelSpec")
    return _cached_model(spec)


def cache_stats() -> dict:
    """This process's model cache: ``{"pid", "host", "builds", "hits", "models"}``."""
    info = _cached_model.cache_info()
    return {"pid": os.getpid(), "host": socket.gethostname(), "builds": info.misses,
            "hits": info.hits, "models": info.currsize}


def clear_model_cache() -> None:
    """Forget this process's models (and their counters)."""
    _cached_model.cache_clear()


def grid(**axes: Iterable) -> list[dict]:
    """The Cartesian product of named axes, the last varying fastest.

    >>> grid(basis=["nspim", "fem"], gamma=[0, 5])
    [{'basis': 'nspim', 'gamma': 0}, {'basis': 'nspim', 'gamma': 5}, {'basis': 'fem', 'gamma': 0}, {'basis': 'fem', 'gamma': 5}]
    """
    names = list(axes)
    values = [list(v) for v in axes.values()]
    for name, v in zip(names, values):
        if not v:
            raise bad_value(name, v, "a non-empty sequence of values")
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


@dataclasses.dataclass(frozen=True)
class PointRun:
    """Where and how long one point ran, and how many models its process had derived by then."""

    pid: int
    host: str
    seconds: float
    models_built: int


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """Results of a sweep, in the order of its points.

    Attributes
    ----------
    points : tuple of dict
        The parameters of each point (without the ``fixed`` ones).
    values : tuple
        ``fn(**fixed, **point)`` of each point.
    runs : tuple of PointRun
        Worker process, host and run time of each point.
    seconds : float
        Wall-clock time of the whole sweep (submission to last result).
    executor : str
        What ran it (``"in-process"`` or the executor's class name).
    """

    points: tuple
    values: tuple
    runs: tuple
    seconds: float
    executor: str

    def __len__(self) -> int:
        return len(self.points)

    def __iter__(self):
        return iter(zip(self.points, self.values))

    def column(self, name: str) -> list:
        """The parameter ``name`` of every point."""
        try:
            return [p[name] for p in self.points]
        except KeyError:
            raise KeyError(f"no parameter {name!r}; the points have {sorted(self.points[0])}") from None

    @property
    def workers(self) -> set:
        """The distinct ``(host, pid)`` that ran points."""
        return {(r.host, r.pid) for r in self.runs}

    @property
    def models_built(self) -> dict:
        """Models derived by each worker ``(host, pid)`` through :func:`model_for` (cumulative per process)."""
        out: dict = {}
        for r in self.runs:
            out[(r.host, r.pid)] = max(out.get((r.host, r.pid), 0), r.models_built)
        return out

    @property
    def busy_seconds(self) -> float:
        """Sum of the points' own run times (the serial cost)."""
        return float(sum(r.seconds for r in self.runs))


def _run_point(fn: Callable, kwargs: dict) -> tuple[Any, PointRun]:
    start = time.perf_counter()
    value = fn(**kwargs)
    return value, PointRun(os.getpid(), socket.gethostname(), time.perf_counter() - start,
                           _cached_model.cache_info().misses)


def sweep(fn: Callable, points: Sequence[Mapping] | Mapping[str, Iterable], *,
          fixed: Mapping | None = None,
          executor: concurrent.futures.Executor | None = None) -> SweepResult:
    """Evaluate ``fn(**fixed, **point)`` at every point and collect the results in order.

    Parameters
    ----------
    fn : callable
        A function of keyword arguments. For a process pool or a Dask cluster it must be
        picklable (defined at module level, or a ``functools.partial`` of such).
    points : sequence of dict, or dict of sequences
        The points, or named axes whose Cartesian product (:func:`grid`) is the list.
    fixed : dict, optional
        Keyword arguments shared by all points (e.g. ``{"spec": ModelSpec("nspim", 41)}``).
    executor : concurrent.futures.Executor, optional
        Anything with ``submit`` returning futures: ``None`` (default) runs in this process,
        one point after the other; :func:`process_pool` gives local processes;
        ``distributed.Client(...).get_executor()`` a Dask cluster.

    Returns
    -------
    SweepResult

    Raises
    ------
    Exception
        The first exception raised by ``fn`` (in point order), re-raised as is.
    """
    if not callable(fn):
        raise bad_value("fn", fn, "a callable of keyword arguments")
    if isinstance(points, Mapping):
        points = grid(**points)
    points = [dict(p) for p in points]
    if not points:
        raise bad_value("points", points, "at least one point")
    fixed = dict(fixed or {})
    clash = sorted(set(fixed).intersection(*[set(p) for p in points])) if fixed else []
    if clash:
        raise bad_value("fixed", sorted(fixed), f"names that are not also point parameters ({clash})")
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise bad_value("executor", executor, "None or a concurrent.futures.Executor (anything with submit)")
    start = time.perf_counter()
    if executor is None:
        outs = [_run_point(fn, {**fixed, **p}) for p in points]
        name = "in-process"
    else:
        futures = [executor.submit(_run_point, fn, {**fixed, **p}) for p in points]
        outs = [f.result() for f in futures]
        name = type(executor).__name__
    seconds = time.perf_counter() - start
    return SweepResult(points=tuple(points), values=tuple(v for v, _ in outs),
                       runs=tuple(r for _, r in outs), seconds=seconds, executor=name)


def process_pool(workers: int | None = None, start_method: str = "spawn") -> concurrent.futures.ProcessPoolExecutor:
    """A local process pool for :func:`sweep` (use it as a context manager).

    Parameters
    ----------
    workers : int, optional
        Processes; default ``os.cpu_count()``.
    start_method : {"spawn", "forkserver", "fork"}
        ``spawn`` (default) starts clean interpreters: safe in a process that runs threads
        (a Dask client, a GUI); each worker imports symbeam once (about a second).
    """
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise bad_value("workers", workers, "an integer >= 1 or None")
    methods = multiprocessing.get_all_start_methods()
    if start_method not in methods:
        raise bad_value("start_method", start_method, f"one of {methods}")
    return concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context(start_method))
