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
        ``angular_momentum`` (kg m^2/s, about the hub axis).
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

    def to_dict(self) -> dict:
        """The JSON layout of the CLI (``t``, ``tip_ux``, ..., ``energy``, ``basis``, ``dofs``, timings)."""
        c = {k: np.asarray(v).tolist() for k, v in self.channels.items()}
        out = {"t": self.t.tolist(), "tip_ux": c["tip_ux"], "tip_uy": c["tip_uy"], "tip_vy": c["tip_vy"],
               "theta": c["theta"], "omega": c["omega"], "torque": c["torque"],
               "energy": {"kinetic": c["kinetic"], "strain": c["strain"], "work": c["work"]}}
        out.update({k: v for k, v in self.meta.items()})
        return out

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
            w.writerow(("t",) + CHANNELS)
            for i, ti in enumerate(self.t):
                w.writerow([repr(float(ti))] + [repr(float(self.channels[k][i])) for k in CHANNELS])
        return path

    @classmethod
    def load_npz(cls, path) -> "SimulationResult":
        with open(path, "rb") as fh:
            data = dict(np.load(fh))
        return cls(t=data["t"], q=data["q"], qd=data["qd"], qdd=data.get("qdd"),
                   channels={k: data[k] for k in CHANNELS}, meta=json.loads(str(data["meta"])))

    def plot_tip(self, path=None, ax=None, label: str | None = None):
        """Tip response (``u_x``, ``u_y``, ``du_y/dt`` and hub angle) on four panels; saved if ``path``."""
        from .plotting import tip_figure
        title = None if self.status == "complete" else f"{self.status}: {self.meta.get('error', '')}"[:120]
        return tip_figure([self], [label or self.meta.get("label", self.meta.get("basis", ""))], path,
                          title=title)

    def __repr__(self) -> str:
        return (f"<SimulationResult {self.meta.get('basis')} {len(self.t)} points "
                f"t=[{self.t[0]:g}, {self.t[-1]:g}] s>")
