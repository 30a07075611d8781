"""generated/: the plain-C program built with the system C compiler, against the library."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from symbeam import HubBeamModel, SpinUp, cases, simulate
from symbeam.codegen.generate import find_compiler

GENERATED = Path(__file__).resolve().parent.parent / "generated"
MODEL = "nspim21"
needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler found (set $CC): the generated "
                                "program is not built")


def build(tmp_path: Path, float_build: bool = False) -> Path:
    """Compile generated/ as its Makefile does (the model's units, the integrator, main.c),
    with the system compiler alone (no make needed)."""
    cc, src = find_compiler(), GENERATED / MODEL
    defs = ["-DSYMBEAM_FLOAT", "-Dcasadi_real=float"] if float_build else []
    objs = []
    for unit, opt in ((f"{MODEL}_dae.c", "-O1"), (f"{MODEL}_jac.c", "-O1"), ("symbeam_radau.c", "-O2")):
        obj = tmp_path / unit.replace(".c", ".o")
        flags = defs if unit != "symbeam_radau.c" else defs[:1]
        subprocess.run([cc, opt, *flags, "-c", str(src / unit), "-o", str(obj)], check=True, capture_output=True)
        objs.append(str(obj))
    exe = tmp_path / ("spinup_float" if float_build else "spinup")
    subprocess.run([cc, "-O2", *defs[:1], f"-I{src}", f'-DMODEL_HEADER="{MODEL}_radau.h"', str(GENERATED / "main.c"),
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


@needs_cc
def test_bad_arguments_exit_2(programs):
    exe = programs[0]
    for args in ([], ["x"], ["1", "nonsense=3"], ["1", "E"], ["1", "rtol=-1"]):
        out = subprocess.run([str(exe), *args], capture_output=True, text=True)
        assert out.returncode == 2 and out.stderr.strip(), args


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
