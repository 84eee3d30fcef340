"""From a PRISM model file and the command-line options to a POMDP on BDDs, without listing
states: the symbolic twin of ``frontend/loading.py`` for ``--engine symbolic``.

The program is encoded by ``symbolic.prism_encode.encode_prism``; the objective (``--parity``,
``--prop``/``--props``, ``--ltl``, ``--hoa``) is applied on BDDs with the same readings as
the explicit loader: reachability, reach-avoid and safety as priorities
(``symbolic.objective``), every other path formula through a parity automaton and the
product of ``symbolic.automaton``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from almostsure.frontend.state_expressions import PRIORITY_EXPECTED

from almostsure.frontend.objectives import classify
from almostsure.frontend.constants import parse_constants
from almostsure.frontend.prism_ast import Binary, Expr, Literal
from almostsure.symbolic.automaton import automaton_product, produced_letters
from almostsure.symbolic.backend import pick
from almostsure.symbolic.compile import SymbolicPomdp
from almostsure.symbolic.model import SymbolicModel
from almostsure.symbolic.objective import StateSet, apply_objective, with_priorities
from almostsure.symbolic.prism_encode import encode_prism

from almostsure.frontend.automata.cleanup import minimize
from almostsure.frontend.automata.hoa import read_hoa
from almostsure.frontend.automata.zielonka import to_parity
from almostsure.frontend.errors import InputError, print_warnings
from almostsure.frontend.ir import Automaton
from .loading import (automaton_labels, only_one_objective, option_expression, printed_warnings,
                      selected_question)
from almostsure.frontend.ltl.translate import atom_expressions, atoms, translate
from almostsure.frontend.prism_parser import read_program
from almostsure.frontend.prism_semantics import model_formulas
from almostsure.frontend.props import Formula, parse_ltl, show
from almostsure.frontend.spot_backend import spot_translate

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


def load_symbolic(args: argparse.Namespace) -> SymbolicLoaded:
    """Encode the PRISM model named on the command line and apply its objective."""
    for option in ("target", "avoid"):
        if getattr(args, option) is not None:
            raise InputError(f"--{option} applies only to Cassandra models", args.file)
    given = [name for name in ("parity", "ltl", "hoa") if getattr(args, name) is not None]
    if given:
        only_one_objective(args, given[0])
    prop, reading = (None, {}) if given else selected_question(args)
    source = {"parity": "--parity", "ltl": "--ltl", "hoa": args.hoa}.get(
        given[0] if given else "", prop.file if prop else "")
    constants: dict[str, str] = {}
    for text in args.const:
        constants.update(parse_constants(text))
    program = read_program(args.file)
    expand = model_formulas(program)
    model = encode_prism(program, constants, file=source,
                         fix_deadlocks=not args.no_fix_deadlocks,
                         disabled_to_sink=args.disabled_to_sink,
                         reordering=getattr(args, "reorder", False),
                         max_nodes=getattr(args, "max_nodes", None))
    print_warnings(model.warnings, printed_warnings(args))
    info = {"states": model.count(model.states), "choices": _choices(model),
            "observations": len(model.observations)}
    if args.parity is not None:
        priority = _priorities(model, expand(option_expression(args.parity, "--parity")))
        return SymbolicLoaded(with_priorities(model, priority), model.name,
                              dict(info, objective="parity"),
                              (("objective", f"parity {args.parity}"),))
    if args.ltl is not None:
        return _ltl(model, parse_ltl(args.ltl, "--ltl"), args.ltl_backend, info, expand)
    if args.hoa is not None:
        return _hoa(model, args.hoa, info)
    objective = classify(prop, lambda expr: StateSet(model.evaluate(expand(expr))))
    if objective is None:
        loaded = _ltl(model, prop.path, args.ltl_backend, info, expand)
        return replace(loaded, describe=(("property", prop.text),) + loaded.describe)
    false = model.enc.bdd.false
    pomdp = apply_objective(model, objective.kind, StateSet.bdd_of(objective.target, false),
                            StateSet.bdd_of(objective.avoid, false))
    return SymbolicLoaded(pomdp, model.name, dict(info, objective=objective.kind, **reading),
                          (("objective", f"{prop.text} [{objective.kind}]"),
                           *reading.items()))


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


def _ltl(model: SymbolicModel, formula: Formula, backend: str, info: dict[str, Any],
         expand: Callable[[Expr], Expr]) -> SymbolicLoaded:
    """Translate ``formula`` over the letters the model produces, then take the product;
    ``expand`` replaces the model's formula names in its atoms."""
    ap = {name: model.evaluate(expand(expr)) for name, expr in atom_expressions(formula).items()}
    aps = atoms(formula)
    letters = sorted(produced_letters(model, aps, ap), key=sorted)
    automaton = (spot_translate(formula, letters) if backend == "spot"
                 else translate(formula, letters))
    return _product(model, automaton, ap, f"LTL {show(formula)}", info)


def _hoa(model: SymbolicModel, file: str, info: dict[str, Any]) -> SymbolicLoaded:
    el = read_hoa(file)
    ap = automaton_labels(el.aps, model.labels, file)
    letters = sorted(produced_letters(model, el.aps, ap), key=sorted)
    return _product(model, minimize(to_parity(el, letters)), ap, f"automaton {file}", info)


def _product(model: SymbolicModel, automaton: Automaton, ap: dict[str, Any], text: str,
             info: dict[str, Any]) -> SymbolicLoaded:
    product, priority = automaton_product(model, automaton, ap)
    sizes = {"model_states": model.count(model.states), "automaton_states": automaton.num_states,
             "automaton_priorities": len(automaton.priorities())}
    return SymbolicLoaded(with_priorities(product, priority), model.name,
                          dict(info, objective="ltl", **sizes), (
        ("objective", text),
        ("automaton", f"{automaton.num_states} states, priorities "
                      f"{sorted(automaton.priorities())}; product with the "
                      f"{sizes['model_states']}-state model"),))
