"""Tests of the Cassandra .POMDP reader (frontend/cassandra.py) on real files and small texts."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import external_models_dir
from almostsure.frontend.cassandra import parse_cassandra, read_cassandra
from almostsure.frontend.errors import InputError
from almostsure.frontend.ir import ExplicitModel

SOLVE = "cassandra-pomdp-solve"
JL = "cassandra-pomdpfiles-jl"

# file -> (states, actions, observations) of the file itself, as in the two SOURCES.md tables
ACCEPTED: dict[str, tuple[int, int, int]] = {
    f"{SOLVE}/1d.POMDP": (4, 2, 2),
    f"{SOLVE}/4x3.95.POMDP": (11, 4, 6),
    f"{SOLVE}/aloha-10max.POMDP": (30, 9, 3),
    f"{SOLVE}/bridge-repair.POMDP": (5, 12, 5),
    f"{SOLVE}/cheese.95.POMDP": (11, 4, 7),
    f"{SOLVE}/concert.POMDP": (2, 3, 2),
    f"{SOLVE}/ejs1.POMDP": (3, 4, 2),
    f"{SOLVE}/ejs2.POMDP": (2, 2, 2),
    f"{SOLVE}/ejs3.POMDP": (2, 2, 2),
    f"{SOLVE}/manuel-hartman.2013-09-19.POMDP": (2, 2, 2),
    f"{SOLVE}/parr95.95.POMDP": (7, 3, 6),
    f"{SOLVE}/shuttle.95.POMDP": (8, 3, 5),
    f"{SOLVE}/tiger.95.POMDP": (2, 3, 2),
    f"{SOLVE}/tiger.aaai.POMDP": (2, 3, 2),
    f"{SOLVE}/uav-search.raissa-bravo.orig.POMDP": (8, 8, 2),
    f"{JL}/1d.noisy.POMDP": (4, 2, 2),
    f"{JL}/4x4.95.POMDP": (16, 4, 2),
    f"{JL}/4x5x2.95.POMDP": (39, 4, 4),
    f"{JL}/bulkhead.A.POMDP": (10, 6, 6),
    f"{JL}/concert.POMDP": (2, 3, 2),
    f"{JL}/hallway.POMDP": (60, 5, 21),
    f"{JL}/hallway2.POMDP": (92, 5, 17),
    f"{JL}/iff.POMDP": (104, 4, 22),
    f"{JL}/learning.c2.POMDP": (12, 8, 3),
    f"{JL}/learning.c3.POMDP": (24, 12, 3),
    f"{JL}/line4-2goals.POMDP": (4, 2, 1),
    f"{JL}/marking.POMDP": (9, 4, 3),
    f"{JL}/marking2.POMDP": (9, 4, 3),
    f"{JL}/mcc-example1.POMDP": (4, 3, 3),
    f"{JL}/mcc-example2.POMDP": (4, 3, 3),
    f"{JL}/milos-aaai97.POMDP": (20, 6, 8),
    f"{JL}/network.POMDP": (7, 4, 2),
    f"{JL}/paint.95.POMDP": (4, 4, 2),
    f"{JL}/query.s2.POMDP": (9, 2, 3),
    f"{JL}/query.s3.POMDP": (27, 3, 3),
    f"{JL}/saci-s12-a6-z5.95.POMDP": (12, 6, 5),
    f"{JL}/stand-tiger.95.POMDP": (4, 4, 4),
    f"{JL}/tiger-grid.POMDP": (36, 5, 17),
    f"{JL}/web-ad.POMDP": (4, 3, 5),
    f"{JL}/web-mall.POMDP": (2, 3, 2),
    **{f"{JL}/cheng-examples/cheng.D{n}-{k}.POMDP": (n, n, n) for n in (3, 4) for k in range(1, 6)},
    f"{JL}/cheng-examples/cheng.D5-1.POMDP": (5, 3, 3),
    f"{JL}/ejs/ejs-ft-counter.POMDP": (2, 2, 2),
    f"{JL}/ejs/ejs1.POMDP": (3, 4, 2),
    f"{JL}/ejs/ejs2.POMDP": (2, 2, 2),
    f"{JL}/ejs/ejs3.POMDP": (2, 2, 2),
}

_VALUES = "expected 'reward' or 'cost' after 'values:', found 'rewards'"

# file -> the first error, as "line:column: message"
REJECTED: dict[str, str] = {
    **{f"{SOLVE}/ejs{n}.POMDP": f"3:9: {_VALUES}" for n in (4, 5, 6, 7)},
    **{f"{JL}/ejs/ejs{n}.POMDP": f"4:9: {_VALUES}" for n in (4, 5, 6, 7)},
    f"{JL}/mini-hall2.pomdp": "78:1: expected the probabilities of T: 0 : 12 to sum to 1 (within "
                              "1e-05), found 0 (no T entry sets this row)",
    f"{JL}/pomdp-ex.pomdp": "11:13: expected 'T', 'O', 'R' or the end of the file after 'start: "
                            "warm', found 'very-very-cold' (for several start states write "
                            "'start include: warm very-very-cold ...')",
}

# the README's list of files the reference parser rejects, and nothing else
README_REJECTED = sorted(
    [f"{SOLVE}/ejs{n}.POMDP" for n in (4, 5, 6, 7)]
    + [f"{JL}/ejs/ejs{n}.POMDP" for n in (4, 5, 6, 7)]
    + [f"{JL}/mini-hall2.pomdp", f"{JL}/pomdp-ex.pomdp"])

# reachable states of our product (with the fresh initial state)
PRODUCT_STATES = {
    f"{SOLVE}/tiger.95.POMDP": 5,
    f"{SOLVE}/cheese.95.POMDP": 12,
    f"{SOLVE}/4x3.95.POMDP": 12,
    f"{SOLVE}/shuttle.95.POMDP": 11,
    f"{SOLVE}/aloha-10max.POMDP": 29,
    f"{JL}/hallway.POMDP": 839,
    f"{JL}/hallway2.POMDP": 1411,
    f"{JL}/tiger-grid.POMDP": 515,
}

BIGGEST = [f"{SOLVE}/aloha-10max.POMDP", f"{JL}/hallway.POMDP", f"{JL}/hallway2.POMDP",
           f"{JL}/iff.POMDP", f"{JL}/tiger-grid.POMDP", f"{JL}/learning.c3.POMDP"]

HEAD = "discount: 0.9\nvalues: reward\nstates: x y\nactions: a b\nobservations: u v\n"
EXACT = "O: * : x : u 1\nO: * : y : v 1\n"      # x is seen as u, y as v

BASE = """discount: 0.95
values: reward
states: x y
actions: a b
observations: u v
start: 0.5 0.5
T: a identity
T: b : x 0 1
T: b : y : x 1
O: * : * : u 0.5
O: * : * : v 0.5
R: * : * : * : * -1
"""


def error_of(text: str) -> str:
    """``str()`` of the InputError that parsing ``text`` as ``m.POMDP`` raises."""
    with pytest.raises(InputError) as info:
        parse_cassandra(text, "m.POMDP")
    return str(info.value)


def dist(model: ExplicitModel, state: str, action: str) -> dict[str, float]:
    """The distribution of ``state`` under ``action``, by state names."""
    row = model.transitions[model.states.index(state)][model.actions.index(action)]
    return {model.states[t]: p for t, p in row}


def check_invariants(model: ExplicitModel, tolerance: float = 1e-4) -> None:
    """Every action enabled everywhere with a sorted distribution; names, labels, valuations."""
    assert model.states[model.initial] in ("init", "init_") or model.variables == ("state",)
    for row in model.transitions:
        assert len(row) == len(model.actions)
        for distribution in row:
            targets = [t for t, _ in distribution]
            assert targets and targets == sorted(set(targets))
            assert all(0 <= t < model.num_states and p > 0 for t, p in distribution)
            assert abs(sum(p for _, p in distribution) - 1) < tolerance
    assert len(model.valuations) == model.num_states == len(model.observation)
    if model.variables == ("state", "obs"):
        assert model.initial == 0 and model.valuations[0] == (-1, -1)
        assert model.observation[0] == len(model.observations) - 1
        names = list(model.labels)
        for i in range(1, model.num_states):
            s, z = model.valuations[i]
            assert model.states[i] == f"{names[s]}|{model.observations[z]}"
            assert model.observation[i] == z
            assert i in model.labels[names[s]]
        assert sum(len(members) for members in model.labels.values()) == model.num_states - 1


# ---- the real files -------------------------------------------------------------------------


def test_table_covers_every_file(external_models: Path) -> None:
    found = {path.relative_to(external_models).as_posix()
             for folder in (SOLVE, JL) for path in (external_models / folder).rglob("*")
             if path.is_file() and path.name != "SOURCES.md"}
    assert found == set(ACCEPTED) | set(REJECTED)
    assert not set(ACCEPTED) & set(REJECTED)


def test_rejected_files_are_the_readmes_list() -> None:
    assert sorted(REJECTED) == README_REJECTED


@pytest.mark.parametrize("relative", sorted(ACCEPTED))
def test_real_file(external_models: Path, relative: str) -> None:
    states, actions, observations = ACCEPTED[relative]
    model = read_cassandra(external_models / relative)
    assert len(model.labels) == states
    assert len(model.actions) == actions
    assert len(model.observations) == observations + 1
    assert model.name == Path(relative).stem
    check_invariants(model)


@pytest.mark.parametrize("relative", sorted(REJECTED))
def test_rejected_file(external_models: Path, relative: str) -> None:
    path = external_models / relative
    with pytest.raises(InputError) as info:
        read_cassandra(path)
    assert str(info.value) == f"{path}:{REJECTED[relative]}"


@pytest.mark.parametrize("relative", sorted(PRODUCT_STATES))
def test_product_size(external_models: Path, relative: str) -> None:
    assert read_cassandra(external_models / relative).num_states == PRODUCT_STATES[relative]


@pytest.mark.parametrize("relative", BIGGEST)
def test_biggest_files_are_fast(external_models: Path, relative: str) -> None:
    began = time.perf_counter()
    read_cassandra(external_models / relative)
    assert time.perf_counter() - began < 2.0


def test_tiger_contents(external_models: Path) -> None:
    model = read_cassandra(external_models / SOLVE / "tiger.95.POMDP")
    quarter = ((1, 0.25), (2, 0.25), (3, 0.25), (4, 0.25))
    assert model == ExplicitModel(
        name="tiger.95",
        states=("init", "tiger-left|tiger-left", "tiger-left|tiger-right",
                "tiger-right|tiger-left", "tiger-right|tiger-right"),
        actions=("listen", "open-left", "open-right"),
        observations=("tiger-left", "tiger-right", "init"),
        observation=(2, 0, 1, 0, 1), initial=0,
        transitions=(
            (((1, 0.425), (2, 0.075), (3, 0.075), (4, 0.425)), quarter, quarter),
            (((1, 0.85), (2, 0.15)), quarter, quarter),
            (((1, 0.85), (2, 0.15)), quarter, quarter),
            (((3, 0.15), (4, 0.85)), quarter, quarter),
            (((3, 0.15), (4, 0.85)), quarter, quarter)),
        labels={"tiger-left": frozenset({1, 2}), "tiger-right": frozenset({3, 4})},
        variables=("state", "obs"),
        valuations=((-1, -1), (0, 0), (0, 1), (1, 0), (1, 1)))


def test_cheese_observations_are_deterministic(external_models: Path) -> None:
    model = read_cassandra(external_models / SOLVE / "cheese.95.POMDP")
    assert all(len(members) == 1 for members in model.labels.values())
    assert model.labels["10"] == {model.states.index("10|6")}


def test_start_include_in_a_real_file(external_models: Path) -> None:
    model = read_cassandra(external_models / SOLVE / "parr95.95.POMDP")
    assert dist(model, "init", "a") == {"hi-A|A": 0.5, "lo-A|A": 0.5}


def test_ejs_files_once_values_is_fixed(external_models: Path) -> None:
    for n in (4, 5, 6, 7):
        path = external_models / SOLVE / f"ejs{n}.POMDP"
        text = path.read_text(encoding="utf-8").replace("values: rewards", "values: reward")
        assert error_of(text) == ("m.POMDP:8:1: expected 'discount: <number>' in the preamble "
                                  "(before 'start', T, O and R), found 'T'")
        text = "discount: 0.95\n" + text
        if n == 7:
            assert error_of(text) == ("m.POMDP:23:5: expected the probabilities of O: 1 : 1 to sum "
                                      "to 1 (within 1e-05), found 1.1 (last set here)")
        else:
            check_invariants(parse_cassandra(text))
        fixed = (external_models / JL / "ejs" / f"ejs{n}.POMDP").read_text(encoding="utf-8")
        check_invariants(parse_cassandra(fixed.replace("values: rewards", "values: reward")))


def test_pomdp_ex_torture_cases_one_by_one(external_models: Path) -> None:
    text = (external_models / JL / "pomdp-ex.pomdp").read_text(encoding="utf-8")
    text = text.replace("start: warm very-very-cold", "start include: warm very-very-cold")
    assert error_of(text) == "m.POMDP:14:20: expected a probability from 0 to 1, found '9.7'"
    text = text.replace("* 9.7", "* 0.7")
    assert error_of(text) == ("m.POMDP:55:27: expected the probabilities of O: north : warm to "
                              "sum to 1 (within 1e-05), found 0.5 (last set here)")
    model = parse_cassandra(text.replace("O: north : warm : warning 0.5", "O: * uniform"))
    check_invariants(model)
    states = ["warm", "cold", "not-to-cold", "very-very-cold", "almost-cold",
              "ow-this-is-very-cold"]
    row = [0.1, 0.1, 0.1, 0.1, 0, 0.6]       # the last 'T: *' matrix wins for every action
    expected = {f"{s}|{z}": p / 2 for s, p in zip(states, row) if p
                for z in ("warning", "more-warning")}
    assert dist(model, "init", "north") == pytest.approx(expected)


def test_mini_hall2_with_a_reset_row(external_models: Path) -> None:
    text = (external_models / JL / "mini-hall2.pomdp").read_text(encoding="utf-8")
    model = parse_cassandra(text.replace("#T: * : 12", "T: * : 12 reset"))
    check_invariants(model)
    seen = [0, 1, 2, 3, 4, 5, 6, 7, 6, 7, 4, 5]
    expected = {f"{s}|{z}": 0.083337 if s == 0 else 0.083333 for s, z in enumerate(seen)}
    for action in model.actions:
        assert dist(model, "12|8", action) == pytest.approx(expected)
    assert model.labels["12"] == {model.states.index("12|8")}


# ---- the syntax forms on small texts --------------------------------------------------------


def test_wildcards_and_last_entry_wins() -> None:
    model = parse_cassandra(HEAD + "start: x\nT: * : * : x 1\nT: b : * : x 0\nT: b : * : y 1\n"
                            "T: a : y : x 0.25\nT: a : y : y 0.75\n" + EXACT)
    assert model.states == ("init", "x|u", "y|v")
    assert model.transitions == (
        (((1, 1.0),), ((2, 1.0),)),
        (((1, 1.0),), ((2, 1.0),)),
        (((1, 0.25), (2, 0.75)), ((2, 1.0),)))


def test_rows_uniform_and_reset() -> None:
    model = parse_cassandra(HEAD + "start: 0.25 0.75\nT: a : x 0.2 0.8\nT: a : y uniform\n"
                            "T: b : * reset\n" + EXACT)
    assert dist(model, "init", "a") == pytest.approx({"x|u": 0.425, "y|v": 0.575})
    assert dist(model, "init", "b") == pytest.approx({"x|u": 0.25, "y|v": 0.75})
    assert dist(model, "x|u", "a") == {"x|u": 0.2, "y|v": 0.8}
    assert dist(model, "y|v", "a") == {"x|u": 0.5, "y|v": 0.5}
    assert dist(model, "x|u", "b") == dist(model, "y|v", "b") == {"x|u": 0.25, "y|v": 0.75}


def test_matrices_identity_and_zero_entries_override() -> None:
    model = parse_cassandra(HEAD + "start: uniform\nT: * uniform\nT: a\n0.1 0.9\n1 0\n"
                            "T: b identity\n" + EXACT)
    assert dist(model, "init", "a") == pytest.approx({"x|u": 0.55, "y|v": 0.45})
    assert dist(model, "init", "b") == {"x|u": 0.5, "y|v": 0.5}
    assert dist(model, "x|u", "a") == {"x|u": 0.1, "y|v": 0.9}
    assert dist(model, "y|v", "a") == {"x|u": 1.0}
    assert dist(model, "x|u", "b") == {"x|u": 1.0}
    assert dist(model, "y|v", "b") == {"y|v": 1.0}


def test_observation_forms_and_breadth_first_order() -> None:
    model = parse_cassandra(HEAD + "start: uniform\nT: * identity\nO: * uniform\n"
                            "O: a : x 0.3 0.7\nO: b\n1 0\n0.4 0.6\nO: a : y : u 0\n"
                            "O: a : y : v 1\n")
    assert model.states == ("init", "x|u", "x|v", "y|v", "y|u")
    assert model.observation == (2, 0, 1, 1, 0)
    assert model.valuations == ((-1, -1), (0, 0), (0, 1), (1, 1), (1, 0))
    assert model.labels == {"x": frozenset({1, 2}), "y": frozenset({3, 4})}
    assert dist(model, "init", "a") == {"x|u": 0.15, "x|v": 0.35, "y|v": 0.5}
    assert dist(model, "init", "b") == pytest.approx({"x|u": 0.5, "y|u": 0.2, "y|v": 0.3})
    assert dist(model, "x|v", "a") == {"x|u": 0.3, "x|v": 0.7}
    assert dist(model, "y|u", "b") == {"y|u": 0.4, "y|v": 0.6}


THREE = ("discount: 0.9\nvalues: reward\nstates: x y z\nactions: a\nobservations: u v w\n"
         "{start}\nT: a identity\nO: a : x : u 1\nO: a : y : v 1\nO: a : z : w 1\n")


@pytest.mark.parametrize(("start", "expected"), [
    ("", {"x|u": 1 / 3, "y|v": 1 / 3, "z|w": 1 / 3}),
    ("start: uniform", {"x|u": 1 / 3, "y|v": 1 / 3, "z|w": 1 / 3}),
    ("start: 0.25 0 0.75", {"x|u": 0.25, "z|w": 0.75}),
    ("start: 0 0 1", {"z|w": 1.0}),
    ("start: 1. 0e0 0.0E+0", {"x|u": 1.0}),
    ("start: y", {"y|v": 1.0}),
    ("start include: x z", {"x|u": 0.5, "z|w": 0.5}),
    ("start include: x x 2", {"x|u": 0.5, "z|w": 0.5}),
    ("start include: 1", {"y|v": 1.0}),
    ("start exclude: y", {"x|u": 0.5, "z|w": 0.5}),
    ("start exclude: 0 z", {"y|v": 1.0}),
])
def test_start_forms(start: str, expected: dict[str, float]) -> None:
    model = parse_cassandra(THREE.format(start=start))
    assert dist(model, "init", "a") == pytest.approx(expected)


def test_counts_name_items_by_index() -> None:
    model = parse_cassandra("discount: 0.9 values: cost states: 3 actions: 2 observations: 2\n"
                            "start: 1 0 0\nT: * : * : 1 1.0\nT: 1 : 1 : 1 0\nT: 1 : 1 : 0 1\n"
                            "O: * : * : 0 1\nO: 0 : 1 : 0 0\nO: 0 : 1 : 1 1\n")
    assert model.states == ("init", "1|1", "1|0", "0|0")
    assert model.actions == ("0", "1")
    assert model.observations == ("0", "1", "init")
    assert model.labels == {"0": frozenset({3}), "1": frozenset({1, 2}), "2": frozenset()}
    assert model.valuations == ((-1, -1), (1, 1), (1, 0), (0, 0))
    assert model.transitions == ((((1, 1.0),), ((2, 1.0),)), (((1, 1.0),), ((3, 1.0),)),
                                 (((1, 1.0),), ((3, 1.0),)), (((1, 1.0),), ((2, 1.0),)))


def test_names_and_indices_mix() -> None:
    by_name = parse_cassandra(BASE)
    by_index = parse_cassandra(BASE.replace("T: b : x 0 1", "T: 1 : 0 0 1")
                               .replace("T: b : y : x 1", "T: b : 1 : 0 1")
                               .replace("O: * : * : v", "O: * : * : 1"))
    assert by_index == by_name


def test_comments_crlf_and_layout_do_not_matter() -> None:
    messy = ("# a comment\r\ndiscount:0.95 values:reward#no space\r\nstates:x y actions:a b\r\n"
             "observations:u\tv start:0.5\n0.5 T:a\nidentity T:b:x 0\n1 T:b:y:x 1 "
             "O:*:*:u 0.5 O : * : * : v 0.5 R:*:*:*:* - 1")
    assert parse_cassandra(messy) == parse_cassandra(BASE)


def test_reserved_words_are_case_sensitive() -> None:
    model = parse_cassandra("discount: 0.9 values: reward states: Start t actions: a B\n"
                            "observations: o\nT: * : * : t 1\nT: B : t : Start 1\n"
                            "T: B : t : t 0\nO: * : * : o 1\n")
    assert model.actions == ("a", "B")
    assert set(model.labels) == {"Start", "t"}


def test_numbers_with_exponents() -> None:
    model = parse_cassandra(BASE.replace("T: b : x 0 1", "T: b : x 5e-1 5.E-1"))
    assert dist(model, "x|u", "b") == {"x|u": 0.25, "x|v": 0.25, "y|u": 0.25, "y|v": 0.25}


def test_rewards_are_checked_and_dropped() -> None:
    rewards = ("R: a : x : y : u 1.5\nR: * : x : y\n1 -2\nR: b : y\n1 2\n+3 4\n"
               "R: * : * : * : * -7e1\n")
    assert parse_cassandra(BASE + rewards) == parse_cassandra(BASE)


def test_observation_named_init_gets_a_fresh_name() -> None:
    model = parse_cassandra(BASE.replace("observations: u v", "observations: init init_")
                            .replace(": u 0.5", ": init 0.5").replace(": v 0.5", ": init_ 0.5"))
    assert model.observations == ("init", "init_", "init__")
    assert model.states[1] == "x|init"


def test_unreachable_states_have_empty_labels() -> None:
    model = parse_cassandra(HEAD + "start: x\nT: * : * : x 1\n" + EXACT)
    assert model.states == ("init", "x|u")
    assert model.labels == {"x": frozenset({1}), "y": frozenset()}


# ---- MDPs (no observations) -----------------------------------------------------------------

MDP = ("discount: 0.9\nvalues: reward\nstates: x y init\nactions: a b\n{start}\nT: a identity\n"
       "T: b : * : y 1\nR: a : x : y 5\nR: b : x 1 2 3\nR: *\n1 2 3\n4 5 6\n7 8 -9\n")


def test_mdp_with_a_start_distribution() -> None:
    model = parse_cassandra(MDP.format(start="start: uniform"))
    third = ((0, 1 / 3), (1, 1 / 3), (2, 1 / 3))
    assert model == ExplicitModel(
        name="<input>", states=("x", "y", "init", "init_"), actions=("a", "b"),
        observations=("x", "y", "init", "init_"), observation=(0, 1, 2, 3), initial=3,
        transitions=((((0, 1.0),), ((1, 1.0),)), (((1, 1.0),), ((1, 1.0),)),
                     (((2, 1.0),), ((1, 1.0),)), (third, third)),
        labels={"x": frozenset({0}), "y": frozenset({1}), "init": frozenset({2})},
        variables=("state",), valuations=((0,), (1,), (2,), (-1,)))


@pytest.mark.parametrize("start", ["start: y", "start: 1", "start: 0 1 0", "start include: y",
                                   "start exclude: x 2"])
def test_mdp_with_a_single_start_state(start: str) -> None:
    model = parse_cassandra(MDP.format(start=start))
    assert model.states == ("x", "y", "init")
    assert model.initial == 1


def test_mdp_without_start_is_uniform() -> None:
    model = parse_cassandra(MDP.format(start=""))
    assert model.initial == 3
    assert dist(model, "init_", "b") == pytest.approx({"x": 1 / 3, "y": 1 / 3, "init": 1 / 3})


# ---- errors: exact messages -----------------------------------------------------------------

PREAMBLE_END = "in the preamble (before 'start', T, O and R), found 'start'"
STATE = "a state (a name from 'states:', an index from 0 to 1, or '*')"
ACTION = "an action (a name from 'actions:', an index from 0 to 1, or '*')"
ORDER = "(the preamble and 'start' must come before all T, O and R entries)"


@pytest.mark.parametrize(("old", "new", "expected"), [
    ("discount: 0.95\n", "", f"5:1: expected 'discount: <number>' {PREAMBLE_END}"),
    ("values: reward\n", "", f"5:1: expected 'values: reward' or 'values: cost' {PREAMBLE_END}"),
    ("states: x y\n", "", f"5:1: expected 'states: <count or names>' {PREAMBLE_END}"),
    ("actions: a b\n", "", f"5:1: expected 'actions: <count or names>' {PREAMBLE_END}"),
    ("0.95", "1.5", "1:11: expected a discount factor from 0 to 1, found '1.5'"),
    ("0.95", "-0.1", "1:11: expected a discount factor from 0 to 1, found '-0.1'"),
    ("0.95", "x", "1:11: expected a discount factor (a number from 0 to 1), found 'x'"),
    ("reward", "rewards", "2:9: expected 'reward' or 'cost' after 'values:', found 'rewards'"),
    ("x y\n", "0\n", "3:9: expected a number of states from 1 to 1000000, found '0'"),
    ("x y\n", "1" * 5000 + "\n", "3:9: expected a number of states from 1 to 1000000, found '"
     + "1" * 37 + "...'"),
    ("x y\n", "x x\n", "3:11: expected distinct state names, found 'x' again (first at line 3, "
     "column 9)"),
    ("x y\n", "start\n", "3:9: expected a number of states or state names after 'states:', found "
     "'start' (a reserved word)"),
    ("a b\n", "a b 3\n", "4:14: expected a preamble line (discount:, values:, states:, actions:, "
     "observations:), 'start', 'T', 'O', 'R' or the end of the file, found '3'"),
    ("values: reward\n", "values: reward\nvalues: cost\n", "3:1: expected each preamble line "
     "once, found a second 'values:' (first at line 2, column 1)"),
    ("start: 0.5 0.5", "start: 0.5", "7:1: expected 2 probabilities for the start belief, found 1 "
     "and then 'T'"),
    ("start: 0.5 0.5", "start: 0.5 0.5 0", "6:16: expected exactly 2 probabilities for the start "
     "belief, found one more: '0'"),
    ("start: 0.5 0.5", "start: 0.5 0.4", "6:1: expected the start belief to sum to 1 (within "
     "1e-05), found 0.9"),
    ("start: 0.5 0.5", "start: 1", "7:1: expected 2 probabilities for the start belief, found 1 "
     "and then 'T' (for a single start state write 'start include: 1')"),
    ("start: 0.5 0.5", "start: reset", "6:8: expected 2 probabilities, 'uniform' or a state name "
     "after 'start:', found 'reset' ('reset' is allowed only in a T row)"),
    ("start: 0.5 0.5", "start: q", f"6:8: expected {STATE}, found 'q' (not a declared state)"),
    ("start: 0.5 0.5", "start exclude: x y", "6:1: expected at least one state left by 'start "
     "exclude:', found all 2 excluded"),
    ("start: 0.5 0.5", "start include: *", "6:16: expected a state name or index, found '*' ('*' "
     "is not allowed in a start list)"),
    ("start: 0.5 0.5", "start include:", "7:1: expected one or more state names or indices after "
     "'start include:', found 'T'"),
    ("start: 0.5 0.5", "start x", "6:7: expected ':' or 'include:' or 'exclude:' after 'start', "
     "found 'x'"),
    ("start: 0.5 0.5", "start: .5 .5", "6:8: expected 2 probabilities, 'uniform' or a state name "
     "after 'start:', found '.' (a number needs a digit before the point, as in 0.5)"),
    ("start: 0.5 0.5", "start: 0.5 -0.5", "6:12: expected a probability (an unsigned number from "
     "0 to 1), found '-'"),
    ("start: 0.5 0.5", "start: 0.5 1.5", "6:12: expected a probability from 0 to 1, found '1.5'"),
    ("T: a identity", "T: a reset", "7:6: expected ':', 'uniform', 'identity' or 4 probabilities "
     "after 'T: a', found 'reset' ('reset' is allowed only in a row 'T: action : state reset')"),
    ("T: a identity", "T: a 1 0 0", "8:1: expected 4 probabilities for T: a (2 rows of 2), found "
     "3 and then 'T'"),
    ("T: a identity", "T: a 1 0 0 1 0", "7:14: expected exactly 4 probabilities for T: a (2 rows "
     "of 2), found one more: '0'"),
    ("T: a identity", "T: a 1 0 0 é", "7:12: expected 4 probabilities for T: a (2 rows of 2), "
     "found 3 and then 'é' (not allowed outside a comment)"),
    ("T: a identity", "T: a 1 0 0 1.5", "7:12: expected a probability from 0 to 1, found '1.5'"),
    ("T: a identity", "T: a 1 0 0 1e999", "7:12: expected a probability from 0 to 1, found "
     "'1e999'"),
    ("T: a identity", "T: c identity", f"7:4: expected {ACTION}, found 'c' (not a declared "
     "action)"),
    ("T: a identity", "T: 2 identity", f"7:4: expected {ACTION}, found '2' (out of range)"),
    ("T: a identity", "T: 9" + "9" * 40 + " identity", f"7:4: expected {ACTION}, found '"
     + "9" * 37 + "...' (out of range)"),
    ("T: a identity", "T: a : identity", f"7:8: expected {STATE}, found 'identity' (a reserved "
     "word)"),
    ("T: a identity", "T a identity", "7:3: expected ':' after 'T', found 'a'"),
    ("T: a identity", "T: a identity 3", "7:15: expected 'T', 'O', 'R' or the end of the file, "
     "found '3'"),
    ("T: a identity", "T: a identity & ", "7:15: expected 'T', 'O', 'R' or the end of the file, "
     "found '&' (not allowed outside a comment)"),
    ("T: b : x 0 1", "T: b : x identity", "8:10: expected ':', 'uniform', 'reset' or 2 "
     "probabilities after 'T: b : x', found 'identity' ('identity' is allowed only for a whole "
     "matrix)"),
    ("T: b : x 0 1", "T: b : x 0 1 0", "8:14: expected exactly 2 probabilities for T: b : x, "
     "found one more: '0'"),
    ("T: b : x 0 1", "T: b : x 0", "9:1: expected 2 probabilities for T: b : x, found 1 and then "
     "'T'"),
    ("T: b : y : x 1", "T: b : y : x 1 1", "9:16: expected 'T', 'O', 'R' or the end of the file "
     "after the entry 'T: b : y : x', found '1' (a single entry takes one number)"),
    ("T: b : y : x 1", "T: b : y : x -1", "9:14: expected a probability (an unsigned number from "
     "0 to 1), found '-'"),
    ("T: b : y : x 1", "T: b : y : x 0.5", "9:14: expected the probabilities of T: b : y to sum "
     "to 1 (within 1e-05), found 0.5 (last set here)"),
    ("T: b : y : x 1", "T: b : y : x 0", "9:14: expected the probabilities of T: b : y to sum to "
     "1 (within 1e-05), found 0 (last set here)"),
    ("T: b : y : x 1", "", "13:1: expected the probabilities of T: b : y to sum to 1 (within "
     "1e-05), found 0 (no T entry sets this row)"),
    ("T: b : y : x 1", "T: b : y : x 1\ndiscount: 0.5", "10:1: expected 'T', 'O', 'R' or the end "
     f"of the file after the entry 'T: b : y : x', found 'discount' {ORDER}"),
    ("T: b : y : x 1", "T: b : y : x 1\nstart: uniform", "10:1: expected 'T', 'O', 'R' or the "
     f"end of the file after the entry 'T: b : y : x', found 'start' {ORDER}"),
    ("O: * : * : v 0.5", "O: * : * : v 0.6", "11:14: expected the probabilities of O: a : x to "
     "sum to 1 (within 1e-05), found 1.1 (last set here)"),
    ("O: * : * : v 0.5", "O: * : * : w 0.5", "11:12: expected an observation (a name from "
     "'observations:', an index from 0 to 1, or '*'), found 'w' (not a declared observation)"),
    ("O: * : * : v 0.5", "O: * reset", "11:6: expected ':', 'uniform' or 4 probabilities after "
     "'O: *', found 'reset' ('reset' is allowed only in a T row)"),
    ("O: * : * : v 0.5", "O: * identity", "11:6: expected ':', 'uniform' or 4 probabilities after "
     "'O: *', found 'identity' ('identity' is allowed only for T)"),
    ("O: * : * : v 0.5", "O: * : x reset", "11:10: expected ':', 'uniform' or 2 probabilities "
     "after 'O: * : x', found 'reset' ('reset' is allowed only in a T row)"),
    ("O: * : * : v 0.5", "O: * 0.5 0.5 0.5", "12:1: expected 4 probabilities for O: * (2 rows of "
     "2), found 3 and then 'R'"),
    ("O: * : * : v 0.5", "O: * : x 0.5 0.5 0.5", "11:18: expected exactly 2 probabilities for O: "
     "* : x, found one more: '0.5'"),
    ("R: * : * : * : * -1", "R: * -1", "12:6: expected ':' after 'R: *', found '-' (a reward "
     "matrix for a whole action is for MDPs only)"),
    ("R: * : * : * : * -1", "R: * : x 1 2 3", "13:1: expected 4 numbers for R: * : x (2 rows of "
     "2), found 3 and then end of file"),
    ("R: * : * : * : * -1", "R: * : x : y 1", "13:1: expected 2 numbers for R: * : x : y, found 1 "
     "and then end of file"),
    ("R: * : * : * : * -1", "R: * : x : y 1 2 3", "12:18: expected exactly 2 numbers for R: * : "
     "x : y, found one more: '3'"),
    ("R: * : * : * : * -1", "R: * : * : * : * -1 2", "12:21: expected 'T', 'O', 'R' or the end "
     "of the file after the entry 'R: * : * : * : *', found '2' (a single entry takes one "
     "number)"),
    ("R: * : * : * : * -1", "R: * : * : * : * x", "12:18: expected a reward after 'R: * : * : * "
     ": *', found 'x'"),
    ("R: * : * : * : * -1", "R: * : * : * : * - x", "12:20: expected a reward after 'R: * : * : "
     "* : *', found 'x'"),
    ("R: * : * : * : * -1", "R: * : * : * : * -1 R", "13:1: expected ':' after 'R', found end of "
     "file"),
])
def test_error_message(old: str, new: str, expected: str) -> None:
    assert BASE.count(old) == 1
    assert error_of(BASE.replace(old, new)) == f"m.POMDP:{expected}"


def test_index_names_in_a_counted_file() -> None:
    text = BASE.replace("states: x y", "states: 2").replace("start: 0.5 0.5", "start: x")
    assert error_of(text) == ("m.POMDP:6:8: expected a state (an index from 0 to 1, or '*'), "
                              "found 'x' (this file numbers its states)")


@pytest.mark.parametrize(("start", "body", "expected"), [
    ("", "O: a : x : x 1", "8:1: expected 'T', 'R' or the end of the file, found 'O' (an MDP: "
     "the preamble declares no observations)"),
    ("", "R: a : x : y : u 1", "8:14: expected a reward after 'R: a : x : y', found ':' (an MDP "
     "has no observations)"),
    ("", "R: a : x : y 1 2", "8:16: expected exactly 1 number for R: a : x : y, found one more: "
     "'2'"),
    ("", "R: a : x 1 2", "9:1: expected 3 numbers for R: a : x, found 2 and then end of file"),
    ("start: 3", "", "5:8: expected a state (a name from 'states:', an index from 0 to 2, or "
     "'*'), found '3' (out of range)"),
    ("start: 1.0", "", "6:1: expected 3 probabilities for the start belief, found 1 and then 'T'"),
])
def test_mdp_error_message(start: str, body: str, expected: str) -> None:
    text = MDP.format(start=start).split("R:")[0] + body + "\n"
    assert error_of(text) == f"m.POMDP:{expected}"


@pytest.mark.parametrize("text", ["", "  \n# only a comment\n"])
def test_empty_file(text: str) -> None:
    assert error_of(text).startswith("m.POMDP:")
    assert error_of(text).endswith("expected 'discount: <number>' in the preamble (before "
                                   "'start', T, O and R), found end of file")


def test_truncated_everywhere() -> None:
    for cut in range(len(BASE)):
        try:
            check_invariants(parse_cassandra(BASE[:cut], "m.POMDP"))
        except InputError as err:
            assert err.line is not None and err.column is not None


# ---- reading files --------------------------------------------------------------------------


def test_read_cassandra_names_the_path(tmp_path: Path) -> None:
    path = tmp_path / "bad.POMDP"
    path.write_bytes(BASE.replace("0.95", "x").encode())
    with pytest.raises(InputError) as info:
        read_cassandra(path)
    assert str(info.value) == (f"{path}:1:11: expected a discount factor (a number from 0 to 1), "
                               "found 'x'")


def test_read_cassandra_skips_a_byte_order_mark(tmp_path: Path) -> None:
    path = tmp_path / "m.POMDP"
    path.write_bytes(b"\xef\xbb\xbf" + BASE.encode())
    assert read_cassandra(path) == parse_cassandra(BASE, str(path))
    assert read_cassandra(path).name == "m"


def test_read_cassandra_non_ascii_comment(tmp_path: Path) -> None:
    path = tmp_path / "m.POMDP"
    path.write_bytes(("# Modèle à états\n" + BASE).encode())
    assert read_cassandra(path).num_states == 5


def test_read_cassandra_undecodable_byte(tmp_path: Path) -> None:
    path = tmp_path / "bad.POMDP"
    path.write_bytes(BASE.encode() + "# é ".encode() + b"\xe9t\xe9\n")
    with pytest.raises(InputError) as info:
        read_cassandra(path)
    assert str(info.value) == f"{path}:13:5: invalid UTF-8 byte 0xe9, expected a UTF-8 text file"


def test_read_cassandra_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read file"):
        read_cassandra(tmp_path / "absent.POMDP")


# ---- robustness -----------------------------------------------------------------------------

_SMALL = [external_models_dir() / SOLVE / name for name in ("tiger.95.POMDP", "parr95.95.POMDP")]
_SMALL_TEXTS = [path.read_text(encoding="utf-8") for path in _SMALL if path.is_file()] or [BASE]
_PIECES = list("T:O*R-+.0123456789e \n\t#x") + ["é", "\r", "uniform", "identity", "reset", "start",
                                                "include", "exclude", "states", "0.5", "listen"]
_EDIT = st.tuples(st.sampled_from(["delete", "insert", "replace"]),
                  st.floats(min_value=0, max_value=1), st.sampled_from(_PIECES))


def _mutate(text: str, edits: list[tuple[str, float, str]]) -> str:
    """Apply the edits (kind, relative position, text) to ``text`` one after another."""
    for kind, where, piece in edits:
        at = min(int(where * len(text)), max(len(text) - 1, 0))
        if kind == "insert":
            text = text[:at] + piece + text[at:]
        elif kind == "delete":
            text = text[:at] + text[at + 1:]
        else:
            text = text[:at] + piece + text[at + 1:]
    return text


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(_SMALL_TEXTS), st.lists(_EDIT, min_size=1, max_size=6))
def test_mutated_file_parses_or_raises_input_error(original: str,
                                                   edits: list[tuple[str, float, str]]) -> None:
    text = _mutate(original, edits)
    began = time.perf_counter()
    try:
        model = parse_cassandra(text, "small.POMDP")
    except InputError as err:
        assert err.line is not None and err.column is not None
        assert err.message.startswith(("expected", "invalid"))
    else:
        check_invariants(model)
    assert time.perf_counter() - began < 1.0
