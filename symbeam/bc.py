"""End conditions of a beam and the check that a pair of them is well posed."""

from __future__ import annotations

import enum

import numpy as np

from .errors import bad_value


class End(str, enum.Enum):
    """Boundary condition at one end of the beam (the guide's model page, statics).

    Examples
    --------
    >>> End("clamped").fixes_slope, End.SIMPLY.fixes_slope
    (True, False)
    """

    CLAMPED = "clamped"      # v = 0, v' = 0
    SIMPLY = "simply"        # v = 0, M = 0
    SLIDING = "sliding"      # v' = 0, Q = 0
    FREE = "free"            # M = 0, Q = 0

    @property
    def fixes_deflection(self) -> bool:
        return self in (End.CLAMPED, End.SIMPLY)

    @property
    def fixes_slope(self) -> bool:
        return self in (End.CLAMPED, End.SLIDING)


_ALIASES = {"pinned": End.SIMPLY, "simply-supported": End.SIMPLY, "simple": End.SIMPLY}

#: Named pairs (x = 0, x = L) used on the command line and in the paper.
NAMED_PAIRS = {
    "cantilever": (End.CLAMPED, End.FREE),
    "clamped-free": (End.CLAMPED, End.FREE),
    "simply-simply": (End.SIMPLY, End.SIMPLY),
    "pinned-pinned": (End.SIMPLY, End.SIMPLY),
    "clamped-simply": (End.CLAMPED, End.SIMPLY),
    "clamped-pinned": (End.CLAMPED, End.SIMPLY),
    "clamped-clamped": (End.CLAMPED, End.CLAMPED),
}


def parse_end(value, name: str = "end") -> End:
    if isinstance(value, End):
        return value
    key = str(value).lower()
    if key in _ALIASES:
        return _ALIASES[key]
    try:
        return End(key)
    except ValueError:
        allowed = [e.value for e in End] + sorted(_ALIASES)
        raise bad_value(name, value, f"one of {allowed}") from None


def parse_bc(bc) -> tuple[End, End]:
    """Normalise ``bc`` to a well-posed pair ``(End at x=0, End at x=L)``.

    ``bc`` is a name from :data:`NAMED_PAIRS` (``"cantilever"``) or a pair such as
    ``("clamped", "free")``.

    Raises
    ------
    ValueError
        For an unknown name or a pair that leaves a rigid-body motion free
        (free-free, simply-free, sliding-free, sliding-sliding, ...).

    Examples
    --------
    >>> parse_bc("cantilever")
    (<End.CLAMPED: 'clamped'>, <End.FREE: 'free'>)
    >>> parse_bc(("clamped", "pinned"))
    (<End.CLAMPED: 'clamped'>, <End.SIMPLY: 'simply'>)
    >>> parse_bc("free-free")
    Traceback (most recent call last):
    ...
    ValueError: bc='free-free' is not allowed: a pair that fixes rigid translation and rotation ...
    """
    if isinstance(bc, str):
        if bc.lower() in NAMED_PAIRS:
            pair = NAMED_PAIRS[bc.lower()]
        elif "-" in bc:
            left, right = bc.lower().split("-", 1)
            pair = (parse_end(left, "bc"), parse_end(right, "bc"))
        else:
            raise bad_value("bc", bc, f"one of {sorted(NAMED_PAIRS)} or a pair of {[e.value for e in End]}")
    else:
        try:
            left, right = bc
        except (TypeError, ValueError):
            raise bad_value("bc", bc, "a name or a pair (end at x=0, end at x=L)") from None
        pair = (parse_end(left, "bc[0]"), parse_end(right, "bc[1]"))
    check_well_posed(pair)
    return pair


def check_well_posed(pair: tuple[End, End]) -> None:
    """Reject a pair that leaves a rigid motion ``v = c0 + c1 x`` unconstrained."""
    rows = []
    for end, xe in zip(pair, (0.0, 1.0)):
        if end.fixes_deflection:
            rows.append([1.0, xe])
        if end.fixes_slope:
            rows.append([0.0, 1.0])
    if not rows or np.linalg.matrix_rank(np.array(rows)) < 2:
        raise bad_value(
            "bc", f"{pair[0].value}-{pair[1].value}",
            "a pair that fixes rigid translation and rotation (ill-posed: the beam could move "
            "as a rigid body); e.g. clamped-free, simply-simply, clamped-simply, simply-sliding")
