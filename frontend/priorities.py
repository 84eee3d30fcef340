"""What a priority function means before any engine runs (ALGORITHM.md 3.1): normalisation,
the trivial and coBuchi classes, and the size of the coBuchi reduction.  Engine-neutral:
both engines and the application read it.
"""

from __future__ import annotations

from enum import Enum


class PriorityClass(Enum):
    """What the normalised priority set says before any search (ALGORITHM.md 3.1)."""

    ALL_EVEN = "all priorities even: every play wins"
    ALL_ODD = "all priorities odd: every play loses"
    COBUCHI = "priorities in {1, 2}: already coBuchi"
    PARITY = "general parity: reduced to coBuchi"


def normalise(priorities: tuple[int, ...]) -> tuple[int, ...]:
    """p - 2*floor(min p / 2): same parity objective, minimum priority 0 or 1."""
    shift = 2 * (min(priorities) // 2)
    return tuple(p - shift for p in priorities)


def classify(priorities: tuple[int, ...]) -> PriorityClass:
    """The trivial cases and the coBuchi case of ALGORITHM.md 3.1 (on normalised priorities)."""
    present = set(priorities)
    if all(p % 2 == 0 for p in present):
        return PriorityClass.ALL_EVEN
    if all(p % 2 == 1 for p in present):
        return PriorityClass.ALL_ODD
    if present <= {1, 2}:
        return PriorityClass.COBUCHI
    return PriorityClass.PARITY


def reduced_size(priorities: tuple[int, ...]) -> int:
    """|Q| as the seed's table counts it: n if p ranges in {1, 2}, else (d+1)*n + 1.

    Here 2d is the largest even number <= max p (after normalisation); TOP is counted even when
    no state has priority 0 (ALGORITHM.md 3.4).
    """
    return reduced_count(frozenset(priorities), len(priorities))


def reduced_count(present: frozenset[int], n: int) -> int:
    """:func:`reduced_size` of n states whose priorities are the set ``present``."""
    normal = normalise(tuple(sorted(present)))
    if set(normal) <= {1, 2}:
        return n
    return (max(normal) // 2 + 1) * n + 1
