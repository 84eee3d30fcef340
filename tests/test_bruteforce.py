"""Tests of the brute-force oracle: the class facts of ALGORITHM.md section 9.1, exactly."""

from __future__ import annotations

from collections.abc import Iterable

import pytest

from tests.examples import EXAMPLES
from almostsure.explicit.bruteforce import (action_supports, belief_support_controllers, belief_supports,
                                 find_winning_controller, observation_memoryless_controllers,
                                 two_node_controllers)
from almostsure.explicit.check import check_controller
from almostsure.frontend.ir import Controller, ExplicitPomdp

AB, A, B = frozenset("ab"), frozenset("a"), frozenset("b")
ALL = 10**9                                          # a limit that never cuts


def pomdp(name: str) -> ExplicitPomdp:
    """The model of example ``name``."""
    return EXAMPLES[name].pomdp


def winners(name: str, controllers: Iterable[Controller]) -> list[Controller]:
    """The candidates that the checker accepts on example ``name``."""
    return [c for c in controllers if check_controller(pomdp(name), c).ok]


def acts_by_label(c: Controller) -> dict[str, frozenset[str]]:
    """act(m) keyed by the label of m."""
    return dict(zip(c.labels, c.actions))


def is_deterministic(c: Controller) -> bool:
    """Every node plays a single action."""
    return all(len(acts) == 1 for acts in c.actions)


# --- the families ---------------------------------------------------------------------------

def test_action_supports_largest_first() -> None:
    assert action_supports(pomdp("E3")) == [AB, A, B]
    assert action_supports(pomdp("E4")) == [A]


def test_observation_memoryless_family() -> None:
    cs = list(observation_memoryless_controllers(pomdp("E3")))
    assert len(cs) == 27                                 # 3 supports ^ 3 observations
    first = cs[0]
    assert first.labels == ("obs zi", "obs zo", "obs zg")
    assert first.initial == frozenset({0})
    assert first.actions == (AB, AB, AB)
    assert cs[1].actions == (AB, AB, A)                  # last node varies fastest
    assert first.update[(2, "b", "zo")] == frozenset({1})


def test_belief_supports_of_e3b() -> None:
    """Section 9.1: the reachable supports of E3b are {i}, {s1,s2}, {goal}."""
    supports, update = belief_supports(pomdp("E3b"))
    assert supports == [frozenset({0}), frozenset({1, 2}), frozenset({3})]
    assert update == {(0, "a", "zo"): {1}, (0, "b", "zo"): {1},
                      (1, "a", "zo"): {1}, (1, "a", "zg"): {2},
                      (1, "b", "zo"): {1}, (1, "b", "zg"): {2},
                      (2, "a", "zg"): {2}, (2, "b", "zg"): {2}}
    first = next(belief_support_controllers(pomdp("E3b"), 1))
    assert first.labels == ("{i}", "{s1,s2}", "{goal}")


def test_limits_are_respected() -> None:
    assert len(list(belief_support_controllers(pomdp("E7"), 100))) == 100
    assert len(list(belief_support_controllers(pomdp("E7"), ALL))) == 3 ** 8
    assert len(list(two_node_controllers(pomdp("E6"), 50))) == 50
    # 3^4 action supports x (2^8 - 1) non-empty flip sets over keys (bit, action, z')
    assert len(list(two_node_controllers(pomdp("E6"), ALL))) == 81 * 255


def test_enumeration_is_deterministic() -> None:
    assert list(two_node_controllers(pomdp("E6"), 200)) == \
        list(two_node_controllers(pomdp("E6"), 200))
    assert list(belief_support_controllers(pomdp("E1"), 200)) == \
        list(belief_support_controllers(pomdp("E1"), 200))


# --- class facts of section 9.1 -------------------------------------------------------------

def test_e1_memoryless_fails_belief_support_wins() -> None:
    assert winners("E1", observation_memoryless_controllers(pomdp("E1"))) == []
    found = find_winning_controller(pomdp("E1"))
    assert found is not None
    assert found.labels == ("{i}", "{u1}", "{u2}", "{m1}", "{m2}", "{goal}", "{sink}")
    assert (found.actions[3], found.actions[4]) == (A, B)


def test_e3_randomised_memoryless_wins_deterministic_fails() -> None:
    won = winners("E3", observation_memoryless_controllers(pomdp("E3")))
    assert len(won) == 9
    assert all(acts_by_label(c)["obs zo"] == AB for c in won)
    assert not any(is_deterministic(c) for c in won)


def test_e3_belief_support_deterministic_wins() -> None:
    """After a the belief at zo shrinks to {s2} (after b to {s1}): then play the other action."""
    won = [c for c in winners("E3", belief_support_controllers(pomdp("E3"), ALL))
           if is_deterministic(c)]
    choices = {(acts_by_label(c)["{s1,s2}"], acts_by_label(c)["{s2}"], acts_by_label(c)["{s1}"])
               for c in won}
    assert choices == {(A, B, A), (A, B, B), (B, A, A), (B, B, A)}
    assert len(won) == 16


def test_e3b_belief_support_needs_randomisation() -> None:
    candidates = list(belief_support_controllers(pomdp("E3b"), ALL))
    assert len(candidates) == 27
    won = winners("E3b", candidates)
    assert len(won) == 9
    assert all(acts_by_label(c)["{s1,s2}"] == AB for c in won)
    assert sum(is_deterministic(c) for c in candidates) == 8
    assert not any(is_deterministic(c) for c in won)


def test_e5_always_a_wins() -> None:
    won = winners("E5", observation_memoryless_controllers(pomdp("E5")))
    assert len(won) == 3
    assert all(acts_by_label(c)["obs zo"] == A for c in won)


def expected_e6_winner() -> Controller:
    """Node (bit, z) = 2·bit + z with z0 = 0, zu = 1; act (0, zu) = {a}, (1, zu) = {b}; the bit
    flips after a from bit 0 and after b from bit 1 when zu is seen."""
    flips = {(0, "a", 1), (1, "b", 1)}
    update = {(2 * b + z, a, name): frozenset({2 * (b ^ ((b, a, z2) in flips)) + z2})
              for b in (0, 1) for z in (0, 1) for a in "ab" for z2, name in enumerate(("z0", "zu"))}
    return Controller(("bit 0, obs z0", "bit 0, obs zu", "bit 1, obs z0", "bit 1, obs zu"),
                      frozenset({0}), (AB, A, AB, B), update)


def test_e6_needs_more_than_belief_support() -> None:
    e6 = pomdp("E6")
    assert winners("E6", observation_memoryless_controllers(e6)) == []
    assert len(list(belief_support_controllers(e6, ALL))) == 9
    assert winners("E6", belief_support_controllers(e6, ALL)) == []
    assert find_winning_controller(e6) == expected_e6_winner()


def test_e6_two_node_winner_is_candidate_969() -> None:
    """The cap is exact: the first two-node winner of E6 is the 969th candidate."""
    assert find_winning_controller(pomdp("E6"), limit=968) is None
    assert find_winning_controller(pomdp("E6"), limit=969) == expected_e6_winner()


def test_e7_memoryless_fails_belief_support_wins() -> None:
    assert winners("E7", observation_memoryless_controllers(pomdp("E7"))) == []
    found = find_winning_controller(pomdp("E7"))
    assert found is not None
    assert (acts_by_label(found)["{L}"], acts_by_label(found)["{R}"]) == (A, B)


def test_e9_uniform_memoryless_wins_deterministic_fails() -> None:
    won = winners("E9", observation_memoryless_controllers(pomdp("E9")))
    assert len(won) == 3
    assert all(acts_by_label(c)["obs zo"] == AB for c in won)


def test_e10_always_a_wins_always_b_fails() -> None:
    won = winners("E10", observation_memoryless_controllers(pomdp("E10")))
    assert len(won) == 18
    assert {acts_by_label(c)["obs zs"] for c in won} == {AB, A}


def test_e11b_belief_wins_memoryless_fails() -> None:
    assert winners("E11b", observation_memoryless_controllers(pomdp("E11b"))) == []
    found = find_winning_controller(pomdp("E11b"))
    assert found is not None
    assert found.labels[:5] == ("{s0}", "{pL}", "{pR}", "{L}", "{R}")
    assert (found.actions[3], found.actions[4]) == (A, B)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_brute_force_agrees_with_verdict(name: str) -> None:
    """Every YES example has a winner in the three families, and no NO example has one
    (E2, E4, E8, E11, E12: nothing wins)."""
    found = find_winning_controller(pomdp(name))
    assert (found is not None) == EXAMPLES[name].verdict
    if found is not None:
        assert check_controller(pomdp(name), found).ok
