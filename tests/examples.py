"""The hand-checkable examples of ALGORITHM.md section 9.1, written as the tables there.

A table row is ``(state, observation, priority, column for action 1, column for action 2, ...)``
and a column is written in the notation of section 9: ``"u1 ½, u2 ½"`` is a distribution (only
its support matters, so the weights are dropped), ``"m1"`` a single successor, ``"–"`` a
self-loop and ``"same"`` repeats the previous column.  A reachability goal is an absorbing
state of priority 0 with every other state at priority 1 (the convention of section 9).

``EXAMPLES[name]`` gives the model, the verdict ("a finite-memory almost-sure winning controller
exists") and |Q|, the number of states after the reduction of section 3 (the "|S|→|Q|" of the
table, counted as in section 3.4).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from almostsure.frontend.ir import ExplicitPomdp

Row = tuple[str | int, ...]
"""A table row: (state, observation, priority, column for each action)."""


def _support(column: str, state: str, previous: frozenset[str] | None) -> frozenset[str]:
    """The successor names written in ``column`` for ``state`` (see the module docstring)."""
    column = column.strip()
    if column in ("–", "-"):
        return frozenset({state})
    if column == "same":
        if previous is None:
            raise ValueError(f"state {state}: 'same' in the first column")
        return previous
    return frozenset(item.split()[0] for item in column.split(","))


def pomdp_from_table(name: str, rows: Sequence[Row], actions: Sequence[str],
                     initial: str | None = None) -> ExplicitPomdp:
    """Build an :class:`ExplicitPomdp` from a section-9 table.

    Each row is ``(state, observation, priority, column_1, ..., column_k)`` with one column per
    action, in the order of ``actions``.  States and observations are numbered in order of first
    appearance; ``initial`` defaults to the first row's state.
    """
    states = [row[0] for row in rows]
    index = {s: i for i, s in enumerate(states)}
    observations = list(dict.fromkeys(row[1] for row in rows))
    successors = []
    for row in rows:
        state, columns = row[0], row[3:]
        if len(columns) != len(actions):
            raise ValueError(f"state {state}: {len(columns)} columns for {len(actions)} actions")
        supports: list[frozenset[str]] = []
        for column in columns:
            supports.append(_support(column, state, supports[-1] if supports else None))
        successors.append(tuple(frozenset(index[t] for t in sup) for sup in supports))
    return ExplicitPomdp(
        name=name,
        states=tuple(states),
        actions=tuple(actions),
        observations=tuple(observations),
        observation=tuple(observations.index(row[1]) for row in rows),
        priority=tuple(int(row[2]) for row in rows),
        initial=index[initial if initial is not None else states[0]],
        successors=tuple(successors),
    )


@dataclass(frozen=True)
class Example:
    """A test model with its known verdict and its size |Q| after the reduction of section 3."""

    pomdp: ExplicitPomdp
    verdict: bool
    reduced_states: int


def _renamed_observations(rows: Sequence[Row], new: dict[str, str]) -> list[Row]:
    """``rows`` with the observation of state s replaced by new[s] where given (E2f, E8f)."""
    return [(row[0], new.get(row[0], row[1]), *row[2:]) for row in rows]


AB = ("a", "b")
AC = ("a", "c")

E1_ROWS = [
    ("i", "zi", 1, "u1 ½, u2 ½", "same"),
    ("u1", "zp", 1, "m1", "m1"),
    ("u2", "zq", 1, "m2", "m2"),
    ("m1", "zm", 1, "goal", "sink"),
    ("m2", "zm", 1, "sink", "goal"),
    ("goal", "zg", 0, "–", "–"),
    ("sink", "zs", 1, "–", "–"),
]

E2_ROWS = [
    ("i", "zi", 1, "m1 ½, m2 ½", "same"),
    ("m1", "zm", 1, "goal", "sink"),
    ("m2", "zm", 1, "sink", "goal"),
    ("goal", "zg", 0, "–", "–"),
    ("sink", "zs", 1, "–", "–"),
]

E3_ROWS = [
    ("i", "zi", 1, "s1 ½, s2 ½", "same"),
    ("s1", "zo", 1, "goal", "s1"),
    ("s2", "zo", 1, "s2", "goal"),
    ("goal", "zg", 0, "–", "–"),
]

E3B_ROWS = [
    ("i", "zi", 1, "s1 ½, s2 ½", "same"),
    ("s1", "zo", 1, "s1 ½, goal ½", "s1"),
    ("s2", "zo", 1, "s2", "s2 ½, goal ½"),
    ("goal", "zg", 0, "–", "–"),
]

E4_ROWS = [
    ("i", "zi", 1, "t ½, t2 ½"),
    ("t", "zo", 1, "t"),
    ("t2", "zo", 1, "t2 ½, goal ½"),
    ("goal", "zg", 0, "–"),
]

E5_ROWS = [
    ("i", "zi", 1, "g ½, b ½", "same"),
    ("g", "zo", 2, "g", "b"),
    ("b", "zo", 1, "b ½, g ½", "b ½, g ½"),
]

E6_ROWS = [
    ("s0", "z0", 1, "X ⅓, Y ⅓, Z ⅓", "same"),
    ("X", "zu", 2, "Z", "Y"),
    ("Y", "zu", 2, "X ⅓, s0 ⅓, Z ⅓", "same"),
    ("Z", "zu", 2, "Y", "X"),
]

E7_ROWS = [
    ("s0", "zi", 3, "L ½, R ½", "same"),
    ("L", "zo", 3, "gL", "bL"),
    ("R", "zo", 3, "bR", "gR"),
    ("gL", "zg", 2, "L", "L"),
    ("gR", "zg", 2, "R", "R"),
    ("bL", "zb", 1, "L", "L"),
    ("bR", "zb", 1, "R", "R"),
]

E8_ROWS = [
    ("s0", "zi", 3, "L ½, R ½", "same"),
    ("L", "zo", 3, "g", "bL"),
    ("R", "zo", 3, "bR", "g"),
    ("g", "zg", 2, "L ½, R ½", "same"),
    ("bL", "zb", 1, "L", "L"),
    ("bR", "zb", 1, "R", "R"),
]

E9_ROWS = [
    ("h", "zo", 3, "g", "h"),
    ("w", "zo", 3, "w", "g"),
    ("g", "zg", 2, "h ½, w ½", "same"),
]

E10_ROWS = [
    ("s", "zs", 1, "x", "y"),
    ("x", "zx", 0, "s", "s"),
    ("y", "zy", 2, "s ½, y ½", "same"),
]

E11_ROWS = [
    ("s0", "zi", 3, "L ½, R ½", "same"),
    ("L", "zo", 3, "gL", "k"),
    ("R", "zo", 3, "k", "gR"),
    ("gL", "zg", 2, "L", "L"),
    ("gR", "zg", 2, "R", "R"),
    ("k", "zk", 3, "–", "–"),
]

E11B_ROWS = [
    ("s0", "zi", 3, "pL ½, pR ½", "same"),
    ("pL", "zp", 3, "L", "L"),
    ("pR", "zq", 3, "R", "R"),
    *E11_ROWS[1:],
]

E12_ROWS = [
    ("i", "zi", 1, "g ½, b ½", "same"),
    ("g", "zo", 2, "g ½, b ½", "same"),
    ("b", "zo", 1, "g", "g"),
]


def _example(name: str, rows: Sequence[Row], actions: Sequence[str], verdict: bool,
             reduced_states: int) -> Example:
    """The :class:`Example` of one table of section 9.1."""
    return Example(pomdp_from_table(name, rows, actions), verdict, reduced_states)


EXAMPLES: dict[str, Example] = {
    "E1": _example("E1", E1_ROWS, AB, True, 8),
    "E2": _example("E2", E2_ROWS, AB, False, 6),
    "E2f": _example("E2f", _renamed_observations(E2_ROWS, {"m1": "zm1", "m2": "zm2"}), AB,
                    True, 6),
    "E3": _example("E3", E3_ROWS, AB, True, 5),
    "E3b": _example("E3b", E3B_ROWS, AB, True, 5),
    "E4": _example("E4", E4_ROWS, ("a",), False, 5),
    "E5": _example("E5", E5_ROWS, AC, True, 3),
    "E6": _example("E6", E6_ROWS, AB, True, 4),
    "E7": _example("E7", E7_ROWS, AB, True, 15),
    "E8": _example("E8", E8_ROWS, AB, False, 13),
    "E8f": _example("E8f", _renamed_observations(E8_ROWS, {"L": "zoL", "R": "zoR"}), AB,
                    True, 13),
    "E9": _example("E9", E9_ROWS, AB, True, 4),
    "E10": _example("E10", E10_ROWS, AB, True, 7),
    "E11": _example("E11", E11_ROWS, AB, False, 7),
    "E11b": _example("E11b", E11B_ROWS, AB, True, 9),
    "E12": _example("E12", E12_ROWS, AC, False, 3),
}
