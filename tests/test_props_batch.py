"""Properties as users write them (frontend/props.py ``probability_reading``, frontend/batch.py):
reward properties read as almost-sure reachability, every property of a file checked in one
run (table and JSON list, exit status of the worst answer), PRISM's and Storm's option
spellings; every properties file of ../shared/external-models run whole, the verdicts pinned
and equal to PRISM's ``// RESULT`` lines."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from almostsure.cli import main
from almostsure.frontend.errors import InputError
from almostsure.frontend.props import parse_properties, parse_property, probability_reading

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models" / "prism"
NO_DELIVERY = 'Pmax>=1 [F "delivery"]'


# ---- reward properties -----------------------------------------------------------------------

@pytest.mark.parametrize(("text", "reading"), [
    ('Rmin=? [ F "goal" ]', 'Pmax>=1 [F "goal"]: the minimal expected reward is finite iff some '
                            'controller reaches "goal" almost surely'),
    ('R{"steps"}min=? [ F x=1 ]', "Pmax>=1 [F (x = 1)]: the minimal expected reward is finite "
                                  "iff some controller reaches (x = 1) almost surely"),
    ('Rmax=? [ F "goal" ]', 'Pmax>=1 [F "goal"]: some controller reaches "goal" almost surely, '
                            "so its expected reward is finite (Rmax=? itself is finite only if "
                            "every controller does)"),
])
def test_reward_reading(text: str, reading: str) -> None:
    prop, read = probability_reading(parse_property(text))
    assert read == reading
    assert (prop.kind, prop.operator, prop.bound, prop.text) == ("P", "max", (">=", 1.0), text)


def test_probability_property_unchanged() -> None:
    prop = parse_property('Pmax=? [ F "goal" ]')
    assert probability_reading(prop) == (prop, None)


@pytest.mark.parametrize(("text", "message"), [
    ('R=? [ F "a" ]', 'R=? needs min or max in a POMDP (as in PRISM and Storm); Rmin=? [F "a"] is '
                      'read as Pmax>=1 [F "a"]'),
    ('Rmin<=5 [ F "a" ]', "the reward bound <=5 asks for a number, which almostsure does not "
                          'compute; whether the expected reward can be finite is Pmax>=1 [F "a"]'),
    ('Rmin=? [ G "a" ]', "almostsure reads reward properties Rmin=? [F φ] and Rmax=? [F φ] "
                         "with a state formula φ (as Pmax>=1 [F φ]); this path formula has no "
                         "probability-1 reading"),
    ("Rmin=? [ C ]", "cumulative rewards have no probability-1 reading; almostsure reads Rmin=? "
                     "[F φ] and Rmax=? [F φ] (as Pmax>=1 [F φ])"),
    ("Rmin=? [ C<=4 ]", "cumulative rewards have no probability-1 reading; almostsure reads "
                        "Rmin=? [F φ] and Rmax=? [F φ] (as Pmax>=1 [F φ])"),
    ('R{"r"}max=? [ I=5 ]', "instantaneous rewards have no probability-1 reading; almostsure "
                            "reads Rmin=? [F φ] and Rmax=? [F φ] (as Pmax>=1 [F φ])"),
    ("Rmin=? [ S ]", "long-run average rewards have no probability-1 reading; almostsure reads "
                     "Rmin=? [F φ] and Rmax=? [F φ] (as Pmax>=1 [F φ])"),
])
def test_other_reward_forms_refused(text: str, message: str) -> None:
    with pytest.raises(InputError) as info:
        probability_reading(parse_property(text))
    assert str(info.value) == f"<--prop>:1:1: {message}"


@pytest.mark.parametrize("engine", ["explicit", "symbolic"])
def test_reward_reading_printed_and_in_json(capsys, engine: str) -> None:
    argv = ["check", str(MODELS / "shuttle.prism"), "--prop", 'Rmin=? [ F "delivery" ]',
            "--engine", engine, "--quiet"]
    status = main(argv)
    lines = capsys.readouterr().out.splitlines()
    reading = f"{NO_DELIVERY}: the minimal expected reward is finite iff some controller " \
              'reaches "delivery" almost surely'
    assert lines[1:3] == ['objective:  Rmin=? [ F "delivery" ] [reach]', f"reading:    {reading}"]
    assert main(argv + ["--json"]) == status
    result = json.loads(capsys.readouterr().out)
    assert (result["reading"], result["objective"]) == (reading, "reach")


# ---- several properties in one run -------------------------------------------------------------

def _props(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "shuttle.props"
    path.write_text(text, encoding="utf-8")
    return path


SHUTTLE_PROPS = '"deliver": Pmax=? [ F "delivery" ];\nPmin=? [ F "delivery" ];\n' \
                'Rmax=? [ F "delivery" ];\n"never": Pmax=? [ G "delivery" ];\n'


def test_every_property_json_list(tmp_path: Path, capsys) -> None:
    props = _props(tmp_path, SHUTTLE_PROPS)
    status = main(["check", str(MODELS / "shuttle.prism"), "--props", str(props), "--json"])
    rows = json.loads(capsys.readouterr().out)
    assert [(r["index"], r["name"], r["property"], r["status"]) for r in rows] == [
        (1, "deliver", 'Pmax=? [ F "delivery" ]', 0),
        (2, None, 'Pmin=? [ F "delivery" ]', 2),
        (3, None, 'Rmax=? [ F "delivery" ]', 0),
        (4, "never", 'Pmax=? [ G "delivery" ]', 1)]
    assert [r.get("verdict") for r in rows] == [True, None, True, False]
    assert rows[1]["error"] == (f"{props}:2:1: Pmin asks about every controller; almostsure "
                                "decides whether some controller wins almost surely")
    assert rows[0]["states"] == rows[3]["states"] and "reading" in rows[2]
    assert status == 2  # the worst answer: an error


def test_every_property_table(tmp_path: Path, capsys) -> None:
    props = _props(tmp_path, SHUTTLE_PROPS.replace("Pmin", "Pmax"))
    assert main(["check", str(MODELS / "shuttle.prism"), str(props)]) == 1
    lines = [re.sub(r"\d+\.\d+s$", "T", line) for line in capsys.readouterr().out.splitlines()]
    assert lines == [
        "#  name     property                 verdict  states  product  time",
        '1  deliver  Pmax=? [ F "delivery" ]  YES      11      17       T',
        '2  -        Pmax=? [ F "delivery" ]  YES      11      17       T',
        '3  -        Rmax=? [ F "delivery" ]  YES      11      17       T',
        '4  never    Pmax=? [ G "delivery" ]  NO       11      1        T']


def test_repeated_prop_and_storm_spellings(capsys) -> None:
    model = MODELS / "cheese11.prism"
    status = main(["check", str(model), "--constants", "variant=2", "--prop",
                   'Pmax=? [ F "goal" ]', "--prop", 'Rmin=? [ F "goal" ]', "--json",
                   "--engine", "symbolic"])
    rows = json.loads(capsys.readouterr().out)
    assert [(r["index"], r["property"], r["engine"]) for r in rows] == [
        (1, 'Pmax=? [ F "goal" ]', "symbolic"), (2, 'Rmin=? [ F "goal" ]', "symbolic")]
    assert status == (0 if rows[0]["verdict"] else 1)
    assert rows[0]["verdict"] == rows[1]["verdict"]


def test_prism_and_storm_spellings(capsys) -> None:
    ext = Path(__file__).resolve().parents[1].parent / "shared" / "external-models"
    model = ext / "prism-tests-pomdps" / "network2.prism"
    if not model.exists():
        pytest.skip("shared/external-models not found next to the repository")
    for spelling in ([str(model) + ".props", "-const", "K=2,T=3"],  # PRISM's
                     ["--prop", str(model) + ".props", "--constants", "K=2,T=3"]):  # Storm's
        assert main(["check", str(model), *spelling, "--json"]) == 0
        rows = json.loads(capsys.readouterr().out)
        assert [r["verdict"] for r in rows] == [True, True]


def test_outputs_need_one_property(tmp_path: Path, capsys) -> None:
    props = _props(tmp_path, SHUTTLE_PROPS)
    assert main(["check", str(MODELS / "shuttle.prism"), "--props", str(props),
                 "--controller", str(tmp_path / "c.json")]) == 2
    assert capsys.readouterr().err == (
        f"almostsure: error: {MODELS / 'shuttle.prism'}: --controller with 4 properties: choose "
        "one with --property NAME_OR_INDEX (or give one --prop)\n")


def test_one_property_of_the_file_still_a_report(tmp_path: Path, capsys) -> None:
    props = _props(tmp_path, SHUTTLE_PROPS)
    assert main(["check", str(MODELS / "shuttle.prism"), str(props), "--property", "never"]) == 1
    assert capsys.readouterr().out.startswith("model:      shuttle")


# ---- every properties file, whole ---------------------------------------------------------------

# (model, properties file, constants) -> our answer per property: True/False, or None where we
# refuse it (Pmin and filter(...) ask other questions).  The constants are the .args files' and
# those of the RESULT lines; the examples folder has one instance per properties file.
PINNED: dict[tuple[str, str, str], list[bool | None]] = {
    ("prism-examples-pomdps/crypt/crypt3.prism", "crypt/crypt.props", ""): [None, False],
    ("prism-examples-pomdps/gridworld/3x3grid.prism", "gridworld/grid.props", ""): [True],
    ("prism-examples-pomdps/gridworld/3x3grid_bounded.prism", "gridworld/grid_bounded.props",
     "K=2"): [False],
    ("prism-examples-pomdps/network/network2.prism", "network/network.props", "K=2,T=3"):
        [True, True],
    ("prism-examples-pomdps/network/network2_priorities.prism",
     "network/network_priorities.props", "K=2,T=3"): [True, True, True],
    # "(will be infinite for N<3)", says the file of the guesses reward
    ("prism-examples-pomdps/simple/guess-multi.prism", "simple/guess-multi.props", "N=2"):
        [False, False],
    ("prism-examples-pomdps/simple/guess-multi.prism", "simple/guess-multi.props", "N=3"):
        [True, True],
    ("prism-examples-pomdps/simple/guess.prism", "simple/guess.props", ""): [False],
    ("prism-examples-pomdps/simple/maze.prism", "simple/maze.props", ""): [True],
    ("prism-tests-pomdps/3x3grid.prism", "3x3grid.prism.props", ""): [True],
    ("prism-tests-pomdps/3x3grid_bounded.prism", "3x3grid_bounded.prism.props", "K=2"): [False],
    ("prism-tests-pomdps/crypt3.prism", "crypt3.prism.props", ""): [None, False],
    ("prism-tests-pomdps/guess-multi.prism", "guess-multi.prism.props", "N=4"): [True, True],
    ("prism-tests-pomdps/guess.prism", "guess.prism.props", ""): [False],
    ("prism-tests-pomdps/maze.prism", "maze.prism.props", ""): [True],
    ("prism-tests-pomdps/maze2.prism", "maze2.prism.props", ""): [True],
    ("prism-tests-pomdps/mdp_simple.prism", "mdp_simple.prism.props", ""):
        [True, None, None, False, True, None, True],
    ("prism-tests-pomdps/network2.prism", "network2.prism.props", "K=2,T=3"): [True, True],
    ("prism-tests-pomdps/network2_noidle.prism", "network2_noidle.prism.props", "K=2,T=3"):
        [True, True],
    ("prism-tests-pomdps/network2_priorities.prism", "network2_priorities.prism.props",
     "K=2,T=3"): [True, True, True],
    ("prism-tests-pomdps/network2_priorities_noidle.prism",
     "network2_priorities_noidle.prism.props", "K=2,T=3"): [True, True, True],
    # PRISM: 0.5, then "Error:observable" (we accept targets that are not observable)
    ("prism-tests-pomdps/nonobs-target.prism", "nonobs-target.prism.props", ""): [False, False],
}


def _props_path(external: Path, model: str, props: str) -> Path:
    folder = model.split("/")[0]
    return external / folder / props


def test_pinned_covers_every_properties_file(external_models: Path) -> None:
    found = {p.relative_to(external_models).as_posix() for p in external_models.rglob("*.props")}
    assert found == {_props_path(external_models, m, p).relative_to(external_models).as_posix()
                     for m, p, _ in PINNED}


@pytest.mark.parametrize(("model", "props", "constants"), sorted(PINNED))
def test_properties_file_whole(external_models: Path, capsys, model: str, props: str,
                               constants: str) -> None:
    path = _props_path(external_models, model, props)
    argv = ["check", str(external_models / model), str(path), "--json", "--quiet"]
    status = main(argv + (["-const", constants] if constants else []))
    rows = json.loads(capsys.readouterr().out)
    rows = rows if isinstance(rows, list) else [rows]
    ours = [row.get("verdict") if "error" not in row else None for row in rows]
    assert ours == PINNED[model, props, constants]
    worst = 2 if None in ours else 1 if False in ours else 0
    assert status == worst
    expected = _results(path, constants)
    assert len(expected) in (0, len(ours))
    for mine, (kind, result) in zip(ours, expected):
        if mine is not None and result is not None:
            assert mine == result, (kind, result)


def _results(path: Path, constants: str) -> list[tuple[str, bool | None]]:
    """PRISM's answer to this tool's question for each property of a file with ``// RESULT``
    lines (for these constants): a P property is YES iff its value is 1, an R property iff
    its value is finite; None where PRISM gives an error."""
    text = path.read_text(encoding="utf-8")
    results: list[str] = []
    for match in re.finditer(r"//\s*RESULT(?:\s*\(([^)]*)\))?:\s*(\S+)", text):
        if match.group(1) in (None, constants):
            results.append(match.group(2))
    if not results:
        return []
    props = parse_properties(text, str(path))
    assert len(props) == len(results)
    return [(p.kind, _answer(p.kind, value)) for p, value in zip(props, results)]


def _answer(kind: str, value: str) -> bool | None:
    """YES/NO from a RESULT value (a number, an interval ``[a,b]``, Infinity or Error:...)."""
    if value.startswith("Error"):
        return None
    numbers = [float(v) for v in value.strip("[]").split(",")]
    if kind == "R":
        return all(math.isfinite(v) for v in numbers)
    return min(numbers) >= 1 - 1e-9


# The properties files of models/prism, each with its models: the five objectives of
# tests/test_case_studies.py (the same verdicts) and sequencing_weak; the others one property.
MODEL_PROPS: dict[tuple[str, str], list[bool]] = {
    ("mazeA", "maze"): [True] * 6,
    ("mazeB", "maze"): [True] * 6,
    ("mazeC", "maze"): [True, True, True, True, False, True],
    ("hallway", "hallway"): [True] * 6,
    ("hallway2", "hallway"): [True, False, True, True, True, True],
    ("rocksample4_2_3", "rocksample"): [False],
    ("unknown_grid4", "unknown_grid"): [True],
    ("unknown_grid4_slip", "unknown_grid"): [False],
}
_SLOW_MODEL_PROPS = {"mazeA", "mazeB", "mazeC", "hallway", "hallway2"}


def test_model_props_cover_every_file() -> None:
    assert {props for _, props in MODEL_PROPS} == {p.stem for p in MODELS.glob("*.props")}


@pytest.mark.parametrize(("model", "props"), [
    pytest.param(m, p, marks=pytest.mark.slow) if m in _SLOW_MODEL_PROPS else (m, p)
    for m, p in sorted(MODEL_PROPS)])
def test_model_properties_file_whole(capsys, model: str, props: str) -> None:
    status = main(["check", str(MODELS / f"{model}.prism"), str(MODELS / f"{props}.props"),
                   "--json", "--quiet"])
    rows = json.loads(capsys.readouterr().out)
    rows = rows if isinstance(rows, list) else [rows]
    assert [row["verdict"] for row in rows] == MODEL_PROPS[model, props]
    assert status == (0 if all(MODEL_PROPS[model, props]) else 1)
