"""Reliability: one error path in the CLI, nothing computed lost, Ctrl-C honoured, sizes
bounded, inputs checked where they enter, a compiled-library cache that cannot hurt, sweeps
that keep every point."""

import json
import os
import signal
import subprocess
import sys
import threading
import warnings
from pathlib import Path

import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, NSPIM, simulate
from symbeam.bases import HermiteFEM
from symbeam.cli import main as cli_main
from symbeam.drive import AppliedTorque, PrescribedSpin, SineTorque, SpinUp
from symbeam.errors import Interrupted, SimulationError
from symbeam.analysis.sweep import ModelSpec, process_pool, sweep

ROOT = Path(__file__).resolve().parents[1]
BEAM = Beam.named("wu-haug")


def run_cli(*args, cwd=None):
    """The CLI in a subprocess: exit status, stdout, stderr."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run([sys.executable, "-m", "symbeam.cli", *args], capture_output=True, text=True,
                       env=env, cwd=cwd, timeout=120)
    return p.returncode, p.stdout, p.stderr


# --- 1. one error path ---------------------------------------------------------------
@pytest.mark.parametrize("args, status, words", [
    (["torque", "--jh", "0", "--nodes", "5", "--t-end", "0.1"], 2, "hub_inertia"),
    (["spinup", "--t-end", "1e308"], 2, "t_end/dt"),
    (["spinup", "--rtol", "0.999"], 2, "rtol"),
    (["spinup", "--atol", "0.5"], 2, "atol"),
    (["spinup", "--basis", "nspim", "--modes", "7"], 2, "--modes"),
    (["codegen", "--basis", "fem", "--nodes", "7", "--out", "x"], 2, "--nodes"),
    (["spinup", "--nodes", "100000"], 2, "GiB"),
    (["spinup", "--basis", "amm", "--modes", "100"], 2, "modes"),
    (["modes", "--gamma", "0:1e7:1"], 2, "--gamma"),
    (["spinup", "--json", ""], 2, "--json"),
    (["spinup", "--plot", "x.txt"], 2, "--plot"),
])
def test_cli_bad_input_is_one_line_naming_the_argument(args, status, words, capsys):
    assert cli_main(args) == status
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err and "Traceback" not in err


def test_cli_failure_is_status_1_with_partial_outputs_marked(tmp_path):
    out = tmp_path / "a"
    status, _, err = run_cli("spinup", "--omega0", "20", "--model", "zero", "--nodes", "5", "--t-end", "8",
                             "--dt", "0.1", "--quiet", "--json", f"{out}.json", "--csv", f"{out}.csv")
    lines = [ln for ln in err.strip().splitlines() if "warning" not in ln]
    assert status == 1 and len(lines) == 1 and "failed at t =" in lines[0] and "partial results" in lines[0]
    data = json.loads(Path(f"{out}.json").read_text())
    assert data["status"] == "failed" and "failed at t" in data["error"] and 0 < data["t"][-1] < 8
    csv = Path(f"{out}.csv").read_text().splitlines()
    assert csv[0].startswith("# status: failed") and len(csv) == len(data["t"]) + 2


def test_cli_checks_outputs_before_computing_and_debug_shows_the_traceback(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    status, out, err = run_cli("spinup", "--csv", str(tmp_path / "ok.csv"), "--json", str(blocker / "x.json"))
    assert status == 2 and "--json" in err and out == "" and not (tmp_path / "ok.csv").exists()
    status, _, err = run_cli("spinup", "--json", str(tmp_path), "--debug")
    assert status == 2 and "Traceback" in err and "not a directory" in err.splitlines()[-1]
    status, _, err = run_cli("spinup", "--npz", str(tmp_path / "r"), "--t-end", "0.05", "--nodes", "3")
    assert status == 0 and (tmp_path / "r").exists()          # written where asked, not r.npz


# --- 3. interrupts ----------------------------------------------------------------------
def _interrupt_after(seconds):
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def test_ctrl_c_during_a_compilation_leaves_no_compiler_running(tmp_path):
    """The compiler's children (cc1, as) go with it: a "compiler" that starts a long child and
    waits for it, interrupted after 0.5 s, leaves no child behind."""
    from symbeam.codegen.compiler import compile_library

    fake = tmp_path / "cc"
    fake.write_text(f"#!/bin/sh\nsleep 30 &\necho $! > {tmp_path}/child.pid\nwait\n")
    fake.chmod(0o755)
    src = tmp_path / "m_dae.c"
    src.write_text("int f(void) { return 0; }\n")
    timer = _interrupt_after(0.5)
    try:
        with pytest.raises(KeyboardInterrupt):
            compile_library([src], tmp_path / "m.so", str(fake))
    finally:
        timer.cancel()
    child = int((tmp_path / "child.pid").read_text())
    for _ in range(50):                       # SIGKILL is delivered at once; reaping may lag
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            break
        state = Path(f"/proc/{child}/stat").read_text().split()[2] if Path(f"/proc/{child}/stat").exists() else "X"
        if state == "Z":
            break
        threading.Event().wait(0.05)
    else:
        raise AssertionError(f"the compiler's child {child} is still running")


def test_ctrl_c_stops_a_simulation_with_its_partial_trajectory():
    """One integrator call: what it had written when Ctrl-C came is kept."""
    model = HubBeamModel.build("nspim", 11)
    simulate(model, SineTorque(), t_end=1.0, dt=0.1, progress=False)      # its integrator, built once
    timer = _interrupt_after(1.0)
    try:
        with pytest.raises(KeyboardInterrupt) as info:
            simulate(model, SineTorque(), t_end=2000.0, dt=0.1, progress=False)
    finally:
        timer.cancel()
    err = info.value
    assert isinstance(err, Interrupted) and err.partial.status == "interrupted"
    assert 0 < err.partial.t[-1] < 2000 and np.all(np.isfinite(err.partial["theta"]))


def test_ctrl_c_in_the_cli_writes_partial_output_and_exits_130(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-m", "symbeam.cli", "torque", "--nodes", "11", "--t-end", "2000",
                          "--dt", "0.1", "--quiet", "--json", str(tmp_path / "t.json")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    for _ in range(200):                  # until the run is integrating
        if p.poll() is not None:
            break
        try:
            p.wait(timeout=0.1)
        except subprocess.TimeoutExpired:
            pass
        if _ in (60,):
            p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130 and "interrupted at t =" in err and "Traceback" not in err
    assert json.loads((tmp_path / "t.json").read_text())["status"] == "interrupted"


def _interrupts(x):
    if x == 2:
        raise KeyboardInterrupt
    return x


def _dies(x):
    if x == 2:
        os._exit(3)
    return x


# --- 7. sweeps keep results -------------------------------------------------------------
def _fails(x):
    if x == 2:
        raise ArithmeticError("point 2")
    return 10 * x


def test_sweeps_keep_every_point_and_the_caller_chooses_to_raise():
    res = sweep(_fails, {"x": [1, 2, 3]}, on_error="keep")
    assert res.values == (10, None, 30) and res.failed == [1] and isinstance(res.errors[1], ArithmeticError)
    with pytest.raises(ArithmeticError) as info:
        sweep(_fails, {"x": [1, 2, 3]})
    assert info.value.sweep.values == (10, None, 30)
    with pytest.raises(Interrupted) as info:
        sweep(_interrupts, {"x": [1, 2, 3]})
    assert info.value.partial.values[0] == 1 and info.value.partial.failed == [1, 2]


def test_a_crashed_worker_loses_only_its_points():
    with process_pool(1) as ex:
        first = ex.submit(_dies, 1).result()          # the worker is up
        res = sweep(_dies, {"x": [1]}, executor=ex, on_error="keep")
    assert first == 1 and res.values == (1,)
    with process_pool(1) as ex:
        res = sweep(_dies, {"x": [1, 2]}, executor=ex, on_error="keep")
    assert res.failed and all(type(e).__name__ == "BrokenProcessPool" for e in res.errors if e is not None)


def test_a_campbell_diagram_keeps_the_good_spin_rates():
    from symbeam.analysis.modal import campbell
    d = campbell(ModelSpec("fem", 4), [0.0, 1e308, 2.0], 2)
    assert np.all(np.isfinite(d.omega_bar[[0, 2]])) and np.all(np.isnan(d.omega_bar[1]))
    assert d.errors[1] is not None and d.to_dict()["errors"][1]


# --- 4. sizes -----------------------------------------------------------------------------
@pytest.mark.parametrize("basis", [NSPIM(2001, 8.0), HermiteFEM(2000, 8.0)])
def test_shape_functions_are_stored_sparsely(basis):
    x = np.linspace(0, 8.0, 50001)
    for f in (basis.transverse_sparse, basis.axial_sparse):
        S = f(x)
        assert S.shape[0] == len(x) and S.nnz <= 4 * len(x)
    small = type(basis)(7, 8.0)
    xs = np.linspace(0, 8.0, 41)
    for d in (0, 1):
        assert np.array_equal(small.transverse_sparse(xs, d).toarray(), small.transverse(xs, d))



@pytest.mark.parametrize("basis,size,torque", [("fem", 100, False), ("nspim", 200, False), ("fem", 40, True),
                                               ("amm", 6, False)])
def test_the_newton_matrix_factorises_without_fill_at_any_step_size(basis, size, torque):
    """IDAS's Newton matrix ``[[-cj I, I, 0], [0, -cj I, I], [dalg/dq, dalg/dq', dalg/dz]]``
    factorised as CasADi's csparse does (natural order, the diagonal preferred down to 1e-8 of
    its column; SuperLU with those settings here): its factors are hardly larger than the
    matrix from tiny to long steps. Unscaled equations (stiffness entries above 1e8 cj) pivot off
    the diagonal and fill in (a spin-up on FEM 2,000 elements never ended); a hub acceleration
    ordered among the others (an applied torque couples it to all) spreads the band."""
    import casadi as ca
    import scipy.sparse as sps
    from scipy.sparse.linalg import splu
    from symbeam.assembly.dae import system
    model = HubBeamModel.build(basis, size, Beam.named("wu-haug"), "exact")
    drive = SineTorque(10.0, 10.0) if torque else SpinUp(4.0, 15.0)
    s = system(model, drive)
    d = s.dae
    J = ca.Function("J", [d["x"], d["z"], d["p"], d["t"]],
                    [ca.jacobian(ca.vertcat(d["ode"], d["alg"]), ca.vertcat(d["x"], d["z"]))])
    x0 = np.random.default_rng(3).normal(0.0, 1e-3, s.n_x) * s.x_scale
    A = J(x0, np.zeros(s.n_z), s.parameters(model, drive), 0.5)
    rows, cols = A.sparsity().get_triplet()
    A = sps.csc_matrix((np.array(A.nonzeros()).ravel(), (rows, cols)), shape=A.shape)
    for cj in (0.1, 10.0, 1e5):
        B = (A - sps.diags(np.r_[np.full(s.n_x, cj), np.zeros(s.n_z)])).tocsc()
        lu = splu(B, permc_spec="NATURAL", diag_pivot_thresh=1e-8, options={"SymmetricMode": False})
        assert (lu.L.nnz + lu.U.nnz) / B.nnz < 2.0, cj

@pytest.mark.parametrize("basis,size,coupling", [("nspim", 30, "exact"), ("fem", 12, "exact"),
                                                 ("nspim", 140, "full"), ("amm", 4, "first-order")])
def test_the_start_mass_matrix_is_the_hessian_of_the_kinetic_energy(basis, size, coupling):
    """The mass matrix of the consistent start, from a few products ``M v`` (a colouring of a
    banded pattern; one a column, in blocks of 256, when dense: 279 DOFs of the full model),
    equals ``d(dT/dq')/dq'`` formed by AD, at a deformed, moving state of a non-unit beam."""
    from symbeam.simulation.start import mass_matrix_at
    model = HubBeamModel.build(basis, size, Beam.named("wu-haug").replace(E=5e10, rho=2000.0, hub_radius=0.3), coupling)
    eom, rng = model.equations, np.random.default_rng(8)
    q, qd = rng.normal(0, 1e-2, model.n), rng.normal(0, 1e-1, model.n)
    M = mass_matrix_at(eom, q, qd, model.parameter_values, {}).toarray()
    ref = np.array(eom.mass_matrix(q, qd, model.parameter_values))
    assert M.shape == ref.shape and np.abs(M - ref).max() <= 1e-12 * np.abs(ref).max()


def test_impossible_sizes_are_refused_up_front_with_an_estimate(monkeypatch):
    monkeypatch.setenv("SYMBEAM_MEMORY_GIB", "1")
    with pytest.raises(ValueError, match=r"GiB needed"):
        HubBeamModel.build("nspim", 3000)
    with pytest.raises(ValueError, match="t_end/dt"):
        simulate(HubBeamModel.build("nspim", 3), SpinUp(), t_end=20.0, dt=1e-7)


# --- 5. validation ----------------------------------------------------------------------------
def test_inputs_are_checked_where_they_enter():
    model = HubBeamModel.build("nspim", 5)
    for kw, name in (({"rtol": 0.5}, "rtol"), ({"atol": 0.1}, "atol"), ({"rtol": float("nan")}, "rtol")):
        with pytest.raises(ValueError, match=name):
            simulate(model, SpinUp(), t_end=0.1, **kw)
    with pytest.raises(ValueError, match="drive"):
        simulate(model, PrescribedSpin(float("nan")), t_end=0.1)
    with pytest.raises(ValueError, match="drive.theta0"):
        simulate(model, AppliedTorque(1.0, theta0=float("inf")), t_end=0.1)
    with pytest.raises(ValueError, match="t = 0.05"):
        import casadi as ca
        simulate(model, AppliedTorque(lambda t: ca.if_else(t > 0.04, ca.inf, 0.0)), t_end=0.1)


def test_zero_hub_inertia_works_on_fem_and_is_refused_with_the_reason_on_nspim():
    beam = BEAM.replace(hub_inertia=0.0)
    res = simulate(HubBeamModel.build("fem", 3, beam), SineTorque(), t_end=0.2, progress=False)
    assert res["theta"][-1] > 0
    with pytest.raises(ValueError, match="counter-rotation"):
        simulate(HubBeamModel.build("nspim", 5, beam), SineTorque(), t_end=0.2)
    # with a hub radius the counter-rotation moves the beam: NS-PIM runs
    res = simulate(HubBeamModel.build("nspim", 5, beam.replace(hub_radius=0.5)), SineTorque(), t_end=0.2,
                   progress=False)
    assert res["theta"][-1] > 0


def test_results_outside_the_model_validity_are_flagged():
    """A deflection beyond 0.1 L is flagged in the small-slope models, not in the exact one."""
    soft = BEAM.replace(E=1e8)
    with pytest.warns(RuntimeWarning, match="small-slope"):
        res = simulate(HubBeamModel.build("nspim", 5, soft, "first-order"), SpinUp(4.0, 15.0), t_end=3.0,
                       dt=0.1, progress=False)
    assert any("beam length" in w for w in res.meta["warnings"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = simulate(HubBeamModel.build("nspim", 5, soft, "exact"), SpinUp(4.0, 15.0), t_end=3.0, dt=0.1,
                       progress=False)
    assert np.abs(res["tip_uy"]).max() > 0.1 * BEAM.length and res.meta["warnings"] == []
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert simulate(HubBeamModel.build("nspim", 5), SpinUp(), t_end=0.5).meta["warnings"] == []


# --- 6. the compiled-library cache -------------------------------------------------------------
CACHED_RUN = """
import json, sys, warnings
from symbeam import HubBeamModel, SpinUp, simulate
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    res = simulate(HubBeamModel.build("nspim", int(sys.argv[1])), SpinUp(), t_end=0.5, compiled=True,
                   solver=sys.argv[2])
print(json.dumps({"compiled": res.meta["compiled"], "solver": res.meta["solver"], "tip": res["tip_uy"].tolist(),
                  "warnings": [str(w.message) for w in caught]}))
"""


def _cached_run(nodes, cache, solver="idas"):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "SYMBEAM_CACHE": str(cache)}
    p = subprocess.run([sys.executable, "-c", CACHED_RUN, str(nodes), solver], capture_output=True, text=True,
                       env=env, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout)


def test_a_damaged_or_foreign_library_is_rebuilt_and_an_unusable_cache_falls_back(tmp_path):
    """Each run in a fresh process, as a user's next run would load the cache."""
    from symbeam.codegen import generate as codegen
    if codegen.find_compiler() is None:
        pytest.skip("no C compiler")
    ref = simulate(HubBeamModel.build("nspim", 3), SpinUp(), t_end=0.5)["tip_uy"]
    assert _cached_run(3, tmp_path)["compiled"] and _cached_run(4, tmp_path)["compiled"]
    models = [p for p in tmp_path.glob("symbeam_*.so") if not p.name.startswith("symbeam_radau_")]  # not the integrator
    assert len(models) == 2 and all(p.with_suffix(".sha256").exists() for p in models)
    lib3, lib4 = sorted(models, key=lambda p: p.stat().st_mtime)
    for damaged in (lib3.read_bytes()[:100], lib4.read_bytes()):       # truncated; another model's
        tmp = tmp_path / "damaged"
        tmp.write_bytes(damaged)
        os.replace(tmp, lib3)
        run = _cached_run(3, tmp_path)
        assert run["compiled"] and np.allclose(run["tip"], ref, atol=1e-9)
    blocker = tmp_path / "file"
    blocker.write_text("")
    run = _cached_run(3, blocker / "cache")               # a cache that cannot be made: a temporary one
    assert run["compiled"] and np.allclose(run["tip"], ref, atol=1e-9)
    assert [w for w in run["warnings"] if "cache" in w] == run["warnings"] and len(run["warnings"]) == 1
    assert str(blocker / "cache") in run["warnings"][0] and "cannot be written" in run["warnings"][0]


DAMAGES = {
    "truncated": lambda lib, other: lib.write_bytes(lib.read_bytes()[:100]),
    # a disk that filled while the library was written, its digest taken of what was written
    "truncated, its digest matching": lambda lib, other: (lib.write_bytes(lib.read_bytes()[:len(lib.read_bytes()) // 2]),
                                                          lib.with_suffix(".sha256").write_text(_sha(lib))),
    "garbage": lambda lib, other: lib.write_bytes(np.random.default_rng(1).bytes(20000)),
    "garbage, its digest matching": lambda lib, other: (lib.write_bytes(np.random.default_rng(2).bytes(20000)),
                                                        lib.with_suffix(".sha256").write_text(_sha(lib))),
    "empty": lambda lib, other: lib.write_bytes(b""),
    "another library's, with its digest": lambda lib, other: (lib.write_bytes(other.read_bytes()),
                                                              lib.with_suffix(".sha256").write_text(_sha(other))),
}


def _sha(path):
    import hashlib
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("damage", list(DAMAGES))
@pytest.mark.parametrize("kind", ["model", "integrator"])
def test_every_cached_library_damaged_is_rebuilt_in_place_with_one_warning(kind, damage, tmp_path):
    """The model's library and the Radau integrator's, each damaged as a disk, a crash or a copy
    would leave it: the next run (a fresh process) loads neither, rebuilds the one damaged in
    place with one warning naming it, and computes what the undamaged cache computed."""
    from symbeam.codegen.cache import verified
    from symbeam.codegen.compiler import find_compiler
    if find_compiler() is None:
        pytest.skip("no C compiler")
    first = _cached_run(3, tmp_path, "radau")
    assert first["compiled"] and first["solver"] == "radau" and first["warnings"] == []
    assert _cached_run(4, tmp_path, "radau")["warnings"] == []
    integrator, = tmp_path.glob("symbeam_radau_*.so")
    lib3, lib4 = sorted((p for p in tmp_path.glob("symbeam_m*.so")), key=lambda p: p.stat().st_mtime)
    target, other = (lib3, lib4) if kind == "model" else (integrator, lib3)
    DAMAGES[damage](target, other)
    run = _cached_run(3, tmp_path, "radau")
    assert run["compiled"] and run["solver"] == "radau" and np.allclose(run["tip"], first["tip"], atol=1e-12)
    assert len(run["warnings"]) == 1 and target.name in run["warnings"][0] and "rebuilding" in run["warnings"][0], \
        run["warnings"]
    assert verified(target) is None and verified(other) is None
    assert _cached_run(3, tmp_path, "radau")["warnings"] == []        # healed: the next run says nothing


def test_a_library_without_its_digest_is_rebuilt_quietly(tmp_path):
    """A library of a version that wrote no digest, or whose writer stopped between the two, is
    not known to be damaged: rebuilt and given its digest, without a warning."""
    from symbeam.codegen.cache import verified
    from symbeam.codegen.compiler import find_compiler
    if find_compiler() is None:
        pytest.skip("no C compiler")
    first = _cached_run(3, tmp_path, "radau")
    libs = sorted(tmp_path.glob("symbeam_*.so"))
    assert len(libs) == 2
    for lib in libs:
        lib.with_suffix(".sha256").unlink()
    run = _cached_run(3, tmp_path, "radau")
    assert run["warnings"] == [] and run["compiled"] and np.allclose(run["tip"], first["tip"], atol=1e-12)
    assert all(verified(lib) is None for lib in libs)


def test_a_reader_that_closes_the_pipe_ends_the_printing_not_the_run(tmp_path):
    """``symbeam spinup ... | head``: the summary's reader gone, the JSON is still written, exit 0,
    nothing on stderr (no 'Broken pipe' failure)."""
    out = tmp_path / "run.json"
    p = subprocess.Popen([sys.executable, "-m", "symbeam.cli", "spinup", "--basis", "fem", "--elements", "2",
                          "--t-end", "0.5", "--json", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    p.stdout.close()                                  # the reader leaves before the first line
    err = p.stderr.read()
    assert p.wait() == 0 and err == "", err
    data = json.loads(out.read_text())
    assert len(data["t"]) == 51 and data["basis"] == "fem"


def test_a_run_without_a_plot_does_not_import_the_plotting_or_optimisation_libraries(tmp_path):
    """A command-line run loads only what it uses: matplotlib (0.36 s) when a plot is asked for,
    scipy.optimize (0.1 s) when a root or an optimum is sought; a spin-up writing JSON needs neither."""
    code = ("import sys; from symbeam.cli import main; "
            f"rc = main(['spinup', '--nodes', '3', '--t-end', '0.1', '--quiet', '--json', {str(tmp_path / 'r.json')!r}]); "
            "print(rc, 'matplotlib' in sys.modules, 'scipy.optimize' in sys.modules)")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split()[-3:] == ["0", "False", "False"], out.stdout
    assert (tmp_path / "r.json").exists()
