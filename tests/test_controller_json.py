"""Controller files: round trip, deterministic output, and clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.examples import EXAMPLES
from almostsure.explicit.solver import solve
from almostsure.frontend.controller_json import (FORMAT, controller_from_json, controller_text,
                                      controller_to_json, read_controller)
from almostsure.frontend.errors import InputError
from almostsure.frontend.outputs import OutputSet


def test_round_trip_is_exact(tmp_path: Path) -> None:
    controller = solve(EXAMPLES["E6"].pomdp).controller
    path = tmp_path / "c.json"
    OutputSet({"--controller": str(path)}, {}).commit(
        {"--controller": controller_text(controller, "E6")})
    again = read_controller(path)
    assert again == controller
    assert controller_to_json(again, "E6") == json.loads(path.read_text(encoding="utf-8"))
    assert [p.name for p in tmp_path.iterdir()] == ["c.json"]   # no temporary file left


def test_invalid_json_names_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "c.json"
    path.write_text('{"format": "almostsure-controller/1",\n "nodes": [}\n', encoding="utf-8")
    with pytest.raises(InputError) as err:
        read_controller(path)
    assert str(err.value) == f"{path}:2:12: invalid JSON: Expecting value"


@pytest.mark.parametrize("data, message", [
    ({"nodes": []}, 'not a controller: expected an object with "format": '
                    '"almostsure-controller/2" (or "almostsure-controller/1")'),
    ({"format": FORMAT, "nodes": [], "initial": [], "updates": []},
     '"nodes" must be a non-empty list'),
    ({"format": FORMAT, "nodes": [{"id": 1, "actions": []}], "initial": [0], "updates": []},
     'nodes[0] must be an object with "id": 0'),
    ({"format": FORMAT, "nodes": [{"id": 0, "actions": ["a"]}], "initial": [3], "updates": []},
     '"initial" must be a list of node ids'),
    ({"format": FORMAT, "nodes": [{"id": 0, "actions": ["a"]}], "initial": [0],
      "updates": [{"node": 0, "action": "a", "observation": "z", "next": [0]},
                  {"node": 0, "action": "a", "observation": "z", "next": [0]}]},
     "updates[1] repeats node 0, action 'a', observation 'z'"),
    ({"format": FORMAT, "nodes": [{"id": 0, "actions": ["a"]}], "initial": [0],
      "updates": [{"node": 0, "action": "a", "observation": "z", "next": [True]}]},
     'updates[0] must have a node id, an action, an observation and a list "next" of node ids'),
])
def test_schema_errors(data: dict, message: str) -> None:
    with pytest.raises(InputError) as err:
        controller_from_json(data, "c.json")
    assert str(err.value) == f"c.json: {message}"
