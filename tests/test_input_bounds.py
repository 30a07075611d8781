"""Inputs of physical size, results that are finite, outputs proven writable before any work:
absurd-but-finite values refused up front naming the argument and the reason, a non-finite
result an error naming the inputs (never a table of NaN), a path that cannot be written
refused before the computation, for every command and output kind."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from symbeam import Beam, HermiteFEM, HubBeamModel
from symbeam.cli import main as cli_main
from symbeam.drive import SineTorque, SpinUp
from symbeam.errors import SymbeamError, real_number
from symbeam.analysis.closed_form import elastica
from symbeam.analysis.static import Load, solve_static

ROOT = Path(__file__).resolve().parents[1]


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("args, words", [
    (["static", "--q", "1e308"], "q=1e+308"),
    (["static", "--load", "tip-moment", "--moment", "1e308"], "end_moment=1e+308"),
    (["static", "--load", "tip-force", "--force=-1e308"], "end_force=-1e+308"),
    (["static", "--EI", "1e308"], "EI=1e+308"),
    (["static", "--EI", "1e-308"], "EI=1e-308"),
    (["static", "--length", "1e200"], "length=1e+200"),
    (["static", "--model", "exact", "--EA", "1e300"], "EA=1e+300"),
    (["spinup", "--omega0", "1e300", "--nodes", "5", "--t-end", "0.1"], "omega0=1e+300"),
    (["torque", "--tau0", "1e300", "--nodes", "5", "--t-end", "0.1"], "tau0=1e+300"),
    (["spinup", "--jh", "1e300", "--nodes", "5", "--t-end", "0.1"], "hub_inertia=1e+300"),
    (["spinup", "--E", "1e300", "--nodes", "5", "--t-end", "0.1"], "E=1e+300"),
    (["spinup", "--atol", "1e-300", "--nodes", "5", "--t-end", "0.1"], "atol=1e-300"),
])
def test_absurd_values_are_refused_up_front_with_the_bound(args, words, tmp_path, capsys):
    out = tmp_path / "out.json"
    assert cli_main([*args, "--json", str(out)]) == 2
    err = one_line(capsys)
    assert words in err and ("physical size" in err or "roundoff" in err)
    assert not out.exists()


def test_the_static_table_is_never_nan_and_large_finite_values_still_solve(capsys):
    """The bound keeps ``q L^4 / EI`` inside double precision: at its edge the linear solution is
    still the closed form ``q L^4 / (8 EI)`` (FEM's cubics hold it at the nodes)."""
    assert cli_main(["static", "--basis", "fem", "--q", "1e30", "--EI", "1e-30", "--length", "1e5"]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out.lower() and "inf" not in out.lower()
    tip = float(out.strip().splitlines()[-1].split()[1])
    assert tip == pytest.approx(1e30 * 1e20 / (8 * 1e-30), rel=1e-8)


def test_a_non_finite_static_result_is_an_error_naming_the_inputs(monkeypatch):
    basis = HermiteFEM(4, 2.0)
    monkeypatch.setattr(type(basis), "uniform_load", lambda self, q: np.full(self.n_transverse, np.inf))
    with pytest.raises(SymbeamError, match=r"not finite for EI=3, length=2, q=5"):
        solve_static(basis, 3.0, Load(q=5.0))


def test_the_elastica_beyond_double_precision_names_the_force():
    assert np.isfinite(elastica(np.array([1.0]), 300.0)[1]).all()
    with pytest.raises(ValueError, match=r"P=1e\+30 .*P L\^2 / EI <= 3"):
        elastica(np.array([1.0]), 1e30)


@pytest.mark.parametrize("value", [True, np.bool_(False), "7e10", [7e10], None, np.array([7e10])])
def test_the_api_refuses_what_is_not_a_real_number_naming_it(value):
    with pytest.raises(ValueError, match=r"^E="):
        Beam.named("wu-haug").replace(E=value)
    with pytest.raises(ValueError, match=r"^omega0="):
        SpinUp(omega0=value, ts=1.0)
    with pytest.raises(ValueError, match=r"^q="):
        Load(q=value)


@pytest.mark.parametrize("value", [np.float32(2.5), np.float64(2.5), np.int64(2), 2])
def test_the_api_takes_numpy_scalars(value):
    assert Beam.named("wu-haug").replace(E=value).E == float(value)
    assert SineTorque(tau0=value, tt=np.float32(1.0)).tau0 == float(value)
    assert Load(q=value).q == float(value)
    assert HermiteFEM(2, value).length == float(value)
    assert real_number(value, "x", 0.0, strict=True) == float(value)


def test_the_bound_is_the_magnitude_allowed_and_no_tighter():
    for ok in (1e30, -1e30, 1e-30, 0.0):
        real_number(ok, "x")
    real_number(1e-30, "x", 0.0, strict=True)
    for bad, kw in ((1.01e30, {}), (-1.01e30, {}), (0.99e-30, {"minimum": 0.0, "strict": True}),
                    (0.0, {"minimum": 0.0, "strict": True}), (-1.0, {"minimum": 0.0})):
        with pytest.raises(ValueError):
            real_number(bad, "x", **kw)


# --- outputs proven writable before the computation --------------------------------------
UNWRITABLE = "/proc/x/y"          # a folder that cannot be made, even by root


@pytest.mark.parametrize("args, flag, suffix", [
    (["static"], "--json", ".json"),
    (["spinup", "--nodes", "5", "--t-end", "0.1"], "--json", ".json"),
    (["spinup", "--nodes", "5", "--t-end", "0.1"], "--csv", ".csv"),
    (["spinup", "--nodes", "5", "--t-end", "0.1"], "--npz", ".npz"),
    (["spinup", "--nodes", "5", "--t-end", "0.1"], "--plot", ".png"),
    (["torque", "--nodes", "5", "--t-end", "0.1"], "--json", ".json"),
    (["modes", "--nodes", "5"], "--json", ".json"),
    (["modes", "--nodes", "5"], "--plot", ".png"),
    (["linearize", "--nodes", "5"], "--json", ".json"),
    (["optimize", "--angle", "1"], "--json", ".json"),
    (["optimize", "--angle", "1"], "--plot", ".png"),
    (["optimize", "--angle", "1"], "--robust-plot", ".png"),
    (["sweep", "spinup", "--omega0", "1:2:1", "--basis", "fem", "--elements", "2", "--t-end", "0.1"], "--json", ".json"),
    (["sweep", "spinup", "--omega0", "1:2:1", "--basis", "fem", "--elements", "2", "--t-end", "0.1",
      "--json", "@ok"], "--csv", ".csv"),
    (["sweep", "spinup", "--omega0", "1:2:1", "--basis", "fem", "--elements", "2", "--t-end", "0.1",
      "--json", "@ok"], "--plot", ".png"),
    (["codegen", "--basis", "fem", "--elements", "2"], "--out", ""),
])
def test_an_output_that_cannot_be_written_is_refused_before_any_work(args, flag, suffix, tmp_path, monkeypatch, capsys):
    import symbeam.model.hub_beam
    monkeypatch.setattr(symbeam.model.hub_beam.HubBeamModel, "__init__", lambda *a, **k: pytest.fail("computed first"))
    monkeypatch.setattr("symbeam.analysis.static.solve_static", lambda *a, **k: pytest.fail("computed first"))
    args = [str(tmp_path / "ok.json") if a == "@ok" else a for a in args]
    assert cli_main([*args, flag, UNWRITABLE + suffix]) == 2
    err = one_line(capsys)
    assert f"{flag}=" in err and "can be written" in err and "/proc/x" in err


def test_missing_folders_are_made_and_the_probe_leaves_nothing(tmp_path, capsys):
    out = tmp_path / "a" / "b" / "s.json"
    assert cli_main(["static", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["v"] and sorted(os.listdir(out.parent)) == ["s.json"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes a read-only file")
def test_a_read_only_file_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "ro.json"
    out.write_text("{}")
    out.chmod(0o444)
    assert cli_main(["static", "--json", str(out)]) == 2
    assert "can be written" in one_line(capsys)


# --- sizes refused before any expensive work -----------------------------------------------
@pytest.mark.parametrize("args", [
    ["spinup", "--basis", "amm", "--modes", "5000", "--t-end", "0.1"],
    ["torque", "--basis", "amm", "--modes", "5000", "--t-end", "0.1"],
    ["linearize", "--basis", "amm", "--modes", "5000"],
    ["codegen", "--basis", "amm", "--modes", "5000", "--out", "@tmp"],
    ["sweep", "spinup", "--omega0", "1:2:1", "--basis", "amm", "--modes", "5000", "--json", "@tmp/s.json"],
    ["modes", "--basis", "amm", "--modes-basis", "5000"],
])
def test_too_many_assumed_modes_are_refused_before_their_shapes_are_tabulated(args, tmp_path, monkeypatch, capsys):
    from symbeam.bases import AssumedModes
    monkeypatch.setattr(AssumedModes, "__init__", lambda *a, **k: pytest.fail("the modes were tabulated first"))
    args = [a.replace("@tmp", str(tmp_path / "g")) for a in args]
    assert cli_main(args) == 2
    err = one_line(capsys)
    assert "modes=5000" in err and "at most 40" in err


def test_the_modal_analysis_of_an_impossible_size_is_refused_before_the_derivation(monkeypatch, capsys):
    import symbeam.analysis.modal.studies as studies
    monkeypatch.setattr(studies, "sweep", lambda *a, **k: pytest.fail("derived first"))
    assert cli_main(["modes", "--nodes", "5000"]) == 2
    err = one_line(capsys)
    assert "GiB needed" in err and "dense" in err
    assert cli_main(["modes", "--nodes", "5000", "--gamma", "0"]) == 2      # one spin rate too


LIMITED = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (int(sys.argv[1]), resource.RLIM_INFINITY))
from symbeam.limits import address_space_left, memory_bytes
from symbeam.cli import main
left = address_space_left()
print(left, memory_bytes())
sys.exit(main(sys.argv[2:]))
"""


def test_the_memory_estimate_honours_the_address_space_limit():
    """Under ``ulimit -v`` 4 GiB a 3000-node model (about 7.5 GiB) is refused at once, naming
    the limit; without the limit's share the check allows 80 % of the RAM and would let it run."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("SYMBEAM_MEMORY_GIB", None)
    p = subprocess.run([sys.executable, "-c", LIMITED, str(4 * 2**30), "spinup", "--nodes", "3000", "--t-end", "0.1"],
                       capture_output=True, text=True, env=env, timeout=120)
    left, allowed = map(int, p.stdout.split()[:2])
    assert 0 < left < 4 * 2**30 and allowed == int(0.8 * left)
    assert p.returncode == 2 and "ulimit -v" in p.stderr and "nspim" in p.stderr


# --- the same checks on every path -------------------------------------------------------
@pytest.mark.parametrize("out", ["1st", "a.b", "a b", "x+y", "-dash", "_x", "a--b"])   # CasADi refused the last three
def test_codegen_out_must_end_in_a_c_name_before_any_work(out, tmp_path, monkeypatch, capsys):
    import symbeam.cli.commands.codegen as cmd
    monkeypatch.setattr(cmd, "model_from", lambda *a, **k: pytest.fail("derived first"))
    assert cli_main(["codegen", "--basis", "fem", "--elements", "2", "--out", str(tmp_path / out)]) == 2
    err = one_line(capsys)
    assert "--out=" in err and "C name" in err and not (tmp_path / out).exists()


def test_codegen_api_refuses_a_folder_that_is_no_c_name(tmp_path):
    from symbeam.codegen.generate import write_sources
    from symbeam.codegen.compiler import c_name
    assert c_name(tmp_path / "wu-haug_2") == "wu_haug_2"
    with pytest.raises(ValueError, match=r"^out=.*C name"):
        write_sources(None, None, tmp_path / "2x", None)


@pytest.mark.parametrize("solver", ["idas", "cvodes"])
def test_every_solver_refuses_a_zero_hub_inertia_on_nspim_at_the_start(solver):
    from symbeam import HubBeamModel, simulate
    beam = Beam.named("wu-haug").replace(hub_inertia=0.0)
    with pytest.raises(ValueError, match="counter-rotation"):
        simulate(HubBeamModel.build("nspim", 5, beam), SineTorque(), t_end=0.1, solver=solver, progress=False)
    # with the inertia back, the explicit form starts and runs
    res = simulate(HubBeamModel.build("nspim", 5, beam.replace(hub_inertia=1.0)), SineTorque(), t_end=0.1,
                   solver=solver, progress=False)
    assert res["theta"][-1] > 0


def test_a_missing_cc_is_reported_once_with_the_fallback(monkeypatch):
    import warnings
    import shutil
    from symbeam.codegen import compiler
    monkeypatch.setenv("CC", "/no/such/cc-i24")
    monkeypatch.setattr(compiler, "_REPORTED", set())
    fallback = next((shutil.which(n) for n in ("cc", "gcc", "clang") if shutil.which(n)), None)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        assert compiler.find_compiler() == fallback
        assert compiler.find_compiler() == fallback
    assert len(seen) == 1 and "/no/such/cc-i24" in str(seen[0].message)
    assert (f"using {fallback}" if fallback else "no other C compiler") in str(seen[0].message)
    monkeypatch.setenv("CC", fallback or "cc")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compiler.find_compiler()                 # a $CC that exists: no word


@pytest.mark.parametrize("make", [lambda v: __import__("symbeam").NSPIM(v, 1.0),
                                  lambda v: HermiteFEM(v, 1.0),
                                  lambda v: __import__("symbeam").AssumedModes(v, 1.0)])
def test_a_bool_is_not_a_size(make):
    with pytest.raises(ValueError, match="True"):
        make(True)
    make(np.int64(3))


def test_simulate_takes_numpy_scalars_and_refuses_bools_strings_lists_none():
    from symbeam import HubBeamModel, simulate
    from symbeam.drive import PrescribedSpin
    model = HubBeamModel.build("fem", 2)
    res = simulate(model, SpinUp(omega0=np.float32(1.0), ts=np.int64(1)), t_end=np.float32(0.5),
                   dt=np.float32(0.25), rtol=np.float32(1e-6), atol=np.float64(1e-8), progress=False)
    # the spin-up law's angle at t = 0.5 = Ts / 2: Omega0 / Ts (t^2 / 2 - (Ts / 2 pi)^2 (1 - cos pi))
    assert res["theta"][-1] == pytest.approx(0.125 - 2 / (4 * np.pi**2), rel=1e-5)
    for name in ("t_end", "dt", "rtol", "atol"):
        for bad in (True, "1", [1.0], None):
            with pytest.raises(ValueError, match=f"^{name}="):
                simulate(model, SpinUp(), **{"t_end": 0.5, "dt": 0.25, name: bad}, progress=False)
    with pytest.raises(ValueError, match="^omega="):
        simulate(model, PrescribedSpin(True), t_end=0.5, progress=False)
    assert simulate(model, PrescribedSpin(np.float32(2.0)), t_end=0.5, dt=0.25, progress=False)["omega"][-1] == 2.0


def test_a_hub_rate_beyond_the_bars_wave_speed_is_refused_naming_the_drive():
    """The limit is the rate at which the tip moves at ``sqrt(E / rho)`` (624 rad/s on the Wu &
    Haug beam); a spin-up that reaches it within the run, or a torque whose impulse would give the
    rigid system more, is refused up front; one within it runs."""
    from symbeam import HubBeamModel, simulate
    from symbeam.simulation.checks import spin_limit
    beam = Beam.named("wu-haug")
    limit = spin_limit(beam)
    assert limit == pytest.approx(np.sqrt(68.952e9 / 2766.7) / 8.0)
    model = HubBeamModel.build("fem", 2, beam)
    # SpinUp reaches Omega0 at ts: with ts = t_end the run's peak is omega0 itself
    with pytest.raises(ValueError, match=r"^drive=SpinUp.*at most 624 rad/s .*reaches 630"):
        simulate(model, SpinUp(omega0=1.01 * limit, ts=0.2), t_end=0.2, dt=0.05, progress=False)
    with pytest.raises(ValueError, match=r"^drive=SineTorque.*rigid system"):
        # the impulse over the half period tt / 2 is tau0 tt / pi; J = J_h + the beam's
        J = 1.0 + beam.beam_inertia
        simulate(model, SineTorque(tau0=1.1 * limit * J * np.pi / 0.2, tt=0.2), t_end=0.1, dt=0.01,
                 progress=False)
    # the rates of the run count: a spin-up to twice the limit over 10 s, run for 0.2 s, is far below it
    res = simulate(model, SpinUp(omega0=2 * limit, ts=10.0), t_end=0.2, dt=0.05, progress=False)
    assert 0 < res["omega"][-1] < 0.01 * limit


def test_the_static_command_beyond_the_elastica_warns_and_keeps_its_solution(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert cli_main(["static", "--model", "exact", "--load", "tip-force", "--force", "400", "--basis", "fem",
                     "--dofs", "12", "--json", str(out)]) == 0
    err = one_line(capsys)
    assert "warning" in err and "no exact reference" in err and "P=400" in err
    d = json.loads(out.read_text())
    assert d["v_exact"] is None and np.isfinite(d["v"]).all()
    assert d["v"][-1] > 0.9 and d["u"][-1] < -0.85       # bent nearly along the force: tip near (0.08, 0.96) L


@pytest.mark.parametrize("command", [["static"], ["spinup", "--nodes", "5", "--t-end", "0.1"]])
def test_a_folder_that_exists_but_takes_no_file_is_refused_by_the_probe(command, monkeypatch, capsys):
    """``/proc`` exists and even root may not create a file in it: only trying shows it."""
    import symbeam.model.hub_beam
    monkeypatch.setattr(symbeam.model.hub_beam.HubBeamModel, "__init__", lambda *a, **k: pytest.fail("computed first"))
    monkeypatch.setattr("symbeam.analysis.static.solve_static", lambda *a, **k: pytest.fail("computed first"))
    assert cli_main([*command, "--json", "/proc/y.json"]) == 2
    err = one_line(capsys)
    assert "--json='/proc/y.json'" in err and "can be written" in err


@pytest.mark.parametrize("args, words", [
    (["linearize", "--about", "spin", "--omega", "1e300"], "--omega=1e+300 is not allowed: |Omega| <= 624 rad/s"),
    (["linearize", "--about", "spin", "--omega", "nan"], "--omega=nan is not allowed: a finite number"),
    (["optimize", "--angle", "1", "--time", "6", "--robust", "E=1:1:3"], "robust='E=1:1:3' is not allowed: NAME=LO:HI:COUNT"),
    (["optimize", "--angle", "1", "--time", "6", "--robust", "E=0.9:1.1:0"], ", COUNT an integer in 1..27"),
    (["optimize", "--angle", "1", "--time", "6", "--robust", "E=0:1:3"], ", LO a finite factor > 0"),
])
def test_the_newer_commands_refuse_bad_input_naming_the_option(args, words, tmp_path, capsys):
    """Identical robust copies (300 IPOPT iterations, nothing written), a robust count of 0 named
    by its internal name, a spin past the bar's wave speed (a singular tangent stiffness, exit 1):
    each is bad input now, exit 2, one line naming the option and what is allowed."""
    assert cli_main([*args, "--nodes", "3"]) == 2
    assert words in one_line(capsys)


def test_the_spin_limit_of_a_steady_state_is_the_tip_speed_at_the_bars_wave_speed():
    """``sqrt(E / rho) / (a + L)`` of the Wu-Haug beam, computed here: just below it a steady
    state is looked for, just above it the spin rate is refused."""
    from symbeam.analysis.modal.spin import spin_rate
    model = HubBeamModel.build("nspim", 3)
    b = model.beam
    top = (b.E / b.rho) ** 0.5 / (b.hub_radius + b.length)
    assert spin_rate(model, 0.999 * top, None) == 0.999 * top
    with pytest.raises(ValueError, match=r"^Omega=.*\|Omega\| <= 624"):
        spin_rate(model, 1.001 * top, None)
    with pytest.raises(ValueError, match=r"^gamma="):
        spin_rate(model, None, 1.001 * top / b.omega_ref)


def test_an_overdamped_model_and_an_unconverged_optimum_are_said_plainly(tmp_path, capsys):
    """``modes --bending-damping 1e8``: no bending mode oscillates (it answered "an integer in
    [1, 0]" of an internal count); ``optimize --max-time 0.001``: IPOPT's last iterate is written,
    marked partial, and stderr says so (it exited 1 with nothing on stderr)."""
    assert cli_main(["modes", "--bending-damping", "1e8", "--nodes", "5"]) == 2
    assert "--modes=3 is not allowed: none: no bending mode of this model oscillates" in one_line(capsys)
    assert cli_main(["modes", "--nodes", "5", "--modes", "9", "--gamma", "0"]) == 2
    assert "an integer in [1, 4] (the bending modes of this model that oscillate)" in one_line(capsys)
    out = tmp_path / "o.json"
    assert cli_main(["optimize", "--angle", "1", "--time", "6", "--nodes", "5", "--max-time", "0.001", "--quiet",
                     "--baselines", "none", "--json", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "IPOPT stopped at Maximum_WallTime_Exceeded" in err[0] and "last iterate" in err[0]
    data = json.loads(out.read_text())
    assert data["partial"] is True and data["status"] == "Maximum_WallTime_Exceeded"
