"""Generated model families (``models/generators/unknown_grid.py``, ``rocksample.py``): the
committed files are what their generators make, and the explicit engine (``almostsure check
--json``, in this process) gives the pinned verdict and sizes.

* **Unknown-start grid** N x N (issue 5's scaling family): YES noise-free, NO with slips
  (the reasons are in the generator's docstring).  The model has N^2 + N + 4 states: the
  N^2 cells of the play phase, N after the first draw, the initial state and the two draws
  rejected at the goal and the trap (3 states with phase 0), and the losing sink the
  reach-avoid objective adds.  Noise-free, the belief supports are rectangles cut by the
  goal and the trap, so their number grows like N^4 (33, 109, 300, 679, ..., 2391 at N=8);
  with slips nothing ever leaves the support and there are 7.
* **RockSample[4,2] and [4,3], capacity 3 and 4**, the seed paper's instances: the reachable
  part of the authors' file ``pps-icra15/RockSample/RS4_k_c.txt`` *is* our model (same
  states, up to renaming, initial state, priorities, successor sets and observations), so
  the verdict is theirs (tests/test_table1.py pins it on their file).  The state counts
  differ from the paper's Table 1 (1025, 1281, 3137, 3921 = the authors' file sizes),
  because the authors' files list the whole cross product of the features (16 positions x
  rock bits x fuel levels, + the initial state), unreachable combinations included (a rock
  available but not good, no rock available, a full tank far from any rock...); a PRISM
  model has its reachable states only: 218, 295, 528 and 710.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests import test_case_studies as case_studies
from almostsure.frontend.state_expressions import state_priorities
from almostsure.explicit.prism_build import build_explicit
from almostsure.frontend.pps import read_pps
from almostsure.frontend.prism_parser import read_program
from almostsure.frontend.props import parse_ltl
from tests.test_table1 import VERDICTS as PPS_VERDICTS

ROOT = Path(__file__).resolve().parents[1]
PRISM = ROOT / "models" / "prism"
GENERATORS = ROOT / "models" / "generators"
GRID_PROPS = str(PRISM / "unknown_grid.props")
ROCK_PARITY = '(start | "penalty") ? 1 : 2'

COMMITTED = ["unknown_grid4.prism", "unknown_grid4_slip.prism", "rocksample4_2_3.prism",
             "rocksample4_2_4.prism", "rocksample4_3_3.prism", "rocksample4_3_4.prism"]


def _generate(tmp_path: Path, script: str, *args: str) -> Path:
    text = subprocess.run([sys.executable, str(GENERATORS / script), *args],
                          capture_output=True, text=True, check=True).stdout
    path = tmp_path / f"{Path(script).stem}_{'_'.join(args).replace(' ', '_')}.prism"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("file", COMMITTED)
def test_committed_file_is_what_its_generator_makes(file: str,
                                                    request: pytest.FixtureRequest) -> None:
    case_studies.test_prism_file_is_what_its_generator_makes(file, request)


# ---- unknown-start grid -------------------------------------------------------------------

# (generator arguments) -> (verdict, states, belief supports)
GRID = {
    ("3",): (True, 16, 33),
    ("4",): (True, 24, 109),
    ("5",): (True, 34, 300),
    ("6",): (True, 46, 679),
    ("8",): (True, 76, 2391),
    ("3", "--slip", "0.1"): (False, 16, 7),
    ("4", "--slip", "0.1"): (False, 24, 7),
    ("6", "--slip", "0.1"): (False, 46, 7),
    # one obstacle: supports are no longer rectangles (10868 instead of 300)
    ("5", "--obstacles", "2,1"): (True, 34, 10868),
}
GRID_SLOW = {
    ("10",): (True, 114, 6205),
    ("12",): (True, 160, 13369),
}


def _grid_case(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: tuple[str, ...],
               expected: tuple[bool, int, int]) -> None:
    path = _generate(tmp_path, "unknown_grid.py", *args)
    result = case_studies._check_json(capsys, str(path), "--props", GRID_PROPS,
                                      "--engine", "explicit")
    n = int(args[0])
    # the model as Storm builds it; the losing sink of disabled actions is one more
    assert (result["states"], result["sink"]) == (n * n + n + 3, True)
    assert result["parity_states"] == n * n + n + 4
    assert (result["verdict"], result["parity_states"], result["supports"]) == expected
    assert result["controller_checked"] is (True if expected[0] else None)


@pytest.mark.parametrize("args", GRID, ids=[" ".join(a) for a in GRID])
def test_unknown_grid(args: tuple[str, ...], tmp_path: Path,
                      capsys: pytest.CaptureFixture[str]) -> None:
    _grid_case(tmp_path, capsys, args, GRID[args])


@pytest.mark.slow
@pytest.mark.parametrize("args", GRID_SLOW, ids=[" ".join(a) for a in GRID_SLOW])
def test_unknown_grid_larger(args: tuple[str, ...], tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    _grid_case(tmp_path, capsys, args, GRID_SLOW[args])


def test_unknown_grid_start_is_uniform_over_the_free_cells(tmp_path: Path) -> None:
    """The two draws (x, then y) and the rejection make the start cell exactly uniform over
    the free cells other than the goal and the trap: after one round of draws every such cell
    has the same probability, and the rest of the mass goes back to phase 0 (a retry)."""
    path = _generate(tmp_path, "unknown_grid.py", "4", "--obstacles", "1,1")
    model = build_explicit(read_program(path)).model
    place = model.actions.index("place")
    dist = {model.initial: 1.0}
    for _ in range(2):
        after: dict[int, float] = {}
        for s, p in dist.items():
            for t, q in model.transitions[s][place]:
                after[t] = after.get(t, 0.0) + p * float(q)
        dist = after
    value = lambda s: dict(zip(model.variables, model.valuations[s]))  # noqa: E731
    placed = {(value(s)["x"], value(s)["y"]): p for s, p in dist.items()
              if value(s)["phase"] == 2}
    retry = sum(p for s, p in dist.items() if value(s)["phase"] == 0)
    assert set(placed) == {(x, y) for x in range(4) for y in range(4)} - {(1, 1), (2, 3), (3, 3)}
    assert all(p == pytest.approx(1 / 16) for p in placed.values())
    assert retry == pytest.approx(3 / 16)


# ---- RockSample ---------------------------------------------------------------------------

# (n, k, c, extra generator arguments) -> (our states, the paper's |S| = the authors' file)
ROCKSAMPLE = {
    (4, 2, 3): ((), 218, 1025),
    (4, 2, 4): ((), 295, 1281),
    (4, 3, 3): (("--max-good", "2"), 528, 3137),
    (4, 3, 4): (("--max-good", "2"), 710, 3921),
}
ROCK_ACTIONS = {"north": "N", "east": "E", "south": "S", "west": "W"}


def _rock_name(model, s: int, k: int) -> str:
    """The authors' name of our state s: x, y, the good bits, the available bits, fuel."""
    v = dict(zip(model.variables, model.valuations[s]))
    if v["start"]:
        return "S"
    bits = "".join(str(int(v[f"g{i}"])) for i in range(k))
    bits += "".join(str(int(v[f"a{i}"])) for i in range(k))
    return f"{v['x']}{v['y']}{bits}{v['f']}"


@pytest.mark.parametrize("nkc", ROCKSAMPLE, ids=[f"RS{n}_{k}_{c}" for n, k, c in ROCKSAMPLE])
def test_rocksample_is_the_reachable_part_of_the_authors_file(nkc: tuple[int, int, int],
                                                              external_models: Path) -> None:
    n, k, c = nkc
    _, states, paper = ROCKSAMPLE[nkc]
    model = build_explicit(read_program(PRISM / f"rocksample{n}_{k}_{c}.prism")).model
    priority = state_priorities(model, parse_ltl(ROCK_PARITY, "--parity").expr)
    names = [_rock_name(model, s, k) for s in range(model.num_states)]
    ours = {names[s]: (priority[s], model.observation[s],
                       {ROCK_ACTIONS[a]: frozenset(names[t] for t, _ in dist)
                        for a, dist in zip(model.actions, model.transitions[s])})
            for s in range(model.num_states)}
    assert len(ours) == model.num_states == states
    theirs = read_pps(external_models / "pps-icra15" / "RockSample" / f"RS{n}_{k}_{c}.txt")
    assert theirs.num_states == paper
    reachable, todo = {theirs.initial}, [theirs.initial]
    while todo:
        for succ in theirs.successors[todo.pop()]:
            todo.extend(succ - reachable)
            reachable |= succ
    assert len(reachable) == states
    observation: dict[int, set[int]] = {}
    for s in reachable:
        priority_, obs, row = ours[theirs.states[s]]
        assert priority_ == theirs.priority[s], theirs.states[s]
        observation.setdefault(obs, set()).add(theirs.observation[s])
        succ = {a: frozenset(theirs.states[t] for t in theirs.successors[s][i])
                for i, a in enumerate(theirs.actions)}
        assert succ == row, theirs.states[s]
    assert all(len(v) == 1 for v in observation.values())
    assert len({next(iter(v)) for v in observation.values()}) == len(observation) == 4
    assert names[model.initial] == theirs.states[theirs.initial] == "S"


@pytest.mark.parametrize("nkc", ROCKSAMPLE, ids=[f"RS{n}_{k}_{c}" for n, k, c in ROCKSAMPLE])
def test_rocksample_verdict_is_the_authors(nkc: tuple[int, int, int],
                                           capsys: pytest.CaptureFixture[str]) -> None:
    n, k, c = nkc
    _, states, _ = ROCKSAMPLE[nkc]
    verdict = PPS_VERDICTS[f"RockSample/RS{n}_{k}_{c}.txt"]
    result = case_studies._check_json(capsys, str(PRISM / f"rocksample{n}_{k}_{c}.prism"),
                                      "--parity", ROCK_PARITY)
    # priorities {1, 2}: the reduction keeps the states, as in the paper's Table 1
    assert (result["parity_states"], result["reduced_states"]) == (states, states)
    assert result["verdict"] is verdict
    assert result["controller_checked"] is (True if verdict else None)


def test_rocksample_ltl_property_is_the_parity_objective(
        capsys: pytest.CaptureFixture[str]) -> None:
    """``rocksample.props`` (F G !"penalty") gives the verdict of the paper's priorities."""
    for nkc, verdict in (((4, 2, 3), False), ((4, 2, 4), True)):
        n, k, c = nkc
        result = case_studies._check_json(capsys, str(PRISM / f"rocksample{n}_{k}_{c}.prism"),
                                          "--props", str(PRISM / "rocksample.props"))
        assert result["verdict"] is verdict
        assert result["parity_states"] == ROCKSAMPLE[nkc][1]


# Beyond the paper: RockSample[5,2] (rocks at 3,2 and 4,2 by the seeded placement, start
# 0,2): NO with capacity 1, YES with capacity 2.
# capacity -> (verdict, states)
ROCK_OTHER = {1: (False, 152), 2: (True, 208)}


@pytest.mark.parametrize("c", ROCK_OTHER)
def test_rocksample_other_sizes(c: int, tmp_path: Path,
                                capsys: pytest.CaptureFixture[str]) -> None:
    path = _generate(tmp_path, "rocksample.py", "5", "2", str(c))
    assert "rocks at (x,y) =\n// 3,2 4,2, start cell 0,2" in path.read_text(encoding="utf-8")
    result = case_studies._check_json(capsys, str(path), "--parity", ROCK_PARITY)
    assert (result["verdict"], result["parity_states"]) == ROCK_OTHER[c]
    assert result["controller_checked"] is (True if ROCK_OTHER[c][0] else None)


def _check_json(model: Path, *options: str) -> dict:
    """``almostsure check MODEL --props unknown_grid.props OPTIONS --json`` in this process."""
    import contextlib
    import io
    import json

    from almostsure.cli import main
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(["check", str(model), "--props", str(PRISM / "unknown_grid.props"),
                       "--json", "--quiet", *options])
    assert status in (0, 1)
    return json.loads(out.getvalue())


@pytest.mark.parametrize("lamps", [0, 1, 3])
def test_hidden_lamps_multiply_the_supports_not_their_number(tmp_path: Path, lamps: int) -> None:
    """Each hidden lamp doubles every belief support and the states, and leaves the number of
    supports and the verdict; both engines agree and the symbolic controller is checked."""
    model = _generate(tmp_path, "unknown_grid.py", "4", "--lamps", str(lamps))
    explicit = _check_json(model)
    symbolic = _check_json(model, "--engine", "symbolic")
    assert symbolic["layout"] == "sets"
    for key in ("verdict", "states", "sink", "parity_states", "supports", "max_support",
                "product_states", "controller_nodes"):
        assert symbolic[key] == explicit[key], key
    assert (explicit["verdict"], explicit["supports"]) == (True, 109)
    assert explicit["max_support"] == 14 * 2 ** lamps
    assert symbolic["controller_checked"] is True
