"""Certificates as plain data (dicts, lists, strings) and back: the content of the
``almostsure-certificate/1`` file (schema in the README; frontend/controller_json.py reads
and writes the JSON text).

A set of states is a list of cubes; a cube maps a state group to a bit pattern, most
significant bit first, ``0``/``1`` a fixed bit and ``-`` either (a group left out is free).
For a PRISM variable ``x`` the group is ``v_x`` and holds x minus the lower bound of its
range (a Boolean: one bit, 1 for true).
"""

from __future__ import annotations

from typing import Any

from . import backend
from .backend import Bdd
from .certificate import Block, Certificate
from .compile import SymbolicPomdp

FORMAT = "almostsure-certificate/1"


def to_plain(m: SymbolicPomdp, cert: Certificate, model_name: str) -> dict[str, Any]:
    """The certificate of ``m`` as plain data."""
    obs, act = m.observations, m.actions

    def states(u: Bdd) -> list[dict[str, str]]:
        return [_cube(m, path) for path in backend.cubes(u)]

    return {
        "format": FORMAT,
        "model": model_name,
        "objective": cert.objective,
        "memory": "belief support",
        "groups": {g: len(m.enc.bits(g)) for g in m.state},
        "actions": list(act),
        "observations": list(obs),
        "winning": [{"observation": obs[c], "supports": [states(u) for u in family]}
                    for c, family in enumerate(cert.region) if family],
        "allowed": [{"observation": obs[c], "action": act[a],
                     "supports": [states(u) for u in family]}
                    for (c, a), family in sorted(cert.allowed.items()) if family],
        "blocks": [{"observation": obs[b.cls], "Y": states(b.y), "P": states(b.p),
                    "rank": b.rank, "action": None if b.action is None else act[b.action],
                    "parent": b.parent} for b in cert.blocks],
    }


def _cube(m: SymbolicPomdp, path: dict[str, bool]) -> dict[str, str]:
    cube = {}
    for group in m.state:
        pattern = "".join("-" if b not in path else "1" if path[b] else "0"
                          for b in m.enc.bits(group))
        if set(pattern) != {"-"}:
            cube[group] = pattern
    return cube


class DataError(ValueError):
    """Plain data that is not a certificate of this model (the message says where)."""


def from_plain(m: SymbolicPomdp, data: Any) -> Certificate:
    """The certificate that ``data`` describes, on the manager of ``m``."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise DataError(f"expected an object with \"format\": \"{FORMAT}\"")
    if data.get("objective") not in ("reach", "buchi"):
        raise DataError('"objective" must be "reach" or "buchi"')
    obs = {name: c for c, name in enumerate(m.observations)}
    act = {name: a for a, name in enumerate(m.actions)}

    def lookup(table: dict[str, int], name: Any, what: str, where: str) -> int:
        if name not in table:
            raise DataError(f"{where}: unknown {what} {name!r}")
        return table[name]

    def entries(key: str) -> list[Any]:
        value = data.get(key)
        if not isinstance(value, list) or not all(isinstance(e, dict) for e in value):
            raise DataError(f'"{key}" must be a list of objects')
        return value

    region: list[list[Bdd]] = [[] for _ in m.observations]
    for i, entry in enumerate(entries("winning")):
        where = f"winning[{i}]"
        c = lookup(obs, entry.get("observation"), "observation", where)
        region[c] += _family(m, entry.get("supports"), where)
    allowed: dict[tuple[int, int], tuple[Bdd, ...]] = {}
    for i, entry in enumerate(entries("allowed")):
        where = f"allowed[{i}]"
        key = (lookup(obs, entry.get("observation"), "observation", where),
               lookup(act, entry.get("action"), "action", where))
        allowed[key] = allowed.get(key, ()) + tuple(_family(m, entry.get("supports"), where))
    blocks = []
    for i, entry in enumerate(entries("blocks")):
        where = f"blocks[{i}]"
        rank, parent, action = entry.get("rank"), entry.get("parent"), entry.get("action")
        if not isinstance(rank, int) or isinstance(rank, bool) or rank < 0:
            raise DataError(f"{where}: \"rank\" must be a natural number")
        if parent is not None and (not isinstance(parent, int) or isinstance(parent, bool)):
            raise DataError(f"{where}: \"parent\" must be a block number or null")
        blocks.append(Block(lookup(obs, entry.get("observation"), "observation", where),
                            _states(m, entry.get("Y"), f"{where}.Y"),
                            _states(m, entry.get("P"), f"{where}.P"), rank,
                            None if action is None else lookup(act, action, "action", where),
                            parent))
    return Certificate(data["objective"], tuple(tuple(f) for f in region), allowed,
                       tuple(blocks))


def _family(m: SymbolicPomdp, value: Any, where: str) -> list[Bdd]:
    if not isinstance(value, list):
        raise DataError(f'{where}: "supports" must be a list of sets of states')
    return [_states(m, u, f"{where}.supports[{k}]") for k, u in enumerate(value)]


def _states(m: SymbolicPomdp, value: Any, where: str) -> Bdd:
    """A list of cubes as a BDD (within the model's states)."""
    if not isinstance(value, list) or not all(isinstance(c, dict) for c in value):
        raise DataError(f"{where}: expected a list of cubes (objects of bit patterns)")
    bdd = m.enc.bdd
    u = bdd.false
    for k, cube in enumerate(value):
        assignment: dict[str, bool] = {}
        for group, pattern in cube.items():
            if group not in m.state:
                raise DataError(f"{where}[{k}]: unknown state group {group!r}")
            names = m.enc.bits(group)
            if not isinstance(pattern, str) or len(pattern) != len(names) \
                    or set(pattern) - set("01-"):
                raise DataError(f"{where}[{k}]: the pattern of {group} must be {len(names)} "
                                "characters 0, 1 or -")
            assignment.update((b, ch == "1") for b, ch in zip(names, pattern) if ch != "-")
        u |= bdd.cube(assignment)
    return u & m.states
