"""The differential harness in CI (issue 8): 500 random cases through every oracle.

Cases 0..499 of seed 0 (:func:`differential.random_case`), in chunks of 50; every 10th case is
a reachability objective and also goes to Storm (50 Storm cases).  A disagreement fails the
chunk, after its shrunk reproducer has been written to tests/regressions/ (replayed by
tests/regressions/test_regressions.py).  Measured on the shared 2-core machine (load
average near 3): 71 s wall, 44 s of processor time, for this file (experiments/results/
fuzz_summary.md has the rates per oracle).
The other tests check the harness itself: generators, shrinking and reproducer files.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from pathlib import Path

import pytest

from tests import differential
from tests.differential import (CaseResult, check_case, check_pomdp, is_fully_observable, pps_text,
                          random_case, read_reproducer, reachable_part, shrink, storm_available,
                          storm_case)
from almostsure.explicit.solver import solve
from almostsure.frontend.pps import parse_pps

SEED = 0
CASES = 500
CHUNK = 50
STORM_EVERY = 10


def _failure(result: CaseResult) -> str:
    return (f"{result.origin}: " + "; ".join(result.disagreements) +
            f"\nreproducer: {result.reproducer}")


@pytest.mark.parametrize("start", range(0, CASES, CHUNK))
def test_random_cases_agree_across_all_oracles(start: int) -> None:
    for index in range(start, start + CHUNK):
        result = check_case(SEED, index, storm_every=STORM_EVERY)
        assert not result.disagreements, _failure(result)
        if storm_case(index, STORM_EVERY) and storm_available():
            assert "storm" in result.oracles, result.origin


def test_cases_are_deterministic_and_varied() -> None:
    cases = [random_case(SEED, index) for index in range(200)]
    assert random_case(SEED, 17) == cases[17]
    assert random_case(SEED + 1, 17) != cases[17]
    kinds = Counter(case.origin.split(": ")[1].split()[0] for case in cases)
    assert set(kinds) == {"parity", "reach", "reach_avoid", "safety", "LTL"}, kinds
    sizes = [case.pomdp.num_states for case in cases]
    assert min(sizes) <= 3 and max(sizes) >= 20
    assert any(is_fully_observable(case.pomdp) for case in cases)
    assert any(len(case.pomdp.observations) == 1 for case in cases)
    assert any(5 in case.pomdp.priority for case in cases)
    assert {len(case.pomdp.actions) for case in cases} == {1, 2, 3}


def test_storm_cases_are_reachability_objectives() -> None:
    for index in range(0, CASES, STORM_EVERY):
        g = random_case(SEED, index, reach=True).pomdp
        assert differential.reach_target(g) is not None


def test_shrinking_reaches_a_small_model_that_keeps_the_property() -> None:
    def keeps(h) -> bool:  # a reachable state of priority >= 3 other than the initial one
        return any(h.priority[s] >= 3 for s in reachable_part(h) if s != h.initial)

    g = next(case.pomdp for index in range(100)
             if keeps((case := random_case(SEED, index)).pomdp) and case.pomdp.num_states > 6)
    small = shrink(g, keeps)
    assert keeps(small)
    assert small.num_states == 2 and len(small.actions) == 1
    assert sorted(small.priority)[1] == 3


def test_reproducer_files_read_back_as_the_same_model(tmp_path: Path) -> None:
    for index in range(20):
        g = random_case(SEED, index).pomdp
        text = pps_text(g, "verdict: a [b] # c")
        back = parse_pps(text)
        assert back.name == "verdict: a (b) % c"
        assert (back.priority, back.observation, back.successors, back.initial) == (
            g.priority, g.observation, g.successors, g.initial)
        assert len(back.actions) == len(g.actions)
        assert solve(back).verdict is solve(g).verdict


def test_a_planted_bug_is_found_shrunk_and_saved(tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """A symbolic engine that gets every model with a priority-3 state wrong."""
    real = differential.solve_symbolic

    def wrong(g, **options):
        solution = real(g, **options)
        if 3 in g.priority:
            solution = replace(solution, verdict=not solution.verdict, controller=None,
                               reason="planted")
        return solution

    monkeypatch.setattr(differential, "solve_symbolic", wrong)
    g = next(case.pomdp for index in range(100)
             if 3 in (case := random_case(SEED, index)).pomdp.priority
             and case.pomdp.num_states > 5)
    result = check_pomdp(g, "planted", storm=False, folder=tmp_path)
    assert any(d.startswith("verdict: explicit/general vs symbolic-") for d in result.disagreements)
    path = Path(result.reproducer)
    assert path.parent == tmp_path and path.name.startswith("verdict-")
    small = read_reproducer(path)
    assert small.num_states <= 2 and 3 in small.priority
    assert small.name.startswith("verdict: explicit/general vs symbolic-")
    assert "(shrunk from planted)" in small.name
