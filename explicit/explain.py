"""What the winning region tells a user: shields, and why the answer is NO.

* :func:`shield` lists, for every winning observation <Y, R> (or Y on a fast path) of the
  belief-observation product, the actions in Allow(<Y, R>, Z*): playing only those keeps the
  almost-sure guarantee (the permissive shield of Junges, Jansen and Seshia, CAV 2021), and,
  after each action and observation, the guesses R' that keep it.
* :func:`explain_no` explains a NO in the model's own terms: a shortest sequence of enabled
  actions and observations of the model from its initial belief to a belief from which
  nothing wins, because it holds a state from which *no path at all* satisfies the objective
  (:func:`sure_losses`); the sink of disabled actions is never used.  A belief support B is
  lost as soon as one of its states is: the state has positive probability, and no
  continuation from it wins.  It reads only the parity POMDP, so both engines use it (the BDD
  engine, on models too large to list, its twin ``symbolic/explain.py``).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from typing import Any

from almostsure.frontend.automata.graph import strongly_connected_components
from almostsure.frontend.ir import ExplicitPomdp

from .fixpoints import Region
from .product import BeliefObservationPomdp


def _observation_name(g: ExplicitPomdp, gh: BeliefObservationPomdp, o: int) -> str:
    mask = gh.mask[o]
    z = gh.base.obs[(mask & -mask).bit_length() - 1]
    return g.observations[z] if z < len(g.observations) else gh.base.obs_names[z]


def _names(gh: BeliefObservationPomdp, mask: int) -> list[str]:
    return [gh.base.names[q] for q in range(mask.bit_length()) if mask >> q & 1]


def shield(g: ExplicitPomdp, gh: BeliefObservationPomdp, region: Region) -> dict[str, Any]:
    """The shield as a JSON object (format ``almostsure-shield/1``), in product order."""
    entries = []
    for o, key in enumerate(gh.keys):
        if key.kind not in ("act", "support") or not region.inside[o]:
            continue
        entry: dict[str, Any] = {"support": _names(gh, key.support)}
        if key.kind == "act":
            entry["guess"] = _names(gh, key.guess)
        allowed = region.allowed(gh, o)
        entry["actions"] = [g.actions[gh.move_rel[m]] for m in allowed]
        if key.kind == "act":
            entry["next_guesses"] = [
                {"action": g.actions[gh.move_rel[m]], "observation": _observation_name(g, gh, t),
                 "guesses": [_names(gh, gh.keys[gh.move_targets[c][0]].guess)
                             for c in region.allowed(gh, t)]}
                for m in allowed for t in gh.move_targets[m]]
        entries.append(entry)
    return {"format": "almostsure-shield/1", "model": g.name, "entries": entries}


EXPLAIN_BELIEFS = 200_000
"""The search for a lost belief looks at most at this many beliefs."""


def _edges(g: ExplicitPomdp, sink: int | None) -> list[set[int]]:
    """s -> t when t is in Succ(s, a) for an action a enabled in s (the sink left out)."""
    return [set().union(*(row for row in g.successors[s] if sink not in row)) - {sink}
            if s != sink else set() for s in range(g.num_states)]


def _sccs(nodes: set[int], edges: list[set[int]]) -> list[set[int]]:
    """The strongly connected components of the graph ``edges`` restricted to ``nodes``
    that hold a cycle (two states or more, or a self-loop), in the order Tarjan's algorithm
    completes them (``frontend.automata.graph``)."""
    order = sorted(nodes)
    at = {s: i for i, s in enumerate(order)}
    component = strongly_connected_components([[at[t] for t in sorted(edges[s] & nodes)]
                                               for s in order])
    groups: dict[int, set[int]] = {}
    for i, c in enumerate(component):
        groups.setdefault(c, set()).add(order[i])
    return [group for _, group in sorted(groups.items())
            if len(group) > 1 or next(iter(group)) in edges[next(iter(group))]]


def sure_losses(g: ExplicitPomdp, sink: int | None = None) -> frozenset[int]:
    """The states from which no infinite path over enabled actions satisfies the min-even
    parity objective of g (and the sink).

    A path wins iff it reaches a cycle whose least priority is even, that is, for some even
    k, a cycle among the states of priority >= k through a state of priority k; the states
    that can reach such a cycle are the others.
    """
    edges = _edges(g, sink)
    good: set[int] = set()
    for k in sorted({p for p in g.priority if p % 2 == 0}):
        above = {s for s in range(g.num_states) if g.priority[s] >= k and s != sink}
        for component in _sccs(above, edges):
            if any(g.priority[s] == k for s in component):
                good |= component
    back: list[list[int]] = [[] for _ in range(g.num_states)]
    for s, targets in enumerate(edges):
        for t in targets:
            back[t].append(s)
    alive, queue = set(good), deque(good)
    while queue:
        t = queue.popleft()
        for s in back[t]:
            if s not in alive:
                alive.add(s)
                queue.append(s)
    return frozenset(range(g.num_states)) - alive


def _names_of(names: Sequence[str], belief: Sequence[int]) -> list[str]:
    """The names of the states of ``belief`` (sorted), each once."""
    return list(dict.fromkeys(names[s] for s in belief))


def explain_no(g: ExplicitPomdp, objective: str, sink: int | None = None,
               names: Sequence[str] | None = None,
               max_beliefs: int = EXPLAIN_BELIEFS) -> dict[str, Any]:
    """Why no controller satisfies ``objective`` (the user's words for g's priorities) with
    probability 1: the explanation of a NO as a JSON object.

    Breadth first over belief supports B of g from {s0}: an action is tried only where it is
    enabled in every state of B (it never leads to ``sink``), and each observation z of its
    successors gives Upd(B, a, z).  The first B that holds a state of :func:`sure_losses` is
    reported: ``steps`` (action, observation) from the initial belief, ``belief`` (its states),
    ``lost_states`` (those of its states from which no continuation wins) and ``text`` (the report's
    lines).  When no such belief is reachable ``steps`` is empty, ``belief`` is the initial one
    and ``lost_states`` empty: the loss is one of probabilities and of what the controller
    cannot observe; so it is, with a text that says where the search stopped, when more than
    ``max_beliefs`` beliefs were found first.  ``names`` name the
    states in the output (default g's; for a product with an automaton, the model's states).
    """
    names = g.states if names is None else names
    lost = sure_losses(g, sink)
    start = (g.initial,)
    parent: dict[tuple[int, ...], tuple[tuple[int, ...], int, int] | None] = {start: None}
    queue = deque([start])
    found = None
    while queue and len(parent) <= max_beliefs:
        belief = queue.popleft()                   # a sorted tuple of states
        if not lost.isdisjoint(belief):
            found = belief
            break
        for a in range(len(g.actions)):
            if any(sink in g.successors[s][a] for s in belief):
                continue                    # not enabled in some state of the belief
            split: dict[int, set[int]] = {}
            for s in belief:
                for t in g.successors[s][a]:
                    split.setdefault(g.observation[t], set()).add(t)
            for z in sorted(split):
                nxt = tuple(sorted(split[z]))
                if nxt not in parent:
                    parent[nxt] = (belief, a, z)
                    queue.append(nxt)
    initial = _names_of(names, start)
    if found is None and queue:
        return {"steps": [], "belief": initial, "lost_states": [], "text": [
            f"the initial belief {_braces(initial)} is losing; none of the first {max_beliefs} "
            "beliefs reachable by enabled actions holds a state from which every continuation "
            f"misses {objective} (the search stopped there)"]}
    if found is None:
        return {"steps": [], "belief": initial, "lost_states": [], "text": [
            f"the initial belief {_braces(initial)} is losing; no belief reachable by enabled "
            f"actions holds a state from which every continuation misses {objective}, so the "
            "loss comes from chance and from what the controller cannot observe"]}
    steps = []
    belief = found
    while parent[belief] is not None:
        belief, a, z = parent[belief]
        steps.append({"action": g.actions[a], "observation": g.observations[z]})
    steps.reverse()
    belief_names = _names_of(names, found)
    losing = _names_of(names, tuple(s for s in found if s in lost))
    cause = (f"no continuation from {_braces(losing)} satisfies {objective}" if len(losing) > 1
             else f"no continuation from {losing[0]} satisfies {objective}")
    text = [f"the initial belief {_braces(initial)} is losing"]
    if steps:
        sequence = ", ".join(f"{step['action']} -> {step['observation']}" for step in steps)
        text.append(f"after {sequence}: the belief is {_braces(belief_names)}, and {cause}")
    else:
        text[0] += f": {cause}"
    return {"steps": steps, "belief": belief_names, "lost_states": losing, "text": text}


def _braces(names: Sequence[str]) -> str:
    """'{x=1, y=2; x=3, y=1}': a set of states named by valuations (``;`` between states)."""
    return "{" + "; ".join(names) + "}"
