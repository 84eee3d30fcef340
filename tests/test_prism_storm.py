"""The explicit PRISM builder against Storm's full build of the same files (stormpy).

For every file and constants of tests/test_prism_build.py, Storm's numbers of states, choices,
transitions (successor entries) and observations must equal ours, and so must the reachable
state valuations and the partition of the states into observations; for the smaller models
every choice (action label and distribution) is compared as well.  Storm runs without its
exploration checks: they would make out-of-range values errors, as in PRISM and here, but they
also compare probability sums to 1 exactly, which refuses 15 updates of probability 1/15.

Where Storm and we differ, a test below states the difference exactly:

* ``globalvars.prism`` declares no observables: PRISM refuses it, Storm (and we, with a
  warning) build it with a single observation.
* ``crypt5.prism`` sets ``guess'=4`` for ``guess : [0..3]``: PRISM, we and Storm with
  exploration checks refuse it; without the checks Storm builds 5013 states, storing the value
  in too few bits.
* ``rocks3.nm`` breaks PRISM's rule that states with one observation enable the same actions:
  we refuse it (Storm does not check); with ``disabled_to_sink`` it is Storm's model.
* ``avoid.nm`` has an observable named like a variable (``"dir"``, ``"dir2"``), which this
  version of Storm refuses (PRISM allows it, observables and variables have separate names);
  Storm builds it once the two observables are renamed, and that is the model we build.
* PRISM's tests ``guess.prism`` and ``guess-multi.prism`` declare their ``observables`` after
  the module: Storm refuses that ("Some variables marked as observable, but never declared"),
  PRISM does not care where they are; Storm builds them with the block moved to the top, and
  that is the model we build.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from almostsure.explicit.prism_build import build_explicit

from almostsure.frontend.constants import parse_constants
from almostsure.cli import main
from almostsure.frontend.drn import read_drn
from almostsure.frontend.errors import InputError
from almostsure.frontend.ir import ExplicitModel
from almostsure.frontend.prism_parser import parse_program, read_program
from tests.test_prism_build import (EXPECTED, LARGER, MODULO_ERRORS, REFUSED, ROVER, STORM_DIALECT,
                              SYNC, _MODULO_MODEL)

stormpy = pytest.importorskip("stormpy")

# Models up to this size also have every choice compared.
_DETAILED_STATES = 5000


def storm_program(path: Path, constants: str):
    """Storm's PRISM program for ``path`` with ``constants`` defined (stormpy 1.x and 2.x)."""
    program = stormpy.parse_prism_program(str(path))
    if not constants:
        return program
    if hasattr(stormpy, "instantiate_constants"):
        return stormpy.instantiate_constants(program, constants)[0]
    description = stormpy.preprocess_symbolic_input(program, [], constants)[0]
    return description.as_prism_program()


def storm_build(path: Path, constants: str = "", *, valuations: bool = True,
                checks: bool = False):
    """Storm's sparse model of the file, without property-driven pruning."""
    program = storm_program(path, constants)
    if hasattr(stormpy, "build_model") and hasattr(stormpy, "instantiate_constants"):
        options = stormpy.BuilderOptions()
        build = lambda: stormpy.build_model(program, options=options)  # noqa: E731
    else:
        options = stormpy.BuilderOptions(True, True)
        build = lambda: stormpy.build_sparse_model_with_options(program, options)  # noqa: E731
    options.set_build_all_labels()
    options.set_build_all_reward_models()
    options.set_build_choice_labels()
    if valuations:
        options.set_build_state_valuations()
    if checks:
        options.set_exploration_checks()
    return build()


def storm_valuations(model, ours: ExplicitModel) -> list[tuple]:
    """The state valuations of a Storm model as tuples in our variable order.

    Storm leaves out variables that the model never reads or writes (``slipped`` in
    obstacle.nm); those must be constant in our model, and get their value here.
    """
    valuations = model.state_valuations
    if hasattr(valuations, "get_values_states"):  # stormpy 2: one column per variable
        columns = {v.name: valuations.get_values_states(v)
                   for v in valuations.get_all_variables()}
    else:
        rows = [json.loads(str(valuations.get_json(s))) for s in range(model.nr_states)]
        columns = {name: [row[name] for row in rows] for name in (rows[0] if rows else {})}
    for i, name in enumerate(ours.variables):
        if name not in columns:
            values = {valuation[i] for valuation in ours.valuations}
            assert len(values) == 1, f"Storm dropped variable {name}, which is not constant"
            columns[name] = [values.pop()] * model.nr_states
    return list(zip(*(columns[name] for name in ours.variables)))


def storm_observations(model) -> list[int]:
    """The observation of every state of a Storm model (all 0 for a fully observable one)."""
    if not getattr(model, "is_partially_observable", False) and \
            not hasattr(model, "nr_observations"):
        return list(range(model.nr_states))
    return [model.get_observation(s) for s in range(model.nr_states)]


def same_partition(ours: list, theirs: list) -> bool:
    """Whether two labellings of the same items induce the same partition."""
    forward: dict = {}
    backward: dict = {}
    for a, b in zip(ours, theirs):
        if forward.setdefault(a, b) != b or backward.setdefault(b, a) != a:
            return False
    return True


def storm_choices(model, keys: list[tuple], labelled: bool = True) -> dict[tuple, list]:
    """Per state (by valuation), the sorted list of (action label, distribution) of Storm
    (labels left out for a DTMC, whose one choice merges commands of several labels)."""
    result: dict[tuple, list] = {}
    matrix = model.transition_matrix
    for state in model.states:
        choices = []
        for action in state.actions:
            row = matrix.get_row_group_start(state.id) + action.id
            labels = sorted(model.choice_labeling.get_labels_of_choice(row)) \
                if model.has_choice_labeling() else []
            label = labels[0] if labels and labelled else ""
            distribution = tuple(sorted((keys[t.column], round(t.value(), 12)
                                         if callable(t.value) else round(t.value, 12))
                                        for t in action.transitions))
            choices.append((label, distribution))
        result[keys[state.id]] = sorted(choices)
    return result


def our_choices(model: ExplicitModel, labelled: bool = True) -> dict[tuple, list]:
    """The same as :func:`storm_choices` for our model ("[]" and "[deadlock]" are unlabelled)."""
    result: dict[tuple, list] = {}
    for s, row in enumerate(model.transitions):
        choices = []
        for a, dist in enumerate(row):
            if dist:
                label = model.actions[a].split("#")[0]
                label = "" if label in ("[]", "[deadlock]") or not labelled else label
                choices.append((label, tuple(sorted((model.valuations[t], round(p, 12))
                                                    for t, p in dist))))
        result[model.valuations[s]] = sorted(choices)
    return result


def compare(ours: ExplicitModel, storm, detailed: bool) -> None:
    """Assert that our model and Storm's are the same model."""
    assert (ours.num_states, ours.num_choices, len(ours.observations)) == (
        storm.nr_states, storm.nr_choices, getattr(storm, "nr_observations", ours.num_states))
    assert sum(len(d) for row in ours.transitions for d in row) == storm.nr_transitions
    keys = storm_valuations(storm, ours)
    assert set(keys) == set(ours.valuations)
    index = {v: s for s, v in enumerate(ours.valuations)}
    if hasattr(storm, "nr_observations"):
        theirs = storm_observations(storm)
        assert same_partition([ours.observation[index[k]] for k in keys], theirs)
    initial = [keys[s] for s in storm.initial_states]
    assert initial == [ours.valuations[ours.initial]]
    if detailed:
        labelled = getattr(storm, "is_nondeterministic_model", True)
        labelled = labelled() if callable(labelled) else labelled
        assert our_choices(ours, labelled) == storm_choices(storm, keys, labelled)


@pytest.mark.parametrize(("file", "constants"), [
    pytest.param(file, constants, marks=pytest.mark.slow) if (file, constants) in LARGER
    else (file, constants) for file, constants in sorted(EXPECTED)])
def test_same_model_as_storm(external_models: Path, file: str, constants: str,
                             tmp_path: Path) -> None:
    path = external_models / file
    ours = build_explicit(read_program(path), parse_constants(constants)).model
    if file.endswith("avoid.nm"):
        path = _avoid_without_clashes(path, tmp_path)
    if file in _OBSERVABLES_LAST:
        path = _observables_first(path, tmp_path)
    storm = storm_build(path, constants)
    compare(ours, storm, ours.num_states <= _DETAILED_STATES)


def _avoid_without_clashes(path: Path, tmp_path: Path) -> Path:
    """A copy of avoid.nm whose observables "dir" and "dir2" are renamed (see the docstring)."""
    text = path.read_text(encoding="utf-8")
    assert text.count('observable "dir"') == 1 and text.count('observable "dir2"') == 1
    copy = tmp_path / "avoid-renamed-observables.nm"
    copy.write_text(text.replace('observable "dir"', 'observable "dirobs"')
                    .replace('observable "dir2"', 'observable "dir2obs"'), encoding="utf-8")
    return copy


_OBSERVABLES_LAST = ("prism-tests-pomdps/guess.prism", "prism-tests-pomdps/guess-multi.prism")


def _observables_first(path: Path, tmp_path: Path) -> Path:
    """A copy of the file with its ``observables ... endobservables`` block first."""
    text = path.read_text(encoding="utf-8")
    block = re.search(r"observables[^;]*?endobservables", text)
    assert block is not None and text.startswith("pomdp")
    moved = "pomdp\n" + block.group() + "\n" + text[len("pomdp"):block.start()] + \
        text[block.end():]
    copy = tmp_path / f"observables-first-{path.name}"
    copy.write_text(moved, encoding="utf-8")
    return copy


@pytest.mark.parametrize("file", _OBSERVABLES_LAST)
def test_storm_refuses_observables_after_the_module(external_models: Path, file: str) -> None:
    with pytest.raises(Exception, match="marked as observable, but never declared"):
        storm_build(external_models / file, "N=1" if "multi" in file else "")


def test_storm_refuses_avoid_as_is(external_models: Path) -> None:
    with pytest.raises(Exception, match="since a variable 'dir' is already known"):
        storm_build(external_models / "gridstorm-cav21" / "avoid.nm", "N=6,RADIUS=3",
                    valuations=False)


def test_crypt5_out_of_range_in_storm_too(external_models: Path) -> None:
    path = external_models / "prism-examples-pomdps" / "crypt" / "crypt5.prism"
    with pytest.raises(InputError, match="value 4 of variable 'guess' is out of its range"):
        build_explicit(read_program(path))
    with pytest.raises(Exception, match=r"out-of-bounds value \(4\) for the variable 'guess'"):
        storm_build(path, checks=True)
    unchecked = storm_build(path, valuations=False)
    assert unchecked.nr_states == 5013


def test_rocks3_is_storms_model_with_disabled_to_sink(external_models: Path) -> None:
    path = external_models / "gridstorm-cav21" / "rocks3.nm"
    assert ("gridstorm-cav21/rocks3.nm", "N=4") in REFUSED
    ours = build_explicit(read_program(path), {"N": "4"}, disabled_to_sink=True).model
    compare(ours, storm_build(path, "N=4"), detailed=True)


# ---- small models with exact transitions ---------------------------------------------------------

DTMC = """dtmc
module m
  s : [0..3];
  [] s=0 -> (s'=1);
  [a] s=0 -> 0.5:(s'=2) + 0.5:(s'=0);
  [b] s=0 -> 1/3:(s'=3) + 2/3:(s'=0);
  [] s>0 -> true;
endmodule
module n
  t : bool;
  [a] true -> 0.5:(t'=!t) + 0.5:true;
endmodule
"""

POMDP = """pomdp
observable "low" = x < 2;
observables b endobservables
const double q = 0.25;
formula step = min(x + 1, 3);
global b : bool;
module m
  x : [0..3];
  [go] x < 3 -> q:(x'=step) + 1-q:(x'=x);
  [go] x = 3 -> true;
  [] !b -> (b'=true);
endmodule
module n = m [x=y, go=go2] endmodule
"""


# PRISM's power operator (right-associative, binding tighter than * and /), as Storm reads it.
POWER = """mdp
const int K = 2^3;
module m
  x : [0..9] init 0;
  [a] x < 8 -> 0.5:(x'=min(x + 2^2 - (-1)^2*2, K)) + 0.5:(x'=x);
  [b] x >= 8 -> (x'=0);
endmodule
"""


@pytest.mark.parametrize("text", [DTMC, SYNC, POMDP, POWER], ids=["dtmc", "mdp", "pomdp", "power"])
def test_small_models_choice_by_choice(tmp_path: Path, text: str) -> None:
    path = tmp_path / "small.prism"
    path.write_text(text, encoding="utf-8")
    ours = build_explicit(parse_program(text, str(path))).model
    compare(ours, storm_build(path), detailed=True)


def test_dtmc_probabilities(tmp_path: Path) -> None:
    ours = build_explicit(parse_program(DTMC)).model
    start = dict(ours.transitions[ours.valuations.index((0, False))][0])
    state = {v: s for s, v in enumerate(ours.valuations)}
    # each of the three enabled choices with probability 1/3
    assert start == pytest.approx({state[0, False]: 1 / 12 + 2 / 9,
                                   state[0, True]: 1 / 12, state[1, False]: 1 / 3,
                                   state[2, False]: 1 / 12, state[2, True]: 1 / 12,
                                   state[3, False]: 1 / 9})


# ---- Storm's dialect where it is more permissive than PRISM's ---------------------------------

@pytest.mark.parametrize("name", sorted(STORM_DIALECT))
def test_storm_dialect_is_storms_model(tmp_path: Path, name: str) -> None:
    text, constants, warnings = STORM_DIALECT[name]
    path = tmp_path / f"{name}.prism"
    path.write_text(text, encoding="utf-8")
    result = build_explicit(read_program(path), parse_constants(constants))
    assert result.warnings == tuple(f"{path}:{warning}" for warning in warnings)
    compare(result.model, storm_build(path, constants), detailed=True)


def test_storm_modulo_labels_are_storms(tmp_path: Path) -> None:
    """Storm's ``%`` in labels (STORM_DIALECT["modulo"]): each label holds in
    the states where Storm's labelling has it, -3 % 3 = 3 included."""
    path = tmp_path / "modulo.prism"
    path.write_text(STORM_DIALECT["modulo"][0], encoding="utf-8")
    ours = build_explicit(read_program(path), {}).model
    storm = storm_build(path)
    keys = storm_valuations(storm, ours)
    for label in ("goal", "third"):       # the observable "odd": in the observations
        theirs = {keys[s] for s in storm.labeling.get_states(label)}
        assert theirs == {ours.valuations[s] for s in ours.labels[label]}, label
    assert {ours.states[s] for s in ours.labels["third"]} == {"x=-3, o=0"}


@pytest.mark.parametrize("value", ["x % 3 % 2", "x ^ 2 % 3", "x % 2 ^ 2", "x % % 2"])
def test_storm_refuses_chained_modulo_too(tmp_path: Path, value: str) -> None:
    assert value in MODULO_ERRORS
    path = tmp_path / "m.prism"
    path.write_text(_MODULO_MODEL.replace("VALUE", value), encoding="utf-8")
    with pytest.raises(RuntimeError, match="Parsing error at 5:"):
        stormpy.parse_prism_program(str(path))


def test_storm_truncates_constant_quotients(tmp_path: Path) -> None:
    path = tmp_path / "rover.prism"
    path.write_text(ROVER, encoding="utf-8")
    program = storm_program(path, "N=5")
    storm = {c.name: c.definition.evaluate_as_int() for c in program.constants}
    ours = build_explicit(read_program(path), {"N": "5"}).constants
    assert storm == ours == {"N": 5, "r1x": 2, "shift": -3}


# ---- DRN files, and the counts the command line reports ------------------------------------------

DRN_FILES = ["maze2_sl0.drn", "maze2_sl0_no_rew.drn"]


def test_drn_files_are_every_drn_file(external_models: Path) -> None:
    """The DRN files below are all of the folder's (the other formats Storm reads are the
    PRISM files of tests/test_prism_build.py's table, which covers every one)."""
    found = sorted(p.relative_to(external_models).as_posix()
                   for p in external_models.rglob("*") if p.suffix.lower() == ".drn")
    assert found == [f"storm-testfiles-pomdp/{name}" for name in DRN_FILES]


@pytest.mark.parametrize("name", DRN_FILES)
def test_drn_file_is_storms_model(external_models: Path, name: str) -> None:
    """Storm's explicit files: the same states, choices, transitions and observations (in
    Storm's state order), and the same distributions, as stormpy's own reading."""
    path = external_models / "storm-testfiles-pomdp" / name
    ours = read_drn(path)
    storm = stormpy.build_model_from_drn(str(path))
    assert (ours.num_states, ours.num_choices, len(ours.observations)) == (
        storm.nr_states, storm.nr_choices, storm.nr_observations)
    assert sum(len(d) for row in ours.transitions for d in row) == storm.nr_transitions
    assert list(ours.observation) == [storm.get_observation(s) for s in range(storm.nr_states)]
    matrix = storm.transition_matrix
    for state in storm.states:
        theirs = sorted(tuple(sorted((t.column, round(t.value(), 12) if callable(t.value)
                                      else round(t.value, 12)) for t in action.transitions))
                        for action in state.actions)
        mine = sorted(tuple((t, round(p, 12)) for t, p in dist)
                      for dist in ours.transitions[state.id] if dist)
        assert mine == theirs, state.id
    assert matrix.nr_rows == storm.nr_choices


CLI_COUNTS = [
    ("storm-testfiles-pomdp/maze2.prism", "sl=0.3", 'Pmax=? [ F "goal" ]'),
    ("storm-testfiles-pomdp/simple.prism", "slippery=0.4", 'Pmax=? [ F "goal" ]'),
    ("storm-testfiles-pomdp/refuel.prism", "N=4", 'Pmax=? [ "notbad" U "goal" ]'),
    ("prism-examples-pomdps/simple/maze.prism", "", 'Pmax=? [ F "target" ]'),
    ("storm-testfiles-pomdp/maze2_sl0.drn", "", 'Pmax=? [ !"bad" U "goal" ]'),
]


@pytest.mark.parametrize(("file", "constants", "prop"), CLI_COUNTS)
@pytest.mark.parametrize("engine", ["explicit", "symbolic"])
def test_reported_counts_are_storms(external_models: Path, capsys, file: str, constants: str,
                                    prop: str, engine: str) -> None:
    """``states``, ``choices`` and ``observations`` of ``check --json`` are those of Storm's
    build (issue 16: the losing sink is ``sink``/``parity_states``, not a state of the model)."""
    path = external_models / file
    argv = ["check", str(path), "--prop", prop, "--json", "--quiet", "--engine", engine]
    main(argv + (["--const", constants] if constants else []))
    result = json.loads(capsys.readouterr().out)
    storm = (stormpy.build_model_from_drn(str(path)) if path.suffix == ".drn"
             else storm_build(path, constants, valuations=False))
    assert (result["states"], result["choices"], result["observations"]) == (
        storm.nr_states, storm.nr_choices, storm.nr_observations)
    assert result["parity_states"] == result["states"] + result["sink"]
