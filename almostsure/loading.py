"""From a model file and the command-line options to the parity POMDP the engine solves.

The format is chosen by the file name: ``.prism``, ``.nm``, ``.pm`` are PRISM-language models
and ``.drn`` Storm's explicit format (objective from ``--prop``, ``--props``/``--property``,
``--ltl``, ``--hoa`` or ``--parity``), ``.pomdp`` (any case) Cassandra files (objective from
``--target``/``--avoid`` over the file's state names, or ``--ltl``/``--hoa``), anything else
the PPS text format of the ICRA 2015 tool (priorities in the file).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from almostsure.explicit.ltl_product import automaton_product, letter_of
from almostsure.explicit.objective import apply_objective as apply_priorities, with_priorities
from almostsure.explicit.prism_build import build_explicit
from almostsure.explicit.solver import fast_path
from almostsure.frontend.cassandra import read_cassandra
from almostsure.frontend.constants import parse_constants
from almostsure.frontend.drn import read_drn
from almostsure.frontend.errors import InputError, print_warnings
from almostsure.frontend.formats import PRISM_SUFFIXES
from almostsure.frontend.ir import Automaton, ExplicitModel, ExplicitPomdp
from almostsure.frontend.objectives import Objective
from almostsure.frontend.pps import read_pps
from almostsure.frontend.prism_ast import Expr
from almostsure.frontend.prism_parser import read_program
from almostsure.frontend.prism_semantics import model_formulas
from almostsure.frontend.priorities import normalise
from almostsure.frontend.state_expressions import state_priorities, states_satisfying
from almostsure.frontend.textfile import listing

from .objective import apply_objective, chosen_objective

if TYPE_CHECKING:
    from .api import Request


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


def load_model(request: Request) -> Loaded:
    """Read the model named on the command line and apply its objective."""
    suffix = Path(request.file).suffix.lower()
    if suffix in PRISM_SUFFIXES:
        return _load_prism(request)
    _refuse_prism_options(request, "PRISM-language models")
    if suffix == ".pomdp":
        return _load_cassandra(request)
    _refuse_options(request, ("target", "avoid"), "Cassandra models")
    if suffix == ".drn":
        model = read_drn(request.file)
        return _objective(model, request, _model_sizes(model), {})
    _refuse_options(request, ("ltl", "hoa", "prop", "props", "parity"),
                    "PRISM-language, DRN and Cassandra models (a PPS file carries its own "
                    "priorities)")
    pomdp = read_pps(request.file)
    return Loaded(pomdp, reach_target=_reach_target(pomdp), info=_sizes(pomdp))


def printed_warnings(request: Request) -> set[str]:
    """The warnings printed so far in this run (kept on the request, shared by its copies:
    the symbolic engine's check builds the model a second time)."""
    return vars(request).setdefault("printed_warnings", set())


def _load_prism(request: Request) -> Loaded:
    _refuse_options(request, ("target", "avoid"), "Cassandra models")
    constants: dict[str, str] = {}
    for text in request.const:
        constants.update(parse_constants(text))
    program = read_program(request.file)
    built = build_explicit(program, constants, fix_deadlocks=not request.no_fix_deadlocks,
                           disabled_to_sink=request.disabled_to_sink, max_states=request.max_states)
    print_warnings(built.warnings, printed_warnings(request))
    info = {"states": built.model.num_states, "choices": built.stats["choices"],
            "observations": built.stats["observations"]}
    return _objective(built.model, request, info, built.constants, model_formulas(program))


def _no_formulas(expr: Expr) -> Expr:
    return expr


@dataclass(frozen=True)
class _ExplicitTarget:
    """The model state by state, as the objective dispatch of ``almostsure.objective`` sees
    it (its :class:`~almostsure.objective.Target`)."""

    model: ExplicitModel
    info: dict[str, Any]
    constants: Mapping[str, Any]

    @property
    def labels(self) -> Mapping[str, frozenset[int]]:
        return self.model.labels

    def satisfying(self, expr: Expr, file: str) -> frozenset[int]:
        return states_satisfying(self.model, expr, self.constants, file)

    def parity(self, expr: Expr, text: str) -> Loaded:
        priority = state_priorities(self.model, expr, self.constants, "--parity")
        return Loaded(with_priorities(self.model, priority), self.model, None,
                      dict(self.info, objective="parity"), (("objective", text),))

    def reach(self, objective: Objective, text: str, reading: dict[str, str]) -> Loaded:
        loaded = _with_objective(self.model, objective, text, dict(self.info, **reading))
        return replace(loaded, describe=loaded.describe + tuple(reading.items()))

    def letters(self, ap_sets: dict[str, frozenset[int]],
                aps: Sequence[str]) -> list[frozenset[str]]:
        return _letters(self.model, ap_sets, tuple(aps))

    def product(self, automaton: Automaton, ap_sets: dict[str, frozenset[int]],
                text: str) -> Loaded:
        return _product(self.model, automaton, ap_sets, text, self.info)


def _objective(model: ExplicitModel, request: Request, info: dict[str, Any],
               constants: Mapping[str, Any],
               expand: Callable[[Expr], Expr] = _no_formulas) -> Loaded:
    """Apply the objective the options give (``almostsure.objective``); ``expand`` replaces
    the model's formula names in their expressions."""
    return apply_objective(chosen_objective(request), _ExplicitTarget(model, info, constants),
                           request.ltl_backend, expand)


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


def _load_cassandra(request: Request) -> Loaded:
    model = read_cassandra(request.file)
    info = _model_sizes(model)
    if request.target is None and request.avoid is None and any(
            getattr(request, option) is not None for option in ("ltl", "hoa", "prop", "props",
                                                             "parity")):
        return _objective(model, request, info, {})
    if request.target is None:
        raise InputError("a Cassandra model needs an objective: --target S1,S2 (and "
                         "optionally --avoid S3), or --ltl/--hoa/--prop", request.file)
    target = _named_states(model, request.target, "--target")
    avoid = _named_states(model, request.avoid, "--avoid") - target if request.avoid else frozenset()
    objective = Objective("reach_avoid" if avoid else "reach", target, avoid)
    text = f"reach {request.target}" + (f" avoiding {request.avoid}" if avoid else "")
    return _with_objective(model, objective, text, info)


def _with_objective(model: ExplicitModel, objective: Objective, text: str,
                    info: dict[str, Any]) -> Loaded:
    pomdp = apply_priorities(model, objective)
    reach = objective.target if objective.kind != "safety" else None
    return Loaded(pomdp, model, reach, dict(info, objective=objective.kind),
                  (("objective", f"{text} [{objective.kind}]"),))


def _named_states(model: ExplicitModel, names: str, option: str) -> frozenset[int]:
    states: frozenset[int] = frozenset()
    for name in (n.strip() for n in names.split(",")):
        if name not in model.labels:
            raise InputError(f"unknown state {name!r}, expected a state name of the file "
                             f"(states: {listing(sorted(model.labels))})", option)
        states |= model.labels[name]
    return states


def _refuse_options(request: Request, options: tuple[str, ...], only: str) -> None:
    for option in options:
        if getattr(request, option) is not None:
            raise InputError(f"--{option} applies only to {only}", request.file)


def _refuse_prism_options(request: Request, only: str) -> None:
    for option, given in (("const", request.const), ("no-fix-deadlocks", request.no_fix_deadlocks),
                          ("disabled-to-sink", request.disabled_to_sink)):
        if given:
            raise InputError(f"--{option} applies only to {only}", request.file)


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
