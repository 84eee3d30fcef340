"""Controllers for people: a compact text form, and the short observation names it shares with
the DOT output (``controller_dot.py``).

The text form lists, per node, its label (a comment), the action(s) it plays (with their
weights, where it has them) and, per action, where each observation leads, observations that
lead to the same next nodes on one line::

    controller of "maze": 4 nodes, initial node 0
    observations:
      o1 = "x=0, y=1"
      o2 = "x=1, y=1"
    node 0  (Y={s0})
      plays east
      east: o1 -> 1; o2 -> 2
    node 1  (Y={s1, s2})
      plays north 0.9, south 0.1
      north: o1, o2 -> 1
      south: o1 -> 0 or 3

``a -> 0 or 3`` means the next node is chosen uniformly among 0 and 3.  Observation names
longer than :data:`SHORT_NAME` characters (or containing separators) are written o1, o2, ...
(numbered in sorted order of the names the controller uses) with the legend after the first
line; otherwise they are written as they are and there is no legend.
"""

from __future__ import annotations

from collections import defaultdict

from .ir import Controller

SHORT_NAME = 12
"""Observation names up to this long (without ``,``, ``;``, ``-`` or spaces) are kept."""


def observation_names(controller: Controller) -> dict[str, str]:
    """Observation name -> how the text and DOT forms write it (module docstring)."""
    used = sorted({z for _, _, z in controller.update})
    if all(len(z) <= SHORT_NAME and not any(c in z for c in ",;- >\"") and z for z in used):
        return {z: z for z in used}
    return {z: f"o{i + 1}" for i, z in enumerate(used)}


def legend(names: dict[str, str]) -> list[str]:
    """The ``o1 = "x=0, y=1"`` entries of abbreviated names (empty when none is).  When the
    names are valuations of the same variables (``a=1, b=2``), the assignments that every one
    of them shares come first, once (``every observation: a=1``), and the entries list the
    others only; of the Boolean variables that differ, an entry names those that are true
    (``o3 = "x=2, door"``: door=true, every other such variable false)."""
    shown = [(short, z) for z, short in sorted(names.items(), key=lambda kv: short_key(kv[1]))
             if short != z]
    if not shown:
        return []
    rest, common = _without_common([z for _, z in shown])
    lines = [f"every observation: {common}"] if common else []
    return lines + [f'{short} = "{rest[z]}"' for short, z in shown]


def _without_common(names: list[str]) -> tuple[dict[str, str], str]:
    """name -> the name without the assignments all names share, and those shared ones (as
    the names write them); the names as they are when they are not alike valuations."""
    parts = [z.split(", ") for z in names]
    keys = [x.split("=", 1)[0] for x in parts[0]]
    alike = len(names) > 1 and all(
        len(p) == len(keys) and all("=" in x for x in p) and
        [x.split("=", 1)[0] for x in p] == keys for p in parts)
    if not alike:
        return {z: z for z in names}, ""
    keep = [i for i in range(len(keys)) if len({p[i] for p in parts}) > 1]
    common = ", ".join(parts[0][i] for i in range(len(keys)) if i not in keep)
    flags = {i for i in keep if {p[i].split("=", 1)[1] for p in parts} == {"true", "false"}}
    if flags:
        common = (common + "; " if common else "") + \
            f"of {', '.join(keys[i] for i in sorted(flags))}: the true ones"

    def short(p: list[str]) -> str:
        shown = [keys[i] if i in flags else p[i] for i in keep
                 if i not in flags or p[i].endswith("=true")]
        return ", ".join(shown) or "none true"
    return {z: short(p) for z, p in zip(names, parts)}, common


def short_key(short: str) -> tuple[int, str]:
    return (int(short[1:]), short) if short[1:].isdigit() else (0, short)


def node_moves(controller: Controller, m: int, names: dict[str, str]) -> dict[str, list[str]]:
    """Action -> the groups ``o1, o2 -> 1`` of node m (observations in the order of their
    short names, groups in the order of their first observation)."""
    grouped: dict[str, dict[tuple[int, ...], list[str]]] = defaultdict(dict)
    for (node, action, z), nxt in sorted(controller.update.items(),
                                         key=lambda kv: (kv[0][1], short_key(names[kv[0][2]]))):
        if node == m:
            grouped[action].setdefault(tuple(sorted(nxt)), []).append(names[z])
    return {action: [f"{', '.join(obs)} -> {' or '.join(map(str, nxt))}"
                     for nxt, obs in groups.items()]
            for action, groups in sorted(grouped.items())}


def plays(controller: Controller, m: int) -> str:
    """'north 0.9, south 0.1' (weights rounded to 3 digits) or 'east, west' (uniform)."""
    acts = sorted(controller.actions[m])
    weights = controller.weights[m] if controller.weights is not None else None
    if weights is None or len(set(weights[a] for a in acts)) <= 1:
        return ", ".join(acts)
    total = sum(weights[a] for a in acts)
    return ", ".join(f"{a} {weights[a] / total:.3g}" for a in acts)


def show_controller(controller: Controller, model: str) -> str:
    """The text form (module docstring), ending in a newline."""
    names = observation_names(controller)
    initial = sorted(controller.initial)
    count = controller.num_nodes
    lines = [f'controller of "{model}": {count} node{"s" if count != 1 else ""}, initial '
             f'node{"s" if len(initial) > 1 else ""} {", ".join(map(str, initial))}']
    entries = legend(names)
    if entries:
        lines.append("observations:")
        lines.extend(f"  {entry}" for entry in entries)
    for m in range(count):
        label = controller.labels[m]
        lines.append(f"node {m}" + (f"  ({label})" if label else ""))
        lines.append(f"  plays {plays(controller, m)}")
        for action, groups in node_moves(controller, m, names).items():
            lines.append(f"  {action}: " + "; ".join(groups))
    return "\n".join(lines) + "\n"
