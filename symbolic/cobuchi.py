r"""Step 1 on BDDs: normalisation and the parity-to-coBuchi reduction (ALGORITHM.md 3).

The normalisation and the trivial cases are those of ``explicit/cobuchi.py`` (its pure
functions on priority tuples are reused).  H has the state groups (s, level, top), s standing for G's groups: the level
is a hidden index i in 0..d (0 stands for the top level infinity, i >= 1 for level 2i) and the
bit ``top`` marks the absorbing Good state TOP (encoded with every group of s = 0, level = 0).  With the
switch kernel as a relation over the current level, the successor's priority and the next
level,

    Kappa(l, s', l', top') = \/_p p^-1(p)(s') /\ \/_i l = i /\ \/_{x in kappa(i, p)} dest(x)
    dest(TOP) = top',  dest(i') = ~top' /\ l' = i'
    kappa(i, 0) = {TOP, i};  kappa(i, p) = {p/2, i} for even 0 < p < level(i);  else {i}

the transition relation of H is

    Delta((s, l), a, (s', l'))  = T(s, a, s') /\ Kappa(l, s', l', FALSE)
    Delta((s, l), a, TOP)       = \E s'. T(s, a, s') /\ Kappa(l, s', 0, TRUE)
    Delta(TOP, a, TOP)          for every action a

and Good = {TOP} u {(s, i) | i >= 1, p(s) >= 2i}.  O_H(s, l) = O(s); TOP has its own
observation, numbered last.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from almostsure.frontend.priorities import normalise

from . import bits, ops
from .backend import Bdd
from .compile import StateCode, SymbolicPomdp
from .encoding import Encoding

TOP_NAME = "⊤"


@dataclass(frozen=True)
class CoBuchiPomdp:
    """The coBuchi POMDP H (priorities {1, 2} as predicates) and its Good states."""

    pomdp: SymbolicPomdp
    good: Bdd


def normalised(m: SymbolicPomdp) -> SymbolicPomdp:
    """m with priorities p - 2*floor(min p / 2) (ALGORITHM.md 3.1, item 1)."""
    old = tuple(sorted(m.priority))
    return replace(m, priority={new: m.priority[p] for p, new in zip(old, normalise(old))})


def cobuchi_as_is(m: SymbolicPomdp) -> CoBuchiPomdp:
    """H := G and Good := p^-1(2), for priorities in {1, 2} (ALGORITHM.md 3.1, item 3)."""
    return CoBuchiPomdp(m, m.priority.get(2, m.enc.bdd.false))


def _kernel(level: int, priority: int) -> tuple[int | None, ...]:
    """kappa(i, p): the level indices after entering a state of priority p (None is TOP)."""
    if priority == 0:
        return (None, level)
    if priority % 2 == 0 and (level == 0 or priority < 2 * level):
        return (priority // 2, level)
    return (level,)


def _zero(enc: Encoding, groups: tuple[str, ...], primed: bool = False) -> Bdd:
    """Every group of ``groups`` is 0 (TOP's code)."""
    u = enc.bdd.true
    for group in groups:
        u &= enc.eq(group, 0, primed)
    return u


def parity_to_cobuchi(m: SymbolicPomdp) -> CoBuchiPomdp:
    """H for normalised general parity priorities (ALGORITHM.md 3.3)."""
    enc, groups = m.enc, m.state
    d = max(m.priority) // 2
    enc.declare([("level", bits.width_of(d + 1), True), ("top", 1, True)])
    bdd = enc.bdd
    top, top_next = enc.var("top", 0), enc.var("top", 0, primed=True)
    home = _zero(enc, groups + ("level",)) & top
    home_next = _zero(enc, groups + ("level",), primed=True) & top_next
    level_at = [enc.eq("level", i) for i in range(d + 1)]

    def dest(x: int | None) -> Bdd:
        return top_next if x is None else ~top_next & enc.eq("level", x, primed=True)

    kappa = bdd.false
    for p, states in m.priority.items():
        by_level = [bdd.false] * (d + 1)
        for i in range(d + 1):
            for x in _kernel(i, p):
                by_level[i] |= dest(x)
        kappa |= ops.rename(states, enc.priming(groups)) & bits.table(
            bdd, enc.bits("level"), by_level)
    moves = m.trans & ~top & kappa
    stay = moves & ~top_next
    to_top = ops.exist(moves & top_next, enc.vars(groups + ("level",), primed=True)) & home_next
    loop = home & home_next & bits.less_than(bdd, enc.bits("a"), m.num_actions)
    states = (m.states & ~top & bits.less_than(bdd, enc.bits("level"), d + 1)) | home
    good = home
    for i in range(1, d + 1):
        high = bdd.false
        for p, pred in m.priority.items():
            if p >= 2 * i:
                high |= pred
        good |= ~top & level_at[i] & high
    observation = tuple(states & ~top & o for o in m.observation) + (home,)

    def name_of(code: StateCode) -> str:
        *s, level, is_top = code
        if is_top:
            return TOP_NAME
        name = m.name_of(tuple(s))
        return name if level == 0 else f"{name}@{2 * level}"

    h = SymbolicPomdp(enc, m.actions, m.observations + (TOP_NAME,), groups + ("level", "top"),
                      states, m.initial & level_at[0] & ~top, stay | to_top | loop,
                      observation, {1: states & ~good, 2: good}, name_of)
    return CoBuchiPomdp(h, good)
