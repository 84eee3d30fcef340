"""Reader for Storm's explicit DRN format, for POMDPs (and MDPs)::

    @type: POMDP
    @value_type: double
    @reward_models          (names on the next line, possibly none)
    @nr_states              (the number on the next line; also "@nr_states 15")
    @nr_choices
    @model
    state <id> {<observation>} [<state rewards>] [init] [<label> ...]
        action <name> [<action rewards>]
            <target> : <probability>

``//`` starts a comment.  States must be numbered 0, 1, ... in order; exactly one is ``init``.
Rewards are checked for shape and dropped.  An MDP (no ``{obs}``) makes every state its own
observation.  Each action's probabilities must sum to 1 (within 1e-6); states with the same
observation must have the same action names (PRISM's and Storm's rule for POMDPs).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from .errors import InputError
from .ir import ExplicitModel
from .textfile import ascii_digits, read_text

_TOLERANCE = 1e-6
_STATE = re.compile(r"state\s+([0-9]+)\s*(\{\s*([0-9]+)\s*\})?\s*(\[[^\]]*\])?\s*(.*)$")
_ACTION = re.compile(r"action\s+(\S+)\s*(\[[^\]]*\])?\s*$")
_TRANSITION = re.compile(r"([0-9]+)\s*:\s*(\S+)\s*$")
_MAX_DIGITS = 1000
_HEADERS = ("@type", "@value_type", "@parameters", "@reward_models", "@nr_states", "@nr_choices",
            "@model", "@placeholders")


def read_drn(path: str | os.PathLike) -> ExplicitModel:
    """Read and parse the DRN file at ``path`` (UTF-8)."""
    return parse_drn(read_text(path), str(path))


def parse_drn(text: str, file: str = "<input>") -> ExplicitModel:
    """The model of a DRN text (see the module docstring)."""
    lines = [(n, line.split("//")[0].strip()) for n, line in enumerate(text.splitlines(), 1)]
    lines = [(n, line) for n, line in lines if line]
    header, body = _split_header(lines, file)
    kind = header.get("@type", ("", 1))[0]
    if kind not in ("POMDP", "MDP"):
        raise InputError(f"expected '@type: POMDP' or '@type: MDP', found {kind or 'nothing'!r}",
                         file, header.get("@type", ("", 1))[1], 1)
    states: list[tuple[int, int | None, list[str]]] = []
    actions: list[list[tuple[str, list[tuple[int, float]], int]]] = []
    for n, line in body:
        if line.startswith("state"):
            states.append(_state(line, n, len(states), kind, file))
            actions.append([])
        elif line.startswith("action"):
            if not states:
                raise InputError("expected 'state' before 'action'", file, n, 1)
            match = _ACTION.match(line)
            if not match:
                raise InputError("expected 'action <name> [<rewards>]'", file, n, 1)
            actions[-1].append((match.group(1), [], n))
        else:
            match = _TRANSITION.match(line)
            if not match or not states or not actions[-1]:
                raise InputError(f"expected 'state', 'action' or '<target> : <probability>', "
                                 f"found {line[:40]!r}", file, n, 1)
            actions[-1][-1][1].append((_number(match.group(1), n, file),
                                       _probability(match.group(2), n, file)))
    return _model(states, actions, kind, header, file)


def _split_header(lines: list[tuple[int, str]], file: str):
    """The header entries, key -> (value, line), and the lines after ``@model``; a header
    without a value on its own line takes the next line (``@nr_states`` then ``15``)."""
    header: dict[str, tuple[str, int]] = {}
    key = ""
    for i, (n, line) in enumerate(lines):
        if line == "@model":
            return header, lines[i + 1:]
        if line.startswith("@"):
            key, _, value = line.partition(":") if ":" in line else line.partition(" ")
            key = key.strip()
            if key not in _HEADERS:
                raise InputError(f"unknown header {key!r}", file, n, 1)
            header[key] = (value.strip(), n)
        elif key and not header[key][0]:
            header[key] = (line, n)
    raise InputError("expected '@model' before the states", file, lines[-1][0] if lines else 1, 1)


def _state(line: str, n: int, expected: int, kind: str, file: str):
    match = _STATE.match(line)
    if not match:
        raise InputError("expected 'state <id> {<observation>} [<rewards>] [init] [labels]'",
                         file, n, 1)
    if _number(match.group(1), n, file) != expected:
        raise InputError(f"expected state {expected} (states are numbered in order), found "
                         f"state {match.group(1)}", file, n, 1)
    if kind == "POMDP" and match.group(3) is None:
        raise InputError("expected an observation '{<id>}' after the state id", file, n, 1)
    observation = _number(match.group(3), n, file) if match.group(3) is not None else None
    return expected, observation, match.group(5).split()


def _number(text: str, n: int, file: str) -> int:
    """A state, observation or count (ASCII digits); more than 1000 digits is refused."""
    if len(text.lstrip("0")) > _MAX_DIGITS:
        raise InputError(f"number of {len(text)} digits, expected at most {_MAX_DIGITS} digits",
                         file, n, 1)
    return int(text.lstrip("0") or "0")


def _probability(text: str, n: int, file: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"expected a probability, found {text!r}", file, n, 1) from None
    if not 0 <= value <= 1:
        raise InputError(f"probability {text} is not between 0 and 1", file, n, 1)
    return value


def _model(states, actions, kind: str, header, file: str) -> ExplicitModel:
    n = len(states)
    if n == 0:
        raise InputError("the model has no states", file)
    _check_count(header, "@nr_states", n, "states", file)
    _check_count(header, "@nr_choices", sum(map(len, actions)), "choices", file)
    initial = [s for s, _, labels in states if "init" in labels]
    if len(initial) != 1:
        raise InputError(f"expected exactly one initial state ('init'), found {len(initial)}",
                         file)
    names: list[str] = []
    for row in actions:
        for name, _, _ in row:
            if name not in names:
                names.append(name)
    transitions = []
    for s, row in enumerate(actions):
        by_name = {}
        for name, dist, line in row:
            if name in by_name:
                raise InputError(f"action {name} of state {s} is given twice", file, line, 1)
            if not dist:
                raise InputError(f"action {name} of state {s} has no transitions", file, line, 1)
            if abs(sum(p for _, p in dist) - 1) > _TOLERANCE:
                raise InputError(f"the probabilities of action {name} of state {s} sum to "
                                 f"{sum(p for _, p in dist):g}, expected 1", file, line, 1)
            bad = [t for t, _ in dist if not 0 <= t < n]
            if bad:
                raise InputError(f"state {bad[0]} does not exist (the model has {n} states)",
                                 file, line, 1)
            merged: dict[int, float] = {}
            for t, p in dist:
                merged[t] = merged.get(t, 0.0) + p
            by_name[name] = tuple(sorted((t, p) for t, p in merged.items() if p > 0))
        if not by_name:
            raise InputError(f"state {s} has no action", file)
        transitions.append(tuple(by_name.get(name, ()) for name in names))
    observation_ids = [obs if obs is not None else s for s, obs, _ in states]
    ids = sorted(set(observation_ids))
    _check_actions_per_observation(actions, observation_ids, file)
    labels: dict[str, set[int]] = {}
    for s, _, state_labels in states:
        for label in state_labels:
            labels.setdefault(label, set()).add(s)
    return ExplicitModel(
        name=Path(file).stem, states=tuple(str(s) for s in range(n)), actions=tuple(names),
        observations=tuple(str(z) for z in ids),
        observation=tuple(ids.index(z) for z in observation_ids), initial=initial[0],
        transitions=tuple(transitions),
        labels={name: frozenset(members) for name, members in labels.items()},
        variables=("state",), valuations=tuple((s,) for s in range(n)))


def _check_count(header: dict[str, tuple[str, int]], key: str, found: int, what: str,
                 file: str) -> None:
    """The count a header such as ``@nr_states`` announces must be the one found."""
    if key not in header:
        return
    value, line = header[key]
    if not ascii_digits(value):
        raise InputError(f"expected a number after {key}, found {value[:40]!r}", file, line, 1)
    announced = _number(value, line, file)
    if announced != found:
        raise InputError(f"{key} announces {announced} {what}, but the model has {found}",
                         file, line, 1)


def _check_actions_per_observation(actions, observation_ids, file: str) -> None:
    seen: dict[int, tuple[int, frozenset[str]]] = {}
    for s, row in enumerate(actions):
        names = frozenset(name for name, _, _ in row)
        z = observation_ids[s]
        if z in seen and seen[z][1] != names:
            other, other_names = seen[z]
            raise InputError(f"states {other} and {s} have observation {z} but different actions "
                             f"({', '.join(sorted(other_names))} vs {', '.join(sorted(names))})",
                             file)
        seen.setdefault(z, (s, names))
