"""The after-function af and formulas up to propositional equivalence (LTL.md 3.2 step 3).

**After-function** (Esparza, Křetínský, Sickert, J. ACM 2020).  For a letter sigma (a set of
AP names), af(phi, sigma) is the formula the rest of the word must satisfy:

* af(tt) = tt, af(ff) = ff; af(p) = tt iff p in sigma, af(!p) dually;
* af is homomorphic on & and |;
* af(X f) = f;
* af(F f) = af(f) | F f,               af(G f) = af(f) & G f;
* af(f U g) = af(g) | (af(f) & f U g),  af(f W g) = af(g) | (af(f) & f W g);
* af(f R g) = af(g) & (af(f) | f R g),  af(f M g) = af(g) & (af(f) | f M g).

Then w |= phi iff w[i..] |= af(phi, w[0..i)) for every i.

**Propositional equivalence.**  The *propositional atoms* of a formula are its literals and its
temporal subformulas that are not below another temporal operator (X, F, G, U, W, R, M nodes
at the top of its &/| structure).  Two formulas are propositionally equivalent if they are
equivalent as Boolean functions of their atoms; af respects this equivalence, and so the states
of the af-automata close (finitely many classes).  :func:`canonical` picks one representative
per class: the truth table of the formula over its atoms, as a 2^k-bit integer (bit r is the
value under the assignment "atom i is true iff bit i of r is 1", atoms ordered by ``uid``), and
from it the *minimal true assignments*.  NNF formulas are monotone in their atoms (``!p`` is its
own atom), so the disjunction of the conjunctions of the atoms of the minimal true assignments
is the same function, mentions exactly the atoms the function depends on, and is unique: equal
classes give the identical (interned) node.
"""

from __future__ import annotations

from functools import lru_cache

from almostsure.frontend.ltl.nnf import (AND, AP, FALSE, FF, NAP, OR, TRUE, TT, F, G, M, Node, R, U, W,
                              X, conj, disj, rebuild)

Letter = frozenset[str]


def af(node: Node, letter: Letter) -> Node:
    """af(node, letter) (module docstring), not canonicalised; memoised per node."""
    memo = node.cache.setdefault("af", {})
    result = memo.get(letter)
    if result is None:
        result = _af(node, letter)
        memo[letter] = result
    return result


def _af(node: Node, letter: Letter) -> Node:
    op = node.op
    if op in (TT, FF):
        return node
    if op == AP:
        return TRUE if node.name in letter else FALSE
    if op == NAP:
        return FALSE if node.name in letter else TRUE
    if op in (AND, OR):
        return rebuild(node, (af(arg, letter) for arg in node.args))
    if op == X:
        return node.args[0]
    if op == F:
        return disj(af(node.args[0], letter), node)
    if op == G:
        return conj(af(node.args[0], letter), node)
    left, right = node.args
    if op in (U, W):
        return disj(af(right, letter), conj(af(left, letter), node))
    assert op in (R, M)
    return conj(af(right, letter), disj(af(left, letter), node))


def step(node: Node, letter: Letter) -> Node:
    """The canonical form of af(node, letter)."""
    return canonical(af(node, letter))


# ------------------------------------------------------------------ propositional classes


def atoms(node: Node) -> tuple[Node, ...]:
    """The propositional atoms of ``node`` (module docstring), ordered by ``uid``."""
    found: set[Node] = set()
    stack = [node]
    while stack:
        top = stack.pop()
        if top.op in (AND, OR):
            stack.extend(top.args)
        elif top.op not in (TT, FF):
            found.add(top)
    return tuple(sorted(found))


def canonical(node: Node) -> Node:
    """The representative of ``node``'s propositional class (module docstring)."""
    memo = node.cache.get("canonical")
    if memo is None:
        memo = _canonical(node)
        node.cache["canonical"] = memo
        memo.cache["canonical"] = memo
    return memo


def _canonical(node: Node) -> Node:
    if node.op not in (AND, OR):
        return node
    variables = atoms(node)
    table = truth_table(node, variables)
    terms = [conj(*(v for i, v in enumerate(variables) if row >> i & 1))
             for row in _minimal_rows(table, len(variables))]
    return disj(*terms)


def truth_table(node: Node, variables: tuple[Node, ...]) -> int:
    """The truth table of ``node`` over ``variables`` (which contain its atoms) as an integer
    of 2^k bits: bit r is the value when variable i is true iff bit i of r is set."""
    masks = {v: _mask(i, len(variables)) for i, v in enumerate(variables)}
    full = (1 << (1 << len(variables))) - 1

    def value(n: Node) -> int:
        if n.op == TT:
            return full
        if n.op == FF:
            return 0
        if n.op == AND:
            result = full
            for arg in n.args:
                result &= value(arg)
            return result
        if n.op == OR:
            result = 0
            for arg in n.args:
                result |= value(arg)
            return result
        return masks[n]

    return value(node)


@lru_cache(maxsize=None)
def _mask(i: int, k: int) -> int:
    """The truth table of variable i among k: rows r with bit i set.  Blocks of 2^i zeros then
    2^i ones, repeated 2^(k-i-1) times (the repetition as a multiplication by 1 + 2^b + 4^b ...
    with b = 2^(i+1))."""
    half = 1 << i
    block = ((1 << half) - 1) << half
    repeat = ((1 << (1 << k)) - 1) // ((1 << (2 * half)) - 1)
    return block * repeat


def _minimal_rows(table: int, k: int) -> list[int]:
    """The rows of a monotone truth table that are true while every row with one variable
    fewer is false: row r is not minimal iff for some i in r the row r - {i} is true, i.e. bit
    r of ((table & ~mask_i) << 2^i) is set."""
    covered = 0
    for i in range(k):
        covered |= ((table & ~_mask(i, k)) << (1 << i)) & _mask(i, k)
    minimal = table & ~covered
    rows = []
    while minimal:
        low = minimal & -minimal
        rows.append(low.bit_length() - 1)
        minimal ^= low
    return rows


def assign(node: Node, atom: Node, value: Node) -> Node:
    """``node`` with the propositional atom ``atom`` replaced by ``value`` (canonical)."""
    def replace(n: Node) -> Node:
        if n is atom:
            return value
        if n.op in (AND, OR):
            return rebuild(n, (replace(arg) for arg in n.args))
        return n

    return canonical(replace(node))
