"""Statics of the three bases against the exact solutions of Euler-Bernoulli statics."""

import dataclasses
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from symbeam import AssumedModes, HermiteFEM, NSPIM, ShapeBasis
from symbeam.cli import main as cli_main
from symbeam.analysis.closed_form import exact_deflection, exact_polynomial
from symbeam.analysis.static import Load, solve_static

UNIFORM_BCS = ["cantilever", "simply-simply", "clamped-simply"]
X = np.linspace(0.0, 1.0, 2001)


def order(h, err) -> float:
    """Slope of log(err) against log(h)."""
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


def nodal_excess(nodes, bc: str) -> np.ndarray:
    """NS-PIM minus exact deflection under q = 1 at the nodes whose deflection is free."""
    sol = solve_static(NSPIM(np.asarray(nodes, dtype=float), length=1.0, bc=bc))
    exact = exact_deflection(bc, "uniform", sol.x)
    return (sol.v - exact)[exact != 0.0]


def random_nodes(rng, n: int = 22, jitter: float | None = None) -> np.ndarray:
    """``n`` nodes on [0, 1]: sorted uniform random interior nodes, or even ones moved by +-jitter*h."""
    if jitter is None:
        return np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1.0, n - 2)), [1.0]])
    nodes = np.linspace(0.0, 1.0, n)
    nodes[1:-1] += rng.uniform(-jitter, jitter, n - 2) / (n - 1)
    return nodes


# --- the references themselves -----------------------------------------------------------
@pytest.mark.parametrize("bc", UNIFORM_BCS)
@pytest.mark.parametrize("load", ["uniform", "tip-moment"])
def test_exact_solutions_solve_the_boundary_value_problem(bc, load):
    q, EI, L, Me = 2.0, 3.0, 1.7, 0.6
    v = exact_polynomial(bc, load, q=q, EI=EI, L=L, Me=Me)
    d = [v.deriv(k) for k in range(4)]
    q_in = q if load == "uniform" else 0.0
    xs = np.linspace(0, L, 7)
    np.testing.assert_allclose(EI * v.deriv(4)(xs), q_in, atol=1e-12)
    moment_at_L = Me if load == "tip-moment" else 0.0
    np.testing.assert_allclose([d[0](0.0), d[1](0.0) if bc != "simply-simply" else d[2](0.0)], 0.0,
                               atol=1e-12)
    if bc == "cantilever":       # free end: M = EI v'' = Me, Q = -EI v''' = 0
        np.testing.assert_allclose([EI * d[2](L), EI * d[3](L)], [moment_at_L, 0.0], atol=1e-12)
    else:                        # simply supported end: v = 0, M = Me
        np.testing.assert_allclose([d[0](L), EI * d[2](L)], [0.0, moment_at_L], atol=1e-12)


def test_exact_headline_values():
    assert exact_deflection("cantilever", "uniform", 1.0) == pytest.approx(1 / 8)
    assert exact_deflection("simply-simply", "uniform", 0.5) == pytest.approx(5 / 384)
    v = exact_deflection("clamped-simply", "uniform", X)
    assert v.max() == pytest.approx(0.005416, abs=5e-7) and X[v.argmax()] == pytest.approx(0.5785, abs=1e-3)
    assert exact_deflection("cantilever", "tip-moment", 2.0, Me=3.0, EI=2.0, L=2.0) == pytest.approx(3.0)
    assert exact_deflection("simply-sliding", "uniform", X) is None
    with pytest.raises(ValueError, match=r"load='gravity' is not allowed: one of \['uniform', 'tip-moment', 'tip-force'\]"):
        exact_deflection("cantilever", "gravity", X)


# --- convergence ------------------------------------------------------------------------
@pytest.mark.parametrize("bc", UNIFORM_BCS)
def test_nspim_nodal_deflection_converges_at_second_order(bc):
    exact = exact_polynomial(bc, "uniform")
    nodes = np.array([11, 21, 41, 81])
    err = [np.abs(solve_static(NSPIM(n, length=1.0, bc=bc)).v - exact(np.linspace(0, 1, n))).max()
           for n in nodes]
    assert 1.95 < order(1.0 / (nodes - 1), err) < 2.05          # measured 2.000, 2.000, 1.996
    rng = np.random.default_rng(1)                               # irregular nodes: same order
    sets = [random_nodes(rng, n, jitter=0.3) for n in nodes]
    err = [np.abs(nodal_excess(s, bc)).max() for s in sets]
    assert 1.8 < order([np.diff(s).max() for s in sets], err) < 2.3   # measured 2.05, 1.99, 2.06


@pytest.mark.parametrize("bc", UNIFORM_BCS)
def test_fem_is_exact_at_nodes_and_fourth_order_between(bc):
    """Hermite FEM under a uniform load is nodally exact (1D superconvergence: the Green's
    function lies in the space), so its error is the cubic Hermite interpolation error of the
    quartic exact solution, ``max |v - v_h| = q h^4 / (384 EI)``: order 4 in v, 3 in v'."""
    exact = exact_polynomial(bc, "uniform")
    elements = np.array([5, 10, 20, 40])
    sols = [solve_static(HermiteFEM(n, length=1.0, bc=bc)) for n in elements]
    for s in sols:
        np.testing.assert_allclose(s.v, exact(s.x), rtol=0, atol=1e-10)
    err = [np.abs(s(X) - exact(X)).max() for s in sols]
    np.testing.assert_allclose(err, 1.0 / (384 * elements**4), rtol=1e-3)
    assert 3.95 < order(1.0 / elements, err) < 4.05                           # measured 4.000
    slope_err = [np.abs(s(X, 1) - exact.deriv()(X)).max() for s in sols]
    assert 2.95 < order(1.0 / elements, slope_err) < 3.05                     # measured 3.000


@pytest.mark.parametrize("bc", UNIFORM_BCS)
def test_amm_converges_with_the_number_of_modes(bc):
    exact = exact_polynomial(bc, "uniform")
    modes = np.array([3, 6, 12])
    err = [np.abs(solve_static(AssumedModes(m, length=1.0, bc=bc))(X) - exact(X)).max() for m in modes]
    assert np.all(np.diff(err) < 0) and err[0] < 3e-5 and err[-1] < 2e-7
    # modal load coefficients ~ 1/(i beta_i^4): the truncation error falls like m^-4
    assert 3.5 < order(1.0 / modes[1:], err[1:]) < 4.5          # measured 3.98, 3.92, 3.77


@pytest.mark.parametrize("bc", UNIFORM_BCS)
def test_three_bases_agree_with_the_paper_discretisation(bc):
    """22 DOFs NS-PIM and FEM, 3-mode AMM: the three are indistinguishable on a plot (Fig 3)."""
    exact = exact_polynomial(bc, "uniform")
    scale = np.abs(exact(X)).max()
    for basis in (NSPIM(22, 1.0, bc), HermiteFEM(10, 1.0, bc), AssumedModes(3, 1.0, bc)):
        assert np.abs(solve_static(basis)(X) - exact(X)).max() < 0.02 * scale, basis


# --- the upper bound --------------------------------------------------------------------
@pytest.mark.parametrize("bc", UNIFORM_BCS)
def test_nspim_is_an_upper_bound_at_every_node_of_uniform_node_sets(bc):
    for n in [3, 4, 5, 8, 11, 22, 41, 80, 151]:
        assert np.all(nodal_excess(np.linspace(0, 1, n), bc) > 0), n


def test_nspim_cantilever_is_an_upper_bound_on_random_node_sets():
    rng = np.random.default_rng(0)
    for jitter in (None, 0.3):     # measured: 0 violations of 200 in either kind of set
        for _ in range(200):
            assert np.all(nodal_excess(random_nodes(rng, jitter=jitter), "cantilever") > 0)


def test_nspim_upper_bound_fails_on_some_irregular_supported_node_sets():
    """The paper's bound is not a theorem for this rotation-free beam: no compatible
    discretisation with the same linear functions exists to compare with. Measured on
    200 sets of 22 nodes with sorted uniform random interior nodes: the nodal bound is
    violated for 173 simply-simply and 98 clamped-simply sets (none for the cantilever)."""
    # simply-simply, nodes (0, 0.2, 1), one DOF v at 0.2: cell slopes 5v and -1.25v, kappa =
    # -12.5v on l_s = 0.5 (kappa = 0 at both pinned ends), so K = 78.125; f = int hat = 0.5
    sol = solve_static(NSPIM([0.0, 0.2, 1.0], length=1.0, bc="simply-simply"))
    assert sol.v[1] == pytest.approx(0.5 / 78.125, rel=1e-13)
    assert sol.v[1] < exact_deflection("simply-simply", "uniform", 0.2) == pytest.approx(0.2 * 0.928 / 24)
    # clamped-simply, nodes (0, a, 1): K = 2/a^3 + 2/(a^2 (1-a)^2); a small first cell at the clamp stiffens
    a = 0.1
    sol = solve_static(NSPIM([0.0, a, 1.0], length=1.0, bc="clamped-simply"))
    assert sol.v[1] == pytest.approx(0.5 / (2 / a**3 + 2 / (a**2 * (1 - a) ** 2)), rel=1e-13)
    assert sol.v[1] < 0.5 * exact_deflection("clamped-simply", "uniform", a)
    # a common meshfree node set: 22 Chebyshev-Lobatto nodes, simply-simply
    cheb = 0.5 - 0.5 * np.cos(np.pi * np.arange(22) / 21)
    assert nodal_excess(cheb, "simply-simply").min() < -5e-6 and np.all(nodal_excess(cheb, "cantilever") > 0)
    # random sets (seed 0, as in the cantilever test): violations are common
    rng = np.random.default_rng(0)
    violated = {bc: 0 for bc in ("simply-simply", "clamped-simply")}
    for _ in range(50):
        nodes = random_nodes(rng)
        for bc in violated:
            violated[bc] += nodal_excess(nodes, bc).min() < 0
    assert violated["simply-simply"] > 25 and violated["clamped-simply"] > 10, violated   # measured 42, 27


def test_compliance_bound_holds_only_where_measured():
    """The energy form of the bound, ``f.c >= int q v dx`` (``f.c`` = twice the strain energy):
    it holds on even node sets for the clamped ends, but fails for simply-simply on 185 of
    the 197 even sets n = 3..199 although every nodal deflection is above the exact one: the
    linear interpolant of a concave deflection under-integrates the load's work."""
    for bc, above in (("cantilever", True), ("clamped-simply", True), ("simply-simply", False)):
        exact = exact_polynomial(bc, "uniform").integ()
        for n in (5, 11, 22, 41):
            assert (solve_static(NSPIM(n, 1.0, bc)).compliance > exact(1.0) - exact(0.0)) == above, (bc, n)


# --- end moment: carried exactly without a rotation DOF -----------------------------------
def test_nspim_reproduces_the_end_moment_solution_at_the_nodes():
    rng = np.random.default_rng(2)   # (round-off grows with the condition of K, ~1e-10 at 60 nodes)
    node_sets = [np.linspace(0, 1, n) for n in (3, 5, 22, 41)] + [random_nodes(rng, jitter=0.4) for _ in range(20)]
    for nodes in node_sets:
        sol = solve_static(NSPIM(nodes, length=1.0), load=Load(end_moment=1.0))
        np.testing.assert_allclose(sol.v, nodes**2 / 2, rtol=0, atol=1e-10)
    sol = solve_static(NSPIM(22, length=2.0), EI=4.0, load=Load(end_moment=3.0))   # Me x^2 / (2 EI)
    np.testing.assert_allclose(sol.v, 3.0 * sol.x**2 / 8.0, rtol=0, atol=1e-10)


@pytest.mark.parametrize("bc", ["simply-simply", "clamped-simply"])
def test_end_moment_on_a_simply_supported_end_converges(bc):
    exact = exact_polynomial(bc, "tip-moment")
    nodes = np.array([11, 21, 41])
    err = [np.abs(solve_static(NSPIM(n, 1.0, bc), load=Load(end_moment=1.0)).v - exact(np.linspace(0, 1, n))).max()
           for n in nodes]
    assert err[-1] < 1e-3 and (err[0] < 1e-12 or order(1.0 / (nodes - 1), err) > 1.9)
    fem = solve_static(HermiteFEM(4, 1.0, bc), load=Load(end_moment=1.0))   # cubic: FEM exact
    np.testing.assert_allclose(fem(X), exact(X), atol=1e-13)


def test_loads_superpose():
    basis = HermiteFEM(8, length=1.0)
    parts = [Load(q=2.0), Load(point=(0.3, -1.5)), Load(end_moment=0.7)]
    total = solve_static(basis, 1.3, Load(q=2.0, point=(0.3, -1.5), end_moment=0.7))
    np.testing.assert_allclose(total.v, sum(solve_static(basis, 1.3, p).v for p in parts), atol=1e-14)
    # point force F at the tip: F L^3 / (3 EI), exact for Hermite elements
    assert solve_static(basis, 2.0, Load(point=(1.0, 3.0)))(1.0)[0] == pytest.approx(0.5, rel=1e-12)


# --- the solution object and bad input ---------------------------------------------------
def test_static_solution_is_immutable_and_sampled_where_the_basis_reports():
    sol = solve_static(AssumedModes(3, length=1.0))
    assert sol.x.shape == sol.v.shape == (101,)
    np.testing.assert_allclose(sol(sol.x), sol.v)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sol.EI = 2.0
    with pytest.raises(ValueError, match="read-only"):
        sol.v[0] = 1.0
    assert solve_static(NSPIM(7, 1.0)).x.tolist() == np.linspace(0, 1, 7).tolist()


class _Monomials(ShapeBasis):
    """A user basis v = a1 x + a2 x^2 that forgets the clamped slope: x has no strain energy."""

    name, degree = "monomials", 2
    breakpoints = np.array([0.0, 1.0])
    transverse_labels, axial_labels = ["a1", "a2"], []
    raw_dofs = 2

    def transverse(self, x, d=0):
        x = self._check_x(x)
        return np.stack([x if d == 0 else np.ones_like(x) * (d == 1),
                         [x**2, 2 * x, 2 + 0 * x][d] if d < 3 else 0 * x], axis=1)

    def axial(self, x, d=0):
        return np.zeros((len(self._check_x(x)), 0))


def test_bad_static_input_names_the_argument():
    basis = NSPIM(5, length=1.0)
    with pytest.raises(ValueError, match=r"EI=0.0 is not allowed: a finite number > 0"):
        solve_static(basis, EI=0.0)
    with pytest.raises(ValueError, match=r"load=1.0 is not allowed: a symbeam.analysis.static.Load"):
        solve_static(basis, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"x0=.*1.5.* is not allowed: points in \[0, L\]"):
        solve_static(basis, 1.0, Load(point=(1.5, 1.0)))
    with pytest.raises(ValueError, match=r"point=3 is not allowed: a pair \(x0, F\)"):
        Load(point=3)
    with pytest.raises(ValueError, match=r"q=inf is not allowed: a finite number"):
        Load(q=float("inf"))
    with pytest.raises(ValueError, match=r"basis='monomials: .*' is not allowed: .*singular"):
        solve_static(_Monomials(1.0, "cantilever"))


# --- the example and the command line ----------------------------------------------------
def test_static_tables_example_runs(tmp_path, capsys):
    path = Path(__file__).parents[1] / "examples" / "static_tables.py"
    spec = importlib.util.spec_from_file_location("static_tables", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    assert example.main(["--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for title in ("Table 1", "Table 2", "Table 3", "Fig 5", "tip deflection"):
        assert title in out
    assert (tmp_path / "fig3_static_uniform.png").stat().st_size > 10_000
    assert (tmp_path / "fig5_end_moment.png").stat().st_size > 10_000
    columns = example.table("clamped-simply", "uniform")
    np.testing.assert_allclose(columns["FEM"], columns["Exact"], atol=1e-12)   # FEM nodes on the grid
    np.testing.assert_allclose(columns["NS-PIM"], columns["Exact"], atol=1e-4)


def test_cli_static_writes_json(tmp_path, capsys):
    path = tmp_path / "sub" / "v.json"
    assert cli_main(["static", "--bc", "simply-simply", "--basis", "fem", "--dofs", "22", "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert (data["basis"], data["dofs"], len(data["x"])) == ("fem", 22, 11)
    np.testing.assert_allclose(data["v"], data["v_exact"], atol=1e-12)
    assert "v_exact" in capsys.readouterr().out
    assert cli_main(["static", "--basis", "amm", "--dofs", "3", "--load", "tip-moment", "--moment", "2",
                     "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert len(data["x"]) == len(data["v"]) == 101
    assert data["v_exact"][-1] == pytest.approx(1.0) and data["v"][-1] == pytest.approx(1.0, rel=0.05)


def test_cli_static_reports_bad_input(capsys):
    assert cli_main(["static", "--basis", "fem", "--dofs", "7"]) == 2
    assert "dofs=7 is not allowed" in capsys.readouterr().err
    assert cli_main(["static", "--EI", "-1"]) == 2
    assert "EI=-1.0 is not allowed" in capsys.readouterr().err
