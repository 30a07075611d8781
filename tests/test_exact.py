"""The geometrically exact model: its energy against the linear one, closed-form large
deflections (circular arc, elastica), frame indifference, conservation, and the model
hierarchy against an independent formulation (a chain of rigid links)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from chain_reference import chain_spinup
from test_dynamics import Legendre
from symbeam import (AssumedModes, Beam, HermiteFEM, HubBeamModel, NSPIM, SineTorque, SpinUp, cases,
                     simulate)
from symbeam import End
from symbeam.bases import base as base_module
from symbeam.cli import main as cli_main
from symbeam.analysis.closed_form import circular_arc, elastica
from symbeam.analysis.static import Load, solve_static

WU_HAUG = Beam.named("wu-haug")
BASES = {"nspim": lambda L, bc="cantilever": NSPIM(9, L, bc), "fem": lambda L, bc="cantilever": HermiteFEM(4, L, bc),
         "amm": lambda L, bc="cantilever": AssumedModes(4, L, bc), "legendre": lambda L, bc="cantilever": Legendre(5, L, bc)}


def exact_energy(basis, EA, EI):
    """``V(A, B)`` of the exact model as a Function, with its symbols."""
    c = ca.SX.sym("c", basis.n_axial + basis.n_transverse)
    V = basis.centreline_strains(c[:basis.n_axial], c[basis.n_axial:]).energy(EA, EI)
    return ca.Function("V", [c], [V, ca.hessian(V, c)[0]]), c


@pytest.mark.parametrize("name", sorted(BASES))
def test_hessian_at_rest_is_the_linear_stiffness(name):
    """At the undeformed state the exact strain energy is the linear one to second order."""
    EA, EI = 3.7e6, 2.3e2
    basis = BASES[name](2.5).for_coupling("exact")
    V, _ = exact_energy(basis, EA, EI)
    value, H = V(np.zeros(basis.n_axial + basis.n_transverse))
    nA = basis.n_axial
    K = np.zeros_like(np.array(H))
    K[:nA, :nA], K[nA:, nA:] = basis.axial_stiffness(EA), basis.bending_stiffness(EI)
    assert float(value) == 0.0
    assert np.abs(np.array(H) - K).max() <= 1e-12 * np.abs(K).max()


def rotation_coordinates(basis, phi):
    """Coordinates of the rigid rotation u1 = x (cos phi - 1), u2 = x sin phi, fitted by least squares."""
    x = np.linspace(0.0, basis.length, 97)
    A = np.linalg.lstsq(basis.axial(x), x * (math.cos(phi) - 1), rcond=None)[0]
    B = np.linalg.lstsq(basis.transverse(x), x * math.sin(phi), rcond=None)[0]
    fit = max(np.abs(basis.axial(x) @ A - x * (math.cos(phi) - 1)).max(), np.abs(basis.transverse(x) @ B - x * math.sin(phi)).max())
    return np.r_[A, B], fit


@pytest.mark.parametrize("name", ["nspim", "fem"])
@pytest.mark.parametrize("phi", [0.3, 1.0, -1.0])
def test_rigid_rotation_has_no_strain_energy(name, phi, monkeypatch):
    """Frame indifference, on a beam pinned at the root and free at the tip (a clamp forbids the
    rotation; the pair is a mechanism, refused by parse_bc for statics, allowed here)."""
    EA, EI = 1e7, 5e2
    monkeypatch.setattr(base_module, "parse_bc", lambda bc: (End.SIMPLY, End.FREE))
    basis = BASES[name](3.0).for_coupling("exact")
    assert basis.bc == (End.SIMPLY, End.FREE)
    c, fit = rotation_coordinates(basis, phi)
    assert fit < 1e-12
    V, _ = exact_energy(basis, EA, EI)
    scale = 0.5 * EA * 3.0 * phi**2                # the size of the linear model's energy of it
    assert abs(float(V(c)[0])) < 1e-13 * scale
    # the linear strain energy of the same motion (full, first-order, zero models) is not zero
    nA = basis.n_axial
    linear = 0.5 * c[:nA] @ basis.axial_stiffness(EA) @ c[:nA] + 0.5 * c[nA:] @ basis.bending_stiffness(EI) @ c[nA:]
    assert linear > 0.5 * EA * 3.0 * (1 - math.cos(phi))**2 * 0.99


@pytest.mark.parametrize("basis,sizes,rate", [("fem", (5, 10, 20), 3.5), ("nspim", (21, 41, 81), 1.9)])
@pytest.mark.parametrize("turn", [0.5, 1.0])                    # M L / EI = turn * pi
def test_tip_moment_bends_a_circular_arc(basis, sizes, rate, turn):
    L, EI = 2.0, 3.0
    M = turn * math.pi * EI / L
    ux, uy = circular_arc(L, M, EI)
    assert (L + ux, uy) == pytest.approx(((EI / M) * math.sin(M * L / EI), (EI / M) * (1 - math.cos(M * L / EI))))
    err = []
    for n in sizes:
        b = HermiteFEM(n, L) if basis == "fem" else NSPIM(n, L)
        sol = solve_static(b, EI, Load(end_moment=M), model="exact", EA=1e6 * EI / L**2)
        u, v = circular_arc(sol.x, M, EI)
        err.append(np.hypot(sol.u - u, sol.v - v).max())
        assert np.all(sol.v >= -1e-12) and sol.v[-1] > 0       # bends towards +v
    assert err[-1] < 1e-3 * L
    assert np.log2(err[0] / err[-1]) / np.log2(sizes[-1] / sizes[0]) > rate


def test_elastica_reference_matches_mattiasson():
    """Tip displacements of the cantilever elastica (Mattiasson 1981, Table 1: u/L, v/L)."""
    published = {1.0: (0.05643, 0.30172), 2.0: (0.16064, 0.49346), 5.0: (0.38763, 0.71379),
                 10.0: (0.55500, 0.81061)}
    for alpha, (u, v) in published.items():
        tip = elastica(2.0, P=alpha * 3.0 / 4.0, EI=3.0, L=2.0)       # L = 2, EI = 3: P L^2/EI = alpha
        assert (-tip[0] / 2.0, tip[1] / 2.0) == pytest.approx((u, v), abs=6e-6)


@pytest.mark.parametrize("basis,n", [("fem", 20), ("nspim", 161)])
@pytest.mark.parametrize("alpha", [1.0, 2.0, 5.0])
def test_tip_force_follows_the_elastica(basis, n, alpha):
    L, EI = 2.0, 3.0
    P = alpha * EI / L**2
    b = HermiteFEM(n, L) if basis == "fem" else NSPIM(n, L)
    sol = solve_static(b, EI, Load(end_force=P), model="exact", EA=1e6 * EI / L**2)
    u, v = elastica(sol.x, P, EI, L)
    assert np.hypot(sol.u - u, sol.v - v).max() < 1e-3 * L
    assert sol.u[-1] < 0 < sol.v[-1]


def test_static_cli_writes_u_and_the_references(tmp_path):
    out = tmp_path / "arc.json"
    assert cli_main(["static", "--model", "exact", "--load", "tip-moment", "--moment", str(math.pi / 2),
                     "--basis", "fem", "--dofs", "22", "--json", str(out)]) == 0
    import json
    data = json.loads(out.read_text())
    err = np.hypot(np.subtract(data["u"], data["u_exact"]), np.subtract(data["v"], data["v_exact"]))
    assert err.max() < 1e-5 and data["model"] == "exact"
    assert cli_main(["static", "--load", "tip-force", "--force", "2", "--basis", "fem", "--dofs", "12",
                     "--length", "2", "--EI", "4", "--json", str(out)]) == 0
    data = json.loads(out.read_text())                             # linear: P x^2 (3L - x) / (6 EI)
    x = np.array(data["x"])
    assert np.allclose(data["v"], 2 * x**2 * (6 - x) / 24, atol=1e-12) and data["u"] == [0.0] * len(x)


def test_torque_run_of_the_exact_model_conserves_energy():
    model = HubBeamModel.build("nspim", 9, WU_HAUG, "exact")
    res = simulate(model, SineTorque(50.0, 10.0), t_end=12.0, dt=0.05, rtol=1e-9, atol=1e-11, progress=False)
    balance = res["kinetic"] + res["strain"] - res["work"]
    assert np.abs(balance).max() < 1e-6 * np.abs(res["work"]).max()
    assert res["theta"][-1] > 20.0                   # the 50 N m slew is some 22 rad


def test_hierarchy_agrees_slowly_and_parts_at_high_spin():
    """Omega0 = 4: exact, first-order and full within 1 %; Omega0 = 20 (E = 50 GPa): full is
    the softest and farthest from exact, first-order in between."""
    peak = {}
    for name in ("spinup-slow", "spinup-fast"):
        case = cases.get(name)
        for coupling in ("exact", "first-order", "full"):
            res = case.run("nspim", 11, coupling, t_end=10.0, dt=0.05, progress=False)
            peak[name, coupling] = -res["tip_uy"].min()
    slow = [peak["spinup-slow", c] for c in ("exact", "first-order", "full")]
    assert max(slow) / min(slow) - 1 < 0.01
    exact, first, full = (peak["spinup-fast", c] for c in ("exact", "first-order", "full"))
    assert exact < first < full and full / exact - 1 > 0.1 and first / exact - 1 < 0.05


def test_exact_model_agrees_with_an_independent_chain_of_rigid_links():
    """Omega0 = 20 rad/s, E = 50 GPa: peak tip deflection (some 2.1 m, a quarter of L) of the
    extensible exact model against an inextensible chain of rigid links (angle coordinates)."""
    case = cases.get("spinup-fast")
    t = np.linspace(0.0, 5.0, 51)
    # the chain converges at order 2 in the link length: Richardson's extrapolation of 10 and 20
    coarse, fine = (chain_spinup(case.beam, case.drive.expression, t, links=n)[1] for n in (10, 20))
    chain = fine + (fine - coarse) / 3
    assert np.abs(fine - coarse).max() < 0.05                   # both near the limit already
    # NS-PIM converges at order 2 as well: extrapolated from 41 and 81 nodes
    c41, c81 = (case.run("nspim", n, "exact", t=t, progress=False)["tip_uy"] for n in (41, 81))
    exact = c81 + (c81 - c41) / 3
    assert -exact.min() == pytest.approx(-chain.min(), rel=1e-3)
    assert np.abs(exact - chain).max() < 5e-3 * -chain.min()


def test_large_deflection_example(tmp_path):
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / "examples" / "large_deflection.py"
    spec = importlib.util.spec_from_file_location("large_deflection", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    rows = module.main(["--nspim", "11,21", "--fem", "4,8", "--out", str(tmp_path)])
    assert len(rows) == 10
    # NS-PIM of order 2; FEM's cubics faster (order 4-5 on fine meshes, less on these coarse ones,
    # where the stiff axial strain locks them a little)
    for r in rows:
        assert r["errors"][1] < r["errors"][0] and r["order"] > (1.8 if r["basis"] == "nspim" else 2.2), r
    assert (tmp_path / "large_deflection.png").stat().st_size > 10_000


def test_a_reduced_exact_model_carries_the_foreshortening_of_its_modes():
    """3 modes of NS-PIM 11 under the exact model: with the 6 foreshortening shapes of the modes
    as axial functions the reduction follows the full model (measured 1.4e-4 of the peak over
    0-10 s of the 4 rad/s spin-up); the bar's own modes cannot carry it and lock the beam
    (without any axial function it deflects 0.07 m instead of 0.54 m)."""
    from symbeam.bases.projected import ProjectedBasis
    kw = dict(t_end=10.0, dt=0.05, progress=False)
    full = simulate(HubBeamModel.build("nspim", 11, WU_HAUG, "exact"), SpinUp(4.0, 15.0), **kw)["tip_uy"]
    reduced = HubBeamModel(WU_HAUG, ProjectedBasis(NSPIM(11, WU_HAUG.length), 3, 0), "exact")
    assert reduced.basis.foreshortening and reduced.basis.n_axial == 6
    res = simulate(reduced, SpinUp(4.0, 15.0), **kw)["tip_uy"]
    assert np.abs(res - full).max() < 1e-3 * np.abs(full).max()
