"""The minimum-time slew: the shortest manoeuvre within the torque bound whose vibration energy at
its end, by the given model, stays below a bound.

With the manoeuvre time a variable, the optimiser's reduced model finds its own minimum time
(``objective="time"``: the time a variable of the NLP, the vibration energy a constraint) in one
solve; but the reduction's vibration is not the given model's, and corrections computed at one
time do not hold at another. So that estimate only brackets the search: a bisection on the time
then asks, of each candidate, whether the corrected fixed-time optimum (``objective="vibration"``,
:mod:`~symbeam.control.optimize.solve`) leaves the given model below the bound (its own simulations say,
as they say for every corrected solve), down to :data:`TIME_TOLERANCE`.
"""

from __future__ import annotations

import dataclasses
import math
import sys

from .solution import SlewSolution
from .solve import InfeasibleSlewError, OptimizationError, solve

#: Relative width of the time bracket at which the bisection stops.
TIME_TOLERANCE = 0.01
#: At most this many fixed-time solves in the search.
MAX_PROBES = 12


def minimum_time(p, progress: bool | None = None, **options) -> SlewSolution:
    """The minimum-time slew of ``p`` (a :class:`~symbeam.control.optimize.Slew` with
    ``objective="time"``); ``options`` go to :func:`~symbeam.control.optimize.solve.solve`. The solution's
    ``stats["probes"]`` lists every time tried (``T_f``, the given model's vibration energy,
    whether it is within the bound)."""
    estimate = solve(dataclasses.replace(p, corrections=0), progress=progress, **options)
    if p.reduction is None or p.corrections == 0:
        return estimate
    bound = p.vibration_bound()
    lo_limit, hi_limit = p.time_bounds()
    probes, found = [], {}

    def feasible(T: float) -> bool:
        q = dataclasses.replace(p, objective="vibration", T_f=T)
        try:
            sol = solve(q, progress=False, **options)
            energy = sol.stats["model_vibration_energy"] if "model_vibration_energy" in sol.stats else math.inf
        except (InfeasibleSlewError, OptimizationError):
            sol, energy = None, math.inf
        ok = energy <= bound
        probes.append({"T_f": T, "model_vibration_energy": energy, "within_bound": ok})
        if ok:
            found[T] = sol
        if progress is not False:
            print(f"optimise: minimum time: T_f = {T:.6g} s leaves {energy:.3e} J "
                  f"({'within' if ok else 'above'} the bound {bound:.3e} J)", file=sys.stderr, flush=True)
        return ok

    lo, hi = lo_limit, estimate.T_f
    while not feasible(hi):                  # the reduction's estimate too short for the model
        lo, hi = hi, min(hi * 1.25, hi_limit)
        if len(probes) >= MAX_PROBES or lo >= hi_limit:
            raise InfeasibleSlewError(
                f"no manoeuvre time up to {hi:.6g} s leaves the model's vibration energy below {bound:.3g} J "
                f"within tau_max = {p.tau_max:g} N m: {p.describe()}; allow a larger max_vibration or tau_max")
    if lo == lo_limit:                       # the estimate works: how much shorter can it be?
        lo = max(lo_limit, 0.9 * hi)
        if feasible(lo):
            lo, hi = lo_limit, lo
    while hi - lo > TIME_TOLERANCE * hi and len(probes) < MAX_PROBES:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    best = found[hi]
    stats = dict(best.stats, probes=probes, estimate_T_f=estimate.T_f, vibration_bound=bound)
    return dataclasses.replace(best, stats=stats)
