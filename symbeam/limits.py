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
    """Memory the checks allow: ``$SYMBEAM_MEMORY_GIB`` GiB, else 80 % of the physical memory;
    under an address-space limit (``ulimit -v``, ``RLIMIT_AS``) at most 80 % of what is left of it."""
    env = os.environ.get("SYMBEAM_MEMORY_GIB")
    if env:
        try:
            return int(float(env) * 2**30)
        except ValueError:
            raise bad_value("SYMBEAM_MEMORY_GIB", env, "a number of GiB") from None
    try:
        limit = int(0.8 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        limit = 16 * 2**30
    space = address_space_left()
    return limit if space is None else min(limit, int(0.8 * space))


def address_space_left() -> int | None:
    """Bytes the process may still map under its ``RLIMIT_AS`` (its soft limit less its present
    virtual size), or None without a limit."""
    try:
        import resource
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    except (ImportError, OSError, ValueError):
        return None
    if soft == resource.RLIM_INFINITY:
        return None
    try:
        with open("/proc/self/statm") as f:
            used = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        used = 0
    return max(0, soft - used)


def check_memory(name: str, value, estimate: float, hint: str) -> None:
    """Refuse ``name=value`` when ``estimate`` bytes exceed :func:`memory_bytes`."""
    limit = memory_bytes()
    if estimate > limit:
        space = address_space_left()
        why = ("80 % of the address space left under the process's limit, ulimit -v"
               if space is not None and limit == int(0.8 * space) and not os.environ.get("SYMBEAM_MEMORY_GIB")
               else "$SYMBEAM_MEMORY_GIB")
        raise bad_value(name, value, f"a size that fits in memory: about {estimate / 2**30:.3g} GiB needed, "
                                     f"{limit / 2**30:.3g} GiB allowed ({why}); {hint}")


def model_bytes(dofs: int) -> float:
    """Peak memory of deriving and integrating a model of ``dofs`` deformation coordinates
    (measured on NS-PIM and FEM up to 4000 DOFs: ``benchmarks/sizes.py``): the expression
    graphs grow linearly, the dense matrices of the start (mass matrix, stiffness) quadratically."""
    return 2e8 + 4e5 * dofs + 150.0 * dofs**2


def check_amm_modes(modes) -> None:
    """Refuse more than :data:`MAX_AMM_MODES` assumed modes in a model, before the mode shapes
    are tabulated (5000 of them take minutes)."""
    if isinstance(modes, int) and modes > MAX_AMM_MODES:
        raise bad_value("modes", modes, f"at most {MAX_AMM_MODES} global functions (the equations couple every pair "
                                        f"at every point: about {0.0125 * modes**2:.0f} s to derive, more to "
                                        "integrate); for more DOFs use nspim or fem")


def modal_bytes(dofs: int) -> float:
    """Peak memory of a modal analysis of ``dofs`` coordinates: the model's (:func:`model_bytes`)
    and the dense eigenproblem of the first-order form, ``2 dofs`` square in complex numbers with
    LAPACK's workspace (about 250 bytes per ``dofs^2``)."""
    return model_bytes(dofs) + 250.0 * dofs**2
