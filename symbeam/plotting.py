"""Figures of tip responses."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

PANELS = (("tip_ux", "tip $u_x$ (m)"), ("tip_uy", "tip $u_y$ (m)"), ("tip_vy", "tip $du_y/dt$ (m/s)"),
          ("theta", r"hub angle $\theta$ (rad)"))


def tip_figure(results, labels, path=None, panels=PANELS, window=None, title=None):
    """One panel a channel, one line a result; saves a PNG when ``path`` is given.

    ``window=(t0, t1)`` zooms every panel on that time span.
    """
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.1 * len(panels)), sharex=True)
    axes = [axes] if len(panels) == 1 else axes
    for res, label in zip(results, labels):
        mask = res.window(*window) if window else slice(None)
        for ax, (name, ylabel) in zip(axes, panels):
            ax.plot(res.t[mask], res[name][mask], label=label, lw=1.2)
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t (s)")
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
