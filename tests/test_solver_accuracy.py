"""The default integrator settings are accurate: tip deflection within 1e-4 m of a tight run."""

from __future__ import annotations

import numpy as np
import pytest

from symbeam import HubBeamModel, SpinUp, simulate


@pytest.mark.parametrize("basis, size, solver, coupling", [
    ("nspim", 11, "idas", "exact"), ("nspim", 11, "cvodes", "exact"), ("fem", 5, "idas", "exact"),
    ("amm", 3, "idas", "exact"), ("nspim", 11, "idas", "full"), ("fem", 5, "idas", "full")])
def test_default_tolerances_meet_1e_4_m_on_the_spinup(basis, size, solver, coupling):
    # atol is in metres whatever the coordinates (nodal values, Hermite slopes, modal amplitudes)
    model = HubBeamModel.build(basis, size, coupling=coupling)
    drive = SpinUp(4.0, 15.0)
    default = simulate(model, drive, t_end=6.0, dt=0.01, solver=solver, progress=False)
    tight = simulate(model, drive, t_end=6.0, dt=0.01, solver=solver, rtol=1e-10, atol=1e-12, progress=False)
    assert np.abs(default["tip_uy"] - tight["tip_uy"]).max() < 1e-4
    assert default.meta["steps"] > 0


def test_chunked_run_equals_the_tight_reference_on_a_non_uniform_grid():
    model = HubBeamModel.build("fem", 3)
    t = np.r_[0.0, np.cumsum(np.linspace(0.02, 0.08, 40))]
    res = simulate(model, SpinUp(4.0, 15.0), t=t, progress=False)
    ref = simulate(model, SpinUp(4.0, 15.0), t=t, rtol=1e-10, atol=1e-12, progress=False)
    assert np.abs(res["tip_uy"] - ref["tip_uy"]).max() < 1e-4
