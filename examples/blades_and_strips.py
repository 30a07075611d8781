"""Blades and strips: a pitched blade's three families, and a thin strip that buckles sideways.
=============================================================================================

A section of unequal bending stiffnesses with a torsional stiffness carries its frame along the
deformed axis (``Beam(I_flap=..., J=..., G=..., pitch=...)`` in a 3-D model): the twist is a
field of its own and the modes fall into flap, lag and torsion families (and axial). The first
figure is the Campbell diagram of a pitched blade (the Wu-Haug beam with its flapwise stiffness
2.7 times below the lagwise one, pitched 0.3 rad): the flapwise family, the softer, rises with
the spin above the lagwise one's first mode; the torsion family stays where the shaft has it,
``(2k - 1) pi / (2L) sqrt(G J / (rho I_p))`` (the section's rotary inertia about its principal
axes, whose propeller moment would stiffen it, is not in the model).

The second is a thin strip (``EI_min = GJ = 1``, ``EI_max = 1000``) under a tip force in its stiff
plane with a small lateral force: the lateral deflection stays at the small force's order until
the load nears Prandtl's ``P_cr = 4.0126 sqrt(EI_min GJ) / L^2``, then the strip bends sideways and
twists; the exact statics' Hessian changes sign there.

Writes to ``--out`` (default ``out/blades_and_strips``): ``families.txt``, ``blade_campbell.png``,
``strip_buckling.png``.

Run ``python examples/blades_and_strips.py [--out DIR] [--step 1]``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from symbeam import Beam, HermiteFEM, HubBeamModel
from symbeam.analysis.modal import modal_analysis
from symbeam.analysis.spatial_static import solve_static_3d, stability

#: Arguments of the documentation's gallery page: every second gamma.
DOCS_ARGS = ["--step", "2"]
BLADE = Beam.named("wu-haug").replace(I_flap=3e-9, J=1e-8, G=26e9, I_p=5e-9, pitch=0.3)
PRANDTL = 4.0126


def campbell(step: int) -> tuple[np.ndarray, dict]:
    model = HubBeamModel.build("fem", 12, BLADE, dims=3)
    gammas = np.arange(0, 9, step, dtype=float)
    rows = [modal_analysis(model, gamma=g).families(3) for g in gammas]
    return gammas, {k: np.array([r[k] for r in rows]) for k in ("flap", "lag", "torsion")}


def strip() -> tuple[np.ndarray, np.ndarray, float]:
    basis = HermiteFEM(10, 1.0)
    solve = lambda P, lateral, steps: solve_static_3d(basis, 1000.0, (0.0, P, lateral), "exact", steps=steps,
                                                      EI_flap=1.0, GJ=1.0)
    lo, hi = 3.6, 4.4
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stability(solve(mid, 0.0, 4)) > 0 else (lo, mid)
    loads = PRANDTL * np.linspace(0.1, 1.15, 22)
    lateral = np.array([solve(P, 1e-3, 40).w[-1] for P in loads])
    return loads, lateral, 0.5 * (lo + hi)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    p.add_argument("--out", default="out/blades_and_strips")
    p.add_argument("--step", type=int, default=1, help="the step of gamma (dimensionless spin)")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    gammas, fam = campbell(args.step)
    shaft = (2 * np.arange(1, 4) - 1) * math.pi / (2 * BLADE.length) * math.sqrt(BLADE.GJ / BLADE.torsional_inertia)
    lines = ["# pitched blade (FEM 12, exact): omega_bar of each family", "gamma  flap 1-3  lag 1-3  torsion 1-3"]
    for i, g in enumerate(gammas):
        lines.append(f"{g:4.0f} " + " ".join(f"{v:9.4f}" for k in ("flap", "lag", "torsion") for v in fam[k][i]))
    err = np.abs(fam["torsion"][0] * BLADE.omega_ref / shaft - 1).max()
    lines.append(f"torsion at rest against the shaft's frequencies: largest deviation {err:.2e}")
    loads, lateral, p_cr = strip()
    lines.append(f"strip: P_cr from the Hessian {p_cr:.4f} N, Prandtl {PRANDTL} N ({p_cr / PRANDTL - 1:+.2%})")
    (out / "families.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for k, style in (("flap", "o-"), ("lag", "s--")):
        for j in range(3):
            ax.plot(gammas, fam[k][:, j], style, color="C0" if k == "flap" else "C1", label=k if j == 0 else None)
    ax.set_xlabel(r"$\gamma = \Omega / \omega_{ref}$")
    ax.set_ylabel(r"$\bar\omega$ (flap, lag)")
    twin = ax.twinx()
    twin.plot(gammas, fam["torsion"][:, 0], "^:", color="C2", label="torsion 1")
    twin.set_ylabel(r"$\bar\omega$ (torsion 1)")
    ax.legend(loc="upper left")
    twin.legend(loc="lower right")
    ax.set_title("Pitched blade: flap, lag and torsion families")
    fig.tight_layout()
    fig.savefig(out / "blade_campbell.png", dpi=120)

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(loads, np.abs(lateral), "o-", label="lateral tip deflection (exact)")
    ax.axvline(PRANDTL, color="k", ls="--", label="Prandtl's $P_{cr}$")
    ax.set_yscale("log")
    ax.set_xlabel("tip force in the stiff plane (N)")
    ax.set_ylabel("|u_z(L)| (m)")
    ax.legend()
    ax.set_title("A thin strip buckles sideways and twists")
    fig.tight_layout()
    fig.savefig(out / "strip_buckling.png", dpi=120)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    status = main()
    if status:                  # no SystemExit on success: the docs' gallery runs this file in-process
        sys.exit(status)
