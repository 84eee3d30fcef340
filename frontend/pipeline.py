"""The skeleton both engines run (ALGORITHM.md 2), engine-neutral: the solution type, the
phases with their times and progress reports, and the words of a verdict.

    normalise -> classify -> choose_method (frontend/methods.py)
      trivial | fast path (reach, Buchi: the (state, support) product, 8.2 / 8.4)
              | general (coBuchi reduction, G-hat, W_safe and Z*, 3 -> 5 -> 6 -> 7)
      -> verdict (the initial observation in Z*) -> controller -> Solution

``explicit/solver.py`` and ``symbolic/solver.py`` implement the steps on bitmasks and on
BDDs; both return :class:`Solution` with the same keys in ``stats``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from .ir import Controller

Progress = Callable[[str, dict[str, Any]], None]
"""Called with the name of each phase as it starts and the statistics known so far."""


@dataclass(frozen=True, kw_only=True)
class Solution:
    """Verdict, witness and measurements of one run of either engine.

    ``stats`` holds the sizes: ``states`` |S|, ``reduced_states`` |Q| as the seed counts it,
    ``supports`` reachable belief supports, ``max_support`` the largest, ``product_states``
    the states (q, Y, R) of G-hat (or (s, Y) of the support product on a fast path),
    ``product_observations``, ``controller_nodes``; the BDD engine adds ``layout``,
    ``bdd_backend``, ``bdd_vars``, ``bdd_peak_nodes``, ``bdd_final_nodes`` and
    ``iterations``.  ``times`` are the seconds per phase.

    The explicit engine keeps ``product`` and ``region``, the belief-observation POMDP and
    its winning region Z*, from which shields are read; the antichain layout gives a YES with
    its ``certificate`` for ``model`` (the normalised POMDP on BDDs it was computed on).
    """

    verdict: bool
    controller: Controller | None
    method: str
    reason: str
    stats: dict[str, Any] = field(default_factory=dict)
    times: dict[str, float] = field(default_factory=dict)
    product: Any = None
    region: Any = None
    certificate: Any = None
    model: Any = None


@dataclass
class Run:
    """Sizes and phase times of one run; ``progress(phase, stats)`` hears of each phase."""

    progress: Progress | None = None
    stats: dict[str, Any] = field(default_factory=dict)
    times: dict[str, float] = field(default_factory=dict)

    def reported(self) -> dict[str, Any]:
        """The statistics a progress report carries (an engine adds its live counts)."""
        return self.stats

    @contextmanager
    def phase(self, name: str) -> Iterator[None]:
        """Time the phase ``name`` (added to earlier runs of it), announcing it first."""
        if self.progress is not None:
            self.progress(name, self.reported())
        start = time.perf_counter()
        yield
        self.times[name] = self.times.get(name, 0.0) + time.perf_counter() - start


def witness(run: Run, winning: bool, extract: bool,
            build: Callable[[], Controller]) -> Controller | None:
    """The controller of a YES, built by ``build`` in its own phase when ``extract`` asks
    for it, its size counted as ``controller_nodes``; None on NO."""
    if not (winning and extract):
        return None
    with run.phase("controller"):
        controller = build()
    run.stats["controller_nodes"] = controller.num_nodes
    return controller


def general_reason(winning: bool) -> str:
    """Why the general pipeline answered as it did."""
    return ("the initial belief is in the winning region" if winning else
            "the initial belief is not in the winning region of the belief-observation "
            "product")


def fast_reason(method: str, winning: bool) -> str:
    """Why a fast path ("reach" or "buchi") answered as it did."""
    goal = "reached" if method == "reach" else "visited infinitely often"
    return (f"priority-0 states are {goal} almost surely from the initial belief" if winning
            else f"no controller makes sure the priority-0 states are {goal}")
