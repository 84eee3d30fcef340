"""The symbolic PRISM encoding (symbolic/prism_encode.py) against the explicit builder: the same
reachable states, actions, transitions, observations and labels, and the same errors."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from almostsure.frontend.state_expressions import states_satisfying
from almostsure.explicit.prism_build import BuildResult, build_explicit
from almostsure.frontend.constants import parse_constants
from almostsure.frontend.errors import InputError
from almostsure.frontend.prism_ast import LabelRef, Pos
from almostsure.frontend.prism_parser import parse_program, read_program
from almostsure.symbolic.model import SymbolicModel
from almostsure.symbolic.prism_encode import NodeLimitReached, encode_prism
from tests.test_prism_build import (BASE, EXPECTED, LARGER, REFUSED, STORM_DIALECT, SYNC, TINY,
                              test_error_message)

DECODE_LIMIT = 5000
"""Models up to this many states are compared state by state, larger ones by counts."""


def encode(text: str, constants: str = "", **options) -> SymbolicModel:
    """Parse ``text`` as ``m.prism`` and encode it."""
    return encode_prism(parse_program(text, "m.prism"), parse_constants(constants), **options)


def names(m: SymbolicModel, u) -> set[str]:
    """The states of ``u`` by name."""
    return {m.name_of(code) for code in m.enc.rows(u, list(m.state))}


def triples(m: SymbolicModel) -> set[tuple[str, str, str]]:
    """(state, action, successor) of ``trans``, by name."""
    n = len(m.state)
    columns = list(m.state) + ["a"] + [(g, True) for g in m.state]
    return {(m.name_of(row[:n]), m.actions[row[n]], m.name_of(row[n + 1:]))
            for row in m.enc.rows(m.trans, columns)}


def explicit_triples(result: BuildResult) -> set[tuple[str, str, str]]:
    model = result.model
    return {(model.states[s], model.actions[a], model.states[t])
            for s, row in enumerate(model.transitions) for a, dist in enumerate(row)
            for t, p in dist if p > 0}


def observation_sets(m: SymbolicModel) -> dict[str, set[str]]:
    return {name: names(m, u) for name, u in zip(m.observations, m.observation)}


def explicit_observation_sets(result: BuildResult) -> dict[str, set[str]]:
    model = result.model
    found: dict[str, set[str]] = {}
    for s, z in enumerate(model.observation):
        found.setdefault(model.observations[z], set()).add(model.states[s])
    return found


def assert_same(m: SymbolicModel, result: BuildResult, decode: bool = True) -> None:
    """The encoding and the explicit build agree (state by state when ``decode``)."""
    model = result.model
    assert m.actions == model.actions
    assert m.count(m.states) == model.num_states
    assert len(m.observations) == len(model.observations)
    assert set(m.labels) == set(model.labels)
    if not decode:
        n = len(m.state_vars) * 2 + len(m.enc.bits("a"))
        assert int(m.enc.bdd.count(m.trans, nvars=n)) == len(explicit_triples(result))
        for name, held in model.labels.items():
            assert m.count(m.labels[name]) == len(held)
        return
    assert names(m, m.states) == set(model.states)
    assert names(m, m.initial) == {model.states[model.initial]}
    assert triples(m) == explicit_triples(result)
    assert set(m.observations) == set(model.observations)
    if model.observations != model.states:
        assert observation_sets(m) == explicit_observation_sets(result)
    for name, held in model.labels.items():
        assert names(m, m.labels[name]) == {model.states[s] for s in held}
        ref = LabelRef(name, Pos(1, 1))
        expected = states_satisfying(model, ref, result.constants)
        assert names(m, m.evaluate(ref)) == {model.states[s] for s in expected}


CASES = [pytest.param(file, constants, marks=pytest.mark.slow) if (file, constants) in LARGER
         else (file, constants) for file, constants in sorted(EXPECTED)]


@pytest.mark.parametrize(("file", "constants"), CASES)
def test_real_file(external_models: Path, file: str, constants: str) -> None:
    program = read_program(external_models / file)
    result = build_explicit(program, parse_constants(constants))
    m = encode_prism(program, parse_constants(constants))
    assert_same(m, result, decode=result.model.num_states <= DECODE_LIMIT)


def without_states(message: str) -> str:
    """``message`` with its state valuations ``(x=1, y=true)`` and the action sets they enable
    blanked: the symbolic builder names states of the same breadth-first layers, not
    necessarily the explicit one's."""
    message = re.sub(r"\((\w+=\w+)(, \w+=\w+)*\)", "(...)", message)
    return re.sub(r"different actions: .* vs .* \(PRISM", "different actions: ... (PRISM", message)


@pytest.mark.parametrize(("file", "constants"), sorted(REFUSED))
def test_real_file_refused(external_models: Path, file: str, constants: str) -> None:
    path = external_models / file
    with pytest.raises(InputError) as info:
        encode_prism(read_program(path), parse_constants(constants))
    assert without_states(str(info.value)) == without_states(
        f"{path}:{REFUSED[file, constants]}")


@pytest.mark.parametrize("text", [TINY, SYNC, BASE])
def test_small_models(text: str) -> None:
    constants = "N=3" if text is BASE else ""
    assert_same(encode(text, constants), build_explicit(parse_program(text, "m.prism"),
                                                        parse_constants(constants)))


def test_observations_in_first_seen_order() -> None:
    assert encode(TINY).observations == ("o=0", "o=1")


def test_deadlock_warning() -> None:
    text = TINY.replace("[go] s=2 -> true;\n", "").replace("[stay] s>0", "[stay] s=1") \
        .replace("observables o", "observables s, o")
    m = encode(text)
    assert m.actions == ("[]", "go", "stay", "[deadlock]")
    assert names(m, m.labels["deadlock"]) == {"s=2, o=1"}
    assert m.warnings == ("1 deadlock state got a self-loop (--no-fix-deadlocks makes this an "
                          "error)",)


def test_disabled_to_sink_keeps_inconsistent_observations() -> None:
    text = TINY.replace("[stay] s>0", "[stay] s=1")
    with pytest.raises(InputError):
        encode(text)
    assert encode(text, disabled_to_sink=True).actions == ("[]", "go", "stay")


def test_evaluate_uses_constants_and_labels() -> None:
    """Property expressions see variables, constants and labels, and get the explicit
    engine's messages (its property compiler does not expand the model's formulas)."""
    m = encode(BASE, "N=3")
    expr = parse_program(BASE.replace('label "goal" = x = 3;',
                                      'label "goal" = x = 3;\nlabel "q" = x = N-1 & !"goal";'),
                         "m.prism").labels[-1].expr
    assert names(m, m.evaluate(expr)) == {"x=2, o=false", "x=2, o=true"}
    # no "as info": the error's traceback would hold this frame, and m, in a cycle
    with pytest.raises(InputError, match=r"a state formula must be Boolean, but \(?x \+ N\)? is int"):
        m.evaluate(parse_program(BASE.replace('x = 3;', 'x + N;'), "m.prism").labels[0].expr)
    with pytest.raises(InputError, match="unknown name near"):
        m.evaluate(parse_program(BASE.replace('x = 3;', 'near;'), "m.prism").labels[0].expr)


# ---- errors: the explicit builder's messages ------------------------------------------------


ERROR_CASES = test_error_message.pytestmark[0].args[1]


@pytest.mark.parametrize(("old", "new", "constants", "expected"), ERROR_CASES)
def test_error_message(old: str, new: str, constants: str, expected: str) -> None:
    with pytest.raises(InputError) as info:
        encode(BASE.replace(old, new), constants)
    assert str(info.value) == f"m.prism:{expected}"


def test_deadlock_without_fixing() -> None:
    text = BASE.replace("[a] x = 3 -> true;", "").replace("near ->", "near & !o ->")
    with pytest.raises(InputError) as info:
        encode(text, "N=3", fix_deadlocks=False)
    assert str(info.value) == (
        "m.prism: deadlock in state (x=3, o=true): no command is enabled (deadlocks get a "
        "self-loop unless --no-fix-deadlocks is given)")


def test_observation_inconsistency() -> None:
    text = BASE.replace("near ->", "x = 2 ->").replace('"far" = x > 1', '"far" = x > 2')
    with pytest.raises(InputError) as info:
        encode(text, "N=3")
    assert str(info.value) == (
        "m.prism: states (x=0, o=false) and (x=2, o=false) have the same observation (o=false, "
        "far=false) but enable different actions: a vs a, b (PRISM requires the same actions; "
        "the disabled-to-sink option keeps such models)")


def test_too_many_values() -> None:
    text = TINY.replace("s : [0..2] init 0;", "s : [0..2] init 0;\n  t : [0..999];\n"
                        "  u : [0..999];").replace("[go] s=1", "[go] t * u = 7 & s=1")
    with pytest.raises(InputError) as info:
        encode(text, max_values=10_000)
    assert "more than 10000 distinct values" in str(info.value)


def test_node_limit() -> None:
    with pytest.raises(NodeLimitReached) as info:
        encode(BASE, "N=3", max_nodes=5)
    assert "limit of 5 BDD nodes reached" in str(info.value)


def dials(k: int) -> str:
    """k dials of 10 positions; a step sets one dial to any position (10^k states, k + 1
    breadth-first layers): far beyond the explicit builder, a few BDD nodes per dial."""
    branches = " + ".join(f"0.1:(x'={v})" for v in range(10))
    return ("pomdp\nobservables x endobservables\nmodule m0\n  x : [0..9];\n"
            f"  [] true -> {branches};\nendmodule\n"
            + "".join(f"module m{i} = m0 [x=x{i}] endmodule\n" for i in range(1, k)))


def test_a_billion_states() -> None:
    m = encode(dials(9))
    assert m.count(m.states) == 10**9
    assert m.actions == ("[]", "[]#2", "[]#3", "[]#4", "[]#5", "[]#6", "[]#7", "[]#8", "[]#9")
    assert m.observations == tuple(f"x={v}" for v in range(10))


@pytest.mark.parametrize("name", sorted(STORM_DIALECT))
def test_storm_dialect(name: str) -> None:
    text, constants, _ = STORM_DIALECT[name]
    m = encode(text, constants)
    result = build_explicit(parse_program(text, "m.prism"), parse_constants(constants))
    assert_same(m, result)
    assert m.warnings == result.warnings
