"""LTL formula -> deterministic, complete, transition-based min-even parity automaton.

:func:`translate` runs LTL.md 3.2 end to end:

1. NNF of the formula over its elementary atoms (:mod:`frontend.ltl.nnf`);
2. decomposition into leaves with phase-1 monitors (:mod:`frontend.ltl.monitors`), the
   Master Theorem monitor (:mod:`frontend.ltl.master`) for the others;
3. the product of the monitors over the given letters, reachable part only, as a
   deterministic Emerson-Lei automaton: a product state is the tuple of the leaf states, an
   edge's colours are those the leaves emit (each leaf with its own colour numbers), and the
   condition is the leaf tree with each leaf replaced by its monitor's condition;
4. the Zielonka-tree conversion to min-even parity (:func:`frontend.automata.zielonka.
   to_parity`) and the clean-up.

**Decided leaves** (a monitor state with a verdict, which is absorbing) are replaced by the
constant ``True`` / ``False``; from then on the leaf emits, on every step, all of its ``Inf``
colours (``True``) or all of its ``Fin`` colours (``False``), which makes its condition true or
false.  A leaf whose value no longer matters (it sits below a junction that the decided leaves
already decide) is replaced by ``None`` and emits nothing; when the whole tree is decided the
product state is one accepting or one rejecting sink.

**Colours** that occur on exactly the same cycle edges are merged and colours on no cycle are
dropped, and absorbed parts of the condition are removed (:func:`absorb`), before the
Zielonka tree is built (its size depends on the number of colours).

**Clean-up** (LTL.md 3.2 step 7): the decided-state collapse above, then
:func:`frontend.automata.cleanup.minimize` (sinks, partition refinement, priority
compression).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Hashable, Iterable, Sequence

from almostsure.frontend.automata.cleanup import minimize
from almostsure.frontend.automata.emerson_lei import (Acc, AndAcc, ELAutomaton, Fin, Inf, Letter, OrAcc,
                                           acc_and, acc_or, all_letters, restrict_colours)
from almostsure.frontend.automata.graph import strongly_connected_components
from almostsure.frontend.automata.zielonka import to_parity
from almostsure.frontend.ir import Automaton
from almostsure.frontend.limits import check_states
from almostsure.frontend.ltl.master import MasterMonitor
from almostsure.frontend.ltl.monitors import Leaf, Monitor, Tree, decompose
from almostsure.frontend.ltl.nnf import AND, elementary_atoms, to_nnf
from almostsure.frontend.prism_ast import Expr
from almostsure.frontend.props import Formula


def atoms(formula: Formula) -> tuple[str, ...]:
    """The atomic propositions of ``formula``: its elementary state formulas (labels such as
    ``"goal"``, comparisons such as ``(x = 3)``), named by their text, in order of first
    occurrence; ``Automaton.aps`` of :func:`translate` is this tuple."""
    return tuple(elementary_atoms(formula))


def atom_expressions(formula: Formula) -> dict[str, Expr]:
    """Each AP name of :func:`atoms` -> the PRISM expression a model state must satisfy for the
    AP to be in its letter."""
    return elementary_atoms(formula)


def translate(formula: Formula, letters: Iterable[Letter] | None = None, *,
              max_states: int | None = None) -> Automaton:
    """A deterministic, complete, transition-based min-even parity automaton for ``formula``
    over ``letters`` (sets of AP names; names that are not :func:`atoms` of the formula are
    ignored), by default all letters over the atoms (in the order of
    :func:`frontend.automata.emerson_lei.all_letters`).  The automaton is built over exactly
    these letters, in this order: ``step[q][i]`` reads ``letters[i]``.  More than
    ``max_states`` states of the monitors' product stop it with
    :class:`~frontend.limits.StateLimitReached`."""
    aps = atoms(formula)
    alphabet = all_letters(aps) if letters is None else tuple(frozenset(x) for x in letters)
    own = tuple(dict.fromkeys(letter & frozenset(aps) for letter in alphabet))
    tree = decompose(to_nnf(formula), MasterMonitor)
    product = simplify_colours(build_product(tree, own, max_states))
    emerson_lei = ELAutomaton.from_table(aps, own, product.edges, product.condition,
                                         names=product.names)
    return _over(minimize(to_parity(emerson_lei, own)), alphabet)


def _over(automaton: Automaton, letters: tuple[Letter, ...]) -> Automaton:
    """``automaton`` read over ``letters``: letter i takes the column of its projection on
    ``automaton.aps``."""
    column = {letter: i for i, letter in enumerate(automaton.letters)}
    aps = frozenset(automaton.aps)
    picks = [column[letter & aps] for letter in letters]
    step = tuple(tuple(row[i] for i in picks) for row in automaton.step)
    return Automaton(automaton.aps, letters, automaton.initial, step, automaton.names)


# -------------------------------------------------------------------------------- product


@dataclass(frozen=True)
class Product:
    """A deterministic, complete Emerson-Lei automaton with colours on its edges.

    State 0 is initial; ``edges[q][i] = (q', colours)`` on letter i; ``condition`` over the
    colours ``0 .. colours-1``; ``names[q]`` for output.
    """

    edges: tuple[tuple[tuple[int, frozenset[int]], ...], ...]
    colours: int
    condition: Acc
    names: tuple[str, ...]


ACCEPT, REJECT = "accept", "reject"
"""The two sinks of the product, when the leaf tree is decided."""


class _Leaves:
    """The leaves of a tree in order, with their global colour numbers."""

    def __init__(self, tree: Tree) -> None:
        self.tree = tree
        self.monitors: list[Monitor] = []
        self.offsets: list[int] = []
        self.index: dict[int, int] = {}
        self._collect(tree)
        self.colours = sum(m.colours for m in self.monitors)
        self.condition = self._condition(tree)
        self.patterns = [(self._pattern(i, Inf), self._pattern(i, Fin))
                         for i in range(len(self.monitors))]

    def _collect(self, tree: Tree) -> None:
        if isinstance(tree, Leaf):
            self.index[id(tree)] = len(self.monitors)
            self.offsets.append(sum(m.colours for m in self.monitors))
            self.monitors.append(tree.monitor)
        else:
            for child in tree.children:
                self._collect(child)

    def _condition(self, tree: Tree) -> Acc:
        if isinstance(tree, Leaf):
            i = self.index[id(tree)]
            offset = self.offsets[i]
            return _renumber(self.monitors[i].acceptance, lambda c: c + offset)
        parts = (self._condition(child) for child in tree.children)
        return acc_and(*parts) if tree.op == AND else acc_or(*parts)

    def _pattern(self, i: int, kind: type) -> frozenset[int]:
        """The global colours of leaf i used in ``Inf`` (kind Inf) or in ``Fin``."""
        return frozenset(c + self.offsets[i] for c in _colours(self.monitors[i].acceptance, kind))

    def value(self, entries: tuple) -> tuple[bool | None, set[int]]:
        """The value of the tree given decided entries (True/False), and the undecided leaves
        it still depends on."""
        return self._value(self.tree, entries)

    def _value(self, tree: Tree, entries: tuple) -> tuple[bool | None, set[int]]:
        if isinstance(tree, Leaf):
            i = self.index[id(tree)]
            entry = entries[i]
            return (entry, set()) if isinstance(entry, bool) else (None, {i})
        absorbing = tree.op != AND
        relevant: set[int] = set()
        for child in tree.children:
            value, leaves = self._value(child, entries)
            if value is absorbing:
                return absorbing, set()
            relevant |= leaves
        return (None, relevant) if relevant else (not absorbing, set())


def _renumber(acc: Acc, rename: Callable[[int], int]) -> Acc:
    """``acc`` with every colour c replaced by rename(c)."""
    if isinstance(acc, (Inf, Fin)):
        return type(acc)(rename(acc.colour))
    if isinstance(acc, (AndAcc, OrAcc)):
        parts = (_renumber(part, rename) for part in acc.parts)
        return acc_and(*parts) if isinstance(acc, AndAcc) else acc_or(*parts)
    return acc


def _colours(acc: Acc, kind: type) -> Iterable[int]:
    """The colours of the ``kind`` (Inf or Fin) atoms of ``acc``."""
    if isinstance(acc, kind):
        yield acc.colour
    elif isinstance(acc, (AndAcc, OrAcc)):
        for part in acc.parts:
            yield from _colours(part, kind)


def build_product(tree: Tree, letters: Sequence[Letter],
                  max_states: int | None = None) -> Product:
    """The reachable product of the leaf monitors of ``tree`` over ``letters`` (module
    docstring), breadth first from the initial state; at most ``max_states`` states."""
    leaves = _Leaves(tree)
    views = [[letter & m.aps for letter in letters] for m in leaves.monitors]
    initial = _settle(leaves, tuple(m.initial() for m in leaves.monitors))
    index: dict[Hashable, int] = {initial: 0}
    order = [initial]
    edges = []
    cache: list[dict] = [{} for _ in leaves.monitors]
    for state in order:
        row = []
        for i in range(len(letters)):
            successor, colours = _step(leaves, state, i, views, cache)
            if successor not in index:
                index[successor] = len(order)
                order.append(successor)
                check_states(len(order), max_states, "the LTL translation",
                             f"{len(order)} states of the monitors' product")
            row.append((index[successor], colours))
        edges.append(tuple(row))
    return Product(tuple(edges), leaves.colours, leaves.condition,
                   tuple(_describe(leaves, state) for state in order))


def _settle(leaves: _Leaves, entries: tuple) -> Hashable:
    """The product state of the leaf ``entries``: verdicts as True/False, irrelevant leaves as
    None, a sink when the tree is decided."""
    entries = tuple(_decided(m, e) for m, e in zip(leaves.monitors, entries))
    value, relevant = leaves.value(entries)
    if value is not None:
        return ACCEPT if value else REJECT
    return tuple(e if isinstance(e, bool) or i in relevant else None
                 for i, e in enumerate(entries))


def _decided(monitor: Monitor, entry: object) -> object:
    if entry is None or isinstance(entry, bool):
        return entry
    verdict = monitor.verdict(entry)
    return entry if verdict is None else verdict


def _step(leaves: _Leaves, state: Hashable, i: int, views: list[list[Letter]],
          cache: list[dict]) -> tuple[Hashable, frozenset[int]]:
    """The successor of a product state on letter i, and the colours of the edge."""
    if state in (ACCEPT, REJECT):
        choice = 0 if state == ACCEPT else 1
        return state, frozenset().union(*(pattern[choice] for pattern in leaves.patterns))
    colours: set[int] = set()
    entries = []
    for leaf, entry in enumerate(state):
        if entry is None:
            entries.append(None)
        elif isinstance(entry, bool):
            colours |= leaves.patterns[leaf][0 if entry else 1]
            entries.append(entry)
        else:
            key = (entry, views[leaf][i])
            result = cache[leaf].get(key)
            if result is None:
                result = leaves.monitors[leaf].step(entry, views[leaf][i])
                cache[leaf][key] = result
            successor, emitted = result
            colours.update(c + leaves.offsets[leaf] for c in emitted)
            entries.append(successor)
    return _settle(leaves, tuple(entries)), frozenset(colours)


def _describe(leaves: _Leaves, state: Hashable) -> str:
    if state in (ACCEPT, REJECT):
        return "true" if state == ACCEPT else "false"
    return ", ".join("-" if e is None else str(e).lower() if isinstance(e, bool)
                     else m.describe(e) for m, e in zip(leaves.monitors, state))


# -------------------------------------------------------------------------------- colours


def simplify_colours(automaton: Product) -> Product:
    """Drop the colours that occur on no cycle, merge colours that occur on the same cycle
    edges, and renumber the rest from 0 (module docstring)."""
    component = strongly_connected_components(
        [[target for target, _ in row] for row in automaton.edges])
    occurs: dict[int, set[tuple[int, int]]] = {}
    for q, row in enumerate(automaton.edges):
        for i, (target, colours) in enumerate(row):
            if component[q] == component[target]:
                for c in colours:
                    occurs.setdefault(c, set()).add((q, i))
    classes: dict[frozenset, int] = {}
    renumber = {c: classes.setdefault(frozenset(occurs[c]), len(classes)) for c in sorted(occurs)}
    edges = tuple(tuple((target, frozenset(renumber[c] for c in colours
                                           if component[q] == component[target]))
                        for target, colours in row)
                  for q, row in enumerate(automaton.edges))
    condition = _renumber(restrict_colours(automaton.condition, renumber), renumber.__getitem__)
    return Product(edges, len(classes), absorb(condition), automaton.names)


def absorb(acc: Acc) -> Acc:
    """``acc`` without repeated parts and without absorbed ones: in a disjunction, a part whose
    atoms (the part itself, or the parts of a conjunction) include all atoms of another part
    (``a | (a & b) = a``), and dually in a conjunction."""
    if not isinstance(acc, (AndAcc, OrAcc)):
        return acc
    inner = AndAcc if isinstance(acc, OrAcc) else OrAcc
    parts = [_absorbed_parts(absorb(part), inner) for part in acc.parts]
    kept = [p for j, p in enumerate(parts)
            if not any(q < p or (q == p and i < j) for i, q in enumerate(parts) if i != j)]
    build, build_inner = (acc_or, acc_and) if inner is AndAcc else (acc_and, acc_or)
    return build(*(build_inner(*sorted(p, key=str)) for p in kept))


def _absorbed_parts(part: Acc, inner: type) -> frozenset[Acc]:
    return frozenset(part.parts) if isinstance(part, inner) else frozenset({part})
