"""Time budgets inside the BDD engine: a computation that may not pay stops at a deadline.

``--engine auto`` encodes a PRISM program on BDDs only to decide which engine runs; a model
whose symbolic forward fixpoint is deep (a counter to 10^9 takes 10^9 rounds) must not hold
that decision up, so the encoding runs ``within(seconds)`` and every round of
``fixpoints.reachable`` calls :func:`check`.  The antichain solver keeps its own deadline and
raises the same :class:`OverBudget`.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

_DEADLINES: list[float] = []


class OverBudget(Exception):
    """The computation passed its deadline (``args[0]``: the statistics so far)."""


@contextmanager
def within(seconds: float) -> Iterator[None]:
    """Raise :class:`OverBudget` from :func:`check` once ``seconds`` have passed."""
    _DEADLINES.append(time.perf_counter() + seconds)
    try:
        yield
    finally:
        _DEADLINES.pop()


def check(stats: object = None) -> None:
    """:class:`OverBudget` if the innermost budget has run out."""
    if _DEADLINES and time.perf_counter() > _DEADLINES[-1]:
        raise OverBudget(stats if stats is not None else {})
