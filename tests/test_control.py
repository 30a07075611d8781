"""Vibration control: the linearisation against closed forms and the Campbell diagram, input
shapers against a simulated oscillator, the exact model optimised and verified, robust and
minimum-time slews, LQR feedback on the nonlinear model."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

from symbeam import Beam, HubBeamModel, simulate
from symbeam.errors import Interrupted
from symbeam.codegen.compiler import find_compiler
from symbeam.control.feedback import FeedbackTorque, lqr
from symbeam.analysis.linear import linearize
from symbeam.analysis.modal import modal_analysis
from symbeam.control.optimize import Collocation, Slew, compare, rigid_inertia, verify_torque
from symbeam.control.optimize.robustness import robust_check
from symbeam.control.optimize.shaping import shaper


def free_hub_frequencies(beam: Beam, count: int) -> np.ndarray:
    """The first ``count`` natural frequencies (rad/s) of a uniform beam clamped to a rigid hub of
    inertia ``J_h`` (radius 0) that turns freely, from the frequency equation of Euler-Bernoulli
    theory: ``y = C1 cosh bx + C2 sinh bx + C3 cos bx + C4 sin bx`` with ``y(0) = 0``, the hub's
    ``-J_h omega^2 y'(0) = EI y''(0)`` and a free end ``y''(L) = y'''(L) = 0``."""
    j = beam.hub_inertia / beam.mass_per_length
    L = beam.length

    def det(bL):
        b = bL / L
        ch, sh, c, s = math.cosh(bL), math.sinh(bL), math.cos(bL), math.sin(bL)
        rows = [[1, 0, 1, 0], [1, j * b**3, -1, j * b**3], [ch, sh, -c, -s], [sh, ch, s, -c]]
        return np.linalg.det(np.array(rows)) / ch**2
    grid = np.linspace(0.5, 30, 3000)
    values = [det(g) for g in grid]
    roots = [scipy.optimize.brentq(det, a, b, xtol=1e-14) for a, b, fa, fb in
             zip(grid[:-1], grid[1:], values[:-1], values[1:]) if fa * fb < 0]
    return np.array([(r / L) ** 2 * math.sqrt(beam.EI / beam.mass_per_length) for r in roots[:count]])


@pytest.mark.parametrize("hub_inertia", [1.0, 40.0])
def test_linearisation_at_rest_has_the_free_hub_frequencies(hub_inertia):
    """The hub free, the beam at rest: FEM (Hermite, consistent mass) converges to the closed form
    from above, NS-PIM to within 1 % at 41 nodes; two hub inertias (nearly pinned, nearly clamped)."""
    beam = Beam.named("wu-haug").replace(hub_inertia=hub_inertia)
    exact = free_hub_frequencies(beam, 3)
    fem = linearize(HubBeamModel.build("fem", 12, beam)).modes()[0][:3]
    np.testing.assert_allclose(fem, exact, rtol=2e-4)
    assert np.all(fem >= exact * (1 - 1e-9))
    nspim = linearize(HubBeamModel.build("nspim", 41, beam)).modes()[0][:3]
    np.testing.assert_allclose(nspim, exact, rtol=1e-2)
    lin = linearize(HubBeamModel.build("fem", 4, beam))
    lam = lin.eigenvalues
    assert np.sum(np.abs(lam) < 1e-6 * np.abs(lam).max()) == 2         # the free hub's rigid rotation
    assert np.abs(lam.real).max() < 1e-6 * np.abs(lam).max()           # undamped: on the imaginary axis


def test_linearisation_about_steady_spin_is_the_campbell_diagram():
    model = HubBeamModel.build("nspim", 11)
    Omega = 4.0
    lin = linearize(model, "spin", Omega=Omega, hub="prescribed")
    assert lin.inputs == () and lin.outputs == ("tip_uy", "root_bending_strain")
    campbell = modal_analysis(model, Omega=Omega).frequencies(4) * model.beam.omega_ref
    np.testing.assert_allclose(lin.modes()[0][:4], campbell, rtol=1e-8)
    # spinning stiffens the first free-hub mode as well
    assert linearize(model, "spin", Omega=Omega).modes()[0][0] > linearize(model).modes()[0][0]


def test_the_state_space_channels():
    """B: a torque changes the angular momentum at its own rate (positive torque, positive hub
    acceleration); C: each output row is the derivative of its channel; D: zero."""
    model = HubBeamModel.build("fem", 3, Beam.named("wu-haug").replace(E=5e10, hub_radius=0.3))
    lin = linearize(model)
    n = model.n
    z = np.zeros(n)
    M = np.array(model.eom.mass_matrix(z, z))
    np.testing.assert_allclose(M @ lin.B[n:, 0], np.eye(n)[0], atol=1e-9)
    assert lin.B[n, 0] > 0 and np.all(lin.B[:n] == 0)
    assert np.all(lin.D == 0) and lin.states[0] == "theta" and lin.states[n] == "dtheta"
    rng = np.random.default_rng(0)
    q = 1e-6 * rng.normal(size=n)
    tip = float(model.outputs(q, z)[1])
    assert lin.C[2, :n] @ q == pytest.approx(tip, rel=1e-6)
    # the root bending strain of a Hermite beam: the curvature of the first element at x = 0
    h = model.beam.length / 3
    slope_row = lin.C[3, :n]
    assert np.count_nonzero(slope_row) == 2                   # v_1, v'_1 of the first node
    assert sorted(np.abs(slope_row[slope_row != 0])) == pytest.approx(sorted([6 / h**2, 2 / h]))
    assert lin.C[0, 0] == 1 and lin.C[1, n] == 1


def _oscillator_residual(s, omega: float, zeta: float = 0.0) -> float:
    """The residual vibration amplitude (per unit step) of ``x'' + 2 zeta w x' + w^2 x = w^2 u`` driven
    by the shaped unit step ``u = sum A_i H(t - t_i)``, by numerical integration."""
    times, amps = s.times, s.amplitudes
    u = lambda t: float(np.sum(amps[times <= t]))
    f = lambda t, y: [y[1], omega**2 * (u(t) - y[0]) - 2 * zeta * omega * y[1]]
    end = times[-1]
    pieces = np.r_[times, end + 4 * 2 * np.pi / omega]
    y = [0.0, 0.0]
    for a, b in zip(pieces[:-1], pieces[1:]):
        sol = scipy.integrate.solve_ivp(f, (a, b), y, rtol=1e-11, atol=1e-13, dense_output=True)
        y = sol.y[:, -1]
    x = sol.sol(np.linspace(end, pieces[-1], 4001))[0] - 1.0
    return float(np.abs(x).max())


def test_shapers_against_a_simulated_oscillator():
    """ZV leaves no vibration at its frequency (damped too); ZVD is insensitive to a 10 %
    frequency error where ZV is not; EI leaves its tolerance (5 %) at the design frequency."""
    w = 2 * np.pi * 0.8
    unshaped = 1.0                                        # a unit step leaves amplitude 1
    assert _oscillator_residual(shaper("zv", w), w) < 1e-6 * unshaped
    assert _oscillator_residual(shaper("zv", w, 0.05), w, 0.05) < 1e-6
    assert _oscillator_residual(shaper("zvd", w), w) < 1e-6
    off = 1.1 * w
    zv, zvd = _oscillator_residual(shaper("zv", w), off), _oscillator_residual(shaper("zvd", w), off)
    assert zv > 0.15 and zvd < 0.03                       # |cos(0.55 pi)| and its square
    assert _oscillator_residual(shaper("ei", w), w) == pytest.approx(0.05, abs=1e-4)
    both = shaper("zv", [w, 3.7 * w])                     # one ZV a mode, convolved
    assert max(_oscillator_residual(both, w), _oscillator_residual(both, 3.7 * w)) < 1e-6


@pytest.fixture(scope="module")
def exact_model():
    return HubBeamModel.build("nspim", 6)


@pytest.fixture(scope="module")
def exact_slew(exact_model):
    """2 rad in 6 s with twice the bang-bang torque: deflections where the first-order reduction
    and the exact model part."""
    J = rigid_inertia(exact_model)
    return (Slew(exact_model, 2.0, 6.0).control("linear", 30, tau_max=2 * 4 * J * 2.0 / 36)
            .reduce(3, 0).method(Collocation(4, 2)))


def test_an_exact_model_optimum_meets_its_own_prediction(exact_slew):
    """The reduction corrected by the exact model: the re-simulated vibration energy is the one
    the optimiser's own simulations predicted, far below the sine's and the uncorrected
    reduction's."""
    sol = exact_slew.solve()
    assert sol.stats["success"] and len(sol.stats["passes"]) >= 2
    rep = compare(sol, after=4.0, names=("sine",))
    assert rep.optimised.vibration_energy == pytest.approx(sol.stats["model_vibration_energy"], rel=0.05)
    assert rep.residual_amplitude < rep.baseline_residual_amplitude / 50
    plain = exact_slew.reduce(3, 0, corrections=0).solve()
    assert plain.stats["passes"] == [] and "model_vibration_energy" not in plain.stats
    uncorrected = verify_torque(exact_slew.model, plain.torque.drive(), 6.0, 4.0)
    assert rep.residual_amplitude < uncorrected.residual_amplitude / 3
    assert rep.optimised.final_angle == pytest.approx(2.0, abs=1e-4)


def test_a_ctrl_c_on_the_progress_line_of_a_pass_keeps_that_pass(exact_slew, monkeypatch):
    """A Ctrl-C that Python delivers outside IPOPT (here: as pass 0's line is shown, where a user
    seeing it would press it) is an Interrupted carrying the pass just finished, not a bare
    KeyboardInterrupt that loses it."""
    import sys

    def show(progress, start, k, record):
        raise KeyboardInterrupt

    monkeypatch.setattr(sys.modules["symbeam.control.optimize.solve"], "_show", show)
    caught = None
    try:
        exact_slew.solve()
    except KeyboardInterrupt as err:              # a bare one would stop pytest itself: caught here
        caught = err
    assert isinstance(caught, Interrupted), repr(caught)
    assert caught.partial is not None and len(caught.partial.stats["passes"]) == 1
    assert caught.partial.torque.values.shape == (31,)


def test_a_robust_profile_tolerates_the_stiffness_range(exact_slew):
    robust = exact_slew.make_robust("E=0.8:1.2:3")
    assert len(robust.copies()) == 3
    assert [c["E"] for c in robust.copies()] == pytest.approx(np.array([0.8, 1.0, 1.2]) * exact_slew.model.beam.E)
    sol = robust.solve()
    nominal = exact_slew.solve()
    check = robust_check(robust, {"robust": sol.torque, "nominal": nominal.torque}, after=4.0)
    assert len(check.factors) == 5                          # the copies and the midpoints between them
    assert check.worst("robust") < check.worst("nominal") / 2
    with pytest.raises(ValueError, match="robust"):
        exact_slew.make_robust("X=0.9:1.1:3")
    with pytest.raises(ValueError, match="NAME=LO:HI:COUNT"):
        exact_slew.make_robust("E=0.9-1.1")


def test_the_minimum_time_slew_is_between_the_rigid_bound_and_the_guess(exact_model):
    """Between the rigid bang-bang time and a time known to work; the model's own vibration energy
    (re-simulated) below the bound at the time found, above it at the shortest time tried that
    failed."""
    J = rigid_inertia(exact_model)
    tau_max = 12 * J / 36
    p = Slew(exact_model, 1.0, 6.0, objective="time", max_vibration=1e-5).control("linear", 16, tau_max=tau_max) \
        .reduce(3, 0).method(Collocation(4, 2))
    sol = p.solve()
    rigid = 2 * math.sqrt(J / tau_max)                        # bang-bang, 1 rad
    assert rigid <= sol.T_f < 6.0
    assert np.abs(sol.torque.values).max() <= tau_max * (1 + 1e-6)
    v = sol.verify(after=4.0)
    assert v.final_angle == pytest.approx(1.0, abs=1e-3)
    assert v.vibration_energy < 1.05e-5
    probes = sol.stats["probes"]
    shorter_failed = [q["T_f"] for q in probes if not q["within_bound"] and q["T_f"] < sol.T_f]
    assert shorter_failed and sol.T_f - max(shorter_failed) <= 0.02 * sol.T_f     # resolved to 2 %


def test_lqr_stabilises_the_slew_on_the_nonlinear_model():
    model = HubBeamModel.build("nspim", 6)
    K, closed = lqr(model, q_angle=1e4, q_vibration=1e3, r=1.0)
    open_loop = linearize(model).eigenvalues
    flexible = np.abs(closed) < 100.0                          # the hub and the bending modes
    assert np.all(closed[flexible].real < -1e-3)
    assert np.abs(open_loop.real).max() < 1e-6 * np.abs(open_loop).max()     # undamped before
    fb = FeedbackTorque(tuple(K), reference=1.0, tau_max=20.0)
    res = simulate(model, fb, t_end=15.0, dt=0.01)
    assert res["theta"][-1] == pytest.approx(1.0, abs=1e-4)
    assert res.amplitude("tip_uy", 10, 15) < 5e-3 * res.amplitude("tip_uy", 0, 5)
    assert np.abs(res["torque"]).max() <= 20.0 * (1 + 1e-9)
    # the torque channel is the law: -K (x - x_ref), saturated
    x = np.hstack([res.q, res.qd])
    x[:, 0] -= 1.0
    np.testing.assert_allclose(res["torque"], np.clip(-x @ K, -20, 20), atol=1e-9)
    if find_compiler() is not None:
        # the compiled law, by the compiled run's default solver (Radau IIA) and by IDAS at rtol 1e-10:
        # Radau's default tolerances hold the tip to 5e-6 m, IDAS's (the VM run above) to 1.1e-4 m
        comp = simulate(model, fb, t_end=15.0, dt=0.01, compiled=True)
        tight = simulate(model, fb, t_end=15.0, dt=0.01, compiled=True, solver="idas", rtol=1e-10, atol=1e-12)
        assert comp.meta["solver"] == "radau" and tight.meta["compiled"]
        assert np.abs(comp["tip_uy"] - tight["tip_uy"]).max() < 2e-5
        assert np.abs(res["tip_uy"] - tight["tip_uy"]).max() < 2e-4


def test_pd_feedback_and_bad_gains():
    model = HubBeamModel.build("nspim", 4)
    pd = FeedbackTorque.pd(model, kp=40.0, kd=40.0, reference=0.5)
    assert pd.gains[0] == 40.0 and pd.gains[model.n] == 40.0 and sum(map(abs, pd.gains)) == 80.0
    res = simulate(model, pd, t_end=20.0, dt=0.05)
    assert res["theta"][-1] == pytest.approx(0.5, abs=1e-3)
    with pytest.raises(ValueError, match="gains"):
        FeedbackTorque((1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="gains"):
        simulate(model, FeedbackTorque((1.0, 2.0)), t_end=1.0)
    with pytest.raises(ValueError, match="tau_max"):
        FeedbackTorque((1.0, 2.0), tau_max=-1.0)


def test_the_python_control_state_space_and_the_cli(tmp_path):
    """python-control's StateSpace has the same poles and the same step response's start
    (a torque accelerates the hub at 1 / J at t = 0+); the CLI writes the JSON layout."""
    import json

    from symbeam.cli import main as cli
    control = pytest.importorskip("control")
    model = HubBeamModel.build("fem", 3)
    lin = linearize(model)
    sys = lin.to_control()
    assert sys.ninputs == 1 and sys.noutputs == 4 and sys.nstates == 2 * model.n
    np.testing.assert_allclose(np.sort_complex(control.poles(sys)), np.sort_complex(lin.eigenvalues), atol=1e-6)
    t = np.linspace(0.0, 1e-3, 11)
    rate = control.forced_response(sys, t, np.ones_like(t)).outputs[1]         # hub rate under 1 N m
    J_eff = 1.0 / (np.linalg.inv(np.array(model.eom.mass_matrix(np.zeros(model.n), np.zeros(model.n))))[0, 0])
    assert rate[-1] / t[-1] == pytest.approx(1.0 / J_eff, rel=1e-3)
    out = tmp_path / "lin.json"
    assert cli(["linearize", "--basis", "fem", "--elements", "3", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert set(data) >= {"A", "B", "C", "D", "states", "inputs", "outputs", "eigenvalues"}
    np.testing.assert_allclose(np.array(data["A"]), lin.A)
    assert data["inputs"] == ["tau"] and len(data["eigenvalues"]) == 2 * model.n
    assert cli(["linearize", "--about", "spin"]) == 2                # --omega missing: bad input
    assert cli(["optimize", "--angle", "1", "--time", "6", "--robust", "E=0.9-1.1"]) == 2
    assert cli(["optimize", "--angle", "1", "--time", "6", "--baselines", "zz"]) == 2
    for bad in (["--after", "nan"], ["--shaped-modes", "0"], ["--nodes", "5", "--modes", "9"]):
        assert cli(["optimize", "--angle", "1", "--time", "6", *bad]) == 2, bad


def test_ctrl_c_in_an_optimisation_keeps_the_best_pass(tmp_path):
    """Ctrl-C after the first pass: exit 130 at once, the best pass's torque written, marked."""
    import json
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "opt.json"
    p = subprocess.Popen([sys.executable, "-m", "symbeam.cli", "optimize", "--angle", "4.49", "--time", "10",
                          "--tau-max", "10", "--nodes", "11", "--json", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = ""
        while "optimise: pass" not in line:            # a pass done, its torque simulated (shown from 2 s on)
            line = p.stderr.readline()
            assert line or p.poll() is None, "the command ended before its first pass"
        p.send_signal(signal.SIGINT)
        sent = time.perf_counter()
        rest = p.communicate(timeout=30)[1]
        assert time.perf_counter() - sent < 5.0
    finally:
        p.kill()
    assert p.returncode == 130, rest
    assert "partial results written" in rest, rest
    data = json.loads(out.read_text())
    assert data["status"] == "interrupted" and data["partial"] is True
    assert len(data["control"]["values"]) == 51 and data["passes"]


def test_a_ctrl_c_between_the_solve_and_its_verification_keeps_the_optimum(tmp_path, monkeypatch):
    """A bare KeyboardInterrupt (not symbeam's Interrupted: Python code between the solve and
    the simulations, where the signal can land) after the solve: exit 130, the optimised torque
    written and marked partial."""
    import json
    from symbeam.cli import main as cli

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr("symbeam.cli.commands.optimize.compare", interrupted)
    out = tmp_path / "opt.json"
    assert cli(["optimize", "--angle", "1", "--time", "6", "--nodes", "5", "--intervals", "12",
                "--json", str(out)]) == 130
    data = json.loads(out.read_text())
    assert data["status"] == "interrupted" and data["partial"] is True
    assert len(data["control"]["values"]) == 13 and data["passes"]


def test_the_linearisation_carries_structural_damping():
    """Kelvin-Voigt damping of the curvature is stiffness-proportional: each bending mode of the
    held beam gets zeta = d_K omega / (2 EI) at its own frequency."""
    beam = Beam.named("wu-haug")
    d_K = 2 * 0.02 * beam.EI / 2.9                      # about 2 % on the first mode (2.9 rad/s)
    lin = linearize(HubBeamModel.build("fem", 8, beam.replace(bending_damping=d_K)), hub="prescribed")
    omega, zeta = lin.modes()
    np.testing.assert_allclose(zeta[:4], d_K * omega[:4] / (2 * beam.EI), rtol=1e-8)
    assert 0.015 < zeta[0] < 0.025


def test_ctrl_c_in_the_initial_guess_is_an_interruption_with_nothing_to_keep(tmp_path, monkeypatch, capsys):
    """Ctrl-C during the guess's simulation (before any pass): exit 130, one line, no JSON (the
    simulation's partial run is not a torque)."""
    import symbeam.control.optimize.guess as guess
    from symbeam.cli import main as cli

    def interrupted(model, drive, **kwargs):
        raise Interrupted("t = 1 s of 10 s", partial=simulate(model, drive, t_end=0.1, dt=0.05, progress=False))
    monkeypatch.setattr(guess, "simulate", interrupted)
    out = tmp_path / "opt.json"
    assert cli(["optimize", "--angle", "1", "--time", "6", "--nodes", "4", "--json", str(out)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "interrupted at the initial guess" in err[0], err
    assert not out.exists()


def test_the_summary_names_the_integrator_the_verification_ran(tmp_path, capsys):
    """The verification runs the Radau integrator on the compiled model (the default) and IDAS
    on the virtual machine (``--no-compiled``); the summary says which, and both find the same
    residual vibration (to 1e-3 of it: each at its own tolerance)."""
    import json
    from symbeam.cli import main as cli
    found = {}
    for flag, solver in (("--compiled", "radau"), ("--no-compiled", "idas")):
        out = tmp_path / f"{solver}.json"
        assert cli(["optimize", "--angle", "1", "--time", "6", "--nodes", "4", "--intervals", "12", "--baselines",
                    "sine", "--after", "2", flag, "--json", str(out)]) == 0
        assert f"verification ({solver}, 2 s after T_f)" in capsys.readouterr().out
        found[solver] = json.loads(out.read_text())["baseline_residual_amplitude"]
    assert found["radau"] == pytest.approx(found["idas"], rel=1e-3)
