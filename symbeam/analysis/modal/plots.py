"""Figures of the modal analysis: Campbell diagrams against the inextensible reference.

The figures read the diagrams' arrays (:class:`Diagram`) and know nothing of how they were
computed (:mod:`symbeam.analysis.modal.studies`, which imports this module, not the reverse).
"""

from __future__ import annotations

from typing import Protocol, Sequence

import numpy as np

from .reference import reference_frequencies


class Diagram(Protocol):
    """What :func:`plot_campbell` reads of a diagram
    (:class:`~symbeam.analysis.modal.studies.CampbellDiagram` has it)."""

    gamma: np.ndarray                 # spin rates (n,)
    omega_bar: np.ndarray             # frequencies (n, modes)
    damping_ratio: np.ndarray | None  # (n, modes), or None undamped
    label: str
    spec: object                      # its ``delta``: the hub radius ratio of the reference


def plot_campbell(diagrams: Sequence[Diagram], path=None, labels: Sequence[str] | None = None,
                  reference: bool = False):
    """Campbell diagrams on one axes; ``reference`` adds :func:`reference_frequencies` (dotted)."""
    from matplotlib.figure import Figure

    from ...simulation.plotting import save_figure

    damped = any(getattr(d, "damped", False) for d in diagrams)
    fig = Figure(figsize=(6.4, 7.2 if damped else 4.8))
    ax = fig.add_subplot(2, 1, 1) if damped else fig.add_subplot()
    styles = ["-", "--", "-.", ":"]
    labels = labels or [d.label for d in diagrams]
    for j, (d, lab) in enumerate(zip(diagrams, labels)):
        for i in range(d.omega_bar.shape[1]):
            ax.plot(d.gamma, d.omega_bar[:, i], styles[j % 4], color=f"C{i}", marker="o", ms=3,
                    label=f"{lab}" if i == 0 else None)
    if diagrams:
        g = np.linspace(min(d.gamma.min() for d in diagrams), max(d.gamma.max() for d in diagrams), 101)
        if reference:
            d0 = diagrams[0]
            ref = np.array([reference_frequencies(x, d0.spec.delta, d0.omega_bar.shape[1]) for x in g])
            for i in range(ref.shape[1]):
                ax.plot(g, ref[:, i], ":", color="k", lw=0.9, label="inextensible reference" if i == 0 else None)
        ax.plot(g, g, color="0.6", lw=0.8, label=r"$\bar\omega = \gamma$ (1/rev)")
    ax.set_xlabel(r"spin rate $\gamma = \Omega L^2 \sqrt{\rho S / E I}$")
    ax.set_ylabel(r"$\bar\omega = \omega L^2 \sqrt{\rho S / E I}$")
    ax.set_title("Campbell diagram: in-plane bending modes about steady spin", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if damped:                              # the damping ratio of each mode below
        az = fig.add_subplot(2, 1, 2, sharex=ax)
        for j, (d, lab) in enumerate(zip(diagrams, labels)):
            for i in range(d.omega_bar.shape[1] if d.damping_ratio is not None else 0):
                az.plot(d.gamma, d.damping_ratio[:, i], styles[j % 4], color=f"C{i}", marker="o", ms=3,
                        label=f"{lab} mode {i + 1}")
        az.set_xlabel(r"spin rate $\gamma$")
        az.set_ylabel(r"damping ratio $\zeta$")
        az.grid(True, alpha=0.3)
        az.legend(fontsize=7)
    return save_figure(fig, path, dpi=120)
