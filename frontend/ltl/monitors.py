"""Phase 1 of the translator: leaves and their deterministic monitors (LTL.md 3.2 steps 2, 4).

**Decomposition** (:func:`decompose`).  An NNF formula becomes a positive Boolean combination
(a :class:`Junction` tree) of *leaves*, each watched by one deterministic :class:`Monitor`.
The leaf kinds, tried in this order on the formula itself before it is split at ``&`` / ``|``:

* ``cosafe s`` -- s without G, W, R (the mu-fragment);
* ``safe p``   -- p without F, U, M (the nu-fragment);
* ``GF s``     -- ``G F s`` with s co-safe (also ``G X^k F s``, which is equivalent);
* ``FG p``     -- ``F G p`` with p safe (also ``F X^k G p``);
* ``Gcos s``   -- ``G s`` with s co-safe (recurrence, e.g. ``G(!r | F g)``);
* ``Fsafe p``  -- ``F p`` with p safe (persistence), the complement of ``Gcos NNF(!p)``.

Siblings of one kind merge into one leaf when the kind is closed under the connective:
cosafe and safe under both, ``FG p & FG q = FG(p & q)``, ``G s & G t = G(s & t)``,
``GF s | GF t = GF(s | t)`` and ``F p | F q = F(p | q)``.  A formula of no kind that is not a
junction is rewritten -- ``G(a & b) = G a & G b``, ``F(a | b) = F a | F b``, and ``X`` pushed
inwards (``X(f op g) = X f op X g``, ``X F f = F X f`` ...) -- and tried again; what is left
goes to the ``fallback`` (phase 2, :mod:`frontend.ltl.master`).

**Monitors.**  A monitor reads letters (sets of AP names) and emits, per step, a set of its own
*colours* ``0 .. colours-1``; its :attr:`Monitor.acceptance` is an Emerson-Lei condition over
them.  States are formulas up to propositional equivalence (:func:`frontend.ltl.after.step`):

* cosafe s: state af(s, u); colour 0 when it becomes tt; accept ``Inf(0)``;
* safe p:   state af(p, u); colour 0 when it becomes ff; accept ``Fin(0)``;
* GF s:     start at ``F s``; when the state becomes tt, emit 0 and **reset to** ``F s`` (not to
  s: restarting with s would skip positions); accept ``Inf(0)``;
* FG p:     start at ``G p``; when it becomes ff, emit 0 and reset to ``G p``; accept ``Fin(0)``;
* Gcos s (breakpoint construction): state (P, B) with P = af(G s, u) = G s & the pending
  obligations, B the obligations being watched, initially tt.  P' = af(P, letter) (ff: the
  leaf is false); B' = af(B, letter); if B' = tt, emit 0 and watch everything pending:
  B' := P'[G s := tt].  Accept ``Inf(0)``;
* Fsafe p: the Gcos monitor of NNF(!p) with ``Fin(0)``; its ff state makes the leaf true.

:meth:`Monitor.verdict` tells when a state has decided the leaf (an absorbing tt or ff).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Callable, Hashable, Union

from almostsure.frontend.automata.emerson_lei import Acc, Fin, Inf
from almostsure.frontend.ltl.after import Letter, assign, canonical, step
from almostsure.frontend.ltl.nnf import (AND, FALSE, OR, TRUE, F, G, Node, X, conj, disj, eventually,
                              globally, is_cosafe, is_safe, negate, nxt, propositions, rebuild,
                              show)

State = Hashable

# -------------------------------------------------------------------------------- monitors


class Monitor(ABC):
    """A deterministic automaton for one leaf, with colours on its steps (module docstring).

    ``formula`` is the leaf, ``aps`` the AP names it reads (a step only looks at
    ``letter & aps``), ``colours`` the number of colours and ``acceptance`` the condition over
    them (the :mod:`frontend.automata.emerson_lei` AST).  Colours used in ``Inf`` are never
    used in ``Fin``.
    """

    formula: Node
    colours: int = 1
    acceptance: Acc

    @property
    def aps(self) -> frozenset[str]:
        return propositions(self.formula)

    @abstractmethod
    def initial(self) -> State:
        """The initial state."""

    @abstractmethod
    def step(self, state: State, letter: Letter) -> tuple[State, frozenset[int]]:
        """The successor of an undecided ``state`` on ``letter`` and the colours emitted."""

    @abstractmethod
    def verdict(self, state: State) -> bool | None:
        """True / False if every word reaching ``state`` satisfies / violates the leaf (the
        state is then absorbing), None while undecided."""

    @abstractmethod
    def describe(self, state: State) -> str:
        """``state`` as text."""


NONE: frozenset[int] = frozenset()
FIRST: frozenset[int] = frozenset({0})


class CoSafety(Monitor):
    """``cosafe s``: af-states of s; emit when the state becomes ``fire`` (tt)."""

    fire, condition = TRUE, Inf

    def __init__(self, body: Node) -> None:
        self.formula = self.body = body
        self.acceptance = self.condition(0)

    def initial(self) -> State:
        return canonical(self.body)

    def step(self, state: Node, letter: Letter) -> tuple[Node, frozenset[int]]:
        successor = step(state, letter)
        return successor, FIRST if successor is self.fire else NONE

    def verdict(self, state: Node) -> bool | None:
        return True if state is TRUE else False if state is FALSE else None

    def describe(self, state: Node) -> str:
        return show(state)


class Safety(CoSafety):
    """``safe p``: af-states of p; emit when ff."""

    fire, condition = FALSE, Fin


class InfinitelyOften(CoSafety):
    """``GF s``: af-states of ``F s``; emit and reset to ``F s`` when tt."""

    wrap, outer = staticmethod(eventually), staticmethod(globally)

    def __init__(self, body: Node) -> None:
        super().__init__(body)
        self.start = canonical(self.wrap(body))
        self.formula = self.outer(self.start)

    def initial(self) -> State:
        return self.start

    def step(self, state: Node, letter: Letter) -> tuple[Node, frozenset[int]]:
        successor = step(state, letter)
        return (self.start, FIRST) if successor is self.fire else (successor, NONE)

    def verdict(self, state: Node) -> bool | None:
        return None


class AlmostAlways(InfinitelyOften):
    """``FG p``: af-states of ``G p``; emit and reset to ``G p`` when ff."""

    fire, condition = FALSE, Fin
    wrap, outer = staticmethod(globally), staticmethod(eventually)


class Breakpoint(Monitor):
    """``Gcos s`` (``complement`` False) or ``Fsafe p`` with s = NNF(!p) (``complement``
    True): the breakpoint construction of the module docstring."""

    def __init__(self, body: Node, complement: bool = False) -> None:
        self.body, self.complement = body, complement
        self.always = globally(body)
        self.formula = negate(self.always) if complement else self.always
        self.acceptance = Fin(0) if complement else Inf(0)

    def initial(self) -> State:
        return canonical(self.always), TRUE

    def step(self, state: tuple[Node, Node], letter: Letter) -> tuple[State, frozenset[int]]:
        pending, watched = state
        pending = step(pending, letter)
        if pending is FALSE:
            return FALSE, NONE
        watched = step(watched, letter)
        if watched is TRUE:
            return (pending, assign(pending, self.always, TRUE)), FIRST
        return (pending, watched), NONE

    def verdict(self, state: State) -> bool | None:
        return self.complement if state is FALSE else None

    def describe(self, state: State) -> str:
        if state is FALSE:
            return "false"
        pending, watched = state
        return f"{show(pending)} [{show(watched)}]"


# --------------------------------------------------------------------------- decomposition


@dataclass(frozen=True)
class Leaf:
    """One leaf of the decomposition, watched by ``monitor``."""

    monitor: Monitor


@dataclass(frozen=True)
class Junction:
    """``&`` (op ``AND``) or ``|`` (op ``OR``) of at least two subtrees."""

    op: str
    children: tuple[Tree, ...]


Tree = Union[Leaf, Junction]


def phase1_monitor(node: Node) -> Monitor | None:
    """The monitor of the first leaf kind that ``node`` has (module docstring), or None."""
    if is_cosafe(node):
        return CoSafety(node)
    if is_safe(node):
        return Safety(node)
    if node.op in (F, G):
        body = node.args[0]
        inner = _without_next(body)
        if node.op == G and inner.op == F and is_cosafe(inner.args[0]):
            return InfinitelyOften(inner.args[0])
        if node.op == F and inner.op == G and is_safe(inner.args[0]):
            return AlmostAlways(inner.args[0])
        if node.op == G and is_cosafe(body):
            return Breakpoint(body)
        if node.op == F and is_safe(body):
            return Breakpoint(negate(body), complement=True)
    return None


def _without_next(node: Node) -> Node:
    """``node`` without its leading ``X`` operators (``G X^k F s = G F s``,
    ``F X^k G p = F G p``)."""
    while node.op == X:
        node = node.args[0]
    return node


def decompose(node: Node, fallback: Callable[[Node], Monitor]) -> Tree:
    """The leaf tree of the NNF formula ``node``; formulas of no phase-1 kind get
    ``fallback(formula)`` as monitor."""
    monitor = phase1_monitor(node)
    if monitor is not None:
        return Leaf(monitor)
    if node.op in (AND, OR):
        return _merge(node.op, [decompose(arg, fallback) for arg in node.args])
    rewritten = _rewrite(node)
    if rewritten is not node:
        return decompose(rewritten, fallback)
    return Leaf(fallback(node))


def _rewrite(node: Node) -> Node:
    """``G(a & b) = G a & G b``, ``F(a | b) = F a | F b``, ``X`` one level inwards; else
    ``node`` itself."""
    if not node.args:
        return node
    body = node.args[0]
    if node.op == G and body.op == AND:
        return conj(*(globally(arg) for arg in body.args))
    if node.op == F and body.op == OR:
        return disj(*(eventually(arg) for arg in body.args))
    if node.op == X and body.args and body.op != X:
        return rebuild(body, (nxt(arg) for arg in body.args))
    return node


_MERGE = {  # (connective, monitor class) -> how the bodies combine into one leaf
    (AND, CoSafety): lambda bodies: CoSafety(conj(*bodies)),
    (OR, CoSafety): lambda bodies: CoSafety(disj(*bodies)),
    (AND, Safety): lambda bodies: Safety(conj(*bodies)),
    (OR, Safety): lambda bodies: Safety(disj(*bodies)),
    (AND, AlmostAlways): lambda bodies: AlmostAlways(conj(*bodies)),
    (OR, InfinitelyOften): lambda bodies: InfinitelyOften(disj(*bodies)),
}


def _merge(op: str, children: list[Tree]) -> Tree:
    """``children`` joined by ``op``, with the mergeable leaves of one kind merged."""
    flat: list[Tree] = []
    for child in children:
        flat.extend(child.children if isinstance(child, Junction) and child.op == op
                    else (child,))
    groups: dict[object, list[Node]] = {}
    kept: list[Tree] = []
    for child in flat:
        key = _merge_key(op, child)
        if key is None:
            kept.append(child)
        else:
            groups.setdefault(key, []).append(child.monitor.body)
    for key, bodies in groups.items():
        kept.append(Leaf(_merged(key, op, bodies)))
    return kept[0] if len(kept) == 1 else Junction(op, tuple(kept))


def _merge_key(op: str, child: Tree) -> object | None:
    """The kind of a leaf that merges with its siblings under ``op``, or None."""
    if not isinstance(child, Leaf):
        return None
    monitor = child.monitor
    if isinstance(monitor, Breakpoint):
        return (Breakpoint, monitor.complement) if monitor.complement == (op == OR) else None
    kind = type(monitor)
    return kind if (op, kind) in _MERGE else None


def _merged(key: object, op: str, bodies: list[Node]) -> Monitor:
    """One monitor for the merged leaves of kind ``key``: for breakpoints,
    ``G s & G t = G(s & t)`` and ``F p | F q = F(p | q)`` (bodies are s = NNF(!p))."""
    if isinstance(key, tuple):
        _, complement = key
        return Breakpoint(conj(*bodies), complement)
    return _MERGE[(op, key)](bodies)
