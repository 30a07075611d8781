"""Figures of tip responses."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

LABELS = {"tip_ux": "tip $u_x$ (m)", "tip_uy": "tip $u_y$ (m)", "tip_vy": "tip $du_y/dt$ (m/s)",
          "tip_uz": "tip $u_z$ (m)", "tip_vz": "tip $du_z/dt$ (m/s)",
          "tip_phi": "tip twist (rad)", "tip_phi_rate": "tip twist rate (rad/s)",
          "theta": r"hub angle $\theta$ (rad)", "omega": r"hub rate $\dot\theta$ (rad/s)",
          "torque": r"hub torque $\tau$ (N m)"}
PANELS = ("tip_ux", "tip_uy", "tip_vy", "theta")


def tip_figure(results, labels, path=None, panels=PANELS, title=None):
    """One panel a channel, one line a result; saves a PNG when ``path`` is given.

    A panel is a channel name or ``(channel, (t0, t1))`` to zoom on a time span.
    Lines of failed (partial) runs end where the run stopped.
    """
    panels = [(p, None) if isinstance(p, str) else p for p in panels]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.1 * len(panels)), squeeze=False)
    axes = axes[:, 0]
    for res, label in zip(results, labels):
        if res is None:
            continue
        for ax, (name, window) in zip(axes, panels):
            mask = res.window(*window) if window else slice(None)
            ax.plot(res.t[mask], res[name][mask], label=label, lw=1.1)
    for ax, (name, window) in zip(axes, panels):
        ax.set_ylabel(LABELS.get(name, name))
        ax.set_xlabel("t (s)")
        ax.grid(True, alpha=0.3)
        if window:
            ax.set_xlim(*window)
    axes[0].legend(fontsize=7, ncol=2)
    if title:
        axes[0].set_title(title, fontsize=10)
    return save_figure(fig, path)


def save_figure(fig, path=None, dpi: int = 110):
    """Lay out ``fig``; when ``path`` is given, write it as PNG (folders made) and close it."""
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
    return fig
