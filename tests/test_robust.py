"""Robust slews: one torque for copies of the dynamics at several stiffnesses, checked by
simulating each copy independently (IDAS) under the optimised torque."""

from __future__ import annotations

import dataclasses
import json
import warnings

import numpy as np
import pytest

from symbeam import HubBeamModel
from symbeam.cli import main as cli_main
from symbeam.control.optimize import Collocation, Slew, TorqueProfile, sine_tau0, verify_torque
from symbeam.control.optimize import robustness
from symbeam.control.optimize.robustness import EXCHANGE_FACTOR, RobustParameter, check_points, robust_check
from symbeam.control.optimize.solve import solve
from symbeam.control.optimize.verify import residual_after
from symbeam.drive import SineTorque


@pytest.fixture(scope="module")
def fast_slew():
    """1 rad in 3 s within 40 N m on 3 modes of a first-order NS-PIM 4 beam, uncorrected: the
    optimiser's model is the model the copies are simulated on here."""
    model = HubBeamModel.build("nspim", 4, coupling="first-order")
    return (Slew(model, 1.0, 3.0).control("linear", 50, tau_max=40.0).reduce(3, 0, corrections=0)
            .method(Collocation(4, 2)))


def _energies(slew, drive, factors):
    """The vibration energy (J) at T_f of the optimiser's model at ``E x factors`` under
    ``drive``, each simulated by IDAS."""
    reduced = slew.optimiser_model
    out = []
    for f in factors:
        at_E = HubBeamModel(reduced.beam.replace(E=f * reduced.beam.E), reduced.basis, reduced.coupling)
        out.append(verify_torque(at_E, drive, slew.T_f, after=0.1, rtol=1e-10, atol=1e-12).vibration_energy)
    return np.array(out)


def test_a_robust_slew_converges_rests_at_nominal_and_bounds_every_copy(fast_slew):
    """Three copies (E x 0.9, 1, 1.1): IPOPT converges within 100 iterations (with the torque
    in N m, or the energies' bound in their own units, it did not in 300); the nominal copy ends at rest as the
    nominal optimum does (1e-8 of the sine torque's energy or less); the largest of the
    simulated copies' energies is the bound the optimiser reports, and below a thousandth of
    the nominal optimum's at those stiffnesses."""
    robust = fast_slew.make_robust("E=0.9:1.1:3", exchange=False)      # the three copies alone
    sol = robust.solve(max_iter=100)
    assert sol.stats["success"], sol.stats["status"]
    nominal = fast_slew.solve()
    factors = (0.9, 1.0, 1.1)
    e_robust = _energies(robust, sol.torque.drive(), factors)
    e_nominal = _energies(robust, nominal.torque.drive(), factors)
    e_sine = _energies(robust, SineTorque(sine_tau0(fast_slew.model, 1.0, 3.0), 3.0), (1.0,))[0]
    assert e_robust[1] < 1e-8 * e_sine
    assert e_robust.max() == pytest.approx(sol.stats["vibration_energy"], rel=2e-2)
    assert e_robust.max() < 1e-3 * e_nominal[[0, 2]].max()
    assert robust.nominal_copy() == 1


def test_without_a_nominal_copy_every_copy_ends_at_the_angle():
    """An even count has no copy at the nominal stiffness: every copy's hub then ends at the
    angle at rest (no deformation held), as before; with a nominal copy only it does."""
    model = HubBeamModel.build("nspim", 3, coupling="first-order")
    slew = Slew(model, 0.5, 4.0).control("linear", 20, tau_max=10.0).reduce(2, 0, corrections=0)
    assert slew.make_robust("E=0.9:1.1:2").nominal_copy() is None
    assert slew.make_robust("E=0.9:1.1:2").held_coordinates().size == 0
    assert slew.make_robust("E=0.9:1.1:3").held_coordinates().size == slew.held_coordinates().size > 0


def test_the_robust_check_takes_the_points_asked_for(tmp_path, capsys):
    """``points`` values across each range (9 between three copies: the midpoints and the
    quarters); a bad count is refused naming the option, its value and what is allowed."""
    robust = Slew(HubBeamModel.build("nspim", 3), 1.0, 3.0).make_robust("E=0.9:1.1:3").robust
    assert check_points(robust)[1].ravel() == pytest.approx([0.9, 0.95, 1.0, 1.05, 1.1])
    assert check_points(robust, 9)[1].ravel() == pytest.approx(np.linspace(0.9, 1.1, 9))
    with pytest.raises(ValueError, match="points=1 is not allowed: an integer in 2..25"):
        check_points(robust, 1)
    args = ["optimize", "--angle", "1", "--time", "3", "--nodes", "3", "--robust-points", "9"]
    assert cli_main(args) == 2
    assert "--robust-points=9 is not allowed: an integer in 2..25, with --robust" in capsys.readouterr().err


def test_the_robust_check_takes_the_verification_at_the_nominal_point(fast_slew, monkeypatch):
    """A verification of the torque on the model itself is taken for the nominal point (one
    simulation fewer); the other points are simulated, and every residual is what the check
    simulating all of them finds."""
    robust = fast_slew.make_robust("E=0.9:1.1:3")
    torque = TorqueProfile("linear", 3.0, 20.0 * np.sin(2 * np.pi * np.linspace(0.0, 1.0, 51)))
    calls = []
    monkeypatch.setattr(robustness, "verify_torque", lambda *a, **k: calls.append(a[0]) or verify_torque(*a, **k))
    alone = robust_check(robust, {"sine": torque}, after=0.5)
    assert len(calls) == 5
    v = verify_torque(fast_slew.model, torque.drive(), 3.0, after=0.5)
    calls.clear()
    reused = robust_check(robust, {"sine": torque}, after=0.5, verified={"sine": v})
    assert len(calls) == 4 and reused.residuals["sine"][2] == v.residual_amplitude
    assert reused.residuals["sine"] == pytest.approx(alone.residuals["sine"], rel=1e-6)


def test_the_robust_check_simulates_after_t_f_where_the_slew_was_simulated(fast_slew, monkeypatch):
    """Where a simulation of the torque to T_f at a check point is kept (the corrections', here
    made at E x 0.9), the check simulates only the vibration after T_f, from its end: the
    residual the whole verification finds, to 1e-4 (verified compiled: by the corrections'
    integrator; on the virtual machine, IDAS, the whole is simulated)."""
    from symbeam.control.optimize.correction import respond, response_times
    robust = fast_slew.make_robust("E=0.9:1.1:3")
    torque = TorqueProfile("linear", 3.0, 15.0 * np.sin(2 * np.pi * np.linspace(0.0, 1.0, 51)))
    whole = robust_check(robust, {"sine": torque}, after=0.5, compiled=True)
    model = fast_slew.model
    respond(model.with_parameters({"E": 0.9 * model.beam.E}), torque, response_times(robust, 3.0))
    calls = []
    monkeypatch.setattr(robustness, "residual_after", lambda *a, **k: calls.append(a[0]) or residual_after(*a, **k))
    after = robust_check(robust, {"sine": torque}, after=0.5, compiled=True)
    assert robust_check(robust, {"sine": torque}, after=0.5).residuals["sine"][0] > 0 and len(calls) == 1
    assert len(calls) == 1 and calls[0].beam.E == pytest.approx(0.9 * model.beam.E)
    assert after.residuals["sine"] == pytest.approx(whole.residuals["sine"], rel=1e-4)


def test_a_response_is_simulated_once_for_the_copies_that_share_it(monkeypatch):
    """The corrections' simulation of a torque is kept with the model: asked again for the same
    parameters (by a copy of the model with them), torque and times, it is the same result, not
    simulated again; other parameters or another torque are simulated."""
    from symbeam import simulate
    from symbeam.control.optimize import correction
    model = HubBeamModel.build("nspim", 3, coupling="first-order")
    torque = TorqueProfile("linear", 1.0, np.sin(np.linspace(0.0, np.pi, 11)))
    t = np.linspace(0.0, 1.0, 11)
    runs = []
    monkeypatch.setattr(correction, "simulate", lambda *a, **k: runs.append(a[0]) or simulate(*a, **k))
    first = correction.respond(model, torque, t)
    assert correction.respond(model.with_parameters({"E": model.beam.E}), torque, t) is first and len(runs) == 1
    other = correction.respond(model.with_parameters({"E": 1.1 * model.beam.E}), torque, t)
    again = correction.respond(model, TorqueProfile("linear", 1.0, 2 * torque.values), t)
    assert len(runs) == 3 and other is not first and again is not first
    assert other.q[-1] != pytest.approx(first.q[-1], rel=1e-6) and again.q[-1, 0] != pytest.approx(first.q[-1, 0])


def test_a_solve_started_corrected_from_a_corrected_optimum_takes_one_pass():
    """A corrected optimum solved again from its torque with ``corrected=True`` (as the exchange
    solves after an addition): its one pass, corrected along the model's response to that
    torque, leaves no more in the reduced coordinates than the best of the optimum's passes;
    started from the torque uncorrected, pass 0 is the reduction's own optimum again, thousands
    of times more. The torque guess's simulation on the reduction (0.12 L of tip deflection,
    beyond its first-order kinematics) says nothing that would name 'first-order' as a model
    the user chose (the exact model's)."""
    model = HubBeamModel.build("nspim", 5)
    p = (Slew(model, 1.0, 3.0).control("linear", 30, tau_max=40.0)
         .reduce(3, 0, corrections=3, kinematics="first-order").method(Collocation(4, 2)))
    sol = solve(p)
    best = min(r["modal_vibration_energy"] for r in sol.stats["passes"])
    once = dataclasses.replace(p, corrections=1)
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        again, plain = solve(once, guess=sol.torque, corrected=True), solve(once, guess=sol.torque)
    assert not [w for w in said if "'first-order' model" in str(w.message)], [str(w.message) for w in said]
    assert len(again.stats["passes"]) == 1 and len(plain.stats["passes"]) == 2
    assert again.stats["passes"][0]["modal_vibration_energy"] <= best
    assert plain.stats["passes"][0]["modal_vibration_energy"] > 1e3 * best


def test_an_unconverged_robust_slew_is_said_in_one_line_and_written_partial(tmp_path, capsys):
    """A robust solve stopped by its wall-time limit: exit 1, one stderr line that says the
    torque is IPOPT's last iterate, and a JSON marked partial with the robust check in it."""
    out = tmp_path / "robust.json"
    assert cli_main(["optimize", "--angle", "1", "--time", "3", "--tau-max", "40", "--nodes", "3", "--modes", "2",
                     "--robust", "E=0.9:1.1:3", "--max-time", "0.001", "--after", "1", "--quiet",
                     "--baselines", "none", "--json", str(out)]) == 1
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if ": warning: " not in ln]
    assert len(err) == 1 and "IPOPT stopped at Maximum_WallTime_Exceeded" in err[0] and "last iterate" in err[0]
    data = json.loads(out.read_text())
    assert data["partial"] is True and data["status"] == "Maximum_WallTime_Exceeded"
    assert data["robust"]["copies"] == 3 and len(data["robust"]["factors"]) == 5


@pytest.fixture(scope="module")
def slow_slew():
    """4.49 rad in 10 s within 10 N m, the first-order NS-PIM 4 beam of :func:`fast_slew`: three
    copies leave hundreds of times more between them than at them."""
    model = HubBeamModel.build("nspim", 4, coupling="first-order")
    return (Slew(model, 4.49, 10.0).control("linear", 30, tau_max=10.0).reduce(3, 0, corrections=0)
            .method(Collocation(4, 2)))


def _model_energies(slew, torque, factors):
    """The vibration energy (J) at T_f of ``slew.model`` at ``E x factors`` under ``torque``, each by verify_torque."""
    model = slew.model
    return np.array([verify_torque(model.with_parameters({"E": f * model.beam.E}), torque.drive(), torque.T_f,
                                   after=0.1).vibration_energy for f in factors])


def test_the_exchange_adds_the_check_points_the_copies_do_not_bound(slow_slew):
    """The torque of three copies leaves the model more than EXCHANGE_FACTOR times the copies'
    largest energy at E x 0.95 and 1.05 (independent simulations): the exchange adds both, the
    worst first, and solves again; the final torque leaves every point of a finer grid (9
    values) within that factor of its copies' largest."""
    three = slow_slew.make_robust("E=0.9:1.1:3", exchange=False).solve()
    sol = slow_slew.make_robust("E=0.9:1.1:3").solve()
    first, last = sol.stats["exchange"]["rounds"][0], sol.stats["exchange"]["rounds"][-1]
    e = _model_energies(slow_slew, three.torque, np.linspace(0.9, 1.1, 5))
    at_copies, between = e[[0, 2, 4]], e[[1, 3]]
    assert between.min() > EXCHANGE_FACTOR * at_copies.max()
    assert first["energy"] == pytest.approx(between, rel=2e-2)
    worst = (0.95, 1.05)[int(np.argmax(between))]
    assert np.ravel(first["added"]) == pytest.approx([worst, 2.0 - worst])      # the worst first
    assert sol.problem.robust[0].factors == pytest.approx([0.9, 0.95, 1.0, 1.05, 1.1])
    assert last["added"] == [] and "no check point" in sol.stats["exchange"]["stopped"]
    e = _model_energies(slow_slew, sol.torque, np.linspace(0.9, 1.1, 9))
    assert e.max() <= EXCHANGE_FACTOR * e[::2].max()


def test_no_copy_is_added_where_the_copies_bound_the_range(slow_slew):
    """Five copies of the slow slew bound the energies between them within EXCHANGE_FACTOR
    (independent simulations): one round, nothing added."""
    sol = slow_slew.make_robust("E=0.9:1.1:5").solve()
    e = _model_energies(slow_slew, sol.torque, np.linspace(0.9, 1.1, 9))
    assert e[1::2].max() <= EXCHANGE_FACTOR * e[::2].max()
    assert sol.stats["exchange"]["added"] == [] and len(sol.stats["exchange"]["rounds"]) == 1
    assert sol.problem.robust == slow_slew.make_robust("E=0.9:1.1:5").robust


def test_bad_exchange_options_are_refused(capsys):
    """An added factor outside the range, an exchange switch that is not a bool, and the CLI's
    switch without --robust: each refused naming the argument, its value and what is allowed."""
    with pytest.raises(ValueError, match=r"added=\(1.2,\) is not allowed: a tuple of factors \(float\) in 0.9..1.1"):
        RobustParameter("E", 0.9, 1.1, 3, added=(1.2,))
    slew = Slew(HubBeamModel.build("nspim", 3), 1.0, 3.0)
    with pytest.raises(ValueError, match="robust_exchange='yes' is not allowed: True or False"):
        slew.make_robust("E=0.9:1.1:3", exchange="yes")
    assert cli_main(["optimize", "--angle", "1", "--time", "3", "--nodes", "3", "--no-robust-exchange"]) == 2
    assert "--robust-exchange=False is not allowed: only with --robust" in capsys.readouterr().err
