"""Property-based checks (hypothesis): every input gives a finite result or a clear error of
the project's own kind (ValueError naming the argument, SymbeamError); never a raw exception.
Small models and few examples keep them to a few seconds."""

import math
import os

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st

from symbeam import Beam, HubBeamModel, simulate
from symbeam.bases import NSPIM, HermiteFEM
from symbeam.cli import main as cli_main
from symbeam.drive import SineTorque, SpinUp
from symbeam.errors import SymbeamError
from symbeam.analysis.static import Load, solve_static

# Under CI (CI=true) the examples are derandomised, so that a landing never depends on the draw;
# by hand they are random (explore further with --hypothesis-seed=N).
FAST = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow],
                derandomize=bool(os.environ.get("CI")))
anything = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                     st.just(0.0), st.just(-1.0))


@FAST
@given(length=anything, E=anything, S=anything, I=anything, rho=anything, a=anything, jh=anything)
def test_beam_parameters_are_valid_or_refused_by_name(length, E, S, I, rho, a, jh):
    try:
        beam = Beam(length=length, E=E, S=S, I=I, rho=rho, hub_radius=a, hub_inertia=jh)
    except ValueError as err:
        assert "is not allowed" in str(err)
        return
    assert all(math.isfinite(v) for v in (beam.EI, beam.ES, beam.beam_inertia))


@FAST
@given(st.lists(st.floats(0.0, 8.0, allow_nan=False), min_size=1, max_size=12), st.sampled_from([NSPIM, HermiteFEM]))
def test_any_node_set_gives_a_basis_or_a_named_error(inner, cls):
    nodes = np.r_[0.0, sorted(inner), 8.0]
    try:
        basis = cls(nodes, 8.0)
    except ValueError as err:
        assert "nodes" in str(err) or "elements" in str(err)
        return
    try:
        sol = solve_static(basis, 2.0, Load(q=1.0))
    except ValueError as err:              # nodes so close that the stiffness is singular
        assert "is not allowed" in str(err)
        return
    assert np.all(np.isfinite(sol.v)) and sol.compliance > 0


_MODEL = {}


def _model():
    if not _MODEL:
        _MODEL["m"] = HubBeamModel.build("nspim", 3)
    return _MODEL["m"]


@settings(max_examples=15, deadline=None)
@given(omega0=anything, ts=anything, tau0=anything, rtol=anything, atol=anything, torque=st.booleans())
def test_drives_and_tolerances_give_a_result_or_a_clear_error(omega0, ts, tau0, rtol, atol, torque):
    try:
        drive = SineTorque(tau0, ts) if torque else SpinUp(omega0, ts)
        res = simulate(_model(), drive, t_end=0.2, dt=0.05, rtol=rtol, atol=atol, progress=False)
    except ValueError as err:
        assert "is not allowed" in str(err)
        return
    except SymbeamError as err:            # the integrator failed: said when, partial kept
        assert "failed at t =" in str(err) and err.partial is not None
        return
    assert np.all(np.isfinite(res["tip_uy"]))


_words = st.sampled_from(["--nodes", "--elements", "--modes", "--E", "--jh", "--t-end", "--dt", "--rtol",
                          "--atol", "--basis", "--model", "--omega0", "--ts", "--json", "--plot", "--hub-radius"])
_values = st.sampled_from(["0", "-1", "nan", "inf", "1e308", "3", "0.05", "amm", "fem", "", "x.txt", "zero"])


@settings(max_examples=20, deadline=None)
@given(st.lists(st.tuples(_words, _values), max_size=3))
def test_the_cli_never_ends_in_a_raw_exception(tmp_path_factory, pairs):
    args = ["spinup", "--t-end", "0.1", "--nodes", "3", "--quiet"]
    for flag, value in pairs:
        if flag in ("--json", "--plot") and value != "":       # in a temporary folder, never the tree
            value = str(tmp_path_factory.mktemp("o") / (value if value == "x.txt" else f"r{value}.png"))
        args += [flag, value]
    try:
        status = cli_main(args)
    except SystemExit as exit_:            # argparse: a value of the wrong type
        assert exit_.code == 2
        return
    assert status in (0, 1, 2)
