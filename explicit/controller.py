"""Witness controllers from the winning region (ALGORITHM.md 7.1).

Nodes are the winning observations of the product that a controller can reach; at a node it
plays uniformly over Allow(node, Z*), and after action a and observation z it moves uniformly
to the nodes that the allowed choices lead to.  In G-hat a node is <Y, R> and the next node is
chosen among the allowed guesses R' of the memory-phase observation (Upd(Y, a, z), F); in the
support product a node is Y and the next node is Upd(Y, a, z).
"""

from __future__ import annotations

from collections.abc import Callable

from almostsure.frontend.ir import Controller, ExplicitPomdp

from .fixpoints import Region
from .masks import bits
from .product import BeliefObservationPomdp


def set_name(names: tuple[str, ...], mask: int) -> str:
    """'{a, b}': the names of the states in ``mask``."""
    return "{" + ", ".join(names[q] for q in bits(mask)) + "}"


def node_label(gh: BeliefObservationPomdp, o: int) -> str:
    """'Y={...} R={...}' (or 'Y={...}' for support nodes), with the base POMDP's state names."""
    key, names = gh.keys[o], gh.base.names
    label = "Y=" + set_name(names, key.support)
    return label + " R=" + set_name(names, key.guess) if key.kind == "act" else label


def extract(g: ExplicitPomdp, gh: BeliefObservationPomdp, region: Region,
            successors_of: Callable[[int], list[int]], initial: list[int]) -> Controller:
    """The controller of 7.1 on the observations reachable from ``initial`` under Allow(., Z*).

    ``successors_of(o')`` gives the nodes that the controller may move to when the product
    reaches observation o' (the allowed guesses at a memory-phase observation, or o' itself).
    Observations of the base that G does not have (TOP's) never occur in G and are skipped.
    """
    node_of: dict[int, int] = {}
    order: list[int] = []

    def node(o: int) -> int:
        if o not in node_of:
            node_of[o] = len(order)
            order.append(o)
        return node_of[o]

    for o in initial:
        node(o)
    actions: list[frozenset[str]] = []
    update: dict[tuple[int, str, str], frozenset[int]] = {}
    base = gh.base
    i = 0
    while i < len(order):
        o = order[i]
        allowed = region.allowed(gh, o)
        assert allowed, "Allow(o, Z*) is never empty on Z* (ALGORITHM.md 6.8, item 1)"
        actions.append(frozenset(g.actions[gh.move_rel[m]] for m in allowed))
        for m in allowed:
            action = g.actions[gh.move_rel[m]]
            for nxt in gh.move_targets[m]:
                z = base.obs[(gh.mask[nxt] & -gh.mask[nxt]).bit_length() - 1]
                if z >= len(g.observations):
                    continue
                succ = successors_of(nxt)
                assert succ, "a winning memory-phase observation keeps an allowed guess"
                update[(i, action, g.observations[z])] = frozenset(node(s) for s in succ)
        i += 1
    labels = tuple(node_label(gh, o) for o in order)
    return Controller(labels, frozenset(node_of[o] for o in initial), tuple(actions), update)


def guess_controller(g: ExplicitPomdp, gh: BeliefObservationPomdp, region: Region) -> Controller:
    """Controller with memory (Y, R) from the winning region of G-hat."""
    def allowed_guesses(o: int) -> list[int]:
        return [gh.move_targets[m][0] for m in region.allowed(gh, o)]
    return extract(g, gh, region, allowed_guesses, allowed_guesses(gh.initial))


def support_controller(g: ExplicitPomdp, gh: BeliefObservationPomdp, region: Region) -> Controller:
    """Belief-support controller from the winning region of the support product."""
    return extract(g, gh, region, lambda o: [o], [gh.initial])


def uniform_controller(g: ExplicitPomdp) -> Controller:
    """One node playing every action: wins when every priority is even."""
    everything = frozenset(g.actions)
    update = {(0, a, z): frozenset({0}) for a in g.actions for z in g.observations}
    return Controller(("any",), frozenset({0}), (everything,), update)
