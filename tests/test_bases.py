"""Shape bases: input checking, assumed modes at high mode numbers, free-vibration frequencies."""

import numpy as np
import pytest
from scipy.optimize import brentq

from symbeam import AssumedModes, Beam, HermiteFEM, NSPIM, make_basis, parse_bc
from symbeam.bases import size_from_dofs
from symbeam.bases.amm import beam_eigenvalues
from symbeam.analysis.closed_form import cantilever_frequency_coefficients, cantilever_roots
from symbeam.analysis.static import natural_frequencies


def order(h, err) -> float:
    """Slope of log(err) against log(h)."""
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


# --- bad inputs: a ValueError naming the argument, its value and what is allowed -------
@pytest.mark.parametrize("field, value", [("length", 0.0), ("length", -1.0), ("E", -5.0),
                                          ("I", 0.0), ("rho", float("nan"))])
def test_beam_rejects_non_positive_parameters(field, value):
    params = dict(length=1.0, E=1.0, S=1.0, I=1.0, rho=1.0) | {field: value}
    with pytest.raises(ValueError, match=rf"{field}={value!r} is not allowed: a finite number > 0"):
        Beam(**params)


@pytest.mark.parametrize("nodes, match", [
    ([0.0, 1.0], r"nodes=2 is not allowed: at least 3 nodes"),
    ([0.0, 0.5, 0.5, 1.0], r"nodes=.* strictly increasing coordinates \(no duplicates, sorted\)"),
    ([0.0, 0.7, 0.3, 1.0], r"nodes=.* strictly increasing"),
    ([0.1, 0.5, 1.0], r"nodes=.* a first node at x = 0"),
])
def test_nspim_rejects_bad_node_sets(nodes, match):
    with pytest.raises(ValueError, match=match):
        NSPIM(nodes, length=1.0, bc="cantilever")


def test_too_few_nodes_or_elements_for_the_end_conditions():
    with pytest.raises(ValueError, match=r"nodes=2 is not allowed: an integer >= 3"):
        NSPIM(2, length=1.0, bc="simply-simply")
    with pytest.raises(ValueError, match=r"elements=1 is not allowed: at least 2 elements"):
        HermiteFEM(1, length=1.0, bc="clamped-clamped")
    with pytest.raises(ValueError, match=r"elements=.* strictly increasing"):
        HermiteFEM([0.0, 0.5, 0.5, 1.0], length=1.0)
    with pytest.raises(ValueError, match=r"modes=0 is not allowed: an integer >= 1"):
        AssumedModes(0, length=1.0)
    with pytest.raises(ValueError, match=r"dofs=7 is not allowed: an even number >= 4 for fem"):
        size_from_dofs("fem", 7)


def test_unknown_basis_and_end_condition():
    with pytest.raises(ValueError, match=r"basis='bspline' is not allowed: one of \['amm', 'fem', 'nspim'\]"):
        make_basis("bspline", 10, 1.0)
    with pytest.raises(ValueError, match=r"bc='hinged' is not allowed: one of \["):
        parse_bc("hinged")
    with pytest.raises(ValueError, match=r"bc='welded' is not allowed: one of \['clamped'"):
        parse_bc("clamped-welded")


@pytest.mark.parametrize("pair", ["free-free", "simply-free", "sliding-sliding", "sliding-free",
                                  "free-sliding", ("free", "simply")])
def test_ill_posed_end_pairs_are_rejected(pair):
    with pytest.raises(ValueError, match=r"bc='\w+-\w+' is not allowed: .*rigid"):
        parse_bc(pair)


@pytest.mark.parametrize("pair", ["clamped-free", "simply-sliding", "sliding-clamped", "clamped-clamped"])
def test_well_posed_pairs_are_accepted(pair):
    assert len(parse_bc(pair)) == 2


def test_size_from_dofs_counts_as_the_paper():
    assert [size_from_dofs(b, 22) for b in ("nspim", "fem", "amm")] == [22, 10, 22]
    assert make_basis("fem", size_from_dofs("fem", 22), 1.0).raw_dofs == 22


# --- assumed modes: the right eigenvalues, stable at high mode numbers -------------------
def test_amm_eigenvalues_solve_the_characteristic_equations():
    i = np.arange(1, 11)
    np.testing.assert_allclose(beam_eigenvalues(parse_bc("cantilever"), 10), cantilever_roots(10), rtol=1e-13)
    np.testing.assert_allclose(beam_eigenvalues(parse_bc("simply-simply"), 10), i * np.pi, rtol=1e-13)
    # clamped-pinned: tan b = tanh b, one root in (i pi, (i + 1/2) pi)
    cp = [brentq(lambda b: np.sin(b) * np.cosh(b) - np.cos(b) * np.sinh(b), k * np.pi + 0.1,
                 (k + 0.5) * np.pi) for k in i]
    np.testing.assert_allclose(beam_eigenvalues(parse_bc("clamped-simply"), 10), cp, rtol=1e-13)


def test_amm_thirty_modes_stay_orthonormal_and_satisfy_the_end_conditions():
    L = 2.0
    b = AssumedModes(30, length=L, bc="cantilever")
    np.testing.assert_allclose(b.transverse_mass() / L, np.eye(30), atol=1e-12)
    x = np.array([0.0, L])
    phi = {d: b.transverse(x, d) for d in range(4)}
    scale = {d: b.beta**d for d in range(4)}         # |phi^(d)| ~ beta^d
    for d, end in ((0, 0), (1, 0), (2, 1), (3, 1)):  # clamped at 0, free at L
        assert np.all(np.abs(phi[d][end]) < 1e-9 * scale[d]), (d, end)
    # each mode solves phi'''' = beta^4 phi in the interior
    xi = np.linspace(0.05, L - 0.05, 50)
    np.testing.assert_allclose(b.transverse(xi, 4) / b.beta**4, b.transverse(xi), atol=1e-8)


def test_amm_frequencies_are_the_exact_ones_at_high_mode_numbers():
    c = cantilever_frequency_coefficients(30)
    np.testing.assert_allclose(natural_frequencies(AssumedModes(3, length=1.0), count=3), c[:3], rtol=1e-12)
    np.testing.assert_allclose(natural_frequencies(AssumedModes(30, length=1.0)), c, rtol=1e-11)


def test_frequency_coefficients_are_the_textbook_ones():
    np.testing.assert_allclose(cantilever_frequency_coefficients(3), [3.5160, 22.0345, 61.6972], atol=6e-5)


def test_frequencies_of_a_physical_beam_in_rad_per_s():
    beam = Beam.named("wu-haug")
    w = natural_frequencies(AssumedModes(3, length=beam.length), beam)
    np.testing.assert_allclose(w, cantilever_frequency_coefficients(3) * beam.omega_ref, rtol=1e-12)
    with pytest.raises(ValueError, match=r"beam='length 8.0' is not allowed"):
        natural_frequencies(AssumedModes(3, length=1.0), beam)
    with pytest.raises(ValueError, match=r"count=4 is not allowed: an integer in \[1, 3\]"):
        natural_frequencies(AssumedModes(3, length=1.0), count=4)


# --- clamped-free frequencies: NS-PIM from below, FEM from above -------------------------
def test_nspim_frequencies_converge_from_below_at_second_order():
    nodes = np.array([6, 11, 21, 41])
    c = cantilever_frequency_coefficients(3)
    err = np.array([natural_frequencies(NSPIM(n, length=1.0), count=3) / c - 1 for n in nodes])
    assert np.all(err < 0), "NS-PIM should be softer: every frequency below the exact one"
    assert np.all(np.diff(np.abs(err), axis=0) < 0)
    for k in range(3):   # measured: 1.99, 1.97, 1.95 (coarse grids pre-asymptotic for mode 3)
        assert 1.9 < order(1.0 / (nodes - 1), -err[:, k]) < 2.2
    assert np.all(np.abs(err[-1]) < 5e-3)


def test_fem_frequencies_converge_from_above_at_fourth_order():
    elements = np.array([5, 10, 20])
    c = cantilever_frequency_coefficients(3)
    err = np.array([natural_frequencies(HermiteFEM(n, length=1.0), count=3) / c - 1 for n in elements])
    assert np.all(err > 0), "FEM should be stiffer: every frequency above the exact one"
    assert np.all(np.diff(err, axis=0) < 0)
    for k in range(3):   # measured: 3.97, 3.95, 3.89 (eigenvalue error ~ h^(2(p-1)), cubic p = 3)
        assert 3.8 < order(1.0 / elements, err[:, k]) < 4.2
    assert np.all(err[-1] < 2e-5)


def test_coordinate_scales_are_the_largest_displacement_of_a_unit_coordinate():
    # nodal values of interpolating functions: 1; a Hermite slope h xi (1 - xi)^2 peaks at
    # 4h/27; a clamped-free mode normalised to int phi^2 = L has |phi(L)| = 2
    L = 8.0
    assert np.allclose(NSPIM(11, L).coordinate_scales(), 1.0)
    fem = HermiteFEM(10, L)
    s = fem.coordinate_scales()
    slopes = np.array(["'" in lab for lab in fem.axial_labels + fem.transverse_labels])
    assert np.allclose(s[~slopes], 1.0)
    assert np.allclose(s[slopes], 4 * (L / 10) / 27, rtol=2e-3)
    amm = AssumedModes(5, L)
    assert np.allclose(amm.coordinate_scales()[amm.n_axial:], 2.0, rtol=1e-9)
