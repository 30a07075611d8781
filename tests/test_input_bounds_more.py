"""More inputs of physical size: a hub inertia that makes the mass matrix numerically singular
refused naming it and its bound, the hub-rate bound on every beam of a structure, a static
solution past the elastic law's strains flagged."""

import re

import numpy as np
import pytest

from symbeam import Beam, HubBeamModel, simulate
from symbeam.drive import SineTorque
from symbeam.cli import main as cli_main


def test_a_hub_inertia_dwarfing_the_beam_is_refused_naming_it_with_a_bound_that_holds(capsys):
    """J_h = 1e25 makes the hub's row of M 1e25 against the beam's eigenvalues of about 0.02:
    refused as hub_inertia with the largest J_h the mass-matrix condition admits; half that bound
    starts, twice it is refused, so the bound is the one that decides."""
    beam = Beam.named("wu-haug")
    assert cli_main(["torque", "--jh", "1e25", "--nodes", "5", "--t-end", "0.1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "hub_inertia=1e+25" in err and "beam's rigid inertia" in err, err
    most = float(re.search(r"J_h at most about (\S+) kg m\^2", err).group(1))
    # the model's beam eigenvalues, computed here: the smallest of M without the hub's row
    model = HubBeamModel.build("nspim", 5, beam)
    z = np.zeros(model.n)
    M = np.array(model.eom.mass_matrix(z, z), dtype=float)
    lo = np.linalg.eigvalsh(M[1:, 1:])[0]
    assert most == pytest.approx(lo / 1e-12, rel=0.02)           # the hub's row at most lo / 1e-12
    res = simulate(HubBeamModel.build("nspim", 5, beam.replace(hub_inertia=0.5 * most)), SineTorque(),
                   t_end=0.01, dt=0.005, progress=False)
    assert np.isfinite(res["theta"]).all()
    with pytest.raises(ValueError, match=r"^hub_inertia=.*J_h at most about"):
        simulate(HubBeamModel.build("nspim", 5, beam.replace(hub_inertia=2 * most)), SineTorque(),
                 t_end=0.01, dt=0.005, progress=False)


def test_the_hub_rate_bound_holds_for_every_beam_of_a_structure():
    """A hub with the Wu & Haug beam (tip at sqrt(E / rho) at 624 rad/s) and one twice as long
    on a hub radius of 1 m (at 1/17 m of it: 17 m from the axis, 294 rad/s): the second binds.
    A spin-up past it is refused naming beam 2, one below it runs; a torque whose impulse would
    give the rigid structure (J_h + both beams' rigid inertia, computed here) more is refused."""
    from symbeam.bases import make_basis
    from symbeam.drive import SpinUp
    from symbeam.model.structure import Mount, Structure
    b1 = Beam.named("wu-haug")
    b2 = b1.replace(length=16.0, hub_radius=1.0)
    pair = HubBeamModel.of(Structure((Mount(b1, make_basis("fem", 2, 8.0), "exact", 0.0),
                                      Mount(b2, make_basis("fem", 2, 16.0), "exact", np.pi))))
    wave = np.sqrt(b1.E / b1.rho)
    limit = wave / 17.0
    with pytest.raises(ValueError, match=rf"^drive=SpinUp.*at most {limit:.4g} rad/s \(beam 2's\)"):
        simulate(pair, SpinUp(omega0=1.02 * limit, ts=0.1), t_end=0.1, dt=0.05, progress=False)
    # below the second beam's limit (and far past the first's own share of it) the run starts
    res = simulate(pair, SpinUp(omega0=0.05 * limit, ts=0.1), t_end=0.1, dt=0.05, progress=False)
    assert res["omega"][-1] == pytest.approx(0.05 * limit, rel=1e-6)
    J = 1.0 + b1.beam_inertia + b2.beam_inertia                # rho S ((a + L)^3 - a^3) / 3 each
    assert b2.beam_inertia == pytest.approx(b1.rho * b1.S * (17.0**3 - 1.0) / 3)
    # the impulse over the half period tt / 2 is tau0 tt / pi; the check sums it by the trapezoid
    # rule on the output grid, (pi / n) cot(pi / 2n) / 2 of it on n intervals
    tau0, n = 1.05 * limit * J * np.pi / 0.2, 10
    rate = tau0 * 0.2 / np.pi * (np.pi / n) / np.tan(np.pi / (2 * n)) / 2 / J
    with pytest.raises(ValueError, match=rf"^drive=SineTorque.*beam 2's.*rigid system up to {rate:.4g} rad/s"):
        simulate(pair, SineTorque(tau0=tau0, tt=0.2), t_end=0.1, dt=0.1 / n, progress=False)
    simulate(pair, SineTorque(tau0=0.01 * limit * J * np.pi / 0.2, tt=0.2), t_end=0.01, dt=0.005, progress=False)


def test_exact_statics_past_the_elastic_laws_strains_warn_with_the_strain_of_the_solution(capsys):
    """A tip force P on a cantilever of axial stiffness EA: the axial strain is at most P / EA
    (the tension along the tangent is at most P). At P / EA = 0.2 the warning gives the peak
    strain, matched here by |(1 + u', v')| - 1 sampled densely from the solution's own fields;
    at P / EA = 0.05 no word; the CLI's 1e30 N (strain 1e24) warns in one line, exit 0."""
    import warnings
    from symbeam import HermiteFEM
    from symbeam.analysis.static import STRAIN_WARN, Load, solve_static
    x = np.linspace(0.0, 1.0, 2001)
    for P, loud in ((20.0, True), (5.0, False)):
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            sol = solve_static(HermiteFEM(10, 1.0), 1.0, Load(end_force=P), model="exact", EA=100.0, steps=20)
        eps = np.hypot(1 + sol.axial(x, 1), sol(x, 1)) - 1
        assert eps.max() <= P / 100.0 * (1 + 1e-3)
        assert (eps.max() > STRAIN_WARN) == loud and len(seen) == int(loud)
        if loud:
            peak = float(re.search(r"axial strain reaches (\S+), past 0.1", str(seen[0].message)).group(1))
            assert peak == pytest.approx(eps.max(), rel=0.02)
    assert cli_main(["static", "--model", "exact", "--load", "tip-force", "--force", "1e30", "--basis", "fem",
                     "--dofs", "12"]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "axial strain" in ln]
    assert len(lines) == 1 and "warning" in lines[0] and float(re.search(r"reaches (\S+),", lines[0]).group(1)) > 1e23
