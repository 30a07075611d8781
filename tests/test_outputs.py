"""Every number a user reads, against the in-memory result and an identity computed here: the
channels of the JSON, CSV and NPZ files and the summary of ``symbeam spinup``, a sweep's rows,
the static command's reference, the Campbell diagram's options.

Identities: the hub angle and rate of the spin-up law in closed form, rates against the
derivative of their displacement, the work of the hub torque against the kinetic plus strain
energy (no damping, no gravity), amplitudes against the half range of the raw samples."""

import csv
import json

import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, simulate
from symbeam.cli import main as cli_main
from symbeam.drive import SpinUp

OMEGA0, TS, T_END, DT = 4.0, 0.5, 1.0, 0.005
ARGS = ["--basis", "fem", "--elements", "3", "--omega0", str(OMEGA0), "--ts", str(TS), "--t-end", str(T_END),
        "--dt", str(DT), "--quiet"]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The CLI's files and summary of one spin-up, and the same run in memory."""
    out = tmp_path_factory.mktemp("spinup")
    paths = {k: out / f"run.{k}" for k in ("json", "csv", "npz")}
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert cli_main(["spinup", *ARGS, *(a for k, p in paths.items() for a in (f"--{k}", str(p)))]) == 0
    res = simulate(HubBeamModel.build("fem", 3, Beam.named("wu-haug")), SpinUp(omega0=OMEGA0, ts=TS), t_end=T_END,
                   dt=DT, rtol=1e-6, atol=1e-8, progress=False)
    summary = {}
    for line in buf.getvalue().splitlines():
        key, _, value = line.strip().rpartition("  ")
        summary[key.strip()] = value
    with paths["csv"].open() as f:
        rows = list(csv.reader(f))
    table = {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}
    return {"json": json.loads(paths["json"].read_text()), "csv": table, "npz": dict(np.load(paths["npz"])),
            "summary": summary, "res": res}


def spin_law(t):
    """The spin-up law's rate and its integral, the hub angle (``Omega0 Ts / 2`` at ``Ts``)."""
    t = np.asarray(t)
    rate = np.where(t < TS, OMEGA0 / TS * (t - TS / (2 * np.pi) * np.sin(2 * np.pi * t / TS)), OMEGA0)
    angle = np.where(t < TS, OMEGA0 / TS * (t**2 / 2 - (TS / (2 * np.pi)) ** 2 * (1 - np.cos(2 * np.pi * t / TS))),
                     OMEGA0 * TS / 2 + OMEGA0 * (t - TS))
    return rate, angle


def test_every_json_channel_is_the_in_memory_result(files):
    j, res = files["json"], files["res"]
    np.testing.assert_array_equal(j["t"], res.t)
    for name in ("tip_ux", "tip_uy", "tip_vy", "theta", "omega", "torque"):
        np.testing.assert_allclose(j[name], res[name], rtol=1e-9, atol=1e-14, err_msg=name)
    for name in ("kinetic", "strain", "work"):
        np.testing.assert_allclose(j["energy"][name], res[name], rtol=1e-9, atol=1e-12, err_msg=name)
    (beam,) = j["beams"]
    for name, channel in (("tip_ux", "tip_ux"), ("tip_uy", "tip_uy"), ("tip_rate", "tip_vy")):
        np.testing.assert_allclose(beam[name], res[channel], rtol=1e-9, atol=1e-14, err_msg=name)


def test_every_csv_column_is_the_json_channel(files):
    j, table = files["json"], files["csv"]
    np.testing.assert_array_equal(table["t"], j["t"])
    flat = {**{k: j[k] for k in ("tip_ux", "tip_uy", "tip_vy", "theta", "omega", "torque")}, **j["energy"]}
    assert set(flat) <= set(table)
    for name, values in flat.items():
        np.testing.assert_array_equal(table[name], values, err_msg=name)


def test_the_npz_holds_the_state_and_its_rates(files):
    z, res = files["npz"], files["res"]
    np.testing.assert_array_equal(z["t"], res.t)
    np.testing.assert_allclose(z["q"], res.q, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(z["qd"], res.qd, rtol=1e-9, atol=1e-14)
    for name in ("tip_uy", "tip_vy", "theta", "omega", "torque", "kinetic", "strain", "work"):
        np.testing.assert_allclose(z[name], res[name], rtol=1e-9, atol=1e-12, err_msg=name)
    # qd is the derivative of q (second-order differences; the tolerance is their error)
    dq = np.gradient(z["q"], z["t"], axis=0, edge_order=2)
    for k in range(z["q"].shape[1]):
        scale = np.abs(z["qd"][:, k]).max()
        assert np.abs(dq[5:-5, k] - z["qd"][5:-5, k]).max() < 0.05 * scale + 1e-12, k
    # qdd: the hub's is the spin-up law's acceleration in closed form, the others the derivative of qd
    t = z["t"]
    np.testing.assert_allclose(z["qdd"][:, 0], np.where(t < TS, OMEGA0 / TS * (1 - np.cos(2 * np.pi * t / TS)), 0.0),
                               rtol=1e-9, atol=1e-12)
    # and all of them satisfy the equations of motion with the torque channel, evaluated here by
    # the model's own residual M(q) qdd - f(q, qd, tau) (the axial ones vibrate too fast for differences)
    eom = HubBeamModel.build("fem", 3, Beam.named("wu-haug")).eom
    for k in range(0, len(t), 20):
        r = np.array(eom.residual(z["q"][k], z["qd"][k], z["qdd"][k], z["torque"][k])).ravel()
        f = np.array(eom.forcing(z["q"][k], z["qd"][k], z["torque"][k])).ravel()
        # the integrator's algebraic variables between its steps are interpolated (1e-4 of the
        # forces measured); a wrong hub acceleration or order of z leaves percents
        assert np.abs(r).max() <= 1e-3 * np.abs(f).max(), (k, np.abs(r).max() / np.abs(f).max())


def test_the_channels_obey_their_identities(files):
    j = files["json"]
    t = np.array(j["t"])
    rate, angle = spin_law(t)
    np.testing.assert_allclose(j["omega"], rate, rtol=1e-9, atol=1e-12)
    # the angle is integrated (rtol 1e-6 a step: a few 1e-6 of the angle over the run)
    np.testing.assert_allclose(j["theta"], angle, rtol=1e-5, atol=1e-5)
    # the tip rate is the derivative of the tip deflection
    uy, vy = np.array(j["tip_uy"]), np.array(j["tip_vy"])
    d = np.gradient(uy, t, edge_order=2)
    assert np.abs(d[5:-5] - vy[5:-5]).max() < 0.05 * np.abs(vy).max()
    # no damping, no gravity: the hub torque's work is the kinetic plus the strain energy
    E = np.array(j["energy"]["kinetic"]) + np.array(j["energy"]["strain"])
    np.testing.assert_allclose(j["energy"]["work"], E, rtol=0, atol=1e-4 * E.max())
    assert np.array(j["energy"]["strain"]).max() > 1e-6 * E.max()       # the beam does deform
    # and the work is the integral of torque times rate, computed here by the trapezoidal rule
    power = np.array(j["torque"]) * rate
    work = np.concatenate([[0.0], np.cumsum((power[1:] + power[:-1]) / 2 * np.diff(t))])
    np.testing.assert_allclose(j["energy"]["work"], work, rtol=0, atol=2e-3 * np.abs(work).max())


def test_the_summary_is_the_files(files):
    s, j = files["summary"], files["json"]
    uy, t = np.array(j["tip_uy"]), np.array(j["t"])
    assert float(s["final hub angle (rad)"]) == pytest.approx(j["theta"][-1], rel=1e-6)
    assert float(s["final hub angle (rad)"]) == pytest.approx(spin_law(T_END)[1], rel=1e-5)
    assert float(s["final tip u_x (m)"]) == pytest.approx(j["tip_ux"][-1], rel=1e-6)
    assert float(s["final tip u_y (m)"]) == pytest.approx(uy[-1], rel=1e-6)
    assert float(s["max |tip u_y| (m)"]) == pytest.approx(np.abs(uy).max(), rel=1e-6)
    assert uy.min() < 0 and abs(uy.min()) > abs(uy.max())      # the tip lags: a modulus matters
    inside = (t >= TS - 1e-12) & (t <= T_END + 1e-12)
    half_range = (uy[inside].max() - uy[inside].min()) / 2
    assert float(s[f"tip u_y amplitude {TS:g}-{T_END:g} s (m)"]) == pytest.approx(half_range, rel=1e-6)


def test_a_result_amplitude_is_the_half_range_of_its_samples(files):
    res = files["res"]
    y = res["tip_uy"][(res.t >= 0.3) & (res.t <= 0.8)]
    assert res.amplitude("tip_uy", 0.3, 0.8) == pytest.approx((y.max() - y.min()) / 2, rel=1e-14)


def test_a_sweep_row_is_the_run_at_its_point(tmp_path, files):
    out = tmp_path / "s.json"
    assert cli_main(["sweep", "spinup", "--omega0", f"{OMEGA0}", "--ts", f"{TS}", "--basis", "fem", "--elements", "3",
                     "--t-end", str(T_END), "--dt", str(DT), "--json", str(out)]) == 0
    (row,) = json.loads(out.read_text())["rows"]
    res = simulate(HubBeamModel.build("fem", 3, Beam.named("wu-haug")), SpinUp(omega0=OMEGA0, ts=TS), t_end=T_END,
                   dt=DT, progress=False)
    uy, t = res["tip_uy"], res.t
    inside = (t >= TS - 1e-12) & (t <= T_END + 1e-12)
    assert row["peak_tip_uy"] == pytest.approx(np.abs(uy).max(), rel=1e-9)
    assert row["residual_amplitude"] == pytest.approx((uy[inside].max() - uy[inside].min()) / 2, rel=1e-9)
    assert row["final_theta"] == pytest.approx(spin_law(T_END)[1], rel=1e-5)


@pytest.mark.parametrize("bc, exact", [
    ("cantilever", lambda x, q, EI, L: q * x**2 * (6 * L**2 - 4 * L * x + x**2) / (24 * EI)),
    ("simply-simply", lambda x, q, EI, L: q * x * (L**3 - 2 * L * x**2 + x**3) / (24 * EI)),
    ("clamped-simply", lambda x, q, EI, L: q * x**2 * (3 * L**2 - 5 * L * x + 2 * x**2) / (48 * EI)),
])
def test_the_static_command_reference_and_deflection_on_a_non_unit_beam(bc, exact, tmp_path):
    q, EI, L = 1.3, 3.2, 2.5
    out = tmp_path / "s.json"
    assert cli_main(["static", "--bc", bc, "--basis", "fem", "--dofs", "22", "--q", str(q), "--EI", str(EI),
                     "--length", str(L), "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    x = np.array(d["x"])
    np.testing.assert_allclose(d["v_exact"], exact(x, q, EI, L), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(d["v"], exact(x, q, EI, L), rtol=1e-9, atol=1e-12)   # FEM: exact at the nodes


def test_the_in_plane_reference_is_the_flapwise_one_less_the_spin():
    from symbeam.analysis.modal.reference import reference_frequencies
    for gamma in (0.0, 2.0, 6.0):
        flap = reference_frequencies(gamma, inplane=False)
        chord = reference_frequencies(gamma, inplane=True)
        np.testing.assert_allclose(chord**2, flap**2 - gamma**2, rtol=1e-8)
    np.testing.assert_allclose(reference_frequencies(1.0, inplane=False)[0], 3.6816, atol=1e-4)


def test_the_campbell_options_are_honoured():
    """Without the gyroscopic coupling the frequencies are those of the symmetric problem
    ``K phi = omega^2 M phi`` about the steady state; with it they differ where the spin is
    not zero. The first axial frequency at rest is the bar's, ``pi/2 sqrt(E/rho) / L``."""
    from symbeam.analysis.modal import campbell
    from symbeam.analysis.sweep import ModelSpec
    spec = ModelSpec("fem", 12, Beam.named("wu-haug"))
    with_g = campbell(spec, [0.0, 5.0], 3)
    without = campbell(spec, [0.0, 5.0], 3, gyroscopic=False)
    np.testing.assert_allclose(with_g.omega_bar[0], without.omega_bar[0], rtol=1e-9)   # at rest: the same
    assert np.abs(with_g.omega_bar[1] - without.omega_bar[1]).max() > 1e-6 * with_g.omega_bar[1].max()
    b = Beam.named("wu-haug")
    axial = np.pi / 2 * np.sqrt(b.E / b.rho) / b.length * b.length**2 * np.sqrt(b.mass_per_length / b.EI)
    first = with_g.sweep.values[0]["first_axial"]
    assert first == pytest.approx(axial, rel=1e-3)


def test_the_csv_angular_momentum_is_the_integral_of_the_torque(files):
    """A column of the CSV only: ``dH/dt`` is the hub torque (no other torque about the axis)."""
    table, res = files["csv"], files["res"]
    np.testing.assert_allclose(table["angular_momentum"], res["angular_momentum"], rtol=1e-9, atol=1e-12)
    dH = np.gradient(table["angular_momentum"], table["t"], edge_order=2)
    tau = table["torque"]
    assert np.abs(dH[5:-5] - tau[5:-5]).max() < 0.02 * np.abs(tau).max()


def test_the_vibration_energy_is_the_free_vibrations_conserved_energy():
    """``E_vib = V + T - H^2 / (2 M_00)`` (the optimiser's measure): zero for a rigid rotation,
    ``T + V`` when the angular momentum is zero; after a rest-to-rest sine torque it is the
    energy of the free vibration, constant over the re-simulation and equal to the kinetic plus
    strain energy less that of the rigid rotation with the same momentum, computed here from the
    result's channels and the mass matrix."""
    from symbeam.drive import SineTorque
    from symbeam.control.optimize import sine_tau0, vibration_energy
    model = HubBeamModel.build("fem", 3, Beam.named("wu-haug"))
    E = vibration_energy(model)
    z = np.zeros(model.n)
    spin = z.copy()
    spin[0] = 2.0
    assert abs(float(E(z, spin))) < 1e-12 * float(model.eom.mass_matrix(z, z)[0, 0]) * 4
    T_f = 2.0
    res = simulate(model, SineTorque(tau0=sine_tau0(model, 1.0, T_f), tt=T_f), t_end=T_f + 1.0, dt=0.01,
                   rtol=1e-9, atol=1e-11, progress=False)
    after = res.t >= T_f - 1e-12
    ours = np.array([float(E(q, qd)) for q, qd in zip(res.q[after], res.qd[after])])
    M00 = np.array([float(model.eom.mass_matrix(q, qd)[0, 0]) for q, qd in zip(res.q[after], res.qd[after])])
    H = res["angular_momentum"][after]
    independent = res["kinetic"][after] + res["strain"][after] - H**2 / (2 * M00)
    np.testing.assert_allclose(ours, independent, rtol=1e-9, atol=1e-15)
    assert ours.min() > 0 and np.ptp(ours) < 1e-4 * ours.mean()           # conserved after the torque
    # the slew leaves no angular momentum: the energy is nearly all the beam's T + V, and a
    # state with momentum but no deformation has none
    q1, qd1 = res.q[-1], res.qd[-1]
    rigid = np.zeros(model.n)
    rigid[0] = qd1[0] + 0.3
    assert abs(float(E(z, rigid))) < 1e-12 * float(model.eom.mass_matrix(z, z)[0, 0])
    Tv = res["kinetic"][-1] + res["strain"][-1]
    moving = qd1.copy()
    moving[0] += 0.5                                     # a hub rate on top: E_vib by its own definition
    H1 = float(model.eom.mass_matrix(q1, moving)[0, :] @ moving)
    T1 = 0.5 * moving @ np.array(model.eom.mass_matrix(q1, moving)) @ moving
    M1 = float(model.eom.mass_matrix(q1, moving)[0, 0])
    assert float(E(q1, moving)) == pytest.approx(T1 + res["strain"][-1] - H1**2 / (2 * M1), rel=1e-9)
    assert float(E(q1, moving)) == pytest.approx(Tv, rel=0.05)           # nearly the vibration's own


def test_the_amplitude_table_is_the_half_range_of_each_run_and_its_error_against_the_reference(files):
    """Tables 4-5: each row's amplitude is the half range of its run's raw samples in the window,
    its error relative to the reference's amplitude, its time relative to the timing base."""
    from symbeam.analysis.compare import MethodRun, amplitude_table
    res = files["res"]
    other = simulate(HubBeamModel.build("fem", 2, Beam.named("wu-haug")), SpinUp(omega0=OMEGA0, ts=TS), t_end=T_END,
                     dt=DT, progress=False)
    runs = [MethodRun("fem", 3, 7, 0.1, 2.0, res), MethodRun("fem", 2, 5, 0.1, 0.5, other),
            MethodRun("amm", 3, 6, 0.1, 1.0, None, error="integration failed")]
    rows = amplitude_table(runs, (TS, T_END), reference=("fem", 3), timing_base=("fem", 2))

    def half_range(r):
        y = r["tip_uy"][(r.t >= TS - 1e-12) & (r.t <= T_END + 1e-12)]
        return (y.max() - y.min()) / 2
    a3, a2 = half_range(res), half_range(other)
    assert rows[0]["amplitude"] == pytest.approx(a3, rel=1e-14) and rows[0]["relative_error"] == 0
    assert rows[1]["amplitude"] == pytest.approx(a2, rel=1e-14)
    assert rows[1]["relative_error"] == pytest.approx(abs(a2 - a3) / a3, rel=1e-12) and a2 != a3
    assert rows[0]["relative_time"] == pytest.approx(4.0) and rows[1]["relative_time"] == pytest.approx(1.0)
    assert rows[2]["amplitude"] is None and rows[2]["relative_error"] is None and rows[2]["error"]
    assert [r["dofs"] for r in rows] == [7, 5, 6]


def test_a_verification_reports_its_simulation_after_the_manoeuvre():
    """The residual amplitude is the half range of the tip samples after ``T_f`` only (the
    manoeuvre's own deflection is larger), the final angle and rate those at ``T_f``: for the
    sine torque of a rigid slew by 1 rad, about 1 rad, with no angular momentum left."""
    from symbeam.drive import SineTorque
    from symbeam.control.optimize import sine_tau0, vibration_energy
    from symbeam.control.optimize.verify import verify_torque
    model = HubBeamModel.build("fem", 3, Beam.named("wu-haug"))
    T_f, after = 2.0, 1.0
    v = verify_torque(model, SineTorque(tau0=sine_tau0(model, 1.0, T_f), tt=T_f), T_f, after=after, dt=0.01)
    res = v.simulation
    uy, t = res["tip_uy"], res.t
    late = (t >= T_f - 1e-12) & (t <= T_f + after + 1e-12)
    assert v.residual_amplitude == pytest.approx((uy[late].max() - uy[late].min()) / 2, rel=1e-12)
    assert np.ptp(uy) / 2 > 1.5 * v.residual_amplitude          # the window matters
    i = int(np.argmin(np.abs(t - T_f)))
    assert t[i] == pytest.approx(T_f, abs=1e-12)
    assert v.final_angle == res["theta"][i] and v.final_rate == res["omega"][i]
    # the sine torque's impulse is zero: no angular momentum is left (the light hub still rocks
    # with the beam's vibration, so its rate is not zero), and the angle is the rigid slew's, nearly
    H = res["angular_momentum"]
    assert abs(H[i]) < 1e-3 * np.abs(H).max() and abs(v.final_rate) > 0
    assert v.final_angle == pytest.approx(1.0, abs=0.05)
    assert v.vibration_energy == pytest.approx(float(vibration_energy(model)(res.q[i], res.qd[i])), rel=1e-12)
