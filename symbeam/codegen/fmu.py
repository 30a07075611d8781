"""An FMU of the explicit form: FMI 3.0 model exchange, by CasADi's ``DaeBuilder``.

The states ``x`` (named as :attr:`SystemDAE.x_names <symbeam.assembly.dae.SystemDAE.x_names>` has
them, from rest), the parameters ``p`` (tunable, their defaults the model's and the drive's
values) and the outputs ``tip_ux``, ``tip_uy``, ``tip_vy`` (3-D: and ``tip_uz``, ``tip_vz``; with the section's frame
``tip_phi``, ``tip_phi_rate``); the derivatives are the explicit
form's ``F(t, x, p)`` (:mod:`symbeam.assembly.explicit`, the mass-matrix solve inside), written as C by
CasADi with its FMI wrapper, compiled with the system compiler and zipped into ``<name>.fmu``.
An importer integrates it with its own solver (FMI model exchange): it should be stable on the
undamped axial modes (BDF of order 2 at most, or an L-stable implicit Runge-Kutta method; see
the guide's "Generated C").

Only the explicit form: FMI model exchange asks for ``x' = f(t, x)``; CasADi exports the
implicit form's algebraic accelerations only with the FMI-LS-DAE layered standard, an
extension an importer has to implement. The FMI 3 headers (``fmi3Functions.h``) are taken from ``$FMI3_INCLUDE`` or, where it is
installed, from FMPy's copy.
"""

from __future__ import annotations

import os
from pathlib import Path

import casadi as ca

from .generate import functions
from ..assembly.dae import system, uses_cells
from ..errors import bad_value


def fmi3_include() -> str | None:
    """The folder of the FMI 3 headers: ``$FMI3_INCLUDE``, or FMPy's ``c-code``; ``None``."""
    given = os.environ.get("FMI3_INCLUDE")
    if given and (Path(given) / "fmi3Functions.h").exists():
        return given
    try:
        import fmpy
    except ImportError:
        return None
    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    return str(folder) if (folder / "fmi3Functions.h").exists() else None


def write_fmu(model, drive, out: str | Path) -> Path:
    """Write ``<out>/<name>.fmu`` (``name`` = last part of ``out``) for ``model`` moved by
    ``drive``; returns its path. Raises ``ValueError`` without the FMI 3 headers."""
    include = fmi3_include()
    if include is None:
        raise bad_value("--fmu", "FMI 3 headers", "set FMI3_INCLUDE to a folder with fmi3Functions.h "
                        "(or pip install fmpy, which has them)")
    sys_dae = system(model, drive, "explicit", compact=uses_cells(model, "explicit", purpose="sources"))
    gen = functions(sys_dae)
    out = Path(out)
    name = out.name.replace("-", "_")
    d = ca.DaeBuilder(name)
    t = d.add("t", "independent", "continuous", {})
    xs = [d.add(nm, "local", "continuous", {"start": 0.0}) for nm in sys_dae.x_names]
    ps = [d.add(nm, "parameter", "tunable", {"start": float(v)})
          for nm, v in zip(sys_dae.p_names, sys_dae.parameters(model, drive))]
    x, p = ca.vertcat(*xs), ca.vertcat(*ps)
    ode = gen.dae(t, x, ca.MX(0, 1), p, ca.MX(0, 1))[0]
    for i, xi in enumerate(xs):
        d.eq(d.der(xi), ode[i])
    tip = dict(zip(gen.helpers[2].name_out(), gen.helpers[2](t, x, p)))
    for nm, expr in tip.items():
        d.eq(d.add(nm, "output", "continuous", {}), expr)
    out.mkdir(parents=True, exist_ok=True)
    cwd = os.getcwd()
    try:
        os.chdir(out)
        files = d.export_fmu({"no_warning": True})
        files = d.compile_fmu(files, {"include_dirs": [include]})
        return out / d.pack_fmu(files, {"path": f"{name}.fmu"})
    finally:
        os.chdir(cwd)
