"""generated/: the plain-C program built with the system C compiler, against the library."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from symbeam import HubBeamModel, SpinUp, cases, simulate
from symbeam.codegen.generate import find_compiler
from symbeam.errors import real_number
from symbeam.limits import MAX_OUTPUT_TIMES

GENERATED = Path(__file__).resolve().parent.parent / "generated"
MODEL = "nspim21"
needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler found (set $CC): the generated "
                                "program is not built")


def build(tmp_path: Path, float_build: bool = False, src: Path = GENERATED / MODEL) -> Path:
    """Compile generated/ as its Makefile does (the model's units in ``src``, the integrator,
    main.c), with the system compiler alone (no make needed)."""
    cc, name = find_compiler(), src.name
    defs = ["-DSYMBEAM_FLOAT", "-Dcasadi_real=float"] if float_build else []
    objs = []
    for unit, opt in ((f"{name}_dae.c", "-O1"), (f"{name}_jac.c", "-O1"), ("symbeam_radau.c", "-O2")):
        obj = tmp_path / unit.replace(".c", ".o")
        flags = defs if unit != "symbeam_radau.c" else defs[:1]
        subprocess.run([cc, opt, *flags, "-c", str(src / unit), "-o", str(obj)], check=True, capture_output=True)
        objs.append(str(obj))
    exe = tmp_path / ("spinup_float" if float_build else "spinup")
    subprocess.run([cc, "-O2", *defs[:1], f"-I{src}", f'-DMODEL_HEADER="{name}_radau.h"', str(GENERATED / "main.c"),
                    *objs, "-lm", "-o", str(exe)], check=True, capture_output=True)
    return exe


@pytest.fixture(scope="module")
def programs(tmp_path_factory):
    """The program in double and in float, built once."""
    tmp = tmp_path_factory.mktemp("generated")
    return build(tmp), build(tmp, float_build=True)


def run(exe: Path, *args: str) -> tuple[np.ndarray, str]:
    out = subprocess.run([str(exe), *args], check=True, capture_output=True, text=True)
    rows = np.array([[float(v) for v in line.split()] for line in out.stdout.splitlines() if not line.startswith("#")])
    return rows, out.stderr


@needs_cc
def test_the_program_follows_the_library_at_every_printed_time(programs):
    """The 20 s spin-up (the header's parameters, default tolerances): every 0.1 s within 1e-4 m
    of the library's IDAS run (the library's own promise against a run at rtol 1e-10) in u_y
    and u_x, and within 1e-5 m of that tight run; other parameter values given on the command
    line follow the library with them (one set of sources for every value)."""
    exe = programs[0]
    case = cases.get("spinup-slow")
    rows, log = run(exe, "20")
    assert "steps" in log and rows.shape == (201, 3)
    model = HubBeamModel.build("nspim", 21, case.beam)
    lib = simulate(model, case.drive, t_end=20.0, dt=0.1, compiled=True, progress=False)
    tight = simulate(model, case.drive, t_end=20.0, dt=0.1, rtol=1e-10, atol=1e-12, compiled=True, progress=False)
    np.testing.assert_allclose(rows[:, 0], lib.t, atol=1e-9)
    assert np.abs(rows[:, 1] - lib["tip_uy"]).max() < 1e-4 and np.abs(rows[:, 2] - lib["tip_ux"]).max() < 1e-4
    assert np.abs(rows[:, 1] - tight["tip_uy"]).max() < 1e-5
    assert abs(rows[:, 1].min() - tight["tip_uy"].min()) < 1e-5          # the peak, about -0.535 m
    other, _ = run(exe, "3", "omega0=6", "E=50e9", "rho=3000")
    beam = case.beam.replace(E=50e9, rho=3000.0)
    ref = simulate(HubBeamModel.build("nspim", 21, beam), SpinUp(6.0, 15.0), t_end=3.0, dt=0.1, rtol=1e-10,
                   atol=1e-12, progress=False)
    assert np.abs(other[:, 1] - ref["tip_uy"]).max() < 1e-5


def refused(exe: Path, *args: str) -> str | None:
    """The program's one line on stderr if it refuses ``args`` (exit status 2, nothing printed
    on stdout), None if it runs them (status 0 or 1)."""
    out = subprocess.run([str(exe), *args], capture_output=True, text=True)
    if out.returncode != 2:
        assert out.returncode in (0, 1), (args, out.returncode, out.stderr)
        return None
    assert out.stdout == "" and len(out.stderr.strip().splitlines()) == 1, (args, out.stdout[:200], out.stderr)
    return out.stderr.strip()


def python_refuses(name: str, value: float) -> bool:
    """Whether the library refuses the parameter ``name`` of the program's model at ``value``:
    its Beam, its drive (``t_shift``, internal to the library, as any physical input)."""
    case = cases.get("spinup-slow")
    fields = {"J_h": "hub_inertia", "a": "hub_radius"}
    try:
        if name in ("omega0", "ts"):
            SpinUp(**{**{"omega0": case.drive.omega0, "ts": case.drive.ts}, name: value})
        elif name == "t_shift":
            real_number(value, name)
        else:
            case.beam.replace(**{fields.get(name, name): value})
    except ValueError:
        return True
    return False


@needs_cc
def test_bad_arguments_exit_2_with_one_line_naming_them(programs):
    exe = programs[0]
    assert "exit status" in refused(exe) and "usage" in refused(exe)
    for t_end in ("x", "0", "-1", "inf", "nan", "1e9", f"{MAX_OUTPUT_TIMES * 0.1 * 1.001:g}", "1s"):
        line = refused(exe, t_end)
        assert line and f"T_END={t_end} is not allowed" in line and str(MAX_OUTPUT_TIMES) in line, t_end
    assert "output steps" in refused(exe, "1e9")            # and the largest T_END passes to the next argument:
    assert "unknown parameter" in refused(exe, f"{MAX_OUTPUT_TIMES * 0.1:g}", "nonsense=1")
    for arg in ("E", "=3", "E=", "E=3x", "E==3"):
        assert f"bad argument '{arg}'" in refused(exe, "1", arg), arg
    line = refused(exe, "1", "nonsense=3")
    assert "unknown parameter 'nonsense'" in line and all(nm in line for nm in ("rtol", "atol", "E", "omega0", "t_shift"))
    for arg in ("rtol=-1", "rtol=0", "rtol=0.1", "rtol=nan", "atol=0", "atol=1e-17", "atol=1", "atol=inf"):
        assert f"{arg} is not allowed" in refused(exe, "1", arg), arg
    assert refused(exe, "0.1", "rtol=1e-2", "atol=1e-2") is None


@needs_cc
def test_every_parameter_is_refused_as_the_library_refuses_it(programs):
    """Each of p[] at the edges of what the library allows (its sign, zero, below 1e-30, past
    1e30, inf, nan): refused with its name, its value and the range exactly when Beam or the drive
    refuses it; otherwise the program goes on to the next argument (an unknown name, refused)."""
    exe = programs[0]
    header = (GENERATED / MODEL / f"{MODEL}.h").read_text()
    names = re.search(r"SYMBEAM_P_NAMES \{(.*)\}", header).group(1).replace('"', "").split(", ")
    assert "E" in names and "omega0" in names
    for name in names:
        for text in ("-1", "0", "1e-31", "1e-30", "2", "1e30", "1e31", "-1e31", "inf", "-inf", "nan"):
            line = refused(exe, "0.1", f"{name}={text}", "nonsense=1")
            assert ("unknown parameter 'nonsense'" not in line) == python_refuses(name, float(text)), (name, text, line)
            if "unknown parameter" not in line:
                assert f"{name}={text} is not allowed" in line and "1e+30" in line, line


@needs_cc
def test_float_build_at_loose_tolerances(programs):
    """Model functions in float (casadi_real float), the integrator in double. The roundoff of
    float in the stiff axial forces (E S ~ 5e6 N) swamps the error test at the default
    tolerances (the step collapses: see the guide); at rtol 1e-3, atol 1e-5 it runs, the tip
    within 3e-4 m of the double build at the default tolerances."""
    exe, exe_f = programs
    rows, _ = run(exe, "5")
    got, log = run(exe_f, "5", "rtol=1e-3", "atol=1e-5")
    assert got.shape == rows.shape and "steps" in log
    assert np.abs(got[:, 1] - rows[:, 1]).max() < 3e-4


def test_the_programs_integrator_is_the_librarys():
    """generated/ carries a copy of the integrator: the package's own (regenerate with
    ``symbeam codegen --basis nspim --nodes 21 --integrator --out generated/nspim21``)."""
    from symbeam.simulation.radau import SOURCE_DIR, SOURCES
    for name in SOURCES:
        assert (GENERATED / MODEL / name).read_text() == (SOURCE_DIR / name).read_text(), name


@needs_cc
def test_the_program_of_a_3d_model_prints_the_flapwise_tip_of_the_library(tmp_path):
    """``symbeam codegen --3d --gravity-vector 0,0,-9.81 --integrator``, built with main.c: a
    fourth column ``tip_uz``, the library's run (from rest, the beam falling under its weight
    while the hub spins up) to 1e-4 m."""
    from symbeam.cli import main
    out = tmp_path / "spatial9"
    assert main(["codegen", "--3d", "--gravity-vector", "0,0,-9.81", "--nodes", "9", "--integrator",
                 "--out", str(out)]) == 0
    rows, _ = run(build(tmp_path, src=out), "2")
    beam = cases.get("spinup-slow").beam.replace(gravity_z=-9.81)
    lib = simulate(HubBeamModel.build("nspim", 9, beam, dims=3), SpinUp(4.0, 15.0), t_end=2.0, dt=0.1,
                   rtol=1e-10, atol=1e-12, progress=False)
    assert rows.shape == (21, 4) and lib["tip_uz"].min() < -0.5
    assert np.abs(rows[:, 3] - lib["tip_uz"]).max() < 1e-4 and np.abs(rows[:, 1] - lib["tip_uy"]).max() < 1e-4
