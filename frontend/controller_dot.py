"""Controllers as Graphviz DOT that fits a screen.

One box per node (its number, the action(s) it plays and, shortened, its label: the support
and guess it was made from); one edge per (node, next node) pair, whatever the actions and
observations that lead there, labelled with one line per action: ``east: o1, o2`` (the
observations after which that action leads from the node to the next one; ``*`` when it is
every observation the node has an update for after that action).  Long observation names are
abbreviated o1, o2, ... as in the text form (``controller_text.py``) and a legend box lists
them.  The graph asks Graphviz to scale the drawing down to :data:`PAGE` inches (a screen),
laid out left to right, or top to bottom when the controller is deeper (breadth-first levels
from the initial nodes) than twice as wide (nodes on its widest level): long chains then run
down the screen rather than off it.
"""

from __future__ import annotations

from collections import defaultdict

from .controller_text import short_key, legend, observation_names, plays
from .ir import Controller

LABEL_WIDTH = 40
PAGE = "13,8"
"""Graphviz ``size``: the drawing is scaled down to fit 13 x 8 inches."""


def _quote(text: str) -> str:
    """A DOT string literal; line breaks become DOT's own \\n escape (\\l: left-justified)."""
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{escaped}"'


def _short(text: str) -> str:
    return text if len(text) <= LABEL_WIDTH else text[:LABEL_WIDTH - 1] + "…"


def edge_labels(controller: Controller, names: dict[str, str]) -> dict[tuple[int, int], list[str]]:
    """(node, next node) -> the lines ``action: o1, o2`` of the merged edge (module
    docstring), actions sorted by name, observations by short name."""
    after: dict[tuple[int, str], set[str]] = defaultdict(set)
    for (m, action, z) in controller.update:
        after[(m, action)].add(z)
    leads: dict[tuple[int, int], dict[str, list[str]]] = defaultdict(lambda: defaultdict(list))
    for (m, action, z), nxt in controller.update.items():
        for n in nxt:
            leads[(m, n)][action].append(z)
    labels = {}
    for (m, n), by_action in leads.items():
        lines = []
        for action in sorted(by_action):
            obs = by_action[action]
            if len(obs) > 1 and set(obs) == after[(m, action)]:
                lines.append(f"{action}: *")
            else:
                lines.append(f"{action}: " + ", ".join(sorted((names[z] for z in obs),
                                                             key=short_key)))
        labels[(m, n)] = lines
    return labels


def _shape(controller: Controller) -> tuple[int, int]:
    """(levels, average nodes per level) of the layered drawing Graphviz makes: the levels
    are those of the longest path from the initial nodes once the edges that close a cycle
    of the depth-first search are left out (as dot does to rank a graph with cycles)."""
    succ: dict[int, list[int]] = defaultdict(list)
    for (m, _, _), nxt in sorted(controller.update.items()):
        succ[m].extend(n for n in sorted(nxt) if n not in succ[m])
    state: dict[int, int] = {}              # 1 on the DFS stack, 2 finished
    finished: list[int] = []
    forward: dict[int, list[int]] = defaultdict(list)
    for root in sorted(controller.initial):
        if root in state:
            continue
        state[root] = 1
        stack = [(root, iter(succ[root]))]
        while stack:
            m, it = stack[-1]
            for n in it:
                if state.get(n) == 1:
                    continue                # closes a cycle: left out
                forward[m].append(n)
                if n not in state:
                    state[n] = 1
                    stack.append((n, iter(succ[n])))
                    break
            else:
                state[m] = 2
                finished.append(m)
                stack.pop()
    level = {m: 0 for m in controller.initial}
    for m in reversed(finished):            # a topological order of the forward edges
        for n in forward[m]:
            level[n] = max(level.get(n, 0), level.get(m, 0) + 1)
    depth = max(level.values(), default=0) + 1
    return depth, max(1, round(len(level) / depth))


def controller_to_dot(controller: Controller, model: str) -> str:
    """DOT text of the controller (deterministic order)."""
    names = observation_names(controller)
    depth, width = _shape(controller)
    lines = [f"digraph {_quote('controller: ' + model)} {{",
             f'  rankdir={"TB" if depth > 2 * width else "LR"}; size="{PAGE}"; ratio=compress;',
             '  node [shape=box, fontname="Helvetica", fontsize=10];',
             '  edge [fontname="Helvetica", fontsize=9];',
             "  start [shape=point];"]
    for m in sorted(controller.initial):
        lines.append(f"  start -> n{m};")
    for m in range(controller.num_nodes):
        label = f"{m}: plays {plays(controller, m)}"
        if controller.labels[m]:
            label += "\n" + _short(controller.labels[m])
        lines.append(f"  n{m} [label={_quote(label)}];")
    for (m, n), text in sorted(edge_labels(controller, names).items()):
        lines.append(f"  n{m} -> n{n} [label={_quote(chr(10).join(text))}];")
    entries = legend(names)
    if entries:
        lines.append(f"  legend [shape=note, label={_quote(chr(10).join(entries))}];")
    lines.append("}")
    return "\n".join(lines) + "\n"
