"""A structure from a TOML file (the command line's ``--structure FILE.toml``).

The schema, every key checked (an unknown or wrong key is named in the error)::

    dims = 3               # optional: 3 for the 3-D model (else the command line's, 2 without --3d)
    gravity = [0, 0, -9.81]  # optional, 3-D: gravity's vector in the inertial frame (Z the hub axis)
    [hub]
    inertia = 5.0          # J_h, kg m^2 (prescribed drives ignore it)
    gravity = 9.81         # optional, m/s^2 (else the command line's --gravity), and gravity_angle (rad)
    [[beam]]               # one table per beam, in order
    angle = 0.0            # mount angle alpha_k, rad
    precone = 0.05         # optional, 3-D: the axis raised from the plane of rotation, rad
    radius = 0.5           # hub radius a_k at the root, m
    length = 10.0          # and rho, S, I, E as for --length --rho --S --I --E
    basis = "fem"          # optional, else the command line's --basis and size
    elements = 16          # or nodes / modes
    model = "exact"        # optional, else the command line's --model
    tip_mass = 2.0         # optional: tip_inertia, tip_offset, axial_damping, bending_damping
    J = 1e-8               # optional, 3-D: the section's frame, J and G (torsion), I_flap, I_p,
    G = 26e9               #   pitch (rad), pretwist (rad/m), tip_polar_inertia, tip_inertia_33/_12/_13/_23
                           #   (as symbeam.Beam's)

A beam's parameters not in its table are those of the command line's beam (``--beam`` and its
options); its size key must be its basis's (``nodes`` for NS-PIM, ``elements`` for FEM,
``modes`` for AMM).
"""

from __future__ import annotations

import math
from pathlib import Path

try:                                   # Python 3.11 has it; 3.10 the ``tomli`` package, its original
    import tomllib
except ModuleNotFoundError:            # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..bases import BASES, model_basis
from ..beam import Beam, gravity_fields
from ..errors import MAGNITUDE, bad_value
from ..limits import check_memory, model_bytes
from .structure import COUPLINGS, Mount, Structure

#: The keys of ``[hub]``: key -> Beam field.
HUB_KEYS = {"inertia": "hub_inertia", "gravity": "gravity", "gravity_angle": "gravity_angle"}
#: The keys of a ``[[beam]]`` of the section's frame, its Beam fields: of the 3-D model only (a
#: planar file refuses them, as a precone other than 0).
SECTION_KEYS = ("I_flap", "J", "G", "I_p", "pitch", "pretwist", "tip_polar_inertia", "tip_inertia_33", "tip_inertia_12",
                "tip_inertia_13", "tip_inertia_23")
#: The keys of a ``[[beam]]`` that are numbers: key -> Beam field (``angle`` is the mount's).
BEAM_NUMBERS = {"radius": "hub_radius", "length": "length", "rho": "rho", "S": "S", "I": "I", "E": "E",
                "tip_mass": "tip_mass", "tip_inertia": "tip_inertia", "tip_offset": "tip_offset",
                "axial_damping": "axial_damping", "bending_damping": "bending_damping", "precone": "precone",
                **{k: k for k in SECTION_KEYS}}
#: The size key of each basis.
SIZE_KEYS = {"nspim": "nodes", "fem": "elements", "amm": "modes"}
BEAM_KEYS = ("angle", *BEAM_NUMBERS, "basis", "model", *SIZE_KEYS.values())


def read_structure(path, beam: Beam, basis: str, size: int, coupling: str, dims: int = 2) -> Structure:
    """The :class:`~symbeam.model.structure.Structure` of the TOML file ``path``; ``beam``, ``basis``,
    ``size``, ``coupling`` and ``dims`` are what the file does not say (the command line's).

    Raises
    ------
    ValueError
        Naming the file, the table and the key that is unknown, missing or of a wrong value.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as err:
        raise bad_value("--structure", str(path), f"a TOML file in UTF-8 (byte {err.start} is 0x{err.object[err.start]:02x}; "
                        "save it as UTF-8)") from None
    except OSError as err:
        raise bad_value("--structure", str(path), f"a readable TOML file ({err.strerror or err})") from None
    except tomllib.TOMLDecodeError as err:
        raise bad_value("--structure", str(path), f"a TOML file ({err})") from None
    for key in data:
        if key not in ("hub", "beam", "dims", "gravity"):
            raise bad_value(f"{path.name}: table", key, "[hub] or [[beam]] (or the keys dims, gravity)")
    own = data.get("dims", dims)
    if own not in (2, 3) or isinstance(own, bool):
        raise bad_value(f"{path.name}: dims", own, "2 (the plane of rotation) or 3 (out of it too)")
    if dims == 3 and own == 2:
        raise bad_value(f"{path.name}: dims", own, "3, or no dims, with --3d (the command line asks for the 3-D model)")
    vector = {}
    if "gravity" in data:
        g = data["gravity"]
        if not isinstance(g, list) or len(g) != 3:
            raise bad_value(f"{path.name}: gravity", g, "a list of three numbers [gx, gy, gz], m/s^2")
        vector = gravity_fields(*(_number(f"{path.name}: gravity[{i}]", v) for i, v in enumerate(g)))
        if vector["gravity_z"] != 0 and own == 2:
            raise bad_value(f"{path.name}: gravity", g, "gz = 0 in a planar model (gravity along the hub axis "
                            "needs dims = 3 or --3d)")
    hub = data.get("hub", {})
    if not isinstance(hub, dict):
        raise bad_value(f"{path.name}: hub", hub, "a table [hub]")
    fields = {}
    for key, value in hub.items():
        if key not in HUB_KEYS:
            raise bad_value(f"{path.name}: [hub] key", key, f"one of {list(HUB_KEYS)}")
        fields[HUB_KEYS[key]] = _number(f"{path.name}: [hub] {key}", value, minimum=None if key == "gravity_angle" else 0.0)
    if vector and {"gravity", "gravity_angle"} & set(hub):
        raise bad_value(f"{path.name}: gravity", data["gravity"], "either the vector or [hub] gravity and gravity_angle")
    fields.update(vector)
    beams = data.get("beam")
    if not isinstance(beams, list) or not beams or not all(isinstance(b, dict) for b in beams):
        raise bad_value(f"{path.name}: beam", beams if beams is not None else "none",
                        "one table [[beam]] a beam, at least one")
    mounts = [_mount(f"{path.name}: [[beam]] {k + 1}", table, beam, basis, size, coupling)
              for k, table in enumerate(beams)]
    for k, (m, table) in enumerate(zip(mounts, beams)):
        if m.beam.precone and own == 2:
            raise bad_value(f"{path.name}: [[beam]] {k + 1} precone", table["precone"], "0 in a planar model (a "
                            "precone needs dims = 3 or --3d)")
        for key in table:
            if key in SECTION_KEYS and own == 2:
                raise bad_value(f"{path.name}: [[beam]] {k + 1} {key}", table[key], "left out of a planar model "
                                "(the section's frame, torsion and unequal bending stiffnesses, needs dims = 3 or --3d)")
    return Structure(tuple(mounts), **fields, dims=own)


def _number(where: str, value, minimum: float | None = None) -> float:
    """A key's number: finite, of physical size (:data:`~symbeam.errors.MAGNITUDE`), at least ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or abs(value) > MAGNITUDE or (minimum is not None and value < minimum):
        raise bad_value(where, value, "a finite number" + (f" >= {minimum:g}" if minimum is not None else "")
                        + f" of magnitude up to {MAGNITUDE:g}")
    return float(value)


def _mount(where: str, table: dict, beam: Beam, basis: str, size: int, coupling: str) -> Mount:
    for key in table:
        if key not in BEAM_KEYS:
            raise bad_value(f"{where} key", key, f"one of {list(BEAM_KEYS)}")
    name = table.get("basis", basis)
    if name not in BASES:
        raise bad_value(f"{where} basis", name, f"one of {sorted(BASES)}")
    model = table.get("model", coupling)
    if model not in COUPLINGS:
        raise bad_value(f"{where} model", model, f"one of {list(COUPLINGS)}")
    for other in set(SIZE_KEYS.values()) - {SIZE_KEYS.get(name)}:
        if other in table:
            raise bad_value(f"{where} {other}", table[other], f"only with basis {next(b for b, k in SIZE_KEYS.items() if k == other)!r} "
                            f"(this beam's basis is {name!r}: {SIZE_KEYS.get(name, 'its size')})")
    n = table.get(SIZE_KEYS.get(name, ""), size if name == basis or "basis" not in table else None)
    if n is None or isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise bad_value(f"{where} {SIZE_KEYS.get(name, 'size')}", n, "an integer >= 1 (the basis's size)")
    changes = {f: _number(f"{where} {k}", table[k]) for k, f in BEAM_NUMBERS.items() if k in table}
    angle = _number(f"{where} angle", table.get("angle", 0.0))
    try:                                 # the beam's own checks, said of this table
        own = beam.replace(**changes)
        made = model_basis(name, n, own.length)
        check_memory(SIZE_KEYS.get(name, "size"), n, model_bytes(made.n_axial + made.n_transverse),
                     f"{made.raw_dofs} raw DOFs; use fewer nodes, elements or modes")
        return Mount(own, made, model, angle)
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None
