"""``symbolic.compile.compile_model`` and ``symbolic.automaton.automaton_product`` against the
explicit model and ``explicit/ltl_product.py``.

Both sides are decoded to names: a state is (name, priority) (the explicit product names
(s, q, p) "s | q", so the priority tells apart the states that only p distinguishes), and
the symbolic product must have the explicit product's states, initial state, observations,
labels, (state, action, successor) triples and priorities.  Models: the PRISM case studies
with the LTL properties of their ``.props`` files, and random small models with random
labels and random LTL formulas.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from almostsure.explicit.ltl_product import automaton_product as explicit_product
from almostsure.explicit.ltl_product import letter_of
from almostsure.frontend.state_expressions import states_satisfying
from almostsure.explicit.prism_build import build_explicit
from almostsure.frontend.ir import Automaton, ExplicitModel
from almostsure.frontend.ltl.translate import atom_expressions, atoms, translate
from almostsure.frontend.prism_parser import read_program
from almostsure.frontend.props import Formula, parse_ltl, read_properties
from almostsure.symbolic import bits
from almostsure.symbolic.automaton import automaton_product, produced_letters
from almostsure.symbolic.backend import Bdd
from almostsure.symbolic.compile import StateCode, compile_model
from almostsure.symbolic.model import SymbolicModel

PRISM = Path(__file__).resolve().parents[1] / "models" / "prism"
CASES = {"mazeA": "maze.props", "mazeB": "maze.props", "mazeC": "maze.props",
         "hallway": "hallway.props", "hallway2": "hallway.props"}
BACKENDS = ["cudd", "autoref"]

State = tuple[str, int]
"""A state by its name and its priority."""


@dataclass(frozen=True)
class Decoded:
    """A model with priorities, by state names."""

    states: frozenset[State]
    initial: State
    observation: Mapping[State, str]
    labels: Mapping[str, frozenset[State]]
    moves: frozenset[tuple[State, str, State]]


def decode(m: SymbolicModel, priority_of: Callable[[StateCode], int]) -> Decoded:
    """``m`` by names; ``priority_of(code)`` is the priority of the state ``code``."""
    enc = m.enc

    def states(u: Bdd) -> list[State]:
        return [(m.name_of(code), priority_of(code)) for code in enc.rows(u, m.state)]

    every = states(m.states)
    assert len(set(every)) == len(every), "two states with the same name and priority"
    [initial] = states(m.initial)
    observation = {v: m.observations[z] for z, u in enumerate(m.observation) for v in states(u)}
    assert observation.keys() == set(every), "the observations do not partition the states"
    width = len(m.state)
    columns = [*m.state, "a", *((group, True) for group in m.state)]
    moves = frozenset(((m.name_of(row[:width]), priority_of(row[:width])), m.actions[row[width]],
                       (m.name_of(row[width + 1:]), priority_of(row[width + 1:])))
                      for row in enc.rows(m.trans, columns))
    return Decoded(frozenset(every), initial, observation,
                   {name: frozenset(states(u)) for name, u in m.labels.items()}, moves)


def symbolic_priority(m: SymbolicModel, priority: Mapping[int, Bdd]) -> Callable[[StateCode], int]:
    """The priority of a state of ``m`` from the predicates ``priority``, which must
    partition ``m.states``."""
    of = {code: r for r, u in priority.items() for code in m.enc.rows(u, m.state)}
    assert len(of) == m.count(m.states) == sum(m.count(u) for u in priority.values())
    return lambda code: of[code]


def symbolic_side(model: ExplicitModel, automaton: Automaton,
                  ap_states: Mapping[str, frozenset[int]], backend: str = "cudd",
                  compiled: SymbolicModel | None = None) -> Decoded:
    """automaton_product(compile_model(model), automaton, ap), decoded."""
    m = compiled or compile_model(model, backend)
    ap = {x: bits.from_values(m.enc.bdd, m.enc.bits("s"), members)
          for x, members in ap_states.items()}
    product, priority = automaton_product(m, automaton, ap)
    return decode(product, symbolic_priority(product, priority))


def explicit_side(model: ExplicitModel, automaton: Automaton,
                  ap_states: Mapping[str, frozenset[int]], backend: str = "cudd") -> Decoded:
    """compile_model(explicit_product(model, automaton)), decoded."""
    product, priority = explicit_product(model, automaton, ap_states)
    return decode(compile_model(product, backend), lambda code: priority[code[0]])


def ap_states_of(model: ExplicitModel, formula: Formula) -> dict[str, frozenset[int]]:
    return {x: states_satisfying(model, expr) for x, expr in atom_expressions(formula).items()}


def model_letters(model: ExplicitModel, ap_states: Mapping[str, frozenset[int]],
                  aps: tuple[str, ...]) -> list[frozenset[str]]:
    return sorted({letter_of(model, ap_states, aps, s) for s in range(model.num_states)},
                  key=sorted)


def agree(model: ExplicitModel, formula: Formula, all_letters: bool,
          backend: str = "cudd") -> None:
    """The symbolic product is the explicit one, with the automaton over all letters or over
    the model's letters only."""
    ap_states = ap_states_of(model, formula)
    automaton = translate(formula, None if all_letters else
                          model_letters(model, ap_states, atoms(formula)))
    assert (symbolic_side(model, automaton, ap_states, backend)
            == explicit_side(model, automaton, ap_states, backend))


# --- compile_model --------------------------------------------------------------------------

TWO_STATES = ExplicitModel(
    name="two", states=("u", "v"), actions=("a", "b"), observations=("z",), observation=(0, 0),
    initial=1, transitions=((((0, 0.5), (1, 0.5)), ()), (((0, 1.0), (1, 0.0)), ((1, 1.0),))),
    labels={"t": frozenset({0}), "none": frozenset()})


@pytest.mark.parametrize("backend", BACKENDS)
def test_compile_model_keeps_positive_probabilities_of_enabled_actions(backend: str) -> None:
    m = compile_model(TWO_STATES, backend)
    assert decode(m, lambda code: 0) == Decoded(
        frozenset({("u", 0), ("v", 0)}), ("v", 0), {("u", 0): "z", ("v", 0): "z"},
        {"t": frozenset({("u", 0)}), "none": frozenset()},
        frozenset({(("u", 0), "a", ("u", 0)), (("u", 0), "a", ("v", 0)),
                   (("v", 0), "a", ("u", 0)), (("v", 0), "b", ("v", 0))}))
    assert (m.name, m.actions, m.state, m.evaluate) == ("two", ("a", "b"), ("s",), None)


# --- the product on hand-made inputs --------------------------------------------------------

@pytest.mark.parametrize("backend", BACKENDS)
def test_the_start_reads_the_initial_label(backend: str) -> None:
    """LTL.md 3.5: the start is (s0, delta(q0, L(s0))), so F "t" holds at once in a state
    labelled t: every state of the product has the accepting priority of that edge."""
    one = ExplicitModel(name="one", states=("s",), actions=("a",), observations=("z",),
                        observation=(0,), initial=0, transitions=((((0, 1.0),),),),
                        labels={"t": frozenset({0})})
    formula = parse_ltl('F "t"')
    automaton = translate(formula)
    decoded = symbolic_side(one, automaton, ap_states_of(one, formula), backend)
    assert decoded == explicit_side(one, automaton, ap_states_of(one, formula), backend)
    assert all(r % 2 == 0 for _, r in decoded.states)


def test_two_products_of_one_model() -> None:
    """A second product of the same compiled model takes fresh automaton groups."""
    m = compile_model(TWO_STATES)
    for text in ('G F "t"', '"t" U (G !"t")'):
        formula = parse_ltl(text)
        automaton = translate(formula)
        ap_states = ap_states_of(TWO_STATES, formula)
        assert (symbolic_side(TWO_STATES, automaton, ap_states, compiled=m)
                == explicit_side(TWO_STATES, automaton, ap_states))
    assert {"q_aut", "p_aut", "q_aut2", "p_aut2"} <= m.enc.groups.keys()


def test_only_the_letters_the_model_produces_are_built() -> None:
    m = compile_model(TWO_STATES)
    ap = {x: m.labels[x] for x in ("t", "none")}
    letters = produced_letters(m, ("t", "none", "t"), ap)
    assert letters.keys() == {frozenset({"t"}), frozenset()}
    assert [code for code, in m.enc.rows(letters[frozenset({"t"})], m.state)] == [0]


def test_a_letter_the_automaton_does_not_read_is_an_error() -> None:
    formula = parse_ltl('F "t"')
    automaton = translate(formula, [frozenset({'"t"'})])
    m = compile_model(TWO_STATES)
    with pytest.raises(ValueError, match="does not read the letter {}"):
        automaton_product(m, automaton, {'"t"': m.labels["t"]})


# --- the case studies -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def case_models() -> dict[str, ExplicitModel]:
    return {name: build_explicit(read_program(PRISM / f"{name}.prism")).model for name in CASES}


@pytest.mark.parametrize("name", CASES)
def test_case_studies_with_their_properties(name: str, case_models) -> None:
    for index, prop in enumerate(read_properties(PRISM / CASES[name])):
        agree(case_models[name], prop.path, all_letters=index % 2 == 0)


def test_a_case_study_on_autoref(case_models) -> None:
    [prop] = [p for p in read_properties(PRISM / "maze.props") if p.name == "recurrence_avoid"]
    agree(case_models["mazeC"], prop.path, all_letters=True, backend="autoref")


# --- random models and formulas -------------------------------------------------------------

LABELS = ("l0", "l1", "l2")


def formulas() -> st.SearchStrategy[str]:
    """LTL formulas over LABELS (fully parenthesised text)."""
    atom = st.sampled_from([f'"{x}"' for x in LABELS] + ["true"])
    return st.recursive(atom, lambda sub: st.one_of(
        st.builds(lambda op, f: f"({op} {f})", st.sampled_from("!XFG"), sub),
        st.builds(lambda f, op, g: f"({f} {op} {g})", sub, st.sampled_from(["&", "|", "U", "R"]),
                  sub)), max_leaves=5)


@st.composite
def models(draw) -> ExplicitModel:
    """1 to 6 states, 1 to 3 actions (some disabled), 1 to 3 observations, random labels.
    (No successors of probability 0: no builder makes them, and the explicit product follows
    them.)"""
    n = draw(st.integers(1, 6))
    k = draw(st.integers(1, 3))
    states = st.integers(0, n - 1)

    def distribution() -> tuple[tuple[int, float], ...]:
        if draw(st.integers(0, 4)) == 0:
            return ()
        targets = sorted(draw(st.sets(states, min_size=1, max_size=3)))
        return tuple((t, 1 / len(targets)) for t in targets)

    observations = draw(st.integers(1, 3))
    return ExplicitModel(
        name="random", states=tuple(f"s{i}" for i in range(n)),
        actions=tuple(f"a{i}" for i in range(k)),
        observations=tuple(f"z{i}" for i in range(observations)),
        observation=tuple(draw(st.integers(0, observations - 1)) for _ in range(n)),
        initial=draw(states),
        transitions=tuple(tuple(distribution() for _ in range(k)) for _ in range(n)),
        labels={x: frozenset(draw(st.sets(states))) for x in LABELS})


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(models(), formulas(), st.booleans(), st.sampled_from(BACKENDS))
def test_random_models_and_formulas(model: ExplicitModel, text: str, all_letters: bool,
                                    backend: str) -> None:
    agree(model, parse_ltl(text), all_letters, backend)
