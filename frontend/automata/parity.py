"""Words, runs and exact language comparison for min-even parity automata.

An :class:`frontend.ir.Automaton` reads letters (sets of AP names) from its ``letters``; a letter
with propositions outside ``aps`` is read as its intersection with ``aps``.  A **lasso** u.v^omega
(:class:`Lasso`) is the ultimately periodic word that reads u once and then v forever.

**Running a DPA on a lasso** (LTL.md 5.2): read u, then v repeatedly until the pair (state,
position in v) repeats; the priorities on that loop are those seen infinitely often, and the
word is accepted iff their least one is even.

**Exact equivalence** (LTL.md 5.4).  In the product A x B over the common letters, a word of
L(A) \\ L(B) exists iff some reachable cycle has an even least A-priority a and an odd least
B-priority b.  For each such pair (a, b) keep the reachable product edges with A-priority >= a
and B-priority >= b and compute their SCCs: an SCC with an edge of A-priority a and an edge of
B-priority b (both inside it) has a cycle through both, and a path to it plus that cycle is a
counterexample lasso.  Cost O(d_A d_B |E|).  The complement of a complete DPA is the same graph
with every priority plus one (:func:`complement`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Sequence

from almostsure.frontend.automata.emerson_lei import Letter
from almostsure.frontend.automata.graph import strongly_connected_components
from almostsure.frontend.ir import Automaton


@dataclass(frozen=True)
class Lasso:
    """The word prefix . cycle^omega (``cycle`` non-empty)."""

    prefix: tuple[Letter, ...]
    cycle: tuple[Letter, ...]

    def __str__(self) -> str:
        def show(letters: tuple[Letter, ...]) -> str:
            return "; ".join("{" + ", ".join(sorted(letter)) + "}" for letter in letters)
        head = show(self.prefix) + "; " if self.prefix else ""
        return f"{head}cycle{{{show(self.cycle)}}}"

    def spot_word(self, aps: Sequence[str]) -> str:
        """The word in Spot's syntax (``spot.parse_word``), each letter a full conjunction of
        literals over ``aps`` (names are double-quoted)."""
        def letter(l: Letter) -> str:
            if not aps:
                return "1"
            return " & ".join(f'"{ap}"' if ap in l else f'!"{ap}"' for ap in aps)
        head = "".join(letter(l) + "; " for l in self.prefix)
        return head + "cycle{" + "; ".join(letter(l) for l in self.cycle) + "}"


def letter_index(a: Automaton) -> dict[Letter, int]:
    """Letter -> its column in ``a.step``."""
    return {letter: i for i, letter in enumerate(a.letters)}


def _column(a: Automaton, index: dict[Letter, int], letter: Letter) -> int:
    key = frozenset(letter) & frozenset(a.aps)
    if key not in index:
        raise ValueError(f"letter {sorted(key)} is not in the automaton's alphabet")
    return index[key]


def cycle_priorities(a: Automaton, prefix: Sequence[Letter],
                     cycle: Sequence[Letter]) -> list[int]:
    """The priorities seen infinitely often on prefix . cycle^omega, one per edge of the
    run's loop (module docstring)."""
    if not cycle:
        raise ValueError("empty cycle")
    index = letter_index(a)
    state = a.initial
    for letter in prefix:
        state = a.step[state][_column(a, index, letter)][0]
    columns = [_column(a, index, letter) for letter in cycle]
    seen: dict[tuple[int, int], int] = {}
    history: list[int] = []
    position = 0
    while (state, position) not in seen:
        seen[state, position] = len(history)
        state, priority = a.step[state][columns[position]]
        history.append(priority)
        position = (position + 1) % len(cycle)
    return history[seen[state, position]:]


def accepts_lasso(a: Automaton, prefix: Sequence[Letter], cycle: Sequence[Letter]) -> bool:
    """Whether ``a`` accepts prefix . cycle^omega."""
    return min(cycle_priorities(a, prefix, cycle)) % 2 == 0


def complement(a: Automaton) -> Automaton:
    """The automaton of the complement language (every priority plus one)."""
    step = tuple(tuple((t, p + 1) for t, p in row) for row in a.step)
    return Automaton(a.aps, a.letters, a.initial, step, a.names)


def common_letters(a: Automaton, b: Automaton) -> list[tuple[Letter, int, int]]:
    """The letters over aps(a) ∪ aps(b) that both automata read, as (letter, column in a,
    column in b), in the order of ``a.letters`` then ``b.letters``."""
    aps_a, aps_b = frozenset(a.aps), frozenset(b.aps)
    result = []
    for i, la in enumerate(a.letters):
        for j, lb in enumerate(b.letters):
            if la & aps_b == lb & aps_a:
                result.append((la | lb, i, j))
    return result


def find_difference(a: Automaton, b: Automaton) -> Lasso | None:
    """A lasso accepted by ``a`` and rejected by ``b`` (over their common letters), or None if
    there is none (module docstring)."""
    alphabet = common_letters(a, b)
    start = (a.initial, b.initial)
    number = {start: 0}
    states = [start]
    parent: list[tuple[int, int] | None] = [None]  # (previous product state, letter number)
    edges: list[list[tuple[int, int, int, int]]] = []  # (letter number, target, pa, pb)
    for qa, qb in states:
        row = []
        for k, (_, i, j) in enumerate(alphabet):
            ta, pa = a.step[qa][i]
            tb, pb = b.step[qb][j]
            if (ta, tb) not in number:
                number[ta, tb] = len(states)
                states.append((ta, tb))
                parent.append((number[qa, qb], k))
            row.append((k, number[ta, tb], pa, pb))
        edges.append(row)
    for pa in sorted(p for p in a.priorities() if p % 2 == 0):
        for pb in sorted(p for p in b.priorities() if p % 2 == 1):
            found = _cycle_with(edges, pa, pb)
            if found is not None:
                source, cycle = found
                prefix = []
                v = source
                link = parent[v]
                while link is not None:
                    v, k = link
                    prefix.append(k)
                    link = parent[v]
                prefix.reverse()
                return Lasso(tuple(alphabet[k][0] for k in prefix),
                             tuple(alphabet[k][0] for k in cycle))
    return None


def _cycle_with(edges: list[list[tuple[int, int, int, int]]], pa: int,
                pb: int) -> tuple[int, list[int]] | None:
    """A cycle (start vertex, letter numbers) of the product whose least priorities are exactly
    ``pa`` and ``pb``, or None."""
    allowed = [[e for e in row if e[2] >= pa and e[3] >= pb] for row in edges]
    component = strongly_connected_components([[e[1] for e in row] for row in allowed])
    first_a: dict[int, tuple[int, tuple[int, int, int, int]]] = {}
    first_b: dict[int, tuple[int, tuple[int, int, int, int]]] = {}
    for v, row in enumerate(allowed):
        for e in row:
            if component[e[1]] == component[v]:
                if e[2] == pa:
                    first_a.setdefault(component[v], (v, e))
                if e[3] == pb:
                    first_b.setdefault(component[v], (v, e))
    for comp in sorted(set(first_a) & set(first_b)):
        (s1, e1), (s2, e2) = first_a[comp], first_b[comp]
        inside = [[e for e in row if component[e[1]] == comp] for row in allowed]
        cycle = ([e1[0]] + _path(inside, e1[1], s2) + [e2[0]] + _path(inside, e2[1], s1))
        return s1, cycle
    return None


def _path(edges: list[list[tuple[int, int, int, int]]], source: int, target: int) -> list[int]:
    """The letter numbers of a shortest path from ``source`` to ``target`` (breadth first)."""
    back: dict[int, tuple[int, int] | None] = {source: None}
    queue = deque([source])
    while queue and target not in back:
        v = queue.popleft()
        for k, w, _, _ in edges[v]:
            if w not in back:
                back[w] = (v, k)
                queue.append(w)
    if target not in back:
        raise AssertionError("no path inside a strongly connected component")
    letters = []
    link = back[target]
    while link is not None:
        v, k = link
        letters.append(k)
        link = back[v]
    letters.reverse()
    return letters


def counterexample(a: Automaton, b: Automaton) -> Lasso | None:
    """A lasso on which ``a`` and ``b`` disagree, or None if they are equivalent."""
    word = find_difference(a, b)
    return word if word is not None else find_difference(b, a)


def are_equivalent(a: Automaton, b: Automaton) -> bool:
    """Whether ``a`` and ``b`` accept the same words over their common letters."""
    return counterexample(a, b) is None
