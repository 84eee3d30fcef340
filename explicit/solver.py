"""The explicit pipeline (ALGORITHM.md 2): normalise, reduce, product, fixpoints, controller,
the steps of ``frontend/pipeline.py`` on bitmasks.

``solve(G)`` decides whether G has a finite-memory controller that wins its parity objective
almost surely, and returns a witness controller when it has one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from almostsure.frontend.ir import Controller, ExplicitPomdp

from .cobuchi import cobuchi_as_is, parity_to_cobuchi, to_mask_pomdp
from almostsure.frontend.priorities import PriorityClass, classify, normalise, reduced_size
from .controller import guess_controller, support_controller, uniform_controller
from .fixpoints import Region, almost_sure_reach, safe_region
from .masks import MaskPomdp, mask_of
from almostsure.frontend.methods import choose_method
from almostsure.frontend.pipeline import (Progress, Run, Solution, fast_reason, general_reason,
                                          witness)
from .product import BeliefObservationPomdp, guess_product, support_product


@dataclass
class _Run(Run):
    """A run of the explicit engine; ``max_states`` bounds the supports and the product
    (None: no bound)."""

    max_states: int | None = None

    def round(self, number: int, inside: int) -> None:
        """An outer fixpoint round starts with ``inside`` candidate observations."""
        if self.progress is not None:
            self.progress("fixpoints", dict(self.stats, outer_round=number, candidates=inside))


def _supports_stats(supports: list[int]) -> dict[str, int]:
    return {"supports": len(supports), "max_support": max(s.bit_count() for s in supports)}


def fast_path(g: ExplicitPomdp, priorities: tuple[int, ...]) -> str | None:
    """'reach' when priorities are {0, 1} and T = p^-1(0) is closed, 'buchi' for other {0, 1}."""
    if set(priorities) != {0, 1}:
        return None
    target = {s for s, p in enumerate(priorities) if p == 0}
    closed = all(row <= target for s in target for row in g.successors[s])
    return "reach" if closed else "buchi"


def solve(g: ExplicitPomdp, method: str = "auto", extract: bool = True,
          progress: Progress | None = None, max_states: int | None = None) -> Solution:
    """Almost-sure parity under finite memory.

    method "general" always runs the full pipeline (3 -> 5 -> 6 -> 7); "reach" and "buchi"
    run the fast paths of ALGORITHM.md 8.2 / 8.4 on the (state, support) product and raise
    :class:`NotApplicable` when the objective is not of that kind; "auto" takes the fast path
    that applies, if any.  With ``extract=False`` no controller is built.  ``progress`` is
    called with the name of each phase as it starts and the sizes known so far.  More than
    ``max_states`` belief supports or product states stop the run
    (:class:`frontend.limits.StateLimitReached`).
    """
    run = _Run(progress, max_states=max_states)
    priorities = normalise(g.priority)
    run.stats.update(states=g.num_states, reduced_states=reduced_size(g.priority))
    kind = classify(priorities)
    chosen = choose_method(method, kind, priorities, lambda: fast_path(g, priorities))
    if chosen == "trivial":
        winning = kind is PriorityClass.ALL_EVEN
        with run.phase("supports"):
            run.stats.update(_supports_stats(to_mask_pomdp(g).reachable_supports(
                run.max_states)))
        run.stats.update(product_states=0, product_observations=0)
        controller = uniform_controller(g) if winning and extract else None
        return Solution(verdict=winning, controller=controller, method="trivial",
                        reason=kind.value, stats=run.stats, times=run.times)
    if chosen in ("reach", "buchi"):
        return _solve_fast(g, priorities, chosen, extract, run)
    return _solve_general(g, priorities, kind, extract, run)


def _verdict(g: ExplicitPomdp, gh: BeliefObservationPomdp, region: Region,
             extractor: Callable[[ExplicitPomdp, BeliefObservationPomdp, Region], Controller],
             extract: bool, run: _Run) -> tuple[bool, Controller | None]:
    """Winning iff the initial observation is in Z*; then extract the controller if asked."""
    run.stats.update(region.stats)
    winning = region.inside[gh.initial]
    return winning, witness(run, winning, extract, lambda: extractor(g, gh, region))


def _solve_general(g: ExplicitPomdp, priorities: tuple[int, ...], kind: PriorityClass,
                   extract: bool, run: _Run) -> Solution:
    with run.phase("reduce"):
        h = (cobuchi_as_is(g, priorities) if kind is PriorityClass.COBUCHI
             else parity_to_cobuchi(g, priorities))
    with run.phase("supports"):
        run.stats.update(_supports_stats(h.pomdp.reachable_supports(run.max_states)))
    with run.phase("product"):
        gh = guess_product(h, run.max_states)
    run.stats.update(product_states=gh.count_states("act"), product_observations=gh.num_obs)
    with run.phase("fixpoints"):
        safe = safe_region(gh)
        region = almost_sure_reach(gh, within=safe, on_round=run.round)
    run.stats.update(safe.stats)
    winning, controller = _verdict(g, gh, region, guess_controller, extract, run)
    return Solution(verdict=winning, controller=controller, method="general",
                    reason=general_reason(winning), stats=run.stats, times=run.times,
                    product=gh, region=region)


def _solve_fast(g: ExplicitPomdp, priorities: tuple[int, ...], method: str, extract: bool,
                run: _Run) -> Solution:
    with run.phase("product"):
        base: MaskPomdp = to_mask_pomdp(g)
        target = mask_of(s for s, p in enumerate(priorities) if p == 0)
        gh = support_product(base, target, run.max_states)
    run.stats.update(_supports_stats([key.support for key in gh.keys]))
    run.stats.update(product_states=gh.count_states("support"), product_observations=gh.num_obs)
    with run.phase("fixpoints"):
        region = almost_sure_reach(gh, buchi=(method == "buchi"), on_round=run.round)
    winning, controller = _verdict(g, gh, region, support_controller, extract, run)
    return Solution(verdict=winning, controller=controller, method=method,
                    reason=fast_reason(method, winning), stats=run.stats, times=run.times,
                    product=gh, region=region)
