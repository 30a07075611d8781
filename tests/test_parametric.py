"""Parameters as symbols: one derivation serves every beam and drive value."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, SineTorque, SpinUp, simulate
from symbeam.assembly.dae import system

WU_HAUG = Beam.named("wu-haug")
#: other values of every parameter (the length stays: it is structural)
OTHER = WU_HAUG.replace(E=50e9, rho=3000.0, S=9e-5, I=1e-8, hub_inertia=2.5, hub_radius=0.4)
MILD = WU_HAUG.replace(E=60e9, rho=2900.0, S=8e-5, I=9e-9, hub_inertia=1.5, hub_radius=0.2)
SIZES = {"nspim": 5, "fem": 2, "amm": 2}


COUPLED = [("nspim", "full"), ("fem", "full"), ("amm", "full"), ("nspim", "exact"), ("fem", "first-order")]


def _rel(a, b) -> float:
    a, b = ca.densify(ca.DM(a)).full(), ca.densify(ca.DM(b)).full()
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)) if b.size else 0.0


@pytest.mark.parametrize("basis,coupling", COUPLED)
@pytest.mark.parametrize("drive", [SpinUp(9.0, 6.0), SineTorque(20.0, 3.0)], ids=["spinup", "torque"])
def test_parametric_and_baked_equations_are_the_same(basis, coupling, drive):
    """The DAE of a model derived once with symbolic parameters, given other values (with_beam,
    another drive), and its Jacobian equal those of a model with these numbers baked in."""
    parametric = HubBeamModel.build(basis, SIZES[basis], WU_HAUG, coupling).with_beam(OTHER)
    baked = HubBeamModel.build(basis, SIZES[basis], OTHER, coupling, parametric=False)
    sa, sb = system(parametric, drive), system(baked, drive)
    fa, fb = sa.function(), sb.function()
    rng = np.random.default_rng(4)
    for _ in range(2):
        t, x, z = rng.uniform(0, 5), rng.normal(0, 1e-2, sa.n_x), rng.normal(0, 1, sa.n_z)
        args_a = (t, x, z, sa.parameters(parametric, drive), [])
        args_b = (t, x, z, sb.parameters(baked, drive), [])
        outs_a, outs_b = fa(*args_a), fb(*args_b)
        # the algebraic equations are divided by the stiffness scale of the beam's values
        assert max(_rel(u, v) for o, u, v in zip(fa.name_out(), outs_a, outs_b)) < 1e-13
        jac = dict(zip(fa.jacobian().name_out(), fa.jacobian()(*args_a, *outs_a)))
        for name, v in zip(fb.jacobian().name_out(), fb.jacobian()(*args_b, *outs_b)):
            if not name.endswith("_p"):          # the parametric p holds more than t_shift
                assert _rel(jac[name], v) < 1e-13, name


@pytest.mark.parametrize("basis,coupling", [c for c in COUPLED if c[1] != "exact"])
@pytest.mark.parametrize("beam,drive", [(WU_HAUG, SpinUp(4.0, 15.0)), (MILD, SpinUp(5.0, 10.0)),
                                        (MILD, SineTorque(2.0, 6.0))], ids=["paper", "spinup", "torque"])
def test_parametric_and_baked_models_give_the_same_trajectories(basis, coupling, beam, drive):
    """Integrated, the two agree to 1e-10 m (rad). At tight tolerances: at loose ones roundoff
    alone can change IDAS's step sequence, and the two then differ by its tolerance (the exact
    model at rtol 1e-6: 2e-7 m, 644 and 642 steps; at rtol 1e-8: 4e-12 m). The exact model is
    left to the test above: its stiff axial motion amplifies roundoff into the step sequence at
    any tolerance (under the torque: 7e-11 m at rtol 1e-6, 6e-9 m at 1e-8, 7042 and 7045 steps)."""
    shared = HubBeamModel.build(basis, SIZES[basis], WU_HAUG, coupling)
    parametric = shared.with_beam(beam)
    baked = HubBeamModel.build(basis, SIZES[basis], beam, coupling, parametric=False)
    kw = dict(t_end=1.5, dt=0.05, progress=False, rtol=1e-8, atol=1e-10)
    a, b = simulate(parametric, drive, **kw), simulate(baked, drive, **kw)
    for name in ("theta", "tip_ux", "tip_uy"):
        assert np.abs(a[name] - b[name]).max() <= 1e-10, name
    assert _rel(a["torque"], b["torque"]) < 1e-8
    # one DAE for every value: the parametric model's is the shared model's
    assert system(parametric, drive) is system(shared, SpinUp(1.0, 2.0) if drive.kind == "prescribed" else drive)


def test_the_parameters_are_named_in_a_documented_order():
    model = HubBeamModel.build("nspim", 4)
    assert model.parameter_names == ("E", "rho", "S", "I", "J_h", "a")
    np.testing.assert_array_equal(model.parameter_values, [WU_HAUG.E, WU_HAUG.rho, WU_HAUG.S, WU_HAUG.I,
                                                           WU_HAUG.hub_inertia, WU_HAUG.hub_radius])
    s = system(model, SineTorque(10.0, 10.0))
    assert s.p_names == ("t_shift", "E", "rho", "S", "I", "J_h", "a", "tau0", "tt")
    assert s.dae["p"].numel() == len(s.p_names) and "p[9] = (t_shift, E" in s.describe()
    assert system(HubBeamModel.build("nspim", 4, parametric=False), SpinUp()).p_names == ("t_shift",)


def test_another_length_is_another_model():
    model = HubBeamModel.build("nspim", 4)
    with pytest.raises(ValueError, match="beam.length"):
        model.with_beam(WU_HAUG.replace(length=9.0))
    with pytest.raises(ValueError, match="baked"):
        HubBeamModel.build("nspim", 4, parametric=False).with_beam(OTHER)


def test_any_beam_from_the_command_line():
    """--beam names the beam, each option overrides one of its parameters."""
    import argparse

    from symbeam.cli.commands._common import add_simulation_arguments, beam_from
    p = argparse.ArgumentParser()
    add_simulation_arguments(p)
    kane = Beam.named("kane")
    assert beam_from(p.parse_args(["--beam", "kane"])) == kane
    own = beam_from(p.parse_args(["--beam", "kane", "--length", "6", "--rho", "2700", "--S", "3e-4", "--I", "1e-7",
                                  "--E", "7.1e10", "--jh", "2", "--hub-radius", "0.5"]))
    assert own == Beam(length=6.0, E=7.1e10, S=3e-4, I=1e-7, rho=2700.0, hub_radius=0.5, hub_inertia=2.0)
    assert beam_from(p.parse_args([])) == WU_HAUG
    assert kane.length == 10.0 and kane.EI == pytest.approx(1.4e4) and kane.mass_per_length == pytest.approx(1.2)


#: a payload, both dampings and gravity (values of every term's parameters), and others of them
LOADED = WU_HAUG.replace(tip_mass=2.0, tip_inertia=0.3, tip_offset=0.4, axial_damping=1e3, bending_damping=5.0,
                         gravity=9.81, gravity_angle=0.3)
LOADED_OTHER = OTHER.replace(tip_mass=0.7, tip_inertia=0.1, tip_offset=-0.2, axial_damping=3e3, bending_damping=2.0,
                             gravity=3.7, gravity_angle=-0.5)


@pytest.mark.parametrize("basis,coupling", [("nspim", "exact"), ("fem", "full"), ("amm", "first-order")])
def test_the_terms_parameters_are_symbols_like_the_beams(basis, coupling):
    """m_t, J_t, d_t, d_eps, d_K, g and the gravity angle are inputs p of one derivation: derived
    with some values and given others (with_beam), the DAE and its Jacobian are those of a model
    with the others baked in, to 1e-13; named after the beam's six, in their documented order."""
    parametric = HubBeamModel.build(basis, SIZES[basis], LOADED, coupling).with_beam(LOADED_OTHER)
    assert parametric.parameter_names == ("E", "rho", "S", "I", "J_h", "a", "m_t", "J_t", "d_t", "d_eps", "d_K",
                                          "g", "g_angle")
    np.testing.assert_array_equal(parametric.parameter_values[6:], [0.7, 0.1, -0.2, 3e3, 2.0, 3.7, -0.5])
    baked = HubBeamModel.build(basis, SIZES[basis], LOADED_OTHER, coupling, parametric=False)
    for drive in (SpinUp(9.0, 6.0), SineTorque(20.0, 3.0)):
        sa, sb = system(parametric, drive), system(baked, drive)
        fa, fb = sa.function(), sb.function()
        rng = np.random.default_rng(4)
        t, x, z = rng.uniform(0, 5), rng.normal(0, 1e-2, sa.n_x), rng.normal(0, 1, sa.n_z)
        outs_a, outs_b = fa(t, x, z, sa.parameters(parametric, drive), []), fb(t, x, z, sb.parameters(baked, drive), [])
        assert max(_rel(u, v) for u, v in zip(outs_a, outs_b)) < 1e-13
        jac = dict(zip(fa.jacobian().name_out(), fa.jacobian()(t, x, z, sa.parameters(parametric, drive), [], *outs_a)))
        for name, v in zip(fb.jacobian().name_out(), fb.jacobian()(t, x, z, sb.parameters(baked, drive), [], *outs_b)):
            if not name.endswith("_p"):
                assert _rel(jac[name], v) < 1e-13, name


def test_a_model_without_a_term_refuses_values_that_need_it():
    bare = HubBeamModel.build("nspim", 4)
    with pytest.raises(ValueError, match="terms"):
        bare.with_beam(WU_HAUG.replace(tip_mass=1.0))
    assert HubBeamModel.build("nspim", 4, terms=("tip",)).with_beam(WU_HAUG.replace(tip_mass=1.0)).parameter_values[6] == 1.0
    assert bare.with_beam(WU_HAUG.replace(tip_offset=0.5)).parameter_names == bare.parameter_names   # no body: no term


def test_a_sweep_of_the_tip_mass_shares_one_derivation(tmp_path):
    """``symbeam sweep spinup --tip-mass 0:2:1``: one derivation for every point (the tip term
    from zero mass up), the rows those of direct runs, the tip lagging more with more mass."""
    import json

    from symbeam.cli import main
    from symbeam.analysis.sweep import cache_stats, clear_model_cache
    clear_model_cache()
    out = tmp_path / "tip.json"
    assert main(["sweep", "spinup", "--basis", "nspim", "--nodes", "5", "--tip-mass", "0:2:1", "--t-end", "4",
                 "--dt", "0.5", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [r["parameters"]["tip_mass"] for r in rows] == [0.0, 1.0, 2.0] and cache_stats()["builds"] == 1
    for r in rows:
        beam = WU_HAUG.replace(tip_mass=r["parameters"]["tip_mass"])
        ref = simulate(HubBeamModel.build("nspim", 5, beam, terms=("tip",)), SpinUp(4.0, 15.0), t_end=4.0, dt=0.5,
                       progress=False)
        assert r["peak_tip_uy"] == np.abs(ref["tip_uy"]).max()
    peaks = [r["peak_tip_uy"] for r in rows]
    assert peaks[0] < peaks[1] < peaks[2]
