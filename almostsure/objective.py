"""The objective a request gives, applied to a model on either engine: the one dispatch of
``--parity``, ``--ltl``, ``--hoa``, ``--prop`` and ``--props``.

:func:`chosen_objective` decides which objective the options state (one of them; a property
read as the probability-1 question it asks).  :func:`apply_objective` applies it through a
:class:`Target`, the model on one engine, which knows how to evaluate a state formula, apply
priorities or a reachability objective, list the letters its states produce and take the
product with a parity automaton:

    parity e         -> p(s) = [[e]](s)
    F phi, A U B, G A -> Objective (frontend/objectives.py), priorities with absorbing sets
    LTL f, other path formulas -> the DPA of f over the produced letters x the model
    HOA automaton    -> its parity form over the produced letters x the model
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol, TypeVar

from almostsure.frontend.automata.cleanup import minimize
from almostsure.frontend.automata.hoa import read_hoa
from almostsure.frontend.automata.zielonka import to_parity
from almostsure.frontend.errors import InputError
from almostsure.frontend.ir import Automaton
from almostsure.frontend.ltl.translate import atom_expressions, atoms, translate
from almostsure.frontend.objectives import Objective, classify
from almostsure.frontend.prism_ast import Expr
from almostsure.frontend.props import (Atom, Formula, Property, parse_ltl, parse_property,
                                       probability_reading, read_properties, select_property,
                                       show)
from almostsure.frontend.spot_backend import spot_translate

L = TypeVar("L")
"""What a target's loader returns (``Loaded`` or ``SymbolicLoaded``)."""


class Target(Protocol[L]):
    """A model on one engine, before its objective."""

    labels: Mapping[str, Any]

    def satisfying(self, expr: Expr, file: str) -> Any:
        """[[expr]] as a set of states (errors cite ``file``)."""

    def parity(self, expr: Expr, text: str) -> L:
        """The model with priorities p(s) = [[expr]](s)."""

    def reach(self, objective: Objective, text: str, reading: dict[str, str]) -> L:
        """The model with a reachability, reach-avoid or safety objective."""

    def letters(self, ap_sets: dict[str, Any], aps: Sequence[str]) -> list[frozenset[str]]:
        """The letters the model's states produce, sorted."""

    def product(self, automaton: Automaton, ap_sets: dict[str, Any], text: str) -> L:
        """The product with a deterministic parity automaton."""


@dataclass(frozen=True)
class Chosen:
    """The objective the options state: ``kind`` is "parity", "ltl", "hoa" or "property";
    ``text`` the expression, formula or file; ``source`` the file that errors of its state
    formulas cite."""

    kind: str
    text: str
    source: str
    prop: Property | None = None
    reading: dict[str, str] = field(default_factory=dict)


def chosen_objective(options: Any) -> Chosen:
    """The one objective ``options`` give (see :class:`Chosen`)."""
    for kind, source in (("parity", "--parity"), ("ltl", "--ltl"), ("hoa", None)):
        text = getattr(options, kind)
        if text is not None:
            only_one_objective(options, kind)
            return Chosen(kind, text, source or text)
    prop, reading = selected_question(options)
    return Chosen("property", prop.text, prop.file, prop, reading)


def apply_objective(chosen: Chosen, target: Target[L], backend: str,
                    expand: Callable[[Expr], Expr]) -> L:
    """``target`` with the objective ``chosen``; ``expand`` replaces the model's formula names
    in expressions, ``backend`` translates LTL ("own" or "spot")."""
    if chosen.kind == "parity":
        return target.parity(expand(option_expression(chosen.text, "--parity")),
                             f"parity {chosen.text}")
    if chosen.kind == "hoa":
        el = read_hoa(chosen.text)
        ap_sets = automaton_labels(el.aps, target.labels, chosen.text)
        automaton = minimize(to_parity(el, target.letters(ap_sets, el.aps)))
        return target.product(automaton, ap_sets, f"automaton {chosen.text}")
    if chosen.kind == "ltl":
        formula = parse_ltl(chosen.text, "--ltl")
    else:
        prop = chosen.prop
        objective = classify(prop, lambda expr: target.satisfying(expand(expr), prop.file))
        if objective is not None:
            return target.reach(objective, prop.text, chosen.reading)
        formula = prop.path
    loaded = _ltl(formula, target, backend, expand, chosen.source)
    if chosen.kind == "property":
        loaded = replace(loaded, describe=(("property", chosen.text),) + loaded.describe)
    return loaded


def _ltl(formula: Formula, target: Target[L], backend: str, expand: Callable[[Expr], Expr],
         file: str) -> L:
    """Translate ``formula`` over the letters the model produces, then take the product."""
    ap_sets = {name: target.satisfying(expand(expr), file)
               for name, expr in atom_expressions(formula).items()}
    letters = target.letters(ap_sets, atoms(formula))
    automaton = (spot_translate(formula, letters) if backend == "spot"
                 else translate(formula, letters))
    return target.product(automaton, ap_sets, f"LTL {show(formula)}")


def only_one_objective(options: Any, chosen: str) -> None:
    given = [name for name in ("prop", "props", "ltl", "hoa", "parity")
             if getattr(options, name) is not None]
    if len(given) > 1:
        raise InputError("give one objective: " + " or ".join(f"--{n}" for n in given)
                         + ", not several", options.file)


def option_expression(text: str, option: str) -> Expr:
    """A PRISM expression given on the command line."""
    formula = parse_ltl(text, option)
    if not isinstance(formula, Atom):
        raise InputError(f"expected an expression over the model's variables, found the "
                         f"temporal formula {show(formula)}", option)
    return formula.expr


def automaton_labels(aps: Sequence[str], labels: Mapping[str, Any], file: str) -> dict[str, Any]:
    """The label (of ``labels``) that each atomic proposition of an automaton names: ``goal``
    or ``"goal"``; InputError for an AP that is not a label."""
    found = {}
    for ap in aps:
        label = ap[1:-1] if len(ap) > 1 and ap[0] == ap[-1] == '"' else ap
        if label not in labels:
            known = ", ".join(sorted(labels)) or "none"
            raise InputError(f"atomic proposition {ap!r} of the automaton is not a label of "
                             f"the model (labels: {known})", file)
        found[ap] = labels[label]
    return found


def selected_question(options: Any) -> tuple[Property, dict[str, str]]:
    """The property the options select, as the probability-1 question it asks (a reward
    property as its P reading), and ``{"reading": text}`` when it was read so."""
    prop, reading = probability_reading(selected_property(options))
    return prop, {} if reading is None else {"reading": reading}


def selected_property(options: Any) -> Property:
    if options.prop is not None and options.props is not None:
        raise InputError("give either --prop or --props, not both", options.file)
    if options.prop is not None:
        if len(options.prop) > 1:
            raise InputError(f"{len(options.prop)} properties given with --prop: almostsure "
                             "check checks them all, this command needs one", options.file)
        return parse_property(options.prop[0])
    if options.props is None:
        raise InputError("a PRISM model needs a property: --prop 'Pmax=? [F \"goal\"]' or "
                         "--props FILE.props [--property NAME_OR_INDEX]", options.file)
    props = read_properties(options.props)
    if not props:
        raise InputError("no property in the file, expected one such as "
                         "Pmax=? [ F \"goal\" ]", options.props)
    if options.property is None:
        if len(props) != 1:
            raise InputError(f"{len(props)} properties in the file: choose one with --property "
                             f"NAME_OR_INDEX", options.props)
        return props[0]
    return select_property(props, options.property, options.props)
