"""LTL formulas in negation normal form (NNF), hash-consed, with atoms as propositions.

A :class:`Node` is one of ``tt``, ``ff``, a literal ``p`` / ``!p`` (p an atomic proposition,
named by its text), an n-ary ``&`` / ``|``, or a temporal operator ``X F G U W R M`` (LTL.md 3.2
step 1).  Negation occurs only on literals.  Nodes are *interned*: structurally equal nodes are
the same object, so ``is`` / ``==`` / hashing are O(1), and every node has a ``uid`` that fixes a
total order (the order in which the nodes were first built in this process).

The constructors simplify by language-preserving identities only: flattening, sorting and
deduplication of ``&`` / ``|``, the units and zeros ``tt`` / ``ff``, complementary literals
(``p & !p = ff``), the degenerate binary operators (``tt U g = F g``, ``f W ff = G f``,
``ff R g = G g``, ``f M tt = F f``, ...) and the rules for pure eventualities e and purely
universal formulas u (:func:`is_eventual`, :func:`is_universal`): ``F e = e``, ``f U e = e``,
``G u = u``, ``f R u = u``, and ``X s = s`` if s is both (so ``F F f = F f``,
``G F G f = F G f``, ``X G F f = G F f``).

:func:`to_nnf` reads the LTL tree of :mod:`frontend.props`.  The Boolean structure inside an
:class:`~frontend.props.Atom` (PRISM's ``! & | => <=>`` and ``true``/``false``) becomes NNF
structure too, so the atomic propositions are the *elementary* state formulas: labels
(``"goal"``), comparisons (``(x = 3)``), Boolean variables and other non-Boolean-connective
expressions, each named by :func:`frontend.props.show_expr`.  :func:`elementary_atoms` maps
those names to their expressions, in order of first occurrence.
"""

from __future__ import annotations

import itertools
import weakref
from typing import Callable, Iterable

from almostsure.frontend.prism_ast import Binary, Expr, Literal, Unary
from almostsure.frontend.props import (And, Atom, BoolConst, Eventually, Formula, Globally, Iff, Implies,
                            Next, Not, Or, Release, StrongRelease, Until, WeakUntil, Xor,
                            show_expr)

TT, FF, AP, NAP, AND, OR = "tt", "ff", "ap", "nap", "&", "|"
X, F, G, U, W, R, M = "X", "F", "G", "U", "W", "R", "M"
TEMPORAL = frozenset({X, F, G, U, W, R, M})
LEAST = frozenset({F, U, M})
"""The least-fixpoint (mu) operators: their subformulas form mu(phi)."""
GREATEST = frozenset({G, W, R})
"""The greatest-fixpoint (nu) operators: their subformulas form nu(phi)."""


class Node:
    """An interned NNF formula: ``op``, operands ``args`` and, for literals, the AP ``name``.

    ``cache`` holds per-node memo tables of the functions that operate on nodes (``af``,
    canonical forms); it dies with the node.
    """

    __slots__ = ("op", "args", "name", "uid", "cache", "__weakref__")

    op: str
    args: tuple[Node, ...]
    name: str
    uid: int
    cache: dict

    def __repr__(self) -> str:
        return f"Node({show(self)})"

    def __lt__(self, other: Node) -> bool:
        return self.uid < other.uid


_TABLE: weakref.WeakValueDictionary = weakref.WeakValueDictionary()
_UIDS = itertools.count()


def _node(op: str, args: tuple[Node, ...] = (), name: str = "") -> Node:
    """The unique node with this operator, operands and name."""
    key = (op, name, tuple(arg.uid for arg in args))
    node = _TABLE.get(key)
    if node is None:
        node = Node()
        node.op, node.args, node.name, node.uid, node.cache = op, args, name, next(_UIDS), {}
        _TABLE[key] = node
    return node


TRUE = _node(TT)
FALSE = _node(FF)


def ap(name: str) -> Node:
    """The literal ``name``."""
    return _node(AP, (), name)


def nap(name: str) -> Node:
    """The literal ``!name``."""
    return _node(NAP, (), name)


def conj(*args: Node) -> Node:
    """``a1 & a2 & ...``, flattened, sorted, without ``tt`` and duplicates (``tt`` if empty)."""
    return _junction(AND, TRUE, FALSE, args)


def disj(*args: Node) -> Node:
    """``a1 | a2 | ...``, flattened, sorted, without ``ff`` and duplicates (``ff`` if empty)."""
    return _junction(OR, FALSE, TRUE, args)


def _junction(op: str, unit: Node, zero: Node, args: Iterable[Node]) -> Node:
    operands: set[Node] = set()
    for arg in args:
        if arg is zero:
            return zero
        if arg.op == op:
            operands.update(arg.args)
        elif arg is not unit:
            operands.add(arg)
    literals = {(a.op, a.name) for a in operands if a.op in (AP, NAP)}
    if any((AP, name) in literals for kind, name in literals if kind == NAP):
        return zero
    if not operands:
        return unit
    if len(operands) == 1:
        return operands.pop()
    return _node(op, tuple(sorted(operands)))


def nxt(a: Node) -> Node:
    """``X a`` (``X a = a`` for a prefix-independent a, e.g. a constant or ``G F b``)."""
    return a if is_eventual(a) and is_universal(a) else _node(X, (a,))


def eventually(a: Node) -> Node:
    """``F a`` (``F a = a`` for a pure eventuality a, e.g. ``F b``)."""
    return a if is_eventual(a) else _node(F, (a,))


def globally(a: Node) -> Node:
    """``G a`` (``G a = a`` for a purely universal a, e.g. ``G b``)."""
    return a if is_universal(a) else _node(G, (a,))


def until(a: Node, b: Node) -> Node:
    """``a U b``: b eventually, a at every step before (``a U b = b`` for a pure eventuality
    b)."""
    if is_eventual(b) or a is FALSE or a is b:
        return b
    return eventually(b) if a is TRUE else _node(U, (a, b))


def weak_until(a: Node, b: Node) -> Node:
    """``a W b = (a U b) | G a``."""
    if b is TRUE or a is TRUE:
        return TRUE
    if a is FALSE or a is b:
        return b
    return globally(a) if b is FALSE else _node(W, (a, b))


def release(a: Node, b: Node) -> Node:
    """``a R b = !(!a U !b)``: b up to and including the first step where a holds, or forever
    (``a R b = b`` for a purely universal b)."""
    if is_universal(b) or a is TRUE or a is b:
        return b
    return globally(b) if a is FALSE else _node(R, (a, b))


def strong_release(a: Node, b: Node) -> Node:
    """``a M b = b U (a & b)``: like ``a R b``, but a must eventually hold."""
    if b is FALSE or a is FALSE:
        return FALSE
    if a is TRUE or a is b:
        return b
    return eventually(a) if b is TRUE else _node(M, (a, b))


BUILD: dict[str, Callable[..., Node]] = {
    AND: conj, OR: disj, X: nxt, F: eventually, G: globally, U: until, W: weak_until,
    R: release, M: strong_release}
"""Constructor of each compound operator, applied to the operands."""


def rebuild(node: Node, args: Iterable[Node]) -> Node:
    """A node with ``node``'s operator and the operands ``args``."""
    return BUILD[node.op](*args)


# ------------------------------------------------------- eventualities and universality


def is_eventual(node: Node) -> bool:
    """A *pure eventuality* (Etessami, Holzmann 2000; Babiak et al. 2012): if the formula holds
    at some position it holds at every earlier one, so ``F f = f``.  Syntactically: ``tt``,
    ``ff``, ``F f``; ``&``, ``|``, ``X``, ``G`` of eventualities; ``f U e`` and ``f R e`` with
    e an eventuality; ``e W e'`` and ``e M e'`` with both."""
    memo = node.cache.get("eventual")
    if memo is None:
        memo = _is_class(node, is_eventual, F, (U, R), (W, M))
        node.cache["eventual"] = memo
    return memo


def is_universal(node: Node) -> bool:
    """A *purely universal* formula: if it holds at some position it holds at every later
    one, so ``G f = f``.  Syntactically: ``tt``, ``ff``, ``G f``; ``&``, ``|``, ``X``, ``F``
    of universal formulas; ``f U u``, ``f R u`` and ``f W u`` with u universal; ``u M u'``
    with both."""
    memo = node.cache.get("universal")
    if memo is None:
        memo = _is_class(node, is_universal, G, (U, R, W), (M,))
        node.cache["universal"] = memo
    return memo


def _is_class(node: Node, member: Callable[[Node], bool], always: str, right: tuple[str, ...],
              both: tuple[str, ...]) -> bool:
    """Membership by the rules of :func:`is_eventual` / :func:`is_universal`: ``always`` is
    the operator that is always in the class, ``right`` the binary operators for which the
    right operand decides, ``both`` those that need both operands; the other unary operators,
    ``&`` and ``|`` need all their operands."""
    op = node.op
    if op in (TT, FF) or op == always:
        return True
    if op in (AP, NAP):
        return False
    if op in right:
        return member(node.args[1])
    if op in (U, R, W, M) and op not in both:
        return False
    return all(member(arg) for arg in node.args)


# ------------------------------------------------------------------------------- negation

_DUAL = {AND: OR, OR: AND, X: X, F: G, G: F, U: R, R: U, W: M, M: W}


def negate(node: Node) -> Node:
    """NNF of ``!node`` by the dualities ``! X = X !``, F/G, U/R, W/M and De Morgan."""
    memo = node.cache.get("neg")
    if memo is None:
        if node.op == TT:
            memo = FALSE
        elif node.op == FF:
            memo = TRUE
        elif node.op == AP:
            memo = nap(node.name)
        elif node.op == NAP:
            memo = ap(node.name)
        else:
            memo = BUILD[_DUAL[node.op]](*(negate(arg) for arg in node.args))
        node.cache["neg"] = memo
    return memo


# ---------------------------------------------------------------------- from the LTL tree


def to_nnf(formula: Formula) -> Node:
    """The NNF of an LTL tree of :mod:`frontend.props` (``=>``, ``<=>``, ``xor`` expanded)."""
    return _nnf(formula, True)


def _nnf(formula: Formula, positive: bool) -> Node:
    """NNF of ``formula`` if ``positive``, else of ``!formula``."""
    if isinstance(formula, Atom):
        return _expr_nnf(formula.expr, positive)
    if isinstance(formula, BoolConst):
        return TRUE if formula.value == positive else FALSE
    if isinstance(formula, Not):
        return _nnf(formula.operand, not positive)
    if isinstance(formula, (Next, Eventually, Globally)):
        node = _node_of_unary(formula, _nnf(formula.operand, True))
        return node if positive else negate(node)
    left, right = formula.left, formula.right
    if isinstance(formula, (And, Or)):
        is_and = isinstance(formula, And) == positive
        return (conj if is_and else disj)(_nnf(left, positive), _nnf(right, positive))
    if isinstance(formula, Implies):
        if positive:
            return disj(_nnf(left, False), _nnf(right, True))
        return conj(_nnf(left, True), _nnf(right, False))
    if isinstance(formula, (Iff, Xor)):
        same = isinstance(formula, Iff) == positive
        return disj(conj(_nnf(left, True), _nnf(right, same)),
                    conj(_nnf(left, False), _nnf(right, not same)))
    node = _BINARY[type(formula)](_nnf(left, True), _nnf(right, True))
    return node if positive else negate(node)


_BINARY = {Until: until, WeakUntil: weak_until, Release: release, StrongRelease: strong_release}


def _node_of_unary(formula: Formula, operand: Node) -> Node:
    if isinstance(formula, Next):
        return nxt(operand)
    return eventually(operand) if isinstance(formula, Eventually) else globally(operand)


_BOOLEAN_OPS = ("&", "|", "=>", "<=>")


def _expr_nnf(expr: Expr, positive: bool) -> Node:
    """NNF of a Boolean PRISM expression over its elementary atoms (module docstring)."""
    if isinstance(expr, Literal) and isinstance(expr.value, bool):
        return TRUE if expr.value == positive else FALSE
    if isinstance(expr, Unary) and expr.op == "!":
        return _expr_nnf(expr.operand, not positive)
    if isinstance(expr, Binary) and expr.op in _BOOLEAN_OPS:
        left, right = expr.left, expr.right
        if expr.op == "=>":
            left_node = _expr_nnf(left, not positive)
            right_node = _expr_nnf(right, positive)
            return disj(left_node, right_node) if positive else conj(left_node, right_node)
        if expr.op == "<=>":
            return disj(conj(_expr_nnf(left, True), _expr_nnf(right, positive)),
                        conj(_expr_nnf(left, False), _expr_nnf(right, not positive)))
        is_and = (expr.op == "&") == positive
        return (conj if is_and else disj)(_expr_nnf(left, positive), _expr_nnf(right, positive))
    name = show_expr(expr)
    return ap(name) if positive else nap(name)


def elementary_atoms(formula: Formula) -> dict[str, Expr]:
    """AP name -> expression, for the elementary atoms of ``formula`` in order of first
    occurrence (left to right)."""
    found: dict[str, Expr] = {}

    def visit_expr(expr: Expr) -> None:
        if isinstance(expr, Literal) and isinstance(expr.value, bool):
            return
        if isinstance(expr, Unary) and expr.op == "!":
            visit_expr(expr.operand)
        elif isinstance(expr, Binary) and expr.op in _BOOLEAN_OPS:
            visit_expr(expr.left)
            visit_expr(expr.right)
        else:
            found.setdefault(show_expr(expr), expr)

    def visit(f: Formula) -> None:
        if isinstance(f, Atom):
            visit_expr(f.expr)
        elif hasattr(f, "operand"):
            visit(f.operand)
        elif hasattr(f, "left"):
            visit(f.left)
            visit(f.right)

    visit(formula)
    return found


# --------------------------------------------------------------------- syntactic classes


def subformulas(node: Node) -> set[Node]:
    """Every subformula of ``node``, ``node`` included."""
    memo = node.cache.get("sub")
    if memo is None:
        memo = {node}.union(*(subformulas(arg) for arg in node.args))
        node.cache["sub"] = memo
    return memo


def is_cosafe(node: Node) -> bool:
    """Syntactically co-safe (the mu-fragment): no ``G``, ``W``, ``R``."""
    return _operators(node).isdisjoint(GREATEST)


def is_safe(node: Node) -> bool:
    """Syntactically safe (the nu-fragment): no ``F``, ``U``, ``M``."""
    return _operators(node).isdisjoint(LEAST)


def _operators(node: Node) -> frozenset[str]:
    memo = node.cache.get("ops")
    if memo is None:
        memo = frozenset({node.op}).union(*(_operators(arg) for arg in node.args))
        node.cache["ops"] = memo
    return memo


def propositions(node: Node) -> frozenset[str]:
    """The names of the APs that occur in ``node``."""
    memo = node.cache.get("aps")
    if memo is None:
        own = frozenset({node.name}) if node.op in (AP, NAP) else frozenset()
        memo = own.union(*(propositions(arg) for arg in node.args))
        node.cache["aps"] = memo
    return memo


# ------------------------------------------------------------------------------- display


def show(node: Node) -> str:
    """Readable text in Spot's syntax: ``G ("a" | F "b")``, ``"a" U (X "b")``, ``true``."""
    memo = node.cache.get("show")
    if memo is None:
        memo = _show(node)
        node.cache["show"] = memo
    return memo


def _show(node: Node) -> str:
    if node.op in (TT, FF):
        return "true" if node.op == TT else "false"
    if node.op == AP:
        return node.name
    if node.op == NAP:
        return f"!{node.name}"
    if len(node.args) == 1:
        return f"{node.op} {_operand(node.args[0])}"
    return f" {node.op} ".join(_operand(arg) for arg in node.args)


def _operand(node: Node) -> str:
    """``node`` as an operand: in parentheses unless it is a literal, a constant or a unary
    operator."""
    return show(node) if len(node.args) < 2 else f"({show(node)})"
