"""Replay every reproducer of this folder through all oracles (tests/differential.py).

Each ``*.txt`` here is a PPS model written by the differential harness when its oracles
disagreed, shrunk; its NAME says which oracles disagreed and where the case came from.  The
test fails until the disagreement is fixed; then the file stays as a regression test.
Storm runs on the reachability ones when stormpy is installed.
"""

from __future__ import annotations

from tests.differential import check_pomdp, read_reproducer, reproducers, storm_available


def test_every_reproducer_shows_no_disagreement() -> None:
    """One loop over the folder (which is empty while no disagreement was ever found)."""
    failures = []
    for path in reproducers():
        g = read_reproducer(path)
        result = check_pomdp(g, path.name, storm=storm_available(), folder=None)
        failures += [f"{path.name} ({g.name}): {d}" for d in result.disagreements]
    assert not failures, "\n".join(failures)
