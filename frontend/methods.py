"""Which pipeline answers a parity objective (ALGORITHM.md sections 3 and 8), for both engines.

Given the normalised priorities p and their class (:class:`frontend.priorities.PriorityClass`):

* all even / all odd: "trivial" (every controller wins / loses);
* p(S) = {0, 1}: the fast paths of section 8, "reach" when T = p^-1(0) is closed under every
  action (almost-sure reachability of T), "buchi" otherwise (T infinitely often);
* anything else: "general" (coBüchi reduction, guesses, fixpoints).

``--method auto`` takes the applicable fast path, ``general`` always the full pipeline, and
asking for a fast path that does not apply is an error (:class:`NotApplicable`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from .priorities import PriorityClass

METHODS = ("auto", "general", "reach", "buchi")


class NotApplicable(ValueError):
    """A fast path was requested for an objective it does not cover."""


def choose_method(method: str, kind: PriorityClass, priorities: Iterable[int],
                  fast_path: Callable[[], str | None]) -> str:
    """"trivial", "reach", "buchi" or "general" for ``method`` (one of :data:`METHODS`) on
    priorities of class ``kind``; ``fast_path()`` says which fast path applies ("reach",
    "buchi" or None) and is only called for non-trivial priorities."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    if kind in (PriorityClass.ALL_EVEN, PriorityClass.ALL_ODD):
        if method in ("reach", "buchi"):
            raise NotApplicable(f"{method} fast path needs priorities {{0, 1}}; {kind.value}")
        return "trivial"
    applicable = fast_path()
    if method in ("reach", "buchi") and (applicable is None or
                                        (method == "reach" and applicable != "reach")):
        raise NotApplicable(f"{method} fast path does not apply to priorities "
                            f"{sorted(set(priorities))}" +
                            ("" if applicable is None else " (the priority-0 set is not closed)"))
    return applicable if method == "auto" and applicable else method
