"""Step 1: normalisation of priorities and the parity-to-coBuchi reduction (ALGORITHM.md 3).

Given G with priorities p, the coBuchi POMDP H has states (S x Lambda) u {TOP} with
Lambda = {inf} u {2, 4, ..., 2d}; nature lowers the hidden level with a fair coin on entering
an even priority below it (the switch kernel kappa), TOP is absorbing and Good, and (s, 2i) is
Good iff p(s) >= 2i.  Only the part reachable from q0 = (s0, inf) is built.
"""

from __future__ import annotations

from dataclasses import dataclass

from almostsure.frontend.ir import ExplicitPomdp
from almostsure.frontend.priorities import normalise

from .masks import MaskPomdp, mask_of

INFINITE_LEVEL = 1 << 62
TOP_NAME = "⊤"


@dataclass(frozen=True)
class CoBuchiPomdp:
    """The coBuchi POMDP H with Good, and where each H-state comes from.

    ``origin[q]`` is (s, level) for q = (s, level) and ``None`` for TOP; the level is
    ``INFINITE_LEVEL`` for the top level.  H has the observations of G, plus TOP's own last.
    """

    pomdp: MaskPomdp
    good: int
    origin: tuple[tuple[int, int] | None, ...]


def level_name(level: int) -> str:
    return "inf" if level == INFINITE_LEVEL else str(level)


def to_mask_pomdp(g: ExplicitPomdp) -> MaskPomdp:
    """G itself as a :class:`MaskPomdp` (used by the fast paths and the coBuchi case)."""
    succ = [[mask_of(row) for row in g.successors[s]] for s in range(g.num_states)]
    return MaskPomdp.build(g.states, g.observations, len(g.actions), succ,
                           list(g.observation), g.initial)



def cobuchi_as_is(g: ExplicitPomdp, priorities: tuple[int, ...]) -> CoBuchiPomdp:
    """H := G and Good := p^-1(2), for priorities in {1, 2} (ALGORITHM.md 3.1, item 3)."""
    good = mask_of(frozenset(s for s, p in enumerate(priorities) if p == 2))
    return CoBuchiPomdp(to_mask_pomdp(g), good,
                        tuple((s, INFINITE_LEVEL) for s in range(g.num_states)))


def switch_kernel(level: int, priority: int) -> tuple[int | None, ...]:
    """kappa(lambda, t) as its support: the levels after entering t (None stands for TOP)."""
    if priority == 0:
        return (None, level)
    if priority % 2 == 0 and priority < level:
        return (priority, level)
    return (level,)


def parity_to_cobuchi(g: ExplicitPomdp, priorities: tuple[int, ...]) -> CoBuchiPomdp:
    """The reachable part of H (ALGORITHM.md 3.3), for normalised general parity priorities."""
    index: dict[tuple[int, int] | None, int] = {}
    origin: list[tuple[int, int] | None] = []

    def state(key: tuple[int, int] | None) -> int:
        if key not in index:
            index[key] = len(origin)
            origin.append(key)
        return index[key]

    state((g.initial, INFINITE_LEVEL))
    succ: list[list[int]] = []
    for key in origin:  # grows while we iterate: breadth-first construction
        if key is None:
            succ.append([])  # filled in below, once TOP's index is known
            continue
        s, level = key
        row = []
        for a in range(len(g.actions)):
            mask = 0
            for t in sorted(g.successors[s][a]):
                for new_level in switch_kernel(level, priorities[t]):
                    mask |= 1 << state(None if new_level is None else (t, new_level))
            row.append(mask)
        succ.append(row)
    top_obs = len(g.observations)
    obs, good = [], 0
    for q, key in enumerate(origin):
        if key is None:
            succ[q] = [1 << q] * len(g.actions)
            obs.append(top_obs)
            good |= 1 << q
        else:
            s, level = key
            obs.append(g.observation[s])
            if level != INFINITE_LEVEL and priorities[s] >= level:
                good |= 1 << q
    names = tuple(TOP_NAME if key is None else
                  g.states[key[0]] if key[1] == INFINITE_LEVEL else
                  f"{g.states[key[0]]}@{key[1]}" for key in origin)
    h = MaskPomdp.build(names, g.observations + (TOP_NAME,), len(g.actions), succ, obs, 0)
    return CoBuchiPomdp(h, good, tuple(origin))
