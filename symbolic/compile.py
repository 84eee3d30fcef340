"""Explicit models on BDDs: ``compile_explicit(G) -> SymbolicPomdp`` and
``compile_model(M) -> SymbolicModel``.

State s is its index in binary (group ``s``), action a its index (group ``a``, on top).
T(s, a, s') is the support relation of delta; O^-1(z), p^-1(p) and the labels are BDD
predicates on s.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

from almostsure.frontend.ir import ExplicitModel, ExplicitPomdp

from . import bits
from .backend import Bdd, new_bdd
from .encoding import Encoding, StateCode
from .model import SymbolicModel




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
    enc = _encoding(len(g.actions), g.num_states, backend, reordering)
    priorities = sorted(set(g.priority))
    return SymbolicPomdp(enc, g.actions, g.observations, ("s",), _states(enc, g.num_states),
                         enc.eq("s", g.initial), _support_relation(enc, g.successors),
                         _preimages(enc, g.observation, range(len(g.observations))),
                         dict(zip(priorities, _preimages(enc, g.priority, priorities))),
                         lambda code: g.states[code[0]])


def compile_model(model: ExplicitModel, backend: str | None = None,
                  reordering: bool = False) -> SymbolicModel:
    r"""M on a fresh manager (``backend`` and ``reordering`` as for :func:`compile_explicit`).

    T(s, a, s') = (delta(s, a)(s') > 0), false where a is not enabled in s; O^-1(z) and
    labels[name] = {s | s in M.labels[name]} are predicates on s, ``states`` = s < |S| (all
    of M's states, as the explicit engine takes them), and ``name_of((s,))`` = M.states[s].
    """

    enc = _encoding(len(model.actions), model.num_states, backend, reordering)
    support = [[frozenset(t for t, p in dist if p > 0) for dist in row]
               for row in model.transitions]
    return SymbolicModel(
        enc, model.name, model.actions, ("s",), _states(enc, model.num_states),
        enc.eq("s", model.initial), _support_relation(enc, support), model.observations,
        _preimages(enc, model.observation, range(len(model.observations))),
        {name: _subset(enc, members) for name, members in model.labels.items()},
        lambda code: model.states[code[0]])


def _encoding(num_actions: int, num_states: int, backend: str | None,
              reordering: bool) -> Encoding:
    """A fresh manager with the action group ``a`` on top and the state group ``s`` (with its
    primed copy) below it (BDD.md 6.1)."""
    enc = Encoding(new_bdd(backend, reordering))
    enc.declare([("a", bits.width_of(num_actions), False)])
    enc.declare([("s", bits.width_of(num_states), True)])
    return enc


def _states(enc: Encoding, num_states: int) -> Bdd:
    """s < |S|: the encodings in use."""
    return bits.less_than(enc.bdd, enc.bits("s"), num_states)


def _subset(enc: Encoding, members: Iterable[int]) -> Bdd:
    """{s | s in members}."""
    return bits.from_values(enc.bdd, enc.bits("s"), members)


def _preimages(enc: Encoding, f: Sequence[int], values: Iterable[int]) -> tuple[Bdd, ...]:
    """f^-1(v) for each v in ``values`` (empty where no state has value v)."""
    members: dict[int, list[int]] = {v: [] for v in values}
    for s, v in enumerate(f):
        members[v].append(s)
    return tuple(_subset(enc, states) for states in members.values())


def _support_relation(enc: Encoding, successors: Sequence[Sequence[frozenset[int]]]) -> Bdd:
    r"""T(s, a, s') = \/_{s, a} [s] /\ [a] /\ s' in successors[s][a] (a table over s of tables
    over a; each distinct successor set is built once)."""
    bdd, a_bits, next_bits = enc.bdd, enc.bits("a"), enc.bits("s", primed=True)
    successor_sets: dict[frozenset[int], Bdd] = {}

    def targets(succ: frozenset[int]) -> Bdd:
        if succ not in successor_sets:
            successor_sets[succ] = bits.from_values(bdd, next_bits, succ)
        return successor_sets[succ]

    return bits.table(bdd, enc.bits("s"), [bits.table(bdd, a_bits, [targets(t) for t in row])
                                           for row in successors])
