"""Statics and free vibration for every well-posed pair of end conditions, every basis, both
static models, against closed forms computed here: the polynomial solution of
``EI v'''' = q`` with the pair's four end conditions, and the roots of the pair's frequency
determinant. A non-unit beam (``L``, ``EI``, ``rho S`` not 1), so that a swapped argument or
a length taken as 1 shows."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.optimize import brentq

from symbeam import AssumedModes, HermiteFEM, NSPIM
from symbeam.bc import End, check_well_posed
from symbeam.analysis.closed_form import elastica
from symbeam.analysis.static import Load, natural_frequencies, solve_static

from chain_reference import chain_sag

L, EI, RHO_S = 2.5, 3.2, 0.7
ENDS = ["clamped", "simply", "sliding", "free"]


def _well_posed(pair) -> bool:
    try:
        check_well_posed((End(pair[0]), End(pair[1])))
    except ValueError:
        return False
    return True


PAIRS = [p for p in itertools.product(ENDS, ENDS) if _well_posed(p)]
#: the end moment needs a right end free to turn, the end force one free to move
MOMENT_PAIRS = [p for p in PAIRS if p[1] in ("simply", "free")]
FORCE_PAIRS = [p for p in PAIRS if p[1] in ("sliding", "free")]


def test_the_pairs_are_the_ten_well_posed_ones():
    assert len(PAIRS) == 10 and ("free", "clamped") in PAIRS and ("sliding", "sliding") not in PAIRS
    assert ("simply", "free") not in PAIRS and ("free", "free") not in PAIRS


def closed_form(pair, q=0.0, Me=0.0, P=0.0):
    """``v(x)`` solving ``EI v'''' = q`` on ``[0, L]``: ``v = q x^4 / (24 EI) + c0 + c1 x + c2 x^2 + c3 x^3``
    with, at each end, the pair's two conditions; at ``x = L`` the moment ``EI v'' = Me`` and the
    shear ``EI v''' = -P`` (a force ``P`` in +v) where the end leaves them free."""
    rows, rhs = [], []

    def cond(x, d, value):           # d-th derivative of the cubic part at x, and the particular part's
        rows.append([0.0 if k < d else np.prod(range(k - d + 1, k + 1)) * x ** (k - d) for k in range(4)])
        particular = q / (24 * EI) * np.prod(range(4 - d + 1, 5)) * x ** (4 - d)
        rhs.append(value - particular)

    for end, x, moment, force in ((pair[0], 0.0, 0.0, 0.0), (pair[1], L, Me, P)):
        if end in ("clamped", "simply"):
            cond(x, 0, 0.0)
        if end in ("clamped", "sliding"):
            cond(x, 1, 0.0)
        if end in ("simply", "free"):
            cond(x, 2, moment / EI)
        if end in ("sliding", "free"):
            cond(x, 3, -force / EI)
    c = np.linalg.solve(np.array(rows), np.array(rhs))
    return lambda x: q * x**4 / (24 * EI) + c[0] + c[1] * x + c[2] * x**2 + c[3] * x**3


def test_the_closed_form_is_the_textbook_one_where_there_is_one():
    x = np.linspace(0, L, 11)
    q, Me, P = 1.3, 0.4, 0.9
    np.testing.assert_allclose(closed_form(("clamped", "free"), q=q)(x),
                               q * x**2 * (6 * L**2 - 4 * L * x + x**2) / (24 * EI), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(closed_form(("simply", "simply"), q=q)(x),
                               q * x * (L**3 - 2 * L * x**2 + x**3) / (24 * EI), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(closed_form(("clamped", "clamped"), q=q)(x), q * x**2 * (L - x) ** 2 / (24 * EI),
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(closed_form(("clamped", "free"), Me=Me)(x), Me * x**2 / (2 * EI), rtol=1e-12)
    np.testing.assert_allclose(closed_form(("clamped", "free"), P=P)(x), P * x**2 * (3 * L - x) / (6 * EI), rtol=1e-12)
    # the guided (sliding) end under a force: P x^2 (3 L - 2 x) / (12 EI)
    np.testing.assert_allclose(closed_form(("clamped", "sliding"), P=P)(x), P * x**2 * (3 * L - 2 * x) / (12 * EI),
                               rtol=1e-12)


#: each basis and the accuracy it reaches on these smooth solutions (relative to the largest deflection):
#: FEM's cubics are exact for the end loads and at the nodes for q (between them h^4), NS-PIM 41 is
#: second order (about 1e-3 here), AMM's 12 modes converge slowly where an end load meets a mode
#: shape that cannot carry it
BASES = {"fem": (lambda bc: HermiteFEM(8, L, bc), None), "nspim": (lambda bc: NSPIM(41, L, bc), 6e-3),
         "amm": (lambda bc: AssumedModes(12, L, bc), 3e-2)}
CASES = ([(p, "uniform") for p in PAIRS] + [(p, "moment") for p in MOMENT_PAIRS]
         + [(p, "force") for p in FORCE_PAIRS])
LOADS = {"uniform": (Load(q=1.3), {"q": 1.3}), "moment": (Load(end_moment=0.4), {"Me": 0.4}),
         "force": (Load(end_force=0.9), {"P": 0.9})}


@pytest.mark.parametrize("pair,load", CASES, ids=[f"{a}-{b}-{k}" for (a, b), k in CASES])
@pytest.mark.parametrize("basis", sorted(BASES))
def test_linear_statics_are_the_closed_form(basis, pair, load):
    make, tol = BASES[basis]
    if basis == "amm" and load != "uniform":
        tol = 0.15 if load == "moment" and pair[1] == "simply" else 5e-2   # modes with v'' = 0 at a pinned end
    b = make(pair)
    sol = solve_static(b, EI, LOADS[load][0])
    x = np.linspace(0.0, L, 201)
    exact = closed_form(pair, **LOADS[load][1])(x)
    scale = np.abs(exact).max()
    assert scale > 0
    if basis == "fem":
        # the cubics hold the end loads' solutions exactly, and q's at the nodes; between nodes
        # the error is the interpolation error of the quartic, q h^4 / (384 EI) at most
        h = L / 8
        allowed = 1.3 * h**4 / (384 * EI) if load == "uniform" else 0.0
        assert np.abs(sol(b.nodes) - closed_form(pair, **LOADS[load][1])(b.nodes)).max() < 1e-10 * scale
        assert np.abs(sol(x) - exact).max() <= allowed * (1 + 1e-6) + 1e-10 * scale
    else:
        assert np.abs(sol(x) - exact).max() < tol * scale
    # the solution's sample points and its values there are the same deflection
    np.testing.assert_allclose(sol.v, sol(sol.x), rtol=1e-12, atol=1e-14 * scale)


@pytest.mark.parametrize("pair,load", [(p, "uniform") for p in PAIRS] + [(p, "moment") for p in MOMENT_PAIRS],
                         ids=[f"{a}-{b}-{k}" for (a, b), k in [(p, "uniform") for p in PAIRS]
                              + [(p, "moment") for p in MOMENT_PAIRS]])
@pytest.mark.parametrize("basis", ["fem", "nspim"])
def test_exact_statics_at_small_load_are_the_closed_form(basis, pair, load):
    """The geometrically exact beam under a load 1e-5 of ``EI / L^2``: deflections of ~1e-6 L,
    where the large-deflection terms (and the membrane force of two axially held ends, of relative
    order ``(v/L)^2 EA L^2 / EI``) are below 1e-6 of the linear ones. Its end tangents are the
    basis's own (NS-PIM: the end's fixed direction at a clamped or sliding end)."""
    make, tol = BASES[basis]
    tol = tol or 3e-4                        # FEM 8: (h / L)^4 of the largest deflection
    small = 1e-5
    loads = {"uniform": (Load(q=small * EI / L**3), {"q": small * EI / L**3}),
             "moment": (Load(end_moment=small * EI / L), {"Me": small * EI / L})}
    b = make(pair)
    sol = solve_static(b, EI, loads[load][0], model="exact", steps=1)
    x = np.linspace(0.0, L, 201)
    exact = closed_form(pair, **loads[load][1])(x)
    scale = np.abs(exact).max()
    assert np.abs(sol(x) - exact).max() < tol * scale
    linear = solve_static(b, EI, loads[load][0])
    assert np.abs(sol(x) - linear(x)).max() < 1e-5 * scale
    assert np.abs(sol.u).max() < 1e-3 * scale          # no axial load: a second-order shortening only


def frequency_roots(pair, count=3) -> np.ndarray:
    """``beta L`` of the first ``count`` modes of the pair: the roots of the determinant of the
    four end conditions on ``w = a cosh bx + b sinh bx + c cos bx + d sin bx`` (``x`` in units of L)."""
    def derivs(z, d):
        ch, sh, c, s = np.cosh(z), np.sinh(z), np.cos(z), np.sin(z)
        return [[ch, sh, c, s], [sh, ch, -s, c], [ch, sh, -c, -s], [sh, ch, s, -c]][d]

    need = {"clamped": (0, 1), "simply": (0, 2), "sliding": (1, 3), "free": (2, 3)}

    def det(b):
        rows = [derivs(z, d) for end, z in ((pair[0], 0.0), (pair[1], b)) for d in need[end]]
        return np.linalg.det(np.array(rows)) / np.cosh(b)       # bounded as b grows
    grid = np.arange(0.05, 4 * count + 6, 1e-3)
    values = np.array([det(b) for b in grid])
    roots = [brentq(det, grid[i], grid[i + 1]) for i in np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))]
    return np.array(roots[:count])


def test_the_frequency_roots_are_the_textbook_ones():
    np.testing.assert_allclose(frequency_roots(("clamped", "free")), [1.87510, 4.69409, 7.85476], atol=1e-5)
    np.testing.assert_allclose(frequency_roots(("simply", "simply")), np.pi * np.arange(1, 4), atol=1e-9)
    np.testing.assert_allclose(frequency_roots(("clamped", "clamped")), [4.73004, 7.85320, 10.99561], atol=1e-5)
    np.testing.assert_allclose(frequency_roots(("clamped", "sliding")), np.pi * (np.arange(1, 4) - 0.25), atol=1e-2)


#: FEM 12 elements (from above, ~1e-4 at mode 3), NS-PIM 61 nodes (second order, ~1e-3),
#: AMM (its modes are the eigenfunctions: exact)
FREQUENCY_BASES = {"fem": (lambda bc: HermiteFEM(12, L, bc), 5e-4), "nspim": (lambda bc: NSPIM(61, L, bc), 4e-3),
                   "amm": (lambda bc: AssumedModes(6, L, bc), 1e-9)}


@pytest.mark.parametrize("pair", PAIRS, ids=[f"{a}-{b}" for a, b in PAIRS])
@pytest.mark.parametrize("basis", sorted(FREQUENCY_BASES))
def test_natural_frequencies_are_the_closed_form(basis, pair):
    make, tol = FREQUENCY_BASES[basis]
    exact = frequency_roots(pair) ** 2 * np.sqrt(EI / (RHO_S * L**4))
    b = make(pair)
    w = natural_frequencies(b, (EI, RHO_S), count=3)
    np.testing.assert_allclose(w, exact, rtol=tol)
    # all of them by default, the first three those
    every = natural_frequencies(b, (EI, RHO_S))
    assert len(every) == b.n_transverse and np.allclose(every[:3], w, rtol=1e-10)


#: large deflection: each basis at a size where its discretisation error is below 1e-3 L
LARGE = {"fem": lambda bc: HermiteFEM(16, L, bc), "nspim": lambda bc: NSPIM(81, L, bc)}


@pytest.mark.parametrize("alpha", [1.0, 2.0])
@pytest.mark.parametrize("mirrored", [False, True], ids=["clamped-sliding", "sliding-clamped"])
@pytest.mark.parametrize("basis", sorted(LARGE))
def test_exact_guided_beam_is_two_elasticas(basis, mirrored, alpha):
    """A beam clamped at one end and guided (sliding: slope 0, free to move) at the other under a
    transverse force ``P`` at the guided end bends point-symmetrically about its middle, where
    the moment vanishes: each half is a cantilever of length ``L/2`` under the tip force ``P``
    (Euler's elastica in elliptic integrals, :func:`symbeam.analysis.closed_form.elastica`, checked against
    Mattiasson's table). So the guided end moves by twice that cantilever's tip displacement
    and the first half follows its elastica. ``alpha = P (L/2)^2 / EI`` up to 2: the guided end
    moves by 0.49 L, where the linear model gives 35 % more. Mirrored: the guide at x = 0 with a
    point force there, the end moving towards +x."""
    P = alpha * EI / (L / 2) ** 2
    pair, load = (("sliding", "clamped"), Load(point=(0.0, P))) if mirrored else \
        (("clamped", "sliding"), Load(end_force=P))
    sol = solve_static(LARGE[basis](pair), EI, load, model="exact")
    uc, vc = elastica(L / 2, P, EI, L / 2)
    end = 0 if mirrored else -1
    u_end = -2 * uc if mirrored else 2 * uc              # the guided end moves towards the clamp
    assert np.hypot(sol.u[end] - u_end, sol.v[end] - 2 * vc) < 1e-3 * L
    s = L - sol.x if mirrored else sol.x                 # arc length from the clamp
    half = s <= L / 2
    ue, ve = elastica(s[half], P, EI, L / 2)
    assert np.hypot((-1 if mirrored else 1) * sol.u[half] - ue, sol.v[half] - ve).max() < 1e-3 * L
    linear = solve_static(LARGE[basis](pair), EI, load)
    assert abs(linear.v[end] - sol.v[end]) > 0.05 * sol.v[end]           # the large deflection matters


@pytest.mark.parametrize("q_ref", [1.0, 3.0])
@pytest.mark.parametrize("pair", [("free", "clamped"), ("clamped", "free")], ids=["free-clamped", "clamped-free"])
@pytest.mark.parametrize("basis", sorted(LARGE))
def test_exact_uniform_load_on_a_cantilever_either_way_round_is_the_chain_of_links(basis, pair, q_ref):
    """A uniform dead load ``q = q_ref EI / L^3`` on a beam clamped at either end: its free end
    against an independent formulation, the chain of rigid links of the discrete elastica at the
    minimum of its potential (``tests/chain_reference.py``, 200 and 400 links, Richardson's
    extrapolation of their second-order error). ``q_ref = 3``: the free end moves by 0.34 L."""
    q = q_ref * EI / L**3
    coarse, fine = (np.array(chain_sag(L, EI, 1.0, q, links=n)) for n in (200, 400))
    ux, uy = fine + (fine - coarse) / 3                  # the chain sags towards -y
    sol = solve_static(LARGE[basis](pair), EI, Load(q=q), model="exact")
    end = 0 if pair[0] == "free" else -1
    expected_u = -ux if pair[0] == "free" else ux         # towards the clamp, wherever it is
    assert np.hypot(sol.u[end] - expected_u, sol.v[end] + uy) < 1e-3 * L
    clamp = -1 if end == 0 else 0
    assert sol.v[end] > 0 and sol.u[clamp] == 0.0 and sol.v[clamp] == 0.0
