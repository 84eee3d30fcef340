r"""Almost-sure reachability and Buchi without listing belief supports (ANTICHAIN.md 1-4).

The fixpoints of ALGORITHM.md 6.9 on the (state, support) product (8.2, 8.4), with every
family of supports kept downward closed.  Order (s, Y') <= (s, Y) iff Y' is a subset of Y:
Upd(Y, a, z) = Post(Y, a) /\ C_z is monotone in Y, so every inner and outer iterate is
downward closed, and the outer iterate Z is kept per observation class c as the antichain
Z[c] of its maximal supports, each a BDD over the model's own state variables.  A set X of
product states is a union of *blocks* (Y, P), P a subset of Y, standing for

    down(Y, P) = {(s, Y') | Y' subset of Y, s in Y' /\ P}.

Two preimages do all the work (T_a(h, h') the transition relation of action a):

    PreE_a(P)      = \E h'. T_a(h, h') /\ P(h')            (some a-successor in P)
    PreA_{a,z}(M)  = ~PreE_a(C_z /\ ~M)                    (all a-successors in C_z lie in M)

and Upd(Y, a, z) is a subset of M iff Y is a subset of PreA_{a,z}(M).  The operators, each
exact on these representations:

* AllowMax(c, a) = max { M /\ (/\_{z in succ(c, a)} F_z) : M in Z[c], F_z in Phi_z },
  Phi_z = {PreA_{a,z}(M') : M' in Z[z]} (or {PreA_{a,z}(0)} when Z[z] is empty): a is allowed
  at Y in Z iff Y lies inside an element of AllowMax(c, a).
* base blocks: (M, M /\ T) for M in Z[c] (reach); (A, A /\ T) for A in AllowMax(c, a), any a
  (Buchi: a target counts only where some action keeps Z);
* Apre of a block (Y_j, P_j) of class z: for each (c, a) with z in succ(c, a) and each A in
  AllowMax(c, a), the block (Y, Y /\ PreE_a(P_j)) with Y = A /\ PreA_{a,z}(Y_j);
* ObsCover: Z'[c] = max {Y inside some M in Z[c] | every s in Y lies in P_j of a block j
  with Y inside Y_j}, by refinement (:meth:`_Solver.cover`).

    Z* = nu Z. ObsCover( mu X. Base(Z) \/ Apre(Z, X) ),   Z_0[c] = {C_c /\ CanReach(T)}

The verdict is YES iff {s0} lies inside an element of Z*[O(s0)]; a support Y of class c is
winning iff it lies inside an element of Z*[c] (the set of all supports and the set of
reachable ones are both closed under Upd, so the backward computation over all supports
gives every reachable support its status).  The last round's blocks, with the rank, action
and parent each was made from, and the allowed antichains form the certificate checked by
:mod:`symbolic.certificate`.

Worklist order and pruning (ANTICHAIN.md 4): blocks are expanded largest P first, then
largest Y; a new block whose P is covered by the blocks above it (Y inside Y_k) is dropped,
blocks it dominates (Y_k inside Y, P_k inside P) are no longer expanded or used for
covering; sizes (BDD counts) filter subset tests; preimages are memoised.
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace

from .budget import OverBudget
from . import ops
from .backend import Bdd
from .certificate import Block, Certificate
from .compile import SymbolicPomdp

Antichains = tuple[tuple[Bdd, ...], ...]
"""Per observation class, the maximal elements of a downward-closed family of supports."""


@dataclass(frozen=True)
class AntichainWinning:
    """The certificate (Z*, AllowMax*(c, a) at Z*, the last round's blocks) and the work
    done (``stats``)."""

    certificate: Certificate
    stats: dict[str, int] = field(default_factory=dict)


EXACT_STATES = 1 << 14
"""Observation classes of at most this many states keep every support also as a bitmask
over the class, so that subset tests, sizes and unions are integer operations; larger
classes use BDD tests after a size test."""


PROGRESS_EVERY = 200
"""Blocks expanded between two progress reports (one also after every outer round)."""


class _Signatures:
    r"""sig(Y), for a support Y of a class c of at most EXACT_STATES states, is Y as a
    bitmask over the states of C_c, bit k for the k-th state of C_c in the order of the
    BDD's variables (so sig(Y) \subseteq sig(Y') iff Y \subseteq Y'); for a larger class 0.

    With h_i the i-th state bit in the variable order and f_0, f_1 the cofactors by it,

        mask(u, C, i) = mask(u_0, C_0, i+1) | mask(u_1, C_1, i+1) << #C_0     (#: states)

    computed by one descent of u and C together, memoised on (u, C, i)."""

    def __init__(self, m: SymbolicPomdp, classes: tuple[Bdd, ...]) -> None:
        bdd = m.enc.bdd
        self.classes, self.true, self.false = classes, bdd.true, bdd.false
        self.order = sorted(m.enc.vars(m.state), key=bdd.level_of_var)
        self.level = {v: i for i, v in enumerate(self.order)}
        self._counts: dict[tuple[Bdd, int], int] = {}
        self._masks: dict[tuple[Bdd, Bdd, int], int] = {}
        self._memo: dict[tuple[int, Bdd], int] = {}
        self.exact = [self._count(cc, 0) <= EXACT_STATES for cc in classes]

    def of(self, c: int, u: Bdd) -> int:
        """sig(u /\\ C_c)."""
        if not self.exact[c]:
            return 0
        mask = self._memo.get((c, u))
        if mask is None:
            cc = self.classes[c]
            mask = self._memo[(c, u)] = self._mask(u & cc, cc, 0)
        return mask

    def _cofactors(self, f: Bdd, i: int) -> tuple[Bdd, Bdd]:
        if f == self.true or f == self.false or self.level[f.var] > i:
            return f, f
        low, high = f.low, f.high
        return (~low, ~high) if f.negated else (low, high)

    def _count(self, c: Bdd, i: int) -> int:
        """The assignments of the state bits from the i-th on that satisfy c."""
        if c == self.false:
            return 0
        if c == self.true:
            return 1 << (len(self.order) - i)
        key = (c, i)
        n = self._counts.get(key)
        if n is None:
            low, high = self._cofactors(c, i)
            n = self._counts[key] = self._count(low, i + 1) + self._count(high, i + 1)
        return n

    def _mask(self, u: Bdd, c: Bdd, i: int) -> int:
        if u == self.false:
            return 0
        if u == c:
            return (1 << self._count(c, i)) - 1
        key = (u, c, i)
        mask = self._masks.get(key)
        if mask is None:
            (u0, u1), (c0, c1) = self._cofactors(u, i), self._cofactors(c, i)
            mask = self._masks[key] = (self._mask(u0, c0, i + 1)
                                       | self._mask(u1, c1, i + 1) << self._count(c0, i + 1))
        return mask


class _Solver:
    """The preimages of one model, memoised, and the operators of the module docstring."""

    def __init__(self, m: SymbolicPomdp, target: Bdd, alive: Bdd, buchi: bool,
                 progress: Callable[[dict[str, int]], None] | None,
                 deadline: float | None = None) -> None:
        enc = m.enc
        self.deadline = deadline
        self.m, self.bdd, self.target, self.buchi = m, enc.bdd, target, buchi
        self.progress = progress
        self.nvars = len(enc.vars(m.state))
        self.primed = enc.vars(m.state, primed=True)
        self.to_next = enc.priming(m.state)
        self.classes = tuple(m.observation)
        self.alive = alive
        a_bits = enc.bits("a")
        self.trans = tuple(
            ops.cofactor(m.trans, {b: bool(k >> (len(a_bits) - 1 - i) & 1)
                                   for i, b in enumerate(a_bits)})
            for k in range(m.num_actions))
        self._pre_e: dict[tuple[int, Bdd], Bdd] = {}
        self._sizes: dict[Bdd, int] = {}
        self.sig = _Signatures(m, self.classes)
        self.stats = {"outer_rounds": 0, "inner_rounds": 0, "blocks": 0, "peak_blocks": 0,
                      "antichain_elements": 0, "refinements": 0, "subset_tests": 0,
                      "preimages": 0}
        self.succ = self._successor_classes()
        self.preds: dict[int, list[tuple[int, int]]] = {z: [] for z in range(len(self.classes))}
        for (c, a), targets in self.succ.items():
            for z in targets:
                self.preds[z].append((c, a))

    # -- sets -------------------------------------------------------------------------------

    def size(self, c: int, u: Bdd) -> int:
        if self.sig.exact[c]:
            return self.sig.of(c, u).bit_count()
        n = self._sizes.get(u)
        if n is None:
            n = self._sizes[u] = int(self.bdd.count(u, nvars=self.nvars))
        return n

    def subset(self, c: int, u: Bdd, v: Bdd) -> bool:
        """u is a subset of v, both supports of class c (signatures, sizes, then BDDs)."""
        if self.sig.of(c, u) & ~self.sig.of(c, v):
            return False
        if self.sig.exact[c]:
            return True
        return self._bdd_subset(c, u, v)

    def _bdd_subset(self, c: int, u: Bdd, v: Bdd) -> bool:
        if self.size(c, u) > self.size(c, v):
            return False
        self.stats["subset_tests"] += 1
        return u & ~v == self.bdd.false

    def maximal(self, c: int, family: Iterable[Bdd]) -> tuple[Bdd, ...]:
        """The maximal non-empty elements of ``family`` (largest first; duplicates once)."""
        kept: list[Bdd] = []
        unique = [u for u in dict.fromkeys(family) if u != self.bdd.false]
        for u in sorted(unique, key=lambda u: self.size(c, u), reverse=True):
            if not any(self.subset(c, u, v) for v in kept):
                kept.append(u)
        return tuple(kept)

    def pre_e(self, a: int, p: Bdd) -> Bdd:
        r"""PreE_a(P) = \E h'. T_a(h, h') /\ P(h')."""
        key = (a, p)
        u = self._pre_e.get(key)
        if u is None:
            self.stats["preimages"] += 1
            u = self._pre_e[key] = ops.relprod(self.trans[a], ops.rename(p, self.to_next),
                                               self.primed)
        return u

    def pre_a(self, a: int, z: int, m: Bdd) -> Bdd:
        r"""PreA_{a,z}(M) = ~PreE_a(C_z /\ ~M) (within the model's states)."""
        return self.m.states & ~self.pre_e(a, self.classes[z] & ~m)

    def _successor_classes(self) -> dict[tuple[int, int], tuple[int, ...]]:
        """succ(c, a): the classes that some a-successor of a state of C_c lies in."""
        into = {(a, z): self.pre_e(a, cz) for a in range(len(self.trans))
                for z, cz in enumerate(self.classes)}
        return {(c, a): tuple(z for z in range(len(self.classes))
                              if cc & into[(a, z)] != self.bdd.false)
                for c, cc in enumerate(self.classes) for a in range(len(self.trans))}

    # -- operators --------------------------------------------------------------------------

    def allow_max(self, z_sets: Antichains, c: int, a: int) -> tuple[Bdd, ...]:
        """AllowMax(c, a) at Z (module docstring): the meet of the antichains Z[c] and Phi_z
        over z in succ(c, a), classes with fewer elements first; an element x inside some
        F of Phi_z stays whole (its meets with the others lie inside x), only the others
        split into their meets x /\\ F."""
        acc = z_sets[c]
        for z in sorted(self.succ[(c, a)], key=lambda z: len(z_sets[z])):
            if not acc:
                break
            phi = [self.pre_a(a, z, m2) for m2 in z_sets[z]] or [self.pre_a(a, z, self.bdd.false)]
            meet: list[Bdd] = []
            for x in acc:
                if any(self.subset(c, x, f) for f in phi):
                    meet.append(x)
                else:
                    meet += (x & f for f in phi)
            acc = self.maximal(c, meet)
        return acc

    def inner(self, z_sets: Antichains, allowed: dict[tuple[int, int], tuple[Bdd, ...]]
              ) -> tuple[list[Block], list[int]]:
        """mu X. Base(Z) \\/ Apre(Z, X) as blocks, by a worklist (largest P, then Y, first):
        every block made, and the numbers of those not dominated (X is their union)."""
        blocks: list[Block] = []
        live: list[list[int]] = [[] for _ in self.classes]     # blocks not dominated, by class
        dominated: set[int] = set()
        heap: list[tuple[int, int, int]] = []

        ysig: list[int] = []
        psig: list[int] = []

        def add(block: Block) -> None:
            """Keep ``block`` unless the blocks above it (Y inside Y_k) cover its P; stop
            using the blocks it dominates (Y_k inside Y, P_k inside P)."""
            c, y, p = block.cls, block.y, block.p
            ys, ps, exact = self.sig.of(c, y), self.sig.of(c, p), self.sig.exact[c]
            above, above_sig = self.bdd.false, 0
            for k in live[c]:
                if not ys & ~ysig[k] and (exact or self._bdd_subset(c, y, blocks[k].y)):
                    above_sig |= psig[k]
                    if not exact:
                        above |= blocks[k].p
            if (not ps & ~above_sig) if exact else p & ~above == self.bdd.false:
                return
            j = len(blocks)
            blocks.append(block)
            ysig.append(ys)
            psig.append(ps)
            keep = []
            for k in live[c]:
                if not ysig[k] & ~ys and not psig[k] & ~ps and (exact or (
                        self._bdd_subset(c, blocks[k].y, y)
                        and self._bdd_subset(c, blocks[k].p, p))):
                    dominated.add(k)
                else:
                    keep.append(k)
            live[c] = keep + [j]
            heapq.heappush(heap, (-self.size(c, p), -self.size(c, y), j))
            self.stats["peak_blocks"] = max(self.stats["peak_blocks"], len(blocks) - len(dominated))

        for c in range(len(self.classes)):
            bases = (self.maximal(c, (u for a in range(len(self.trans)) for u in allowed[(c, a)]))
                     if self.buchi else z_sets[c])
            for y in bases:
                if y & self.target != self.bdd.false:
                    add(Block(c, y, y & self.target, 0))
        while heap:
            self._on_time()
            *_, j = heapq.heappop(heap)
            if j in dominated:
                continue
            self.stats["inner_rounds"] += 1
            if self.progress is not None and self.stats["inner_rounds"] % PROGRESS_EVERY == 0:
                self.progress(dict(self.stats, blocks=len(blocks)))
            parent = blocks[j]
            for c, a in self.preds[parent.cls]:
                if not allowed[(c, a)]:
                    continue
                inside = self.pre_a(a, parent.cls, parent.y)
                reach = self.pre_e(a, parent.p)
                for wide in allowed[(c, a)]:
                    y = wide & inside
                    if y == self.bdd.false:
                        continue
                    p = y & reach
                    if p != self.bdd.false:
                        add(Block(c, y, p, parent.rank + 1, a, j))
        self.stats["blocks"] = len(blocks)
        return blocks, sorted(j for row in live for j in row)

    def cover(self, c: int, m: Bdd, blocks: list[Block]) -> tuple[Bdd, ...]:
        """The maximal Y inside M every state of which lies in P_j of a block j of class c
        with Y inside Y_j (ObsCover by refinement, ANTICHAIN.md 3).

        refine(Y): shrink Y to the union U of the P_j; G = the states of Y in some P_j with
        Y inside Y_j; if G = Y, Y itself; otherwise the maximal elements of {G} and of
        refine(Y /\\ Y_j) over the maximal containers Y /\\ Y_j of the blocks with Y not
        inside Y_j whose P_j holds a state of Y - G (a covered Y' inside Y either lies in G
        or needs such a block, and then lies in Y /\\ Y_j, which is smaller than Y)."""
        mine = [b for b in blocks if b.cls == c]
        union = self.bdd.false
        for b in mine:
            union |= b.p
        memo: dict[Bdd, tuple[Bdd, ...]] = {}

        def refine(y: Bdd) -> tuple[Bdd, ...]:
            y &= union
            if y == self.bdd.false:
                return ()
            if y in memo:
                return memo[y]
            self.stats["refinements"] += 1
            self._on_time()
            good = self.bdd.false
            for b in mine:
                if self.subset(c, y, b.y):
                    good |= b.p
            good &= y
            if good == y:
                memo[y] = (y,)
                return memo[y]
            bad = y & ~good
            containers = self.maximal(c, (y & b.y for b in mine if b.p & bad != self.bdd.false
                                          and not self.subset(c, y, b.y)))
            found = [good] + [u for x in containers for u in refine(x)]
            memo[y] = self.maximal(c, found)
            return memo[y]

        return refine(m)

    def _on_time(self) -> None:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise OverBudget(self.stats)

    def solve(self) -> AntichainWinning:
        z_sets: Antichains = tuple(
            self.maximal(c, [cc & self.alive]) for c, cc in enumerate(self.classes))
        while True:
            self.stats["outer_rounds"] += 1
            allowed = {(c, a): self.allow_max(z_sets, c, a)
                       for c in range(len(self.classes)) for a in range(len(self.trans))}
            blocks, live = self.inner(z_sets, allowed)
            used = [blocks[j] for j in live]
            nxt = tuple(self.maximal(c, (u for m in z_sets[c] for u in self.cover(c, m, used)))
                        for c in range(len(self.classes)))
            self.stats["antichain_elements"] = sum(map(len, nxt))
            if self.progress is not None:
                self.progress(dict(self.stats))
            if [set(x) for x in nxt] == [set(x) for x in z_sets]:
                return AntichainWinning(Certificate("buchi" if self.buchi else "reach", z_sets,
                                                    allowed, _with_ancestors(blocks, live)),
                                        dict(self.stats))
            z_sets = nxt


def _with_ancestors(blocks: list[Block], chosen: list[int]) -> tuple[Block, ...]:
    """The ``chosen`` blocks and the parents they were made from, transitively, renumbered
    in their order (a parent comes before its children)."""
    keep, stack = set(chosen), list(chosen)
    while stack:
        parent = blocks[stack.pop()].parent
        if parent is not None and parent not in keep:
            keep.add(parent)
            stack.append(parent)
    order = sorted(keep)
    number = {j: i for i, j in enumerate(order)}
    return tuple(replace(blocks[j], parent=None if blocks[j].parent is None
                         else number[blocks[j].parent]) for j in order)


def solve_antichain(m: SymbolicPomdp, target: Bdd, alive: Bdd, buchi: bool,
                    progress: Callable[[dict[str, int]], None] | None = None,
                    budget_s: float | None = None) -> AntichainWinning:
    """Z* of Reach(T) (``buchi`` False, T absorbing) or Buchi(T) on the (state, support)
    product of ``m``, starting from the supports inside ``alive`` (the states with a path to
    T); ``progress`` hears the statistics after every outer round.  With ``budget_s``,
    :class:`OverBudget` is raised once that many seconds have passed."""
    deadline = None if budget_s is None else time.perf_counter() + budget_s
    return _Solver(m, target, alive, buchi, progress, deadline).solve()


def winning_support(cert: Certificate, c: int, y: Bdd) -> bool:
    """Y (a support of class c) is winning: it lies inside an element of Z*[c]."""
    false = y.bdd.false
    return any(y & ~m == false for m in cert.region[c])
