r"""From a model on BDDs and an objective to the parity POMDP the solver takes: the twin of
``explicit.objective.with_priorities`` / ``apply_objective``.

For a :class:`SymbolicModel` M, priorities p given as predicates and an absorbing set B,

    T_p(s, a, s') = ~B(s) /\ T(s, a, s')
                 \/  B(s) /\ a < |A| /\ s' = s
                 \/ ~B(s) /\ a < |A| /\ ~E(s, a) /\ s' = SINK         (E = \E s'. T)
                 \/  s = SINK /\ a < |A| /\ s' = SINK

An action that is not enabled leads to one fresh absorbing sink with its own observation and
the odd priority of ``explicit.objective.with_priorities``; the sink (a group ``sink`` of one
bit, all other groups 0) exists only when some such pair does.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from almostsure.frontend.objectives import SINK, fresh_name

from . import bits, ops
from .backend import Bdd
from .compile import SymbolicPomdp
from .encoding import StateCode
from .model import SymbolicModel


@dataclass(frozen=True)
class StateSet:
    """A set of states as a BDD, with the set operations ``frontend.objectives.classify``
    uses (``-``, ``&``, ``|``, emptiness; an empty Python set, the default of an
    ``Objective``, counts as the empty set)."""

    u: Bdd

    def _other(self, other: object) -> Bdd:
        if isinstance(other, StateSet):
            return other.u
        if isinstance(other, (set, frozenset)) and not other:
            return self.u.bdd.false
        return NotImplemented

    def __sub__(self, other: object) -> StateSet:
        return StateSet(self.u & ~self._other(other))

    def __and__(self, other: object) -> StateSet:
        return StateSet(self.u & self._other(other))

    __rand__ = __and__

    def __or__(self, other: object) -> StateSet:
        return StateSet(self.u | self._other(other))

    def __bool__(self) -> bool:
        return self.u != self.u.bdd.false

    @staticmethod
    def bdd_of(value: StateSet | frozenset, false: Bdd) -> Bdd:
        """The BDD of a StateSet, or ``false`` for the empty Python set."""
        return value.u if isinstance(value, StateSet) else false


def apply_objective(model: SymbolicModel, kind: str, target: Bdd, avoid: Bdd) -> SymbolicPomdp:
    """The objective "reach", "reach_avoid" or "safety" with T = ``target`` and B = ``avoid``
    as priorities (as ``explicit.objective.apply_objective``): T u B absorbing, p = 0 on T,
    1 on B, and elsewhere 1 (reach, reach-avoid) or 0 (safety)."""
    bdd = model.enc.bdd
    inner = bdd.false if kind == "safety" else model.states & ~target & ~avoid
    zero = (model.states & ~inner & ~avoid) if kind == "safety" else target
    priority = {0: zero, 1: model.states & ~zero}
    return with_priorities(model, {p: u for p, u in priority.items() if u != bdd.false},
                           target | avoid)


def with_priorities(model: SymbolicModel, priority: Mapping[int, Bdd],
                    absorbing: Bdd | None = None) -> SymbolicPomdp:
    """The parity POMDP (M, p) of the module docstring (``absorbing`` B, default none)."""
    enc, bdd = model.enc, model.enc.bdd
    b = bdd.false if absorbing is None else absorbing & model.states
    any_action = bits.less_than(bdd, enc.bits("a"), model.num_actions)
    stay = b & any_action & _same(model)
    trans = (model.trans & ~b) | stay
    disabled = model.states & ~b & any_action & ~model.enabled()
    if disabled == bdd.false:
        return SymbolicPomdp(enc, model.actions, model.observations, model.state, model.states,
                             model.initial, trans, model.observation, dict(priority),
                             model.name_of)
    enc.declare([("sink", 1, True)])
    sink = enc.var("sink", 0) & _zero(model)
    sink_next = ops.rename(sink, enc.priming(model.state + ("sink",)))
    # the model's moves stay off the sink bit: sink' = 0 (T and ``stay`` do not mention it)
    moves = trans & ~enc.var("sink", 0, primed=True) | disabled & sink_next
    trans = moves & ~enc.var("sink", 0) | sink & any_action & sink_next
    top = max(priority, default=1)
    sink_priority = top if top % 2 == 1 else top + 1
    priorities = {p: u & ~enc.var("sink", 0) for p, u in priority.items()}
    priorities[sink_priority] = priorities.get(sink_priority, bdd.false) | sink

    def name_of(code: StateCode) -> str:
        return sink_name if code[-1] else model.name_of(code[:-1])

    sink_name = fresh_name(SINK, ())
    not_sink = ~enc.var("sink", 0)
    return SymbolicPomdp(
        enc, model.actions, model.observations + (fresh_name(SINK, model.observations),),
        model.state + ("sink",), model.states & not_sink | sink, model.initial & not_sink,
        trans, tuple(o & not_sink for o in model.observation) + (sink,), priorities, name_of)


def _same(model: SymbolicModel) -> Bdd:
    """s' = s over the model's groups."""
    u = model.enc.bdd.true
    for group in model.state:
        u &= model.enc.same(group)
    return u


def _zero(model: SymbolicModel) -> Bdd:
    """Every group of the model is 0 (the sink's code)."""
    u = model.enc.bdd.true
    for group in model.state:
        u &= model.enc.eq(group, 0)
    return u
