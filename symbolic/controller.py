r"""Witness controllers from Z* and AllowR(Z*) (ALGORITHM.md 7.1), as ``frontend.ir.Controller``.

The nodes are the action-phase observations reachable from the initial one under allowed
moves only:  Nodes = mu N. Init \/ Succ_AllowR(Z*)(N).  A node plays uniformly over its
allowed actions; after action a and observation z it moves uniformly to the allowed guesses
R' of the memory observation (Upd(Y, a, z), F) (G-hat), or to the support Upd(Y, a, z)
(support product).  The BDDs are decoded once each (nodes, actions, successors, guesses);
TOP's observation never occurs in G and gets no update.  Node labels read
"Y={...} R={...}" (or "Y={...}") with the base model's state names.
"""

from __future__ import annotations

from collections.abc import Callable

from almostsure.frontend.ir import Controller

from . import belief, bits, ops
from .belief import BeliefPomdp
from .compile import StateCode, SymbolicPomdp
from .fixpoints import Winning
from .ops import reachable

Key = tuple[int, ...]


def _label(gh: BeliefPomdp, key: Key) -> str:
    layout = gh.layout
    n = len(layout.support)
    _, at = layout.describe(key[:n])

    def names(codes: list[StateCode]) -> str:
        return "{" + ", ".join(layout.base.name_of(c) for c in sorted(codes)) + "}"

    label = "Y=" + names(list(at.values()))
    size = layout.size_of(key[:n])
    if size > len(at):
        label = f"Y=({size} states)"
    if gh.guesses:
        label += " R=" + names([at[k] for k in bits.positions(key[n], layout.positions)])
    return label


def _assemble(g: SymbolicPomdp, gh: BeliefPomdp, initial: list[Key],
              actions: dict[Key, set[int]], succ: dict[tuple[Key, int], list[Key]],
              next_nodes: Callable[[Key], list[Key]]) -> Controller:
    """Number the nodes breadth-first from ``initial``; ``succ[(node, a)]`` lists the
    observations reached, ``next_nodes(o')`` the nodes the controller may move to there."""
    layout = gh.layout
    index: dict[Key, int] = {}
    order: list[Key] = []

    def node(key: Key) -> int:
        if key not in index:
            index[key] = len(order)
            order.append(key)
        return index[key]

    for key in initial:
        node(key)
    acts: list[frozenset[str]] = []
    update: dict[tuple[int, str, str], frozenset[int]] = {}
    i = 0
    while i < len(order):                  # grows: breadth-first
        key = order[i]
        assert key in actions, "Allow(o, Z*) is never empty on Z* (ALGORITHM.md 6.8, item 1)"
        acts.append(frozenset(g.actions[a] for a in actions[key]))
        for a in sorted(actions[key]):
            for target in succ[(key, a)]:
                z = layout.observation_of(target[:len(layout.support)])
                if z < len(g.observations):
                    update[(i, g.actions[a], g.observations[z])] = frozenset(
                        node(t) for t in next_nodes(target))
        i += 1
    labels = tuple(_label(gh, key) for key in order)
    return Controller(labels, frozenset(range(len(initial))), tuple(acts), update)


def extract(g: SymbolicPomdp, gh: BeliefPomdp, win: Winning) -> Controller:
    """The controller of 7.1 on G (``gh`` is G-hat of H, or the support product of G); it
    names actions and observations as G does."""
    enc, allowed = gh.layout.enc, win.allowed
    seen, _ = reachable(gh.initial, lambda o: belief.successors(gh, o, allowed))
    if gh.guesses:
        phase = enc.var("phase", 0)
        fixed = enc.vars(["phase"]) | enc.vars(["phase"], primed=True) | enc.vars(["rho"])
        act, obs = seen & ~phase, list(gh.obs_groups[1:])
    else:
        fixed, act, obs = frozenset(), seen, list(gh.obs_groups)
    actions: dict[Key, set[int]] = {}
    for *key, a in enc.rows(ops.exist(act & allowed, fixed), obs + ["a"]):
        actions.setdefault(tuple(key), set()).add(a)
    moved = ops.exist(belief.moves_to(gh, act & allowed), fixed)
    succ: dict[tuple[Key, int], list[Key]] = {}
    n = len(obs)
    for row in enc.rows(moved, obs + ["a"] + [(c, True) for c in obs]):
        succ.setdefault((row[:n], row[n]), []).append(row[n + 1:])
    [start] = enc.rows(ops.exist(gh.initial, fixed), obs)
    if not gh.guesses:
        return _assemble(g, gh, [start], actions, succ, lambda key: [key])
    choices: dict[Key, list[Key]] = {}
    memory = ops.exist(seen & phase & allowed, fixed - enc.vars(["rho"]) | enc.vars(["a"]))
    for *key, r in enc.rows(memory, obs + ["rho"]):
        choices.setdefault(tuple(key), []).append(tuple(key[:-1]) + (r,))
    return _assemble(g, gh, sorted(choices[start]), actions, succ, choices.__getitem__)


def uniform_controller(g: SymbolicPomdp) -> Controller:
    """One node playing every action: wins when every priority is even."""
    everything = frozenset(g.actions)
    update = {(0, a, z): frozenset({0}) for a in g.actions for z in g.observations}
    return Controller(("any",), frozenset({0}), (everything,), update)
