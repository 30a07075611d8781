"""The Radau IIA integrator in C (``symbeam/c/symbeam_radau.c``) on a model's compiled library.

``simulate(..., solver="radau")`` runs here: the implicit DAE that IDAS integrates, compiled
(:func:`symbeam.codegen.generate.compiled_dae`), integrated by a three-stage Radau IIA method (order 5,
L-stable: the undamped axial and high bending modes are damped, not resolved) with the step
control of Hairer & Wanner's RADAU5: simplified Newton iterations whose Jacobian and
factorisations are reused across steps, the stage system split by the eigenvalues of the
Runge-Kutta matrix into one real and one complex sparse system of the DAE's size, an embedded
error estimate on the states and dense output between steps. The integrator is compiled once
(cached beside the models' libraries) and calls the model's ``dae`` and ``jac_dae`` through
function pointers (``ctypes``); the outputs come back in blocks whose length grows while a
block takes less than :data:`BLOCK_S` seconds, so that Ctrl-C is honoured between blocks.

The same C file, with its header, is what :mod:`symbeam.cli.commands.codegen` copies next to
generated sources for plain C programs (``generated/``).
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from ..codegen.cache import load_or_build
from ..codegen.compiler import OTHER_FLAGS, compile_library

#: The integrator's C source and header.
SOURCE_DIR = Path(__file__).resolve().parent / "c"
SOURCES = ("symbeam_radau.c", "symbeam_radau.h")
#: Wall time of one block of outputs (s): the longest a Ctrl-C waits.
BLOCK_S = 0.05
MESSAGES = {-1: "out of memory", -2: "the model's functions failed or gave values that are not finite",
            -3: "too much work (step limit reached)", -4: "the step size collapsed",
            -5: "the Newton matrix stayed singular", -6: "no consistent accelerations at the start",
            -7: "bad input"}


class _Model(ctypes.Structure):
    _fields_ = [("dae", ctypes.c_void_p), ("dae_work", ctypes.c_void_p), ("jac", ctypes.c_void_p),
                ("jac_work", ctypes.c_void_p), ("jac_sparsity_out", ctypes.c_void_p), ("readout", ctypes.c_void_p),
                ("readout_work", ctypes.c_void_p), ("nx", ctypes.c_int), ("nz", ctypes.c_int), ("np", ctypes.c_int)]


class _Options(ctypes.Structure):
    _fields_ = [("rtol", ctypes.c_double), ("atol", ctypes.POINTER(ctypes.c_double)), ("h0", ctypes.c_double),
                ("hmax", ctypes.c_double), ("max_steps", ctypes.c_long), ("algebraic_error", ctypes.c_int),
                ("radau5_tolerances", ctypes.c_int), ("jacobian_reuse", ctypes.c_double),
                ("newton_tolerance", ctypes.c_double), ("zero_start", ctypes.c_int)]


class _Stats(ctypes.Structure):
    _fields_ = [(nm, ctypes.c_long) for nm in ("steps", "accepted", "rejected", "fevals", "jevals",
                                               "factorisations", "solves", "newton", "slow", "diverged",
                                               "size", "matrix_nnz",
                                               "factor_nnz")]


@functools.lru_cache(maxsize=None)
def integrator_library(compiler: str, directory: str) -> ctypes.CDLL:
    """The compiled integrator (built into ``directory`` once per source and compiler, its digest
    beside it; a damaged or foreign library of that name is rebuilt, :mod:`symbeam.codegen.cache`)."""
    h = hashlib.sha256()
    for name in SOURCES:
        h.update((SOURCE_DIR / name).read_bytes())
    h.update(f"{compiler}|{OTHER_FLAGS}".encode())
    target = Path(directory) / f"symbeam_radau_{h.hexdigest()[:16]}.so"
    def build():                     # objects beside a copy of the sources, not in the package
        target.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
            sources = [Path(shutil.copy(SOURCE_DIR / name, Path(tmp) / name)) for name in SOURCES]
            compile_library(sources[:1], target, compiler)

    # checked as the model libraries are: a damaged or foreign one is rebuilt
    return load_or_build(target, build, lambda path: _declared(ctypes.CDLL(str(path))), (OSError, AttributeError))[0]


def _declared(lib: ctypes.CDLL) -> ctypes.CDLL:
    """``lib`` with the signatures of the integrator's functions (AttributeError if it has none)."""
    P, D = ctypes.POINTER, ctypes.POINTER(ctypes.c_double)
    lib.sb_default_options.restype, lib.sb_default_options.argtypes = _Options, [ctypes.c_double, D]
    lib.sb_radau_new.restype, lib.sb_radau_new.argtypes = ctypes.c_void_p, [P(_Model), P(_Options)]
    lib.sb_radau_init.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, D, D, D]
    lib.sb_radau_outputs.argtypes = [ctypes.c_void_p, ctypes.c_int, D, D, D, P(ctypes.c_int)]
    lib.sb_radau_stats.restype, lib.sb_radau_stats.argtypes = P(_Stats), [ctypes.c_void_p]
    lib.sb_radau_time.restype, lib.sb_radau_time.argtypes = ctypes.c_double, [ctypes.c_void_p]
    lib.sb_radau_free.argtypes = [ctypes.c_void_p]
    lib.sb_eval_points.restype = ctypes.c_long
    lib.sb_eval_points.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long, ctypes.c_int, P(D), P(ctypes.c_long),
                                   ctypes.c_int, P(D), P(ctypes.c_long)]
    return lib


@functools.lru_cache(maxsize=64)
def model_library(path: str) -> ctypes.CDLL:
    """A model's compiled library, loaded once a process."""
    return ctypes.CDLL(path)


#: Points :class:`Points` evaluates in one call of its loop (NS-PIM 1000's readout: 0.1 s).
POINTS_BLOCK = 256


class Points:
    """A function of a model's compiled library evaluated at many points by one loop in C
    (``sb_eval_points``), for the readout of a run's output times: no map to create, no
    calls a block.

    Parameters
    ----------
    fn : casadi.Function
        The library's function, loaded by ``casadi.external`` (its name and sparsity).
    library : pathlib.Path
    compiler : str
        The C compiler that builds the integrator's library (which holds the loop) once.
    """

    def __init__(self, fn, library: Path, compiler: str):
        self.fn = fn
        self.integrator = integrator_library(compiler, str(Path(library).parent))
        lib = model_library(str(library))
        self._f, self._work = (ctypes.cast(getattr(lib, name), ctypes.c_void_p) for name in (fn.name(), fn.name() + "_work"))
        self._outs = []
        for i in range(fn.n_out()):
            sp = fn.sparsity_out(i)
            self._outs.append((sp.numel(), None if sp.is_dense() else np.array(sp.find(), dtype=int), sp.nnz()))

    def __call__(self, n: int, *args) -> list[np.ndarray]:
        """The outputs at ``n`` points, one row a point (dense); ``args[i]`` has one row a point,
        or is one row for every point."""
        ins, steps = [], []
        for i, a in enumerate(args):
            a = np.ascontiguousarray(a, dtype=float).ravel()
            nnz = self.fn.nnz_in(i)
            if a.size not in (nnz, n * nnz):
                raise ValueError(f"{self.fn.name()}: input {self.fn.name_in(i)} has {a.size} values, expected "
                                 f"{nnz} or {n} x {nnz}")
            ins.append(a)
            steps.append(0 if a.size == nnz and n != 1 else nnz)
        outs = [np.zeros((n, nnz)) for _, _, nnz in self._outs]
        D, L = ctypes.POINTER(ctypes.c_double), ctypes.c_long
        in_steps, out_steps = (L * len(ins))(*steps), (L * len(outs))(*(nnz for _, _, nnz in self._outs))
        for first in range(0, n, POINTS_BLOCK):          # Python between blocks: a Ctrl-C is honoured
            m = min(POINTS_BLOCK, n - first)
            failed = self.integrator.sb_eval_points(
                self._f, self._work, m, len(ins), (D * len(ins))(*(_pointer(a[first * k:]) for a, k in zip(ins, steps))),
                in_steps, len(outs), (D * len(outs))(*(_pointer(o[first:]) for o in outs)), out_steps)
            if failed:
                raise RuntimeError(f"{self.fn.name()} failed" + (f" at point {first + failed - 1}" if failed > 0 else
                                                                  " (sizes or memory)"))
        dense = []
        for o, (numel, entries, _) in zip(outs, self._outs):
            if entries is None:
                dense.append(o)
            else:
                d = np.zeros((n, numel))
                d[:, entries] = o
                dense.append(d)
        return dense


def points(fn, library: Path, compiler: str | None) -> Points | None:
    """:class:`Points` of ``fn``, or ``None`` where the loop cannot be had (no compiler, the
    integrator's library not built): then ``fn`` is mapped by CasADi."""
    if compiler is None:
        return None
    try:
        return Points(fn, library, compiler)
    except (OSError, AttributeError, subprocess.CalledProcessError):
        return None


def _pointer(a: np.ndarray):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


class Radau:
    """One integration of a compiled DAE: ``start``, then ``outputs`` block by block.

    Parameters
    ----------
    integrator : ctypes.CDLL
        :func:`integrator_library`.
    library : pathlib.Path
        The model's compiled library (exporting ``dae``, ``jac_dae`` and their work and
        sparsity functions).
    n_x, n_z, n_p : int
        Sizes of the states, algebraic variables and parameters.
    rtol : float
    atol : numpy.ndarray
        ``n_x + n_z`` absolute tolerances; the algebraic variables' enter only the Newton
        iterations' convergence test (as IDAS's with ``suppress_algebraic``).
    """

    def __init__(self, integrator: ctypes.CDLL, library: Path, n_x: int, n_z: int, n_p: int, rtol: float,
                 atol: np.ndarray, options: dict | None = None):
        self.lib, self.n_x, self.n_z = integrator, n_x, n_z
        self.model_lib = model_library(str(library))
        addr = lambda name: ctypes.cast(getattr(self.model_lib, name), ctypes.c_void_p).value
        self._model = _Model(addr("dae"), addr("dae_work"), addr("jac_dae"), addr("jac_dae_work"),
                             addr("jac_dae_sparsity_out"), None, None, n_x, n_z, n_p)
        self._atol = np.ascontiguousarray(atol, dtype=float)
        if self._atol.size != n_x + n_z:
            raise ValueError(f"atol: {self._atol.size} values, expected {n_x + n_z}")
        self._options = integrator.sb_default_options(rtol, _pointer(self._atol))   # symbeam's defaults
        for name, value in (options or {}).items():
            setattr(self._options, name, value)
        self._s = integrator.sb_radau_new(ctypes.byref(self._model), ctypes.byref(self._options))
        if not self._s:
            raise RuntimeError("the Radau integrator could not be set up for this library (sizes or memory)")

    def start(self, t0: float, t_end: float, x0, z0, p) -> None:
        """From ``x0`` (and ``z0``, or ``None`` to solve the algebraic equations for it) at ``t0``."""
        self._x0, self._p = np.ascontiguousarray(x0, dtype=float), np.ascontiguousarray(p, dtype=float)
        self._z0 = None if z0 is None else np.ascontiguousarray(z0, dtype=float)
        status = self.lib.sb_radau_init(self._s, t0, t_end, _pointer(self._x0),
                                        None if self._z0 is None else _pointer(self._z0), _pointer(self._p))
        if status:
            raise RuntimeError(MESSAGES.get(status, f"status {status}"))

    def outputs(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
        """States and algebraic variables at ``times`` (rows); the status (0 or a failure,
        then the rows are those reached)."""
        times = np.ascontiguousarray(times, dtype=float)
        X, Z = np.zeros((times.size, self.n_x)), np.zeros((times.size, self.n_z))
        done = ctypes.c_int(0)
        status = self.lib.sb_radau_outputs(self._s, times.size, _pointer(times), _pointer(X), _pointer(Z),
                                           ctypes.byref(done))
        return X[:done.value], Z[:done.value], status

    @property
    def stats(self) -> dict:
        st = self.lib.sb_radau_stats(self._s).contents
        return {name: int(getattr(st, name)) for name, _ in _Stats._fields_}

    @property
    def time(self) -> float:
        return float(self.lib.sb_radau_time(self._s))

    def __del__(self):
        if getattr(self, "_s", None):
            self.lib.sb_radau_free(self._s)
            self._s = None


#: The ``options`` of ``simulate(..., solver="radau")``: the fields of ``sb_options`` (see
#: ``symbeam_radau.h``) but the tolerances.
OPTIONS = tuple(name for name, _ in _Options._fields_ if name not in ("rtol", "atol"))


def run(sys_dae, library: Path, compiler: str, grid: np.ndarray, x0, z0, P, rtol: float, atol: np.ndarray,
        options: dict | None, progress, n_q: int, diverged: float, interrupted: str):
    """:func:`integrate` with a new :class:`Radau` on ``library`` (``options``: :data:`OPTIONS`)."""
    options = dict(options or {})
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise ValueError(f"options: {unknown} are not options of the radau solver (allowed: {OPTIONS})")
    radau = Radau(integrator_library(compiler, str(Path(library).parent)), library, sys_dae.n_x, sys_dae.n_z,
                  len(sys_dae.p_names), rtol, atol, options)
    return integrate(radau, grid, x0, z0, P, progress, n_q, diverged, sys_dae.work_in_state, interrupted)


def integrate(radau: Radau, grid: np.ndarray, x0, z0, P, progress, n_q: int, diverged: float,
              work_in_state: bool, interrupted: str):
    """Integrate over ``grid`` (the contract of :func:`symbeam.simulation.integrate.integrate`): states, algebraic
    variables, work, ``None`` or ``(t_fail, reason)``, and the steps taken."""
    X, Z = [np.asarray(x0, dtype=float)], [np.asarray(z0, dtype=float)]
    W = [0.0]
    radau.start(grid[0], grid[-1], x0, z0, P)
    i, size = 1, 8
    try:
        while i < len(grid):
            began = time.perf_counter()
            xs, zs, status = radau.outputs(grid[i:i + size])
            finite = np.all(np.isfinite(xs), axis=1)
            bad = ~finite | (np.abs(np.where(finite[:, None], xs[:, 1:n_q], 0)).max(axis=1, initial=0) > diverged)
            if bad.any():
                first = int(np.argmax(bad))
                X.extend(xs[:first]), Z.extend(zs[:first])
                why = ("the solution is no longer finite (NaN or inf)" if not finite[first] else
                       f"the solution diverged (a deformation coordinate exceeds {diverged:g})")
                return X, Z, _work(X, work_in_state), (grid[i + first], why), radau.stats["accepted"]
            X.extend(xs), Z.extend(zs)
            i += len(xs)
            if status:
                return X, Z, _work(X, work_in_state), (radau.time, MESSAGES.get(status, f"status {status}")), \
                    radau.stats["accepted"]
            progress.update(grid[i - 1])
            if time.perf_counter() - began < BLOCK_S / 2:
                size *= 2
    except KeyboardInterrupt:
        progress.close()
        return X, Z, _work(X, work_in_state), (grid[min(i, len(grid) - 1)], interrupted), radau.stats["accepted"]
    progress.close()
    return X, Z, _work(X, work_in_state), None, radau.stats["accepted"]


def _work(X: list, work_in_state: bool) -> list:
    return [x[-1] for x in X] if work_in_state else [0.0] * len(X)


def write_integrator(out: str | Path, rtol: float, atol: np.ndarray, channels: tuple[str, ...] = ()) -> list[Path]:
    """Copy the integrator's source and header into ``out`` (the folder of a model's sources,
    :func:`symbeam.codegen.generate.write_sources` of the implicit form) and write ``<name>_radau.h``:
    the model's header, the integrator's, ``SYMBEAM_MODEL`` (the ``sb_model`` of the generated
    functions) and the library's default tolerances, ``SYMBEAM_RTOL`` and ``SYMBEAM_ATOL`` (one a
    state and algebraic variable, :func:`symbeam.simulation.tolerances.absolute_tolerances`) and, for each
    scalar channel of the readout (``channels``: its outputs after ``q`` and ``qd``), ``SYMBEAM_CHANNEL_<NAME>``,
    its output's index for ``sb_radau_output``. Returns the paths."""
    out = Path(out)
    name = out.name.replace("-", "_")
    paths = [Path(shutil.copy(SOURCE_DIR / f, out / f)) for f in SOURCES]
    header = out / f"{name}_radau.h"
    values = ", ".join(f"{v:.17g}" for v in np.asarray(atol, dtype=float))
    header.write_text(
        f"/* {header.name}: the model {name} for symbeam's Radau IIA integrator (symbeam_radau.h). */\n"
        f"#ifndef SYMBEAM_{name.upper()}_RADAU_H\n#define SYMBEAM_{name.upper()}_RADAU_H\n"
        f'#include "symbeam_radau.h"\n#include "{name}.h"\n\n'
        "/* sb_model m = SYMBEAM_MODEL; */\n"
        "#define SYMBEAM_MODEL {dae, dae_work, jac_dae, jac_dae_work, jac_dae_sparsity_out, readout, readout_work, "
        "SYMBEAM_NX, SYMBEAM_NZ, SYMBEAM_NP}\n"
        "/* The library's default tolerances: rtol, and atol (1e-8 m of beam displacement) for each of the\n"
        " * SYMBEAM_NX states and SYMBEAM_NZ algebraic variables (simulate's absolute_tolerances). */\n"
        f"#define SYMBEAM_RTOL {rtol:.17g}\n#define SYMBEAM_ATOL {{{values}}}\n"
        + "".join(f"#define SYMBEAM_CHANNEL_{c.upper()} {k + 2}\n" for k, c in enumerate(channels) if c != "beams")
        + "#endif\n")
    return paths + [header]
