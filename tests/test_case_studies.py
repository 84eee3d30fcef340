"""The seed paper's case studies in the PRISM language (``models/prism/``), tied to the
authors' own PPS files: Maze A/B/C and Hallway 1/2 with the five LTL objectives (against the
product files ``pps-icra15/Maze*/maze*Aut*.txt``, ``Hallway*/hallway*Aut*.txt``), and Space
Shuttle (small), Cheese Maze (11 and 23 cells, easy/medium/hard) and Grid (4x4 to 8x8) with
``--parity`` priorities (against the model files, which carry priorities).

* The ``.prism`` files are what their generators (``models/generators/``) make from the
  authors' ASCII maps today.
* **Same model as the authors'.**  The authors' file for an objective is the product of their
  POMDP with a deterministic, state-based parity automaton (2, 5, 8, 4 and 5 states, as the
  paper's appendix says), built *lagged*: a state is (s, q) with q the automaton state after
  reading the labels of the states *before* s, and (s, q) -a-> (s', delta(q, L(s))).  Built
  that way from our PRISM model and the automata of ``PAPER_AUTOMATA``, the product is the
  authors' file exactly, up to renaming: the same states (so the paper's Table 1 count), the
  same initial state, priorities, successor sets and observation partition.
* **Same verdict.**  ``almostsure check`` on our model with the property of ``maze.props`` /
  ``hallway.props`` gives the verdict it gives on the authors' file, and every YES controller
  passed the independent checker.
* **Our product size** (the ``states`` of ``--json``) is pinned in ``OUR_STATES``; it is not
  the paper's, for two reasons.  (1) Our product reads the label of the state it *enters*
  (states (s, q, p) with (q, p) = delta(q_prev, L(s)), explicit/ltl_product.py), the authors'
  reads it one step later, so they have extra copies of the cells where the automaton is
  about to move (for liveness: each D cell entered before D was seen).  (2) Our automata are
  transition-based and minimal: recurrence and recurrence-and-avoidance need 2 states
  (``automaton_states``), the authors' state-based ones 4 and 5.  Liveness ``F "inD"`` is
  moreover solved as reachability on the model itself (no product: ``states`` is the model's).
* **Shuttle, Cheese, Grid** (``DIRECT``) have no automaton: our model with its ``--parity``
  expression is the authors' file up to renaming, and both the state count and the count
  after the reduction are the paper's.
"""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from almostsure.frontend.state_expressions import state_priorities
from almostsure.explicit.prism_build import build_explicit
from almostsure.cli import main
from almostsure.frontend.pps import read_pps
from almostsure.frontend.prism_parser import read_program
from almostsure.frontend.props import parse_ltl
from tests.test_table1 import VERDICTS as PPS_VERDICTS

ROOT = Path(__file__).resolve().parents[1]
PRISM = ROOT / "models" / "prism"

OBJECTIVES = ("liveness", "sequencing", "coverage", "recurrence", "recurrence_avoid")

# model -> (properties file, the authors' product file of objective k = 1..5)
MODELS = {
    "mazeA": ("maze.props", lambda k: f"Maze1/maze1{'aut' if k == 1 else 'Aut'}{k}.txt"),
    "mazeB": ("maze.props", lambda k: f"Maze2/maze2Aut{k}.txt"),
    "mazeC": ("maze.props", lambda k: f"Maze3/maze3Aut{k}.txt"),
    "hallway": ("hallway.props", lambda k: f"Hallway/hallwayAut{k}.txt"),
    "hallway2": ("hallway.props", lambda k: f"Hallway2/hallway2Aut{k}.txt"),
}

# The paper's Table 1 (|S|), which is also the size of each authors' file.
PAPER_STATES = {
    "mazeA": (169, 371, 573, 267, 263),
    "mazeB": (154, 380, 641, 254, 258),
    "mazeC": (110, 267, 439, 200, 116),
    "hallway": (120, 276, 453, 185, 180),
    "hallway2": (184, 436, 709, 281, 276),
}

# Our product sizes (``states`` of --json), pinned; why they differ: the module docstring.
# Liveness is the model itself (85 = 84 cells + the initial state; Hallway: 15 or 23 cells x 4
# orientations + initial + crash state).
OUR_STATES = {
    "mazeA": (85, 353, 565, 169, 137),
    "mazeB": (81, 366, 633, 161, 148),
    "mazeC": (57, 264, 423, 113, 59),
    "hallway": (62, 272, 450, 117, 109),
    "hallway2": (94, 432, 706, 181, 173),
}

# Verdicts on the authors' files (tests/test_table1.py pins the same); ours must agree.
VERDICTS = {
    "mazeA": (True, True, True, True, True),
    "mazeB": (True, True, True, True, True),
    "mazeC": (True, True, True, True, False),   # D lies behind the B and C doors
    "hallway": (True, True, True, True, True),
    "hallway2": (True, False, True, True, True),
}

# The authors' state-based automata, read off their product files: (priorities, for each
# state q the letters on which it moves and where to; on the other letters it stays).  A letter
# is the region of the state ("A"-"D") or "-".  Entries marked "unseen" never occur in any of
# the 25 files and are completed in the obvious way.
PAPER_AUTOMATA = {
    "liveness": ((1, 0), ({"D": 1}, {})),
    # 0 wait for A, 1 wait for B, 2 wait for D, 3 done, 4 failed
    "sequencing": ((1, 1, 1, 0, 1), (
        {"A": 1, "B": 4, "C": 4, "D": 4}, {"B": 2, "C": 4, "D": 4}, {"D": 3, "A": 4, "C": 4},
        {}, {})),
    # the regions seen so far: 0 {}, 1 A, 2 B, 3 C, 4 BC, 5 AC, 6 AB, 7 ABC
    "coverage": ((1, 1, 1, 1, 1, 1, 1, 0), (
        {"A": 1, "B": 2, "C": 3}, {"B": 6, "C": 5}, {"A": 6, "C": 4}, {"A": 5, "B": 4},
        {"A": 7}, {"B": 7}, {"C": 7}, {})),
    # 0 none, 1 A, 2 C, 3 both (good), then start over whatever the letter
    "recurrence": ((1, 1, 1, 0), (
        {"A": 1, "C": 2}, {"C": 3}, {"A": 3}, {"-": 0, "A": 0, "B": 0, "C": 0, "D": 0})),
    # 0 none, 1 A, 2 D, 3 B or C (bad), 4 A and D (good); after 3 and 4 start over
    "recurrence_avoid": ((3, 3, 3, 1, 2), (
        {"A": 1, "D": 2, "B": 3, "C": 3}, {"D": 4, "B": 3, "C": 3}, {"A": 4, "B": 3, "C": 3},
        {"-": 0, "D": 2, "A": 1},                      # A: unseen
        {"-": 0, "A": 0, "D": 0, "B": 3, "C": 3})),    # B, C: unseen
}

ACTIONS = {"north": "N", "east": "E", "south": "S", "west": "W",
           "forward": "F", "left": "L", "right": "R"}
PAIRS = [(m, k) for m in MODELS for k in range(1, 6)]
PAIR_IDS = [f"{m}-{OBJECTIVES[k - 1]}" for m, k in PAIRS]


@pytest.fixture(scope="module")
def models() -> dict:
    """Each PRISM model, built once."""
    return {name: build_explicit(read_program(PRISM / f"{name}.prism")).model for name in MODELS}


def _authors_name(model, s: int) -> str:
    """The authors' name of our state s (``5x2`` in the mazes, ``s1x4xN`` in the hallways)."""
    v = dict(zip(model.variables, model.valuations[s]))
    if v["start"]:
        return "S"
    if v.get("crashed"):
        return "T"
    if "o" in v:
        return f"s{v['y']}x{v['x']}x{'NESW'[v['o']]}"
    return f"{v['x']}x{v['y']}"


def _lagged_product(model, objective: str):
    """The authors' product of ``model`` with PAPER_AUTOMATA[objective]: name -> (priority,
    observation of model, {action: successor names}), and the initial state's name."""
    priorities, moves = PAPER_AUTOMATA[objective]
    region = {}
    for r in "ABCD":
        for s in model.labels[f"in{r}"]:
            assert s not in region, "the regions overlap"
            region[s] = r
    names = [_authors_name(model, s) for s in range(model.num_states)]
    product = {}
    todo = [(model.initial, 0)]
    while todo:
        s, q = todo.pop()
        name = f"{names[s]}x{q}"
        if name in product:
            continue
        q2 = moves[q].get(region.get(s, "-"), q)
        row = {}
        for a, dist in zip(model.actions, model.transitions[s]):
            row[ACTIONS[a]] = frozenset(f"{names[t]}x{q2}" for t, _ in dist)
            todo.extend((t, q2) for t, _ in dist)
        product[name] = (priorities[q], model.observation[s], row)
    return product, f"{names[model.initial]}x0"


def _same_pomdp(ours: dict, initial: str, theirs) -> None:
    """``ours`` (name -> (priority, observation, {action: successor names})) is the PPS model
    ``theirs``: same states, initial state, priorities, successor sets, and observations up
    to a renaming."""
    assert set(ours) == set(theirs.states)
    assert theirs.states[theirs.initial] == initial
    observation: dict = {}   # ours -> theirs; must be a bijection on the observations used
    for s, state in enumerate(theirs.states):
        priority, obs, row = ours[state]
        assert priority == theirs.priority[s], state
        observation.setdefault(obs, set()).add(theirs.observation[s])
        succ = {a: frozenset(theirs.states[t] for t in theirs.successors[s][i])
                for i, a in enumerate(theirs.actions)}
        assert succ == row, state
    assert all(len(v) == 1 for v in observation.values())
    assert len({next(iter(v)) for v in observation.values()}) == len(observation)


# Models whose PPS file is the model itself (priorities in the file): name ->
# (PRISM file, constants, --parity, PPS file, paper |S|, paper |S| after the reduction,
# verdict of the authors' file as tests/test_table1.py pins it).
SHUTTLE_PARITY = '"bump" ? 1 : ("delivery" ? 2 : 3)'
CHEESE_PARITY = '"poison" ? 1 : ("goal" ? 2 : 3)'
GRID_PARITY = '(start | "trap") ? 1 : ("goal" ? 2 : 3)'
CHEESE11 = "Cheese maze 11 states/"
CHEESE23 = "Cheese maze 23 states/"
DIRECT = {
    "shuttle": ("shuttle.prism", {}, SHUTTLE_PARITY,
                "Space_shuttle/Space_shuttle - easy.txt", 11, 23, True),
    "cheese11-easy": ("cheese11.prism", {"variant": "1"}, CHEESE_PARITY,
                      CHEESE11 + "cheese_maze_problem_easy_spawn.txt", 11, 23, True),
    "cheese11-medium": ("cheese11.prism", {"variant": "2"}, CHEESE_PARITY,
                        CHEESE11 + "cheese_maze_problem_medium_spawn.txt", 11, 23, True),
    "cheese11-hard": ("cheese11.prism", {"variant": "3"}, CHEESE_PARITY,
                      CHEESE11 + "cheese_maze_hard_spawn.txt", 11, 23, True),
    "cheese23-easy": ("cheese23.prism", {"variant": "1"}, CHEESE_PARITY,
                      CHEESE23 + "cheese_maze_problem_easy_spawn.txt", 23, 47, True),
    "cheese23-medium": ("cheese23.prism", {"variant": "2"}, CHEESE_PARITY,
                        CHEESE23 + "cheese_maze_problem_medium_spawn.txt", 23, 47, True),
    "cheese23-hard": ("cheese23.prism", {"variant": "3"}, CHEESE_PARITY,
                      CHEESE23 + "cheese_maze_problem_hard_spawn.txt", 23, 47, False),
    "grid4": ("grid4.prism", {}, GRID_PARITY, "4x4_grid/4x4_grid - easy.txt", 33, 67, True),
    "grid5": ("grid5.prism", {}, GRID_PARITY, "5x5_grid/5x5_grid - easy.txt", 51, 103, True),
    "grid6": ("grid6.prism", {}, GRID_PARITY, "6x6_grid/6x6_grid - easy.txt", 73, 147, True),
    "grid7": ("grid7.prism", {}, GRID_PARITY, "7x7_grid/7x7_grid.txt", 99, 199, True),
    "grid8": ("grid8.prism", {}, GRID_PARITY, "8x8_grid/8x8_grid.txt", 129, 259, True),
}

# The cell numbers of the appendix and the authors' files, by (x, y).
CHEESE_CELLS = {
    "cheese11": {(0, 0): 0, (1, 0): 1, (2, 0): 2, (3, 0): 3, (4, 0): 4, (0, 1): 5, (2, 1): 6,
                 (4, 1): 7, (0, 2): 8, (4, 2): 9, (2, 2): 10},
    "cheese23": {**{(x, 2): x for x in range(7)},
                 **{(x, 3): 7 + x // 2 for x in (0, 2, 4, 6)},
                 **{(x, 4): 11 + x // 2 for x in (0, 2, 4, 6)},
                 **{(x, 1): 15 + x // 2 for x in (0, 2, 4, 6)},
                 **{(x, 0): 19 + x // 2 for x in (0, 2, 4, 6)}},
}


def _direct_name(prism: str, model, s: int) -> str:
    v = dict(zip(model.variables, model.valuations[s]))
    if prism == "shuttle.prism":
        return str(v["s"])
    if prism.startswith("cheese"):
        return str(CHEESE_CELLS[prism.removesuffix(".prism")][v["x"], v["y"]])
    return "start" if v["start"] else f"{v['world']}{v['r']}{v['c']}"


GENERATED = [*(f"{m}.prism" for m in MODELS), "cheese11.prism", "cheese23.prism",
             *(f"grid{n}.prism" for n in range(4, 9))]


@pytest.mark.parametrize("file", GENERATED)
def test_prism_file_is_what_its_generator_makes(file: str, request: pytest.FixtureRequest) -> None:
    """The committed .prism file is what the command in its header makes today (the maps are
    read in place from the shared folder)."""
    text = (PRISM / file).read_text(encoding="utf-8")
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if "regenerate:" in line) + 1
    command = []
    for line in lines[start:]:
        if not line.startswith("//   "):
            break
        command += shlex.split(line[2:])
    assert command[0] == "python"
    shared = "../shared/external-models/"
    args = [str(request.getfixturevalue("external_models") / a.removeprefix(shared))
            if a.startswith(shared) else a for a in command[2:]]
    made = subprocess.run([sys.executable, str(ROOT / command[1]), *args],
                          capture_output=True, text=True, check=True).stdout
    assert made == text


@pytest.mark.parametrize(("name", "k"), PAIRS, ids=PAIR_IDS)
def test_model_times_paper_automaton_is_the_authors_file(name: str, k: int, models: dict,
                                                         external_models: Path) -> None:
    model = models[name]
    ours, initial = _lagged_product(model, OBJECTIVES[k - 1])
    theirs = read_pps(external_models / "pps-icra15" / MODELS[name][1](k))
    assert len(ours) == len(theirs.states) == PAPER_STATES[name][k - 1]
    _same_pomdp(ours, initial, theirs)


def _check_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    capsys.readouterr()
    code = main(["check", *args, "--json", "--quiet"])
    result = json.loads(capsys.readouterr().out)
    assert code == (0 if result["verdict"] else 1)
    return result


@pytest.mark.parametrize(("name", "k"), PAIRS, ids=PAIR_IDS)
def test_verdict_agrees_with_the_authors_file(name: str, k: int, external_models: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    props, pps = MODELS[name]
    ours = _check_json(capsys, str(PRISM / f"{name}.prism"), "--props", str(PRISM / props),
                       "--property", OBJECTIVES[k - 1])
    theirs = _check_json(capsys, str(external_models / "pps-icra15" / pps(k)))
    assert theirs["states"] == theirs["parity_states"] == PAPER_STATES[name][k - 1]
    # the paper counts the POMDP solved: our model times the automaton (no sink in these)
    assert ours["parity_states"] == OUR_STATES[name][k - 1]
    assert ours["states"] == ours.get("model_states", ours["parity_states"])
    assert ours["verdict"] == theirs["verdict"] == VERDICTS[name][k - 1]
    for result in (ours, theirs):
        assert result["controller_checked"] is (True if result["verdict"] else None)


def test_weak_sequencing_is_not_the_papers(capsys: pytest.CaptureFixture[str]) -> None:
    """The weaker reading of sequencing, !"inC" U ("inA" & (!"inC" U ("inB" & (!"inC" U
    "inD")))), which lets B or D come before A, wins on Hallway 2, where the authors' reading
    (property "sequencing", verdict NO above) loses: the two are not interchangeable."""
    result = _check_json(capsys, str(PRISM / "hallway2.prism"), "--props",
                         str(PRISM / "hallway.props"), "--property", "sequencing_weak")
    assert result["verdict"] is True


@pytest.mark.parametrize("name", DIRECT)
def test_direct_model_is_the_authors_file(name: str, external_models: Path) -> None:
    prism, constants, parity, pps, size, _, _ = DIRECT[name]
    model = build_explicit(read_program(PRISM / prism), constants).model
    priority = state_priorities(model, parse_ltl(parity, "--parity").expr)
    names = [_direct_name(prism, model, s) for s in range(model.num_states)]
    ours = {names[s]: (priority[s], model.observation[s],
                       {a: frozenset(names[t] for t, _ in dist)
                        for a, dist in zip(model.actions, model.transitions[s])})
            for s in range(model.num_states)}
    assert len(ours) == model.num_states == size
    _same_pomdp(ours, names[model.initial], read_pps(external_models / "pps-icra15" / pps))


@pytest.mark.parametrize("name", DIRECT)
def test_direct_verdict_and_sizes_agree(name: str, external_models: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    prism, constants, parity, pps, size, reduced, verdict = DIRECT[name]
    const = [f"--const={','.join(f'{k}={v}' for k, v in constants.items())}"] if constants else []
    ours = _check_json(capsys, str(PRISM / prism), *const, "--parity", parity)
    theirs = _check_json(capsys, str(external_models / "pps-icra15" / pps))
    for result in (ours, theirs):   # the paper's |S|: the POMDP solved (sink included)
        assert (result["parity_states"], result["reduced_states"]) == (size, reduced)
        assert result["verdict"] is verdict
        assert result["controller_checked"] is (True if verdict else None)


@pytest.mark.parametrize(("name", "k"), PAIRS, ids=PAIR_IDS)
def test_spot_automaton_gives_the_same_verdict(name: str, k: int,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("spot")
    props, _ = MODELS[name]
    result = _check_json(capsys, str(PRISM / f"{name}.prism"), "--props", str(PRISM / props),
                         "--property", OBJECTIVES[k - 1], "--ltl-backend", "spot")
    assert result["verdict"] == VERDICTS[name][k - 1]


# Space Shuttle medium and large (the paper's Table 1 rows with 13 and 15 states), written by
# hand from the authors' files: name -> (PRISM file, PPS file, paper |S|, |S| after the
# reduction).  The verdict is the authors' file's, as tests/test_table1.py pins it (YES).
SHUTTLES = {
    "shuttle-medium": ("shuttle_medium.prism", "Space_shuttle/Space_shuttle - medium.txt",
                       13, 27),
    "shuttle-large": ("shuttle_large.prism", "Space_shuttle/Space_shuttle - hard.txt", 15, 31),
}


@pytest.mark.parametrize("name", SHUTTLES)
def test_larger_shuttle_is_the_authors_file(name: str, external_models: Path) -> None:
    prism, pps, size, _ = SHUTTLES[name]
    model = build_explicit(read_program(PRISM / prism)).model
    priority = state_priorities(model, parse_ltl(SHUTTLE_PARITY, "--parity").expr)
    names = [str(dict(zip(model.variables, model.valuations[s]))["s"])
             for s in range(model.num_states)]
    ours = {names[s]: (priority[s], model.observation[s],
                       {a: frozenset(names[t] for t, _ in dist)
                        for a, dist in zip(model.actions, model.transitions[s])})
            for s in range(model.num_states)}
    assert len(ours) == model.num_states == size
    _same_pomdp(ours, names[model.initial], read_pps(external_models / "pps-icra15" / pps))


@pytest.mark.parametrize("name", SHUTTLES)
def test_larger_shuttle_verdict_and_sizes_agree(name: str, external_models: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    prism, pps, size, reduced = SHUTTLES[name]
    verdict = PPS_VERDICTS[pps]
    ours = _check_json(capsys, str(PRISM / prism), "--parity", SHUTTLE_PARITY)
    theirs = _check_json(capsys, str(external_models / "pps-icra15" / pps))
    for result in (ours, theirs):   # the paper's |S|: the POMDP solved (sink included)
        assert (result["parity_states"], result["reduced_states"]) == (size, reduced)
        assert result["verdict"] is verdict is True
        assert result["controller_checked"] is True
