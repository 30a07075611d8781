"""Sizes symbeam refuses up front, each with the estimate that says why.

The limits are checked where a size enters (a basis, an output grid, a sweep), before any
work: a run that cannot fit in memory, or would take hours to derive, fails at once with a
message naming the argument, the estimate and what to try.
"""

from __future__ import annotations

import os

from .errors import bad_value

#: Most output times of one simulation (``t_end / dt + 1``).
MAX_OUTPUT_TIMES = 2_000_000
#: Most points of one sweep or Campbell diagram.
MAX_SWEEP_POINTS = 10_000
#: Most assumed modes: each mode is a global function, so the equations have ``modes^2`` terms
#: at every quadrature point and their derivation grows like ``modes^3`` (20 modes: 5 s, 40: about 40 s).
MAX_AMM_MODES = 40


def memory_bytes() -> int:
    """Memory the checks allow: ``$SYMBEAM_MEMORY_GIB`` GiB, else 80 % of the physical memory."""
    env = os.environ.get("SYMBEAM_MEMORY_GIB")
    if env:
        try:
            return int(float(env) * 2**30)
        except ValueError:
            raise bad_value("SYMBEAM_MEMORY_GIB", env, "a number of GiB") from None
    try:
        return int(0.8 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 16 * 2**30


def check_memory(name: str, value, estimate: float, hint: str) -> None:
    """Refuse ``name=value`` when ``estimate`` bytes exceed :func:`memory_bytes`."""
    limit = memory_bytes()
    if estimate > limit:
        raise bad_value(name, value, f"a size that fits in memory: about {estimate / 2**30:.3g} GiB needed, "
                                     f"{limit / 2**30:.3g} GiB allowed ($SYMBEAM_MEMORY_GIB); {hint}")


def model_bytes(dofs: int) -> float:
    """Peak memory of deriving and integrating a model of ``dofs`` deformation coordinates
    (measured on NS-PIM and FEM up to 4000 DOFs: ``benchmarks/sizes.py``): the expression
    graphs grow linearly, the dense matrices of the start (mass matrix, stiffness) quadratically."""
    return 2e8 + 4e5 * dofs + 150.0 * dofs**2
