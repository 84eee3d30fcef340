"""Tests of the explicit builder for PRISM-language models (explicit/prism_build.py)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import external_models_dir
from almostsure.explicit.prism_build import BuildResult, build_explicit
from almostsure.frontend.constants import parse_constants
from almostsure.frontend.errors import InputError
from almostsure.frontend.ir import ExplicitModel
from almostsure.frontend.prism_parser import parse_program, read_program

K2T3 = "K=2,T=3"

# (file, constants) -> (states, choices, transitions, observations, deadlocks).  The constants
# are those of the folders' SOURCES.md: the PRISM tests' .args files (K=2,T=3; K=2; N=1..4),
# both CAV'21 instances of each Gridstorm model, Storm's own tests for its files (sl=0.3 as in
# the CAV'21 README, sl=0.0 and slippery=0.4 as in QualitativeAnalysisTest.cpp, N=5 as in
# ExplicitPrismModelBuilderTest.cpp); rocks3.nm (no instance anywhere) with N=4 like rocks2.
# Storm's full build gives the same numbers (tests/test_prism_storm.py).
EXPECTED: dict[tuple[str, str], tuple[int, int, int, int, int]] = {
    ("gridstorm-cav21/avoid.nm", "N=6,RADIUS=3"): (10225, 22177, 31137, 6968, 0),
    ("gridstorm-cav21/avoid.nm", "N=7,RADIUS=4"): (19013, 42141, 60381, 14076, 0),
    ("gridstorm-cav21/evade.nm", "N=6,RADIUS=2"): (4261, 12661, 29601, 2202, 60),
    ("gridstorm-cav21/evade.nm", "N=7,RADIUS=2"): (8149, 24277, 58645, 4172, 84),
    ("gridstorm-cav21/intercept.nm", "N=7,RADIUS=1"): (4803, 11908, 18772, 2063, 0),
    ("gridstorm-cav21/intercept.nm", "N=7,RADIUS=2"): (4803, 11908, 18772, 2671, 0),
    ("gridstorm-cav21/obstacle.nm", "N=6"): (37, 142, 239, 4, 1),
    ("gridstorm-cav21/obstacle.nm", "N=8"): (65, 254, 447, 4, 1),
    ("gridstorm-cav21/refuel.nm", "N=6,ENERGY=8"): (270, 774, 1332, 36, 0),
    ("gridstorm-cav21/refuel.nm", "N=7,ENERGY=7"): (302, 891, 1571, 35, 0),
    ("gridstorm-cav21/rocks2.nm", "N=4"): (332, 1674, 2523, 66, 0),
    ("gridstorm-cav21/rocks2.nm", "N=6"): (818, 4307, 7345, 75, 0),
    ("prism-examples-pomdps/crypt/crypt3.prism", ""): (195, 291, 306, 98, 0),
    ("prism-examples-pomdps/crypt/crypt4.prism", ""): (1012, 1924, 1971, 298, 0),
    ("prism-examples-pomdps/crypt/crypt6.prism", ""): (22726, 65286, 65605, 2522, 0),
    ("prism-examples-pomdps/gridworld/3x3grid.prism", ""): (10, 34, 41, 3, 0),
    ("prism-examples-pomdps/gridworld/3x3grid_bounded.prism", "K=2"): (27, 76, 83, 6, 0),
    ("prism-examples-pomdps/gridworld/4x4grid.prism", ""): (17, 62, 76, 3, 0),
    ("prism-examples-pomdps/gridworld/4x4grid_bounded.prism", "K=2"): (48, 139, 153, 6, 0),
    ("prism-examples-pomdps/network/network2.prism", K2T3): (111, 175, 319, 31, 0),
    ("prism-examples-pomdps/network/network2_noidle.prism", K2T3): (100, 120, 240, 31, 0),
    ("prism-examples-pomdps/network/network2_priorities.prism", K2T3): (543, 975, 3727, 143, 0),
    ("prism-examples-pomdps/network/network2_priorities_noidle.prism", K2T3):
        (762, 1018, 4870, 255, 0),
    ("prism-examples-pomdps/network/network3.prism", K2T3): (340, 628, 1706, 48, 0),
    ("prism-examples-pomdps/network/network3_noidle.prism", K2T3): (323, 475, 1462, 48, 0),
    ("prism-examples-pomdps/network/network3_priorities.prism", K2T3):
        (3932, 8540, 126558, 524, 0),
    ("prism-examples-pomdps/network/network3_priorities_noidle.prism", K2T3):
        (3707, 6515, 110232, 524, 0),
    ("prism-examples-pomdps/simple/guess-multi.prism", "N=1"): (13, 19, 21, 5, 3),
    ("prism-examples-pomdps/simple/guess-multi.prism", "N=2"): (19, 31, 33, 7, 3),
    ("prism-examples-pomdps/simple/guess-multi.prism", "N=3"): (25, 43, 45, 9, 3),
    ("prism-examples-pomdps/simple/guess-multi.prism", "N=4"): (31, 55, 57, 11, 3),
    ("prism-examples-pomdps/simple/guess.prism", ""): (10, 16, 18, 4, 3),
    ("prism-examples-pomdps/simple/maze.prism", ""): (12, 21, 30, 8, 0),
    ("prism-examples-pomdps/simple/maze2.prism", ""): (15, 27, 39, 8, 0),
    ("prism-tests-pomdps/3x3grid.prism", ""): (10, 34, 41, 3, 0),
    ("prism-tests-pomdps/3x3grid_bounded.prism", "K=2"): (27, 76, 83, 6, 0),
    ("prism-tests-pomdps/crypt3.prism", ""): (195, 291, 306, 98, 0),
    ("prism-tests-pomdps/guess-multi.prism", "N=1"): (13, 19, 21, 5, 3),
    ("prism-tests-pomdps/guess-multi.prism", "N=2"): (19, 31, 33, 7, 3),
    ("prism-tests-pomdps/guess-multi.prism", "N=3"): (25, 43, 45, 9, 3),
    ("prism-tests-pomdps/guess-multi.prism", "N=4"): (31, 55, 57, 11, 3),
    ("prism-tests-pomdps/guess.prism", ""): (10, 16, 18, 4, 3),
    ("prism-tests-pomdps/maze.prism", ""): (12, 21, 30, 8, 0),
    ("prism-tests-pomdps/maze2.prism", ""): (15, 27, 39, 8, 0),
    ("prism-tests-pomdps/mdp_simple.prism", ""): (10, 15, 20, 10, 0),
    ("prism-tests-pomdps/network2.prism", K2T3): (111, 175, 319, 31, 0),
    ("prism-tests-pomdps/network2_noidle.prism", K2T3): (100, 120, 240, 31, 0),
    ("prism-tests-pomdps/network2_priorities.prism", K2T3): (543, 975, 3727, 143, 0),
    ("prism-tests-pomdps/network2_priorities_noidle.prism", K2T3): (762, 1018, 4870, 255, 0),
    ("prism-tests-pomdps/nonobs-target.prism", ""): (7, 9, 10, 4, 0),
    ("storm-testfiles-pomdp/maze2.prism", "sl=0.3"): (15, 54, 91, 8, 0),
    ("storm-testfiles-pomdp/maze2.prism", "sl=0.0"): (15, 54, 66, 8, 0),
    ("storm-testfiles-pomdp/refuel.prism", "N=5"): (126, 325, 547, 39, 2),
    ("storm-testfiles-pomdp/simple.prism", "slippery=0.4"): (7, 9, 17, 3, 2),
    ("storm-testfiles-pomdp/simple2.prism", ""): (3, 5, 6, 2, 0),
    # No observables: PRISM refuses it, Storm (and we, with a warning) give it one observation.
    ("storm-testfiles-pomdp/globalvars.prism", ""): (3, 6, 6, 1, 0),
}

# Files that PRISM's rules refuse, with our message (after "<path>:").
REFUSED: dict[tuple[str, str], str] = {
    # The example has a bug: guess : [0..3] but [guess4] sets guess'=4.
    ("prism-examples-pomdps/crypt/crypt5.prism", ""):
        "94:2: value 4 of variable 'guess' is out of its range [0..3] after an update in state "
        "(m=1, pay=1, coin1=1, s1=1, agree1=0, coin2=1, s2=1, agree2=1, coin3=1, s3=1, "
        "agree3=1, coin4=1, s4=1, agree4=1, coin5=1, s5=2, agree5=1, guess=0, correct=0)",
    # rock2's guards use formula done (via bad), renamed inside: rock2 can sample when rock 1
    # is bad, rock1 cannot, and "atend" = done does not tell the two apart.
    ("gridstorm-cav21/rocks3.nm", "N=4"):
        " states (started=true, r1qual=true, r1taken=true, r1lastobs=false, r2qual=false, "
        "r2taken=true, r2lastobs=false, r3qual=true, r3taken=false, r3lastobs=false, x=1, y=1) "
        "and (started=true, r1qual=false, r1taken=true, r1lastobs=false, r2qual=true, "
        "r2taken=true, r2lastobs=false, r3qual=true, r3taken=false, r3lastobs=false, x=1, y=1) "
        "have the same observation (started=true, r1taken=true, r1lastobs=false, r2taken=true, "
        "r2lastobs=false, r3taken=false, r3lastobs=false, atend=true) but enable different "
        "actions: finished vs finished, r2sample, r3sample, r3sense (PRISM requires the same "
        "actions; the disabled-to-sink option keeps such models)",
}
# The second (larger) CAV'21 instances: only in the slow run (-m slow), here and in
# tests/test_prism_storm.py; the first instance of each file is in the default run.
LARGER = {("gridstorm-cav21/avoid.nm", "N=7,RADIUS=4"),
          ("gridstorm-cav21/evade.nm", "N=7,RADIUS=2"),
          ("gridstorm-cav21/intercept.nm", "N=7,RADIUS=2"),
          ("gridstorm-cav21/obstacle.nm", "N=8"), ("gridstorm-cav21/refuel.nm", "N=7,ENERGY=7"),
          ("gridstorm-cav21/rocks2.nm", "N=6")}
FOLDERS = ("prism-examples-pomdps", "prism-tests-pomdps", "storm-testfiles-pomdp",
           "gridstorm-cav21")


# A drone model naming its radius R (a PRISM keyword that Storm accepts as a name), with a
# label and an observable without quotes, and a rover model with untyped constants defined by
# integer division (an int in Storm, a double that PRISM refuses).  A quotient that is not whole
# (-7/2) is -3 where Storm evaluates the constant (evaluate_as_int, variable bounds), but its
# builder evaluates the definition where the constant is used, in doubles: -3.5 in a guard
# (an update rounds its result towards zero, an initial value finds no initial state).  We read
# it as -3 everywhere, and the warning gives that value; the tests use it where both agree.
DRONE = """pomdp
observables x endobservables
const int R;
const int N = 4;
module drone
  x : [0..N] init 0;
  F : bool init false;
  [go] x < N -> 0.5:(x'=min(x+R, N)) + 0.5:(F'=true);
  [back] x = N -> (x'=0);
endmodule
label goal = x=N & F;
observable seen = F;
"""
ROVER = """pomdp
observables x endobservables
observable "atrock" = x = r1x;
const int N;
const r1x = N/2;
const shift = -7/2;
module rover
  x : [0..N] init 0;
  y : [0..N/2] init 0;
  [east] x < N -> 0.5:(x'=x+1) + 0.5:(y'=min(y+1, r1x));
  [west] x > 0 -> (x'=x-1);
endmodule
label "goal" = x = N;
"""
# Updates of int variables that divide ints: Storm's builder computes them in doubles and
# rounds the result towards zero (y'=x/2*2 is x, not x rounded down to even).
HALVING = """pomdp
observables x endobservables
const int N = 7;
formula half = x/2;
module m
  x : [0..N] init N;
  y : [0..N+1] init 0;
  [half] x > 0 -> 0.5:(x'=half) + 0.5:(y'=half*2);
  [set] x = 0 -> (x'=N/2)&(y'=-3/2+1);
endmodule
"""
_HALVING = "divides integers with '/', a double in PRISM, which refuses it; read as Storm " \
    "reads it, the value rounded towards zero"
# Storm's modulo operator: binds tighter than * (2 * x % K is 2 * (x % K)), negative
# operands (-3 % 3 is 3 in Storm, x % -K), in updates, guards, labels and observables.
MODULO = """pomdp
observables o endobservables
observable "odd" = x % 2 = 1;
const int K = 3;
module m
  x : [-4..6] init -4;
  o : [0..3] init 0;
  [step] x < 6 -> 0.5:(x'=x+1)&(o'=(x+1) % K = 0 ? 1 : 0)
                + 0.5:(x'=min(6, x + 2 * x % K + 1))&(o'=x % -K = 1 ? 2 : 0);
  [step] x = 6 -> (x'=6)&(o'=3);
endmodule
label "goal" = x % K * 2 = 2 & -x % 4 != 1;
label "third" = x % 3 = 3;
"""
_MODULO = ("the modulo operator '%', which PRISM refuses; read as Storm reads it: a % b is "
           "mod(a, b), binding tighter than * and /, and for a < 0 the remainder of a / b "
           "rounded towards zero, plus b (so -3 % 3 is 3)")
STORM_DIALECT = {
    "drone": (DRONE, "R=2", [
        "3:11: 'R' is a PRISM keyword, which PRISM refuses as a name; read as Storm reads it, "
        "as a name",
        "7:3: 'F' is a PRISM keyword, which PRISM refuses as a name; read as Storm reads it, "
        "as a name",
        "11:7: label name 'goal' without quotes, which PRISM refuses; read as Storm reads it, "
        'as "goal"',
        "12:12: observable name 'seen' without quotes, which PRISM refuses; read as Storm reads "
        'it, as "seen"']),
    "rover": (ROVER, "N=6", [
        "5:13: the definition of constant 'r1x' divides integers with '/', a double in PRISM, "
        "which refuses it here; read as Storm reads it, as an int (the quotient rounded "
        "towards zero: 3)",
        "6:15: the definition of constant 'shift' divides integers with '/', a double in "
        "PRISM, which refuses it here; read as Storm reads it, as an int (the quotient rounded "
        "towards zero: -3)",
        "9:11: the upper bound of variable 'y' divides integers with '/', a double in PRISM, "
        "which refuses it here; read as Storm reads it, as an int (the quotient rounded "
        "towards zero: 3)"]),
    "modulo": (MODULO, "", [f"3:22: {_MODULO}"]),
    "halving": (HALVING, "", [f"8:27: the update of variable 'x' {_HALVING}",
                              f"8:43: the update of variable 'y' {_HALVING}",
                              f"9:22: the update of variable 'x' {_HALVING}",
                              f"9:31: the update of variable 'y' {_HALVING}"]),
}


def build(text: str, constants: str = "", **options) -> BuildResult:
    """Parse ``text`` as ``m.prism`` and build it."""
    return build_explicit(parse_program(text, "m.prism"), parse_constants(constants), **options)


def error_of(text: str, constants: str = "", **options) -> str:
    """``str()`` of the InputError that building ``text`` raises."""
    with pytest.raises(InputError) as info:
        build(text, constants, **options)
    return str(info.value)


def dist(model: ExplicitModel, state: str, action: str) -> dict[str, float]:
    """delta(state, action) by state names."""
    row = model.transitions[model.states.index(state)][model.actions.index(action)]
    return {model.states[t]: p for t, p in row}


# ---- the real files ----------------------------------------------------------------------------


def test_table_covers_every_file(external_models: Path) -> None:
    found = {p.relative_to(external_models).as_posix() for folder in FOLDERS
             for p in (external_models / folder).rglob("*") if p.suffix in (".prism", ".nm")}
    assert found == {file for file, _ in EXPECTED} | {file for file, _ in REFUSED}


@pytest.mark.parametrize(("file", "constants"), [
    pytest.param(file, constants, marks=pytest.mark.slow) if (file, constants) in LARGER
    else (file, constants) for file, constants in sorted(EXPECTED)])
def test_real_file(external_models: Path, file: str, constants: str) -> None:
    result = build_explicit(read_program(external_models / file), parse_constants(constants))
    states, choices, transitions, observations, deadlocks = EXPECTED[file, constants]
    model = result.model
    assert (model.num_states, model.num_choices, len(model.observations)) == (
        states, choices, observations)
    s = result.stats
    assert (s["states"], s["choices"], s["transitions"], s["observations"], s["deadlocks"]) == (
        states, choices, transitions, observations, deadlocks)
    assert len(model.valuations) == states == len(set(model.valuations))
    assert set(model.observation) == set(range(observations))
    for row in model.transitions:
        assert len(row) == len(model.actions)
        for d in row:
            assert not d or math.isclose(sum(p for _, p in d), 1.0, abs_tol=1e-9)


@pytest.mark.parametrize(("file", "constants"), sorted(REFUSED))
def test_real_file_refused(external_models: Path, file: str, constants: str) -> None:
    path = external_models / file
    with pytest.raises(InputError) as info:
        build_explicit(read_program(path), parse_constants(constants))
    assert str(info.value) == f"{path}:{REFUSED[file, constants]}"


def test_rocks3_with_disabled_to_sink(external_models: Path) -> None:
    result = build_explicit(read_program(external_models / "gridstorm-cav21" / "rocks3.nm"),
                            {"N": "4"}, disabled_to_sink=True)
    s = result.stats
    assert (s["states"], s["choices"], s["transitions"], s["observations"]) == (
        1689, 14299, 17626, 84)


def test_refuel_contents(external_models: Path) -> None:
    result = build_explicit(read_program(external_models / "storm-testfiles-pomdp" /
                                         "refuel.prism"), {"N": "5"})
    model = result.model
    assert model.variables == ("start", "fuel", "ax", "ay")
    assert model.states[0] == "start=false, fuel=4, ax=0, ay=0"
    assert model.valuations[0] == (False, 4, 0, 0)
    assert model.actions == ("placement", "north", "south", "east", "west", "refuel", "empty",
                             "[deadlock]")
    assert model.observations[0] == ("start=false, fuel=4, cangonorth=false, cangosouth=true, "
                                     "cangowest=false, cangoeast=true, amdone=false, "
                                     "hascrash=false, refuelAllowed=false")
    assert set(model.labels) == {"goal", "traps", "stationvisit", "notbad", "start",
                                 "cangonorth", "cangosouth", "cangowest", "cangoeast", "amdone",
                                 "hascrash", "refuelAllowed", "init", "deadlock"}
    assert model.labels["init"] == {0}
    assert len(model.labels["deadlock"]) == 2 and model.labels["deadlock"] < model.labels["goal"]
    assert result.warnings == ("2 deadlock states got a self-loop (--no-fix-deadlocks makes this "
                               "an error)",)
    east = dist(model, "start=true, fuel=4, ax=0, ay=0", "east")
    assert east == pytest.approx({"start=true, fuel=3, ax=1, ay=0": 0.6,
                                  "start=true, fuel=3, ax=2, ay=0": 0.4})


def test_rocks2_renames_formulas_as_storm(external_models: Path) -> None:
    result = build_explicit(read_program(external_models / "gridstorm-cav21" / "rocks2.nm"),
                            {"N": "4"})
    assert result.warnings == (
        "module 'rock2' renames formula 'r1dist' to 'r2dist': PRISM refuses this; as in Storm, "
        "the module uses 'r2dist' where 'rock1' uses 'r1dist'",
        "module 'rock2' renames formula 'normdistr1' to 'normdistr2': PRISM refuses this; as in "
        "Storm, the module uses 'normdistr2' where 'rock1' uses 'normdistr1'")


# ---- semantics on small models -----------------------------------------------------------------

TINY = """pomdp
observables o endobservables
module m
  s : [0..2] init 0;
  o : [0..1] init 0;
  [] s=0 -> 0.5:(s'=1)&(o'=1) + 0.5:(s'=2)&(o'=1);
  [go] s=1 -> (s'=2);
  [go] s=2 -> true;
  [stay] s>0 -> true;
endmodule
label "two" = s=2;
"""


def test_tiny_model() -> None:
    result = build(TINY)
    assert result.model == ExplicitModel(
        name="m", states=("s=0, o=0", "s=1, o=1", "s=2, o=1"), actions=("[]", "go", "stay"),
        observations=("o=0", "o=1"), observation=(0, 1, 1), initial=0,
        transitions=((((1, 0.5), (2, 0.5)), (), ()),
                     ((), ((2, 1.0),), ((1, 1.0),)),
                     ((), ((2, 1.0),), ((2, 1.0),))),
        labels={"two": frozenset({2}), "init": frozenset({0}), "deadlock": frozenset()},
        variables=("s", "o"), valuations=((0, 0), (1, 1), (2, 1)))
    assert result.warnings == ()
    assert {k: v for k, v in result.stats.items() if k != "build_seconds"} == {
        "states": 3, "choices": 5, "transitions": 6, "observations": 2, "actions": 3,
        "deadlocks": 0}
    assert result.stats["build_seconds"] > 0


SYNC = """mdp
module a
  x : [0..3];
  [go] x=0 -> 0.5:(x'=1) + 0.5:(x'=2);
  [go] x=0 -> (x'=3);
  [] x=0 -> true;
endmodule
module b
  y : bool;
  [go] !y -> 0.25:(y'=true) + 0.75:true;
  [] x=0 -> (y'=!y);
endmodule
"""


def test_synchronisation_and_action_names() -> None:
    model = build(SYNC).model
    assert model.actions == ("[]", "[]#2", "go", "go#2", "[deadlock]")
    start = "x=0, y=false"
    assert dist(model, start, "go") == {"x=1, y=true": 0.125, "x=1, y=false": 0.375,
                                        "x=2, y=true": 0.125, "x=2, y=false": 0.375}
    assert dist(model, start, "go#2") == {"x=3, y=true": 0.25, "x=3, y=false": 0.75}
    assert dist(model, start, "[]") == {start: 1.0}
    assert dist(model, start, "[]#2") == {"x=0, y=true": 1.0}
    # module b has no enabled go-command once y is true: go is blocked
    assert dist(model, "x=0, y=true", "go") == {}
    assert dist(model, "x=1, y=true", "[deadlock]") == {"x=1, y=true": 1.0}
    # an mdp is fully observable
    assert model.observations == model.states
    assert model.observation == tuple(range(model.num_states))


def test_dtmc_takes_enabled_commands_uniformly() -> None:
    text = """dtmc
module m
  s : [0..2];
  [] s=0 -> (s'=1);
  [a] s=0 -> 0.5:(s'=2) + 0.5:(s'=0);
  [] s>0 -> true;
endmodule
"""
    model = build(text).model
    assert model.actions == ("[]",)
    assert dist(model, "s=0", "[]") == {"s=0": 0.25, "s=1": 0.5, "s=2": 0.25}
    assert dist(model, "s=1", "[]") == {"s=1": 1.0}


def test_branches_to_one_successor_are_merged_and_zero_branches_dropped() -> None:
    text = TINY.replace("(s'=2);", "0.5:(s'=2) + 0.5:(s'=2) + 0:(s'=3);")
    model = build(text).model
    assert model.transitions[1][1] == ((2, 1.0),)


def test_zero_probability_from_a_constant_is_dropped_before_the_range_check() -> None:
    text = TINY.replace("module m", "const double p = 0;\nmodule m").replace(
        "(s'=2);", "1-p:(s'=2) + p:(s'=s+5);")
    assert build(text).stats["transitions"] == 6


def test_deadlocks() -> None:
    text = TINY.replace("[go] s=2 -> true;\n", "").replace("[stay] s>0", "[stay] s=1") \
        .replace("observables o", "observables s, o")
    result = build(text)
    model = result.model
    assert model.actions == ("[]", "go", "stay", "[deadlock]")
    assert dist(model, "s=2, o=1", "[deadlock]") == {"s=2, o=1": 1.0}
    assert dist(model, "s=1, o=1", "[deadlock]") == {}
    assert model.labels["deadlock"] == {2}
    assert result.warnings == ("1 deadlock state got a self-loop (--no-fix-deadlocks makes this "
                               "an error)",)


def test_disabled_to_sink_keeps_inconsistent_observations() -> None:
    text = TINY.replace("[stay] s>0", "[stay] s=1")
    model = build(text, disabled_to_sink=True).model
    assert model.actions == ("[]", "go", "stay")
    assert model.observation[1] == model.observation[2]
    assert model.transitions[2][2] == ()


ARITHMETIC = """dtmc
const a = mod(-3, 2);
const int b = floor(-1.5);
const int c = ceil(1.2);
const int d = pow(2, 3);
const double e = pow(2.0, -1);
const int f = floor(7/2);
const int g = floor(log(8, 2) + 0.5);
const int h = min(4, -1);
const int i = max(1, 2, 3);
const double j = 1/4;
const bool k = 2 > 1 => false;
const bool l = true <=> !false;
const int m = true ? 1 : 2;
const int n = -2 * 3 + 10 - 1;
module z
  v : [-10..10] init a;  w : [-10..10] init b;  x : [-10..10] init c;
  y : [-10..10] init d;  u : [-10..10] init f;  t : [-10..10] init g;
  r : [-10..10] init h;  q : [-10..10] init i;  p : bool init k;  o : bool init l;
  kk : [-10..10] init m;  nn : [-10..10] init n;  ee : [-10..10] init floor(e * 4 + j * 4);
  [] true -> true;
endmodule
"""


def test_arithmetic_semantics() -> None:
    model = build(ARITHMETIC).model
    assert model.valuations == ((1, -2, 2, 8, 3, 3, -1, 3, False, True, 1, 3, 3),)


def test_constants_from_the_command_line() -> None:
    text = TINY.replace("module m", "const int N;\nconst double p;\nconst bool B;\n"
                        "const M = N + 1;\nmodule m").replace("init 0;\n  o", "init M-1;\n  o")
    model = build(text, "N=1,p=1,B=true").model
    assert model.valuations[0] == (1, 0)


def test_formulas_labels_and_label_references() -> None:
    text = TINY.replace("module m", "formula high = s >= 1;\nformula top = high & s = 2;\n"
                        "module m") + 'label "up" = high & !"two";\nlabel "t" = top;\n' \
        'observable "hi" = high;\n'
    model = build(text).model
    assert model.labels["up"] == {1}
    assert model.labels["t"] == {2}
    assert model.labels["hi"] == {1, 2}
    assert model.observations == ("o=0, hi=false", "o=1, hi=true")


def test_renaming_renames_inside_formulas_as_prism() -> None:
    text = """pomdp
observables x1, x2 endobservables
formula up1 = x1 < 2;
module m1
  x1 : [0..2];
  [a1] up1 -> (x1'=x1+1);
endmodule
module m2 = m1 [x1=x2, a1=a2] endmodule
"""
    result = build(text)
    assert result.warnings == ("1 deadlock state got a self-loop (--no-fix-deadlocks makes this "
                               "an error)",)
    assert result.model.actions == ("a1", "a2", "[deadlock]")
    assert result.stats["states"] == 9


def test_renaming_constants_and_synchronised_globals() -> None:
    text = """mdp
const int one = 1;
const int two = 2;
global g : [0..2];
module m1
  x1 : bool;
  [] !x1 -> (x1'=true);
  [set] g=0 -> (g'=one);
endmodule
module m2 = m1 [x1=x2, one=two, set=set2] endmodule
"""
    model = build(text).model
    assert "set2" in model.actions
    assert dist(model, "g=0, x1=false, x2=false", "set2") == {"g=2, x1=false, x2=false": 1.0}


# ---- errors: exact messages --------------------------------------------------------------------

BASE = """pomdp
observables o endobservables
const int N;
const double p = 0.5;
formula near = x >= N - 1;
module m
  x : [0..3] init 0;
  o : bool init false;
  [a] x < 3 -> p : (x'=x+1) + 1-p : true;
  [b] near -> (o'=true);
  [a] x = 3 -> true;
endmodule
label "goal" = x = 3;
observable "far" = x > 1;
"""


def test_base_model_builds() -> None:
    assert build(BASE, "N=3").stats["states"] == 6


@pytest.mark.parametrize(("old", "new", "constants", "expected"), [
    ("x >= N - 1", "x >= M - 1", "N=3", "5:21: undefined name 'M'"),
    ("x < 3 ->", "x + 1 ->", "N=3", "9:7: expected a Boolean guard, found an int expression"),
    ("(o'=true)", "(o'=1)", "N=3", "10:19: type error in the update of variable 'o': expected a "
     "Boolean value, found an int expression"),
    ("x = 3;\nobs", "x;\nobs", "N=3", '13:16: label "goal" must be Boolean, found an int '
     "expression"),
    ("x > 1;", "x / 2;", "N=3", '14:20: observable "far" must be an int or Boolean '
     "expression, found a double expression"),
    ("init 0;", "init 1.5;", "N=3", "7:19: the initial value of variable 'x' must be an int, "
     "found a double expression"),
    ("x < 3 ->", "x & true ->", "N=3", "9:7: operator '&' expects Boolean operands, found an "
     "int expression"),
    ("x < 3 ->", "x = true ->", "N=3", "9:7: operator '=' cannot compare an int with a Boolean "
     "expression"),
    ("x < 3 ->", "mod(x, 1.5) = 0 ->", "N=3", "9:14: function 'mod' expects int arguments, "
     "found a double expression"),
    ("x < 3 ->", "pow(x) = 0 ->", "N=3", "9:7: function 'pow' expects 2 arguments, found 1"),
    ("x < 3 ->", "round(x) = 0 ->", "N=3", "9:7: unknown function 'round', expected one of "
     "min, max, floor, ceil, pow, mod, log"),
    ("x < 3 ->", "(x > 1 ? 1 : true) ->", "N=3", "9:16: the two branches of '? :' have "
     "incompatible types: an int and a Boolean expression"),
    ("const double p = 0.5;", "const int p = 0.5;", "N=3", "4:15: type mismatch in the "
     "definition of constant 'p': expected an int value, found a double expression"),
    ("const double p = 0.5;", "const double p = x;", "N=3", "4:18: 'x' is a variable, expected "
     "a constant expression here"),
    ("x : [0..3]", "x : [0..N-4]", "N=3", "7:3: empty range [0..-1] for variable 'x'"),
    ("init 0;", "init 4;", "N=3", "7:19: initial value 4 of variable 'x' is out of its range "
     "[0..3]"),
    ("p : (x'=x+1) + 1-p : true", "p : (x'=x+1) + 0.6 : true", "N=3", "9:3: probabilities sum "
     "to 1.1, expected 1, in state (x=0, o=false)"),
    ("p : (x'=x+1) + 1-p : true", "p : (x'=x+1) + x-0.5 : true", "N=3", "9:3: probability "
     "-0.5 of update 2 is negative in state (x=0, o=false)"),
    ("p : (x'=x+1) + 1-p : true", "p : (x'=x+1) + 1/(x-x) : true", "N=3", "9:3: probability "
     "inf of update 2 is not finite in state (x=0, o=false)"),
    ("p : (x'=x+1) + 1-p : true", "0/0 : (x'=x+1) + 1 : true", "N=3", "9:3: probability "
     "nan of update 1 is not finite in state (x=0, o=false)"),
    ("x < 3 ->", "x <= 3 ->", "N=3", "9:3: value 4 of variable 'x' is out of its range [0..3] "
     "after an update in state (x=3, o=false)"),
    ("x < 3 ->", "mod(x, x - 1) = 0 ->", "N=3", "9:7: mod with non-positive divisor -1 in state "
     "(x=0, o=false)"),
    ("formula near = x >= N - 1;", "formula near = far;\nformula far = near;", "N=3",
     "5:1: cyclic dependency in formula 'near' (near -> far -> near)"),
    ("const double p = 0.5;", "const double p = q;\nconst double q = p;", "N=3",
     "4:1: cyclic dependency in the definition of constant 'p' (p -> q -> p)"),
    ("const int N;", "const int N;\nconst x = 1;", "N=3", "8:3: duplicate name 'x': already "
     "used for a constant at line 4, column 1"),
    ('label "goal"', 'label "far"', "N=3", '14:1: duplicate name "far": already used for a label '
     "at line 13, column 1"),
    ('label "goal"', 'label "deadlock"', "N=3", '13:1: cannot define a label called "deadlock": '
     "it is a built-in label"),
    ("(o'=true)", "(N'=true)", "N=3", "10:15: cannot assign to 'N': it is a constant, not a "
     "variable"),
    ("observables o", "observables p", "N=3", "2:13: 'p' in observables is a constant, not a "
     "variable"),
    ("near ->", '"goal" ->', "N=3", '10:7: label reference "goal" is only allowed in labels and '
     "observables"),
    ("pomdp", "mdp", "N=3", "2:13: an mdp cannot declare observables (PRISM would read an mdp "
     "with observables as a pomdp; declare it 'pomdp')"),
    ("pomdp", "dtmc", "N=3", "2:13: a dtmc cannot declare observables (only a pomdp can)"),
    ('"goal" = x = 3;', '"goal" = "far2";\nlabel "far2" = "goal";', "N=3", '13:1: cyclic '
     'dependency in label "goal" (goal -> far2 -> goal)'),
])
def test_error_message(old: str, new: str, constants: str, expected: str) -> None:
    assert BASE.count(old) == 1
    assert error_of(BASE.replace(old, new), constants) == f"m.prism:{expected}"


def test_undefined_constant() -> None:
    assert error_of(BASE) == "m.prism:3:1: undefined constant 'N' (give it with --const N=...)"


def test_constant_given_and_defined() -> None:
    assert error_of(BASE, "N=3,p=0.2") == ("m.prism:4:1: constant 'p' has a value in the file, "
                                           "it cannot also be given with --const")


def test_constant_given_twice() -> None:
    with pytest.raises(InputError) as info:
        parse_constants("N=3, N=4")
    assert str(info.value) == "--const:1:6: constant 'N' is given twice"


def test_constant_of_the_wrong_type() -> None:
    assert error_of(BASE, "N=2.5") == ("m.prism:3:1: value '2.5' given for constant 'N' is not "
                                       "an int")


def test_unknown_constant_given() -> None:
    assert error_of(BASE, "N=3,Q=1") == ("m.prism: unknown constant 'Q' given with --const (the "
                                         "model declares no such constant)")


def test_deadlock_without_fixing() -> None:
    text = BASE.replace("[a] x = 3 -> true;", "").replace("near ->", "near & !o ->")
    assert error_of(text, "N=3", fix_deadlocks=False) == (
        "m.prism: deadlock in state (x=3, o=true): no command is enabled (deadlocks get a "
        "self-loop unless --no-fix-deadlocks is given)")


def test_observation_inconsistency() -> None:
    text = BASE.replace("near ->", "x = 2 ->").replace('"far" = x > 1', '"far" = x > 2')
    assert error_of(text, "N=3") == (
        "m.prism: states (x=0, o=false) and (x=2, o=false) have the same observation (o=false, "
        "far=false) but enable different actions: a vs a, b (PRISM requires the same actions; "
        "the disabled-to-sink option keeps such models)")


def test_two_modules_writing_one_global_variable() -> None:
    text = BASE.replace("const int N;", "const int N;\nglobal g : [0..1];").replace(
        "(o'=true)", "(o'=true)&(g'=1)") + \
        "module n\n  y : bool;\n  [b] true -> (g'=0);\nendmodule\n"
    assert error_of(text, "N=3") == (
        "m.prism:18:3: modules 'm' and 'n' both write global variable 'g' in action [b] (the "
        "other command is at line 11, column 3)")


def test_module_writing_another_modules_variable() -> None:
    text = BASE + "module n\n  y : bool;\n  [] true -> (x'=0);\nendmodule\n"
    assert error_of(text, "N=3") == ("m.prism:17:14: module 'n' cannot modify variable 'x' of "
                                     "module 'm'")


@pytest.mark.parametrize(("tail", "expected"), [
    ("module n = q [x=y] endmodule\n", "15:1: no module 'q' to rename (in the definition of "
     "module 'n')"),
    ("module n = m [x=y] endmodule\n", "15:1: module 'n' must rename variable 'o' of module 'm'"),
    ("module n = m [x=y, o=z, x=w] endmodule\n", "15:1: 'x' is renamed twice in the "
     "definition of module 'n'"),
    ("module m = m [x=y, o=z] endmodule\n", "15:1: duplicate module name 'm' (first at line 6, "
     "column 1)"),
])
def test_renaming_errors(tail: str, expected: str) -> None:
    assert error_of(BASE + tail, "N=3") == f"m.prism:{expected}"


def test_pomdp_without_observables() -> None:
    text = BASE.replace("observables o endobservables\n", "").replace(
        'observable "far" = x > 1;\n', "")
    result = build(text, "N=3", disabled_to_sink=True)
    assert len(result.model.observations) == 1
    assert result.warnings == (
        "m.prism: a pomdp without observables ('observables ... endobservables' or "
        "'observable \"name\" = ...;'), which PRISM refuses; read as Storm reads it, with one "
        "observation for all states",)


@pytest.mark.parametrize(("text", "expected"), [
    ("N", "--const:1:1: expected NAME=VALUE, found 'N'"),
    ("N=1,,M=2", "--const:1:5: expected NAME=VALUE, found nothing"),
    ("N=1, 2x=3", "--const:1:6: invalid constant name '2x', expected an identifier"),
    ("N=", "--const:1:1: missing value for constant 'N'"),
])
def test_parse_constants_errors(text: str, expected: str) -> None:
    with pytest.raises(InputError) as info:
        parse_constants(text)
    assert str(info.value) == expected


def test_parse_constants() -> None:
    assert parse_constants("") == {}
    assert parse_constants(" N = 4 , p=0.5,b=true") == {"N": "4", "p": "0.5", "b": "true"}


@pytest.mark.slow
def test_about_a_hundred_thousand_states_in_a_few_seconds(external_models: Path) -> None:
    program = read_program(external_models / "gridstorm-cav21" / "avoid.nm")
    result = build_explicit(program, {"N": "10", "RADIUS": "4"})
    assert result.stats["states"] == 79601
    assert result.stats["build_seconds"] < 10


# ---- robustness --------------------------------------------------------------------------------

_MAZE = external_models_dir() / "prism-tests-pomdps" / "maze.prism"
_MAZE_TEXT = _MAZE.read_text(encoding="utf-8") if _MAZE.is_file() else ""
_PIECES = list("()[]{};:,=<>!&|+-*/?'\". \n\t01239sxo_") + [
    "s'", "true", "false", "->", "..", "=>", "<=>", "module", "endmodule", "const", "int",
    "label", "observable", "observables", "endobservables", "init", "formula", "min(", "é"]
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


@settings(max_examples=300, deadline=2000)
@given(st.lists(_EDIT, min_size=1, max_size=5))
def test_mutated_file_builds_or_raises_input_error(external_models: Path,
                                                   edits: list[tuple[str, float, str]]) -> None:
    text = _mutate(_MAZE_TEXT, edits)
    try:
        result = build_explicit(parse_program(text, "maze.prism"))
    except InputError as err:
        assert err.file == "maze.prism" and err.message
        return
    assert result.model.num_states >= 1


@pytest.mark.parametrize("name", sorted(STORM_DIALECT))
def test_storm_dialect_warns(name: str) -> None:
    text, constants, warnings = STORM_DIALECT[name]
    assert build(text, constants).warnings == tuple(f"m.prism:{w}" for w in warnings)


_MODULO_MODEL = """pomdp
observables x endobservables
module m
  x : [0..4] init 0;
  [a] true -> (x'=VALUE);
endmodule
"""
_NEEDS_PARENTHESES = ("after a '%' or '^' operation needs parentheses (as in Storm's grammar, "
                      "'%' takes neither a '%' nor a '^' operation as its operand): write "
                      "(a % b) % c or (a ^ b) % c")
MODULO_ERRORS = {
    "x % 3 % 2": f"5:25: '%' {_NEEDS_PARENTHESES}",
    "x ^ 2 % 3": f"5:25: '%' {_NEEDS_PARENTHESES}",
    "x % 2 ^ 2": f"5:25: '^' {_NEEDS_PARENTHESES}",
    "x % % 2": "5:23: expected an expression, found '%'",
    "x % 0": "5:19: modulo by zero in '%' in state (x=0)",
    "x % (x - x)": "5:19: modulo by zero in '%' in state (x=0)",
    "x % 2.0": "5:23: the modulo operator '%' expects int arguments, found a double expression",
}
"""Storm's ``%`` where Storm's parser refuses it too (the first three, checked with stormpy in
tests/test_prism_storm.py) or where the value is not an int."""


@pytest.mark.parametrize("value", sorted(MODULO_ERRORS))
def test_modulo_errors(value: str) -> None:
    assert error_of(_MODULO_MODEL.replace("VALUE", value)) == f"m.prism:{MODULO_ERRORS[value]}"


def test_modulo_is_storms() -> None:
    """-3 % 3 is 3 (Storm), 7 % -3 is 1, -7 % 3 is 2, and % binds tighter than *."""
    model = build("""pomdp
observables x endobservables
module m
  x : [-10..10] init 0;
  [a] x = 0 -> (x'=-3 % 3);
  [a] x = 3 -> (x'=7 % -3);
  [a] x = 1 -> (x'=-7 % 3);
  [a] x = 2 -> (x'=2 * 7 % 4 + 1);
  [a] x = 7 -> true;
endmodule
""").model
    assert model.states == ("x=0", "x=3", "x=1", "x=2", "x=7")


@pytest.mark.parametrize("engine", ["explicit", "symbolic"])
def test_modulo_in_a_formula_a_property_uses(tmp_path: Path, capsys, engine: str) -> None:
    """``formula r = x % 3`` in ``G r != 3``: -3 % 3 is 3 (Storm), reached from x = -4."""
    from almostsure.cli import main
    path = tmp_path / "m.prism"
    path.write_text("pomdp\nobservables o endobservables\nformula r = x % 3;\nmodule m\n"
                    "  x : [-4..6] init -4;\n  o : [0..1] init 0;\n  [a] x < 6 -> (x'=x+1);\n"
                    "  [a] x = 6 -> true;\nendmodule\n", encoding="utf-8")
    assert main(["check", str(path), "--prop", "Pmax=? [ G r != 3 ]", "--engine", engine,
                 "--quiet"]) == 1
    assert main(["check", str(path), "--prop", "Pmax=? [ G r != 0 | x >= 0 ]", "--engine",
                 engine, "--quiet"]) == 0
    capsys.readouterr()
