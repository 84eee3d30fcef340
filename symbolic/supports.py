r"""Belief supports of a base POMDP on BDDs, in the two layouts of ALGORITHM.md 6.6.

A layout has support variables S, a position variable J with K positions, and the relations

    member(S, J)              position J of support S holds a state
    step(S, J, a, S', J')     the base move from the state at (S, J) to the state at (S', J')
    trans(S, J, a, S', J')    step /\ S' = Upd(S, a, z'), z' the observation at (S', J'),
                              as a conjunction of parts
    marked[m](S, J)           member /\ the state at (S, J) satisfies the base predicate m

plus the initial support {q0} with q0's position, and the reachable supports.

* **full**: a base state is (z, j), its observation and its position in the class O^-1(z)
  (numbered over the reachable base states, K = the largest class); S = (z, y) with K bits
  y[k] "position k is in the support":

      Delta(z, j, a, z', j') = \E h, h'. At(h, z, j) /\ T(h, a, h') /\ At(h', z', j')
      Upd(z, y, a, z', y')   = /\_k (y'[k] <=> \E j. y[j] /\ Delta(z, j, a, z', k))
      Supports               = mu Y. Init \/ ((\E z, y, a. Y /\ Upd)[z', y' := z, y] /\ y != {})

  and step = Delta, trans = [Delta, Upd_0, ..., Upd_K-1] (Upd is kept as clusters of its
  K conjuncts, see :func:`set_image`), member = y[j].  (Within trans the support y' cannot be
  empty: it holds the successor j'.)
* **hybrid**: the supports are enumerated and numbered b in breadth-first order from the
  images of the base states (one relational product per reachable base state); S = b and
  J = i, the rank of a state inside its support (K = the largest support), so
  step = trans is the table (b, i) --a--> (Upd(Y_b, a, z'), rank of the successor).
* **sets** (layout (c) of issue 5): the supports are enumerated and numbered b breadth first,
  each kept as a BDD Y_b(h) over the base state's own groups h (a large support of a
  structured model is a small BDD), with one relational product per support and action:

      Img(Y, a)(h') = \E h. Y(h) /\ T(h, a, h'),   Upd(Y, a, z) = Img(Y, a) /\ O^-1(z)

  splitting the image only by the observations it meets (an index relation ObsIdx(h, z)).
  Supports are compared as BDDs (canonical, so equal sets are equal nodes).  J = h itself,
  so member(b, h) = Y_b(h), and trans = [T(h, a, h'), Next(b, a, h', b')] with
  Next = \E z. ObsIdx(h', z) /\ (b, a, z) |-> b', a table; b and b' go on top of the order.
  There are no numbered positions, hence no guess bits: this layout serves the (state,
  support) product of the reachability and Buchi objectives (ALGORITHM.md 8.2, 8.4).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from itertools import product

from . import backend, bits, ops
from .backend import Bdd
from .compile import StateCode, SymbolicPomdp
from .encoding import Encoding
from .ops import reachable

from .layouts import SUPPORT_LAYOUTS as LAYOUTS

CLUSTER_NODES = 10_000
"""Largest conjunction of per-bit parts of a set image kept as one part (measured on the
paper's 4x4 and 5x5 grids: 1 part per bit was 3-6 times slower, one monolithic part 2-4
times slower)."""


@dataclass(frozen=True)
class SupportLayout:
    """Supports of ``base`` in one layout (see the module docstring for the relations).

    ``position`` are the hidden groups J (one group of ``positions`` values, or the base
    state's own groups in the sets layout).  ``rounds`` is the number of breadth-first layers
    of supports.  ``describe(values)`` takes the values of the support groups ``support`` (as
    ``Encoding.rows`` decodes them) and returns the support's observation and its states by
    position (in the sets layout at most LABEL_STATES of them); ``observation_of(values)``
    the observation alone, ``size_of(values)`` the number of states.
    """

    name: str
    base: SymbolicPomdp
    support: tuple[str, ...]
    position: tuple[str, ...]
    positions: int
    member: Bdd
    step: Bdd
    trans: tuple[Bdd, ...]
    marked: Mapping[str, Bdd]
    initial: Bdd
    supports: Bdd
    num_supports: int
    max_support: int
    rounds: int
    describe: Callable[[tuple[int, ...]], tuple[int, dict[int, StateCode]]]
    observation_of: Callable[[tuple[int, ...]], int]
    size_of: Callable[[tuple[int, ...]], int]

    @property
    def enc(self) -> Encoding:
        return self.base.enc


def reachable_states(base: SymbolicPomdp) -> Bdd:
    r"""mu X. Init \/ (\E h, a. X /\ T)[h' := h]."""
    enc = base.enc
    qvars = enc.vars(base.state) | enc.vars(["a"])
    unprime = enc.unpriming(base.state)
    return reachable(base.initial, lambda x: ops.image(base.trans, x, qvars, unprime))[0]


def set_image(enc: Encoding, position: str, source: str, target: str,
              step: Bdd, width: int) -> tuple[Bdd, ...]:
    r"""The parts target'[k] <=> \E J. source[J] /\ step(..., J, ..., J' = k), k < width,
    conjoined into clusters of at most CLUSTER_NODES nodes.

    Their conjunction is the image of the set of positions ``source`` under ``step`` as the
    primed set group ``target`` (the belief update for y, the forced set for r).  It is kept
    in clusters: their product grows exponentially with the spread of the successor
    positions (240k nodes for K = 72 on the paper's 5x5 grid), while relational products
    with one part per bit cost one call per bit.
    """
    at = bits.table(enc.bdd, enc.bits(position), [enc.var(source, k) for k in range(width)])
    j_vars, j_next = enc.vars([position]), enc.bits(position, primed=True)
    return ops.cluster(tuple(enc.var(target, k, primed=True).equiv(
        ops.relprod(at, ops.cofactor(step, bits.literals(j_next, k)), j_vars))
        for k in range(width)), CLUSTER_NODES)


def layout(name: str, base: SymbolicPomdp, marks: Mapping[str, Bdd],
           guesses: bool) -> SupportLayout:
    """The supports of ``base`` in layout ``name`` (one of LAYOUTS); with ``guesses``
    the groups of the guess product (phase, r, rho) are declared with them."""
    builders = {"full": full_layout, "hybrid": hybrid_layout, "sets": sets_layout}
    if name not in builders:
        raise ValueError(f"unknown layout {name!r}; expected one of {', '.join(LAYOUTS)}")
    return builders[name](base, marks, guesses)


def _declare(enc: Encoding, support: list[tuple[str, int, bool]], position: tuple[str, int],
             sets: list[tuple[str, int, bool]], guesses: bool, width: int) -> None:
    """Belief groups: phase, the support groups, the position, then the set groups (with
    r and rho when ``guesses``) interleaved bit by bit (ALGORITHM.md 6.6)."""
    if guesses:
        enc.declare([("phase", 1, True)])
    for group in support:
        enc.declare([group])
    enc.declare([(position[0], position[1], True)])
    if guesses:
        sets = sets + [("r", width, True), ("rho", width, False)]
    if sets:
        enc.declare(sets)


def _state(enc: Encoding, groups: tuple[str, ...], code: StateCode) -> Bdd:
    u = enc.bdd.true
    for group, value in zip(groups, code, strict=True):
        u &= enc.eq(group, value)
    return u


def full_layout(base: SymbolicPomdp, marks: Mapping[str, Bdd], guesses: bool) -> SupportLayout:
    """Layout (a) of the module docstring."""
    enc, bdd, h = base.enc, base.enc.bdd, base.state
    reach = reachable_states(base)
    classes = [sorted(enc.rows(reach & o, h)) for o in base.observation]
    width = max(len(c) for c in classes)
    _declare(enc, [("z", bits.width_of(len(classes)), True)], ("j", bits.width_of(width)),
             [("y", width, True)], guesses, width)
    columns = enc.concat(h) + enc.bits("j")
    widths = enc.widths(h) + (len(enc.bits("j")),)
    at = bits.table(bdd, enc.bits("z"), [
        bits.from_values(bdd, columns, [bits.pack(code + (k,), widths)
                                        for k, code in enumerate(c)]) for c in classes])
    at_next = ops.rename(at, enc.priming(h + ("z", "j")))
    delta = ops.relprod(ops.relprod(at, base.trans, enc.vars(h)), at_next,
                        enc.vars(h, primed=True))
    member = bits.table(bdd, enc.bits("j"), [enc.var("y", k) for k in range(width)])
    upd = set_image(enc, "j", "y", "y", delta, width)
    update = ops.Relation.of(*upd)
    nonempty = bits.at_least(bdd, enc.bits("y"), 1)
    [(z0, j0)] = enc.rows(ops.relprod(at, base.initial, enc.vars(h)), ["z", "j"])
    start = enc.eq("z", z0) & enc.set_eq("y", [j0])
    supports, rounds = reachable(start, lambda x: nonempty & ops.rename(
        ops.chain(x, update, enc.vars(["z", "y", "a"])), enc.unpriming(["z", "y"])))
    largest = 1
    while supports & bits.at_least(bdd, enc.bits("y"), largest + 1) != bdd.false:
        largest += 1
    count = int(bdd.count(supports, nvars=len(enc.vars(["z", "y"]))))

    def describe(values: tuple[int, ...]) -> tuple[int, dict[int, StateCode]]:
        z, y = values
        return z, {k: classes[z][k] for k in sorted(bits.positions(y, width))}

    marked = {m: ops.relprod(at, pred, enc.vars(h)) & member for m, pred in marks.items()}
    return SupportLayout("full", base, ("z", "y"), ("j",), width, member, delta, (delta, *upd),
                         marked, start & enc.eq("j", j0), supports, count, largest, rounds,
                         describe, lambda values: values[0],
                         lambda values: bin(values[1]).count("1"))


def hybrid_layout(base: SymbolicPomdp, marks: Mapping[str, Bdd],
                  guesses: bool) -> SupportLayout:
    """Layout (b) of the module docstring."""
    enc, bdd, h = base.enc, base.enc.bdd, base.state
    reach = reachable_states(base)
    obs_of = {code: z for z, o in enumerate(base.observation) for code in enc.rows(reach & o, h)}
    images: dict[StateCode, list[list[StateCode]]] = {}

    def succ(q: StateCode) -> list[list[StateCode]]:
        """Succ(q, a) for every action a, read off the image of {q}."""
        if q not in images:
            row: list[list[StateCode]] = [[] for _ in base.actions]
            image = ops.relprod(_state(enc, h, q), base.trans, enc.vars(h))
            for values in enc.rows(image, ["a"] + [(g, True) for g in h]):
                row[values[0]].append(values[1:])
            images[q] = row
        return images[q]

    [q0] = enc.rows(base.initial, h)
    supports: list[tuple[StateCode, ...]] = [(q0,)]
    index, depth = {(q0,): 0}, [1]                         # depth: breadth-first layer
    moves: list[list[list[list[tuple[int, int]]]]] = []   # moves[b][i][a] = [(b', i'), ...]
    for here, support in enumerate(supports):              # grows: breadth-first
        nexts = []
        for a in range(base.num_actions):
            pieces: dict[int, set[StateCode]] = {}
            for q in support:
                for t in succ(q)[a]:
                    pieces.setdefault(obs_of[t], set()).add(t)
            where = {}
            for piece in map(tuple, map(sorted, pieces.values())):
                b = index.setdefault(piece, len(supports))
                if b == len(supports):
                    supports.append(piece)
                    depth.append(depth[here] + 1)
                where.update({t: (b, i) for i, t in enumerate(piece)})
            nexts.append(where)
        moves.append([[[nexts[a][t] for t in succ(q)[a]] for a in range(base.num_actions)]
                      for q in support])
    width = max(map(len, supports))
    _declare(enc, [("b", bits.width_of(len(supports)), True)], ("i", bits.width_of(width)),
             [], guesses, width)
    b_bits, i_bits, a_bits = enc.bits("b"), enc.bits("i"), enc.bits("a")
    targets = enc.concat(["b", "i"], primed=True)
    widths = enc.widths(["b", "i"])
    cache: dict[frozenset[tuple[int, int]], Bdd] = {}

    def towards(rows: list[tuple[int, int]]) -> Bdd:
        key = frozenset(rows)
        if key not in cache:
            cache[key] = bits.from_values(bdd, targets, [bits.pack(r, widths) for r in key])
        return cache[key]

    step = bits.table(bdd, b_bits, [
        bits.table(bdd, i_bits, [bits.table(bdd, a_bits, [towards(rows) for rows in per_a])
                                 for per_a in per_i]) for per_i in moves])
    sizes = {n: bits.less_than(bdd, i_bits, n) for n in set(map(len, supports))}
    member = bits.table(bdd, b_bits, [sizes[len(s)] for s in supports])
    marked = {}
    for m, pred in marks.items():
        chosen = set(enc.rows(reach & pred, h))
        marked[m] = bits.from_values(bdd, enc.concat(["b", "i"]), [
            bits.pack((b, i), widths) for b, s in enumerate(supports)
            for i, q in enumerate(s) if q in chosen])

    def describe(values: tuple[int, ...]) -> tuple[int, dict[int, StateCode]]:
        support = supports[values[0]]
        return obs_of[support[0]], dict(enumerate(support))

    return SupportLayout("hybrid", base, ("b",), ("i",), width, member, step, (step,), marked,
                         enc.eq("b", 0) & enc.eq("i", 0), bits.less_than(bdd, b_bits,
                                                                          len(supports)),
                         len(supports), width, depth[-1], describe,
                         lambda values: obs_of[supports[values[0]][0]],
                         lambda values: len(supports[values[0]]))


LABEL_STATES = 5
"""The sets layout names the states of a support in a controller label up to this many, and
gives their number beyond (decoding the states of every node cost more than solving, on
supports of thousands of states)."""
SETS_INDEX_BITS = 32
"""Width of the support index b of the sets layout, declared before the supports are known
(unused high bits cost nothing: they are 0 in every BDD)."""


def sets_layout(base: SymbolicPomdp, marks: Mapping[str, Bdd], guesses: bool) -> SupportLayout:
    """Layout (c) of the module docstring (no guesses)."""
    if guesses:
        raise ValueError("the sets layout has no guess bits; use the hybrid or full layout")
    enc, bdd, h = base.enc, base.enc.bdd, base.state
    enc.declare([("b", SETS_INDEX_BITS, True)])
    enc.declare([("zo", bits.width_of(len(base.observation)), False)])
    backend.move_to_top(bdd, [v for pair in zip(enc.bits("b"), enc.bits("b", primed=True))
                              for v in pair] + list(enc.bits("zo")))
    obs_index = bdd.false
    for z, o in enumerate(base.observation):
        obs_index |= o & enc.eq("zo", z)
    found = _enumerate_sets(base, obs_index)
    supports = found.supports
    w = bits.width_of(len(supports))         # the index bits in use: the others are 0
    b_now, b_next = enc.bits("b")[-w:], enc.bits("b", primed=True)
    tail = enc.widths(["zo", "a"])
    next_table = bdd.cube({name: False for name in b_next[:-w]}) & bits.from_values(
        bdd, [v for pair in zip(b_now, b_next[-w:]) for v in pair] + list(enc.concat(["zo", "a"])),
        [bits.interleave(b, b2, w) << sum(tail) | bits.pack((z, a), tail)
         for (b, a, z), b2 in found.nexts.items()])   # in the variable order: b b', zo, a
    upd = ops.relprod(ops.rename(obs_index, enc.priming(h)), next_table, enc.vars(["zo"]))
    member = bits.table(bdd, enc.bits("b"), supports)
    marked = {m: member & pred for m, pred in marks.items()}
    observation_at = found.observation

    def describe(values: tuple[int, ...]) -> tuple[int, dict[int, StateCode]]:
        b = values[0]
        shown = sorted(enc.rows(supports[b], h)) if sizes[b] <= LABEL_STATES else []
        return observation_at[b], dict(enumerate(shown))

    sizes = [int(bdd.count(y, nvars=len(enc.vars(h)))) for y in supports]
    largest = max(sizes)
    return SupportLayout("sets", base, ("b",), h, 0, member, base.trans & upd,
                         (base.trans, upd), marked, enc.eq("b", 0) & base.initial,
                         bits.less_than(bdd, enc.bits("b"), len(supports)), len(supports),
                         largest, found.layers, describe, lambda values: observation_at[values[0]],
                         lambda values: sizes[values[0]])


@dataclass(frozen=True)
class _Sets:
    """Supports Y_b (BDDs over h), their observations, the table (b, a, z) |-> b', layers."""

    supports: list[Bdd]
    observation: list[int]
    nexts: dict[tuple[int, int, int], int]
    layers: int


def _enumerate_sets(base: SymbolicPomdp, obs_index: Bdd) -> _Sets:
    r"""The reachable supports breadth first from {q0}, a layer at a time: with the layer as
    L(b, h) = \/_b (b = code /\ Y_b(h)) (b, then zo, then a on top of the order),

        Pieces(b, a, zo, h') = \E h. L(b, h) /\ T(h, a, h') /\ ObsIdx(h', zo)

    is one relational product for the whole layer, and its cofactors below (b, zo, a) are the
    successor supports Upd(Y_b, a, z) in the primed copy, canonical, so new supports are
    found by a dictionary lookup of the node."""
    enc, bdd, h = base.enc, base.enc.bdd, base.state
    h_vars, unprime = enc.vars(h), enc.unpriming(h)
    index_next = ops.rename(obs_index, enc.priming(h))
    top = enc.vars(["b", "zo", "a"])
    [(z0,)] = enc.rows(ops.relprod(base.initial, obs_index, h_vars), ["zo"])
    supports, observation = [base.initial], [z0]
    index = {ops.rename(base.initial, enc.priming(h)): 0}
    nexts: dict[tuple[int, int, int], int] = {}
    lo, hi, layers = 0, 1, 0
    while lo < hi:
        layers += 1
        if hi > 1 << SETS_INDEX_BITS:
            raise ValueError(f"more than 2^{SETS_INDEX_BITS} belief supports")
        layer = bits.table_from(bdd, enc.bits("b"), lo, supports[lo:hi])
        columns = (enc.bits("b")[-bits.width_of(hi):], enc.bits("a"), enc.bits("zo"))
        pieces = ops.relprod(layer, base.trans, h_vars) & index_next
        for cube, piece in backend.cofactors(pieces, top):
            target = index.get(piece)
            for b, a, z in product(*(bits.expand(cube, names) for names in columns)):
                if target is None:
                    target = index[piece] = len(supports)
                    supports.append(ops.rename(piece, unprime))
                    observation.append(z)
                nexts[(b, a, z)] = target
        lo, hi = hi, len(supports)
    return _Sets(supports, observation, nexts, layers)
