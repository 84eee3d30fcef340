"""Explanations of NO answers, replayed on the model (issue 16, item 3).

For every NO case of the PRISM suite (tests/test_symbolic_prism.py's cases that are not
slow), ``almostsure check --json`` gives an ``explanation`` with both engines, the same, and
each is replayed here on the model as the explicit builder builds it:

* every step's action is enabled (the model has a distribution for it) in every state of
  the belief it is played from, so no step goes through the losing sink of disabled actions;
* every observation is one of the model's, and some successor of the belief shows it;
* the belief reached is the explanation's ``belief`` (states named by their valuations; for
  a product with an automaton, by the model's states), no state of it is the sink, and its
  ``lost_states`` are among its states;
* that belief is losing: the POMDP that starts by moving, under any action, to exactly that
  belief (a fresh initial state with an observation of its own) has no almost-sure winning
  controller (``explicit.solver.solve``; the objective is prefix-independent, so this is the
  question of the belief reached).

The exact texts are pinned on two models, in text and in ``--json``, for both engines.
"""

from __future__ import annotations

import contextlib
import io
import tempfile
from pathlib import Path

import pytest

from tests import test_symbolic_prism as suite
from almostsure.frontend.objectives import SINK
from almostsure.explicit.explain import explain_no, sure_losses
from almostsure.symbolic.compile import compile_explicit
from almostsure.symbolic.explain import explain_no as symbolic_explain
from almostsure.symbolic.explain import sure_losses as symbolic_sure_losses
from almostsure.explicit.solver import solve
from almostsure.cli import _parser, main
from almostsure.frontend.ir import ExplicitPomdp
from almostsure.loading import load_model
from almostsure.frontend.report import objective_words

NO_CASES = (
    "hallway2-sequencing", "mazeC-recurrence_avoid", "cheese23-hard", "RS4_2_3", "RS4_3_3",
    "RS4_2_3-props", "unknown_grid4_slip",
    "unknown_grid 3 --slip 0.1", "unknown_grid 4 --slip 0.1", "unknown_grid 6 --slip 0.1",
    "corridor-ltl-avoid-walls",
    "prism-examples-pomdps/crypt/crypt3.prism[]Pmax=? [ F correct=1 ]",
    "prism-examples-pomdps/crypt/crypt4.prism[]Pmax=? [ F correct=1 ]",
    "prism-examples-pomdps/gridworld/3x3grid_bounded.prism[K=2]Pmax=? [ F \"target\" ]",
    "prism-examples-pomdps/gridworld/4x4grid_bounded.prism[K=2]Pmax=? [ F \"target\" ]",
    "prism-examples-pomdps/simple/guess-multi.prism[N=1]Pmax=? [ F \"correct\" ]",
    "prism-examples-pomdps/simple/guess-multi.prism[N=2]Pmax=? [ F \"correct\" ]",
    "prism-examples-pomdps/simple/guess.prism[]Pmax=? [ F \"correct\" ]",
    "prism-tests-pomdps/3x3grid_bounded.prism[K=2]Pmax=? [ F o=2 ]",
    "prism-tests-pomdps/crypt3.prism[]Pmax=? [ F correct=1 ]",
    "prism-tests-pomdps/guess-multi.prism[N=1]Pmax=? [ F \"correct\" ]",
    "prism-tests-pomdps/guess-multi.prism[N=2]Pmax=? [ F \"correct\" ]",
    "prism-tests-pomdps/guess.prism[]Pmax=? [ F \"correct\" ]",
    "prism-tests-pomdps/mdp_simple.prism[]Pmax=? [ s<=2 U t=1 ]",
    "prism-tests-pomdps/nonobs-target.prism[]Pmax=? [ F o=2 ]",
    "prism-tests-pomdps/nonobs-target.prism[]Pmax=? [ F o>=2&s=2 ]",
    "storm-testfiles-pomdp/simple.prism[slippery=0.4]Pmax=? [ F \"goal\" ]",
    "storm-testfiles-pomdp/simple.prism[slippery=0.0]Pmax=? [ F \"goal\" ]",
    "storm-testfiles-pomdp/maze2.prism[sl=0.0]Pmax=? [ !\"bad\" U \"goal\" ]",
    "storm-testfiles-pomdp/maze2.prism[sl=0.3]Pmax=? [ !\"bad\" U \"goal\" ]",
    "storm-testfiles-pomdp/maze2.prism[sl=0.4]Pmax=? [ !\"bad\" U \"goal\" ]",
    "storm-testfiles-pomdp/refuel.prism[N=4]Pmax=? [ \"notbad\" U \"goal\" ]",
    "storm-testfiles-pomdp/refuel.prism[N=5]Pmax=? [ \"notbad\" U \"goal\" ]",
)
"""The NO cases of the suite that are not slow (tests/test_symbolic_prism.py checks that every
other one answers YES)."""


def _argv(case_id: str, workdir: Path) -> list[str]:
    case = suite.CASES.get(case_id)
    if case is None:
        pytest.skip(f"{case_id}: not in the suite here (stormpy missing)")
    external = suite.ROOT.parent / "shared" / "external-models"
    if case.where == "external" and not external.is_dir():
        pytest.skip("shared/external-models not found next to the repository")
    return suite.case_argv(case, external, workdir)


def starting_from(g: ExplicitPomdp, belief: frozenset[int]) -> ExplicitPomdp:
    """g with a fresh initial state, of its own observation, that moves to ``belief`` under
    every action."""
    n = g.num_states
    return ExplicitPomdp(
        name=g.name, states=g.states + ("start",), actions=g.actions,
        observations=g.observations + ("start",),
        observation=g.observation + (len(g.observations),),
        priority=g.priority + (max(g.priority),), initial=n,
        successors=g.successors + (tuple(belief for _ in g.actions),))


def replay(argv: list[str], explanation: dict, ordered: bool = True) -> None:
    """The checks of the module docstring, on the model ``argv`` names (``ordered``: the
    belief's states in the explicit builder's order, else as a set)."""
    loaded = load_model(_parser().parse_args(["check", *argv]))
    g, model = loaded.pomdp, loaded.model
    product = "automaton_states" in loaded.info
    names = [name.split(" | ", 1)[0] if product else name for name in g.states]
    belief = frozenset({g.initial})
    for step in explanation["steps"]:
        a = g.actions.index(step["action"])
        if model is not None:               # a PPS file has every action everywhere
            for s in belief:
                assert s < model.num_states and model.transitions[s][a], (step, g.states[s])
        assert step["observation"] in (model or g).observations
        after = {t for s in belief for t in g.successors[s][a]}
        belief = frozenset(t for t in after if g.observations[g.observation[t]]
                           == step["observation"])
        assert belief, step
    shown = list(dict.fromkeys(names[s] for s in sorted(belief)))
    assert shown == explanation["belief"] if ordered else set(shown) == set(explanation["belief"])
    assert all(s < (model or g).num_states for s in belief)
    assert not any(SINK in name for name in explanation["belief"])
    assert set(explanation["lost_states"]) <= set(explanation["belief"])
    assert solve(starting_from(g, belief), extract=False).verdict is False


@pytest.mark.parametrize("case_id", NO_CASES)
def test_no_explanation_replays_on_both_engines(case_id: str) -> None:
    with tempfile.TemporaryDirectory() as work:
        argv = _argv(case_id, Path(work))
        status, explicit, _ = suite.run_check(argv)
        assert (status, explicit["verdict"]) == (1, False)
        replay(argv, explicit["explanation"])
        status, symbolic, _ = suite.run_check([*argv, "--engine", "symbolic"])
        assert (status, symbolic["verdict"]) == (1, False)
        assert symbolic["explanation"] == explicit["explanation"]
        for key in ("states", "sink", "parity_states", "choices", "observations", "why"):
            assert symbolic[key] == explicit[key], key
        # beyond --max-states (and 100,000 states) the BDD engine explains on BDDs
        status, bdd, _ = suite.run_check([*argv, "--engine", "symbolic", "--max-states", "1"])
        replay(argv, bdd["explanation"], ordered=False)
        assert len(bdd["explanation"]["steps"]) == len(explicit["explanation"]["steps"])
        assert bdd["explanation"]["belief_states"] == len(bdd["explanation"]["belief"]) or \
            "automaton_states" in explicit


PPS_NO = ("models/pps/world_redrawn.txt", "pps-icra15/Maze3/maze3Aut5.txt",
          "pps-icra15/Hallway2/hallway2Aut2.txt",
          "pps-icra15/Cheese maze 23 states/cheese_maze_problem_hard_spawn.txt")
"""The NO answers on PPS files of the suite (the authors' files of tests/test_case_studies.py
and the bundled example): the general pipeline and the Buchi fast path without a sink."""


@pytest.mark.parametrize("file", PPS_NO)
def test_no_explanation_replays_on_pps_files(file: str) -> None:
    path = (suite.ROOT / file if file.startswith("models/")
            else suite.ROOT.parent / "shared" / "external-models" / file)
    if not path.exists():
        pytest.skip("shared/external-models not found next to the repository")
    status, explicit, _ = suite.run_check([str(path)])
    assert (status, explicit["verdict"], explicit["sink"]) == (1, False, False)
    replay([str(path)], explicit["explanation"])
    status, symbolic, _ = suite.run_check([str(path), "--engine", "symbolic"])
    assert symbolic["explanation"] == explicit["explanation"]


def _text(argv: list[str]) -> list[str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["check", *argv, "--quiet"]) == 1
    return out.getvalue().splitlines()


SLIP = ["why:        no finite-memory controller satisfies !\"trap\" U \"goal\" with "
        "probability 1",
        "method:     reachability fast path (ALGORITHM.md 8.2)",
        "sizes:      23 states, 71 choices, 5 observations, 24 with the losing sink, 25 after "
        "the reduction, 7 belief supports (largest 14), 24 product states"]
SLIP_WHY_NOT = [
    "why not:    the initial belief {phase=0, x=0, y=0} is losing",
    "why not:    after place -> phase=1, at_goal=false, at_trap=false, place -> phase=2, "
    "at_goal=false, at_trap=false, north -> phase=2, at_goal=false, at_trap=true: the belief "
    "is {phase=2, x=2, y=3}, and no continuation from phase=2, x=2, y=3 satisfies !\"trap\" "
    "U \"goal\""]


@pytest.mark.parametrize("engine", ["explicit", "symbolic"])
def test_pinned_explanation_of_the_slippery_grid(engine: str) -> None:
    argv = [str(suite.PRISM / "unknown_grid4_slip.prism"), "--props",
            str(suite.PRISM / "unknown_grid.props"), "--engine", engine]
    lines = _text(argv)
    assert lines[3:6] == SLIP
    assert [line for line in lines if line.startswith("why not:")] == SLIP_WHY_NOT
    status, result, _ = suite.run_check(argv)
    assert (result["states"], result["sink"], result["parity_states"]) == (23, True, 24)
    assert result["explanation"] == {
        "steps": [{"action": "place", "observation": "phase=1, at_goal=false, at_trap=false"},
                  {"action": "place", "observation": "phase=2, at_goal=false, at_trap=false"},
                  {"action": "north", "observation": "phase=2, at_goal=false, at_trap=true"}],
        "belief": ["phase=2, x=2, y=3"], "lost_states": ["phase=2, x=2, y=3"],
        "text": [line.removeprefix("why not:    ") for line in SLIP_WHY_NOT]}


@pytest.mark.parametrize("engine", ["explicit", "symbolic"])
def test_pinned_explanation_speaks_of_the_formula(engine: str) -> None:
    """G F "goal"-style objectives: the formula as written, never priorities or [buchi]."""
    argv = [str(suite.PRISM / "hallway2.prism"), "--props", str(suite.PRISM / "hallway.props"),
            "--property", "sequencing", "--engine", engine]
    lines = _text(argv)
    formula = ('(!"inA" & !"inB" & !"inC" & !"inD") U ("inA" & ((!"inB" & !"inC" & !"inD") U '
               '("inB" & ((!"inA" & !"inC") U "inD"))))')
    assert f"why:        no finite-memory controller satisfies {formula} with probability 1" \
        in lines
    assert [line for line in lines if line.startswith("why not:")] == [
        "why not:    the initial belief {start=true, crashed=false, x=0, y=0, o=0} is losing",
        "why not:    after forward -> start=false, crashed=false, front=true, left=true, "
        "right=false, back=false, region=0, forward -> start=false, crashed=true, "
        "front=false, left=false, right=false, back=false, region=0: the belief is "
        "{start=false, crashed=true, x=0, y=0, o=0}, and no continuation from start=false, "
        f"crashed=true, x=0, y=0, o=0 satisfies {formula}"]
    assert not any("priority" in line or "[buchi]" in line for line in lines)


def _pomdp(rows: dict[str, tuple[int, str, dict[str, set[str]]]], actions: tuple[str, ...],
           initial: str) -> ExplicitPomdp:
    """An ExplicitPomdp from {state: (priority, observation, {action: successors})}."""
    names = tuple(rows)
    observations = tuple(dict.fromkeys(z for _, z, _ in rows.values()))
    return ExplicitPomdp(
        name="t", states=names, actions=actions, observations=observations,
        observation=tuple(observations.index(z) for _, z, _ in rows.values()),
        priority=tuple(p for p, _, _ in rows.values()), initial=names.index(initial),
        successors=tuple(tuple(frozenset(names.index(t) for t in succ[a]) for a in actions)
                         for _, _, succ in rows.values()))


def _loop(name: str) -> dict[str, set[str]]:
    return {"x": {name}, "y": {name}}


GUESS = _pomdp({
    "s0": (1, "z0", {"x": {"⊥"}, "y": {"a", "b"}}),      # x is disabled in s0
    "a": (1, "z1", {"x": {"goal"}, "y": {"trap"}}),
    "b": (1, "z1", {"x": {"trap"}, "y": {"goal"}}),
    "goal": (0, "z2", _loop("goal")),
    "trap": (1, "z3", _loop("trap")),
    "⊥": (1, "z4", _loop("⊥")),
}, ("x", "y"), "s0")


def test_sure_losses_and_the_sink_never_taken() -> None:
    assert {GUESS.states[s] for s in sure_losses(GUESS, sink=5)} == {"trap", "⊥"}
    explanation = explain_no(GUESS, 'F "goal"', sink=5)
    assert explanation == {
        "steps": [{"action": "y", "observation": "z1"}, {"action": "x", "observation": "z3"}],
        "belief": ["trap"], "lost_states": ["trap"],
        "text": ["the initial belief {s0} is losing",
                 'after y -> z1, x -> z3: the belief is {trap}, and no continuation from trap '
                 'satisfies F "goal"']}


def test_sure_losses_of_a_parity_objective() -> None:
    """u: a cycle of least priority 2 (wins); w: 3 (loses); r <-> t: least 1 (loses); v can
    go to u."""
    g = _pomdp({
        "v": (1, "z", {"x": {"u", "w"}, "y": {"r"}}),
        "u": (2, "z", _loop("u")),
        "w": (3, "z", _loop("w")),
        "r": (2, "z", {"x": {"t"}, "y": {"t"}}),
        "t": (1, "z", {"x": {"r"}, "y": {"r"}}),
    }, ("x", "y"), "v")
    assert {g.states[s] for s in sure_losses(g)} == {"w", "r", "t"}
    m = compile_explicit(g)
    assert {m.name_of(code) for code in m.enc.rows(symbolic_sure_losses(m), list(m.state))} \
        == {"w", "r", "t"}
    assert explain_no(g, "the objective")["text"] == [
        "the initial belief {v} is losing",
        "after x -> z: the belief is {u; w}, and no continuation from w satisfies the objective"]


def test_the_search_says_where_it_stopped() -> None:
    explanation = explain_no(GUESS, 'F "goal"', sink=5, max_beliefs=1)
    assert explanation == {"steps": [], "belief": ["s0"], "lost_states": [], "text": [
        "the initial belief {s0} is losing; none of the first 1 beliefs reachable by enabled "
        'actions holds a state from which every continuation misses F "goal" (the search '
        "stopped there)"]}


def test_bdd_explanation_beyond_the_bound() -> None:
    """Beyond --max-states (and 100,000 states) the BDD engine explains on BDDs: here the
    explicit explanation, with the size of the belief."""
    argv = [str(suite.PRISM / "unknown_grid4_slip.prism"), "--props",
            str(suite.PRISM / "unknown_grid.props"), "--engine", "symbolic"]
    _, listed, _ = suite.run_check(argv)
    _, bdd, _ = suite.run_check([*argv, "--max-states", "10"])
    assert bdd["explanation"] == dict(listed["explanation"], belief_states=1)
    assert [line for line in _text([*argv, "--max-states", "10"])
            if line.startswith("why not:")] == SLIP_WHY_NOT


def test_bdd_explanation_names_at_most_100_states() -> None:
    """A belief of 150 states: the first 100 named, and the size."""
    rows = {"s0": (1, "z0", {"x": {f"h{i:03}" for i in range(150)}})}
    rows.update({f"h{i:03}": (1 if i == 149 else 0, "z1", {"x": {f"h{i:03}"}})
                 for i in range(150)})
    g = _pomdp(rows, ("x",), "s0")
    listed = explain_no(g, "the objective")
    bdd = symbolic_explain(compile_explicit(g), "the objective")
    assert listed["steps"] == bdd["steps"] == [{"action": "x", "observation": "z1"}]
    assert listed["lost_states"] == bdd["lost_states"] == ["h149"]
    assert bdd["belief"] == [f"h{i:03}" for i in range(100)] and bdd["belief_states"] == 150
    assert bdd["text"][1] == (
        "after x -> z1: the belief is {" + "; ".join(f"h{i:03}" for i in range(100))
        + "; ... (150 states in all)}, and no continuation from h149 satisfies the objective")


@pytest.mark.parametrize(("describe", "words"), [
    ((("objective", 'Pmax=? [ F "goal" ] [reach]'),), 'F "goal"'),
    ((("objective", '"r": P>=1 [ !"bad"  U "goal" ] [reach_avoid]'),), '!"bad" U "goal"'),
    ((("property", '"rec": Pmax=? [ G F "goal" ]'), ("objective", 'LTL (G (F "goal"))')),
     'G F "goal"'),
    ((("objective", 'LTL (G (F "goal"))'),), '(G (F "goal"))'),
    ((("objective", "automaton gf.hoa"),), "the automaton gf.hoa"),
    ((("objective", "parity x=3 ? 2 : 1"),), "the parity objective of the priorities x=3 ? 2 : 1"),
    ((("objective", "reach s10 avoiding s3 [reach_avoid]"),), "reach s10 avoiding s3"),
    ((), "the parity objective of the file"),
])
def test_objective_words(describe: tuple, words: str) -> None:
    assert objective_words(describe) == words
