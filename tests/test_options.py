"""Options of the public functions at both of their settings, each run checked against an
independent identity or closed form (not only against the other setting)."""

import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, SineTorque, simulate
from symbeam.linear import linearize

WU_HAUG = Beam.named("wu-haug")


@pytest.fixture(scope="module")
def torque_runs():
    model = HubBeamModel.build("nspim", 7, WU_HAUG, coupling="full")
    kw = dict(t_end=4.0, dt=0.02, rtol=1e-8, atol=1e-10, progress=False)
    return {sums: simulate(model, SineTorque(10.0, 10.0), running_sums=sums, **kw) for sums in (True, False)}


@pytest.mark.parametrize("sums", [True, False])
def test_running_sums_either_way_conserve_energy_and_take_the_torques_impulse(torque_runs, sums):
    """An undamped beam on a free hub under tau = tau0 sin(2 pi t / Tt): the hub's angular
    momentum is the torque's impulse, tau0 Tt / (2 pi) (1 - cos(2 pi t / Tt)) in closed form; the
    kinetic plus strain energy is the torque's work, int tau omega dt summed here from the
    channels by the trapezoid rule; both forms give one trajectory."""
    r = torque_runs[sums]
    H = 10.0 * 10.0 / (2 * np.pi) * (1 - np.cos(2 * np.pi * r.t / 10.0))
    assert np.abs(r["angular_momentum"] - H).max() < 1e-6 * H.max()
    power = r["torque"] * r["omega"]
    work = np.r_[0.0, np.cumsum(np.diff(r.t) * (power[1:] + power[:-1]) / 2)]
    assert np.abs(work - r["work"]).max() < 1e-4 * work.max()
    assert np.abs(r["kinetic"] + r["strain"] - r["work"]).max() < 1e-6 * work.max()
    assert r["strain"].max() > 1e-6 * work.max()              # the beam does deform
    other = torque_runs[not sums]
    assert np.abs(r["tip_uy"] - other["tip_uy"]).max() < 1e-6 * np.abs(other["tip_uy"]).max()


@pytest.mark.parametrize("angle", [0.0, 0.7])
def test_linearize_about_a_given_state_at_rest_gives_the_cantilevers_frequencies(angle):
    """about='state' with the hub prescribed, at rest (any hub angle: without gravity nothing
    depends on it): the cantilever's frequencies (beta_n L)^2 sqrt(EI / (rho S L^4)),
    beta L = 1.8751, 4.6941 (FEM from above); about='state' at the undeformed rest with the hub free gives
    those of about='rest' (the free hub's rigid mode and its stiffer clamped-free modes)."""
    model = HubBeamModel.build("fem", 8, WU_HAUG, coupling="zero")
    q = np.zeros(model.n)
    q[0] = angle
    lin = linearize(model, "state", q=q, qd=np.zeros(model.n), hub="prescribed")
    assert lin.about.startswith(f"the state at hub angle {angle:.6g} rad")
    omega = lin.modes()[0][:2]
    closed = np.array([1.87510407, 4.69409113]) ** 2 * WU_HAUG.omega_ref
    # a conforming Rayleigh-Ritz basis: from above, within 1e-4 on 8 elements (h^4 convergence)
    assert np.all(omega >= closed * (1 - 1e-9)) and np.all(omega <= closed * (1 + 1e-4))
    free = linearize(model, "state", q=q, qd=np.zeros(model.n))
    rest = linearize(model)
    assert free.modes()[0][:3] == pytest.approx(rest.modes()[0][:3], rel=1e-9)
    assert free.modes()[0][0] > 1.01 * closed[0]              # a free hub stiffens the first mode


@pytest.mark.parametrize("label", [None, "my-run-xyz"])
def test_the_progress_line_names_the_run_by_its_label(capsys, label):
    model = HubBeamModel.build("fem", 2, WU_HAUG)
    simulate(model, SineTorque(), t_end=0.2, dt=0.1, progress=True, label=label)
    err = capsys.readouterr().err
    assert (label or "fem idas") + ": t =" in err and "0.2 s (100 %)" in err
