"""The explicit engine on the hand-checked examples of ALGORITHM.md section 9.1, and its stages."""

from __future__ import annotations

import pytest

from tests.examples import EXAMPLES, pomdp_from_table
from almostsure.explicit.check import check_controller
from almostsure.explicit.cobuchi import INFINITE_LEVEL, parity_to_cobuchi
from almostsure.frontend.priorities import PriorityClass, classify, normalise, reduced_size
from almostsure.explicit.masks import bits
from almostsure.frontend.methods import NotApplicable
from almostsure.explicit.solver import fast_path, solve


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_example_verdict_size_and_controller(name: str) -> None:
    example = EXAMPLES[name]
    solution = solve(example.pomdp, method="general")
    assert solution.verdict is example.verdict
    assert solution.stats["reduced_states"] == example.reduced_states
    if example.verdict:
        result = check_controller(example.pomdp, solution.controller)
        assert result.ok, result.explain()
    else:
        assert solution.controller is None


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_fast_paths_agree_with_the_general_pipeline(name: str) -> None:
    example = EXAMPLES[name]
    general = solve(example.pomdp, method="general")
    kind = fast_path(example.pomdp, normalise(example.pomdp.priority))
    methods = {"reach": ["reach", "buchi"], "buchi": ["buchi"], None: []}[kind]
    for method in methods + ["auto"]:
        solution = solve(example.pomdp, method=method)
        assert solution.verdict is general.verdict, method
        if solution.verdict:
            assert check_controller(example.pomdp, solution.controller).ok


def test_which_fast_path_applies() -> None:
    assert solve(EXAMPLES["E1"].pomdp).method == "reach"   # goal absorbing
    assert solve(EXAMPLES["E9"].pomdp).method == "buchi"   # {2,3} -> {0,1}, g not closed
    assert solve(EXAMPLES["E7"].pomdp).method == "general"
    assert solve(EXAMPLES["E5"].pomdp).method == "general"


def test_fast_path_refused_where_it_does_not_apply() -> None:
    with pytest.raises(NotApplicable, match=r"^reach fast path does not apply to priorities "
                                            r"\[1, 2\]$"):
        solve(EXAMPLES["E5"].pomdp, method="reach")
    with pytest.raises(NotApplicable, match=r"^reach fast path does not apply to priorities "
                                            r"\[0, 1\] \(the priority-0 set is not closed\)$"):
        solve(EXAMPLES["E9"].pomdp, method="reach")
    with pytest.raises(ValueError, match="unknown method 'fast'"):
        solve(EXAMPLES["E5"].pomdp, method="fast")


def test_normalisation_and_classes() -> None:
    assert normalise((2, 3, 4)) == (0, 1, 2)
    assert normalise((3, 5)) == (1, 3)
    assert classify((0, 2)) is PriorityClass.ALL_EVEN
    assert classify((1, 3)) is PriorityClass.ALL_ODD
    assert classify((1, 2)) is PriorityClass.COBUCHI
    assert classify((0, 1)) is PriorityClass.PARITY
    assert classify((1, 2, 3)) is PriorityClass.PARITY


def test_reduced_size_counts_as_the_seed() -> None:
    assert reduced_size((1, 2, 2)) == 3            # coBuchi: no reduction
    assert reduced_size((1, 1, 1)) == 3            # {1} lies in {1, 2}
    assert reduced_size((0, 1, 1)) == 4            # Buchi: n + 1 (TOP)
    assert reduced_size((1, 3, 3)) == 7            # {1, 3}: 2n + 1
    assert reduced_size((0, 1, 2, 3, 4)) == 16     # d = 2: 3n + 1


def test_reduction_of_e10_builds_levels_and_top() -> None:
    g = EXAMPLES["E10"].pomdp
    h = parity_to_cobuchi(g, normalise(g.priority))
    names = h.pomdp.names
    assert set(names) == {"s", "x", "y", "s@2", "x@2", "y@2", "⊤"}
    assert {names[q] for q in bits(h.good)} == {"⊤", "y@2"}
    assert h.origin[0] == (g.states.index("s"), INFINITE_LEVEL)
    top = names.index("⊤")
    assert h.pomdp.obs[top] == len(g.observations)      # TOP has its own observation
    assert all(h.pomdp.succ[top][a] == 1 << top for a in range(2))
    x = names.index("x")                                 # priority 0: coin to TOP or stay
    s = names.index("s")
    assert {names[q] for q in bits(h.pomdp.succ[s][0])} == {"x", "⊤"}
    assert {names[q] for q in bits(h.pomdp.succ[s][1])} == {"y", "y@2"}
    assert {names[q] for q in bits(h.pomdp.succ[x][0])} == {"s"}


def test_e5_needs_the_recurrence_guess() -> None:
    solution = solve(EXAMPLES["E5"].pomdp, method="general")
    nodes = dict(zip(solution.controller.labels, solution.controller.actions))
    assert nodes["Y={g, b} R={g}"] == {"a"}


def test_e6_controller_is_the_one_of_the_specification() -> None:
    solution = solve(EXAMPLES["E6"].pomdp, method="general")
    c = solution.controller
    nodes = dict(zip(c.labels, c.actions))
    assert nodes == {"Y={s0} R={}": {"a", "b"}, "Y={X, Y, Z} R={X}": {"a"},
                     "Y={X, Y, Z} R={Z}": {"b"}, "Y={X, Y, Z} R={}": {"a", "b"}}
    ids = {label: m for m, label in enumerate(c.labels)}
    x, z = ids["Y={X, Y, Z} R={X}"], ids["Y={X, Y, Z} R={Z}"]
    assert c.update[(x, "a", "zu")] == {z}
    assert c.update[(z, "b", "zu")] == {x}


def test_trivial_objectives() -> None:
    rows = [("s", "z", 2, "t", "s"), ("t", "z", 4, "s", "t")]
    even = pomdp_from_table("even", rows, ("a", "b"))
    solution = solve(even)
    assert (solution.verdict, solution.method) == (True, "trivial")
    assert solution.reason == "all priorities even: every play wins"
    assert check_controller(even, solution.controller).ok
    odd = pomdp_from_table("odd", [(r[0], r[1], r[2] + 1, *r[3:]) for r in rows], ("a", "b"))
    solution = solve(odd)
    assert (solution.verdict, solution.controller) == (False, None)
    assert solution.reason == "all priorities odd: every play loses"
    assert solution.stats["supports"] == 2 and solution.stats["product_states"] == 0


def test_e4_support_mdp_pitfall_is_avoided() -> None:
    # The support {t, t2} loops on itself and can reach the goal, yet P(goal) = 1/2.
    for method in ("general", "reach", "buchi"):
        assert solve(EXAMPLES["E4"].pomdp, method=method).verdict is False
