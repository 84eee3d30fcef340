"""Tests of the independent controller checker (ALGORITHM.md section 7.3)."""

from __future__ import annotations

import random
from collections.abc import Iterable, Sequence

import pytest

from tests.examples import EXAMPLES
from almostsure.explicit.check import CheckResult, check_controller
from almostsure.frontend.ir import Controller, ExplicitPomdp

UpdateRow = tuple[int, str, str, Iterable[int]]


def controller(acts: Sequence[str], updates: Iterable[UpdateRow],
               initial: Iterable[int] = (0,)) -> Controller:
    """A controller written compactly: ``acts[m]`` lists the one-letter actions of node m, and
    the row (m, "ab", z, targets) sets upd(m, a, z) = targets for each letter a of "ab"."""
    update = {(m, a, z): frozenset(targets)
              for m, letters, z, targets in updates for a in letters}
    return Controller(labels=tuple(f"n{m}" for m in range(len(acts))),
                      initial=frozenset(initial),
                      actions=tuple(frozenset(letters) for letters in acts),
                      update=update)


def observation_memoryless(pomdp: ExplicitPomdp, acts: dict[str, str]) -> Controller:
    """The observation-memoryless controller playing acts[z] at observation z (node = index of
    z, upd(z, a, z') = {z'})."""
    obs = pomdp.observations
    rows = [(m, "".join(pomdp.actions), z, [j]) for m in range(len(obs))
            for j, z in enumerate(obs)]
    return controller([acts[z] for z in obs], rows, [pomdp.observation[pomdp.initial]])


def accepted(configurations: int, bottom_sccs: int) -> CheckResult:
    """The result expected for an accepted controller."""
    return CheckResult(True, f"controller accepted: {configurations} reachable configurations, "
                             f"{bottom_sccs} bottom SCCs, all with even minimum priority",
                       configurations, bottom_sccs)


E1 = EXAMPLES["E1"].pomdp
E2 = EXAMPLES["E2"].pomdp
E3 = EXAMPLES["E3"].pomdp
E3B = EXAMPLES["E3b"].pomdp
E6 = EXAMPLES["E6"].pomdp
E7 = EXAMPLES["E7"].pomdp
E10 = EXAMPLES["E10"].pomdp

# E3, observation-memoryless "always a": nodes 0 = zi, 1 = zo, 2 = zg.
E3_ALWAYS_A = [(0, "a", "zo", [1]), (1, "a", "zo", [1]), (1, "a", "zg", [2]),
               (2, "a", "zg", [2])]


# --- accepted controllers -------------------------------------------------------------------

def test_e1_belief_controller_is_accepted() -> None:
    """E1: remember zp / zq, then play a at m1 and b at m2."""
    c = controller(["ab", "ab", "ab", "a", "b", "a"], [
        (0, "ab", "zp", [1]), (0, "ab", "zq", [2]),
        (1, "ab", "zm", [3]), (2, "ab", "zm", [4]),
        (3, "a", "zg", [5]), (4, "b", "zg", [5]), (5, "a", "zg", [5])])
    assert check_controller(E1, c) == accepted(6, 1)


def test_e6_one_bit_alternation_is_accepted() -> None:
    """E6: node 0 plays a, node 1 plays b, the bit flips at every step; the single bottom SCC
    is {(X, 0), (Z, 1)}, all 8 pairs (s, bit) are reachable."""
    c = controller(["a", "b"], [(0, "a", "zu", [1]), (0, "a", "z0", [1]),
                                (1, "b", "zu", [0]), (1, "b", "z0", [0])])
    assert check_controller(E6, c) == accepted(8, 1)


def test_e7_play_a_once_then_exploit_is_accepted() -> None:
    """E7: probe with a; zg means world L (always a), zb world R (always b)."""
    c = controller(["a", "a", "a", "b"], [
        (0, "a", "zo", [1]), (1, "a", "zg", [2]), (1, "a", "zb", [3]),
        (2, "a", "zo", [2]), (2, "a", "zg", [2]), (3, "b", "zo", [3]), (3, "b", "zg", [3])])
    assert check_controller(E7, c) == accepted(8, 2)


def test_e3b_one_bit_alternation_is_accepted() -> None:
    """E3b: a deterministic controller with one bit alternating a, b wins (section 9.1)."""
    c = controller(["a", "b"], [(0, "a", "zo", [1]), (0, "a", "zg", [1]),
                                (1, "b", "zo", [0]), (1, "b", "zg", [0])])
    assert check_controller(E3B, c) == accepted(7, 1)


def test_e3_uniform_memoryless_is_accepted() -> None:
    c = observation_memoryless(E3, {"zi": "ab", "zo": "ab", "zg": "a"})
    assert check_controller(E3, c) == accepted(4, 1)


def test_unused_node_and_extra_updates_are_ignored() -> None:
    """Node 3 has no action but is never used; updates for observations of another model
    (z⊤ of the reduction) are never read."""
    c = controller(["ab", "ab", "a", ""], [
        (0, "ab", "zo", [1]), (1, "ab", "zo", [1]), (1, "ab", "zg", [2]), (2, "a", "zg", [2]),
        (0, "a", "z⊤", [0])])
    assert check_controller(E3, c) == accepted(4, 1)


# --- rejected controllers (Fact MC) ---------------------------------------------------------

def test_e3_always_a_is_rejected() -> None:
    result = check_controller(E3, controller(["a", "a", "a"], E3_ALWAYS_A))
    assert result == CheckResult(
        ok=False,
        message="controller rejected: a reachable bottom SCC has odd minimum priority 1 "
                "(size 1, entered at (s2, 1))",
        configurations=4, bottom_sccs=2, bad_scc=(("s2", 1),), path=(("i", 0), ("s2", 1)),
        bad_priority=1)


def test_e10_always_b_is_rejected() -> None:
    result = check_controller(E10, observation_memoryless(E10, {"zs": "b", "zx": "b", "zy": "b"}))
    assert result == CheckResult(
        ok=False,
        message="controller rejected: a reachable bottom SCC has odd minimum priority 1 "
                "(size 2, entered at (s, 0))",
        configurations=2, bottom_sccs=1, bad_scc=(("s", 0), ("y", 2)), path=(("s", 0),),
        bad_priority=1)
    assert result.explain() == "\n".join([
        result.message,
        "bad bottom SCC (minimum priority 1):",
        "  (s, 0)",
        "  (y, 2)",
        "path from an initial configuration to the bad bottom SCC:",
        "  (s, 0)"])


def test_e10_always_a_is_accepted() -> None:
    c = observation_memoryless(E10, {"zs": "a", "zx": "a", "zy": "a"})
    assert check_controller(E10, c) == accepted(2, 1)


def test_every_initial_node_is_checked() -> None:
    """E10 with initial nodes {0: always a, 1: always b}: node 1 loses."""
    c = controller(["a", "b"], [(0, "a", z, [0]) for z in ("zx", "zs")]
                   + [(1, "b", z, [1]) for z in ("zy", "zs")], initial=[0, 1])
    result = check_controller(E10, c)
    assert (result.ok, result.configurations, result.bottom_sccs) == (False, 4, 2)
    assert result.bad_scc == (("s", 1), ("y", 1))
    assert result.path == (("s", 1),)


def test_e2_uniform_is_rejected_with_path_through_m1() -> None:
    c = observation_memoryless(E2, {"zi": "ab", "zm": "ab", "zg": "ab", "zs": "ab"})
    result = check_controller(E2, c)
    assert result == CheckResult(
        ok=False,
        message="controller rejected: a reachable bottom SCC has odd minimum priority 1 "
                "(size 1, entered at (sink, 3))",
        configurations=5, bottom_sccs=2, bad_scc=(("sink", 3),),
        path=(("i", 0), ("m1", 1), ("sink", 3)), bad_priority=1)


@pytest.mark.parametrize("act_zm", ["a", "b", "ab"])
def test_e2_every_memoryless_choice_is_rejected(act_zm: str) -> None:
    c = observation_memoryless(E2, {"zi": "ab", "zm": act_zm, "zg": "a", "zs": "a"})
    result = check_controller(E2, c)
    assert not result.ok
    assert result.bad_scc == (("sink", 3),)
    assert result.bad_priority == 1


# --- ill-formed controllers -----------------------------------------------------------------

def rejected(message: str, configurations: int, path: tuple[tuple[str, int], ...]) -> CheckResult:
    """The result expected for an ill-formed controller."""
    return CheckResult(False, "controller rejected: " + message, configurations, 0, path=path)


def test_missing_update() -> None:
    c = controller(["a", "a", "a"], [row for row in E3_ALWAYS_A if row[2] != "zg"])
    assert check_controller(E3, c) == rejected(
        "upd(node 1, action a, observation zg) is undefined, needed when action a leads from "
        "state s1 to state goal", 3, (("i", 0), ("s1", 1)))


def test_missing_update_explain() -> None:
    c = controller(["a", "a", "a"], [row for row in E3_ALWAYS_A if row[2] != "zg"])
    assert check_controller(E3, c).explain() == "\n".join([
        "controller rejected: upd(node 1, action a, observation zg) is undefined, needed when "
        "action a leads from state s1 to state goal",
        "path from an initial configuration to the violation:",
        "  (i, 0)",
        "  (s1, 1)"])


def test_empty_update() -> None:
    c = controller(["a", "a", "a"], [(0, "a", "zo", [])] + E3_ALWAYS_A[1:])
    assert check_controller(E3, c) == rejected(
        "upd(node 0, action a, observation zo) is empty, needed when action a leads from "
        "state i to state s1", 1, (("i", 0),))


def test_update_to_a_bad_node_index() -> None:
    c = controller(["a", "a", "a"], [(0, "a", "zo", [1, 7])] + E3_ALWAYS_A[1:])
    assert check_controller(E3, c) == rejected(
        "upd(node 0, action a, observation zo) contains 7, which is not a node (the controller "
        "has 3 nodes), needed when action a leads from state i to state s1", 1, (("i", 0),))


def test_empty_action_set() -> None:
    c = controller(["a", "", "a"], E3_ALWAYS_A)
    assert check_controller(E3, c) == rejected("node 1 has no action", 3, (("i", 0), ("s1", 1)))


def test_unknown_action() -> None:
    c = controller(["a", "ax", "a"], E3_ALWAYS_A)
    assert check_controller(E3, c) == rejected(
        "node 1 plays action 'x', which the model does not have", 3, (("i", 0), ("s1", 1)))


def test_no_initial_node() -> None:
    c = controller(["a", "a", "a"], E3_ALWAYS_A, initial=[])
    assert check_controller(E3, c) == rejected("the set of initial nodes is empty", 0, ())


def test_bad_initial_node() -> None:
    c = controller(["a", "a", "a"], E3_ALWAYS_A, initial=[0, 3])
    assert check_controller(E3, c) == rejected(
        "the set of initial nodes contains 3, which is not a node (the controller has 3 nodes)",
        0, ())


# --- scale and an independent oracle --------------------------------------------------------

def chain(length: int, last_priority: int) -> ExplicitPomdp:
    """States s0 -> s1 -> ... -> s{length-1} (absorbing), one observation, priority 2 except at
    the end."""
    return ExplicitPomdp(
        name="chain", states=tuple(f"s{i}" for i in range(length)), actions=("a",),
        observations=("z",), observation=(0,) * length,
        priority=(2,) * (length - 1) + (last_priority,), initial=0,
        successors=tuple((frozenset({min(i + 1, length - 1)}),) for i in range(length)))


def test_long_chain_needs_no_recursion() -> None:
    """200000 configurations in a line: a recursive Tarjan would exceed the recursion limit."""
    n = 200_000
    result = check_controller(chain(n, 1), controller(["a"], [(0, "a", "z", [0])]))
    assert not result.ok
    assert (result.configurations, result.bottom_sccs) == (n, 1)
    assert result.bad_scc == ((f"s{n - 1}", 0),)
    assert result.path == tuple((f"s{i}", 0) for i in range(n))


def naive_verdict(pomdp: ExplicitPomdp, c: Controller) -> bool:
    """Fact MC by definition: v lies in a bottom SCC iff every configuration reachable from v
    reaches v back; then min p over Reach(v) must be even.  Quadratic, for small cases."""
    def post(v: tuple[int, int]) -> set[tuple[int, int]]:
        s, m = v
        return {(t, m2) for a in c.actions[m] for t in pomdp.successors[s][pomdp.actions.index(a)]
                for m2 in c.update[(m, a, pomdp.observations[pomdp.observation[t]])]}

    def reach(sources: Iterable[tuple[int, int]]) -> set[tuple[int, int]]:
        todo = list(sources)
        seen = set(todo)
        while todo:
            for w in post(todo.pop()) - seen:
                seen.add(w)
                todo.append(w)
        return seen

    for v in reach((pomdp.initial, m) for m in c.initial):
        forward = reach([v])
        if all(v in reach([w]) for w in forward):
            if min(pomdp.priority[s] for s, _ in forward) % 2:
                return False
    return True


def random_case(rng: random.Random) -> tuple[ExplicitPomdp, Controller]:
    """A random POMDP (3-6 states, 2 actions, priorities 0-4) and a random total controller
    (1-4 nodes, random action sets and update sets)."""
    n, nodes = rng.randint(3, 6), rng.randint(1, 4)
    num_obs = rng.randint(1, 3)
    pomdp = ExplicitPomdp(
        name="random", states=tuple(f"s{i}" for i in range(n)), actions=("a", "b"),
        observations=tuple(f"z{i}" for i in range(num_obs)),
        observation=tuple(rng.randrange(num_obs) for _ in range(n)),
        priority=tuple(rng.randint(0, 4) for _ in range(n)), initial=0,
        successors=tuple(tuple(frozenset(rng.sample(range(n), rng.randint(1, 3)))
                               for _ in "ab") for _ in range(n)))
    acts = tuple(frozenset(rng.choice(["a", "b", "ab"])) for _ in range(nodes))
    update = {(m, a, z): frozenset(rng.sample(range(nodes), rng.randint(1, min(2, nodes))))
              for m in range(nodes) for a in "ab" for z in pomdp.observations}
    initial = frozenset(rng.sample(range(nodes), rng.randint(1, nodes)))
    return pomdp, Controller(tuple(map(str, range(nodes))), initial, acts, update)


def test_agrees_with_naive_bottom_scc_definition() -> None:
    rng = random.Random(2024)
    verdicts = []
    for _ in range(300):
        pomdp, c = random_case(rng)
        result = check_controller(pomdp, c)
        assert result.ok == naive_verdict(pomdp, c)
        verdicts.append(result.ok)
    assert 50 < sum(verdicts) < 250          # both outcomes are exercised
