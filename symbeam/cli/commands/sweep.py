"""``symbeam sweep``: a spin-up or torque case over a grid of parameters, one derivation and
(``--compiled``) one library for all of them.

    symbeam sweep spinup --basis nspim --nodes 21 --omega0 2:20:2 --E 20e9,50e9,68.952e9 --json out.json

Each axis is a comma list (``20e9,50e9``) or a range ``start:stop:step`` (``stop`` included);
the points are their Cartesian product (the beam's own axes include its tip body, damping and
gravity: ``--tip-mass 0:4:1``, ``--bending-damping``, ``--gravity 9.81``). One row a point: its parameters, the peak tip
deflection, the residual amplitude over the case's window (after the manoeuvre), the final hub
angle, ``ok`` or ``failed`` with the error, and the wall time. A failing point is recorded and
the sweep goes on; an existing ``--json`` file is resumed (its ``ok`` points are skipped).
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import sys
from pathlib import Path

import numpy as np

from ...bases import BASES
from ...beam import NAMED_BEAMS, TERMS, Beam
from ...model.energies import COUPLINGS, DEFAULT_COUPLING
from ...errors import MAGNITUDE, Interrupted, bad_value
from ...limits import MAX_SWEEP_POINTS
from ...analysis.sweep import ModelSpec, model_for, sweep
from ._common import basis_size, executor_from, output_paths, plot_suffixes

#: The axes of each kind of sweep: command-line option -> (parameter, what it moves).
AXES = {"spinup": {"omega0": "omega0", "ts": "ts"}, "torque": {"tau0": "tau0", "tt": "tt"}}
BEAM_AXES = {"E": "E", "rho": "rho", "S": "S", "I": "I", "jh": "hub_inertia", "hub_radius": "hub_radius",
             "tip_mass": "tip_mass", "tip_inertia": "tip_inertia", "tip_offset": "tip_offset",
             "axial_damping": "axial_damping", "bending_damping": "bending_damping", "gravity": "gravity",
             "gravity_angle": "gravity_angle", "precone": "precone", "gravity_z": "gravity_z",
             "I_flap": "I_flap", "J": "J", "G": "G", "Ip": "I_p", "pitch": "pitch", "pretwist": "pretwist"}
#: The axes of the section's frame (torsion, unequal bending stiffnesses: ``--3d``).
SECTION_AXES = ("I_flap", "J", "G", "Ip", "pitch", "pretwist")
#: The axes of the 3-D model only (``--3d``).
SPATIAL_AXES = ("precone", "gravity_z") + SECTION_AXES
DEFAULTS = {"spinup": {"omega0": 4.0, "ts": 15.0}, "torque": {"tau0": 10.0, "tt": 10.0}}


def axis_values(name: str, text: str) -> list[float]:
    """``a,b,c`` or ``start:stop:step`` (stop included) as a list of numbers: finite, of physical
    size (:data:`~symbeam.errors.MAGNITUDE`), at most :data:`~symbeam.limits.MAX_SWEEP_POINTS` of them."""
    option = f"--{name.replace('_', '-')}"
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if not all(math.isfinite(v) and abs(v) <= MAGNITUDE for v in (start, stop, step)) or step <= 0 \
                    or stop < start:
                raise ValueError
            count = math.floor((stop - start) / step + 0.5) + 1
            if count > MAX_SWEEP_POINTS:
                raise bad_value(option, text, f"at most {MAX_SWEEP_POINTS} points (this range has {count})")
            values = [float(v) for v in np.round(start + step * np.arange(count), 12)]
        else:
            values = [float(v) for v in text.split(",") if v.strip()]
        if not values or not all(math.isfinite(v) and abs(v) <= MAGNITUDE for v in values):
            raise ValueError
        return values
    except ValueError as err:
        if str(err).startswith(option):
            raise
        raise bad_value(option, text, f"a comma list of finite numbers or start:stop:step with step > 0 "
                                      f"(magnitudes up to {MAGNITUDE:g})") from None


def check_axes(kind: str, beam: Beam, axes: dict, texts: dict) -> None:
    """Every value of every axis allowed for what it moves (the beam's parameter, the drive's),
    and the grid within :data:`~symbeam.limits.MAX_SWEEP_POINTS`: refused before any point runs,
    naming the option (a point would otherwise fail on its own, as a row)."""
    from ...drive import SineTorque, SpinUp
    drive = SpinUp if kind == "spinup" else SineTorque
    for name, values in axes.items():
        for v in values:
            try:
                if name in BEAM_AXES:
                    beam.replace(**{BEAM_AXES[name]: v})
                else:
                    drive(**{**DEFAULTS[kind], name: v})
            except ValueError as err:
                raise bad_value(f"--{name.replace('_', '-')}", texts[name],
                                f"values allowed for {BEAM_AXES.get(name, name)}, not {v:g} ({err})") from None
    count = math.prod(len(v) for v in axes.values())
    if count > MAX_SWEEP_POINTS:
        raise bad_value("axes", " x ".join(f"{len(v)} {n}" for n, v in axes.items()),
                        f"at most {MAX_SWEEP_POINTS} points in all (the grid has {count})")


def _check_sections(spec: ModelSpec, axes: dict, texts: dict) -> None:
    """Every combination of the section's axes a structure the model can carry (a torsional
    stiffness wherever the section needs one, a model with the section's frame): refused before any
    point runs, naming the options."""
    from ...bases import model_basis
    from ...model.structure import Structure
    basis = model_basis(spec.basis, spec.size, spec.beam.length, "cantilever")
    for combo in itertools.product(*axes.values()):
        try:
            beam = spec.beam.replace(**{BEAM_AXES[n]: v for n, v in zip(axes, combo)})
            Structure.single(beam, basis, spec.coupling, spec.dims)
        except ValueError as err:
            given = " ".join(f"--{n.replace('_', '-')} {texts[n]}" for n in axes)
            raise bad_value("the section's axes", given, f"values every point's section allows ({err})") from None


def point(spec: ModelSpec, kind: str, t_end: float, dt: float, compiled: bool, **params) -> dict:
    """One point: the case's figures (module level: it is sent to the workers)."""
    from ...drive import SineTorque, SpinUp
    from ...simulation.simulate import simulate
    beam = spec.beam.replace(**{BEAM_AXES[k]: v for k, v in params.items() if k in BEAM_AXES})
    model = model_for(ModelSpec(spec.basis, spec.size, beam, spec.coupling, spec.terms, spec.dims))
    drive_params = {**DEFAULTS[kind], **{k: v for k, v in params.items() if k in AXES[kind]}}
    drive = SpinUp(**drive_params) if kind == "spinup" else SineTorque(**drive_params)
    res = simulate(model, drive, t_end=t_end, dt=dt, progress=False, compiled=compiled)
    start = drive.ts if kind == "spinup" else drive.tt
    inside = res.window(start, t_end).any()
    return {"peak_tip_uy": float(np.abs(res["tip_uy"]).max()),
            "residual_amplitude": float(res.amplitude("tip_uy", start, t_end)) if inside else None,
            "final_theta": float(res["theta"][-1]), "compiled": bool(res.meta["compiled"]),
            **({"peak_tip_uz": float(np.abs(res["tip_uz"]).max())} if spec.dims == 3 else {}),
            **({"peak_tip_phi": float(np.abs(res["tip_phi"]).max())} if "tip_phi" in res.channels else {})}


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="a spin-up or torque case over a grid of parameters",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("kind", choices=sorted(AXES), help="the case: spinup (omega0, ts) or torque (tau0, tt)")
    g = p.add_argument_group("axes (a comma list or start:stop:step; the Cartesian product is swept)")
    for name in ("omega0", "ts", "tau0", "tt", *BEAM_AXES):
        g.add_argument(f"--{name.replace('_', '-')}", dest=name, metavar="VALUES")
    d = p.add_argument_group("model")
    d.add_argument("--basis", default="nspim", choices=sorted(BASES))
    d.add_argument("--nodes", type=int)
    d.add_argument("--elements", type=int)
    d.add_argument("--modes", type=int)
    d.add_argument("--model", default=DEFAULT_COUPLING, choices=COUPLINGS)
    d.add_argument("--3d", dest="spatial", action="store_true",
                   help="the 3-D model (flapwise bending; the axes --precone, --gravity-z and the section's --I-flap, "
                        "--J, --G, --Ip, --pitch, --pretwist need it)")
    d.add_argument("--beam", default="wu-haug", choices=sorted(NAMED_BEAMS))
    d.add_argument("--length", type=float, help="beam length in m (structural: one model)")
    r = p.add_argument_group("run")
    r.add_argument("--t-end", type=float, default=20.0)
    r.add_argument("--dt", type=float, default=0.01)
    r.add_argument("--compiled", action="store_true", help="generated C (one library for every point)")
    r.add_argument("--workers", type=int, default=1, help="local processes (default 1: in this process)")
    r.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (instead of --workers)")
    o = p.add_argument_group("output")
    o.add_argument("--json", metavar="PATH", required=True, help="one row a point (resumed if it exists)")
    o.add_argument("--csv", metavar="PATH")
    o.add_argument("--plot", metavar="PNG", help="peak tip deflection against the first axis")
    p.set_defaults(func=run)


def run(args) -> int:
    output_paths(args, {"json": (), "csv": (), "plot": plot_suffixes})
    axes = {name: axis_values(name, getattr(args, name)) for name in (*AXES[args.kind], *BEAM_AXES)
            if getattr(args, name) is not None}
    other = [n for n in AXES["torque" if args.kind == "spinup" else "spinup"] if getattr(args, n) is not None]
    if other:
        raise bad_value(f"--{other[0]}", getattr(args, other[0]), f"an axis of {args.kind} ({sorted(AXES[args.kind])})")
    if not axes:
        raise bad_value("axes", "none", f"at least one of --{', --'.join(list(AXES[args.kind]) + list(BEAM_AXES))}")
    if args.workers < 1:
        raise bad_value("--workers", args.workers, "an integer >= 1")
    beam = Beam.named(args.beam) if args.length is None else Beam.named(args.beam).replace(length=args.length)
    check_axes(args.kind, beam, axes, {name: getattr(args, name) for name in axes})
    # the terms an axis moves are in the one derivation of every point (a tip mass from 0 too)
    terms = {t for t, fields in TERMS.items() for name in axes if BEAM_AXES.get(name) in fields.values()}
    for name in SPATIAL_AXES:
        if name in axes and not args.spatial and np.any(np.asarray(axes[name]) != 0):
            why = "the section's frame is 3-D" if name in SECTION_AXES else "it moves the beam out of the plane of rotation"
            raise bad_value(f"--{name.replace('_', '-')}", getattr(args, name), f"0 without --3d ({why}: add --3d)")
    dims = 3 if args.spatial else 2
    spec = ModelSpec(args.basis, basis_size(args), beam, args.model, tuple(terms), dims)
    _check_sections(spec, {n: v for n, v in axes.items() if n in SECTION_AXES},
                    {name: getattr(args, name) for name in axes})
    path = Path(args.json)
    args.case = {"kind": args.kind, "basis": args.basis, "size": spec.size, "model": args.model, "beam": args.beam,
                 "length": beam.length, "t_end": args.t_end, "dt": args.dt, "axes": sorted(axes),
                 **({"dims": 3} if dims == 3 else {})}
    rows = _resumed(path, args.case)
    done = {tuple(sorted(r["parameters"].items())) for r in rows if r["status"] == "ok"}
    rows = [r for r in rows if r["status"] == "ok"]
    names = list(axes)
    grid = [dict(zip(names, combo)) for combo in np.array(np.meshgrid(*axes.values(), indexing="ij")).reshape(
        len(names), -1).T.tolist()]
    todo = [pt for pt in grid if tuple(sorted(pt.items())) not in done]
    print(f"symbeam sweep: {len(grid)} points, {len(grid) - len(todo)} done, {len(todo)} to run "
          f"({spec.label()}, model {spec.coupling})", file=sys.stderr, flush=True)
    fixed = {"spec": spec, "kind": args.kind, "t_end": args.t_end, "dt": args.dt, "compiled": args.compiled}
    batch = max(1, args.workers) * 2
    try:
        with executor_from(args) as ex:
            for i in range(0, len(todo), batch):
                try:
                    res = sweep(point, todo[i:i + batch], fixed=fixed, executor=ex, on_error="keep")
                except Interrupted as err:           # the batch's finished points are kept
                    rows += _rows(err.partial, finished=True) if err.partial is not None else []
                    raise
                rows += _rows(res)
                _write(path, rows, args, complete=False)
                print(f"symbeam sweep: {min(i + batch, len(todo))} / {len(todo)} points", file=sys.stderr, flush=True)
    except KeyboardInterrupt:                        # every output with the rows finished so far
        stop = Interrupted(f"{len(rows)} of {len(grid)} points")
        stop.written = _outputs(path, rows, names, args, complete=False)
        raise stop from None
    failed = sum(r["status"] != "ok" for r in rows)
    _outputs(path, rows, names, args, complete=True)
    print(f"wrote {path} ({len(rows)} rows, {failed} failed)")
    for out in (args.csv, args.plot):
        if out:
            print(f"wrote {out}")
    return 0


def _rows(res, finished: bool = False) -> list:
    """The rows of a :class:`~symbeam.analysis.sweep.SweepResult` (of an interrupted one with
    ``finished``: its points that ran to their end, ok or failed)."""
    rows = []
    for pt, value, run_, err in zip(res.points, res.values, res.runs, res.errors):
        if finished and isinstance(err, KeyboardInterrupt):
            continue
        rows.append({"parameters": pt, "status": "ok" if err is None else "failed",
                     "error": None if err is None else f"{type(err).__name__}: {err}",
                     "seconds": None if run_ is None else run_.seconds, **(value or {})})
    return rows


def _outputs(path: Path, rows: list, names: list, args, complete: bool) -> list[str]:
    """Write ``rows`` to --json (marked partial unless ``complete``), --csv and --plot; the paths."""
    _write(path, rows, args, complete)
    written = [str(path)]
    if args.csv:
        _csv(Path(args.csv), rows, names)
        written.append(args.csv)
    if args.plot:
        _plot(Path(args.plot), rows, names)
        written.append(args.plot)
    return written


def _resumed(path: Path, case: dict) -> list:
    """The rows of an earlier sweep of the same ``case`` in ``path`` to resume (none if there is
    no file): a file that is not such a sweep, or a sweep of another case (kind, basis, size,
    model, beam, times, axes), is refused rather than its rows reused under this case."""
    if not path.exists():
        return []
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        rows = data["rows"]
        if not (isinstance(rows, list) and all(isinstance(r, dict) and isinstance(r.get("parameters"), dict)
                                               and "status" in r for r in rows)):
            raise TypeError
    except (OSError, UnicodeDecodeError, ValueError, TypeError, KeyError) as err:
        why = f"line {err.lineno}: {err.msg}" if isinstance(err, json.JSONDecodeError) else "not a sweep's rows"
        raise bad_value("--json", str(path), f"a sweep file of symbeam to resume, or a new path ({why})") from None
    old = data.get("case")
    if old != case:
        differ = sorted(k for k in case if (old or {}).get(k) != case[k])
        raise bad_value("--json", str(path), "a sweep of this case to resume, or a new path (the file's differs in "
                        + (", ".join(f"{k}: {(old or {}).get(k)!r} there, {case[k]!r} here" for k in differ)
                           if old else "having no case recorded") + ")")
    return rows


def _write(path: Path, rows: list, args, complete: bool) -> None:
    """The sweep's JSON, ``"partial": true`` until every point has its row (a resume runs the rest)."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    data = {"kind": args.kind, "basis": args.basis, "model": args.model, "case": args.case, "rows": rows}
    tmp.write_text(json.dumps(data if complete else {**data, "partial": True}, indent=1))
    tmp.replace(path)


def _csv(path: Path, rows: list, names: list) -> None:
    fields = ["peak_tip_uy", "residual_amplitude", "final_theta", "status", "error", "seconds"]
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names + fields)
        for r in rows:
            w.writerow([r["parameters"].get(n) for n in names] + [r.get(k) for k in fields])


def _plot(path: Path, rows: list, names: list) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ok = [r for r in rows if r["status"] == "ok"]
    x, other = names[0], names[1] if len(names) > 1 else None
    fig, ax = plt.subplots(figsize=(6, 4))
    for value in sorted({r["parameters"].get(other) for r in ok}, key=lambda v: (v is None, v)):
        sel = sorted((r for r in ok if r["parameters"].get(other) == value), key=lambda r: r["parameters"][x])
        ax.plot([r["parameters"][x] for r in sel], [r["peak_tip_uy"] for r in sel], "o-",
                label=f"{other} = {value:g}" if other else None)
    ax.set_xlabel(x)
    ax.set_ylabel("peak |tip u_y| (m)")
    if other:
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
