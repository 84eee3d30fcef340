"""The library API: the README's example runs as printed, and the command line is a thin
layer over it (the same request gives the same result object)."""

from __future__ import annotations

import contextlib
import io
import json
import os
from dataclasses import FrozenInstanceError
from pathlib import Path

import pytest

import almostsure
from almostsure.cli import main
from almostsure.frontend.errors import InputError
from almostsure.frontend.limits import LimitReached

ROOT = Path(__file__).resolve().parent.parent
GRID = ROOT / "models" / "prism" / "unknown_grid4.prism"
GRID_PROPS = ROOT / "models" / "prism" / "unknown_grid.props"
VOLATILE = ("time_s", "times_s", "peak_rss_mb")


def readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    start = text.index("## Library API\n\n```python\n") + len("## Library API\n\n```python\n")
    return text[start:text.index("```", start)]


def test_readme_example_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "models").symlink_to(ROOT / "models")
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(readme_example(), "README.md", "exec"), {})
    assert out.getvalue().splitlines() == [
        "True explicit reach",
        "24 10 True",
        "True",
        'False no finite-memory controller satisfies !"trap" U "goal" with probability 1',
        "{'action': 'place', 'observation': 'phase=1, at_goal=false, at_trap=false'} "
        "['phase=2, x=2, y=3']",
        "True",
        "True"]
    assert json.loads((tmp_path / "controller.json").read_text())["nodes"]
    assert (tmp_path / "controller.dot").read_text().startswith("digraph")


def test_cli_prints_the_api_result(capsys: pytest.CaptureFixture[str]) -> None:
    """``check --json`` prints ``Result.to_dict()`` of the same request."""
    assert main(["check", str(GRID), "--props", str(GRID_PROPS), "--property", "1",
                 "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    result = almostsure.check(str(GRID), props=str(GRID_PROPS), property="1").to_dict()
    for key in VOLATILE:
        printed.pop(key), result.pop(key)
    assert printed == result


def test_request_is_plain_and_frozen() -> None:
    request = almostsure.Request(file=str(GRID), prop=('Pmax=? [F "goal"]',))
    with pytest.raises(FrozenInstanceError):
        request.engine = "explicit"  # type: ignore[misc]
    assert almostsure.Request(file="m.prism", layout="sets").engine == "symbolic"
    with pytest.raises(InputError, match="--layout apply to --engine symbolic only"):
        almostsure.Request(file="m.prism", engine="explicit", layout="sets")
    with pytest.raises(ValueError, match="unknown engine 'bdd'"):
        almostsure.Request(file="m.prism", engine="bdd")


def test_same_request_solved_twice() -> None:
    """Every engine can solve the same request any number of times, with equal answers."""
    for engine in ("explicit", "symbolic", "auto"):
        request = almostsure.Request(file=str(GRID), props=str(GRID_PROPS), property="1",
                                     engine=engine)
        first, second = almostsure.solve(request), almostsure.solve(request)
        assert (first.verdict, first.stats["states"]) == (second.verdict,
                                                         second.stats["states"]) == (True, 24)


def test_user_mistake_is_an_input_error() -> None:
    with pytest.raises(InputError) as caught:
        almostsure.check(str(GRID), prop='Pmax=? [F "nowhere"]')
    assert str(caught.value) == ('<--prop>:1:11: unknown label "nowhere" (labels: "init", '
                                 '"goal", "trap", "at_goal", "at_trap", "deadlock")')


def test_limits_stop_the_api(tmp_path: Path) -> None:
    with pytest.raises(LimitReached, match="limit of 10 states"):
        almostsure.check(str(GRID), props=str(GRID_PROPS), property="1", engine="explicit",
                         max_states=10)


def test_progress_hears_every_phase() -> None:
    phases: list[str] = []
    almostsure.check(str(GRID), props=str(GRID_PROPS), property="1", engine="explicit",
                     progress=lambda phase, stats: phases.append(phase))
    assert phases[0] == "parse" and phases[-1] == "check"


def test_simulation_of_a_written_controller(tmp_path: Path) -> None:
    result = almostsure.check(str(GRID), props=str(GRID_PROPS), property="1")
    result.write(controller=str(tmp_path / "c.json"))
    run = almostsure.simulation(result.request, str(tmp_path / "c.json"))
    assert run.witnesses(runs=50, steps=200, seed=1) == 50      # the goal-directed controller
    assert os.listdir(tmp_path) == ["c.json"]


def test_one_symbolic_model_solved_in_every_layout() -> None:
    """A model on BDDs is solved again and again, in every layout, with the same answer
    (each run declares its layout groups on its own fork of the encoding)."""
    from almostsure.loading_symbolic import load_symbolic
    from almostsure.symbolic.solver import solve_pomdp
    m = load_symbolic(almostsure.Request(file=str(GRID), props=str(GRID_PROPS), property="1",
                                         engine="symbolic")).pomdp
    for layout in ("sets", "hybrid", "full", "antichain", "auto", "sets"):
        answers = [solve_pomdp(m, layout) for _ in range(2)]
        assert [(a.verdict, a.stats.get("supports")) for a in answers] == \
            [(True, None if layout == "antichain" else 109)] * 2


def test_model_given_as_a_string() -> None:
    """``text`` is the model; ``file`` names it (format by suffix, messages cite it)."""
    for engine in ("explicit", "symbolic"):
        result = almostsure.check("my_grid.prism", text=GRID.read_text(), engine=engine,
                                  props=str(GRID_PROPS), property="1")
        assert (result.verdict, result.stats["states"], result.name) == (True, 24, "my_grid")
    with pytest.raises(InputError) as caught:
        almostsure.check("typo.prism", text="pomdp\nmodule m\n  x : [0..2] init 0\nendmodule\n",
                         prop='Pmax=? [F x=2]')
    assert str(caught.value) == "typo.prism:4:1: expected ';' or an operator, found 'endmodule'"
    assert not Path("typo.prism").exists() and not Path("my_grid.prism").exists()
