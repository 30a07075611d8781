"""Campbell diagram of the Wu-Haug beam: NS-PIM 41 nodes and FEM 20 elements, gamma = 0..10.
=========================================================================================

Writes to ``--out`` (default ``out/campbell``):

* ``campbell_nspim41.txt`` / ``.json`` and ``campbell_fem20.txt`` / ``.json``: the first three
  in-plane bending frequencies ``omega_bar`` at every ``gamma``;
* ``campbell_compare.txt``: both against the inextensible reference (Chebyshev collocation of
  the rotating-beam equation, :func:`symbeam.analysis.modal.reference_frequencies`), and the change
  when the gyroscopic matrix is dropped;
* ``campbell.png``: the diagram.

Run ``python examples/campbell.py [--out DIR] [--workers N] [--step 1]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from symbeam.analysis.modal import campbell, plot_campbell, reference_frequencies
from symbeam.analysis.sweep import ModelSpec, process_pool

#: Arguments of the documentation's gallery page: every second gamma (6 points instead of 11).
DOCS_ARGS = ["--step", "2"]

SPECS = (ModelSpec("nspim", 41), ModelSpec("fem", 20))


def comparison(diagrams, plain, gamma) -> str:
    ref = np.array([reference_frequencies(g, 0.0, 3) for g in gamma])
    lines = ["# omega_bar of the first 3 in-plane bending modes; relative difference to the inextensible",
             "# reference in parentheses; last columns: (gyroscopic - no gyroscopic) / no gyroscopic",
             f"{'gamma':>6} {'mode':>4} {'reference':>10} "
             + " ".join(f"{d.label:>24}" for d in diagrams)
             + " " + " ".join(f"{'gyro effect ' + d.spec.basis:>18}" for d in diagrams)]
    for i, g in enumerate(gamma):
        for k in range(3):
            row = f"{g:6.2f} {k + 1:4d} {ref[i, k]:10.4f} "
            row += " ".join(f"{d.omega_bar[i, k]:10.4f} ({d.omega_bar[i, k] / ref[i, k] - 1:+.2e})" for d in diagrams)
            row += " " + " ".join(f"{d.omega_bar[i, k] / p.omega_bar[i, k] - 1:+18.2e}" for d, p in zip(diagrams, plain))
            lines.append(row)
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/campbell"), help="output folder")
    parser.add_argument("--workers", type=int, default=1, help="worker processes (default 1: in-process)")
    parser.add_argument("--step", type=float, default=1.0, help="gamma step (default 1)")
    args = parser.parse_args(argv)
    gamma = np.round(np.arange(0.0, 10.0 + 1e-9, args.step), 12)
    args.out.mkdir(parents=True, exist_ok=True)
    pool = process_pool(args.workers) if args.workers > 1 else None
    try:
        diagrams = [campbell(spec, gamma, 3, executor=pool) for spec in SPECS]
        plain = [campbell(spec, gamma, 3, gyroscopic=False, executor=pool) for spec in SPECS]
    finally:
        if pool is not None:
            pool.shutdown()
    for d in diagrams:
        name = f"campbell_{d.spec.basis}{d.spec.size}"
        (args.out / f"{name}.txt").write_text(d.table() + "\n")
        d.save_json(args.out / f"{name}.json")
        print(d.table())
        print(f"# {len(gamma)} points in {d.sweep.seconds:.2f} s ({d.sweep.executor})\n")
    text = comparison(diagrams, plain, gamma)
    (args.out / "campbell_compare.txt").write_text(text + "\n")
    print(text)
    plot_campbell(diagrams, args.out / "campbell.png", reference=True)
    print(f"\nwrote {args.out}/campbell_*.txt, *.json, campbell_compare.txt, campbell.png")
    return 0


if __name__ == "__main__":
    status = main()
    if status:                  # no SystemExit on success: the docs' gallery runs this file in-process
        sys.exit(status)
