r"""The product of a model with a deterministic parity automaton (LTL.md 3.5) on BDDs: the
twin of ``explicit/ltl_product.py``, state for state.

For a :class:`SymbolicModel` M with atomic propositions given as predicates ap(s), and a
transition-based min-even DPA A = (Q, q0, delta, prio) over letters (sets of APs):

    Letter_l(s)             = states(s) /\ /\_{x in l} x(s) /\ /\_{x in aps \ l} ~x(s)
    Delta_A(q, s', q', p')  = \/_{(q, l) -> (q'', r)} [q] /\ Letter_l(s') /\ [q' = q'']
                                                          /\ [p' = rank(r)]
    Init(s, q, p)           = s0(s) /\ Delta_A(q0, s, q, p)
    T_x(s, q, p, a, s', q', p') = T(s, a, s') /\ Delta_A(q, s', q', p')
    states                  = mu X. Init \/ post_{T_x}(X)

so (s, q, p) --a--> (s', delta(q, L(s'))) and the start is (s0, delta(q0, L(s0))).  The
explicit product's state is (s, q, p) with p the priority of the automaton edge that entered
it, and so is this one: the automaton state is the group ``q_aut`` (its index, binary) and p
the group ``p_aut`` (the rank of p among the automaton's priorities), both with primed copies,
declared below the model's groups.  That is exact (a state (s, q) entered by edges of two
priorities is two states, as in the explicit product) and small (ceil(log2 |prio(A)|) bits,
one or two in practice); the alternative state (s, q_prev), which determines (q, p), would
split states that the explicit product merges.

The observation is the model's (q and p are hidden), labels are lifted, and the priorities
come back as predicates prio^-1(r) on the product states.  Letter predicates are built only
for the letters that some state of M produces (:func:`produced_letters`, by splitting on one
AP at a time and dropping empty branches), so an automaton over all 2^|aps| letters costs no
more than one over the model's letters.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import reduce
from operator import or_

from almostsure.frontend.ir import Automaton

from . import bits, ops
from .backend import Bdd
from .encoding import Encoding
from .ops import reachable
from .model import SymbolicModel

Letter = frozenset[str]


def automaton_product(model: SymbolicModel, automaton: Automaton,
                      ap: Mapping[str, Bdd]) -> tuple[SymbolicModel, dict[int, Bdd]]:
    """The reachable product of ``model`` and ``automaton`` (module docstring), with ``ap[x]``
    the states of ``model`` where the AP x holds, and its priorities {r: prio^-1(r)}.

    The automaton's groups are declared on the model's manager (as ``q_aut``, ``p_aut``, or
    with a number appended when a product of the same model took these names already).
    ValueError if a state of the model produces a letter the automaton does not read.
    """
    enc = model.enc
    reads = _columns(automaton, produced_letters(model, automaton.aps, ap))
    q, p = _fresh(enc, "q_aut"), _fresh(enc, "p_aut")
    rank = {r: k for k, r in enumerate(sorted(automaton.priorities()))}
    enc.declare([(q, bits.width_of(automaton.num_states), True),
                 (p, bits.width_of(len(rank)), True)])
    groups = (*model.state, q, p)
    delta = _delta(enc, model, automaton, reads, q, p, rank)
    start = ops.rename(model.initial, enc.priming(model.state)) & enc.eq(q, automaton.initial)
    initial = ops.image(delta, start, enc.vars([q]), enc.unpriming(groups))
    states = _reachable(enc, groups, initial, ops.Relation.of(model.trans, delta))
    names = automaton.names or tuple(f"q{i}" for i in range(automaton.num_states))
    width = len(model.state)
    product = SymbolicModel(
        enc, model.name, model.actions, groups, states, initial, states & model.trans & delta,
        model.observations, tuple(states & z for z in model.observation),
        {name: states & u for name, u in model.labels.items()},
        lambda code: f"{model.name_of(code[:width])} | {names[code[width]]}")
    priority = {r: states & enc.eq(p, k) for r, k in rank.items()}
    return product, {r: u for r, u in priority.items() if u != enc.bdd.false}


def produced_letters(model: SymbolicModel, aps: Sequence[str],
                     ap: Mapping[str, Bdd]) -> dict[Letter, Bdd]:
    r"""Letter_l(s) = states(s) /\ /\_{x in l} x(s) /\ /\_{x in aps \ l} ~x(s) for every letter l
    that some state produces (and only those), splitting on aps[0], aps[1], ... in turn."""
    false = model.enc.bdd.false
    found: dict[Letter, Bdd] = {}
    todo: list[tuple[int, Letter, Bdd]] = [(0, frozenset(), model.states)]
    while todo:
        k, letter, u = todo.pop()
        if u == false:
            continue
        if k == len(aps):
            found[letter] = u
            continue
        x = ap[aps[k]]
        todo += [(k + 1, letter, u & ~x), (k + 1, letter | {aps[k]}, u & x)]
    return found


def _fresh(enc: Encoding, name: str) -> str:
    """``name``, or ``name`` with the least number from 2 on appended that is not a group yet."""
    fresh, k = name, 1
    while fresh in enc.groups:
        k += 1
        fresh = f"{name}{k}"
    return fresh


def _reachable(enc: Encoding, groups: tuple[str, ...], initial: Bdd, step: ops.Relation) -> Bdd:
    r"""mu X. Init \/ post(X), post(X) = (\E groups, a. X /\ step)[groups' := groups]."""
    source_vars = enc.vars((*groups, "a"))
    to_current = enc.unpriming(groups)
    states, _ = reachable(initial, lambda x: ops.rename(ops.chain(x, step, source_vars),
                                                        to_current))
    return states


def _columns(automaton: Automaton, letters: Mapping[Letter, Bdd]) -> list[tuple[int, Bdd]]:
    """(the automaton's index of l, Letter_l) for each letter l; ValueError if it lacks one."""
    column = {letter: i for i, letter in enumerate(automaton.letters)}
    missing = [letter for letter in letters if letter not in column]
    if missing:
        raise ValueError(f"the automaton does not read the letter "
                         f"{{{', '.join(sorted(missing[0]))}}}, which the model produces")
    return [(column[letter], u) for letter, u in letters.items()]


def _delta(enc: Encoding, model: SymbolicModel, automaton: Automaton,
           reads: Sequence[tuple[int, Bdd]], q: str, p: str, rank: Mapping[int, int]) -> Bdd:
    r"""Delta_A(q, s', q', p') = \/_{(q, l) -> (q'', r)} [q] /\ Letter_l(s') /\ [q' = q''] /\
    [p' = rank(r)]: a table over q; the letters with the same edge out of q are joined first."""
    to_next = enc.priming(model.state)
    false = enc.bdd.false
    guards: list[dict[tuple[int, int], Bdd]] = [{} for _ in range(automaton.num_states)]
    for i, u in reads:
        u_next = ops.rename(u, to_next)
        for row, out in zip(automaton.step, guards):
            out[row[i]] = out.get(row[i], false) | u_next
    return bits.table(enc.bdd, enc.bits(q), [
        reduce(or_, (guard & enc.eq(q, target, primed=True) & enc.eq(p, rank[r], primed=True)
                     for (target, r), guard in out.items()), false)
        for out in guards])
