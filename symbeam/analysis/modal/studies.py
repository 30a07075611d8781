"""The Campbell diagram and the convergence study: modal analyses over a grid of spin rates
(and sizes), run as sweeps (:mod:`symbeam.analysis.sweep`) on any executor."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Sequence

import numpy as np

from ...beam import Beam
from ...model.energies import DEFAULT_COUPLING
from ...bases import make_basis
from ...errors import Interrupted, bad_value
from ...limits import check_memory, modal_bytes
from ..sweep import ModelSpec, SweepResult, grid, model_for, sweep
from .eigen import modal_analysis
from .plots import plot_campbell
from .reference import reference_frequencies


def _campbell_point(spec: ModelSpec, gamma: float, modes: int, gyroscopic: bool) -> dict:
    model = model_for(spec)
    m = modal_analysis(model, gamma=float(gamma), gyroscopic=gyroscopic)
    axial = m.indices("axial")
    return {"omega_bar": m.frequencies(modes).tolist(), "dofs": model.dofs, "raw_dofs": model.basis.raw_dofs,
            "first_axial": float(m.omega_bar[axial[0]]) if len(axial) else None,
            "tip_stretch": m.steady.tip_stretch, "stable": m.stable,
            "damping_ratio": m.damping_ratios(modes).tolist(),
            "families": {k: v.tolist() for k, v in m.families(modes).items()} if model.dims == 3 else None}


@dataclasses.dataclass(frozen=True)
class CampbellDiagram:
    """Frequencies of the first ``k`` bending modes over spin rates.

    Attributes
    ----------
    gamma : ndarray
        Dimensionless spin rates.
    omega_bar : ndarray
        Shape ``(len(gamma), k)``.
    spec : ModelSpec
    dofs, raw_dofs : int
        Deformation coordinates of the model (axial + transverse) and the basis's raw DOFs.
    gyroscopic : bool
    sweep : SweepResult
        Where and how long the points ran.
    damping_ratio : ndarray
        Shape ``(len(gamma), k)``: the damping ratio of each mode (0 without structural damping).
    """

    gamma: np.ndarray
    omega_bar: np.ndarray
    spec: ModelSpec
    dofs: int
    raw_dofs: int
    gyroscopic: bool
    first_axial: np.ndarray
    stable: np.ndarray
    sweep: SweepResult
    errors: tuple = ()      # None, or why the point at that gamma has no frequencies (NaN)
    damping_ratio: np.ndarray | None = None
    #: a 3-D model's: each family's ``omega_bar`` at each gamma, ascending (``"flap"``, ``"lag"``,
    #: ``"axial"``: lists of up to ``k`` values a gamma)
    families: dict | None = None

    @property
    def damped(self) -> bool:
        return self.damping_ratio is not None and bool(np.nanmax(self.damping_ratio, initial=0.0) > 0)

    @property
    def omega_ref(self) -> float:
        return self.spec.beam.omega_ref

    @property
    def Omega(self) -> np.ndarray:
        """Spin rates (rad/s)."""
        return self.gamma * self.omega_ref

    @property
    def omega(self) -> np.ndarray:
        """Frequencies (rad/s)."""
        return self.omega_bar * self.omega_ref

    @property
    def label(self) -> str:
        return f"{self.spec.label()} ({self.dofs} DOFs)"

    def table(self) -> str:
        k = self.omega_bar.shape[1]
        coupling = f", model {self.spec.coupling}"
        head = [f"# Campbell diagram, {self.label}{coupling}, delta = {self.spec.delta:g}, "
                + ("gyroscopic" if self.gyroscopic else "without gyroscopic matrix")
                + f"; omega_bar = omega / {self.omega_ref:.6g} rad/s",
                f"{'gamma':>7} " + " ".join(f"{f'mode {i + 1}':>10}" for i in range(k))]
        rows = [f"{g:7.3f} " + " ".join(f"{w:10.4f}" for w in ws) for g, ws in zip(self.gamma, self.omega_bar)]
        if self.damped:
            head[1] += "   " + " ".join(f"{f'zeta {i + 1}':>10}" for i in range(k))
            rows = [r + "   " + " ".join(f"{z:10.3e}" for z in zs) for r, zs in zip(rows, self.damping_ratio)]
        for family, values in (self.families or {}).items():      # 3-D: each family on its own
            rows.append(f"# {family} family, omega_bar ascending")
            rows += [f"{g:7.3f} " + " ".join(f"{w:10.4f}" for w in ws) for g, ws in zip(self.gamma, values)]
        return "\n".join(head + rows)

    def to_dict(self) -> dict:
        """The CLI's JSON: ``gamma``, ``omega_bar`` (a list of modes per gamma), ``basis``, ``dofs``, ..."""
        return {"gamma": self.gamma.tolist(), "omega_bar": self.omega_bar.tolist(),
                "basis": self.spec.basis, "size": self.spec.size, "dofs": self.dofs, "raw_dofs": self.raw_dofs,
                "delta": self.spec.delta, "gyroscopic": self.gyroscopic, "coupling": self.spec.coupling,
                "omega_ref": self.omega_ref, "stable": self.stable.tolist(),
                "first_axial_omega_bar": [None if np.isnan(v) else float(v) for v in self.first_axial],
                "damping_ratio": None if self.damping_ratio is None else self.damping_ratio.tolist(),
                "sweep": {"executor": self.sweep.executor, "seconds": self.sweep.seconds,
                          "workers": len(self.sweep.workers)},
                "errors": [None if e is None else str(e) for e in self.errors],
                **({"families": self.families} if self.families is not None else {})}

    def save_json(self, path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=1))
        return path

    def plot(self, path=None, reference: bool = False):
        """The diagram as a figure (saved as PNG when ``path`` is given)."""
        return plot_campbell([self], path, reference=reference)


def campbell(spec: ModelSpec, gamma: Sequence[float], modes: int = 3, *, gyroscopic: bool = True,
             executor=None) -> CampbellDiagram:
    """Campbell diagram of the first ``modes`` bending modes over the spin rates ``gamma``.

    Parameters
    ----------
    spec : ModelSpec
        The model (``spec.with_delta(delta)`` for a hub of radius ``delta L``).
    gamma : sequence of float
        Dimensionless spin rates ``Omega / omega_ref``.
    modes : int
        Number of bending modes.
    gyroscopic : bool
        Keep the gyroscopic matrix (default).
    executor : concurrent.futures.Executor, optional
        See :func:`symbeam.analysis.sweep.sweep`; each worker derives the model once.
    """
    if not isinstance(spec, ModelSpec):
        raise bad_value("spec", spec, "a symbeam.analysis.sweep.ModelSpec, e.g. ModelSpec('nspim', 41)")
    if not (isinstance(modes, (int, np.integer)) and not isinstance(modes, bool) and modes >= 1):
        raise bad_value("modes", modes, "an integer >= 1")
    gamma = np.atleast_1d(np.asarray(gamma, dtype=float))
    if gamma.ndim != 1 or gamma.size == 0 or not np.all(np.isfinite(gamma)):
        raise bad_value("gamma", gamma, "a non-empty sequence of finite spin rates")
    basis = make_basis(spec.basis, spec.size, spec.beam.length)        # its size, before any derivation
    dofs = basis.n_axial + basis.n_transverse
    check_memory(f"size of {basis.name}", f"{basis.raw_dofs} raw DOFs ({dofs} coordinates)", modal_bytes(dofs),
                 "use fewer nodes, elements or modes (the modal analysis holds dense matrices)")
    try:     # a failing gamma keeps the others: NaN frequencies there, the reason in .errors
        res = sweep(_campbell_point, grid(gamma=gamma.tolist()), on_error="keep", executor=executor,
                    fixed={"spec": spec, "modes": int(modes), "gyroscopic": bool(gyroscopic)})
    except Interrupted as err:
        err.partial = _diagram(spec, gamma, modes, gyroscopic, err.partial)
        raise
    return _diagram(spec, gamma, modes, gyroscopic, res)


def _diagram(spec, gamma, modes, gyroscopic, res: SweepResult) -> CampbellDiagram:
    if len(res.failed) == len(res.points) and not isinstance(res.errors[0], KeyboardInterrupt):
        res.raise_errors()
    gap = {"omega_bar": [np.nan] * modes, "first_axial": None, "stable": False, "dofs": 0, "raw_dofs": 0,
           "damping_ratio": [np.nan] * modes}
    values = [gap if v is None else v for v in res.values]
    some = next((v for v in values if v is not gap), gap)
    return CampbellDiagram(
        gamma=gamma, omega_bar=np.array([v["omega_bar"] for v in values]), spec=spec, dofs=some["dofs"],
        raw_dofs=some["raw_dofs"], gyroscopic=bool(gyroscopic),
        first_axial=np.array([np.nan if v["first_axial"] is None else v["first_axial"] for v in values]),
        stable=np.array([v["stable"] for v in values]), sweep=res, errors=res.errors,
        damping_ratio=np.array([v["damping_ratio"] for v in values], dtype=float),
        families={k: [(v.get("families") or {}).get(k, []) for v in values] for k in ("flap", "lag", "axial", "torsion")
                  if k != "torsion" or any("torsion" in (v.get("families") or {}) for v in values)}
        if spec.dims == 3 else None)


def _convergence_point(basis: str, size, gamma: float, beam: Beam, coupling: str, modes: int,
                       gyroscopic: bool) -> dict:
    spec = ModelSpec(basis, size, beam, coupling)
    m = modal_analysis(model_for(spec), gamma=float(gamma), gyroscopic=gyroscopic)
    return {"omega_bar": m.frequencies(modes).tolist(), "dofs": model_for(spec).dofs}


@dataclasses.dataclass(frozen=True)
class ConvergenceStudy:
    """Bending frequencies of one basis under refinement, at several spin rates.

    ``omega_bar`` has shape ``(len(sizes), len(gamma), modes)``; ``reference`` (``(len(gamma), modes)``)
    is :func:`reference_frequencies`, the inextensible limit (exact at ``gamma = 0``).
    """

    basis: str
    sizes: tuple
    dofs: tuple
    gamma: np.ndarray
    omega_bar: np.ndarray
    reference: np.ndarray
    sweep: SweepResult

    @property
    def relative_error(self) -> np.ndarray:
        return self.omega_bar / self.reference[None] - 1.0

    def table(self) -> str:
        k = self.omega_bar.shape[2]
        lines = [f"# convergence of {self.basis}: omega_bar and (relative difference to the inextensible reference)",
                 f"{'gamma':>6} {'size':>5} {'dofs':>5} " + " ".join(f"{f'mode {i + 1}':>22}" for i in range(k))]
        for j, g in enumerate(self.gamma):
            for s, d, w, e in zip(self.sizes, self.dofs, self.omega_bar[:, j], self.relative_error[:, j]):
                lines.append(f"{g:6.2f} {s:5d} {d:5d} " + " ".join(f"{a:10.5f} ({b:+9.2e})" for a, b in zip(w, e)))
            lines.append(f"{g:6.2f} {'ref':>5} {'':>5} " + " ".join(f"{a:10.5f} {'':11}" for a in self.reference[j]))
        return "\n".join(lines)


def convergence_study(basis: str, sizes: Sequence[int], gamma: Sequence[float] = (0.0,), modes: int = 3, *,
                      beam: Beam | str = "wu-haug", delta: float | None = None, coupling: str = DEFAULT_COUPLING,
                      gyroscopic: bool = True, executor=None) -> ConvergenceStudy:
    """Frequencies of ``basis`` for every size and spin rate, one sweep over the grid ``size x gamma``."""
    beam = Beam.named(beam) if isinstance(beam, str) else beam
    if delta is not None:
        beam = ModelSpec(basis, int(sizes[0]), beam).with_delta(delta).beam
    sizes = tuple(int(s) for s in sizes)
    gamma = np.atleast_1d(np.asarray(gamma, dtype=float))
    res = sweep(_convergence_point, grid(size=list(sizes), gamma=gamma.tolist()),
                fixed={"basis": basis, "beam": beam, "coupling": coupling, "modes": int(modes),
                       "gyroscopic": bool(gyroscopic)}, executor=executor)
    w = np.array([v["omega_bar"] for v in res.values]).reshape(len(sizes), len(gamma), modes)
    dofs = tuple(res.values[i * len(gamma)]["dofs"] for i in range(len(sizes)))
    ref = np.array([reference_frequencies(g, beam.hub_radius / beam.length, modes) for g in gamma])
    return ConvergenceStudy(basis=basis, sizes=sizes, dofs=dofs, gamma=gamma, omega_bar=w, reference=ref, sweep=res)
