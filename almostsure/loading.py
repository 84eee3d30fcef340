"""From a model file and the command-line options to the parity POMDP the engine solves.

The format is chosen by the file name: ``.prism``, ``.nm``, ``.pm`` are PRISM-language models
and ``.drn`` Storm's explicit format (objective from ``--prop``, ``--props``/``--property``,
``--ltl``, ``--hoa`` or ``--parity``), ``.pomdp`` (any case) Cassandra files (objective from
``--target``/``--avoid`` over the file's state names, or ``--ltl``/``--hoa``), anything else
the PPS text format of the ICRA 2015 tool (priorities in the file).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from almostsure.frontend.priorities import normalise
from almostsure.explicit.ltl_product import automaton_product, letter_of
from almostsure.frontend.objectives import Objective, classify
from almostsure.explicit.objective import apply_objective, with_priorities
from almostsure.frontend.state_expressions import state_priorities, states_satisfying
from almostsure.explicit.prism_build import build_explicit
from almostsure.frontend.constants import parse_constants
from almostsure.explicit.solver import fast_path

from almostsure.frontend.automata.cleanup import minimize
from almostsure.frontend.automata.hoa import read_hoa
from almostsure.frontend.automata.zielonka import to_parity
from almostsure.frontend.cassandra import read_cassandra
from almostsure.frontend.drn import read_drn
from almostsure.frontend.errors import InputError, print_warnings
from almostsure.frontend.formats import PRISM_SUFFIXES
from almostsure.frontend.ir import Automaton, ExplicitModel, ExplicitPomdp
from almostsure.frontend.ltl.translate import atom_expressions, atoms, translate
from almostsure.frontend.pps import read_pps
from almostsure.frontend.prism_ast import Expr
from almostsure.frontend.prism_parser import read_program
from almostsure.frontend.prism_semantics import model_formulas
from almostsure.frontend.props import Atom, Formula, Property, parse_ltl, parse_property, probability_reading, \
    read_properties, select_property, show
from almostsure.frontend.spot_backend import spot_translate
from almostsure.frontend.textfile import listing



@dataclass(frozen=True)
class Loaded:
    """The parity POMDP to solve, plus what the output needs to know about where it came from.

    ``model`` is the model before the objective (None for PPS files, which carry priorities);
    ``reach_target`` the closed priority-0 set when the objective is a reachability one;
    ``info`` extra keys of the ``--json`` object; ``describe`` extra (label, text) report lines.
    """

    pomdp: ExplicitPomdp
    model: ExplicitModel | None = None
    reach_target: frozenset[int] | None = None
    info: dict[str, Any] = field(default_factory=dict)
    describe: tuple[tuple[str, str], ...] = ()

    @property
    def name(self) -> str:
        return self.pomdp.name

    @property
    def probabilities(self) -> Any:
        """delta(s, a) as ((t, p), ...) for the states of ``pomdp``: the model's own where the
        objective kept them, uniform over Succ(s, a) where it changed them (absorbing target
        and avoid states, the losing sink), None for formats without probabilities."""
        if self.model is None:
            return None
        g, rows = self.pomdp, self.model.transitions
        return tuple(tuple(
            rows[s][a] if s < len(rows) and frozenset(t for t, _ in rows[s][a]) == succ
            else tuple((t, 1 / len(succ)) for t in sorted(succ))
            for a, succ in enumerate(g.successors[s])) for s in range(g.num_states))


def load_model(args: argparse.Namespace) -> Loaded:
    """Read the model named on the command line and apply its objective."""
    suffix = Path(args.file).suffix.lower()
    if suffix in PRISM_SUFFIXES:
        return _load_prism(args)
    _refuse_prism_options(args, "PRISM-language models")
    if suffix == ".pomdp":
        return _load_cassandra(args)
    _refuse_options(args, ("target", "avoid"), "Cassandra models")
    if suffix == ".drn":
        model = read_drn(args.file)
        return _objective(model, args, _model_sizes(model), {})
    _refuse_options(args, ("ltl", "hoa", "prop", "props", "parity"),
                    "PRISM-language, DRN and Cassandra models (a PPS file carries its own "
                    "priorities)")
    pomdp = read_pps(args.file)
    return Loaded(pomdp, reach_target=_reach_target(pomdp), info=_sizes(pomdp))


def printed_warnings(args: argparse.Namespace) -> set[str]:
    """The warnings printed so far in this run (kept on ``args``: the symbolic engine's check
    builds the model a second time)."""
    return vars(args).setdefault("printed_warnings", set())


def _load_prism(args: argparse.Namespace) -> Loaded:
    _refuse_options(args, ("target", "avoid"), "Cassandra models")
    constants: dict[str, str] = {}
    for text in args.const:
        constants.update(parse_constants(text))
    program = read_program(args.file)
    built = build_explicit(program, constants, fix_deadlocks=not args.no_fix_deadlocks,
                           disabled_to_sink=args.disabled_to_sink, max_states=args.max_states)
    print_warnings(built.warnings, printed_warnings(args))
    info = {"states": built.model.num_states, "choices": built.stats["choices"],
            "observations": built.stats["observations"]}
    return _objective(built.model, args, info, built.constants, model_formulas(program))


def _no_formulas(expr: Expr) -> Expr:
    return expr


def _objective(model: ExplicitModel, args: argparse.Namespace, info: dict[str, Any],
               constants: Mapping[str, Any],
               expand: Callable[[Expr], Expr] = _no_formulas) -> Loaded:
    """Apply the objective the options give (--parity, --ltl, --hoa, --prop or --props);
    ``expand`` replaces the model's formula names in their expressions."""
    if args.parity is not None:
        only_one_objective(args, "parity")
        expr = expand(option_expression(args.parity, "--parity"))
        priority = state_priorities(model, expr, constants, "--parity")
        return Loaded(with_priorities(model, priority), model, None, dict(info, objective="parity"),
                      (("objective", f"parity {args.parity}"),))
    if args.ltl is not None or args.hoa is not None:
        only_one_objective(args, "ltl" if args.ltl is not None else "hoa")
        return _automaton_objective(model, args, info, constants, expand)
    prop, reading = selected_question(args)
    sat = lambda expr: states_satisfying(model, expand(expr), constants, prop.file)  # noqa: E731
    objective = classify(prop, sat)
    if objective is None:
        loaded = _ltl_objective(model, prop.path, args.ltl_backend, prop.file, info, constants,
                                expand)
        return replace(loaded, describe=(("property", prop.text),) + loaded.describe)
    loaded = _with_objective(model, objective, prop.text, dict(info, **reading))
    return replace(loaded, describe=loaded.describe + tuple(reading.items()))


def only_one_objective(args: argparse.Namespace, chosen: str) -> None:
    given = [name for name in ("prop", "props", "ltl", "hoa", "parity")
             if getattr(args, name) is not None]
    if len(given) > 1:
        raise InputError("give one objective: " + " or ".join(f"--{n}" for n in given)
                         + ", not several", args.file)


def option_expression(text: str, option: str):
    """A PRISM expression given on the command line."""
    formula = parse_ltl(text, option)
    if not isinstance(formula, Atom):
        raise InputError(f"expected an expression over the model's variables, found the "
                         f"temporal formula {show(formula)}", option)
    return formula.expr


def _automaton_objective(model: ExplicitModel, args: argparse.Namespace, info: dict[str, Any],
                         constants: Mapping[str, Any] | None = None,
                         expand: Callable[[Expr], Expr] = _no_formulas) -> Loaded:
    if args.ltl is not None:
        return _ltl_objective(model, parse_ltl(args.ltl, "--ltl"), args.ltl_backend, "--ltl",
                              info, constants, expand)
    el = read_hoa(args.hoa)
    ap_states = automaton_labels(el.aps, model.labels, args.hoa)
    automaton = minimize(to_parity(el, _letters(model, ap_states, el.aps)))
    return _product(model, automaton, ap_states, f"automaton {args.hoa}", info)


def _ltl_objective(model: ExplicitModel, formula: Formula, backend: str, file: str,
                   info: dict[str, Any], constants: Mapping[str, Any] | None = None,
                   expand: Callable[[Expr], Expr] = _no_formulas) -> Loaded:
    """Translate ``formula`` over the letters the model produces, then take the product."""
    ap_states = {name: states_satisfying(model, expand(expr), constants, file)
                 for name, expr in atom_expressions(formula).items()}
    letters = _letters(model, ap_states, atoms(formula))
    automaton = (spot_translate(formula, letters) if backend == "spot"
                 else translate(formula, letters))
    return _product(model, automaton, ap_states, f"LTL {show(formula)}", info)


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


def _letters(model: ExplicitModel, ap_states: dict[str, frozenset[int]],
             aps: tuple[str, ...]) -> list[frozenset[str]]:
    """The letters L(s) that the states of the model produce, in a deterministic order."""
    found = {letter_of(model, ap_states, aps, s) for s in range(model.num_states)}
    return sorted(found, key=lambda letter: sorted(letter))


def _product(model: ExplicitModel, automaton: Automaton, ap_states: dict[str, frozenset[int]],
             text: str, info: dict[str, Any]) -> Loaded:
    product, priority = automaton_product(model, automaton, ap_states)
    pomdp = with_priorities(product, priority)
    sizes = {"model_states": model.num_states, "automaton_states": automaton.num_states,
             "automaton_priorities": len(automaton.priorities())}
    return Loaded(pomdp, product, None, dict(info, objective="ltl", **sizes), (
        ("objective", text),
        ("automaton", f"{automaton.num_states} states, priorities "
                      f"{sorted(automaton.priorities())}; product with the "
                      f"{model.num_states}-state model"),))


def _load_cassandra(args: argparse.Namespace) -> Loaded:
    model = read_cassandra(args.file)
    info = _model_sizes(model)
    if args.target is None and args.avoid is None and any(
            getattr(args, option) is not None for option in ("ltl", "hoa", "prop", "props",
                                                             "parity")):
        return _objective(model, args, info, {})
    if args.target is None:
        raise InputError("a Cassandra model needs an objective: --target S1,S2 (and "
                         "optionally --avoid S3), or --ltl/--hoa/--prop", args.file)
    target = _named_states(model, args.target, "--target")
    avoid = _named_states(model, args.avoid, "--avoid") - target if args.avoid else frozenset()
    objective = Objective("reach_avoid" if avoid else "reach", target, avoid)
    text = f"reach {args.target}" + (f" avoiding {args.avoid}" if avoid else "")
    return _with_objective(model, objective, text, info)


def _with_objective(model: ExplicitModel, objective: Objective, text: str,
                    info: dict[str, Any]) -> Loaded:
    pomdp = apply_objective(model, objective)
    reach = objective.target if objective.kind != "safety" else None
    return Loaded(pomdp, model, reach, dict(info, objective=objective.kind),
                  (("objective", f"{text} [{objective.kind}]"),))


def selected_question(args: argparse.Namespace) -> tuple[Property, dict[str, str]]:
    """The property the options select, as the probability-1 question it asks (a reward
    property as its P reading), and ``{"reading": text}`` when it was read so."""
    prop, reading = probability_reading(selected_property(args))
    return prop, {} if reading is None else {"reading": reading}


def selected_property(args: argparse.Namespace) -> Property:
    if args.prop is not None and args.props is not None:
        raise InputError("give either --prop or --props, not both", args.file)
    if args.prop is not None:
        if len(args.prop) > 1:
            raise InputError(f"{len(args.prop)} properties given with --prop: almostsure check "
                             "checks them all, this command needs one", args.file)
        return parse_property(args.prop[0])
    if args.props is None:
        raise InputError("a PRISM model needs a property: --prop 'Pmax=? [F \"goal\"]' or "
                         "--props FILE.props [--property NAME_OR_INDEX]", args.file)
    props = read_properties(args.props)
    if not props:
        raise InputError("no property in the file, expected one such as "
                         "Pmax=? [ F \"goal\" ]", args.props)
    if args.property is None:
        if len(props) != 1:
            raise InputError(f"{len(props)} properties in the file: choose one with --property "
                             f"NAME_OR_INDEX", args.props)
        return props[0]
    return select_property(props, args.property, args.props)


def _named_states(model: ExplicitModel, names: str, option: str) -> frozenset[int]:
    states: frozenset[int] = frozenset()
    for name in (n.strip() for n in names.split(",")):
        if name not in model.labels:
            raise InputError(f"unknown state {name!r}, expected a state name of the file "
                             f"(states: {listing(sorted(model.labels))})", option)
        states |= model.labels[name]
    return states


def _refuse_options(args: argparse.Namespace, options: tuple[str, ...], only: str) -> None:
    for option in options:
        if getattr(args, option) is not None:
            raise InputError(f"--{option} applies only to {only}", args.file)


def _refuse_prism_options(args: argparse.Namespace, only: str) -> None:
    for option, given in (("const", args.const), ("no-fix-deadlocks", args.no_fix_deadlocks),
                          ("disabled-to-sink", args.disabled_to_sink)):
        if given:
            raise InputError(f"--{option} applies only to {only}", args.file)


def _model_sizes(model: ExplicitModel) -> dict[str, Any]:
    return {"states": model.num_states, "choices": model.num_choices,
            "observations": len(set(model.observation))}


def _sizes(pomdp: ExplicitPomdp) -> dict[str, Any]:
    return {"states": pomdp.num_states, "choices": pomdp.num_states * len(pomdp.actions),
            "observations": len(set(pomdp.observation))}


def _reach_target(g: ExplicitPomdp) -> frozenset[int] | None:
    priorities = normalise(g.priority)
    if fast_path(g, priorities) != "reach":
        return None
    return frozenset(s for s, p in enumerate(priorities) if p == 0)
