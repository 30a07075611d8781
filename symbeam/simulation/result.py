"""Simulation results: named time series, files and plots."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np

#: Scalar channels of every result, in the order of the CSV columns.
CHANNELS = ("theta", "omega", "torque", "tip_ux", "tip_uy", "tip_vy", "kinetic", "strain", "work",
            "angular_momentum")
#: Channels of some results, after those: gravity's potential energy (J) and the energy the
#: damping took (J, from the start).
OPTIONAL_CHANNELS = ("potential", "dissipated")
#: Each beam's channels in a result of several beams, named ``tip_ux[k]`` with ``k`` its
#: number from 1 (in its own frame; ``tip_rate`` is its ``d u_y / dt``).
BEAM_CHANNELS = ("tip_ux", "tip_uy", "tip_rate")
#: The flapwise channels of a 3-D result (m, m/s: ``u_z`` at the tip and its rate).
SPATIAL_CHANNELS = ("tip_uz", "tip_vz")
#: The twist channels of a result with the section's frame (rad, rad/s: the twist at the tip and
#: its rate).
SECTION_CHANNELS = ("tip_phi", "tip_phi_rate")
#: A 3-D result's beams have the flapwise displacement and its rate as well (and the twist with
#: the section's frame).
SPATIAL_BEAM_CHANNELS = BEAM_CHANNELS + SPATIAL_CHANNELS


def beam_channels(beams: np.ndarray | None, spatial: bool = False, sectioned: bool = False) -> dict:
    """The channels :data:`BEAM_CHANNELS` (3-D: :data:`SPATIAL_BEAM_CHANNELS`, ``sectioned``: and
    :data:`SECTION_CHANNELS`) of every beam from the readout's ``beams`` (one row a time, ``tip_ux,
    tip_uy, tip_vy`` (, ``tip_uz, tip_vz`` (, ``tip_phi, tip_phi_rate``)) of each beam in turn); none
    for ``None``."""
    if beams is None:
        return {}
    names = (SPATIAL_BEAM_CHANNELS if spatial else BEAM_CHANNELS) + (SECTION_CHANNELS if sectioned else ())
    return {f"{name}[{k + 1}]": np.asarray(beams[:, len(names) * k + i]) for k in range(beams.shape[1] // len(names))
            for i, name in enumerate(names)}


@dataclasses.dataclass(frozen=True)
class SimulationResult:
    """Time series of one simulation.

    Attributes
    ----------
    t : ndarray
        Output times (s).
    q, qd : ndarray
        Coordinates ``(theta, A, B)`` and rates, shape ``(len(t), n)``.
    qdd : ndarray or None
        Their accelerations (the same shape), as the integrator solved them (``None`` for a
        result loaded from a file written without them).
    channels : dict
        Scalar series: ``theta`` (rad), ``omega`` (rad/s), ``torque`` (hub torque, N m),
        ``tip_ux`` (m, longitudinal tip deformation ``w1(L) + wc(L)``), ``tip_uy`` (m),
        ``tip_vy`` (m/s), ``kinetic``, ``strain`` (J), ``work`` (J, work of the hub torque) and
        ``angular_momentum`` (kg m^2/s, about the hub axis); with gravity ``potential`` (J), with
        damping ``dissipated`` (J); in 3-D :data:`SPATIAL_CHANNELS`, with the section's frame
        :data:`SECTION_CHANNELS` (``tip_phi``, rad, ``tip_phi_rate``, rad/s); with several beams
        each one's :data:`BEAM_CHANNELS` (``tip_ux[1]``, ``tip_uy[1]``, ``tip_rate[1]``,
        ``tip_ux[2]``, ...; and those of 3-D and the section), the first beam's also the ``tip_*``
        channels.
    meta : dict
        Basis, DOFs, coupling, solver, tolerances and timings (``derive_s``, ``simulate_s``).

    Examples
    --------
    >>> from symbeam import HubBeamModel, SpinUp, simulate
    >>> res = simulate(HubBeamModel.build("nspim", 5), SpinUp(4.0, 15.0), t_end=2.0, dt=0.1)
    >>> res
    <SimulationResult nspim 21 points t=[0, 2] s>
    >>> res["tip_uy"].shape
    (21,)
    >>> round(res.amplitude("tip_uy", 1, 2), 4)      # (max - min)/2 over 1-2 s, in m
    0.0...
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    channels: dict
    meta: dict
    qdd: np.ndarray | None = None
    #: the run's :class:`~symbeam.model.structure.Structure` (what :meth:`animate` draws); ``None``
    #: for a result loaded from a file
    structure: object = dataclasses.field(default=None, compare=False, repr=False)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        try:
            return self.channels[name]
        except KeyError:
            raise KeyError(f"no channel {name!r}; channels are {list(self.channels)}") from None

    def window(self, t0: float, t1: float) -> np.ndarray:
        """Boolean mask of the output times in ``[t0, t1]``."""
        return (self.t >= t0 - 1e-12) & (self.t <= t1 + 1e-12)

    def amplitude(self, name: str = "tip_uy", t0: float = -np.inf, t1: float = np.inf) -> float:
        """``(max - min)/2`` of a channel over ``[t0, t1]``."""
        y = self[name][self.window(t0, t1)]
        if y.size == 0:
            raise ValueError(f"t0={t0!r}, t1={t1!r} is not allowed: the window holds no output time "
                             f"(results span [{self.t[0]}, {self.t[-1]}])")
        return float((y.max() - y.min()) / 2)

    @property
    def beams(self) -> list[dict]:
        """Each beam's :data:`BEAM_CHANNELS` (``tip_ux``, ``tip_uy``, ``tip_rate``), and those of
        :data:`SPATIAL_CHANNELS` and :data:`SECTION_CHANNELS` it has, in order (one beam: its
        ``tip_ux``, ``tip_uy``, ``tip_vy``, ...)."""
        n = sum(1 for k in self.channels if k.startswith("tip_ux["))
        extra = tuple(k for k in SPATIAL_CHANNELS + SECTION_CHANNELS if k in self.channels)
        if n == 0:
            return [{"tip_ux": self["tip_ux"], "tip_uy": self["tip_uy"], "tip_rate": self["tip_vy"],
                     **{k: self[k] for k in extra}}]
        return [{name: self[f"{name}[{k + 1}]"] for name in BEAM_CHANNELS + extra} for k in range(n)]

    def to_dict(self) -> dict:
        """The JSON layout of the CLI (``t``, ``tip_ux``, ..., ``energy``, ``beams``, ``basis``,
        ``dofs``, timings); ``beams`` holds each beam's :data:`BEAM_CHANNELS` in order."""
        c = {k: np.asarray(v).tolist() for k, v in self.channels.items()}
        energy = {"kinetic": c["kinetic"], "strain": c["strain"], "work": c["work"]}
        energy.update({k: c[k] for k in OPTIONAL_CHANNELS if k in c})
        out = {"t": self.t.tolist(), "tip_ux": c["tip_ux"], "tip_uy": c["tip_uy"], "tip_vy": c["tip_vy"],
               **{k: c[k] for k in SPATIAL_CHANNELS + SECTION_CHANNELS if k in c},
               "theta": c["theta"], "omega": c["omega"], "torque": c["torque"], "energy": energy,
               "beams": [{k: np.asarray(v).tolist() for k, v in b.items()} for b in self.beams]}
        out.update({k: v for k, v in self.meta.items()})
        return out

    @property
    def columns(self) -> tuple[str, ...]:
        """The scalar channels of the CSV file, in order: :data:`CHANNELS`, then those of
        :data:`OPTIONAL_CHANNELS` it has, then each beam's of several."""
        return CHANNELS + tuple(k for k in self.channels if k not in CHANNELS)

    def save_json(self, path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict()))
        return path

    @property
    def status(self) -> str:
        """``"complete"``, or ``"failed"`` / ``"interrupted"`` for the part of a run kept by an error."""
        return self.meta.get("status", "complete")

    def marked(self, status: str, error: str) -> "SimulationResult":
        """A copy whose ``meta`` says it is partial: ``status`` and the ``error`` that ended it."""
        return dataclasses.replace(self, meta={**self.meta, "status": status, "error": error})

    def save_npz(self, path) -> Path:
        """Everything as ``.npz`` at exactly ``path`` (no suffix added)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("wb") as fh:
            extra = {} if self.qdd is None else {"qdd": self.qdd}
            np.savez(fh, t=self.t, q=self.q, qd=self.qd, meta=json.dumps(self.meta), **extra, **self.channels)
        return path

    def save_csv(self, path) -> Path:
        """The scalar channels, one row a time; a partial result starts with a ``# status`` line."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            if self.status != "complete":
                fh.write(f"# status: {self.status}: {self.meta.get('error', '')}".replace("\n", " ") + "\n")
            w = csv.writer(fh)
            columns = self.columns
            w.writerow(("t",) + columns)
            for i, ti in enumerate(self.t):
                w.writerow([repr(float(ti))] + [repr(float(self.channels[k][i])) for k in columns])
        return path

    @classmethod
    def load_npz(cls, path) -> "SimulationResult":
        with open(path, "rb") as fh:
            data = dict(np.load(fh))
        channels = {k: data[k] for k in CHANNELS}
        channels.update({k: v for k, v in data.items() if k not in channels and k not in ("t", "q", "qd", "qdd", "meta")})
        return cls(t=data["t"], q=data["q"], qd=data["qd"], qdd=data.get("qdd"), channels=channels,
                   meta=json.loads(str(data["meta"])))

    def plot_tip(self, path=None, ax=None, label: str | None = None):
        """Tip response (``u_x``, ``u_y``, ``du_y/dt`` and hub angle) on four panels (3-D: and ``u_z``
        beside ``u_y``, and the twist with the section's frame); saved if ``path``."""
        from .plotting import PANELS, tip_figure
        panels = PANELS[:2] + tuple(k for k in ("tip_uz", "tip_phi") if k in self.channels) + PANELS[2:]
        title = None if self.status == "complete" else f"{self.status}: {self.meta.get('error', '')}"[:120]
        label = label or self.meta.get("label", self.meta.get("basis", ""))
        beams = self.beams
        if len(beams) == 1:
            return tip_figure([self], [label], path, panels, title=title)
        mounts = self.meta.get("mounts") or [{}] * len(beams)
        labels = [f"beam {k + 1}" + (f" ({m['basis']} {m['coupling']})" if m else "") for k, m in enumerate(mounts)]
        return tip_figure([_BeamView(self, b) for b in beams], labels, path, panels, title=title)

    def animate(self, path, structure=None, fps: int = 20, frames: int = 200):
        """An animation of the moving structure (GIF or MP4; 3-D for a 3-D model): see
        :func:`symbeam.simulation.animation.animate`."""
        from .animation import animate
        return animate(self, path, structure, fps, frames)

    def __repr__(self) -> str:
        return (f"<SimulationResult {self.meta.get('basis')} {len(self.t)} points "
                f"t=[{self.t[0]:g}, {self.t[-1]:g}] s>")


class _BeamView:
    """One beam of a result as a result of its own for :func:`~symbeam.simulation.plotting.tip_figure`."""

    def __init__(self, res: SimulationResult, channels: dict):
        self.t, self.window, self.res = res.t, res.window, res
        self.own = {"tip_ux": channels["tip_ux"], "tip_uy": channels["tip_uy"], "tip_vy": channels["tip_rate"],
                    **{k: channels[k] for k in SPATIAL_CHANNELS + SECTION_CHANNELS if k in channels}}

    def __getitem__(self, name: str) -> np.ndarray:
        return self.own[name] if name in self.own else self.res[name]
