"""Arguments and output shared by the simulation subcommands (``spinup``, ``torque``)."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import tempfile
from pathlib import Path

from ...bases import BASES
from ...beam import NAMED_BEAMS, Beam, gravity_fields
from ...analysis.cases import PAPER_SIZES
from ...model.energies import COUPLINGS, DEFAULT_COUPLING, PAPER_COUPLING
from ...analysis.equilibrium import static_equilibrium
from ...errors import Interrupted, SimulationError, bad_value
from ...limits import MAX_OUTPUT_TIMES, check_memory
from ...model.hub_beam import HubBeamModel
from ...simulation.simulate import AUTO, SOLVERS, simulate
from ...model.structure_file import read_structure

#: The flag that sets each basis's size.
SIZE_FLAGS = {"nspim": "nodes", "fem": "elements", "amm": "modes"}


def output_path(flag: str, value, suffixes: tuple[str, ...] = ()) -> Path | None:
    """``value`` as an output path, proven writable before any computation: not empty, not a
    directory, its suffix one of ``suffixes`` (when given), its folder made (as the writers would)
    and a probe file created and removed in it; an existing file must be writable."""
    if value is None:
        return None
    if str(value).strip() == "":
        raise bad_value(flag, str(value), "a file name (not empty)")
    path = Path(value)
    if path.is_dir():
        raise bad_value(flag, str(value), "a file name, not a directory")
    if suffixes and path.suffix.lower() not in suffixes:
        raise bad_value(flag, str(value), f"a file name ending in one of {', '.join(suffixes)}")
    folder = path.absolute().parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder, prefix=".symbeam-probe-"):
            pass
        if path.exists() and not os.access(path, os.W_OK):
            raise PermissionError(f"{path} is read-only")
    except OSError as err:
        reason = err.strerror or str(err)
        raise bad_value(flag, str(value), f"a path that can be written (trying it in {folder}: {reason})") from None
    return path


def output_paths(args, flags: dict) -> dict[str, Path]:
    """The requested outputs among ``flags`` (attribute -> allowed suffixes, or a function giving
    them, called only when the output is asked for: :func:`plot_suffixes` imports matplotlib),
    each checked by :func:`output_path`; the same file twice is refused."""
    out = {}
    for name, suffixes in flags.items():
        value = getattr(args, name, None)
        if value is not None and callable(suffixes):
            suffixes = suffixes()
        path = output_path(f"--{name.replace('_', '-')}", value, suffixes)
        if path is not None:
            if path.resolve() in {p.resolve() for p in out.values()}:
                raise bad_value(f"--{name}", str(path), "a file not also given to another output")
            out[name] = path
    return out


def plot_suffixes() -> tuple[str, ...]:
    """The figure formats matplotlib writes (``.png``, ``.pdf``, ``.svg``, ...)."""
    from matplotlib.figure import Figure
    return tuple(f".{k}" for k in Figure().canvas.get_supported_filetypes())


def write_all(outputs: dict, writers: dict) -> list[str]:
    """Call ``writers[name](path)`` for every output; returns the paths written."""
    written = []
    for name, path in outputs.items():
        writers[name](path)
        written.append(str(path))
    return written


def write_json(path: Path, data, **dumps) -> None:
    """``data`` as JSON (``json.dumps(data, **dumps)``) to ``path``, its folder made."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, **dumps))


def keep_partial(err: BaseException, outputs: dict, writers_of) -> None:
    """Write the ``partial`` result an error carries to every requested output, marked as
    partial, and note the files on the error (``err.written``) for the CLI's message."""
    partial = getattr(err, "partial", None)
    if partial is None or not outputs:
        return
    status = "interrupted" if isinstance(err, KeyboardInterrupt) else "failed"
    partial = partial.marked(status, " ".join(str(err).split())) if hasattr(partial, "marked") else partial
    err.written = write_all(outputs, writers_of(partial))


def check_output_grid(flag: str, value, span: float, dt: float, columns: int, runs: int, hint: str) -> None:
    """Refuse ``flag=value`` before any work when ``runs`` simulations over ``span`` s, kept with
    ``columns`` numbers at each output time (``dt`` apart), would exceed the output times one
    simulation may have (:data:`~symbeam.limits.MAX_OUTPUT_TIMES`, the rule of ``simulate``'s
    ``t_end / dt``) or the memory (:func:`~symbeam.limits.check_memory`: twice the results, for
    the integrator's copy)."""
    times = span / dt + 1
    if span / dt > MAX_OUTPUT_TIMES:
        raise bad_value(flag, value, f"at most {MAX_OUTPUT_TIMES} output times of {dt:g} s in a simulation "
                                     f"({span:.6g} s asks for {times:.3g}); {hint}")
    check_memory(flag, value, 2 * 8.0 * runs * times * columns, hint)


#: Seconds a Dask scheduler (``--scheduler``) is given to answer before it is called unreachable.
SCHEDULER_TIMEOUT = 10


def executor_from(args: argparse.Namespace):
    """The executor of ``--scheduler`` (a Dask cluster, connected within :data:`SCHEDULER_TIMEOUT`
    s) or of ``--workers`` (local processes; 1: this process, no executor), as a context manager
    that closes it; an unreachable scheduler or a bad count is refused naming the option."""
    from ...analysis.sweep import process_pool
    if args.scheduler:
        if args.workers != 1:
            raise bad_value("--workers", args.workers, "1 (the default) with --scheduler: the cluster has its workers")
        try:
            from distributed import Client
        except ImportError:
            raise bad_value("--scheduler", args.scheduler,
                            "an address used with Dask installed (pip install 'symbeam[distributed]')") from None
        try:
            client = Client(args.scheduler, timeout=SCHEDULER_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as err:
            raise bad_value("--scheduler", args.scheduler, f"the address of a running Dask scheduler "
                                                           f"(connecting failed: {err})") from None
        return _dask_executor(client)
    if args.workers < 1:
        raise bad_value("--workers", args.workers, "an integer >= 1")
    return process_pool(args.workers) if args.workers > 1 else contextlib.nullcontext()


@contextlib.contextmanager
def _dask_executor(client):
    try:
        yield client.get_executor()
    finally:
        client.close()


#: The options of a beam's terms (a tip body, damping, gravity): option -> (Beam field, help).
TERM_OPTIONS = {"tip_mass": ("tip_mass", "mass m_t of a rigid body at the tip, kg"),
                "tip_inertia": ("tip_inertia", "its rotary inertia J_t about its centre, kg m^2"),
                "tip_offset": ("tip_offset", "distance d_t of its centre beyond the tip along the end tangent, m"),
                "axial_damping": ("axial_damping", "Kelvin-Voigt damping d_eps of the axial strain, N s"),
                "bending_damping": ("bending_damping", "Kelvin-Voigt damping d_K of the curvature, N m^2 s "
                                                       "(a bending mode gets zeta = d_K omega / (2 E I))"),
                "gravity": ("gravity", "gravity g in the plane of motion, m/s^2 (along -Y: the hub angle 0 "
                                       "is horizontal)"),
                "gravity_angle": ("gravity_angle", "direction of gravity, rad counter-clockwise from -Y")}
#: The options of the section's frame, of the 3-D model only (torsion, unequal bending
#: stiffnesses: a twist field): option -> (Beam field, help).
SECTION_OPTIONS = {"I_flap": ("I_flap", "flapwise second moment of area in m^4, about the section's axis g2 (default "
                                        "--I, which is then the lagwise one)"),
                   "J": ("J", "torsion constant in m^4 (with --G the torsional stiffness G J: a twist field)"),
                   "G": ("G", "shear modulus in Pa"),
                   "Ip": ("I_p", "polar moment of the section in m^4, its torsional inertia rho I_p per length "
                                 "(default I + I_flap)"),
                   "pitch": ("pitch", "the root section's principal axes turned about the beam's axis, rad"),
                   "pretwist": ("pretwist", "a linear pretwist of the principal axes, rad/m (the exact model)"),
                   "tip_polar_inertia": ("tip_polar_inertia", "the tip body's rotary inertia about the end tangent, "
                                                              "kg m^2 (J_11 of its tensor in the end section's axes)"),
                   **{f"tip_inertia_{ij}": (f"tip_inertia_{ij}", f"J_{ij} of the tip body's inertia tensor in the end "
                                            "section's axes d1, d2, d3, kg m^2" + (" (default --tip-inertia, J_22)"
                                                                                  if ij == "33" else ""))
                      for ij in ("33", "12", "13", "23")}}


def add_beam_arguments(p: argparse.ArgumentParser, default: str | None = "wu-haug",
                       title: str = "beam (Wu & Haug by default") -> argparse._ArgumentGroup:
    """``--beam NAME`` and ``--length --rho --S --I --E --jh --hub-radius``, each overriding the
    named beam (``default``; ``None``: the beam of the command's case), the terms' options
    (:data:`TERM_OPTIONS`: ``--tip-mass --tip-inertia --tip-offset --axial-damping
    --bending-damping --gravity --gravity-angle``), ``--3d`` with its options and the section's
    (:data:`SECTION_OPTIONS`: ``--I-flap --J --G --Ip --pitch --pretwist --tip-polar-inertia`` and the tip body's
    ``--tip-inertia-33 --tip-inertia-12 --tip-inertia-13 --tip-inertia-23``)."""
    b = p.add_argument_group(f"{title}; each option overrides the named beam; --length and the mesh are "
                             "structural, the rest are parameters of one derivation)")
    b.add_argument("--beam", default=default, choices=sorted(NAMED_BEAMS),
                   help="named beam (default " + (default or "the case's") + ")")
    b.add_argument("--length", type=float, help="beam length L in m")
    b.add_argument("--rho", type=float, help="density in kg/m^3")
    b.add_argument("--S", type=float, help="cross-section area in m^2")
    b.add_argument("--I", "--I-lag", dest="I", type=float,
                   help="second moment of area in m^4 (the lagwise one, about the section's axis g3, with --I-flap)")
    b.add_argument("--E", type=float, help="Young's modulus in Pa")
    b.add_argument("--jh", "--hub-inertia", dest="jh", type=float, help="hub inertia J_h in kg m^2")
    b.add_argument("--hub-radius", type=float, help="hub radius a in m")
    for option, (_, text) in TERM_OPTIONS.items():
        b.add_argument(f"--{option.replace('_', '-')}", dest=option, type=float, metavar="G" if option == "gravity" else None,
                       help=text)
    s = p.add_argument_group("out of the plane of rotation")
    s.add_argument("--3d", dest="spatial", action="store_true",
                   help="the 3-D model: the beams bend out of the plane of rotation (flapwise) as well")
    s.add_argument("--precone", type=float, metavar="RAD",
                   help="the beam's axis raised from the plane of rotation towards the hub axis, rad (needs --3d)")
    s.add_argument("--gravity-vector", metavar="GX,GY,GZ",
                   help="gravity as a vector of the inertial frame, m/s^2, Z the hub axis (needs --3d unless GZ = 0; "
                        "in place of --gravity and --gravity-angle)")
    t = p.add_argument_group("the section's frame (needs --3d; a twist field with --J and --G, models exact and "
                             "first-order)")
    for option, (_, text) in SECTION_OPTIONS.items():
        t.add_argument(f"--{option.replace('_', '-')}", dest=option, type=float, help=text)
    return b


def three_numbers(flag: str, text: str, what: str) -> tuple[float, float, float]:
    """The comma-separated vector of ``flag``, three numbers; ``what``: their names, unit and an
    example for the message otherwise (``"GX,GY,GZ in m/s^2 (e.g. 0,0,-9.81)"``)."""
    try:
        parts = tuple(float(v) for v in text.split(","))
    except ValueError:
        parts = ()
    if len(parts) != 3:
        raise bad_value(flag, text, f"three numbers {what}")
    return parts


def spatial_fields(args) -> dict:
    """The beam fields of ``--precone``, ``--gravity-vector`` and :data:`SECTION_OPTIONS`, checked
    against ``--3d``."""
    fields, spatial = {}, getattr(args, "spatial", False)
    for option, (field, _) in SECTION_OPTIONS.items():
        value = getattr(args, option, None)
        if value is None:
            continue
        if not spatial:
            raise bad_value(f"--{option.replace('_', '-')}", value, "only with --3d (torsion and the section's frame "
                                                                     "are of the 3-D model: add --3d)")
        fields[field] = value
    if getattr(args, "precone", None) is not None:
        if not spatial and args.precone != 0:
            raise bad_value("--precone", args.precone, "0 without --3d (a precone tilts the beam out of the plane "
                                                       "of rotation: add --3d)")
        fields["precone"] = args.precone
    text = getattr(args, "gravity_vector", None)
    if text is not None:
        parts = three_numbers("--gravity-vector", text, "GX,GY,GZ in m/s^2 (e.g. 0,0,-9.81)")
        if getattr(args, "gravity", None) is not None or getattr(args, "gravity_angle", None) is not None:
            raise bad_value("--gravity-vector", text, "either --gravity-vector or --gravity and --gravity-angle")
        try:
            fields.update(gravity_fields(*parts))
        except ValueError as err:
            raise bad_value("--gravity-vector", text, f"three finite numbers of physical size ({err})") from None
        if fields["gravity_z"] != 0 and not spatial:
            raise bad_value("--gravity-vector", text, "GZ = 0 without --3d (gravity along the hub axis bends the "
                                                      "beam out of the plane of rotation: add --3d)")
    return fields


def add_structure_arguments(p: argparse.ArgumentParser) -> None:
    """``--structure FILE.toml``: several beams on the hub (:mod:`symbeam.model.structure_file`)."""
    p.add_argument("--structure", metavar="FILE.toml",
                   help="several beams on the hub from a TOML file ([hub] inertia; a [[beam]] table a beam: angle, "
                        "radius, length, rho, S, I, E, basis, nodes/elements/modes, model, tip_mass, tip_inertia, "
                        "tip_offset, axial_damping, bending_damping; in 3-D precone, I_flap, J, G, I_p, pitch, pretwist, "
                        "tip_polar_inertia, tip_inertia_33/_12/_13/_23); what a table leaves out is the command line's")


def add_discretisation_arguments(p: argparse.ArgumentParser) -> None:
    """``--basis``, its size (``--nodes``, ``--elements`` or ``--modes``: :func:`basis_size`) and ``--model``."""
    g = p.add_argument_group("discretisation")
    g.add_argument("--basis", default="nspim", choices=sorted(BASES), help="shape basis (default nspim)")
    g.add_argument("--nodes", type=int, help=f"NS-PIM nodes (default {PAPER_SIZES['nspim']})")
    g.add_argument("--elements", type=int, help=f"FEM elements (default {PAPER_SIZES['fem']})")
    g.add_argument("--modes", type=int, help=f"AMM modes (default {PAPER_SIZES['amm']})")
    g.add_argument("--model", default=DEFAULT_COUPLING, choices=COUPLINGS,
                   help=f"model of the hierarchy (default {DEFAULT_COUPLING}; the paper's: {PAPER_COUPLING})")


def add_simulation_arguments(p: argparse.ArgumentParser) -> None:
    """Basis, beam, integrator and output options."""
    add_discretisation_arguments(p)
    add_beam_arguments(p)
    add_structure_arguments(p)
    s = p.add_argument_group("integration")
    s.add_argument("--t-end", type=float, default=20.0, help="end time in s (default 20)")
    s.add_argument("--dt", type=float, default=0.01, help="output step in s (default 0.01)")
    s.add_argument("--solver", default=AUTO, choices=(AUTO,) + SOLVERS,
                   help="auto (default): radau with --compiled, idas otherwise; idas: implicit form; cvodes: "
                        "explicit; radau: Radau IIA in C (compiles the model)")
    s.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance (default 1e-6)")
    s.add_argument("--atol", type=float, default=1e-8,
                   help="absolute tolerance in m of beam displacement, m/s for rates (default 1e-8)")
    s.add_argument("--compiled", action="store_true",
                   help="run on the equations generated as C and compiled (cached; see symbeam codegen)")
    s.add_argument("--start", choices=("rest", "static"), default="rest",
                   help="rest: the undeformed beam at rest (gravity applied at t = 0; the default); static: "
                        "at rest in static equilibrium under gravity (the sagged start), the hub held at its angle")
    o = p.add_argument_group("output")
    o.add_argument("--json", metavar="PATH", help="write the time series as JSON")
    o.add_argument("--csv", metavar="PATH", help="write the scalar channels as CSV")
    o.add_argument("--npz", metavar="PATH", help="write everything as .npz")
    o.add_argument("--plot", metavar="PNG", help="write the tip-response plot")
    o.add_argument("--animate", metavar="PATH", help="write an animation of the moving structure (.gif; .mp4 "
                                                     "where ffmpeg is found): 3-D for --3d, in the plane otherwise")
    o.add_argument("--quiet", action="store_true", help="no progress on stderr")


def basis_size(args) -> int:
    """The size flag that belongs to ``args.basis``, or the paper's size; a size flag of
    another basis is an error."""
    for basis, other in SIZE_FLAGS.items():
        if basis != args.basis and getattr(args, other, None) is not None:
            raise bad_value(f"--{other}", getattr(args, other),
                            f"only with --basis {basis} (this run uses --basis {args.basis})")
    value = getattr(args, SIZE_FLAGS.get(args.basis, "nodes"))
    return PAPER_SIZES.get(args.basis, 11) if value is None else value


def beam_from(args, base: Beam | None = None) -> Beam:
    """The named beam (``--beam``, or ``base`` when none is named) with the given options
    overriding it."""
    options = (("length", "length"), ("rho", "rho"), ("S", "S"), ("I", "I"), ("E", "E"), ("hub_inertia", "jh"),
               ("hub_radius", "hub_radius"), *((field, option) for option, (field, _) in TERM_OPTIONS.items()))
    changes = {field: getattr(args, opt) for field, opt in options if getattr(args, opt, None) is not None}
    changes.update(spatial_fields(args))
    name = getattr(args, "beam", None)
    beam = Beam.named(name) if name is not None or base is None else base
    return beam.replace(**changes)


def model_from(args, base: Beam | None = None, size: int | None = None) -> HubBeamModel:
    """The model the arguments ask for: one beam (``--basis``, its size - ``size``, or
    :func:`basis_size`'s -, the beam options and ``--model``), or the structure of
    ``--structure FILE.toml`` with them as its defaults."""
    beam = beam_from(args, base)
    size = basis_size(args) if size is None else size
    dims = 3 if getattr(args, "spatial", False) else 2
    if getattr(args, "structure", None):
        return HubBeamModel.of(read_structure(args.structure, beam, args.basis, size, args.model, dims))
    return HubBeamModel.build(args.basis, size, beam, args.model, dims=dims)


#: The channels of the run commands' summary, its final and peak value: name, what, unit.
SUMMARY = (("tip_uy", "u_y", "m"), ("tip_uz", "u_z", "m"), ("tip_phi", "twist", "rad"))


def run_and_report(args, drive, window: tuple[float, float]) -> int:
    """Derive, simulate, print a summary and write the requested files (the part computed
    when the run fails or is interrupted, marked as partial)."""
    outputs = output_paths(args, {"json": (), "csv": (), "npz": (), "plot": plot_suffixes,
                                  "animate": (".gif", ".mp4")})
    if "animate" in outputs:                   # its writer here, before the run
        from ...simulation.animation import writer_for
        writer_for(outputs["animate"], "--animate")
    model = model_from(args)
    q0 = None
    if getattr(args, "start", "rest") == "static":
        if not model.layout.gravity:
            raise bad_value("--start", "static", "rest without gravity (--gravity G): at rest the undeformed "
                                                 "beam is in equilibrium already")
        q0, _ = static_equilibrium(model, theta=getattr(drive, "theta0", 0.0))
    try:
        res = simulate(model, drive, t_end=args.t_end, dt=args.dt, solver=args.solver, rtol=args.rtol,
                       atol=args.atol, progress=False if args.quiet else None, q0=q0,
                       compiled=getattr(args, "compiled", False))
    except (SimulationError, Interrupted) as err:
        keep_partial(err, outputs, _writers)
        raise
    t0, t1 = window
    inside = res.window(t0, t1).any()
    print(f"{model.describe().splitlines()[0]}")
    print(f"drive: {drive.describe()}; solver {res.meta['solver']}, rtol {args.rtol:g}, atol {args.atol:g}")
    rows = [("derive time (s)", f"{res.meta['derive_s']:.3f}"),
            ("simulate time (s)", f"{res.meta['simulate_s']:.3f}"),
            ("final hub angle (rad)", f"{res['theta'][-1]:.6f}"),
            ("final tip u_x (m)", f"{res['tip_ux'][-1]:.6e}")]
    shown = [(name, what, unit) for name, what, unit in SUMMARY if name in res.channels]
    for name, what, unit in shown:
        rows += [(f"final tip {what} ({unit})", f"{res[name][-1]:.6e}"), (f"max |tip {what}| ({unit})",
                                                                         f"{abs(res[name]).max():.6e}")]
    beams = res.beams
    if len(beams) > 1:                   # each beam's tip, in its own frame
        rows += [(f"beam {k + 1}: final tip {what} / max |{what}| ({unit})", f"{b[name][-1]:.6e} / "
                  f"{abs(b[name]).max():.6e}") for k, b in enumerate(beams) for name, what, unit in shown]
    if inside:
        rows.append((f"tip u_y amplitude {t0:g}-{t1:g} s (m)", f"{res.amplitude('tip_uy', t0, t1):.6e}"))
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"  {k:<{width}}  {v}")
    for path in write_all(outputs, _writers(res)):
        print(f"wrote {path}")
    return 0


def _writers(res) -> dict:
    return {"json": res.save_json, "csv": res.save_csv, "npz": res.save_npz, "plot": res.plot_tip,
            "animate": res.animate}
