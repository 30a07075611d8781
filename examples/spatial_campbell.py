"""Campbell diagram in 3-D: the flapwise and lagwise families of the Wu-Haug beam against Wright's table.
=========================================================================================================

The 3-D model (``dims=3``) adds the flapwise field ``u3``; about steady spin its modes fall into
three families by where their kinetic energy lies (``ModalAnalysis.families``): flap (out of the
plane of rotation), lag (in it: the planar model's bending modes) and axial. The spin stiffens
both bending families, the flapwise more: in the plane the centrifugal stiffening is partly
undone by the spin softening ``-Omega^2 M``, out of it not. The flapwise frequencies are checked
against the table of Wright, Smith, Thresher & Wang (1982) for the rotating cantilever (hub
radius 0), which Bir (2009) reproduces.

Writes to ``--out`` (default ``out/spatial_campbell``): ``families.txt`` (both families and the
deviation from the table) and ``campbell_3d.png``.

Run ``python examples/spatial_campbell.py [--out DIR] [--step 1]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from symbeam import Beam, HubBeamModel
from symbeam.analysis.modal import modal_analysis

#: Arguments of the documentation's gallery page: every second gamma.
DOCS_ARGS = ["--step", "2"]

#: Wright et al. (1982): flapwise omega_bar of modes 1-3 at gamma = 0, 1, ..., 12
WRIGHT = np.array([
    [3.516, 3.682, 4.137, 4.797, 5.585, 6.450, 7.360, 8.300, 9.257, 10.226, 11.202, 12.184, 13.170],
    [22.035, 22.181, 22.615, 23.320, 24.273, 25.446, 26.809, 28.334, 29.995, 31.771, 33.640, 35.589, 37.603],
    [61.697, 61.842, 62.273, 62.985, 63.967, 65.205, 66.684, 68.386, 70.293, 72.387, 74.649, 77.064, 79.615]])
MODELS = (("fem", 20), ("nspim", 41))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/spatial_campbell"), help="output folder")
    parser.add_argument("--step", type=int, default=1, help="gamma step (an integer, default 1)")
    args = parser.parse_args(argv)
    gamma = np.arange(0, 13, args.step)
    args.out.mkdir(parents=True, exist_ok=True)
    beam = Beam.named("wu-haug")
    lines = ["# omega_bar of flap modes 1-3 (relative deviation from Wright et al. 1982) and lag modes 1-3",
             f"{'basis':>8} {'gamma':>5} " + " ".join(f"{'flap ' + str(k + 1):>18}" for k in range(3))
             + " " + " ".join(f"{'lag ' + str(k + 1):>8}" for k in range(3))]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for (basis, size), style in zip(MODELS, ("-", ":")):
        model = HubBeamModel.build(basis, size, beam, dims=3)
        fam = [modal_analysis(model, gamma=float(g)).families(3) for g in gamma]
        flap, lag = (np.array([f[k] for f in fam]) for k in ("flap", "lag"))
        for i, g in enumerate(gamma):
            dev = flap[i] / WRIGHT[:, g] - 1
            lines.append(f"{basis + str(size):>8} {g:5d} " + " ".join(f"{f:9.4f} ({d:+.1e})" for f, d in zip(flap[i], dev))
                         + " " + " ".join(f"{v:8.4f}" for v in lag[i]))
        worst = np.abs(flap / WRIGHT[:, gamma].T - 1).max()
        lines.append(f"# {basis} {size}: largest deviation from the table {worst:.2e}")
        for k in range(3):
            ax.plot(gamma, flap[:, k], "C0" + style, label=f"flap, {basis} {size}" if k == 0 else None)
            ax.plot(gamma, lag[:, k], "C1" + style, label=f"lag, {basis} {size}" if k == 0 else None)
    for k in range(3):
        ax.plot(np.arange(13), WRIGHT[k], "ko", ms=3.5, mfc="none", label="Wright et al. (1982), flap" if k == 0 else None)
    ax.plot(gamma, gamma, "k--", lw=0.7, label=r"$\bar\omega = \gamma$")
    ax.set_xlabel(r"$\gamma = \Omega \sqrt{\rho S L^4 / EI}$")
    ax.set_ylabel(r"$\bar\omega = \omega \sqrt{\rho S L^4 / EI}$")
    ax.set_title("Wu-Haug beam in 3-D: flapwise and lagwise families")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "campbell_3d.png", dpi=110)
    plt.close(fig)
    text = "\n".join(lines)
    (args.out / "families.txt").write_text(text + "\n")
    print(text)
    print(f"\nwrote {args.out}/families.txt, campbell_3d.png")
    return 0


if __name__ == "__main__":
    status = main()
    if status:                  # no SystemExit on success: the docs' gallery runs this file in-process
        sys.exit(status)
