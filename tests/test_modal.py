"""Modal analysis about steady spin: relative equilibrium, linearisation, frequencies, Campbell diagram.

References used (none of them a shape basis):

* the cantilever coefficients 3.5160, 22.0345, 61.6972 (``symbeam.analysis.closed_form``);
* the classical table of the first flapwise frequency of a rotating cantilever (delta = 0;
  Wright, Smith, Thresher & Wang 1982, also Hodges & Rutkowski 1981), reproduced by the
  Chebyshev collocation ``reference_frequencies``; its in-plane (chordwise) values follow as
  ``sqrt(flap^2 - gamma^2)`` and are the inextensible limit of this planar model;
* the exact steady stretch of the spinning bar and the bar's first axial frequency;
* the nonlinear model itself, integrated in time (free vibration about steady spin).
"""

import json
import math

import numpy as np
import pytest
import scipy.linalg

from symbeam import Beam, PrescribedSpin, simulate
from symbeam.cli import main as cli_main
from symbeam.analysis.closed_form import cantilever_frequency_coefficients, cantilever_roots
from symbeam.analysis.modal import (campbell, convergence_study, exact_axial_stretch, linearise, measured_frequency,
                           modal_analysis, reference_frequencies, steady_state)
from symbeam.analysis.static import natural_frequencies
from symbeam.analysis.sweep import ModelSpec, model_for

C = cantilever_frequency_coefficients(3)          # 3.5160, 22.0345, 61.6972
#: First flapwise omega_bar of the rotating cantilever, delta = 0, gamma = 0..10 (literature).
FLAPWISE_1 = [3.5160, 3.6816, 4.1373, 4.7973, 5.5850, 6.4495, 7.3604, 8.2996, 9.2568, 10.2257, 11.2023]
GAMMAS = [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]


def model(basis, size, delta=0.0, coupling="full"):
    return model_for(ModelSpec(basis, size, coupling=coupling).with_delta(delta))


# --- the independent reference --------------------------------------------------------------
def test_reference_reproduces_the_literature_table_and_the_cantilever_values():
    flap = [reference_frequencies(g, 0.0, 1, inplane=False)[0] for g in range(11)]
    np.testing.assert_allclose(flap, FLAPWISE_1, atol=6e-5)        # the table's 4 decimals
    np.testing.assert_allclose(reference_frequencies(0.0, 0.0, 3), C, rtol=1e-8)
    for g in (1.0, 5.0, 10.0):                                       # in-plane = flapwise shifted by gamma^2
        np.testing.assert_allclose(reference_frequencies(g, 0.5, 3) ** 2,
                                   reference_frequencies(g, 0.5, 3, inplane=False) ** 2 - g**2, rtol=1e-8)


# --- steady state ------------------------------------------------------------------------------
@pytest.mark.parametrize("basis,size,delta", [("nspim", 41, 0.0), ("fem", 10, 0.0), ("fem", 10, 0.5)])
@pytest.mark.parametrize("gamma", [4.83, 10.0])
def test_steady_state_is_the_centrifugal_stretch_without_bending(basis, size, delta, gamma):
    m = model(basis, size, delta)
    beam = m.beam
    s = steady_state(m, gamma=gamma)
    W, L = s.Omega, beam.length
    x = m.basis.nodes                                  # linear bar elements are exact at the nodes
    exact = exact_axial_stretch(beam, W, x)
    assert np.max(np.abs(s.axial_stretch(x) - exact)) <= 1e-6 * np.max(np.abs(exact))
    assert np.max(np.abs(s.bending_offset(np.linspace(0, L, 41)))) < 1e-15 * L
    assert s.iterations <= 3 and s.residual < 1e-9 and abs(s.torque) < 1e-9
    if delta == 0.0:   # the spinning bar's stretch, up to the bar's own centrifugal softening (k L)^2
        kL2 = W**2 * L**2 * beam.rho / beam.E
        tip = beam.rho * W**2 * L**3 / (3 * beam.E)
        assert 0 < s.tip_stretch / tip - 1 < kL2


# --- linearisation -----------------------------------------------------------------------------
def test_linearisation_has_gyroscopic_structure_and_the_centrifugal_tension():
    m = model("fem", 10, 0.25)
    lin = linearise(m, gamma=8.0)
    beam, basis, W = m.beam, m.basis, lin.Omega
    nA = m.energies.n_axial
    A, B = slice(0, nA), slice(nA, None)
    assert lin.skew_defect < 1e-13
    for mat in (lin.M, lin.K):
        scipy.linalg.cholesky(mat)                     # symmetric positive definite
    assert np.abs(lin.G[A, A]).max() == 0 and np.abs(lin.G[B, B]).max() == 0
    # Coriolis coupling of the axial and in-plane fields: G_AB = -2 Omega rho S int Phi1^T Phi2
    x, w, _ = basis.quadrature(6)
    N = basis.axial(x).T @ (w[:, None] * basis.transverse(x))
    np.testing.assert_allclose(lin.G[A, B], -2 * W * beam.mass_per_length * N, rtol=1e-10, atol=1e-12)
    Mb = basis.transverse_mass(beam.mass_per_length)
    np.testing.assert_allclose(lin.M[B, B], Mb, rtol=1e-10, atol=1e-14 * np.abs(Mb).max())
    # spin softening -Omega^2 M and centrifugal stiffening int T(x) Phi2'^T Phi2' dx, with the tension
    # T(x) = rho S Omega^2 int_x^L (a + xi + w1(xi)) dxi of the steady state (stretch included)
    np.testing.assert_allclose(lin.K_softening, -W**2 * lin.M)
    a, L = beam.hub_radius, beam.length

    def tension(xp):   # the stretch is piecewise linear between the nodes: the trapezoidal rule is exact
        xi = np.concatenate([[xp], basis.nodes[basis.nodes > xp]])
        stretch = np.trapezoid(lin.steady.axial_stretch(xi), xi)
        return beam.mass_per_length * W**2 * (a * (L - xp) + (L**2 - xp**2) / 2 + stretch)

    T = np.array([tension(xp) for xp in x])
    d1 = basis.transverse(x, 1)
    Kc = d1.T @ ((w * T)[:, None] * d1)
    np.testing.assert_allclose(lin.K_centrifugal[B, B], Kc, rtol=1e-9, atol=1e-9 * np.abs(Kc).max())
    assert np.abs(lin.K_centrifugal[A, :]).max() < 1e-9 * np.abs(Kc).max()
    Kb = basis.bending_stiffness(beam.EI)
    np.testing.assert_allclose(lin.K_elastic[B, B], Kb, rtol=1e-10, atol=1e-14 * np.abs(Kb).max())


# --- frequencies at rest -------------------------------------------------------------------------
def test_nonrotating_frequencies_bound_and_converge_from_both_sides():
    nspim = convergence_study("nspim", (21, 41, 81), gamma=(0.0, 10.0))
    fem = convergence_study("fem", (5, 10, 20), gamma=(0.0, 10.0))
    print("\n" + nspim.table() + "\n" + fem.table())
    w_n, w_f = nspim.omega_bar[:, 0], fem.omega_bar[:, 0]          # gamma = 0
    assert np.all(w_n < C) and np.all(np.diff(w_n, axis=0) > 0)     # NS-PIM from below, rising
    assert np.all(w_f > C) and np.all(np.diff(w_f, axis=0) < 0)     # FEM from above, falling
    err_n, err_f = np.abs(w_n / C - 1), np.abs(w_f / C - 1)
    ratio_n, ratio_f = err_n[:-1] / err_n[1:], err_f[:-1] / err_f[1:]
    assert np.all((ratio_n > 3.6) & (ratio_n < 4.4))                 # O(h^2): halving h quarters the error
    assert np.all(ratio_f > 12)                                      # O(h^4)
    assert err_n[-1].max() < 6e-4 and err_f[-1].max() < 2e-5
    # the same at gamma = 10: NS-PIM extrapolated (Richardson, h^2) meets FEM 20 elements
    n10, f10 = nspim.omega_bar[:, 1], fem.omega_bar[:, 1]
    richardson = (4 * n10[2] - n10[1]) / 3
    np.testing.assert_allclose(richardson, f10[2], rtol=2e-5)
    assert np.all(n10 < f10[2]) and np.all(np.diff(n10, axis=0) > 0) and np.all(np.diff(f10, axis=0) < 0)


@pytest.mark.parametrize("basis,size", [("nspim", 41), ("fem", 20), ("amm", 10)])
def test_at_rest_the_linearisation_is_the_basis_eigenproblem(basis, size):
    m = model(basis, size)
    a = modal_analysis(m, gamma=0.0)
    # same eigenproblem from independent code (AD of the energies vs the basis's matrices); the
    # floor is eps cond(K) ~ 1e-9 in omega_1 for FEM 20 elements
    np.testing.assert_allclose(a.frequencies(5, dimensionless=False), natural_frequencies(m.basis, m.beam, 5),
                               rtol=1e-8)


# --- rotating: Campbell diagram, bases, literature ---------------------------------------------------
@pytest.fixture(scope="module")
def diagrams():
    return {b: campbell(ModelSpec(b, n, coupling="full"), GAMMAS, 3) for b, n in (("nspim", 41), ("fem", 20), ("amm", 10))}


def test_first_inplane_frequency_rises_with_spin(diagrams):
    for d in diagrams.values():
        assert np.all(np.diff(d.omega_bar, axis=0) > 0), d.label      # every mode stiffens
        assert d.omega_bar[-1, 0] / d.omega_bar[0, 0] > 1.4            # 3.52 -> 5.05 at gamma = 10
        assert d.stable.all()


def test_bases_agree_with_each_other_and_the_inextensible_reference(diagrams):
    """Stated tolerances (relative, gamma = 0..10, first three bending modes):

    * FEM 20 elements and AMM 10 modes: 1e-4 from the reference. The reference leaves out the
      extensibility (the steady stretch raises the tension, the Coriolis coupling to the axial
      modes lowers the frequency), each of order 2 Omega^2 / omega_axial^2 = 1.4e-4 at gamma = 10;
    * NS-PIM 41 nodes: below the reference by at most 2.5e-3, its O(h^2) error (see the
      convergence test), and within 2.5e-3 of FEM.
    """
    ref = np.array([reference_frequencies(g, 0.0, 3) for g in GAMMAS])
    for b in ("fem", "amm"):
        assert np.max(np.abs(diagrams[b].omega_bar / ref - 1)) < 1e-4, b
    assert np.max(np.abs(diagrams["fem"].omega_bar / diagrams["amm"].omega_bar - 1)) < 1e-4
    rel = diagrams["nspim"].omega_bar / ref - 1
    assert np.all(rel < 0) and rel.min() > -2.5e-3
    assert np.max(np.abs(diagrams["nspim"].omega_bar / diagrams["fem"].omega_bar - 1)) < 2.5e-3


def test_gyroscopic_matrix_lowers_the_frequencies_by_the_measured_amount(record_property):
    """Dropping G shifts mode 1 by 1.37e-4 at gamma = 10 (FEM 20): measured, and predicted by
    second-order perturbation theory in the modes of the non-gyroscopic problem,
    ``d omega_i / omega_i = -1/2 sum_j g_ij^2 / (omega_j^2 - omega_i^2)``."""
    m = model("fem", 20)
    shifts = {}
    for gamma in (5.0, 10.0):
        lin = linearise(m, gamma=gamma)
        gyro = modal_analysis(m, gamma=gamma, linearisation=lin)
        plain = modal_analysis(m, gamma=gamma, gyroscopic=False, linearisation=lin)
        shift = gyro.frequencies(3) / plain.frequencies(3) - 1
        w2, Phi = scipy.linalg.eigh(lin.K, lin.M)
        g = Phi.T @ lin.G @ Phi
        idx = plain.indices("bending")[:3]
        predicted = [-0.5 * sum(g[i, j] ** 2 / (w2[j] - w2[i]) for j in range(len(w2)) if j != i) for i in idx]
        np.testing.assert_allclose(shift, predicted, rtol=1e-2)
        assert np.all(shift < 0)
        shifts[gamma] = shift
    record_property("gyroscopic_shift_gamma10", shifts[10.0].tolist())
    print(f"\ngyroscopic - non-gyroscopic (relative), FEM 20: gamma 5 {shifts[5.0]}, gamma 10 {shifts[10.0]}")
    assert 1.2e-4 < -shifts[10.0][0] < 1.6e-4
    assert np.all(np.abs(shifts[10.0]) > np.abs(shifts[5.0]))


@pytest.mark.parametrize("basis,size,mode,amplitude,rtol,atol,periods", [
    ("nspim", 11, 0, 1e-3, 1e-8, 1e-11, 5), ("fem", 4, 0, 1e-3, 1e-8, 1e-11, 5),
    ("nspim", 11, 1, 1e-4, 1e-9, 1e-12, 8)])
def test_linearised_frequency_is_that_of_the_simulated_free_vibration(basis, size, mode, amplitude, rtol, atol,
                                                                      periods):
    """Free vibration of the nonlinear model at constant spin (gamma = 10), started in the steady
    state plus a small mode-shaped perturbation; the frequency of the tip deflection agrees with
    the gyroscopic linearisation to 2e-5, well inside the 1.4e-4 that the gyroscopic matrix makes
    for mode 1 (the tolerance is the BDF2 phase error at this rtol plus the amplitude's
    nonlinear shift)."""
    m = model(basis, size)
    gyro = modal_analysis(m, gamma=10.0)
    plain = modal_analysis(m, gamma=10.0, gyroscopic=False)
    w = gyro.frequencies(mode + 1, dimensionless=False)[mode]
    q0, qd0 = gyro.initial_state(mode, amplitude)
    dt = 2 * np.pi / w / 50
    t = dt * np.arange(periods * 50 + 1)
    # calc_ic: IDAS computes consistent initial rates itself (the perturbed state is not at rest)
    res = simulate(m, PrescribedSpin(omega=gyro.Omega), t=t, q0=q0, qd0=qd0, rtol=rtol, atol=atol,
                   progress=False, options={"calc_ic": True})
    measured = measured_frequency(res.t, res["tip_uy"])
    assert abs(np.ptp(res["tip_uy"]) / 2 / amplitude - 1) < 1e-3           # it stayed a small free vibration
    assert abs(measured / w - 1) < 2e-5
    if mode == 0:                                                            # and G is needed to get it
        assert abs(measured / plain.frequencies(1, dimensionless=False)[0] - 1) > 1e-4


# --- modes -----------------------------------------------------------------------------------------------
def test_mode_shapes_are_the_cantilever_modes_at_rest_and_stay_bending_modes_in_spin():
    x = np.linspace(0.0, 8.0, 101)
    a = modal_analysis(model("fem", 20), gamma=0.0)
    for k, b in enumerate(cantilever_roots(3)):
        z = b * x / 8.0
        s = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))
        v = np.cosh(z) - np.cos(z) - s * (np.sinh(z) - np.sin(z))
        v = v / v[np.argmax(np.abs(v))]
        w1, w2 = a.shape(k, x)
        assert np.max(np.abs(w2 - v)) < 1e-4 and np.max(np.abs(w1)) < 1e-12   # FEM 20: 4.6e-5 in mode 3
    # in spin: real bending shapes with a small axial part in quadrature (Coriolis), agreeing across bases
    s_n, s_f = modal_analysis(model("nspim", 41), gamma=10.0), modal_analysis(model("fem", 20), gamma=10.0)
    for k in range(3):
        a_n, b_n = s_n.shape(k, x)
        assert np.max(np.abs(b_n.imag)) < 1e-12 and np.max(np.abs(a_n.real)) < 1e-12     # max |w2| = 1
        assert 0 < np.max(np.abs(a_n)) < 1e-3
        nodes = s_n.basis.nodes     # NS-PIM interpolates linearly between them; O(h^2) error, 4.3e-3 in mode 3
        assert np.max(np.abs(s_n.shape(k, nodes)[1] - s_f.shape(k, nodes)[1])) < 5e-3
        lin, phi, w = s_f.linearisation, s_f.vectors[:, s_f.indices()[k]], s_f.omega[s_f.indices()[k]]
        residual = (-w**2 * lin.M + 1j * w * lin.G + lin.K) @ phi
        assert np.linalg.norm(residual) < 1e-9 * np.linalg.norm(lin.K @ phi)


def test_modes_are_classified_and_the_first_axial_mode_is_the_bar_mode():
    m = model("nspim", 41)
    a = modal_analysis(m, gamma=5.0)
    axial = a.indices("axial")
    c = math.sqrt(m.beam.E / m.beam.rho)
    assert axial[0] == 11                                     # after 11 bending modes
    assert abs(a.omega[axial[0]] / (math.pi * c / (2 * m.beam.length)) - 1) < 2e-4
    np.testing.assert_array_equal(a.frequencies(3), a.omega_bar[:3])
    assert a.bending_share[axial[0]] < 1e-2 and np.all(a.bending_share[:11] > 0.99)


def test_hub_radius_stiffens_as_the_reference_says():
    w = {d: modal_analysis(model("fem", 10, d), gamma=5.0).frequencies(3) for d in (0.0, 1.0)}
    assert np.all(w[1.0] > w[0.0])
    np.testing.assert_allclose(w[1.0], reference_frequencies(5.0, 1.0, 3), rtol=3e-4)


def test_the_zero_order_model_softens_by_gamma_squared_and_diverges():
    """Without the foreshortening term the in-plane stiffness is K - Omega^2 M: omega_bar^2 = c^2 - gamma^2,
    and the beam diverges beyond gamma = c_1 = 3.516 (the classic failure of the zero-order model)."""
    m = model("fem", 10, coupling="zero")
    at_rest = modal_analysis(m, gamma=0.0).frequencies(3)
    soft = modal_analysis(m, gamma=3.0, gyroscopic=False)
    np.testing.assert_allclose(soft.frequencies(3) ** 2, at_rest**2 - 9.0, rtol=1e-9)
    assert modal_analysis(m, gamma=3.0).stable
    beyond = modal_analysis(m, gamma=4.0)
    assert not beyond.stable and beyond.growth.max() > 0


def test_bad_arguments_are_named():
    m = model("fem", 4)
    with pytest.raises(ValueError, match="Omega/gamma"):
        modal_analysis(m, Omega=1.0, gamma=1.0)
    with pytest.raises(ValueError, match="count"):
        modal_analysis(m, gamma=0.0).frequencies(50)
    with pytest.raises(ValueError, match="kind"):
        modal_analysis(m, gamma=0.0).indices("torsion")
    with pytest.raises(ValueError, match="modes"):
        campbell(ModelSpec("fem", 4), [0.0], 0)


def test_exact_model_campbell_differs_from_the_wc_models_at_the_order_of_the_axial_strain():
    """The exact model's frequencies about steady spin: within 1e-4 of the first-order model's,
    and away from the full model's by an amount of the order of the steady axial strain
    ``eps0 ~ rho Omega^2 L^2 / (2E)`` (8.8e-5 at gamma = 10 on the Wu-Haug beam), which both
    put into the geometric stiffness differently. At a given gamma, eps0 = gamma^2 I / (2 S L^2)
    depends on the slenderness alone: ten times less I, ten times closer."""
    gaps = {}
    for scale in (1.0, 10.0):
        beam = Beam.named("wu-haug")
        beam = beam.replace(I=beam.I / scale)
        w = {c: campbell(ModelSpec("fem", 10, beam, c), [0.0, 5.0, 10.0], 3).omega_bar
             for c in ("exact", "full", "first-order")}
        assert np.max(np.abs(w["exact"] / w["first-order"] - 1)) < 1e-4 / scale
        gaps[scale] = np.max(np.abs(w["exact"] / w["full"] - 1))
        assert np.max(np.abs(w["exact"][0] / w["full"][0] - 1)) < 1e-9     # at rest: the linear model
    assert 8 < gaps[1.0] / gaps[10.0] < 12 and gaps[1.0] < 3e-4


# --- CLI and example -----------------------------------------------------------------------------------------
def test_cli_modes_writes_the_json_layout_and_the_plot(tmp_path, capsys):
    out, png = tmp_path / "modes.json", tmp_path / "modes.png"
    assert cli_main(["modes", "--basis", "fem", "--elements", "6", "--gamma", "0:4:2", "--modes", "2",
                     "--delta", "0.5", "--json", str(out), "--plot", str(png)]) == 0
    data = json.loads(out.read_text())
    # the exact model: 12 bending and 13 Hermite axial coordinates (u, u' at 7 nodes, u(0) = 0)
    assert data["gamma"] == [0.0, 2.0, 4.0] and data["basis"] == "fem" and data["dofs"] == 25
    d = campbell(ModelSpec("fem", 6).with_delta(0.5), [0.0, 2.0, 4.0], 2)
    np.testing.assert_array_equal(np.array(data["omega_bar"]), d.omega_bar)
    assert png.stat().st_size > 10_000
    assert "mode 2" in capsys.readouterr().out
    assert cli_main(["modes", "--basis", "fem", "--nodes", "5"]) == 2          # a flag of another basis
    assert cli_main(["modes", "--gamma", "3:1:1"]) == 2


def test_campbell_example_runs(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "campbell.py"
    spec = importlib.util.spec_from_file_location("campbell_example", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    assert example.main(["--out", str(tmp_path), "--step", "5"]) == 0
    data = json.loads((tmp_path / "campbell_nspim41.json").read_text())
    assert data["gamma"] == [0.0, 5.0, 10.0] and len(data["omega_bar"][0]) == 3
    for name in ("campbell_fem20.txt", "campbell_compare.txt", "campbell.png"):
        assert (tmp_path / name).stat().st_size > 0
