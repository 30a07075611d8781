"""Run one case with several discretisations and tabulate them as the paper's Tables 4-5."""

from __future__ import annotations

import dataclasses
import time

from .cases import Case
from ..model.energies import PAPER_COUPLING
from ..errors import SimulationError
from ..simulation.result import SimulationResult

#: The paper's comparison: AMM 3..7 modes, FEM 10 elements, NS-PIM 21 nodes.
PAPER_METHODS = tuple([("amm", m) for m in range(3, 8)] + [("fem", 10), ("nspim", 21)])


@dataclasses.dataclass(frozen=True)
class MethodRun:
    """One discretisation's run: its result (partial if it failed) and timings."""

    basis: str
    size: int
    dofs: int
    derive_s: float
    simulate_s: float
    result: SimulationResult | None
    error: str | None = None

    @property
    def label(self) -> str:
        unit = {"amm": "modes", "fem": "elements", "nspim": "nodes"}.get(self.basis, "")
        return f"{ {'amm': 'AMM', 'fem': 'FEM', 'nspim': 'NS-PIM'}.get(self.basis, self.basis)} {self.size} {unit}"


def run_methods(case: Case, methods=PAPER_METHODS, coupling: str = PAPER_COUPLING, progress: bool | None = False,
                **kwargs) -> list[MethodRun]:
    """Derive and simulate ``case`` for every ``(basis, size)``; failures are kept, not raised."""
    runs = []
    for basis, size in methods:
        start = time.perf_counter()
        model = case.model(basis, size, coupling)
        derive_s = time.perf_counter() - start
        start = time.perf_counter()
        try:
            res, err = case.run(model, progress=progress, label=f"{basis} {size}", **kwargs), None
        except SimulationError as e:
            res, err = e.partial, f"integration failed at t = {e.t_fail:.3f} s ({e.reason})"
        runs.append(MethodRun(basis, size, model.dofs, derive_s, time.perf_counter() - start, res, err))
    return runs


def amplitude_table(runs: list[MethodRun], window: tuple[float, float], reference=("fem", 10),
                    timing_base=("amm", 3)) -> list[dict]:
    """Rows of Tables 4-5: DOFs, times relative to ``timing_base``, amplitude and its error vs ``reference``."""
    by_key = {(r.basis, r.size): r for r in runs}
    ok = lambda r: r is not None and r.error is None
    ref, base = by_key.get(reference), by_key.get(timing_base)
    ref_amp = ref.result.amplitude("tip_uy", *window) if ok(ref) else None
    rows = []
    for r in runs:
        amp = r.result.amplitude("tip_uy", *window) if ok(r) else None
        rows.append({
            "method": r.label, "basis": r.basis, "size": r.size, "dofs": r.dofs,
            "derive_s": r.derive_s, "simulate_s": r.simulate_s,
            "relative_time": r.simulate_s / base.simulate_s if base else None,
            "amplitude": amp,
            "relative_error": abs(amp - ref_amp) / ref_amp if amp is not None and ref_amp else None,
            "error": r.error})
    return rows


def format_table(rows: list[dict], title: str) -> str:
    """The rows as an aligned text table."""
    head = f"{'method':<18}{'DOFs':>6}{'derive s':>10}{'simulate s':>12}{'rel. time':>11}" \
           f"{'amplitude m':>14}{'rel. error':>12}"
    lines = [title, head, "-" * len(head)]
    fmt = lambda v, f, unit="": format(v, f) + unit if v is not None else "-"
    for r in rows:
        percent = None if r["relative_error"] is None else 100 * r["relative_error"]
        lines.append(f"{r['method']:<18}{r['dofs']:>6}{r['derive_s']:>10.3f}{r['simulate_s']:>12.3f}"
                     f"{fmt(r['relative_time'], '.2f'):>11}{fmt(r['amplitude'], '.4e'):>14}"
                     f"{fmt(percent, '.2f', ' %'):>12}")
        if r["error"]:
            lines.append(f"{'':<18}  failed: {r['error']}")
    return "\n".join(lines)
