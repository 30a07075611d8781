"""C code of the hub-beam equations: generate, compile, cache and load back.

The integrators need two functions (and the results a third), written here as self-contained
C by CasADi's ``CodeGenerator`` (no CasADi runtime is needed to compile or call them):

``dae(t, x, z, p, u) -> (ode, alg, quad, zero)``
    The layout ``casadi.integrator`` takes in place of a DAE dict.
    *implicit* form (IDAS): ``x' = ode``, ``0 = alg = M(q) a - f(q, q', t)`` with the
    accelerations ``z = a``; *explicit* form (CVODES): ``x' = ode`` with ``M(q)^-1 f``
    solved inside (a sparse LDL factorisation of the generated mass matrix), no ``z``.
``jac_dae(t, x, z, p, u, out_ode, out_alg, out_quad, out_zero) -> (jac_ode_t, jac_ode_x, ...)``
    Its Jacobian blocks, the name CasADi looks for when it differentiates an external
    function. The explicit form's Jacobian is formed without differentiating the solve:
    with ``a = M^-1 f`` and the residual ``r(x, t, a) = M a - f``,
    ``da/dx = -M^-1 dr/dx`` (the dense ``dM/dq`` tensor never appears).

``readout(t, x, z, p) -> (q, qd, torque, tip_ux, tip_uy, tip_vy, kinetic, strain, angular_momentum)``
    The channels of a result from the states (mapped over the output times).

In running sums (the implicit form's default) the Jacobian is sparse and banded, so its code
grows linearly with the DOFs. The explicit library also exports ``rhs(t, x, p) -> xdot``,
``rhs_jac(t, x, p) -> J`` (dense) and ``tip(t, x, p) -> (tip_ux, tip_uy, tip_vy)`` (3-D: and ``tip_uz, tip_vz``; with the
section's frame ``tip_phi, tip_phi_rate``) for use
from plain C (see ``generated/``).

They go into two translation units, compiled side by side (:mod:`symbeam.codegen.compiler`):
``_dae.c``, the equations, with ``-O1`` (as fast as ``-O2`` on the equations assembled from
cells, measured, and half the compile time); ``_jac.c``, the Jacobian (evaluated when the
integrator refreshes its Newton matrix) and the readout (once a run), with ``-O1`` too unless
it is long (:data:`symbeam.codegen.compiler.OPTIMISE_MAX_LINES`), ``-O0`` then.

Compiled libraries are cached under ``$SYMBEAM_CACHE`` (default ``~/.cache/symbeam``;
:mod:`symbeam.codegen.cache`, which checks each before it is loaded) by a
hash of the serialised equations, the compiler and its flags.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
import pickle
import subprocess
import tempfile
import time
import warnings
from pathlib import Path

import casadi as ca

from .cache import cache_dir, load_or_build, verified
from .compiler import FLAGS, c_name, compile_library, find_compiler
from ..assembly.dae import SystemDAE, structure
from ..model.hub_beam import HubBeamModel
from ..version import __version__

FORMS = ("explicit", "implicit")


@dataclasses.dataclass(frozen=True)
class GeneratedFunctions:
    """The Functions written to C: ``dae`` and ``jac_dae``, plus the helpers of the explicit form."""

    form: str
    dae: ca.Function
    jac: ca.Function
    helpers: tuple[ca.Function, ...]
    sys_dae: SystemDAE



def library_key(dae: ca.Function, form: str, compiler: str = "") -> str:
    """Hash naming the compiled library: the serialised equations (which determine their
    Jacobian and helpers), the form, the CasADi and symbeam versions, the compiler and flags."""
    h = hashlib.sha256(dae.serialize().encode())
    h.update(f"{form}|{ca.__version__}|{__version__}|{compiler}|{FLAGS}".encode())
    return h.hexdigest()[:20]


def model_key(model: HubBeamModel, drive, sys_dae: SystemDAE, compiler: str = "", cells: bool = False) -> str | None:
    """A cheaper :func:`library_key` when the model is symbeam's own: the package's source,
    the pickled beam length, basis, coupling and drive structure (for a parametric model: not
    the values of the parameters, which are inputs of the library; the whole beam and drive
    for one with baked numbers), the DAE's layout, whether the code is assembled from cells
    (``cells``, :mod:`symbeam.assembly.compact`), CasADi and the compiler.

    ``None`` (use the serialised equations) for a basis or drive defined outside symbeam, whose
    code the source hash would not cover, and for drives holding a callable.
    """
    if not (all(type(m.basis).__module__.startswith("symbeam.") for m in model.structure.mounts)
            and type(drive).__module__ == "symbeam.drive"):
        return None
    if any(callable(v) for v in vars(drive).values()):
        return None
    try:
        state = pickle.dumps((model.structure_key(), structure(model, drive)), protocol=4)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None
    h = hashlib.sha256(_source_digest())
    h.update(state)
    h.update(f"{sys_dae.form}|{cells}|{sys_dae.n_x}|{sys_dae.n_z}|{sys_dae.p_names}|{ca.__version__}|{compiler}|"
             f"{FLAGS}".encode())
    return "m" + h.hexdigest()[:19]


@functools.lru_cache(maxsize=1)
def _source_digest() -> bytes:
    """Digest of every module of the installed package (any change of the code changes it)."""
    h = hashlib.sha256()
    for path in sorted(Path(__file__).resolve().parents[1].rglob("*.py")):
        h.update(path.read_bytes())
    return h.digest()


def functions(sys_dae: SystemDAE) -> GeneratedFunctions:
    """The Functions of ``sys_dae`` that :func:`write_sources` turns into C: the DAE, its Jacobian
    (the DAE's own blocks, :meth:`~symbeam.assembly.dae.SystemDAE.blocks`, or CasADi's AD of
    the flat implicit form) and the readout, with the plain-C helpers of the explicit form."""
    dae, blocks = sys_dae.function(), sys_dae.blocks()
    jac = dae.jacobian() if blocks is None else _jacobian_blocks(dae, blocks)
    helpers = (sys_dae.readout,) if sys_dae.form == "implicit" else _plain_c_helpers(dae, jac, sys_dae)
    return GeneratedFunctions(sys_dae.form, dae, jac, helpers, sys_dae)


def _jacobian_blocks(dae: ca.Function, jacobian: ca.Function) -> ca.Function:
    """``jac_dae`` (the signature CasADi looks for) from a Jacobian ``(t, x, z, p, alg) ->
    jac_ode_t, ..., jac_alg_p`` (``alg`` the nominal algebraic equations, ``jac_dae``'s
    ``out_alg``); the other blocks are zero."""
    ins = [ca.MX.sym(nm, dae.sparsity_in(nm)) for nm in dae.name_in()]
    nom = [ca.MX.sym(f"out_{o}", dae.sparsity_out(o)) for o in dae.name_out()]
    given = dict(zip(jacobian.name_out(), jacobian(*ins[:4], nom[dae.name_out().index("alg")])))
    pairs = [(o, i) for o in dae.name_out() for i in dae.name_in()]
    names = [f"jac_{o}_{i}" for o, i in pairs]
    outs = [given.get(nm, ca.MX(dae.nnz_out(o), dae.nnz_in(i))) for nm, (o, i) in zip(names, pairs)]
    return ca.Function("jac_dae", ins + nom, outs, dae.name_in() + [f"out_{o}" for o in dae.name_out()], names)


def _plain_c_helpers(dae: ca.Function, jac: ca.Function, sys_dae: SystemDAE) -> tuple:
    """``rhs(t, x, p)``, ``rhs_jac(t, x, p)`` (dense), ``tip(t, x, p)``, ``work_rate(t, x, p)``
    and the readout of the explicit form, for use from plain C: calls of ``dae``, ``jac_dae``
    and ``readout`` (their code is written once)."""
    tm, xm, pm = ca.MX.sym("t"), ca.MX.sym("x", sys_dae.n_x), ca.MX.sym("p", len(sys_dae.p_names))
    none = ca.MX(0, 1)
    ode, alg, quad, zero = dae.call([tm, xm, none, pm, none])
    jx = jac.call([tm, xm, none, pm, none, ode, alg, quad, zero])[jac.name_out().index("jac_ode_x")]
    rhs = ca.Function("rhs", [tm, xm, pm], [ode], ["t", "x", "p"], ["xdot"])
    rhs_jac = ca.Function("rhs_jac", [tm, xm, pm], [ca.densify(jx)], ["t", "x", "p"], ["J"])
    work_rate = ca.Function("work_rate", [tm, xm, pm], [quad], ["t", "x", "p"], ["work_rate"])
    outs = sys_dae.readout.call([tm, xm, none, pm])
    named = sys_dae.readout.name_out()           # a 3-D model's tip has its flapwise channels too (and twist)
    tips = [n for n in ("tip_ux", "tip_uy", "tip_vy", "tip_uz", "tip_vz", "tip_phi", "tip_phi_rate") if n in named]
    tip = ca.Function("tip", [tm, xm, pm], [outs[named.index(n)] for n in tips], ["t", "x", "p"], tips)
    return rhs, rhs_jac, tip, work_rate, sys_dae.readout


_FORM_DOC = {"implicit": "IDAS: x' = ode, 0 = alg, z = accelerations",
             "explicit": "CVODES: x' = ode = F(t, x, p), mass-matrix solve inside"}


def _layout_header(model: HubBeamModel, drive, gen: GeneratedFunctions, name: str) -> str:
    s = gen.sys_dae
    defaults = ", ".join(f"{v:.17g}" for v in s.parameters(model, drive))
    lines = [f"/* {name}.h: generated by symbeam (CasADi {ca.__version__} CodeGenerator).",
             f" * Model: {model.describe()}".replace("\n", "\n * "),
             f" * Form: {gen.form} ({_FORM_DOC[gen.form]})",
             " *",
             " * Calling convention (CasADi): int f(const casadi_real** arg, casadi_real** res,",
             " *   casadi_int* iw, casadi_real* w, int mem); sizes from f_work(); NULL inputs read as 0.",
             " * dae(t, x, z, p, u) -> (ode, alg, quad, zero); jac_dae(t, x, z, p, u, out_...) -> Jacobian",
             " * blocks jac_<out>_<in> (sparse, column compressed: see jac_dae_sparsity_out).",
             " *",
             f" * t : local time (s); the drive sees t + t_shift.  u: none.",
             f" * p[{len(s.p_names)}] (parameters; SYMBEAM_P_DEFAULTS the values this was generated with):",
             *(f" *   p[{i:3d}] = {nm}" for i, nm in enumerate(s.p_names)),
             (" * quad : none (the work of the hub torque is the last state)." if s.work_in_state
              else " * quad : rate of work of the hub torque (W)."),
             f" * readout(t, x, z, p) -> (q, qd, {', '.join(s.channels)})"
             + (" (beams: tip_ux, tip_uy, tip_vy of each beam in turn)." if "beams" in s.channels else "."),
             f" * x[{s.n_x}] (state layout):"]
    lines += [f" *   x[{i:3d}] = {nm}" for i, nm in enumerate(s.x_names)]
    if s.n_z:
        lines.append(f" * z[{s.n_z}] = accelerations of x[{s.n_x - s.n_z}..{s.n_x - 1}]'s coordinates"
                     " (d/dt of the rates)")
    lines += [" */", f"#define SYMBEAM_NX {s.n_x}", f"#define SYMBEAM_NZ {s.n_z}",
              f"#define SYMBEAM_NP {len(s.p_names)}", f"#define SYMBEAM_P_DEFAULTS {{{defaults}}}",
              "#define SYMBEAM_P_NAMES {" + ", ".join(f'"{nm}"' for nm in s.p_names) + "}",
              *(f"#define SYMBEAM_P_{nm.upper().replace('[', '_').replace(']', '')} {i}"
                for i, nm in enumerate(s.p_names)), ""]
    return "\n".join(lines)


def write_sources(model: HubBeamModel, drive, out: str | Path, gen: GeneratedFunctions) -> list[Path]:
    """Write ``<out>/<name>_dae.c`` (the equations), ``<name>_jac.c`` (their Jacobian and the
    readout) and ``<name>.h`` (``name`` = last part of ``out``) of ``gen`` (:func:`functions`).

    Returns the paths written. The header documents the state and parameter layout of ``model``
    moved by ``drive`` (its description, the parameters' values) and declares every exported
    function.
    """
    name = c_name(out)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    # the readout (the prescribed drive's torque is the hub row of the equations) shares the
    # cell functions the Jacobian is assembled from: written once, in the Jacobian's unit
    groups = (("dae", [gen.dae] + [h for h in gen.helpers if h.name() not in ("rhs_jac", "readout")]),
              ("jac", [gen.jac] + [h for h in gen.helpers if h.name() in ("rhs_jac", "readout")]))
    if gen.form == "explicit" and gen.sys_dae.cells:
        # solved from the implicit form, whose Jacobian (the mass matrix) the right-hand side
        # needs too: one translation unit, not the implicit form's code twice
        groups = (("dae", [gen.dae, gen.jac, *gen.helpers]),)
    decls = []
    for part, funs in groups:
        fname = f"{name}_{part}.c"
        cg = ca.CodeGenerator(fname, {"with_header": True, "prefix": f"{name}_{part}_"})
        for f in funs:
            cg.add(f)
        cwd = os.getcwd()
        try:
            os.chdir(out)
            cg.generate()
        finally:
            os.chdir(cwd)
        paths.append(out / fname)
        hdr = out / fname.replace(".c", ".h")
        decls.append(f'#include "{hdr.name}"')
        paths.append(hdr)
    header = out / f"{name}.h"
    header.write_text(f"#ifndef SYMBEAM_{name.upper()}_H\n#define SYMBEAM_{name.upper()}_H\n"
                      + _layout_header(model, drive, gen, name) + "\n".join(decls) + "\n#endif\n")
    paths.append(header)
    return paths


@dataclasses.dataclass(frozen=True)
class CompiledDAE:
    """A compiled DAE: the external Functions and what it cost to get them."""

    dae: ca.Function
    readout: ca.Function
    library: Path
    codegen_s: float
    cached: bool


_LOADED: dict[str, CompiledDAE] = {}


def _key(model: HubBeamModel, drive, sys_dae: SystemDAE, compiler: str, cells: bool) -> str:
    """The name of ``sys_dae``'s library (C from the cells' DAE when ``cells``), kept with the DAE."""
    key = sys_dae.cache.get(("library_key", compiler, cells))
    if key is None:
        key = (model_key(model, drive, sys_dae, compiler, cells)
               or library_key(sys_dae.function(), sys_dae.form + ("|cells" if cells else ""), compiler))
        sys_dae.cache[("library_key", compiler, cells)] = key
    return key


def cached_dae(model: HubBeamModel, drive, sys_dae: SystemDAE, cells: bool,
               directory: str | Path | None = None) -> CompiledDAE | None:
    """``sys_dae``'s compiled library (its C generated from the DAE assembled from cells when
    ``cells``) if this process has it or the cache holds it whole, loaded; ``None`` otherwise
    (then :func:`compiled_dae` builds it), without generating or compiling anything."""
    compiler = find_compiler()
    if compiler is None:
        return None
    key = _key(model, drive, sys_dae, compiler, cells)
    if key in _LOADED:
        return dataclasses.replace(_LOADED[key], codegen_s=0.0, cached=True)
    lib = _library(directory, key)
    if verified(lib) is not None:
        return None
    try:
        dae, readout = _load(lib, sys_dae)
    except RuntimeError:                      # another model's: compiled_dae rebuilds it, and says so
        return None
    _LOADED[key] = CompiledDAE(dae=dae, readout=readout, library=lib, codegen_s=0.0, cached=True)
    return _LOADED[key]


def compiled_dae(model: HubBeamModel, drive, sys_dae: SystemDAE, source: SystemDAE | None = None,
                 directory: str | Path | None = None) -> CompiledDAE | None:
    """``sys_dae``, the DAE of ``model`` moved by ``drive``, as compiled C, generated and compiled
    unless cached (:func:`symbeam.codegen.cache.load_or_build`).

    ``source``: the DAE the C is generated from, the same equations on ``sys_dae``'s layout
    (:func:`symbeam.assembly.dae.uses_cells` chooses whether they are assembled from cells;
    ``None``: ``sys_dae`` itself). A caller that builds the source only when it is needed asks
    :func:`cached_dae` first.

    Returns ``None`` (with a warning) when no C compiler is found or compiling fails; the
    caller then uses the CasADi virtual machine.
    """
    compiler = find_compiler()
    if compiler is None:
        warnings.warn("symbeam: no C compiler found (set $CC); running on the CasADi virtual machine",
                      RuntimeWarning, stacklevel=2)
        return None
    source = sys_dae if source is None else source
    found = cached_dae(model, drive, sys_dae, source.cells, directory)
    if found is not None:
        return found
    start = time.perf_counter()
    key = _key(model, drive, sys_dae, compiler, source.cells)
    lib = _library(directory, key)
    try:
        (dae, readout), loaded, cached = load_or_build(
            lib, lambda: _build(model, drive, source, lib.parent, lib, key, compiler),
            lambda path: _load(path, sys_dae), RuntimeError)
    except (subprocess.CalledProcessError, OSError) as err:
        detail = getattr(err, "stderr", "") or str(err)
        warnings.warn(f"symbeam: compiling the generated C in {lib.parent} failed ({detail.strip()[:300]}); "
                      "running on the CasADi virtual machine", RuntimeWarning, stacklevel=2)
        return None
    except RuntimeError as err:              # CasADi could not load it, or its layout is not this model's
        warnings.warn(f"symbeam: the compiled library {lib} cannot be used ({str(err).strip()[-200:]}); "
                      "running on the CasADi virtual machine", RuntimeWarning, stacklevel=2)
        return None
    result = CompiledDAE(dae=dae, readout=readout, library=loaded,
                         codegen_s=0.0 if cached else time.perf_counter() - start, cached=cached)
    _LOADED[key] = result
    return result


def _library(directory: str | Path | None, key: str) -> Path:
    """Where the library named ``key`` is kept: ``directory``, or the cache."""
    return (Path(directory) if directory is not None else cache_dir()) / f"symbeam_{key}.so"


def _load(lib: Path, sys_dae: SystemDAE) -> tuple:
    """The library's ``dae`` and ``readout``, loaded; RuntimeError if it cannot be or is another model's."""
    dae, readout = ca.external("dae", str(lib)), ca.external("readout", str(lib))
    _check_layout(dae, sys_dae)
    return dae, readout


def _build(model, drive, sys_dae: SystemDAE, directory: Path, lib: Path, key: str, compiler: str) -> None:
    """Generate and compile ``lib`` (moved into place atomically; its digest is the caller's)."""
    directory.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=directory) as tmp:
        sources = write_sources(model, drive, Path(tmp) / f"m{key[:8]}", functions(sys_dae))
        compile_library(sources, lib, compiler)


def _check_layout(dae: ca.Function, sys_dae: SystemDAE) -> None:
    """The loaded ``dae`` takes and gives what this model's DAE does (else RuntimeError)."""
    ref = sys_dae.function()
    for i in range(ref.n_in()):
        if dae.sparsity_in(i) != ref.sparsity_in(i):
            raise RuntimeError(f"input {ref.name_in(i)} of the library has another layout")
    for i in range(ref.n_out()):
        if dae.size_out(i) != ref.size_out(i):
            raise RuntimeError(f"output {ref.name_out(i)} of the library has another size")
