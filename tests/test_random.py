"""Property-based tests on random small POMDPs (ALGORITHM.md 7.4 and 9.3).

Models: 3 to 6 states, 2 actions, 1 to 3 observation classes plus a unique initial
observation, successor sets of size 1 to 3, priorities from {1,2}, {1,2,3}, {0..4} or {0,1}
(the strategy ``pomdps`` of tests/differential.py, which tests/test_symbolic.py uses too).
"""

from __future__ import annotations

from dataclasses import replace

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.differential import fully_observable, pomdps
from almostsure.explicit.bruteforce import find_winning_controller
from almostsure.explicit.check import check_controller
from almostsure.frontend.priorities import normalise
from almostsure.explicit.solver import fast_path, solve
from almostsure.frontend.ir import ExplicitPomdp
from tests.mdp_oracle import mdp_parity_wins

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(pomdps())
def test_yes_controllers_pass_the_checker_and_brute_force_winners_imply_yes(g) -> None:
    solution = solve(g, method="general")
    if solution.verdict:
        result = check_controller(g, solution.controller)
        assert result.ok, result.explain()
    else:
        assert find_winning_controller(g, limit=500) is None


@SETTINGS
@given(pomdps(priority_sets=[(0, 1)]))
def test_fast_paths_agree_with_the_general_pipeline(g) -> None:
    general = solve(g, method="general").verdict
    kind = fast_path(g, normalise(g.priority))
    for method in (["reach", "buchi"] if kind == "reach" else ["buchi"] if kind else []):
        solution = solve(g, method=method)
        assert solution.verdict is general, method
        if solution.verdict:
            assert check_controller(g, solution.controller).ok


@SETTINGS
@given(pomdps())
def test_fully_observable_models_agree_with_the_mdp_algorithm(g) -> None:
    mdp = fully_observable(g)
    assert solve(mdp, method="general").verdict is mdp_parity_wins(mdp)


@SETTINGS
@given(pomdps())
def test_shifting_priorities_by_two_changes_nothing(g) -> None:
    shifted = replace(g, priority=tuple(p + 2 for p in g.priority))
    assert solve(shifted, method="general").verdict is solve(g, method="general").verdict


@SETTINGS
@given(pomdps(), st.randoms(use_true_random=False))
def test_renaming_and_reordering_changes_nothing(g, rng) -> None:
    order = list(range(g.num_states))
    rng.shuffle(order)                      # order[new] = old
    new_of = {old: new for new, old in enumerate(order)}
    obs_order = list(range(len(g.observations)))
    rng.shuffle(obs_order)
    obs_new = {old: new for new, old in enumerate(obs_order)}
    renamed = ExplicitPomdp(
        name="renamed", states=tuple(f"t{g.states[old]}" for old in order),
        actions=("b2", "a2"),               # actions swapped and renamed
        observations=tuple(f"y{g.observations[old]}" for old in obs_order),
        observation=tuple(obs_new[g.observation[old]] for old in order),
        priority=tuple(g.priority[old] for old in order),
        initial=new_of[g.initial],
        successors=tuple((frozenset(new_of[t] for t in g.successors[old][1]),
                          frozenset(new_of[t] for t in g.successors[old][0]))
                         for old in order))
    assert solve(renamed, method="general").verdict is solve(g, method="general").verdict


@SETTINGS
@given(pomdps(classes=(1, 2)), st.integers(1, 5))
def test_refining_observations_never_turns_yes_into_no(g, moved) -> None:
    moved %= g.num_states
    if moved == g.initial:
        return
    fresh = len(g.observations)
    refined = replace(g, observations=g.observations + ("fresh",),
                      observation=tuple(fresh if s == moved else z
                                        for s, z in enumerate(g.observation)))
    if solve(g, method="general").verdict:
        assert solve(refined, method="general").verdict


@SETTINGS
@given(pomdps())
def test_removing_actions_a_yes_controller_never_plays_keeps_yes(g) -> None:
    solution = solve(g, method="general")
    if not solution.verdict:
        return
    used = set().union(*solution.controller.actions)
    if len(used) == len(g.actions):
        return
    keep = [a for a, name in enumerate(g.actions) if name in used]
    restricted = replace(g, actions=tuple(g.actions[a] for a in keep),
                         successors=tuple(tuple(row[a] for a in keep) for row in g.successors))
    assert solve(restricted, method="general").verdict
