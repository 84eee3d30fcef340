"""Variable groups: names, declaration order, primed copies and CUDD groups (BDD.md 4.2, 6.1).

A group is an integer (``s`` = a state index, MSB first) or a set of positions (``y`` =
a belief support, bit k = position k), optionally with a primed copy.  Groups are declared
once, in blocks, in the order of the pipeline, which is the order BDD.md 6.1 prescribes:
actions on top, then the model's state bits, then the hidden level bits of the reduction,
then the belief groups.  Each block is appended below the variables declared so far (a
stage declares its block before it builds its first BDD); within a block the bits of all
groups are interleaved position by position, each bit directly followed by its primed copy,
and every (v, v') pair is grouped so that CUDD's sifting keeps it adjacent.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from itertools import product

from . import bits
from .backend import Bdd, Manager, cubes, group_pairs

StateCode = tuple[int, ...]
"""A state as the values of its state groups, in order (``(s,)`` for an explicit model)."""

PRIME = "'"


@dataclass(frozen=True)
class Group:
    """A named vector of BDD variables; ``names[i]`` is bit i (MSB first, or position i)."""

    name: str
    names: tuple[str, ...]
    primed_names: tuple[str, ...] | None

    @property
    def width(self) -> int:
        return len(self.names)

    def bits(self, primed: bool = False) -> tuple[str, ...]:
        if not primed:
            return self.names
        if self.primed_names is None:
            raise ValueError(f"group {self.name} has no primed copy")
        return self.primed_names


class Encoding:
    """The manager ``bdd`` and its variable groups; the only place that declares variables."""

    def __init__(self, bdd: Manager) -> None:
        self.bdd = bdd
        self.groups: dict[str, Group] = {}

    def fork(self) -> Encoding:
        """The same manager and groups, with later declarations kept apart: each run of the
        pipeline declares its own layout groups on a fork, so a model can be solved any
        number of times (a group redeclared with the same bits reuses the variables)."""
        copy = Encoding(self.bdd)
        copy.groups = dict(self.groups)
        return copy

    def declare(self, block: Sequence[tuple[str, int, bool]]) -> None:
        """Declare the groups (name, width, primed) of one block, bits interleaved."""
        new = []
        for name, width, primed in block:
            if name in self.groups:
                raise ValueError(f"group {name} is already declared")
            names = tuple(f"{name}_{i}" for i in range(width))
            new.append(Group(name, names, tuple(n + PRIME for n in names) if primed else None))
        order, pairs = [], []
        for i in range(max((g.width for g in new), default=0)):
            for g in new:
                if i < g.width:
                    order.append(g.names[i])
                    if g.primed_names is not None:
                        order.append(g.names[i] + PRIME)
                        pairs.append(g.names[i])
        self.bdd.declare(*order)
        group_pairs(self.bdd, pairs)
        for g in new:
            self.groups[g.name] = g

    def bits(self, name: str, primed: bool = False) -> tuple[str, ...]:
        return self.groups[name].bits(primed)

    def concat(self, names: Iterable[str], primed: bool = False) -> tuple[str, ...]:
        """The bits of the named groups laid end to end (for values packed with ``bits.pack``)."""
        return tuple(b for name in names for b in self.bits(name, primed))

    def widths(self, names: Iterable[str]) -> tuple[int, ...]:
        return tuple(self.groups[name].width for name in names)

    def vars(self, names: Iterable[str], primed: bool = False) -> frozenset[str]:
        """All bits of the named groups (a quantification set)."""
        return frozenset(b for name in names for b in self.bits(name, primed))

    def priming(self, names: Iterable[str]) -> dict[str, str]:
        """Renaming unprimed -> primed bits of the named groups."""
        return {b: b + PRIME for name in names for b in self.bits(name)}

    def unpriming(self, names: Iterable[str]) -> dict[str, str]:
        """Renaming primed -> unprimed bits of the named groups."""
        return {b + PRIME: b for name in names for b in self.bits(name)}

    def var(self, name: str, position: int, primed: bool = False) -> Bdd:
        """The bit ``position`` of a group (membership of position k in a set group)."""
        return self.bdd.var(self.bits(name, primed)[position])

    def eq(self, name: str, value: int, primed: bool = False) -> Bdd:
        """group = value (as an integer)."""
        return bits.eq_const(self.bdd, self.bits(name, primed), value)

    def same(self, name: str, other: str | None = None) -> Bdd:
        """other' = name (``other`` defaults to ``name`` itself: the group is unchanged)."""
        return bits.eq_vars(self.bdd, self.bits(name), self.bits(other or name, primed=True))

    def set_eq(self, name: str, members: Iterable[int], primed: bool = False) -> Bdd:
        """The set group equals ``members`` (positions)."""
        chosen = set(members)
        return self.bdd.cube({b: k in chosen for k, b in enumerate(self.bits(name, primed))})

    def decode(self, cube: dict[str, bool], name: str, primed: bool = False) -> list[int]:
        """The integers of a group that a (partial) assignment allows."""
        return bits.expand(cube, self.bits(name, primed))

    def rows(self, u: Bdd, columns: Sequence[str | tuple[str, bool]]) -> Iterator[tuple[int, ...]]:
        """The satisfying values of ``u`` as tuples of integers, one per column (a group name,
        or (name, primed)).  ``u`` must depend on these columns only."""
        spec = [self.bits(c) if isinstance(c, str) else self.bits(*c) for c in columns]
        for cube in cubes(u):
            yield from product(*(bits.expand(cube, names) for names in spec))
