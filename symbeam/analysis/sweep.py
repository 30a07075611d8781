"""Parameter sweeps on any :class:`concurrent.futures.Executor`, with models built once per worker.

A sweep maps a function of named parameters over a list of points and collects the
results in the order of the points::

    from symbeam.analysis.sweep import ModelSpec, grid, model_for, process_pool, sweep

    def tip_stretch(spec, omega):                 # a module-level function: it is pickled
        from symbeam.analysis.modal import steady_state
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

from ..bases import BASES
from ..beam import TERMS, Beam
from ..model.energies import DEFAULT_COUPLING
from ..errors import Interrupted, bad_value
from ..limits import MAX_SWEEP_POINTS, check_amm_modes
from ..model.hub_beam import HubBeamModel


@dataclasses.dataclass(frozen=True)
class ModelSpec:
    """What defines a :class:`~symbeam.model.hub_beam.HubBeamModel`: the cache key of :func:`model_for`.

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
        The model of the hierarchy (default :data:`symbeam.model.energies.DEFAULT_COUPLING`).
    terms : sequence of str
        Terms of :data:`symbeam.beam.TERMS` the derivation holds whatever the beam's values
        (those its non-zero values need come anyway): a sweep of the tip mass from 0 has
        ``("tip",)``, so that every point shares one derivation.
    dims : {2, 3}
        The planar model or the 3-D one (:mod:`symbeam.model.spatial`).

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
    terms: tuple = ()
    dims: int = 2

    def __post_init__(self):
        if self.dims not in (2, 3) or isinstance(self.dims, bool):
            raise bad_value("dims", self.dims, "2 (the plane of rotation) or 3 (out of it too)")
        terms = (self.terms,) if isinstance(self.terms, str) else tuple(self.terms)
        if not all(t in TERMS for t in terms):
            raise bad_value("terms", self.terms, f"names from {tuple(TERMS)}")
        object.__setattr__(self, "terms", tuple(sorted(set(terms))))
        if self.basis not in BASES:
            raise bad_value("basis", self.basis, f"one of {sorted(BASES)}")
        if self.basis == "amm":
            check_amm_modes(self.size)           # before any point tabulates the modes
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
        return HubBeamModel.build(self.basis, size, self.beam, self.coupling, terms=self.terms, dims=self.dims)

    def label(self) -> str:
        unit = {"nspim": "nodes", "fem": "elements", "amm": "modes"}.get(self.basis, "")
        size = self.size if isinstance(self.size, int) else f"{len(self.size)} given"
        return f"{self.basis} {size} {unit}".strip() + (", 3-D" if self.dims == 3 else "")


@functools.lru_cache(maxsize=32)
def _derivation(basis: str, size, length: float, coupling: str, terms: tuple = (), dims: int = 2,
                sectioned: bool = False) -> HubBeamModel:
    """One derivation for every beam of this length and these terms, with the section's frame or
    without (the parameters are symbols)."""
    beam = Beam(length=length, E=1.0, S=1.0, I=1.0, rho=1.0, **({"J": 1.0, "G": 1.0} if sectioned else {}))
    return ModelSpec(basis, size, beam, coupling, terms, dims).build()


@functools.lru_cache(maxsize=256)
def _cached_model(spec: ModelSpec) -> HubBeamModel:
    terms = tuple(sorted(set(spec.terms) | spec.beam.terms))
    return _derivation(spec.basis, spec.size, spec.beam.length, spec.coupling, terms, spec.dims,
                       spec.beam.sectioned).with_beam(spec.beam)


def model_for(spec: ModelSpec) -> HubBeamModel:
    """The model of ``spec``: derived at most once in this process for every beam of the same
    length (the beam's other parameters are symbols, :meth:`HubBeamModel.with_beam
    <symbeam.model.hub_beam.HubBeamModel.with_beam>`), so that the models of a sweep over ``E``, the hub,
    the tip body, the damping or gravity share one derivation, one DAE per drive and one
    compiled library (LRU caches of 32 derivations and 256 models; the derivation holds the
    spec's terms and those its beam's values need)."""
    if not isinstance(spec, ModelSpec):
        raise bad_value("spec", spec, "a symbeam.analysis.sweep.ModelSpec")
    return _cached_model(spec)


def cache_stats() -> dict:
    """This process's model cache: ``{"pid", "host", "builds", "hits", "models"}``."""
    info, derived = _cached_model.cache_info(), _derivation.cache_info()
    return {"pid": os.getpid(), "host": socket.gethostname(), "builds": derived.misses,
            "hits": info.hits, "models": info.currsize}


def clear_model_cache() -> None:
    """Forget this process's models (and their counters)."""
    _cached_model.cache_clear()
    _derivation.cache_clear()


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
    errors : tuple
        ``None`` for a point that gave its value, else the exception it raised (its value and
        run are then ``None``): a point that failed, whose worker crashed, or that an interrupt
        kept from running.
    """

    points: tuple
    values: tuple
    runs: tuple
    seconds: float
    executor: str
    errors: tuple = ()

    @property
    def failed(self) -> list[int]:
        """Indices of the points without a value."""
        return [i for i, e in enumerate(self.errors) if e is not None]

    def raise_errors(self) -> "SweepResult":
        """Raise the first point's error (in point order) with this result as its ``sweep``
        attribute, so that the other points' values stay at hand; else return ``self``."""
        for i in self.failed:
            err = self.errors[i]
            err.sweep = self
            raise err
        return self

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
        return {(r.host, r.pid) for r in self.runs if r is not None}

    @property
    def models_built(self) -> dict:
        """Models derived by each worker ``(host, pid)`` through :func:`model_for` (cumulative per process)."""
        out: dict = {}
        for r in filter(None, self.runs):
            out[(r.host, r.pid)] = max(out.get((r.host, r.pid), 0), r.models_built)
        return out

    @property
    def busy_seconds(self) -> float:
        """Sum of the points' own run times (the serial cost)."""
        return float(sum(r.seconds for r in self.runs if r is not None))


def _run_point(fn: Callable, kwargs: dict) -> tuple[Any, PointRun]:
    start = time.perf_counter()
    value = fn(**kwargs)
    return value, PointRun(os.getpid(), socket.gethostname(), time.perf_counter() - start,
                           _derivation.cache_info().misses)


def sweep(fn: Callable, points: Sequence[Mapping] | Mapping[str, Iterable], *,
          fixed: Mapping | None = None,
          executor: concurrent.futures.Executor | None = None, on_error: str = "raise") -> SweepResult:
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
    on_error : {"raise", "keep"}
        Every point runs whatever the others do; a point that raises (or whose worker dies)
        is recorded in :attr:`SweepResult.errors`. ``"raise"`` then raises the first error
        (see :meth:`SweepResult.raise_errors`: the result is its ``sweep`` attribute);
        ``"keep"`` returns the result for the caller to look at.

    Returns
    -------
    SweepResult

    Raises
    ------
    Exception
        With ``on_error="raise"``, the first exception raised by ``fn`` (in point order).
    symbeam.errors.Interrupted
        On Ctrl-C: the pending points are cancelled and ``partial`` holds the result with the
        points done so far (the others have an ``Interrupted`` error).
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
    if on_error not in ("raise", "keep"):
        raise bad_value("on_error", on_error, "'raise' or 'keep'")
    if len(points) > MAX_SWEEP_POINTS:
        raise bad_value("points", f"{len(points)} points", f"at most {MAX_SWEEP_POINTS} points a sweep")
    start = time.perf_counter()
    name = "in-process" if executor is None else type(executor).__name__
    outs: list = [None] * len(points)
    futures = None
    try:
        if executor is not None:
            futures = [executor.submit(_run_point, fn, {**fixed, **p}) for p in points]
        for i, p in enumerate(points):
            try:
                outs[i] = futures[i].result() if futures else _run_point(fn, {**fixed, **p})
            except Exception as err:     # a failing point, or a crashed worker (BrokenProcessPool)
                outs[i] = err
    except KeyboardInterrupt:
        for f in futures or ():
            f.cancel()
        done = sum(o is not None for o in outs)
        result = _result(points, outs, start, name, Interrupted())
        raise Interrupted(f"{done} of {len(points)} points", partial=result) from None
    result = _result(points, outs, start, name)
    return result.raise_errors() if on_error == "raise" else result


def _result(points, outs, start, name, missing=None) -> SweepResult:
    errors = tuple(o if isinstance(o, BaseException) else (missing if o is None else None) for o in outs)
    ok = [None if e is not None else o for o, e in zip(outs, errors)]
    return SweepResult(points=tuple(points), values=tuple(o and o[0] for o in ok),
                       runs=tuple(o and o[1] for o in ok), seconds=time.perf_counter() - start,
                       executor=name, errors=errors)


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
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context(start_method))


class ProcessPoolExecutor(concurrent.futures.ProcessPoolExecutor):
    """A process pool that, left by an exception (Ctrl-C), cancels what is pending and
    terminates its workers instead of waiting for them: no orphan keeps computing."""

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            return super().__exit__(exc_type, exc, tb)
        processes = list((getattr(self, "_processes", None) or {}).values())
        self.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            proc.terminate()
        for proc in processes:
            proc.join(timeout=5)
        return False
