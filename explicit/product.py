"""Belief-observation POMDPs (ALGORITHM.md 5 and 8.2), stored observation by observation.

A :class:`BeliefObservationPomdp` has observations o, each the set ``mask[o]`` of base states
(states of H or of G) that it holds, and moves.  A move of o is (rel, targets): under it a
hidden state q of o goes to the states of the target observations o' that are
``rel``-successors of q, where rel is an action index (successors Succ(q, a)) or IDENTITY
(q stays q; used for the controller's choice of the next guess R').

Two builders:

* :func:`guess_product` -- G-hat of ALGORITHM.md 5 for the coBuchi POMDP H: action-phase
  observations <Y, R> (R a guessed recurrent set, R <= Y & Good), memory-phase observations and
  the initial observation.  Memory-phase observations <Y, R, a, z> with equal (Y', F), where
  Y' = Upd(Y, a, z) and F = Post(R, a) & Y', have the same states, moves and successors, so they
  are stored once, keyed by (Y', F): an exact quotient.
* :func:`support_product` -- the (state, belief support) product of ALGORITHM.md 8.2, used by
  the reachability and Buchi fast paths, with observation Y.
"""

from __future__ import annotations

from dataclasses import dataclass

from almostsure.frontend.limits import check_states

from .cobuchi import CoBuchiPomdp
from .masks import MaskPomdp, submasks

IDENTITY = -1


@dataclass(frozen=True)
class ObsKey:
    """What an observation of the product stands for: kind, support Y and guess R.

    kind is "init", "act" (action phase, <Y, R>), "mem" (memory phase, keyed by (Y', F), with
    the forced set F stored in ``guess``) or "support" (fast-path products; guess unused).
    """

    kind: str
    support: int
    guess: int


@dataclass(frozen=True)
class BeliefObservationPomdp:
    """Observations with their states, moves and targets, plus predecessor lists of moves.

    Moves are numbered globally: move m belongs to ``move_obs[m]``, has relation
    ``move_rel[m]`` and targets ``move_targets[m]``; ``moves[o]`` lists the moves of o and
    ``preds[o']`` the moves that have o' among their targets.  ``target[o]`` is the part of o
    in the target set (T-hat, or T in the fast paths).
    """

    base: MaskPomdp
    keys: tuple[ObsKey, ...]
    mask: tuple[int, ...]
    target: tuple[int, ...]
    moves: tuple[tuple[int, ...], ...]
    move_obs: tuple[int, ...]
    move_rel: tuple[int, ...]
    move_targets: tuple[tuple[int, ...], ...]
    preds: tuple[tuple[int, ...], ...]
    initial: int

    @property
    def num_obs(self) -> int:
        return len(self.keys)

    def count_states(self, kind: str) -> int:
        """Number of product states (q, o) over observations o of the given kind."""
        return sum(self.mask[o].bit_count() for o, key in enumerate(self.keys) if key.kind == kind)


class _Builder:
    """Numbers observations on first sight and records their moves (forward construction);
    more than ``max_states`` product states (q, o) stop it (None: no limit)."""

    def __init__(self, base: MaskPomdp, max_states: int | None) -> None:
        self.base = base
        self.max_states = max_states
        self.states = 0
        self.index: dict[ObsKey, int] = {}
        self.keys: list[ObsKey] = []
        self.move_obs: list[int] = []
        self.move_rel: list[int] = []
        self.move_targets: list[tuple[int, ...]] = []
        self.moves: list[list[int]] = []

    def obs(self, key: ObsKey) -> int:
        if key not in self.index:
            self.index[key] = len(self.keys)
            self.keys.append(key)
            self.moves.append([])
            self.states += key.support.bit_count()
            check_states(self.states, self.max_states, "the belief-observation product",
                         f"{self.states} states in {len(self.keys)} observations")
        return self.index[key]

    def add_move(self, o: int, rel: int, targets: tuple[int, ...]) -> None:
        self.moves[o].append(len(self.move_obs))
        self.move_obs.append(o)
        self.move_rel.append(rel)
        self.move_targets.append(targets)

    def finish(self, target_of) -> BeliefObservationPomdp:
        preds: list[list[int]] = [[] for _ in self.keys]
        for m, targets in enumerate(self.move_targets):
            for t in targets:
                preds[t].append(m)
        masks = tuple(key.support for key in self.keys)
        return BeliefObservationPomdp(
            self.base, tuple(self.keys), masks, tuple(target_of(key) for key in self.keys),
            tuple(map(tuple, self.moves)), tuple(self.move_obs), tuple(self.move_rel),
            tuple(self.move_targets), tuple(map(tuple, preds)), 0)


def guess_product(h: CoBuchiPomdp, max_states: int | None = None) -> BeliefObservationPomdp:
    """G-hat: observations reachable from iota by consistent guesses (ALGORITHM.md 5).

    Moves: iota --R0--> <{q0}, R0> for R0 <= {q0} & Good;  <Y, R> --a--> the memory
    observations (Upd(Y, a, z), F) for each z, F = Post(R, a) & Upd(Y, a, z);
    (Y', F) --R'--> <Y', R'> for F <= R' <= Y' & Good, none at all (dead) if F is not inside Good.
    Targets: T-hat = {(q, Y, R) | q in R}.  More than ``max_states`` product states stop the
    construction (:class:`frontend.limits.StateLimitReached`).
    """
    base, good = h.pomdp, h.good
    b = _Builder(base, max_states)
    b.obs(ObsKey("init", 1 << base.initial, 0))
    o = 0
    while o < len(b.keys):  # b.keys grows during the loop: forward construction
        key = b.keys[o]
        if key.kind == "init":
            for r0 in submasks(key.support & good):
                b.add_move(o, IDENTITY, (b.obs(ObsKey("act", key.support, r0)),))
        elif key.kind == "act":
            for a in range(base.num_actions):
                forced = base.post(key.guess, a)
                targets = tuple(b.obs(ObsKey("mem", nxt, forced & nxt))
                                for _, nxt in base.updates(key.support, a))
                b.add_move(o, a, targets)
        elif key.guess & ~good == 0:  # memory phase, live: choose R' in [F, Y' & Good]
            for extra in submasks(key.support & good & ~key.guess):
                b.add_move(o, IDENTITY, (b.obs(ObsKey("act", key.support, key.guess | extra)),))
        o += 1
    return b.finish(lambda key: key.guess if key.kind == "act" else 0)


def support_product(g: MaskPomdp, target: int,
                    max_states: int | None = None) -> BeliefObservationPomdp:
    """The (state, support) product of ALGORITHM.md 8.2: (s, Y) --a--> (s', Upd(Y, a, O(s')))
    with at most ``max_states`` states (s, Y), as :func:`guess_product`."""
    b = _Builder(g, max_states)
    b.obs(ObsKey("support", 1 << g.initial, 0))
    o = 0
    while o < len(b.keys):
        support = b.keys[o].support
        for a in range(g.num_actions):
            b.add_move(o, a, tuple(b.obs(ObsKey("support", nxt, 0))
                                   for _, nxt in g.updates(support, a)))
        o += 1
    return b.finish(lambda key: key.support & target)
