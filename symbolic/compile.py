"""An explicit POMDP on BDDs: ``compile_explicit(G) -> SymbolicPomdp``.

State s is its index in binary (group ``s``), action a its index (group ``a``, on top).
T(s, a, s') is the support relation of delta; O^-1(z) and p^-1(p) are BDD predicates on s.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from frontend.ir import ExplicitPomdp

from . import bits
from .backend import Bdd, new_bdd
from .encoding import Encoding

StateCode = tuple[int, ...]
"""A state as the values of the state groups, in order (``(s,)`` for G)."""


@dataclass(frozen=True)
class SymbolicPomdp:
    """A POMDP on BDDs over the state groups ``state`` (with primed copies) and the action group.

    ``states`` are the encodings in use, ``trans`` = T(state, a, state'), ``observation[z]`` =
    O^-1(z) and ``priority[p]`` = p^-1(p), for each priority p that occurs;
    ``name_of(code)`` names a state given by the values of its groups.
    """

    enc: Encoding
    actions: tuple[str, ...]
    observations: tuple[str, ...]
    state: tuple[str, ...]
    states: Bdd
    initial: Bdd
    trans: Bdd
    observation: tuple[Bdd, ...]
    priority: Mapping[int, Bdd]
    name_of: Callable[[StateCode], str]

    @property
    def num_actions(self) -> int:
        return len(self.actions)


def compile_explicit(g: ExplicitPomdp, backend: str | None = None,
                     reordering: bool = False) -> SymbolicPomdp:
    """G on a fresh manager (``backend`` "cudd" or "autoref", default CUDD when installed).

    CUDD's dynamic reordering is off by default: the declared order (BDD.md 6.1) is already
    the good one for these encodings, and sifting made the pipeline 5 to 10 times slower on
    the paper's Maze A (hybrid layout) and 5x5 grid (full layout).
    """
    enc = Encoding(new_bdd(backend, reordering))
    enc.declare([("a", bits.width_of(len(g.actions)), False)])
    enc.declare([("s", bits.width_of(g.num_states), True)])
    bdd, s_bits, a_bits = enc.bdd, enc.bits("s"), enc.bits("a")
    next_bits = enc.bits("s", primed=True)
    successor_sets: dict[frozenset[int], Bdd] = {}

    def successors(targets: frozenset[int]) -> Bdd:
        if targets not in successor_sets:
            successor_sets[targets] = bits.from_values(bdd, next_bits, targets)
        return successor_sets[targets]

    trans = bits.table(bdd, s_bits, [bits.table(bdd, a_bits, [successors(t) for t in row])
                                     for row in g.successors])
    observation = tuple(bits.from_values(bdd, s_bits, [s for s in range(g.num_states)
                                                       if g.observation[s] == z])
                        for z in range(len(g.observations)))
    priority = {p: bits.from_values(bdd, s_bits, [s for s in range(g.num_states)
                                                  if g.priority[s] == p])
                for p in sorted(set(g.priority))}
    return SymbolicPomdp(enc, g.actions, g.observations, ("s",),
                         bits.less_than(bdd, s_bits, g.num_states), enc.eq("s", g.initial),
                         trans, observation, priority, lambda code: g.states[code[0]])
