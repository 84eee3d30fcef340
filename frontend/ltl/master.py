"""Phase 2 of the translator: the Master Theorem, for leaves outside the phase-1 fragment.

Esparza, Křetínský and Sickert, "A Unified Translation of Linear Temporal Logic to
omega-Automata", J. ACM 67(6), 2020 (the definitions below follow the paper and its Isabelle
formalisation, AFP entry ``LTL_Master_Theorem``).  For an NNF formula phi, mu(phi) is the set
of its subformulas with a least-fixpoint operator (``F``, ``U``, ``M``) and nu(phi) those with a
greatest-fixpoint operator (``G``, ``W``, ``R``).

**Advice functions.**  For X a set of mu-subformulas, f[X]nu is the *safety* formula obtained
by replacing, outermost first, ``a U b`` by ``a[X]nu W b[X]nu`` if it is in X and by ff
otherwise, ``a M b`` by ``a[X]nu R b[X]nu`` or ff, ``F a`` by tt or ff (``F a = tt U a``), and
keeping every other operator (``X``, ``G``, ``W``, ``R``, ``&``, ``|``) with advised operands.
Dually, for Y a set of nu-subformulas, f[Y]mu is the *co-safety* formula that replaces
``a W b`` by tt if it is in Y and by ``a[Y]mu U b[Y]mu`` otherwise, ``a R b`` by tt or
``a[Y]mu M b[Y]mu``, ``G a`` by tt or ff, and keeps ``X F U M & |``.

**Master Theorem.**  w |= phi iff there are X in mu(phi) and Y in nu(phi) with

1. w[i..] |= af(phi, w[0..i))[X]nu for some i,
2. w |= G F (psi[Y]mu) for every psi in X,
3. w |= F G (psi[X]nu) for every psi in Y.

Condition 1 holds for i as soon as it holds for a smaller i (af(f[X]nu, s) implies
af(f, s)[X]nu), and so does condition 3 in the form "w[i..] |= G P" with P the conjunction of
the psi[X]nu.  So 1 and 3 together are one co-Buchi monitor with restarts: it follows the
safety formula af(phi, w[0..i))[X]nu & G P from some i, and when that becomes ff it emits its
colour and restarts from the current af-state of phi; accept ``Fin``.  Condition 2 is one
``GF`` monitor (:class:`frontend.ltl.monitors.InfinitelyOften`) per distinct formula
psi[Y]mu, accept ``Inf``.  The leaf's condition is the disjunction over the pairs (X, Y) of
``Fin(restart colour) & Inf(GF colours)``: an Emerson-Lei condition.

**Which pairs.**  As in Owl's symmetric construction (``owl.translations.mastertheorem.
Selector``), the sets are drawn from the fixpoints *in the scope of a G*: walking down from
phi, the operand of ``G``, the right operand of ``R`` and the left operand of ``W`` are
G-scoped, and every ``F``, ``U`` or ``M`` met in a G-scoped position contributes all of its
fixpoint subformulas.  X and Y are the mu- and nu-formulas of a subset of those that could be
the formulas f with w |= G F f, respectively w |= F G f, for one word w (:func:`consistent`):
the proof of the theorem uses exactly those sets.  Pairs that cannot hold (some psi[Y]mu = ff,
P = ff, or G P contradicting a G F formula) and pairs whose language lies inside another's by
monotonicity (:func:`dominates`) add nothing and are dropped.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from almostsure.frontend.ltl.after import Letter, canonical, step
from almostsure.frontend.automata.emerson_lei import Fin, Inf, acc_and, acc_or
from almostsure.frontend.ltl.monitors import NONE, InfinitelyOften, Monitor, State
from almostsure.frontend.ltl.nnf import (AND, FALSE, GREATEST, LEAST, OR, TRUE, F, G, M, Node, R, U, W, X,
                              conj, eventually, globally, is_eventual, is_universal, negate,
                              rebuild, release, show, strong_release, subformulas, until,
                              weak_until)


def weaken(node: Node, mu: frozenset[Node]) -> Node:
    """node[X]nu for the set ``mu`` = X of mu-subformulas (module docstring)."""
    memo = node.cache.setdefault("weaken", {})
    result = memo.get(mu)
    if result is None:
        result = _weaken(node, mu)
        memo[mu] = result
    return result


def _weaken(node: Node, mu: frozenset[Node]) -> Node:
    op = node.op
    if op not in LEAST:
        return rebuild(node, (weaken(arg, mu) for arg in node.args)) if node.args else node
    if node not in mu:
        return FALSE
    if op == F:
        return TRUE
    left, right = (weaken(arg, mu) for arg in node.args)
    return weak_until(left, right) if op == U else release(left, right)


def strengthen(node: Node, nu: frozenset[Node]) -> Node:
    """node[Y]mu for the set ``nu`` = Y of nu-subformulas (module docstring)."""
    memo = node.cache.setdefault("strengthen", {})
    result = memo.get(nu)
    if result is None:
        result = _strengthen(node, nu)
        memo[nu] = result
    return result


def _strengthen(node: Node, nu: frozenset[Node]) -> Node:
    op = node.op
    if op not in GREATEST:
        return rebuild(node, (strengthen(arg, nu) for arg in node.args)) if node.args else node
    if node in nu:
        return TRUE
    if op == G:
        return FALSE
    left, right = (strengthen(arg, nu) for arg in node.args)
    return until(left, right) if op == W else strong_release(left, right)


# ------------------------------------------------------------------------- the G-scope


def scoped_fixpoints(node: Node) -> tuple[Node, ...]:
    """The fixpoints the pairs are drawn from (module docstring), ordered by ``uid``."""
    found: set[Node] = set()
    _unscoped(node, found)
    return tuple(sorted(found))


def _unscoped(node: Node, found: set[Node]) -> None:
    if node.op == G:
        _scoped(node.args[0], found)
    elif node.op == R:
        _unscoped(node.args[0], found)
        _scoped(node.args[1], found)
    elif node.op == W:
        _scoped(node.args[0], found)
        _unscoped(node.args[1], found)
    else:
        for arg in node.args:
            _unscoped(arg, found)


def _scoped(node: Node, found: set[Node]) -> None:
    if node.op in LEAST:
        found.update(f for f in subformulas(node) if f.op in LEAST | GREATEST)
    else:
        for arg in node.args:
            _scoped(arg, found)


# ------------------------------------------------------------------------------ monitor


@dataclass(frozen=True)
class Pair:
    """One choice (X, Y) that survived: ``mu`` = X, ``always`` = G P (conditions 1 and 3),
    ``recurrent`` the distinct co-safety formulas psi[Y]mu that are not tt (condition 2)."""

    mu: frozenset[Node]
    always: Node
    recurrent: tuple[Node, ...]


def pairs(formula: Node) -> list[Pair]:
    """The pairs of ``formula`` that are kept (module docstring): subsets of
    :func:`scoped_fixpoints` that are :func:`consistent`, without the pairs that cannot hold
    or are dominated by another (:func:`dominates`)."""
    fixpoints = scoped_fixpoints(formula)
    weaker = {(f, g) for f in fixpoints for g in fixpoints if f is not g and (
        implies(f, eventually(g)) if g.op in LEAST else f.op in GREATEST and implies(f, g))}
    found = []
    for chosen in _subsets(list(fixpoints)):
        if consistent(chosen, fixpoints, weaker):
            pair = _pair(frozenset(f for f in chosen if f.op in LEAST),
                         frozenset(f for f in chosen if f.op in GREATEST))
            if pair is not None:
                found.append(pair)
    return [b for j, b in enumerate(found)
            if not any(dominates(a, b) and (i < j or not dominates(b, a))
                       for i, a in enumerate(found) if i != j)]


def consistent(chosen: frozenset[Node], fixpoints: tuple[Node, ...],
               weaker: set[tuple[Node, Node]]) -> bool:
    """Whether X and Y (``chosen``) can be the fixpoints f with w |= G F f (mu) or
    w |= F G f (nu) for some word w, as the pair (GF_w, FG_w) the Master Theorem's proof uses
    can: a mu-formula f and its negation NNF(!f) (a nu-formula) are never both or neither
    chosen (G F f iff not F G !f), and with f chosen so is every mu-formula g with f implying
    ``F g`` (then G F f, and F G f, imply G F g) and, if f is a nu-formula, every nu-formula g
    that f implies (F G f implies F G g); ``weaker`` holds those (f, g)."""
    for f in fixpoints:
        if f.op in LEAST and negate(f) in fixpoints and (f in chosen) == (negate(f) in chosen):
            return False
    return all(g in chosen for f, g in weaker if f in chosen)


def dominates(a: Pair, b: Pair) -> bool:
    """Whether every word that satisfies pair b satisfies pair a, by monotonicity: X_b is a
    subset of X_a (f[X]nu grows with X, so condition 1 for b implies it for a), b's G P implies
    a's, and each GF formula of a is implied by one of b's (:func:`implies`)."""
    return (b.mu <= a.mu and implies(b.always, a.always)
            and all(any(implies(g, h) for g in b.recurrent) for h in a.recurrent))


def implies(f: Node, g: Node) -> bool:
    """A sound syntactic test of "f implies g" (memoised on f).

    Constants and the Boolean structure; the monotonicity of every temporal operator in each
    operand (``f1 U f2`` implies ``g1 U g2`` if f1 implies g1 and f2 implies g2), ``U``
    implies ``W`` and ``M`` implies ``R``; ``G a`` implies a, a implies ``F a``; ``a U b`` and
    ``a M b`` imply ``F c`` if b (for M: a or b) implies c; ``a U b`` and ``a W b`` imply what
    both a and b imply, ``a R b`` and ``a M b`` what b implies; for a pure eventuality g,
    ``F a`` and ``X a`` imply g if a does (``F g = g``), dually for a purely universal f and
    ``G b``, ``X b``.
    """
    memo = f.cache.setdefault("implies", {})
    result = memo.get(g)
    if result is None:
        result = memo[g] = _implies(f, g)
    return result


def _implies(f: Node, g: Node) -> bool:
    if f is g or f is FALSE or g is TRUE:
        return True
    if f.op == OR or g.op == AND:
        return (all(implies(a, g) for a in f.args) if f.op == OR
                else all(implies(f, b) for b in g.args))
    if f.op == AND and any(implies(a, g) for a in f.args):
        return True
    if g.op == OR and any(implies(f, b) for b in g.args):
        return True
    if (f.op, g.op) in _WEAKER and all(implies(a, b) for a, b in zip(f.args, g.args)):
        return True
    if g.op == F and (implies(f, g.args[0]) or f.op in (U, M) and implies(f.args[1], g.args[0])
                      or f.op == M and implies(f.args[0], g.args[0])):
        return True
    if f.op in (U, W) and all(implies(a, g) for a in f.args):
        return True
    if f.op in (R, M) and implies(f.args[1], g):
        return True
    if f.op in (F, X) and is_eventual(g) and implies(f.args[0], g):
        return True
    if g.op in (G, X) and is_universal(f) and implies(f, g.args[0]):
        return True
    return f.op == G and implies(f.args[0], g)


_WEAKER = {(op, op) for op in (X, F, G, U, W, R, M)} | {(U, W), (M, R)}
"""Operator pairs (f.op, g.op) for which f implies g when their operands do."""


def _subsets(items: list[Node]) -> list[frozenset[Node]]:
    """All subsets of ``items``, by size, then in the order of ``items``."""
    return [frozenset(chosen) for size in range(len(items) + 1)
            for chosen in combinations(items, size)]


def _pair(mu: frozenset[Node], nu: frozenset[Node]) -> Pair | None:
    """The pair (X, Y) = (mu, nu) with G P built as the conjunction of the G (psi[X]nu) and
    only the GF formulas that no other one implies; None if it cannot hold: a GF formula or
    G P is ff, or G P implies that a GF formula fails from some point on."""
    recurrent = {canonical(strengthen(psi, nu)) for psi in mu}
    always = canonical(conj(*(globally(weaken(psi, mu)) for psi in nu)))
    if FALSE in recurrent or always is FALSE:
        return None
    if any(implies(always, negate(g)) for g in recurrent):
        return None
    ordered = sorted(recurrent - {TRUE})
    strongest = tuple(g for j, g in enumerate(ordered)
                      if not any(implies(h, g) and (i < j or not implies(g, h))
                                 for i, h in enumerate(ordered) if i != j))
    return Pair(mu, always, strongest)


class MasterMonitor(Monitor):
    """The phase-2 monitor of one leaf (module docstring).

    A state is tt or ff (decided: af(phi, u) is propositionally tt or ff) or a triple: the
    af-state of phi, the restart states of the pairs, and the states of the GF monitors.
    Colour p < len(pairs) is the restart of pair p; colour len(pairs) + j is GF monitor j.
    """

    def __init__(self, formula: Node) -> None:
        self.formula = formula
        self.pairs = pairs(formula)
        recurrent = sorted({g for pair in self.pairs for g in pair.recurrent})
        self.recurrent = [InfinitelyOften(g) for g in recurrent]
        index = {g: len(self.pairs) + j for j, g in enumerate(recurrent)}
        self.colours = len(self.pairs) + len(recurrent)
        self.acceptance = acc_or(*(
            acc_and(Fin(p), *(Inf(index[g]) for g in pair.recurrent))
            for p, pair in enumerate(self.pairs)))

    def _restart(self, pair: Pair, state: Node) -> Node:
        """The safety formula af(phi, u)[X]nu & G P when the af-state of phi is ``state``."""
        return canonical(conj(weaken(state, pair.mu), pair.always))

    def initial(self) -> State:
        current = canonical(self.formula)
        if current in (TRUE, FALSE):
            return current
        return (current, tuple(self._restart(pair, current) for pair in self.pairs),
                tuple(monitor.initial() for monitor in self.recurrent))

    def step(self, state: State, letter: Letter) -> tuple[State, frozenset[int]]:
        current, safety, recurrent = state
        successor = step(current, letter)
        if successor in (TRUE, FALSE):
            return successor, NONE
        emitted: set[int] = set()
        followed = []
        for p, (pair, watched) in enumerate(zip(self.pairs, safety)):
            watched = step(watched, letter)
            if watched is FALSE:
                emitted.add(p)
                watched = self._restart(pair, successor)
            followed.append(watched)
        states = []
        for j, (monitor, gf_state) in enumerate(zip(self.recurrent, recurrent)):
            gf_state, colours = monitor.step(gf_state, letter)
            if colours:
                emitted.add(len(self.pairs) + j)
            states.append(gf_state)
        return (successor, tuple(followed), tuple(states)), frozenset(emitted)

    def verdict(self, state: State) -> bool | None:
        return True if state is TRUE else False if state is FALSE else None

    def describe(self, state: State) -> str:
        if state in (TRUE, FALSE):
            return show(state)
        current, safety, recurrent = state
        parts = [show(current)] + [f"[{show(s)}]" for s in safety]
        parts += [f"<{m.describe(s)}>" for m, s in zip(self.recurrent, recurrent)]
        return " ".join(parts)
