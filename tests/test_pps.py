"""Tests of the PPS reader (frontend/pps.py) on the PPS tool's own files and on small texts."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import external_models_dir
from almostsure.frontend.errors import InputError
from almostsure.frontend.ir import ExplicitPomdp
from almostsure.frontend.pps import parse_pps, read_pps

# file -> (states, actions, used observations, priorities), from pps-icra15/SOURCES.md
EXPECTED: dict[str, tuple[int, int, int, set[int]]] = {
    "4x3_grid/4x3_grid - easy.txt": (11, 4, 6, {1, 2, 3}),
    "4x4_grid/4x4_grid - easy.txt": (33, 4, 4, {1, 2, 3}),
    "4x4_grid/4x4_grid - hard.txt": (33, 4, 2, {1, 2, 3}),
    "4x4_grid/4x4_grid - medium.txt": (33, 4, 2, {1, 2, 3}),
    "5x4_grid/5x4_grid - easy.txt": (41, 4, 2, {1, 2, 3}),
    "5x5_grid/5x5_grid - easy.txt": (51, 4, 4, {1, 2, 3}),
    "6x5_grid/6x5_grid.txt": (61, 4, 4, {1, 2, 3}),
    "6x6_grid/6x6_grid - easy.txt": (73, 4, 4, {1, 2, 3}),
    "6x6_grid/6x6_grid - hard.txt": (73, 4, 1, {1, 2, 3}),
    "7x7_grid/7x7_grid.txt": (99, 4, 4, {1, 2, 3}),
    "8x8_grid/8x8_grid.txt": (129, 4, 4, {1, 2, 3}),
    "Belief_not_suff/Belief_not_suff - easy.txt": (3, 2, 1, {1, 2}),
    "Belief_not_suff/Belief_not_suff - medium - no_fm.txt": (7, 2, 1, {1, 2}),
    "Belief_not_suff/Belief_not_suff - medium.txt": (7, 2, 1, {1, 2}),
    "Belief_not_suff/belief_not_suff - easy - no_fm.txt": (3, 2, 2, {1}),
    "Cheese maze 11 states/cheese_maze_hard_spawn.txt": (11, 4, 7, {1, 2, 3}),
    "Cheese maze 11 states/cheese_maze_problem_easy_spawn.txt": (11, 4, 7, {1, 2, 3}),
    "Cheese maze 11 states/cheese_maze_problem_medium_spawn.txt": (11, 4, 7, {1, 2, 3}),
    "Cheese maze 15 states/cheese_maze_problem_easy_spawn.txt": (15, 4, 7, {1, 2, 3}),
    "Cheese maze 15 states/cheese_maze_problem_hard_spawn.txt": (15, 4, 7, {1, 2, 3}),
    "Cheese maze 15 states/cheese_maze_problem_medium_spawn.txt": (15, 4, 7, {1, 2, 3}),
    "Cheese maze 23 states/cheese_maze_problem_easy_spawn.txt": (23, 4, 9, {1, 2, 3}),
    "Cheese maze 23 states/cheese_maze_problem_hard_spawn.txt": (23, 4, 9, {1, 2, 3}),
    "Cheese maze 23 states/cheese_maze_problem_medium_spawn.txt": (23, 4, 9, {1, 2, 3}),
    "Hallway/hallwayAut1.txt": (120, 3, 16, {0, 1}),
    "Hallway/hallwayAut2.txt": (276, 3, 16, {0, 1}),
    "Hallway/hallwayAut3.txt": (453, 3, 16, {0, 1}),
    "Hallway/hallwayAut4.txt": (185, 3, 16, {0, 1}),
    "Hallway/hallwayAut5.txt": (180, 3, 16, {1, 2, 3}),
    "Hallway/manyStartingStates/hallwatAut2.txt": (276, 3, 16, {0, 1}),
    "Hallway/manyStartingStates/hallwayAut1.txt": (120, 3, 16, {0, 1}),
    "Hallway/manyStartingStates/hallwayAut3.txt": (453, 3, 16, {0, 1}),
    "Hallway/manyStartingStates/hallwayAut4.txt": (185, 3, 16, {0, 1}),
    "Hallway/manyStartingStates/hallwayAut5.txt": (180, 3, 16, {1, 2, 3}),
    "Hallway/manyStartingStates/hallwayPPS.txt": (62, 3, 16, {1, 3}),
    "Hallway2/hallway2Aut1.txt": (184, 3, 19, {0, 1}),
    "Hallway2/hallway2Aut2.txt": (436, 3, 19, {0, 1}),
    "Hallway2/hallway2Aut3.txt": (709, 3, 19, {0, 1}),
    "Hallway2/hallway2Aut4.txt": (281, 3, 19, {0, 1}),
    "Hallway2/hallway2Aut5.txt": (276, 3, 19, {1, 2, 3}),
    "Maze1/maze1Aut2.txt": (371, 4, 6, {0, 1}),
    "Maze1/maze1Aut3.txt": (573, 4, 6, {0, 1}),
    "Maze1/maze1Aut4.txt": (267, 4, 6, {0, 1}),
    "Maze1/maze1Aut5.txt": (263, 4, 6, {1, 2, 3}),
    "Maze1/maze1aut1.txt": (169, 4, 6, {0, 1}),
    "Maze2/maze2Aut1.txt": (154, 4, 6, {0, 1}),
    "Maze2/maze2Aut2.txt": (380, 4, 6, {0, 1}),
    "Maze2/maze2Aut3.txt": (641, 4, 6, {0, 1}),
    "Maze2/maze2Aut4.txt": (254, 4, 6, {0, 1}),
    "Maze2/maze2Aut5.txt": (258, 4, 6, {1, 2, 3}),
    "Maze3/maze3Aut1.txt": (110, 4, 6, {0, 1}),
    "Maze3/maze3Aut2.txt": (267, 4, 6, {0, 1}),
    "Maze3/maze3Aut3.txt": (439, 4, 6, {0, 1}),
    "Maze3/maze3Aut4.txt": (200, 4, 6, {0, 1}),
    "Maze3/maze3Aut5.txt": (116, 4, 6, {1, 3}),
    "RockSample/RS4_2_3.txt": (1025, 4, 4, {1, 2}),
    "RockSample/RS4_2_4.txt": (1281, 4, 4, {1, 2}),
    "RockSample/RS4_3_3.txt": (3137, 4, 4, {1, 2}),
    "RockSample/RS4_3_4.txt": (3921, 4, 4, {1, 2}),
    "Space_shuttle/Space_shuttle - easy - no_fm.txt": (3, 2, 3, {1, 2, 3}),
    "Space_shuttle/Space_shuttle - easy.txt": (11, 3, 7, {1, 2, 3}),
    "Space_shuttle/Space_shuttle - hard- no_fm.txt": (15, 3, 7, {1, 3}),
    "Space_shuttle/Space_shuttle - hard.txt": (15, 3, 7, {1, 2, 3}),
    "Space_shuttle/Space_shuttle - medium- no_fm.txt": (13, 3, 7, {1, 3}),
    "Space_shuttle/Space_shuttle - medium.txt": (13, 3, 7, {1, 2, 3}),
    "Space_shuttle/Space_shuttle.txt": (11, 3, 7, {1, 2, 3}),
}

ASCII_MAPS = ["Hallway/hallway.txt", "Hallway2/hallway2.txt", "Maze1/Maze1.txt",
              "Maze2/Maze2.txt", "Maze3/Maze3.txt"]

KEYS = "NAME, OBSERVATIONS, STATES, ACTIONS, TRANSITIONS"

TINY = """NAME: [tiny] #
OBSERVATIONS: [o1, o2] #
STATES: [{x;1;o1;T},{y;2;o2;F}] #
ACTIONS: [a,b] #
TRANSITIONS: [x,a,{y}] #
TRANSITIONS: [x,b,{x;y}] #
TRANSITIONS: [y,a,{y}] #
TRANSITIONS: [y,b,{x}] #
"""


def error_of(text: str) -> str:
    """``str()`` of the InputError that parsing ``text`` as ``m.pps`` raises."""
    with pytest.raises(InputError) as info:
        parse_pps(text, "m.pps")
    return str(info.value)


# ---- the PPS tool's own files ---------------------------------------------------------------


def test_table_covers_every_file(external_models: Path) -> None:
    folder = external_models / "pps-icra15"
    found = {path.relative_to(folder).as_posix() for path in folder.rglob("*.txt")}
    assert found == set(EXPECTED) | set(ASCII_MAPS)


@pytest.mark.parametrize("relative", sorted(EXPECTED))
def test_real_file(external_models: Path, relative: str) -> None:
    states, actions, used_observations, priorities = EXPECTED[relative]
    model = read_pps(external_models / "pps-icra15" / relative)
    assert model.num_states == states
    assert len(model.actions) == actions
    assert len(set(model.observation)) == used_observations
    assert set(model.priority) == priorities
    assert "__init__" not in model.states


@pytest.mark.parametrize("relative", ASCII_MAPS)
def test_ascii_map_rejected(external_models: Path, relative: str) -> None:
    path = external_models / "pps-icra15" / relative
    with pytest.raises(InputError) as info:
        read_pps(path)
    assert (info.value.file, info.value.line, info.value.column) == (str(path), 1, 1)
    assert info.value.message == (
        "this looks like an ASCII maze map (rows of 0/1/+/A-D), not a PPS model: expected "
        f"'KEY: [' with KEY one of {KEYS}, found '1'")


def test_space_shuttle_contents(external_models: Path) -> None:
    model = read_pps(external_models / "pps-icra15" / "Space_shuttle" / "Space_shuttle - easy.txt")
    assert model.name == "Space Shuttle - easy"
    assert model.states == tuple(str(i) for i in range(11))
    assert model.actions == ("a", "b", "f")
    assert model.observations == tuple(f"o{i}" for i in range(7))
    assert model.states[model.initial] == "7"
    assert model.successors[1][1] == {1, 2, 4}
    assert model.priority[8] == 2


def test_repeated_observations_are_merged(external_models: Path) -> None:
    folder = external_models / "pps-icra15" / "Hallway" / "manyStartingStates"
    assert len(read_pps(folder / "hallwayAut1.txt").observations) == 16


def test_unused_observations_are_kept(external_models: Path) -> None:
    folder = external_models / "pps-icra15" / "Space_shuttle"
    assert len(read_pps(folder / "Space_shuttle - easy - no_fm.txt").observations) == 8


def test_name_with_comma(external_models: Path) -> None:
    path = external_models / "pps-icra15" / "RockSample" / "RS4_2_3.txt"
    assert read_pps(path).name == "Rock Sample 4,3,4"


# ---- quirks on small texts ------------------------------------------------------------------


def test_tiny_model() -> None:
    model = parse_pps(TINY)
    assert model == ExplicitPomdp(
        name="tiny", states=("x", "y"), actions=("a", "b"), observations=("o1", "o2"),
        observation=(0, 1), priority=(1, 2), initial=0,
        successors=((frozenset({1}), frozenset({0, 1})), (frozenset({1}), frozenset({0}))))


@pytest.mark.parametrize("key", ["NAME", "Name", "name"])
def test_name_key_any_case(key: str) -> None:
    assert parse_pps(TINY.replace("NAME:", f"{key}:")).name == "tiny"


def test_lowercase_keys_and_flags() -> None:
    assert parse_pps(TINY.lower()) == parse_pps(TINY)


def test_spaces_everywhere() -> None:
    text = ("NAME : [  my model ] #\nOBSERVATIONS:[ o1 ,\n o2 ]#STATES: [ {x; 1; o1; T} ,\t"
            "{ y ;2;o2 ; F } ] # ACTIONS: [a , b]\n#\nTRANSITIONS: [ x , a , { y } ] #"
            "TRANSITIONS:[x,b,{ x ; y }]#TRANSITIONS:[y,a,{y}]#TRANSITIONS:[y,b,{x}]#")
    model = parse_pps(text)
    assert model.name == "my model"
    assert model.successors == parse_pps(TINY).successors


def test_trailing_semicolon_in_successor_set() -> None:
    model = parse_pps(TINY.replace("[x,b,{x;y}]", "[x,b,{x;y;}]"))
    assert model.successors[0][1] == {0, 1}


def test_repeated_lines_are_unioned() -> None:
    model = parse_pps(TINY + "TRANSITIONS: [x,a,{x}] #\nTRANSITIONS: [x,a,{y}] #\n")
    assert model.successors[0][0] == {0, 1}


def test_repeated_and_unused_observations() -> None:
    model = parse_pps(TINY.replace("[o1, o2]", "[o3, o1, o3, o2, o1]"))
    assert model.observations == ("o3", "o1", "o2")
    assert model.observation == (1, 2)


def test_missing_final_hash() -> None:
    assert parse_pps(TINY.rstrip().rstrip("#")).num_states == 2


def test_missing_name_uses_file_stem() -> None:
    assert parse_pps(TINY.replace("NAME: [tiny] #", ""), "dir/my model.txt").name == "my model"


def test_keys_in_another_order() -> None:
    lines = TINY.splitlines()
    text = "\n".join([lines[3], lines[1], lines[2], *lines[4:], lines[0]])
    assert parse_pps(text) == parse_pps(TINY)


def test_several_initial_states_get_a_fresh_initial_state() -> None:
    model = parse_pps(TINY.replace("o2;F", "o2;T").replace("{x;1;", "{x;3;"))
    assert model.states == ("x", "y", "__init__")
    assert model.observations == ("o1", "o2", "__init__")
    assert model.observation == (0, 1, 2)
    assert model.priority == (3, 2, 3)
    assert model.initial == 2
    assert model.successors[2] == (frozenset({0, 1}), frozenset({0, 1}))


def test_fresh_initial_name_avoids_existing_names() -> None:
    text = TINY.replace("x", "__init__").replace("o1", "__init__").replace("o2;F", "o2;T")
    model = parse_pps(text)
    assert model.states[model.initial] == "__init___"
    assert model.observations[-1] == "__init___"


def test_read_pps_names_the_path(tmp_path: Path) -> None:
    path = tmp_path / "bad.pps"
    path.write_bytes(TINY.replace("{y;2;", "{y;x;").encode())
    with pytest.raises(InputError) as info:
        read_pps(path)
    assert str(info.value) == f"{path}:3:24: expected a non-negative integer priority, found 'x'"


def test_read_pps_undecodable_byte(tmp_path: Path) -> None:
    path = tmp_path / "bad.pps"
    path.write_bytes(TINY.encode() + "\n é STATES: ".encode() + b"\xff")
    with pytest.raises(InputError) as info:
        read_pps(path)
    assert str(info.value) == f"{path}:10:12: invalid UTF-8 byte 0xff, expected a UTF-8 text file"


def test_read_pps_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read file"):
        read_pps(tmp_path / "absent.pps")


# ---- errors: exact messages -----------------------------------------------------------------


@pytest.mark.parametrize(("old", "new", "expected"), [
    ("[y,a,{y}]", "[y,a,{y;q}]", "7:22: undefined successor state 'q' in TRANSITIONS of state "
     "'y' and action 'a' (not listed in STATES)"),
    ("[y,a,{y}]", "[y,c,{y}]", "7:17: undefined action 'c' in TRANSITIONS (not listed in "
     "ACTIONS)"),
    ("[y,a,{y}]", "[z,a,{y}]", "7:15: undefined state 'z' in TRANSITIONS (not listed in STATES)"),
    ("{y;2;o2;F}", "{y;2;o3;F}", "3:26: undeclared observation 'o3' of state 'y' (not listed in "
     "OBSERVATIONS)"),
    ("{y;2;o2;F}", "{y;x;o2;F}", "3:24: expected a non-negative integer priority, found 'x'"),
    ("{y;2;o2;F}", "{y;-1;o2;F}", "3:24: expected a non-negative integer priority, found '-1'"),
    ("{y;2;o2;F}", "{y;" + "9" * 5000 + ";o2;F}", "3:24: priority '" + "9" * 37 + "...' is too "
     "large, expected at most 9 digits"),
    ("{y;2;o2;F}", "{y;2;o2;X}", "3:29: expected T or F (initial-state flag), found 'X'"),
    ("TRANSITIONS: [y,a,{y}] #\n", "", "3:21: no TRANSITIONS entry for state 'y' and action "
     "'a', expected one for every state and action"),
    ("o1;T", "o1;F", "3:1: no initial state, expected one STATES entry marked T"),
    ("{y;2;o2;F}", "{x;2;o2;F}", "3:22: duplicate state 'x' (first at line 3, column 11)"),
    ("[a,b]", "[a,b,a]", "4:15: duplicate action 'a' (first at line 4, column 11)"),
    ("ACTIONS:", "FOO:", f"4:1: unknown key 'FOO', expected one of {KEYS}"),
    ("[y,a,{y}]", "[y,a,{}]", "7:20: empty successor set for state 'y' and action 'a', expected "
     "at least one state name"),
    ("[y,a,{y}]", "[y,a,{y;;}]", "7:22: expected a successor state name, found ';'"),
    ("{x;1;o1;T},", "{x;1;o1;T}}", "3:20: expected ',' or ']' after state entry, found '}'"),
    ("[a,b]", "[]", "4:11: expected an action name, found ']'"),
    ("[a,b]", "[a,b,]", "4:15: expected an action name, found ']'"),
    ("[o1, o2] #", "[o1, o2]", "3:1: expected '#' after 'OBSERVATIONS: [ ... ]', found 'STATES'"),
    ("NAME: [tiny]", "NAME [tiny]", "1:6: expected ':' after key 'NAME', found '['"),
    ("NAME: [tiny]", "NAME: tiny]", "1:7: expected '[' after 'NAME:', found 'tiny'"),
    ("NAME: [tiny]", "NAME: [tiny", "1:13: expected ']' to close the NAME, found '#'"),
    ("NAME: [tiny] #", "{", f"1:1: expected a key (one of {KEYS}), found '{{'"),
    ("TRANSITIONS: [y,b,{x}] #\n", "TRANSITIONS: [y,b,{x}] #\nSTATES: [{z;1;o1;F}] #",
     "9:1: repeated key 'STATES' (first at line 3, column 1), expected STATES only once"),
    ("ACTIONS: [a,b] #\n", "", "4:1: found TRANSITIONS before ACTIONS, expected "
     "'ACTIONS: [ ... ] #' earlier in the file"),
])
def test_error_message(old: str, new: str, expected: str) -> None:
    assert TINY.count(old) == 1
    assert error_of(TINY.replace(old, new)) == f"m.pps:{expected}"


def test_truncated_in_a_state_entry() -> None:
    text = TINY[:TINY.index("{y;2") + 4]
    assert error_of(text) == "m.pps:3:25: expected ';' after the priority, found end of file"


def test_truncated_everywhere() -> None:
    for cut in range(len(TINY)):
        try:
            parse_pps(TINY[:cut], "m.pps")
        except InputError as err:
            assert err.line is not None and err.column is not None


@pytest.mark.parametrize("text", ["", "  \n\t\n"])
def test_empty_file(text: str) -> None:
    assert error_of(text) == ("m.pps:1:1: empty file, expected a PPS model ('KEY: [ ... ] #' with "
                              f"KEY one of {KEYS})")


def test_missing_key() -> None:
    assert error_of("OBSERVATIONS: [o] # STATES: [{x;1;o;T}] #") == (
        "m.pps:1:42: missing key ACTIONS, expected 'ACTIONS: [ ... ] #' before the end of the "
        "file")


def test_states_before_observations() -> None:
    assert error_of("STATES: [{z;1;o1;F}] # OBSERVATIONS: [o1] #") == (
        "m.pps:1:1: found STATES before OBSERVATIONS, expected 'OBSERVATIONS: [ ... ] #' earlier "
        "in the file")


# ---- robustness -----------------------------------------------------------------------------

_SHUTTLE = external_models_dir() / "pps-icra15" / "Space_shuttle" / "Space_shuttle - easy.txt"
_SHUTTLE_TEXT = _SHUTTLE.read_text(encoding="utf-8") if _SHUTTLE.is_file() else ""
_EDIT = st.tuples(st.sampled_from(["delete", "insert", "replace"]),
                  st.floats(min_value=0, max_value=1),
                  st.sampled_from(list("[]{};,#: \n\tTFtf0123456789oabxS-_") + ["é", "NAME"]))


def _mutate(text: str, edits: list[tuple[str, float, str]]) -> str:
    """Apply the edits (kind, relative position, text) to ``text`` one after another."""
    for kind, where, piece in edits:
        at = min(int(where * len(text)), max(len(text) - 1, 0))
        if kind == "insert":
            text = text[:at] + piece + text[at:]
        elif kind == "delete":
            text = text[:at] + text[at + 1:]
        else:
            text = text[:at] + piece + text[at + 1:]
    return text


@settings(max_examples=200, deadline=None)
@given(st.lists(_EDIT, min_size=1, max_size=6))
def test_mutated_file_parses_or_raises_input_error(external_models: Path,
                                                   edits: list[tuple[str, float, str]]) -> None:
    text = _mutate(_SHUTTLE_TEXT, edits)
    try:
        assert isinstance(parse_pps(text, "shuttle.txt"), ExplicitPomdp)
    except InputError as err:
        assert err.line is not None and err.column is not None
