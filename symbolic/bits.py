"""Integers and sets on BDD bits.

An integer group is a list of variable names, most significant bit first: the value of an
assignment is sum(bit(names[i]) << (w - 1 - i)).  A set group (belief supports, guesses) is a
list of names where names[k] says "position k is a member".  Every builder is correct whatever
the variable order; the recursive ones (``from_values``, ``table``) make one BDD operation per
branching point instead of one per value and bit.
"""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Iterable, Sequence

from .backend import Bdd, Manager


def width_of(count: int) -> int:
    """Bits needed for the values 0 .. count-1 (0 bits for a single value)."""
    return max(0, (count - 1).bit_length())


def literals(names: Sequence[str], value: int) -> dict[str, bool]:
    """The assignment of ``names`` that encodes ``value``."""
    w = len(names)
    return {name: bool(value >> (w - 1 - i) & 1) for i, name in enumerate(names)}


def eq_const(bdd: Manager, names: Sequence[str], value: int) -> Bdd:
    """x = value."""
    return bdd.cube(literals(names, value))


def eq_vars(bdd: Manager, xs: Sequence[str], ys: Sequence[str]) -> Bdd:
    """x = y, bit by bit."""
    u = bdd.true
    for x, y in zip(xs, ys, strict=True):
        u &= bdd.var(x).equiv(bdd.var(y))
    return u


def less_than(bdd: Manager, names: Sequence[str], bound: int) -> Bdd:
    """x < bound."""
    return table(bdd, names, [bdd.true] * bound)


def from_values(bdd: Manager, names: Sequence[str], values: Iterable[int]) -> Bdd:
    """The set {x | x in values}, built by splitting the sorted values at their first
    differing bit: one cube and one ite per branching point."""
    keys = sorted(set(values))
    return _values(bdd, names, keys, 0, len(keys), 0) if keys else bdd.false


def _values(bdd: Manager, names: Sequence[str], keys: list[int], lo: int, hi: int,
            depth: int) -> Bdd:
    """keys[lo:hi], which agree on their first ``depth`` bits.  (Module-level recursion: a
    recursive closure would be a reference cycle holding BDDs, which the garbage collector
    may clear after the manager.)"""
    w = len(names)
    first, last = keys[lo], keys[hi - 1]
    split = w if first == last else w - (first ^ last).bit_length()
    common = bdd.cube({names[i]: bool(first >> (w - 1 - i) & 1) for i in range(depth, split)})
    if split == w:
        return common
    shift = w - 1 - split
    mid = bisect_left(keys, ((first >> (shift + 1)) << (shift + 1)) | (1 << shift), lo, hi)
    return common & bdd.ite(bdd.var(names[split]), _values(bdd, names, keys, mid, hi, split + 1),
                            _values(bdd, names, keys, lo, mid, split + 1))


def table(bdd: Manager, names: Sequence[str], functions: Sequence[Bdd]) -> Bdd:
    r"""\/_v (x = v /\ functions[v]): a function of x given value by value (false beyond)."""
    return table_from(bdd, names, 0, functions)


def table_from(bdd: Manager, names: Sequence[str], start: int, functions: Sequence[Bdd]) -> Bdd:
    r"""\/_k (x = start + k /\ functions[k]): :func:`table` for the values from ``start`` on
    (false elsewhere)."""
    if start + len(functions) > 1 << len(names):
        raise ValueError(f"{start + len(functions)} values do not fit in {len(names)} bits")
    return _table(bdd, names, functions, start, 0, 0)


def _table(bdd: Manager, names: Sequence[str], functions: Sequence[Bdd], start: int,
           depth: int, lo: int) -> Bdd:
    """The values lo .. lo + 2^(w - depth) - 1 of :func:`table_from`."""
    span = 1 << (len(names) - depth)
    if lo >= start + len(functions) or lo + span <= start:
        return bdd.false
    if depth == len(names):
        return functions[lo - start]
    half = span >> 1
    return bdd.ite(bdd.var(names[depth]),
                   _table(bdd, names, functions, start, depth + 1, lo + half),
                   _table(bdd, names, functions, start, depth + 1, lo))


def at_least(bdd: Manager, names: Sequence[str], k: int) -> Bdd:
    """At least k of the named bits are true (a counter, K*k nodes)."""
    row = [bdd.true] + [bdd.false] * k          # row[c]: at least c of names[j:] are true
    for name in reversed(names):
        x = bdd.var(name)
        row = [bdd.true] + [bdd.ite(x, row[c - 1], row[c]) for c in range(1, k + 1)]
    return row[k]


def pack(values: Sequence[int], widths: Sequence[int]) -> int:
    """The integer of several groups' values laid end to end (the first group most significant)."""
    packed = 0
    for value, width in zip(values, widths, strict=True):
        packed = packed << width | value
    return packed


_SPREAD = [sum(((byte >> k) & 1) << (2 * k) for k in range(8)) for byte in range(256)]
"""_SPREAD[v]: the 8 bits of v moved to the even positions of 16 bits."""


def interleave(x: int, y: int, width: int) -> int:
    """The 2*width bits x[w-1] y[w-1] ... x[0] y[0] (most significant first): the value of
    a group interleaved bit by bit with its primed copy, as the variable order has them."""
    spread = 0
    for k in range(0, width, 8):
        spread |= (_SPREAD[(x >> k) & 255] << 1 | _SPREAD[(y >> k) & 255]) << (2 * k)
    return spread


def positions(value: int, width: int) -> frozenset[int]:
    """The members of a set group of ``width`` positions whose bits read as ``value``."""
    return frozenset(k for k in range(width) if value >> (width - 1 - k) & 1)


def expand(cube: dict[str, bool], names: Sequence[str]) -> list[int]:
    """Every integer of the group compatible with a partial assignment (free bits both ways)."""
    value, free = 0, []
    for i, name in enumerate(reversed(names)):
        bit = cube.get(name)
        if bit is None:
            free.append(1 << i)
        elif bit:
            value |= 1 << i
    values = [value]
    for weight in free:
        values += [v | weight for v in values]
    return values
