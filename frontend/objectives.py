"""Which objective a property states, engine-neutral: :func:`classify` reads a
:class:`~frontend.props.Property` as an :class:`Objective` (reachability, reach-avoid or safety
on sets of states), or None for a general path formula (translated to a parity automaton).

**Which question is answered.**  almostsure decides whether *some* finite-memory controller
satisfies the path formula with probability 1 from the initial state.  That is the meaning of
``Pmax>=1 [phi]`` and ``P>=1 [phi]``, and of ``Pmax=? [phi]`` / ``P=? [phi]`` read as "is the
maximum 1, attained by a controller" (for the reachability, reach-avoid and safety objectives
here, finite memory suffices whenever any controller wins almost surely, ALGORITHM.md 8.1; a
supremum 1 that no controller attains, limit-sure winning, reads as NO).

Both engines encode an objective as priorities with an absorbing losing state ``SINK`` for
disabled actions, named by :func:`fresh_name`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from .errors import InputError
from .prism_ast import Expr, Literal
from .props import Atom, BoolConst, Eventually, Formula, Globally, Property, Until

KINDS = ("reach", "reach_avoid", "safety")
SINK = "⊥"


@dataclass(frozen=True)
class Objective:
    """An objective on the states S of a model, with T = ``target`` and B = ``avoid``.

    * "reach", ``F T``: some state of T is visited (B = ∅);
    * "reach_avoid", ``A U T``: a state of T is visited and every state before it is in A;
      B = S \\ (A ∪ T), the states that lose the play when they come first;
    * "safety", ``G A``: only states of A are visited; T = ∅ and B = S \\ A.
    """

    kind: str
    target: frozenset[int]
    avoid: frozenset[int] = frozenset()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Objective: unknown kind {self.kind!r}")
        if self.target & self.avoid:
            raise ValueError("Objective: target and avoid sets overlap")
        if self.kind == "safety" and self.target:
            raise ValueError("Objective: a safety objective has no target")



# ---------------------------------------------------------------------------- classification


def classify(prop: Property,
             states_satisfying: Callable[[Expr], frozenset[int]]) -> Objective | None:
    """The objective of ``prop``, with ``states_satisfying(e)`` = {s ∈ S | s ⊨ e}, or None when
    the path formula is general LTL (to be translated to a parity automaton).

    Recognised path formulas, with state formulas φ, φ1, φ2 (no temporal operator):
    ``F φ`` -> reach(T = ⟦φ⟧); ``φ1 U φ2`` -> reach-avoid(A = ⟦φ1⟧, T = ⟦φ2⟧), a plain reach
    when A ∪ T = S (``true U φ``); ``G φ`` -> safety(A = ⟦φ⟧).  Questions: ``P``/``Pmax`` with
    ``=?`` or ``>=1`` (see the module docstring); every other property is an InputError at its
    position: ``Pmin``, ``R``, ``filter``, ``multi`` and other bounds.
    """
    _check_question(prop)
    path = prop.path

    def sat(formula: Formula) -> frozenset[int]:
        if isinstance(formula, BoolConst):
            return states_satisfying(Literal(formula.value, formula.pos))
        return states_satisfying(formula.expr)

    if isinstance(path, Eventually) and _is_state(path.operand):
        return Objective("reach", sat(path.operand))
    if isinstance(path, Until) and _is_state(path.left) and _is_state(path.right):
        target = sat(path.right)
        avoid = sat(BoolConst(True, path.pos)) - sat(path.left) - target
        return Objective("reach_avoid" if avoid else "reach", target, avoid)
    if isinstance(path, Globally) and _is_state(path.operand):
        return Objective("safety", frozenset(),
                         sat(BoolConst(True, path.pos)) - sat(path.operand))
    return None


def _is_state(formula: Formula) -> bool:
    return isinstance(formula, (Atom, BoolConst))


def _check_question(prop: Property) -> None:
    """InputError unless ``prop`` asks whether some controller wins with probability 1."""
    if prop.kind == "filter":
        raise _refusal(prop, "filter(...) properties are not supported; almostsure answers for "
                             "the initial state (give the P operator alone)")
    if prop.kind == "multi":
        raise _refusal(prop, "multi-objective properties (multi(...)) are not supported")
    if prop.kind == "R":
        raise _refusal(prop, "reward properties (R operator) are not supported; almostsure "
                             "decides probability-1 objectives (use P)")
    if prop.operator == "min":
        raise _refusal(prop, "Pmin asks about every controller; almostsure decides whether "
                             "some controller wins almost surely")
    if prop.bound not in (("=?",), (">=", 1.0)):
        relation, value = prop.bound
        raise _refusal(prop, f"the probability bound {relation}{value:g} is not supported; "
                             "almostsure decides whether some controller wins with probability "
                             "1 (use Pmax=? or P>=1)")


def _refusal(prop: Property, message: str) -> InputError:
    return InputError(message, prop.file, prop.pos.line, prop.pos.column)


def fresh_name(name: str, taken: Sequence[str]) -> str:
    while name in taken:
        name += "'"
    return name
