"""Controllers as JSON (ALGORITHM.md 7.2), readable by people and by other tools.

Schema (``"format": "almostsure-controller/1"``)::

    {"format": "almostsure-controller/1",
     "model": "<model name>",
     "initial": [0],                                   # initial nodes, uniform
     "nodes": [{"id": 0, "label": "Y={...} R={...}",   # label: a comment, never interpreted
                "actions": ["a", "b"]}, ...],           # act(node): played uniformly
     "updates": [{"node": 0, "action": "a", "observation": "o1", "next": [1, 2]}, ...]}

Node ids are 0, 1, ... in order; ``next`` is upd(node, action, observation), chosen uniformly.

Version 2 (``"format": "almostsure-controller/2"``) adds one optional key to a node,
``"weights": {"a": 0.9, "b": 0.1}``: a positive number for every action of the node, which
then plays a with probability weights[a] / sum(weights) instead of uniformly (the checker
ignores weights: only which actions are possible matters for an almost-sure verdict).  A
controller without weights is written in version 1, so files that tools read today do not
change; both versions are read.
"""

from __future__ import annotations

import json
import os
from typing import Any

from .errors import InputError
from .ir import Controller, ExplicitPomdp
from .textfile import listing, read_text

FORMAT = "almostsure-controller/1"
FORMAT_WEIGHTED = "almostsure-controller/2"
FORMATS = (FORMAT, FORMAT_WEIGHTED)


def controller_to_json(controller: Controller, model: str) -> dict[str, Any]:
    """The JSON object of a controller, with nodes and updates in a deterministic order."""
    nodes = [{"id": m, "label": controller.labels[m], "actions": sorted(controller.actions[m])}
             for m in range(controller.num_nodes)]
    weights = controller.weights
    if weights is not None and all(len(set(weights[m].values())) <= 1
                                   for m in range(controller.num_nodes)):
        weights = None                  # uniform everywhere: version 1
    if weights is not None:
        for m, node in enumerate(nodes):
            node["weights"] = {a: weights[m][a] for a in node["actions"]}
    updates = [{"node": m, "action": a, "observation": z, "next": sorted(nxt)}
               for (m, a, z), nxt in sorted(controller.update.items())]
    return {"format": FORMAT if weights is None else FORMAT_WEIGHTED, "model": model,
            "initial": sorted(controller.initial), "nodes": nodes, "updates": updates}


def controller_text(controller: Controller, model: str) -> str:
    """The controller file's text (``outputs.py`` writes it): the JSON object with one node
    and one update per line (the same object as ``json.dumps`` of :func:`controller_to_json`,
    in a third of the bytes of an indented dump)."""
    data = controller_to_json(controller, model)
    head = ", ".join(f"{json.dumps(key)}: {json.dumps(data[key])}"
                     for key in ("format", "model", "initial"))
    parts = [f"{{{head},"]
    for key in ("nodes", "updates"):
        items = ",\n  ".join(json.dumps(item) for item in data[key])
        parts.append(f' "{key}": [\n  {items}]' if items else f' "{key}": []')
    return parts[0] + "\n" + ",\n".join(parts[1:]) + "}\n"


def read_json_object(path: str | os.PathLike) -> Any:
    """The JSON value in a controller or certificate file; every mistake is an
    :class:`InputError`."""
    file = str(path)
    text = read_text(path)
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"invalid JSON: {err.msg}", file, err.lineno, err.colno) from None
    except RecursionError:
        raise InputError("invalid JSON: nested too deeply, expected a controller object",
                         file) from None
    except ValueError:                        # an integer beyond Python's limit on digits
        raise InputError("invalid JSON: a number with too many digits, expected node ids",
                         file) from None


def read_controller(path: str | os.PathLike, model: ExplicitPomdp | None = None) -> Controller:
    """Read and validate a controller file; every mistake is an :class:`InputError`.

    With ``model``, the controller must also use only the model's actions and observations.
    """
    file = str(path)
    controller = controller_from_json(read_json_object(path), file)
    if model is not None:
        check_names(controller, model, file)
    return controller


def check_names(controller: Controller, model: ExplicitPomdp, file: str) -> None:
    """Every action and observation the controller names must exist in ``model``."""
    for what, used, known in (
            ("actions", set().union(*controller.actions), model.actions),
            ("observations", {z for _, _, z in controller.update}, model.observations)):
        unknown = sorted(used - set(known))
        _require(not unknown, f"the controller uses {what} the model does not have: "
                              f"{listing(unknown)} (the model's {what}: {listing(known)})",
                 file)


def _require(cond: bool, message: str, file: str) -> None:
    if not cond:
        raise InputError(message, file)


def controller_from_json(data: Any, file: str = "<controller>") -> Controller:
    """Build a :class:`Controller` from its JSON object (schema in the module docstring)."""
    _require(isinstance(data, dict) and data.get("format") in FORMATS,
             f"not a controller: expected an object with \"format\": \"{FORMAT_WEIGHTED}\" "
             f"(or \"{FORMAT}\")", file)
    versioned = data["format"] == FORMAT_WEIGHTED
    nodes, updates, initial = data.get("nodes"), data.get("updates"), data.get("initial")
    _require(isinstance(nodes, list) and nodes, "\"nodes\" must be a non-empty list", file)
    labels, actions, weights = [], [], []
    for i, node in enumerate(nodes):
        _require(isinstance(node, dict) and node.get("id") == i,
                 f"nodes[{i}] must be an object with \"id\": {i}", file)
        acts = node.get("actions")
        _require(isinstance(acts, list) and all(isinstance(a, str) for a in acts),
                 f"nodes[{i}].actions must be a list of action names", file)
        _require(acts, f"nodes[{i}].actions is empty, expected the actions the node plays", file)
        labels.append(str(node.get("label", "")))
        actions.append(frozenset(acts))
        weights.append(_weights(node, i, acts, file) if versioned else None)
    _require(isinstance(initial, list) and all(_is_node(m, len(nodes)) for m in initial),
             "\"initial\" must be a list of node ids", file)
    _require(initial, "\"initial\" is empty, expected at least one node id", file)
    _require(isinstance(updates, list), "\"updates\" must be a list", file)
    update: dict[tuple[int, str, str], frozenset[int]] = {}
    for i, entry in enumerate(updates):
        ok = (isinstance(entry, dict) and _is_node(entry.get("node"), len(nodes))
              and isinstance(entry.get("action"), str) and isinstance(entry.get("observation"), str)
              and isinstance(entry.get("next"), list)
              and all(_is_node(m, len(nodes)) for m in entry["next"]))
        _require(ok, f"updates[{i}] must have a node id, an action, an observation and a "
                     f"list \"next\" of node ids", file)
        _require(entry["next"], f"updates[{i}].next is empty, expected at least one node id",
                 file)
        key = (entry["node"], entry["action"], entry["observation"])
        _require(key[1] in actions[key[0]], f"updates[{i}] is for action {key[1]!r}, which "
                                            f"node {key[0]} does not play", file)
        _require(key not in update, f"updates[{i}] repeats node {key[0]}, action {key[1]!r}, "
                                    f"observation {key[2]!r}", file)
        update[key] = frozenset(entry["next"])
    if any(w is not None for w in weights):
        given = tuple(w if w is not None else {a: 1.0 for a in actions[m]}
                      for m, w in enumerate(weights))
    else:
        given = None
    return Controller(tuple(labels), frozenset(initial), tuple(actions), update, given)


def _weights(node: dict, i: int, acts: list[str], file: str) -> dict[str, float] | None:
    """The optional ``weights`` of nodes[i] (version 2): a positive finite number for every
    action of the node and for nothing else."""
    if "weights" not in node:
        return None
    w = node["weights"]
    _require(isinstance(w, dict) and set(w) == set(acts) and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) and 0 < x < float("inf")
        for x in w.values()),
        f"nodes[{i}].weights must give a positive number for each action of the node", file)
    return {a: float(x) for a, x in w.items()}


def _is_node(value: Any, count: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and 0 <= value < count
