"""From a PRISM model file and the command-line options to a POMDP on BDDs, without listing
states: the symbolic twin of ``loading.py`` for ``--engine symbolic``.

The program is encoded by ``symbolic.prism_encode.encode_prism``; the objective is chosen
and applied by ``almostsure.objective`` (the one dispatch of both loaders) through the
target below: reachability, reach-avoid and safety as priorities (``symbolic.objective``),
every other path formula through a parity automaton and the product of
``symbolic.automaton``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from almostsure.frontend.constants import parse_constants
from almostsure.frontend.errors import InputError, print_warnings
from almostsure.frontend.ir import Automaton
from almostsure.frontend.objectives import Objective
from almostsure.frontend.prism_ast import Binary, Expr, Literal
from almostsure.frontend.prism_parser import read_program
from almostsure.frontend.prism_semantics import model_formulas
from almostsure.frontend.state_expressions import PRIORITY_EXPECTED
from almostsure.symbolic.automaton import automaton_product, produced_letters
from almostsure.symbolic.backend import Bdd, pick, without_frames
from almostsure.symbolic.compile import SymbolicPomdp
from almostsure.symbolic.model import SymbolicModel
from almostsure.symbolic.objective import StateSet, apply_objective as apply_priorities, \
    with_priorities
from almostsure.symbolic.prism_encode import encode_prism

from .loading import printed_warnings
from .objective import apply_objective, chosen_objective

if TYPE_CHECKING:
    from .api import Request

MAX_PRIORITY = 64
"""Largest priority a --parity expression may take on the symbolic path (values are found
one by one: p^-1(k) for k = 0, 1, ...)."""


@dataclass(frozen=True)
class SymbolicLoaded:
    """The parity POMDP on BDDs, with the report's extras as in ``frontend.loading.Loaded``."""

    pomdp: SymbolicPomdp
    name: str
    info: dict[str, Any] = field(default_factory=dict)
    describe: tuple[tuple[str, str], ...] = ()


def load_symbolic(request: Request) -> SymbolicLoaded:
    """Encode the PRISM model of ``request`` and apply its objective.  A mistake found after
    the encoding is raised without the frames that hold its BDDs (kept with the error, they
    would outlive their manager)."""
    try:
        return _load_symbolic(request)
    except InputError as err:
        raise without_frames(err) from None


def _load_symbolic(request: Request) -> SymbolicLoaded:
    for option in ("target", "avoid"):
        if getattr(request, option) is not None:
            raise InputError(f"--{option} applies only to Cassandra models", request.file)
    chosen = chosen_objective(request)
    constants: dict[str, str] = {}
    for text in request.const:
        constants.update(parse_constants(text))
    program = read_program(request.file)
    model = encode_prism(program, constants, file=chosen.source,
                         fix_deadlocks=not request.no_fix_deadlocks,
                         disabled_to_sink=request.disabled_to_sink,
                         reordering=getattr(request, "reorder", False),
                         max_nodes=getattr(request, "max_nodes", None))
    print_warnings(model.warnings, printed_warnings(request))
    info = {"states": model.count(model.states), "choices": _choices(model),
            "observations": len(model.observations)}
    return apply_objective(chosen, _SymbolicTarget(model, info), request.ltl_backend,
                           model_formulas(program))


def _raw(states: StateSet | Bdd) -> Bdd:
    return states.u if isinstance(states, StateSet) else states


@dataclass(frozen=True)
class _SymbolicTarget:
    """The model on BDDs, as the objective dispatch of ``almostsure.objective`` sees it (its
    :class:`~almostsure.objective.Target`)."""

    model: SymbolicModel
    info: dict[str, Any]

    @property
    def labels(self) -> Mapping[str, Bdd]:
        return self.model.labels

    def satisfying(self, expr: Expr, file: str) -> StateSet:
        return StateSet(self.model.evaluate(expr))     # errors cite the encoder's file

    def parity(self, expr: Expr, text: str) -> SymbolicLoaded:
        model = self.model
        return SymbolicLoaded(with_priorities(model, _priorities(model, expr)), model.name,
                              dict(self.info, objective="parity"), (("objective", text),))

    def reach(self, objective: Objective, text: str,
              reading: dict[str, str]) -> SymbolicLoaded:
        model, false = self.model, self.model.enc.bdd.false
        pomdp = apply_priorities(model, objective.kind,
                                 StateSet.bdd_of(objective.target, false),
                                 StateSet.bdd_of(objective.avoid, false))
        return SymbolicLoaded(pomdp, model.name,
                              dict(self.info, objective=objective.kind, **reading),
                              (("objective", f"{text} [{objective.kind}]"), *reading.items()))

    def letters(self, ap_sets: dict[str, Any], aps: Sequence[str]) -> list[frozenset[str]]:
        raw = {name: _raw(states) for name, states in ap_sets.items()}
        return sorted(produced_letters(self.model, tuple(aps), raw), key=sorted)

    def product(self, automaton: Automaton, ap_sets: dict[str, Any],
                text: str) -> SymbolicLoaded:
        model = self.model
        raw = {name: _raw(states) for name, states in ap_sets.items()}
        product, priority = automaton_product(model, automaton, raw)
        sizes = {"model_states": model.count(model.states),
                 "automaton_states": automaton.num_states,
                 "automaton_priorities": len(automaton.priorities())}
        return SymbolicLoaded(with_priorities(product, priority), model.name,
                              dict(self.info, objective="ltl", **sizes), (
            ("objective", text),
            ("automaton", f"{automaton.num_states} states, priorities "
                          f"{sorted(automaton.priorities())}; product with the "
                          f"{sizes['model_states']}-state model"),))


def _choices(model: SymbolicModel) -> int:
    """Enabled (state, action) pairs, as the explicit builder's ``choices``."""
    nvars = len(model.state_vars) + len(model.enc.bits("a"))
    return int(model.enc.bdd.count(model.enabled() & model.states, nvars=nvars))


def _priorities(model: SymbolicModel, expr: Expr) -> dict[int, Any]:
    """{k: p^-1(k)} for an integer expression p >= 0 (``--parity``), with the explicit
    engine's errors (``frontend.state_expressions.state_priorities``)."""
    bdd = model.enc.bdd
    model.check(expr, "int", PRIORITY_EXPECTED)
    negative = model.evaluate(Binary("<", expr, Literal(0, expr.pos), expr.pos))
    if negative != bdd.false:
        state = bdd.cube(pick(negative, model.state_vars)) & model.states
        raise InputError(f"priority {_value_in(model, expr, state)} of state "
                         f"{model.name_of(next(model.enc.rows(state, list(model.state))))} is "
                         "negative; priorities are natural numbers",
                         "--parity", expr.pos.line, expr.pos.column)
    priority, covered = {}, bdd.false
    for k in range(MAX_PRIORITY + 1):
        states = model.evaluate(Binary("=", expr, Literal(k, expr.pos), expr.pos))
        if states != bdd.false:
            priority[k] = states
            covered |= states
        if covered == model.states:
            return priority
    raise InputError(f"a priority is above {MAX_PRIORITY} in some reachable state",
                     "--parity", expr.pos.line, expr.pos.column)


def _value_in(model: SymbolicModel, expr: Expr, state: Any) -> int:
    """The value of the integer expression ``expr`` in the one state ``state`` (< 0)."""
    low, high = -2**31, -1                     # the value is in [low, high]
    while low < high:
        middle = (low + high) // 2
        below = model.evaluate(Binary("<=", expr, Literal(middle, expr.pos), expr.pos))
        if state & below != model.enc.bdd.false:
            high = middle
        else:
            low = middle + 1
    return low
