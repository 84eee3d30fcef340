"""Independent controller checker (ALGORITHM.md section 7.3).

Given the *original* parity POMDP G and a finite-state controller C (section 7.2), decide whether
C is almost-sure winning, using Fact MC: C wins iff every bottom SCC of the support graph of
G|C that is reachable from an initial configuration has an even minimum priority.

This module deliberately shares no code with the solver: it imports only :mod:`frontend.ir`
and the standard library, so it can referee controllers produced by any tool.

Configurations are pairs (s, m) of a state and a node, numbered densely in BFS order. The edge
relation is

    (s, m) -> (s', m')   iff   exists a in act(m):  s' in Succ(s, a)  and  m' in upd(m, a, O(s')).
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

from almostsure.frontend.ir import Controller, ExplicitPomdp

Config = tuple[str, int]
"""A configuration as reported to the user: (state name, node index)."""


@dataclass(frozen=True)
class CheckResult:
    """Outcome of :func:`check_controller`.

    ``configurations`` counts the reachable (state, node) pairs (on an ill-formed controller:
    those discovered before the violation), ``bottom_sccs`` the reachable bottom SCCs (0 on an
    ill-formed controller).  On rejection by Fact MC, ``bad_scc`` lists one bad bottom SCC
    (sorted by state index, then node), ``bad_priority`` is its odd minimum priority, and
    ``path`` is a shortest path of configurations from an initial one into it; on an
    ill-formed controller ``path`` leads to the configuration where the violation occurs.
    """

    ok: bool
    message: str
    configurations: int
    bottom_sccs: int
    bad_scc: tuple[Config, ...] = ()
    path: tuple[Config, ...] = ()
    bad_priority: int | None = None

    def explain(self) -> str:
        """Multi-line text: the message, then the bad bottom SCC and the path, if any."""
        lines = [self.message]
        if self.bad_scc:
            lines.append(f"bad bottom SCC (minimum priority {self.bad_priority}):")
            lines.extend(f"  {_show(c)}" for c in self.bad_scc)
        if self.path:
            target = "the bad bottom SCC" if self.bad_scc else "the violation"
            lines.append(f"path from an initial configuration to {target}:")
            lines.extend(f"  {_show(c)}" for c in self.path)
        return "\n".join(lines)


def _show(config: Config) -> str:
    """Render a configuration as ``(state, node)``."""
    return f"({config[0]}, {config[1]})"


class _IllFormed(Exception):
    """A well-formedness violation found at configuration ``where`` (a BFS id, or -1)."""

    def __init__(self, message: str, where: int) -> None:
        super().__init__(message)
        self.message = message
        self.where = where


@dataclass
class _Graph:
    """The reachable support graph of G|C in compressed sparse row form.

    Configuration i is (state[i], node[i]); its successors are edges[start[i]:start[i+1]];
    parent[i] is its BFS predecessor (-1 for an initial configuration).
    """

    state: list[int]
    node: list[int]
    parent: list[int]
    start: list[int]
    edges: list[int]


def check_controller(pomdp: ExplicitPomdp, controller: Controller) -> CheckResult:
    """Check ``controller`` on ``pomdp`` by bottom SCCs (ALGORITHM.md section 7.3).

    Accept iff the controller is well formed and every reachable bottom SCC C of G|C has
    min { p(s) | (s, m) in C } even.
    """
    graph = _Graph([], [], [], [0], [])
    try:
        _explore(pomdp, controller, graph)
    except _IllFormed as bad:
        path = _path_to(pomdp, graph, bad.where) if bad.where >= 0 else ()
        return CheckResult(False, "controller rejected: " + bad.message, len(graph.state), 0,
                           path=path)
    bottoms = _bottom_sccs(graph.start, graph.edges)
    n = len(graph.state)
    minima = [min(pomdp.priority[graph.state[i]] for i in scc) for scc in bottoms]
    bad = [(min(scc), p, scc) for scc, p in zip(bottoms, minima) if p % 2 == 1]
    if not bad:
        return CheckResult(True, f"controller accepted: {n} reachable configurations, "
                                 f"{len(bottoms)} bottom SCCs, all with even minimum priority",
                           n, len(bottoms))
    entry, p, scc = min(bad)        # the bad bottom SCC closest to the initial configurations
    members = sorted(scc, key=lambda i: (graph.state[i], graph.node[i]))
    message = (f"controller rejected: a reachable bottom SCC has odd minimum priority {p} "
               f"(size {len(scc)}, entered at {_show(_config(pomdp, graph, entry))})")
    return CheckResult(False, message, n, len(bottoms),
                       bad_scc=tuple(_config(pomdp, graph, i) for i in members),
                       path=_path_to(pomdp, graph, entry), bad_priority=p)


def _config(pomdp: ExplicitPomdp, graph: _Graph, i: int) -> Config:
    """Configuration i as (state name, node)."""
    return pomdp.states[graph.state[i]], graph.node[i]


def _path_to(pomdp: ExplicitPomdp, graph: _Graph, i: int) -> tuple[Config, ...]:
    """The BFS-tree path (a shortest path) from an initial configuration to configuration i."""
    path = []
    while i >= 0:
        path.append(_config(pomdp, graph, i))
        i = graph.parent[i]
    return tuple(reversed(path))


def _node_list(nodes: Collection[int], num_nodes: int, what: str) -> list[int]:
    """The sorted node indices of ``nodes``; raise :class:`_IllFormed` on an empty set or on an
    index outside 0 .. num_nodes-1 (``what`` names the set in the message)."""
    if not nodes:
        raise _IllFormed(f"{what} is empty", -1)
    for m in nodes:
        if not isinstance(m, int) or isinstance(m, bool) or not 0 <= m < num_nodes:
            raise _IllFormed(f"{what} contains {m!r}, which is not a node "
                             f"(the controller has {num_nodes} nodes)", -1)
    return sorted(nodes)


def _explore(pomdp: ExplicitPomdp, controller: Controller, graph: _Graph) -> None:
    """Fill ``graph`` with the configurations reachable from {(s0, m) | m initial}, by BFS.

    Checks well-formedness on the way, in BFS order (actions in model order, successor states
    by increasing index), and raises :class:`_IllFormed` at the first violation:
    act(m) = {} or an unknown action, or upd(m, a, O(s')) undefined, empty or not a node set.
    """
    num_states, num_obs = pomdp.num_states, len(pomdp.observations)
    action_index = {a: i for i, a in enumerate(pomdp.actions)}
    succ = [[sorted(row) for row in rows] for rows in pomdp.successors]
    obs = pomdp.observation
    state, node, parent = graph.state, graph.node, graph.parent
    start, edges = graph.start, graph.edges
    ids: dict[int, int] = {}                     # m * |S| + s  ->  configuration id
    # moves[m]: for each a in act(m), (a, name, per-observation cache of upd(m, a, z))
    moves: list[list[tuple[int, str, list[list[int] | None]]] | None] = \
        [None] * controller.num_nodes

    for m in _node_list(controller.initial, controller.num_nodes, "the set of initial nodes"):
        ids[m * num_states + pomdp.initial] = len(state)
        state.append(pomdp.initial)
        node.append(m)
        parent.append(-1)
    i, n = 0, len(state)
    while i < n:
        s, m = state[i], node[i]
        row = moves[m]
        if row is None:
            row = moves[m] = [(a, name, [None] * num_obs)
                              for a, name in _node_moves(controller, m, action_index, i)]
        out: set[int] = set()
        for a, name, upd_of in row:
            for t in succ[s][a]:
                upd = upd_of[obs[t]]
                if upd is None:
                    upd = upd_of[obs[t]] = _update(pomdp, controller, m, name, s, t, i)
                for m2 in upd:
                    j = ids.setdefault(m2 * num_states + t, n)
                    if j == n:
                        state.append(t)
                        node.append(m2)
                        parent.append(i)
                        n += 1
                    out.add(j)
        edges.extend(out)
        start.append(len(edges))
        i += 1


def _node_moves(controller: Controller, m: int, action_index: dict[str, int],
                where: int) -> list[tuple[int, str]]:
    """act(m) as (model action index, name) pairs in model order; reject an empty or unknown
    action set at configuration ``where``."""
    acts = controller.actions[m]
    if not acts:
        raise _IllFormed(f"node {m} has no action", where)
    unknown = sorted(a for a in acts if a not in action_index)
    if unknown:
        raise _IllFormed(f"node {m} plays action {unknown[0]!r}, which the model does not have",
                         where)
    return sorted((action_index[a], a) for a in acts)


def _update(pomdp: ExplicitPomdp, controller: Controller, m: int, action: str, s: int, t: int,
            where: int) -> list[int]:
    """upd(m, action, O(t)) as a sorted list of nodes, needed because ``action`` leads from
    state s to state t; reject it at configuration ``where`` if undefined, empty or invalid."""
    z = pomdp.observations[pomdp.observation[t]]
    what = f"upd(node {m}, action {action}, observation {z})"
    context = f"needed when action {action} leads from state {pomdp.states[s]} to state " \
              f"{pomdp.states[t]}"
    nodes = controller.update.get((m, action, z))
    if nodes is None:
        raise _IllFormed(f"{what} is undefined, {context}", where)
    try:
        return _node_list(nodes, controller.num_nodes, what)
    except _IllFormed as bad:
        raise _IllFormed(f"{bad.message}, {context}", where) from None


def _bottom_sccs(start: list[int], edges: list[int]) -> list[list[int]]:
    """The bottom SCCs of the graph (start, edges), by an iterative Tarjan.

    Tarjan completes SCCs in reverse topological order, so an edge v -> w leaves the SCC of v
    iff, when the DFS looks at it (or returns from w), w's SCC is already complete; ``leaves``
    marks such v, and an SCC is bottom iff none of its members is marked.  The DFS call stack
    is explicit (``call`` holds vertices, ``pos`` the position of their next edge), so the
    depth is unbounded.
    """
    n = len(start) - 1
    index = [-1] * n
    low = [0] * n
    comp = [-1] * n
    leaves = [False] * n
    stack: list[int] = []
    bottoms: list[list[int]] = []
    counter = num_comps = 0
    for root in range(n):
        if index[root] >= 0:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        call, pos = [root], [start[root]]
        while call:
            v, p, end = call[-1], pos[-1], start[call[-1] + 1]
            while p < end:
                w = edges[p]
                p += 1
                if index[w] < 0:                    # tree edge: descend into w (below)
                    break
                if comp[w] < 0:                     # w is on the Tarjan stack: same SCC
                    if index[w] < low[v]:
                        low[v] = index[w]
                else:                               # w's SCC is complete: v's is not bottom
                    leaves[v] = True
            else:                                   # all edges of v done: return from v
                call.pop()
                pos.pop()
                if low[v] == index[v]:
                    bottom = _pop_scc(stack, v, comp, num_comps, leaves)
                    if bottom is not None:
                        bottoms.append(bottom)
                    num_comps += 1
                if call:
                    u = call[-1]
                    if comp[v] >= 0:
                        leaves[u] = True
                    elif low[v] < low[u]:
                        low[u] = low[v]
                continue
            pos[-1] = p
            index[w] = low[w] = counter
            counter += 1
            stack.append(w)
            call.append(w)
            pos.append(start[w])
    return bottoms


def _pop_scc(stack: list[int], root: int, comp: list[int], number: int,
             leaves: list[bool]) -> list[int] | None:
    """Pop the SCC of ``root`` off the Tarjan stack, giving its members component ``number``;
    return the members if the SCC is bottom (no member has a leaving edge), else None."""
    members = []
    bottom = True
    while True:
        w = stack.pop()
        comp[w] = number
        members.append(w)
        bottom = bottom and not leaves[w]
        if w == root:
            return members if bottom else None
