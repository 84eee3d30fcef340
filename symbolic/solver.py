"""The BDD pipeline: ``solve_symbolic(G, layout) -> Solution``.

The same stages as ``explicit/solver.py`` (ALGORITHM.md 2): compile G, normalise, reduce to
coBuchi, build the belief supports in the chosen layout and G-hat over them, solve W_safe
and Z*, and extract the controller; or, on the fast paths of ALGORITHM.md 8.2 / 8.4, the
(state, support) product with Reach or Buchi.  Verdicts, controllers and sizes are those of
the explicit engine.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from almostsure.frontend.priorities import PriorityClass, classify, reduced_count
from almostsure.frontend.methods import NotApplicable, choose_method
from almostsure.frontend.ir import Controller, ExplicitPomdp
from almostsure.frontend.pipeline import (Progress, Run, Solution, fast_reason, general_reason,
                                          witness)

from . import backend, belief, ops
from .backend import Bdd
from .belief import BeliefPomdp, guess_product, support_product
from .cobuchi import cobuchi_as_is, normalised, parity_to_cobuchi
from .compile import SymbolicPomdp, compile_explicit
from .controller import extract, uniform_controller
from .fixpoints import Winning, almost_sure_buchi, almost_sure_reach, safe_region
from .layouts import LAYOUTS, LISTED_LIMIT, LISTED_STATES
from .ops import reachable
from .supports import layout as build_layout
from .antichain import solve_antichain, winning_support
from .budget import OverBudget
from .certificate import Certificate
from .support_controller import count_supports, listed_controller

@dataclass
class _Run(Run):
    """A run of the BDD engine: progress reports carry the live nodes of ``bdd``; every
    fixpoint's rounds are kept by name in ``iterations``."""

    bdd: Any = None
    iterations: dict[str, int] = field(default_factory=dict)

    def reported(self) -> dict[str, Any]:
        return dict(self.stats, bdd_nodes=len(self.bdd))

    def solution(self, m: SymbolicPomdp, verdict: bool, controller: Controller | None,
                 method: str, reason: str, certificate: Certificate | None = None
                 ) -> Solution:
        info = backend.stats(m.enc.bdd)
        self.stats.update(bdd_backend=info["backend"], bdd_vars=info["vars"],
                          bdd_peak_nodes=info["peak_live_nodes"],
                          bdd_final_nodes=info["live_nodes"], iterations=self.iterations)
        return Solution(verdict=verdict, controller=controller, method=method, reason=reason,
                        stats=self.stats, times=self.times, certificate=certificate,
                        model=m if certificate is not None else None)


def fast_path(m: SymbolicPomdp) -> str | None:
    """'reach' when priorities are {0, 1} and T = p^-1(0) is closed under every action
    (T /\\ T(s, a, s') /\\ ~T' is empty), 'buchi' for other {0, 1}; None otherwise."""
    if set(m.priority) != {0, 1}:
        return None
    target = m.priority[0]
    leaving = target & m.trans & ~ops.rename(target, m.enc.priming(m.state))
    return "reach" if leaving == m.enc.bdd.false else "buchi"


ANTICHAIN_CLASS_STATES, ANTICHAIN_SUPPORTS = 9, 500
"""The antichain layout is chosen for reachability and Buchi objectives when the
observation classes hold at least ANTICHAIN_CLASS_STATES states on average and more than
ANTICHAIN_SUPPORTS belief supports are reachable (measured, symbolic/README.md:
with many small classes, or few supports, listing them is faster)."""

ANTICHAIN_BUDGET_S, ANTICHAIN_BUDGET_PER_STATE_S = 5.0, 0.002
"""Under ``auto``, the antichain layout gives up after max(ANTICHAIN_BUDGET_S,
ANTICHAIN_BUDGET_PER_STATE_S * states) seconds and the supports are listed instead (the
"sequencing and avoiding" rows of Table 1: blocks multiply where few supports are
reachable)."""


def choose_layout(m: SymbolicPomdp, method: str = "auto") -> str:
    """The default layout for ``m``: "hybrid" for objectives that need recurrence guesses;
    on a fast path (reachability, Buchi) "antichain" where the rule of ANTICHAIN_CLASS_STATES
    and ANTICHAIN_SUPPORTS picks it (the supports are counted up to that bound only), and
    "sets" (listing) otherwise."""
    if method == "general" or fast_path(normalised(m)) is None:
        return "hybrid"
    states = m.enc.bdd.count(m.states, nvars=len(m.enc.vars(m.state)))
    pays = antichain_pays(states, len(m.observation), lambda: count_supports(m, ANTICHAIN_SUPPORTS))
    return "antichain" if pays else "sets"


def antichain_budget(m: SymbolicPomdp) -> float:
    """max(ANTICHAIN_BUDGET_S, ANTICHAIN_BUDGET_PER_STATE_S * states) seconds."""
    states = m.enc.bdd.count(m.states, nvars=len(m.enc.vars(m.state)))
    return max(ANTICHAIN_BUDGET_S, ANTICHAIN_BUDGET_PER_STATE_S * states)


def antichain_pays(states: int, classes: int, count_supports: Callable[[], int | None]) -> bool:
    """The rule of ANTICHAIN_CLASS_STATES and ANTICHAIN_SUPPORTS for a model with a fast
    path: large classes on average, and ``count_supports()`` (the reachable supports, None
    when there are more than ANTICHAIN_SUPPORTS) finds many."""
    return states >= ANTICHAIN_CLASS_STATES * classes and count_supports() is None


def solve_symbolic(g: ExplicitPomdp, layout: str = "hybrid", method: str = "auto",
                   extract_controller: bool = True, bdd: str | None = None,
                   reordering: bool = False, progress: Progress | None = None
                   ) -> Solution:
    """Almost-sure parity under finite memory, on BDDs (``bdd`` "cudd" or "autoref",
    ``reordering`` switches CUDD's dynamic reordering on): G compiled, then
    :func:`solve_pomdp`."""
    start = time.perf_counter()
    m = compile_explicit(g, bdd, reordering)
    return solve_pomdp(m, layout, method, extract_controller,
                       {"compile": time.perf_counter() - start}, progress)


def solve_pomdp(m: SymbolicPomdp, layout: str = "hybrid", method: str = "auto",
                extract_controller: bool = True, times: dict[str, float] | None = None,
                progress: Progress | None = None, budget_s: float | None = None
                ) -> Solution:
    """Almost-sure parity under finite memory for a POMDP on BDDs.

    ``layout`` is "auto" (:func:`choose_layout`, with the antichain layout's time budget),
    "hybrid", "full", "sets" or "antichain" (ALGORITHM.md 6.6, symbolic/README.md; "sets"
    and "antichain" cover the (state, support) product of the fast paths only); ``method`` as in
    ``explicit.solver.solve`` ("general" always runs the full pipeline; "reach" and "buchi"
    the fast paths, raising :class:`NotApplicable` where they do not apply).  ``times`` are
    phases already spent (the build), reported with the solver's own; ``progress(phase,
    stats)`` hears of each phase as it starts (with the live BDD nodes);
    with ``budget_s``, the antichain layout raises :class:`OverBudget` after that many
    seconds (under "auto" it lists the supports instead, after :func:`antichain_budget`).
    """
    if layout not in LAYOUTS:
        raise ValueError(f"unknown layout {layout!r}; expected one of {', '.join(LAYOUTS)}")
    budget, fallback = budget_s, False
    if layout == "auto":
        layout = choose_layout(m, method)
        if layout == "antichain":
            budget, fallback = antichain_budget(m), True
    m = replace(m, enc=m.enc.fork())       # this run's layout groups stay its own
    run = _Run(progress, times=dict(times or {}), bdd=m.enc.bdd)
    n = int(m.enc.bdd.count(m.states, nvars=len(m.enc.vars(m.state))))
    run.stats.update(states=n, reduced_states=reduced_count(frozenset(m.priority), n),
                     layout=layout)
    m = normalised(m)
    kind = classify(tuple(m.priority))
    chosen = choose_method(method, kind, m.priority, lambda: fast_path(m))
    if layout == "antichain" and chosen not in ("reach", "buchi", "trivial"):
        raise NotApplicable("the antichain layout solves reachability and Buchi objectives "
                            "(the (state, support) product); this objective needs recurrence "
                            "guesses: use --layout hybrid or full")
    if chosen == "trivial":
        if layout == "antichain":
            run.stats.update(supports=None, max_support=None)
        else:
            with run.phase("supports"):
                supports = build_layout(layout, m, {}, guesses=False)
            run.stats.update(supports=supports.num_supports, max_support=supports.max_support)
        run.stats.update(product_states=0, product_observations=0)
        winning = kind is PriorityClass.ALL_EVEN
        controller = uniform_controller(m) if winning and extract_controller else None
        return run.solution(m, winning, controller, "trivial", kind.value)
    if layout == "antichain":
        try:
            return _solve_antichain(m, chosen, extract_controller, run, budget)
        except OverBudget as over:
            if not fallback:
                raise
            run.stats.update(layout="sets", antichain_given_up=dict(over.args[0],
                                                                    seconds=budget))
    if chosen in ("reach", "buchi"):
        return _solve_fast(m, "sets" if layout == "antichain" else layout, chosen,
                           extract_controller, run)
    if layout == "sets":
        raise NotApplicable("the sets layout solves reachability and Buchi objectives (the "
                            "(state, support) product); this objective needs recurrence "
                            "guesses: use --layout hybrid or full")
    return _solve_general(m, layout, kind, extract_controller, run)


def _product_stats(run: _Run, gh: BeliefPomdp) -> None:
    """Sizes as the explicit engine counts them.  Its G-hat keeps the initial observation
    iota apart from the memory observation ({q0}, F = {}) that this G-hat starts in (the two
    have the same moves): where that observation is reached again, it counts one more."""
    supports = gh.layout
    observations = gh.count(gh.observations, hidden=False)
    if gh.guesses and belief.successors(gh, gh.observations) & gh.initial != gh.layout.enc.bdd.false:
        observations += 1
    run.stats.update(supports=supports.num_supports, max_support=supports.max_support,
                     product_states=gh.count(gh.action_states),
                     product_observations=observations)
    run.iterations.update(supports=supports.rounds, product=gh.rounds)


def _verdict(g: SymbolicPomdp, gh: BeliefPomdp, win: Winning, extract_controller: bool,
             run: _Run) -> tuple[bool, Controller | None]:
    """Winning iff the initial observation is in Z*; then extract the controller if asked."""
    winning = gh.initial & ~win.region == gh.layout.enc.bdd.false
    return winning, witness(run, winning, extract_controller, lambda: extract(g, gh, win))


def _solve_general(m: SymbolicPomdp, layout: str, kind: PriorityClass,
                   extract_controller: bool, run: _Run) -> Solution:
    with run.phase("reduce"):
        h = cobuchi_as_is(m) if kind is PriorityClass.COBUCHI else parity_to_cobuchi(m)
    with run.phase("supports"):
        supports = build_layout(layout, h.pomdp, {"good": h.good}, guesses=True)
    with run.phase("product"):
        gh = guess_product(supports)
    _product_stats(run, gh)
    with run.phase("fixpoints"):
        safe = safe_region(gh)
        win = almost_sure_reach(gh, gh.target, within=safe.region)
    run.iterations.update({f"safe_{k}": v for k, v in safe.stats.items()})
    run.iterations.update({f"reach_{k}": v for k, v in win.stats.items()})
    winning, controller = _verdict(m, gh, win, extract_controller, run)
    reason = general_reason(winning)
    return run.solution(m, winning, controller, "general", reason)


def can_reach(m: SymbolicPomdp, target: Bdd) -> Bdd:
    r"""mu X. T \/ \E a, s'. T(s, a, s') /\ X'(s'): the states with some path into T.

    A support holding a state outside this set loses both Reach(T) and Buchi(T), so the
    fast paths start their outer fixpoint from the supports inside it (for reach-avoid
    objectives that drops the supports meeting the avoid set before the first round)."""
    enc = m.enc
    qvars = enc.vars(m.state, primed=True) | enc.vars(["a"])
    return reachable(target, lambda x: ops.relprod(
        m.trans, ops.rename(x, enc.priming(m.state)), qvars) & m.states)[0]


def _solve_fast(m: SymbolicPomdp, layout: str, method: str,
                extract_controller: bool, run: _Run) -> Solution:
    with run.phase("supports"):
        alive = can_reach(m, m.priority[0])
        supports = build_layout(layout, m, {"target": m.priority[0], "alive": alive},
                                guesses=False)
    with run.phase("product"):
        gh = support_product(supports)
    _product_stats(run, gh)
    with run.phase("fixpoints"):
        within = gh.observations & belief.obs_cover(gh, supports.marked["alive"])
        win = (almost_sure_reach(gh, gh.target, within) if method == "reach"
               else almost_sure_buchi(gh, gh.target, within))
    run.iterations.update({f"{method}_{k}": v for k, v in win.stats.items()})
    winning, controller = _verdict(m, gh, win, extract_controller, run)
    return run.solution(m, winning, controller, method, fast_reason(method, winning))


def _solve_antichain(m: SymbolicPomdp, method: str, extract_controller: bool,
                     run: _Run, budget: float | None = None) -> Solution:
    """The fast path on downward-closed families of supports (symbolic/antichain.py): no
    support is listed; a YES carries its certificate."""
    def progress(stats: dict[str, int]) -> None:
        if run.progress is not None:
            run.progress("fixpoints", dict(run.stats, **stats, bdd_nodes=len(m.enc.bdd)))

    with run.phase("fixpoints"):
        alive = can_reach(m, m.priority[0])
        win = solve_antichain(m, m.priority[0], alive, method == "buchi", progress, budget)
    cert = win.certificate
    run.stats.update(supports=None, max_support=None, product_states=None,
                     product_observations=None, antichain=win.stats)
    run.iterations.update(outer=win.stats["outer_rounds"], inner=win.stats["inner_rounds"])
    c0 = next(c for c, cc in enumerate(m.observation) if m.initial & ~cc == m.enc.bdd.false)
    winning = winning_support(cert, c0, m.initial)
    controller = None
    if winning and extract_controller and run.stats["states"] <= LISTED_STATES:
        with run.phase("controller"):
            controller = listed_controller(m, cert, LISTED_LIMIT)
        run.stats["controller_nodes"] = None if controller is None else controller.num_nodes
    return run.solution(m, winning, controller, method, fast_reason(method, winning),
                        cert if winning else None)
