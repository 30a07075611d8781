"""Shape bases: one interface (:class:`ShapeBasis`), one module a basis.

A user basis subclasses :class:`ShapeBasis` and is passed around as an instance;
:func:`register_basis` makes it available by name too (CLI, cases, sweeps).
"""

from __future__ import annotations

from ..errors import bad_value
from ..limits import check_amm_modes
from .amm import AssumedModes
from .base import ShapeBasis
from .fem import HermiteFEM
from .nspim import NSPIM
from .projected import ProjectedBasis  # noqa: F401  (a reduction of another basis; not registered)

#: The registry of :func:`make_basis`: name -> basis class, filled by :func:`register_basis`.
#:
#: >>> sorted(BASES)
#: ['amm', 'fem', 'nspim']
BASES: dict[str, type[ShapeBasis]] = {}


def register_basis(cls: type[ShapeBasis]) -> type[ShapeBasis]:
    """Class decorator: make a basis available to :func:`make_basis` under ``cls.name``.

    Examples
    --------
    >>> @register_basis
    ... class FineNSPIM(NSPIM):                       # NS-PIM with twice the nodes asked for
    ...     name = "nspim-fine"
    ...     def __init__(self, nodes, length=None, bc=("clamped", "free")):
    ...         super().__init__(2 * nodes - 1, length, bc)
    >>> make_basis("nspim-fine", 11, 8.0).raw_dofs
    21
    >>> del BASES["nspim-fine"]                       # (leave the registry as it was)
    """
    BASES[cls.name] = cls
    return cls


for _cls in (NSPIM, HermiteFEM, AssumedModes):
    register_basis(_cls)


def make_basis(name: str, size, length: float, bc="cantilever") -> ShapeBasis:
    """Build a registered basis by name.

    Parameters
    ----------
    name : str
        ``"nspim"`` (``size`` = nodes or node coordinates), ``"fem"`` (elements or node
        coordinates), ``"amm"`` (modes), or a name given to :func:`register_basis`.
    size : int or array_like
    length : float
    bc : str or pair

    Examples
    --------
    >>> make_basis("fem", 10, length=8.0)
    <HermiteFEM fem: 22 raw DOFs, 20 transverse + 10 axial coordinates, bc clamped-free>
    >>> make_basis("spline", 10, length=8.0)
    Traceback (most recent call last):
    ...
    ValueError: basis='spline' is not allowed: one of ['amm', 'fem', 'nspim']
    """
    try:
        cls = BASES[name]
    except KeyError:
        raise bad_value("basis", name, f"one of {sorted(BASES)}") from None
    return cls(size, length=length, bc=bc)


def size_from_dofs(name: str, dofs: int) -> int:
    """The basis size that gives ``dofs`` raw transverse DOFs (22 -> 22 nodes, 10 elements, 22 modes).

    Examples
    --------
    >>> size_from_dofs("nspim", 22), size_from_dofs("fem", 22)
    (22, 10)
    """
    if not (isinstance(dofs, int) and dofs >= 1):
        raise bad_value("dofs", dofs, "an integer >= 1")
    if name == "fem":
        if dofs % 2 or dofs < 4:
            raise bad_value("dofs", dofs, "an even number >= 4 for fem (2 DOFs a node)")
        return dofs // 2 - 1
    return dofs


__all__ = ["ShapeBasis", "NSPIM", "HermiteFEM", "AssumedModes", "BASES", "register_basis",
           "make_basis", "size_from_dofs"]


def model_basis(name: str, size, length: float, bc="cantilever"):
    """``make_basis(name, size, length, bc)`` for a model, its size checked first (an assumed-modes
    basis past :data:`~symbeam.limits.MAX_AMM_MODES`)."""
    if name == "amm":
        check_amm_modes(size)
    return make_basis(name, size, length, bc)
