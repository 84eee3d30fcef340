"""Storm's explicit DRN format: the two Storm test files, agreement with the PRISM original,
and clear errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from almostsure.cli import main
from almostsure.frontend.drn import parse_drn, read_drn
from almostsure.frontend.errors import InputError

SMALL = """@type: POMDP
@value_type: double
@reward_models

@nr_states
2
@nr_choices
3
@model
state 0 {0} init
\taction a
\t\t0 : 0.5
\t\t1 : 0.5
\taction b
\t\t1 : 1
state 1 {1} goal
\taction a
\t\t1 : 1
"""


@pytest.mark.parametrize("name", ["maze2_sl0.drn", "maze2_sl0_no_rew.drn"])
def test_storm_files(external_models: Path, name: str) -> None:
    model = read_drn(external_models / "storm-testfiles-pomdp" / name)
    assert (model.num_states, model.num_choices, len(model.observations)) == (15, 54, 8)
    assert model.actions == ("init", "east", "west", "north", "south", "done")
    assert {k: sorted(v) for k, v in model.labels.items()} == {
        "init": [0], "bad": [12, 13], "goal": [14]}


def test_verdict_equals_the_prism_original(external_models: Path, capsys) -> None:
    folder = external_models / "storm-testfiles-pomdp"
    prop = 'Pmax=? [!"bad" U "goal"]'
    assert main(["check", str(folder / "maze2_sl0.drn"), "--prop", prop, "--quiet"]) == \
        main(["check", str(folder / "maze2.prism"), "--const", "sl=0", "--prop", prop,
              "--quiet"]) == 1
    capsys.readouterr()


def test_small_model() -> None:
    model = parse_drn(SMALL, "s.drn")
    assert model.transitions == ((((0, 0.5), (1, 0.5)), ((1, 1.0),)), (((1, 1.0),), ()))
    assert model.labels == {"init": frozenset({0}), "goal": frozenset({1})}


@pytest.mark.parametrize("edit, message", [
    (("@type: POMDP", "@type: CTMC"), "s.drn:1:1: expected '@type: POMDP' or '@type: MDP', "
                                      "found 'CTMC'"),
    (("\t\t1 : 1\nstate 1", "\t\t1 : 0.9\nstate 1"),
     "s.drn:14:1: the probabilities of action b of state 0 sum to 0.9, expected 1"),
    (("state 1 {1} goal", "state 2 {1} goal"),
     "s.drn:16:1: expected state 1 (states are numbered in order), found state 2"),
    (("\t\t0 : 0.5", "\t\t0 : x"), "s.drn:12:1: expected a probability, found 'x'"),
    (("\t\t1 : 1\n", "\t\t7 : 1\n"), "s.drn:14:1: state 7 does not exist (the model has 2 "
                                       "states)"),
    (("state 0 {0} init", "state 0 {0}"), "s.drn: expected exactly one initial state "
                                          "('init'), found 0"),
    (("state 1 {1} goal", "state 1 {0} goal"),
     "s.drn: states 0 and 1 have observation 0 but different actions (a, b vs a)"),
    (("@model\n", ""), "s.drn:17:1: expected '@model' before the states"),
])
def test_errors(edit: tuple[str, str], message: str) -> None:
    with pytest.raises(InputError) as err:
        parse_drn(SMALL.replace(*edit, 1), "s.drn")
    assert str(err.value) == message
