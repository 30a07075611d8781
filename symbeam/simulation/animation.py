"""The moving structure drawn from its basis at each output time: an animation of a run.

Each beam's centre line is formed from the coordinates at an output time, in the inertial
frame: ``r = Rot_Z(theta + alpha) p`` with ``p = a X + (x + u1) e1 + u2 e2 + u3 e3`` (the exact
model; the small-slope models' axial displacement is ``w1 + wc``, ``wc = -1/2 int (u2'^2 + u3'^2)``,
and ``zero``'s ``w1``), drawn in 3-D for a 3-D model and in the plane of rotation otherwise, the hub
as its rim. matplotlib's animation writers write the file: a GIF through Pillow, an MP4 through
ffmpeg where it is found.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import bad_value

#: The file kinds :func:`animate` writes, by suffix: the matplotlib writer and what it needs.
WRITERS = {".gif": ("pillow", "Pillow (pip install pillow)"), ".mp4": ("ffmpeg", "ffmpeg on the PATH")}


def centre_lines(structure, q: np.ndarray, points: int = 41) -> list[np.ndarray]:
    """Each beam's centre line at the coordinates ``q`` (one state), ``(points, 3)`` in the inertial frame."""
    out = []
    for k, m in enumerate(structure.mounts):
        basis, beam = m.basis, m.beam
        first, nA, nB = structure.first_index(k), basis.n_axial, basis.n_transverse
        A, B = q[first:first + nA], q[first + nA:first + nA + nB]
        C = q[first + nA + nB:first + nA + 2 * nB] if structure.dims == 3 else np.zeros(nB)
        x = np.linspace(0.0, basis.length, 8 * (points - 1) + 1)       # fine, for wc's running integral
        u1, u2, u3 = basis.axial(x) @ A, basis.transverse(x) @ B, basis.transverse(x) @ C
        if m.with_wc:
            s2 = (basis.transverse(x, 1) @ B) ** 2 + (basis.transverse(x, 1) @ C) ** 2
            u1 = u1 - 0.5 * np.r_[0.0, np.cumsum(0.5 * np.diff(x) * (s2[1:] + s2[:-1]))]
        cb, sb = np.cos(beam.precone), np.sin(beam.precone)
        along = x + u1
        p = np.stack([beam.hub_radius + cb * along - sb * u3, u2, sb * along + cb * u3], 1)[::8]
        psi = q[0] + m.angle
        rot = np.array([[np.cos(psi), -np.sin(psi), 0.0], [np.sin(psi), np.cos(psi), 0.0], [0.0, 0.0, 1.0]])
        out.append(p @ rot.T)
    return out


def writer_for(path, name: str = "path") -> str:
    """The matplotlib writer of ``path``'s suffix, refused (naming ``name``, the path and what is
    missing) when the suffix is not one of :data:`WRITERS` or its writer is not available here."""
    suffix = Path(path).suffix.lower()
    if suffix not in WRITERS:
        raise bad_value(name, str(path), f"a file ending in one of {list(WRITERS)}")
    import matplotlib.animation as animation
    writer, needs = WRITERS[suffix]
    if not animation.writers.is_available(writer):
        other = ".gif" if writer != "pillow" else ".mp4"
        raise bad_value(name, str(path), f"a {suffix} where its writer is available: the {writer!r} writer needs "
                                         f"{needs}; write a {other} instead")
    return writer


def animate(result, path, structure=None, fps: int = 20, frames: int = 200):
    """Write an animation of ``result`` (a :class:`~symbeam.simulation.result.SimulationResult`) to
    ``path`` (``.gif`` or ``.mp4``); at most ``frames`` frames, evenly taken from the output times.
    ``structure``: the run's :class:`~symbeam.model.structure.Structure` (a result of
    :func:`~symbeam.simulate` knows it; one loaded from a file does not)."""
    path = Path(path)
    writer_name = writer_for(path)
    structure = structure if structure is not None else getattr(result, "structure", None)
    if structure is None:
        raise bad_value("structure", None, "the run's structure (model.structure): a result loaded from a file "
                        "does not hold it")
    if result.q.shape[1] != structure.n:
        raise bad_value("structure", structure.describe(), f"the structure of the run ({result.q.shape[1]} coordinates)")
    for name, value in (("fps", fps), ("frames", frames)):
        if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 1):
            raise bad_value(name, value, "an integer >= 1")
    import matplotlib
    matplotlib.use("Agg") if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg") else None
    import matplotlib.animation as animation
    import matplotlib.pyplot as plt
    take = np.unique(np.linspace(0, len(result.t) - 1, min(frames, len(result.t))).round().astype(int))
    lines = [centre_lines(structure, result.q[i]) for i in take]
    every = np.concatenate([np.concatenate(f) for f in lines])
    reach = max(float(np.abs(every).max()), 1e-9) * 1.05
    spatial = structure.dims == 3
    fig = plt.figure(figsize=(5.5, 5))
    ax = fig.add_subplot(projection="3d") if spatial else fig.add_subplot()
    rim = structure.beams[0].hub_radius
    ring = np.linspace(0, 2 * np.pi, 60)
    if spatial:
        ax.set(xlim=(-reach, reach), ylim=(-reach, reach), zlim=(-reach, reach), xlabel="X (m)", ylabel="Y (m)",
               zlabel="Z (m)")
        ax.plot(rim * np.cos(ring), rim * np.sin(ring), 0 * ring, "k-", lw=0.8)
        drawn = [ax.plot([], [], [], lw=2)[0] for _ in structure.mounts]
    else:
        ax.set(xlim=(-reach, reach), ylim=(-reach, reach), aspect="equal", xlabel="X (m)", ylabel="Y (m)")
        ax.plot(rim * np.cos(ring), rim * np.sin(ring), "k-", lw=0.8)
        drawn = [ax.plot([], [], lw=2)[0] for _ in structure.mounts]
    title = ax.set_title("")

    def frame(j):
        for line, r in zip(drawn, lines[j]):
            line.set_data(r[:, 0], r[:, 1])
            if spatial:
                line.set_3d_properties(r[:, 2])
        title.set_text(f"t = {result.t[take[j]]:.2f} s")
        return drawn

    path.parent.mkdir(parents=True, exist_ok=True)
    anim = animation.FuncAnimation(fig, frame, frames=len(take), blit=False)
    try:
        anim.save(str(path), writer=writer_name, fps=fps)
    finally:
        plt.close(fig)
    return path
