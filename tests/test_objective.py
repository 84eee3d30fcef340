"""Tests of explicit/objective.py: state formulas, classification of properties, the priority
encoding, and the engine's verdicts on small hand-built models."""

from __future__ import annotations

from typing import Mapping

import pytest

from almostsure.frontend.objectives import Objective, classify

from almostsure.explicit.objective import apply_objective

from almostsure.frontend.state_expressions import constant_values, states_satisfying
from almostsure.explicit.solver import solve
from almostsure.frontend.errors import InputError
from almostsure.frontend.ir import ExplicitModel
from almostsure.frontend.prism_ast import Expr
from almostsure.frontend.props import Atom, parse_properties, parse_property

Row = tuple[str, str, Mapping[str, Mapping[str, float]] | str]
"""(state, observation, {action: {successor: probability}}) with a missing action disabled, or
"–" for a self-loop under every action."""


def model(rows: list[Row], labels: Mapping[str, set[str]], actions: tuple[str, ...] = ("a", "b"),
          variables: tuple[str, ...] = (),
          valuations: tuple[tuple[int | bool, ...], ...] = ()) -> ExplicitModel:
    """An :class:`ExplicitModel` from rows (see :data:`Row`); the first row is the initial
    state."""
    names = [row[0] for row in rows]
    index = {name: i for i, name in enumerate(names)}
    observations = list(dict.fromkeys(row[1] for row in rows))
    transitions = []
    for name, _, columns in rows:
        if columns == "–":
            columns = {a: {name: 1.0} for a in actions}
        transitions.append(tuple(tuple(sorted((index[t], p) for t, p in columns[a].items()))
                                 if a in columns else () for a in actions))
    return ExplicitModel(
        name="test", states=tuple(names), actions=actions, observations=tuple(observations),
        observation=tuple(observations.index(row[1]) for row in rows), initial=0,
        transitions=tuple(transitions),
        labels={label: frozenset(index[s] for s in members) for label, members in labels.items()},
        variables=variables, valuations=valuations)


def objective_of(m: ExplicitModel, prop_text: str, **constants) -> Objective:
    prop = parse_property(prop_text)
    return classify(prop, lambda e: states_satisfying(m, e, constants))


def verdict(m: ExplicitModel, prop_text: str) -> bool:
    g = apply_objective(m, objective_of(m, prop_text))
    solution = solve(g)
    assert solution.verdict == solve(g, method="general").verdict
    return solution.verdict


def half(x: str, y: str) -> dict[str, float]:
    return {x: 0.5, y: 0.5}


# E1 of ALGORITHM.md 9.1: belief-support memory is needed (observation-memoryless fails).
E1 = model([("i", "zi", {"a": half("u1", "u2"), "b": half("u1", "u2")}),
            ("u1", "zp", {"a": {"m1": 1}, "b": {"m1": 1}}),
            ("u2", "zq", {"a": {"m2": 1}, "b": {"m2": 1}}),
            ("m1", "zm", {"a": {"goal": 1}, "b": {"sink": 1}}),
            ("m2", "zm", {"a": {"sink": 1}, "b": {"goal": 1}}),
            ("goal", "zg", "–"), ("sink", "zs", "–")], {"goal": {"goal"}})
# E2: the fully observable MDP wins, the POMDP does not (the first choice at zm is blind).
E2 = model([("i", "zi", {"a": half("m1", "m2"), "b": half("m1", "m2")}),
            ("m1", "zm", {"a": {"goal": 1}, "b": {"sink": 1}}),
            ("m2", "zm", {"a": {"sink": 1}, "b": {"goal": 1}}),
            ("goal", "zg", "–"), ("sink", "zs", "–")], {"goal": {"goal"}, "sink": {"sink"}})
# E4: probabilities matter; the hidden state t never leaves, so P(goal) = 1/2.
E4 = model([("i", "zi", {"a": half("t", "t2")}), ("t", "zo", {"a": {"t": 1}}),
            ("t2", "zo", {"a": half("t2", "goal")}), ("goal", "zg", "–")],
           {"goal": {"goal"}}, actions=("a",))
# Retrying wins reachability, but every try risks "bad": reach-avoid is impossible.
RETRY = model([("i", "z", {"a": half("goal", "bad"), "b": {"i": 1}}),
               ("bad", "z", {"a": {"i": 1}, "b": {"i": 1}}),
               ("goal", "zg", "–")], {"goal": {"goal"}, "bad": {"bad"}, "notbad": {"i", "goal"}})
# Safety that needs memory: at zm, m1 must play a and m2 must play b, then start again.
SAFE = model([("i", "zi", {"a": half("l", "r"), "b": half("l", "r")}),
              ("l", "zl", {"a": {"m1": 1}, "b": {"m1": 1}}),
              ("r", "zr", {"a": {"m2": 1}, "b": {"m2": 1}}),
              ("m1", "zm", {"a": {"i": 1}, "b": {"bad": 1}}),
              ("m2", "zm", {"a": {"bad": 1}, "b": {"i": 1}}),
              ("bad", "zb", "–")], {"bad": {"bad"}})


@pytest.mark.parametrize("m, prop, expected", [
    (E1, 'Pmax=? [ F "goal" ]', True),
    (E2, 'Pmax=? [ F "goal" ]', False),
    (E4, 'P>=1 [ F "goal" ]', False),
    (RETRY, 'Pmax=? [ F "goal" ]', True),
    (RETRY, 'Pmax=? [ "notbad" U "goal" ]', False),
    (RETRY, 'Pmax=? [ !"bad" U "goal" ]', False),
    (RETRY, 'Pmax>=1 [ true U "goal" ]', True),
    (RETRY, 'P=? [ G !"goal" ]', True),
    (RETRY, 'P=? [ G "notbad" ]', True),
    (E2, 'P=? [ G !"sink" ]', False),
    (SAFE, 'Pmax=? [ G !"bad" ]', True),
    (SAFE, 'Pmax=? [ G !"bad" & !"init" ]', False),
])
def test_verdicts(m: ExplicitModel, prop: str, expected: bool) -> None:
    assert verdict(m, prop) is expected


def test_reach_objectives_take_the_reachability_fast_path() -> None:
    for prop in ('Pmax=? [ F "goal" ]', 'Pmax=? [ !"bad" U "goal" ]'):
        assert solve(apply_objective(RETRY, objective_of(RETRY, prop))).method == "reach"
    assert solve(apply_objective(SAFE, objective_of(SAFE, 'P=? [G !"bad"]'))).method == "buchi"


def test_hidden_target_is_accepted() -> None:
    """PRISM refuses a target that is not observable (nonobs-target.prism); we do not: t and u
    look alike, only t is the target, and playing a forever reaches it."""
    m = model([("i", "zi", {"a": half("t", "u")}), ("t", "z", "–"), ("u", "z", {"a": {"t": 1}})],
              {}, actions=("a",), variables=("o", "s"),
              valuations=((0, 0), (2, 2), (2, 1)))
    assert objective_of(m, "Pmax=? [ F o>=2&s=2 ]") == Objective("reach", frozenset({1}))
    assert verdict(m, "Pmax=? [ F o>=2&s=2 ]") is True


# ------------------------------------------------------------------------------- encoding


def test_reach_encoding() -> None:
    g = apply_objective(RETRY, Objective("reach", frozenset({2})))
    assert (g.states, g.actions, g.observations, g.observation, g.initial) == \
        (RETRY.states, RETRY.actions, RETRY.observations, RETRY.observation, 0)
    assert g.priority == (1, 1, 0)
    assert g.successors == ((frozenset({1, 2}), frozenset({0})), (frozenset({0}),) * 2,
                            (frozenset({2}),) * 2)


def test_reach_avoid_encoding_makes_avoid_absorbing_and_losing() -> None:
    g = apply_objective(RETRY, Objective("reach_avoid", frozenset({2}), frozenset({1})))
    assert g.priority == (1, 1, 0)
    assert g.successors[1] == (frozenset({1}),) * 2


def test_safety_encoding() -> None:
    g = apply_objective(RETRY, Objective("safety", frozenset(), frozenset({1})))
    assert g.priority == (0, 1, 0)
    assert g.successors == ((frozenset({1, 2}), frozenset({0})), (frozenset({1}),) * 2,
                            (frozenset({2}),) * 2)


# Action b is disabled in s; the enabled sets depend only on the observation.
DISABLED = model([("i", "zi", {"a": {"s": 1}, "b": {"s": 1}}), ("s", "zs", {"a": {"goal": 1}}),
                  ("goal", "zg", "–")], {"goal": {"goal"}})
# s1 and s2 look alike but enable different actions: every choice at z may be disabled.
MIXED = model([("i", "zi", {"a": half("s1", "s2"), "b": half("s1", "s2")}),
               ("s1", "z", {"a": {"goal": 1}}), ("s2", "z", {"b": {"goal": 1}}),
               ("goal", "zg", "–")], {"goal": {"goal"}})


def test_disabled_actions_go_to_one_fresh_sink() -> None:
    g = apply_objective(DISABLED, Objective("reach", frozenset({2})))
    assert g.states == ("i", "s", "goal", "⊥")
    assert g.observations == ("zi", "zs", "zg", "⊥") and g.observation == (0, 1, 2, 3)
    assert g.priority == (1, 1, 0, 1)
    assert g.successors[1] == (frozenset({2}), frozenset({3}))
    assert g.successors[3] == (frozenset({3}),) * 2
    assert verdict(DISABLED, 'Pmax=? [F "goal"]') is True


def test_no_sink_without_disabled_actions_outside_absorbing_states() -> None:
    m = model([("i", "zi", {"a": {"goal": 1}, "b": {"i": 1}}), ("goal", "zg", {})],
              {"goal": {"goal"}})
    g = apply_objective(m, Objective("reach", frozenset({1})))
    assert g.states == ("i", "goal")
    assert g.successors == ((frozenset({1}), frozenset({0})), (frozenset({1}),) * 2)


def test_sink_loses_when_enabled_sets_do_not_follow_the_observation() -> None:
    assert verdict(MIXED, 'Pmax=? [F "goal"]') is False


def test_sink_name_is_fresh() -> None:
    m = model([("⊥", "⊥", {"a": {"g": 1}}), ("g", "zg", "–")], {"g": {"g"}})
    g = apply_objective(m, Objective("reach", frozenset({1})))
    assert g.states[-1] == "⊥'" and g.observations[-1] == "⊥'"


def test_objective_validation() -> None:
    with pytest.raises(ValueError):
        Objective("buchi", frozenset())
    with pytest.raises(ValueError):
        Objective("reach_avoid", frozenset({1}), frozenset({1}))
    with pytest.raises(ValueError):
        apply_objective(RETRY, Objective("reach", frozenset({7})))


# -------------------------------------------------------------------------- classification


@pytest.mark.parametrize("prop, expected", [
    ('Pmax=? [ F "goal" ]', Objective("reach", frozenset({2}))),
    ('P>=1 [ F "goal" | "bad" ]', Objective("reach", frozenset({1, 2}))),
    ('Pmax=? [ "notbad" U "goal" ]', Objective("reach_avoid", frozenset({2}), frozenset({1}))),
    ('Pmax>=1 [ !"bad" U "goal" ]', Objective("reach_avoid", frozenset({2}), frozenset({1}))),
    ('P=? [ true U "goal" ]', Objective("reach", frozenset({2}))),
    ('P=? [ "bad" U "goal" ]', Objective("reach_avoid", frozenset({2}), frozenset({0}))),
    ('P=? [ G "notbad" ]', Objective("safety", frozenset(), frozenset({1}))),
    ('P=? [ G true ]', Objective("safety", frozenset())),
    ('P=? [ F false ]', Objective("reach", frozenset())),
])
def test_classify(prop: str, expected: Objective) -> None:
    assert objective_of(RETRY, prop) == expected


@pytest.mark.parametrize("prop", ['P>=1 [ G F "goal" ]', 'P>=1 [ F "a" & F "goal" ]',
                                  'P>=1 [ X "goal" ]', 'P>=1 [ "goal" ]',
                                  'P>=1 [ "bad" W "goal" ]'])
def test_general_ltl_is_left_to_the_automaton_translation(prop: str) -> None:
    assert classify(parse_property(prop), lambda e: states_satisfying(RETRY, e)) is None


@pytest.mark.parametrize("prop, expected", [
    ('Pmin=? [ F "goal" ]', "Pmin asks about every controller; almostsure decides whether some "
                            "controller wins almost surely"),
    ('  Rmin=? [ F "goal" ]', "reward properties (R operator) are not supported; almostsure "
                              "decides probability-1 objectives (use P)"),
    ('R{"r"}max=? [ F "goal" ]', "reward properties (R operator) are not supported; "
                                 "almostsure decides probability-1 objectives (use P)"),
    ('filter(state, Pmax=? [ F "goal" ], "init")',
     "filter(...) properties are not supported; almostsure answers for the initial state "
     "(give the P operator alone)"),
    ('multi(Pmax=? [ F "goal" ], Pmax=? [ F "bad" ])',
     "multi-objective properties (multi(...)) are not supported"),
    ('Pmax>0.99 [ F "goal" ]', "the probability bound >0.99 is not supported; almostsure "
                               "decides whether some controller wins with probability 1 (use "
                               "Pmax=? or P>=1)"),
    ('P>0 [ F "goal" ]', "the probability bound >0 is not supported; almostsure decides "
                         "whether some controller wins with probability 1 (use Pmax=? or "
                         "P>=1)"),
])
def test_refusals(prop: str, expected: str) -> None:
    text = f"// comment\n{prop}"
    (parsed,) = parse_properties(text, "r.props")
    with pytest.raises(InputError) as info:
        classify(parsed, lambda e: states_satisfying(RETRY, e))
    column = 1 + len(prop) - len(prop.lstrip())
    assert str(info.value) == f"r.props:2:{column}: {expected}"


# ---------------------------------------------------------------------------- state formulas

GRID = model([("0,0", "z", "–"), ("1,0", "z", "–"), ("1,1", "z", "–"), ("2,1", "z", "–")],
             {"goal": {"2,1"}}, variables=("x", "b"),
             valuations=((0, False), (1, False), (1, True), (2, True)))


def sat(text: str, **constants) -> set[int]:
    prop = parse_property(f"P=? [ F {text} ]")
    assert isinstance(prop.path.operand, Atom)
    return set(states_satisfying(GRID, prop.path.operand.expr, constants))


def expr_of(text: str) -> Expr:
    return parse_property(f"P=? [ F {text} ]").path.operand.expr


@pytest.mark.parametrize("text, expected", [
    ('"goal"', {3}), ('!"goal"', {0, 1, 2}), ('"init"', {0}), ("b", {2, 3}), ("x=1", {1, 2}),
    ("x>=1 & !b", {1}), ("x<1 | b", {0, 2, 3}), ("b => x=2", {0, 1, 3}), ("b <=> x>=1", {0, 2, 3}),
    ("x+1 = 2*x", {1, 2}), ("x/2 = 0.5", {1, 2}), ("-x < -1", {3}), ("x - 1 != 0", {0, 3}),
    ("b = (x=2)", {0, 1, 3}), ("(b ? x : 5) = 1", {2}), ("(x>0 ? 0.5 : 1) < 1", {1, 2, 3}),
    ("min(x, 1) = 1 & max(x, 1, 0) = 1", {1, 2}), ("floor(x/2) = 0", {0, 1, 2}),
    ("ceil(x/2) = 1", {1, 2, 3}), ("pow(x, 2) = 4", {3}), ("pow(2.0, x) = 2", {1, 2}),
    ("mod(x, 2) = 0", {0, 3}), ("log(x+1, 2) >= 1", {1, 2, 3}), ("x = K", {3}),
    ("true & b", {2, 3}), ("x = 3 & 1/0 > 1", set()),
])
def test_states_satisfying(text: str, expected: set[int]) -> None:
    assert sat(text, K=2) == expected


@pytest.mark.parametrize("text, expected", [
    ('"goal" | "target"', '<--prop>:1:18: unknown label "target" (labels: "init", "goal")'),
    ("y = 1", "<--prop>:1:9: unknown name y (variables and constants: x, b, K)"),
    ("x", "<--prop>:1:9: a state formula must be Boolean, but x is int"),
    ("x + 1.5", "<--prop>:1:9: a state formula must be Boolean, but (x + 1.5) is double"),
    ("x & b", "<--prop>:1:9: the operand x of & must be Boolean, but it is int"),
    ("!x", "<--prop>:1:10: the operand x of ! must be Boolean, but it is int"),
    ("b < 1", "<--prop>:1:9: the operand b of < must be a number, but it is bool"),
    ("b = 1", "<--prop>:1:13: the operand 1 of = must be Boolean, but it is int"),
    ("x = b", "<--prop>:1:13: the operand b of = must be a number, but it is bool"),
    ("-b", "<--prop>:1:10: the operand b of - must be a number, but it is bool"),
    ("(x ? 1 : 2) = 1", "<--prop>:1:10: the operand x of ? must be Boolean, but it is int"),
    ("(b ? 1 : true)", "<--prop>:1:10: the branches of ? : have types int and bool"),
    ("sqrt(x) = 1", "<--prop>:1:9: unknown function sqrt (functions: min, max, floor, ceil, "
                    "pow, mod, log)"),
    ("min(x) = 1", "<--prop>:1:9: min takes at least 2 arguments, not 1"),
    ("floor(x, 1) = 1", "<--prop>:1:9: floor takes 1 arguments, not 2"),
    ("mod(x, 0.5) = 1", "<--prop>:1:9: mod takes int arguments"),
    ("mod(b, 2) = 1", "<--prop>:1:13: the operand b of mod must be a number, but it is bool"),
    ("x / (x - 1) > 0", "<--prop>:1:9: division by zero"),
    ("mod(x, x) = 0", "<--prop>:1:9: mod(x, x) is undefined (integer modulo by zero)"),
    ("pow(x, -1) = 1", "<--prop>:1:9: pow(x, -1) is undefined (negative exponent of an int "
                       "power)"),
    ("log(x, 2) > 0", "<--prop>:1:9: log(x, 2) is undefined (math domain error)"),
])
def test_state_formula_errors(text: str, expected: str) -> None:
    with pytest.raises(InputError) as info:
        sat(text, K=2)
    assert str(info.value) == expected


def test_model_label_init_overrides_the_built_in_one() -> None:
    m = model([("s0", "z", "–"), ("s1", "z", "–")], {"init": {"s1"}})
    assert states_satisfying(m, expr_of('"init"')) == frozenset({1})


# ------------------------------------------------------------------------------ constants


def test_constant_values() -> None:
    (prop,) = parse_properties("const int K;\nconst double p = K/4;\nconst M = K+1;\n"
                               "const double q = 2;\nconst bool c = K > 2;\nP=? [F x=M]", "c.props")
    values = constant_values(prop.constants, {"K": 2, "N": 9}, prop.file)
    assert values == {"K": 2, "N": 9, "p": 0.5, "M": 3, "q": 2.0, "c": False}
    assert isinstance(values["q"], float)
    assert states_satisfying(GRID, prop.path.operand.expr, values) == frozenset()


@pytest.mark.parametrize("text, given, expected", [
    ("const int K;", {}, "c.props:1:1: constant K has no value"),
    ("const int K = 1;", {"K": 2}, "c.props:1:1: constant K is already defined"),
    ("const int K = 0.5;", {}, "c.props:1:1: constant K is declared int but its value is double"),
    ("const bool B;", {"B": 1}, "c.props:1:1: constant B is declared bool but its value is int"),
    ("const int K = L;", {}, "c.props:1:15: unknown name L (variables and constants: none)"),
])
def test_constant_errors(text: str, given: dict, expected: str) -> None:
    (prop,) = parse_properties(f"{text} P=? [F true]", "c.props")
    with pytest.raises(InputError) as info:
        constant_values(prop.constants, given, prop.file)
    assert str(info.value) == expected


def test_given_int_for_a_double_constant_is_converted() -> None:
    (prop,) = parse_properties("const double sl; P=? [F true]")
    assert constant_values(prop.constants, {"sl": 1}, prop.file) == {"sl": 1.0}
