"""Resource limits of the command line on both engines (issue 8): a model with 2^20 times
more states than its belief supports need is refused in bounded time by the explicit engine
(``--max-states``) while the symbolic engine builds and solves it; ``--max-nodes`` and
``--timeout`` stop the symbolic engine cleanly with a message naming the limit."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from almostsure.cli import main
from almostsure.frontend.limits import LimitReached, Limits

ROOT = Path(__file__).resolve().parents[1]
PROPS = ROOT / "models" / "prism" / "unknown_grid.props"


def _grid(folder: Path, *options: str) -> Path:
    path = folder / ("grid" + "".join(options).replace("-", "_") + ".prism")
    subprocess.run([sys.executable, str(ROOT / "models" / "generators" / "unknown_grid.py"),
                    *options, "-o", str(path)], check=True)
    return path


@pytest.fixture(scope="module")
def lamps_grid(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The 4 x 4 unknown-start grid with 20 hidden lamps: 22 * 2^20 + 2 states (with the
    objective's sink)."""
    return _grid(tmp_path_factory.mktemp("limits"), "4", "--lamps", "20")


def test_explicit_engine_refuses_a_huge_model_in_bounded_time(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = _grid(tmp_path, "4", "--lamps", "14")
    start = time.perf_counter()
    status = main(["check", str(model), "--props", str(PROPS), "--max-states", "10000",
                   "--quiet"])
    assert status == 3
    assert time.perf_counter() - start < 30
    assert capsys.readouterr().err.strip() == (
        "almostsure: stopped: limit of 10000 states (--max-states) reached by the model's "
        "reachable states (10001 found, 0 expanded) during parse; statistics so far: none")


def test_symbolic_engine_builds_and_solves_it(lamps_grid: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    status = main(["check", str(lamps_grid), "--props", str(PROPS), "--engine", "symbolic",
                   "--no-check", "--json", "--quiet"])
    result = json.loads(capsys.readouterr().out)
    assert status == 0 and result["verdict"] is True
    assert (result["states"], result["sink"], result["parity_states"], result["supports"],
            result["max_support"]) == (22 * 2**20 + 1, True, 22 * 2**20 + 2, 109, 14 * 2**20)
    assert result["layout"] == "sets"


def test_node_limit_stops_the_symbolic_engine(lamps_grid: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    status = main(["check", str(lamps_grid), "--props", str(PROPS), "--engine", "symbolic",
                   "--max-nodes", "500", "--no-check", "--quiet"])
    err = capsys.readouterr().err
    assert status == 3, err
    [line] = err.strip().splitlines()
    assert re.fullmatch(r"almostsure: stopped: limit of 500 BDD nodes reached .*during \w+; "
                        r"statistics so far: .*", line)


def test_timeout_stops_the_symbolic_engine(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    model = _grid(tmp_path, "24")
    start = time.perf_counter()
    status = main(["check", str(model), "--props", str(PROPS), "--engine", "symbolic",
                   "--layout", "sets", "--timeout", "2", "--quiet"])   # antichain: < 2 s
    assert status == 3 and time.perf_counter() - start < 20
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("almostsure: stopped: time limit of 2 s reached during ")


def test_node_limit_is_refused_for_the_explicit_engine(lamps_grid: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(lamps_grid), "--props", str(PROPS), "--max-nodes", "10",
                 "--engine", "explicit"]) == 2
    assert capsys.readouterr().err.strip() == (
        f"almostsure: error: {lamps_grid}: --max-nodes apply to --engine symbolic only")


def test_cudd_has_the_memory_limit_too() -> None:
    """One long CUDD operation runs without the watchdog's signal: CUDD's own limit stops it,
    and its failure to allocate becomes a limit stop."""
    import random

    from almostsure.frontend.limits import LimitReached
    from almostsure.symbolic.backend import counting_nodes, new_bdd

    rng = random.Random(1)
    with pytest.raises(LimitReached) as stop, counting_nodes(20):
        bdd = new_bdd(reordering=False)
        bdd.declare(*[f"x{i}" for i in range(60)], *[f"y{i}" for i in range(60)])
        conjunction = bdd.true
        for k in range(400):
            clause = bdd.false
            for _ in range(8):
                clause |= bdd.var(f"x{rng.randrange(60)}") & bdd.var(f"y{rng.randrange(60)}")
            conjunction &= clause | bdd.var(f"x{k % 60}")
    assert str(stop.value) == "memory limit of 20 MB reached (CUDD could not allocate)"


def test_a_lost_time_limit_signal_comes_again() -> None:
    """Python ignores an exception raised while it runs a finalizer: the limit's signal
    repeats every REPEAT_SECONDS until the block is left, so one lost stop is not the last."""
    from almostsure.frontend.limits import REPEAT_SECONDS
    stops = []
    began = time.perf_counter()
    with pytest.raises(LimitReached, match="time limit of 0.2 s reached"):
        with Limits(0.2, None):
            while True:
                try:
                    while True:
                        time.sleep(0.001)
                except LimitReached:
                    if stops:
                        raise
                    stops.append(time.perf_counter() - began)   # swallowed, as in a finalizer
    assert 0.15 < stops[0] < 0.5
    assert time.perf_counter() - began < 0.2 + REPEAT_SECONDS + 0.5
