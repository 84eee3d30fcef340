"""Emerson–Lei to min-even parity via the Zielonka tree (LTL.md 3.2 step 6).

**Zielonka tree** of an EL condition acc over a finite set C of colours (Zielonka 1998;
Casares, Colcombet & Fijalkow, ICALP 2021).  Write acc(S) for "acc holds when exactly the
colours in S are seen infinitely often".  The root is labelled C; the children of a node
labelled X are the *maximal* sets Y ⊊ X with acc(Y) != acc(X), in a fixed order (larger sets
first, then by their sorted colours).  Along a branch acc alternates, so a node's acceptance
is acc(C) at even depths and its negation at odd depths.

**ZT-parity automaton.**  Its states are pairs (q, l) with q an EL state and l a leaf; the
start is (q0, leftmost leaf).  On an EL edge q -sigma/S-> q' (S the colours of the edge):

* n is the *deepest* node on the branch from the root to l whose label contains **all** of
  S (S ⊆ label(n); the root qualifies, and for S = ∅ n is l itself);
* the edge gets priority depth(n) + (0 if acc(C) else 1), so even priorities are the
  accepting nodes and the root's acceptance sits at 0 or 1;
* if n = l the leaf stays; otherwise let m be the child of n on l's branch: the new leaf is
  the leftmost leaf below the child of n that follows m, cyclically.

Why S ⊆ label(n) (and not "some colour of S"): the condition depends on the *union* U of
the colour sets seen infinitely often, and a node can stand for U only if it contains every
colour the run shows.  Correctness: let d be the least level (depth of n) seen infinitely
often.  An edge of level l keeps the branch's nodes at depth <= l, so from some point on the
node N at depth d of the branch is fixed; every later edge has S ⊆ label(some node below N),
so U ⊆ label(N).  If N is a leaf, every subset of label(N) has N's acceptance.  Otherwise the
level-d edges move cyclically through all children of N; if U were inside some child m, then
once the branch reaches m no edge could leave it, and level d would stop.  So U ⊆ label(N)
lies in no child, hence (maximality of the children) acc(U) = acc(label(N)), whose parity is
that of depth d (acceptance alternates along a branch).  This is also the rule of Spot's
``zielonka_tree::step`` (it subtracts the labels along the branch until the colours are
used up).  An edge without colours gets the leaf's own depth, which is right: a leaf L has
acc(∅) = acc(L) (∅ ⊊ L would otherwise lie below a child).

**Per-SCC trees** (the default): a run ends in one strongly connected component K of the EL
automaton and sees infinitely often only colours on edges inside K, so each non-trivial SCC
gets the tree of acc over the colours occurring inside it (often much smaller), with the
colours that lie on exactly the same edges of K merged into one (:func:`_merge_equal_colours`);
edges between
SCCs are taken finitely often: they go to the leftmost leaf of the target's tree and get an
arbitrary priority (the least priority used elsewhere).  ``per_scc=False`` gives the
single-tree construction of LTL.md exactly.

For a parity condition the tree is a chain and the priorities are those of the input (up to a
shift of one), so parity of any flavour (min/max, even/odd) passes through unchanged in size.
A tree has at most one more level than there are colours: k colours give at most k+1
priorities.  The number of leaves can be exponential (Rabin/Streett with k pairs: k! leaves).

Missing EL edges go to a rejecting sink (a state with a self-loop of priority 1 on every
letter).  The result is built over the given letters only, breadth first from the start: it
is deterministic, complete over those letters and has only reachable states.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterable, Mapping, Sequence

from almostsure.frontend.automata.emerson_lei import Acc, ELAutomaton, Letter, acc_colours, all_letters
from almostsure.frontend.automata.graph import strongly_connected_components
from almostsure.frontend.ir import Automaton

SINK_NAME = "sink"
"""Name of the rejecting sink state added for missing edges."""

REJECTING_SINK_PRIORITY = 1


@dataclass(frozen=True)
class ZielonkaTree:
    """A Zielonka tree (module docstring); nodes are numbered in preorder, the root is 0.

    ``labels[n]`` is the node's set of colours, ``children[n]`` its children in order,
    ``depth[n]`` its depth, ``leaves`` the leaves from left to right and ``accepting`` is
    acc(C) for the root label C.
    """

    labels: tuple[frozenset[int], ...]
    parent: tuple[int, ...]
    children: tuple[tuple[int, ...], ...]
    depth: tuple[int, ...]
    leaves: tuple[int, ...]
    accepting: bool

    @property
    def colours(self) -> frozenset[int]:
        """The root label C."""
        return self.labels[0]

    @property
    def height(self) -> int:
        """The largest depth of a node."""
        return max(self.depth)

    def leftmost_leaf(self, node: int = 0) -> int:
        """The leftmost leaf below ``node``."""
        while self.children[node]:
            node = self.children[node][0]
        return node

    def branch(self, leaf: int) -> list[int]:
        """The nodes from the root to ``leaf``."""
        path = [leaf]
        while self.parent[path[-1]] >= 0:
            path.append(self.parent[path[-1]])
        path.reverse()
        return path

    def priority(self, level: int) -> int:
        """The min-even priority of an edge whose deepest compatible node has depth
        ``level``."""
        return level if self.accepting else level + 1

    def step(self, leaf: int, colours: frozenset[int]) -> tuple[int, int]:
        """(new leaf, depth of n) for an edge with ``colours`` read at ``leaf`` (module
        docstring); ``colours`` must be a subset of the root label."""
        if not colours <= self.labels[0]:
            raise ValueError(f"ZielonkaTree.step: colours {sorted(colours)} not in the tree")
        branch = self.branch(leaf)
        level = len(branch) - 1
        while not colours <= self.labels[branch[level]]:
            level -= 1
        if level == len(branch) - 1:
            return leaf, level
        node, child = branch[level], branch[level + 1]
        siblings = self.children[node]
        following = siblings[(siblings.index(child) + 1) % len(siblings)]
        return self.leftmost_leaf(following), level


def zielonka_tree(acceptance: Acc, colours: Iterable[int]) -> ZielonkaTree:
    """The Zielonka tree of ``acceptance`` over the colour set ``colours`` (colours of the
    formula outside this set are never seen; colours in it that the formula does not mention
    are harmless)."""
    universe = frozenset(colours)
    cache: dict[frozenset[int], bool] = {}

    def acc(subset: frozenset[int]) -> bool:
        value = cache.get(subset)
        if value is None:
            value = cache[subset] = acceptance.holds(subset)
        return value

    labels: list[frozenset[int]] = []
    parent: list[int] = []
    depth: list[int] = []
    children: list[list[int]] = []

    def add(label: frozenset[int], up: int) -> int:
        labels.append(label)
        parent.append(up)
        depth.append(depth[up] + 1 if up >= 0 else 0)
        children.append([])
        return len(labels) - 1

    stack = [add(universe, -1)]
    while stack:
        node = stack.pop()
        kids = [add(label, node) for label in _maximal_flips(labels[node], acc)]
        children[node] = kids
        stack.extend(reversed(kids))
    order = _preorder(children)
    renumber = {old: new for new, old in enumerate(order)}
    new_children = tuple(tuple(renumber[c] for c in children[old]) for old in order)
    return ZielonkaTree(
        labels=tuple(labels[old] for old in order),
        parent=tuple(renumber[parent[old]] if parent[old] >= 0 else -1 for old in order),
        children=new_children,
        depth=tuple(depth[old] for old in order),
        leaves=tuple(n for n in range(len(order)) if not new_children[n]),
        accepting=acc(universe))


def _maximal_flips(label: frozenset[int],
                   acc: Callable[[frozenset[int]], bool]) -> list[frozenset[int]]:
    """The maximal Y ⊊ label with acc(Y) != acc(label), larger sets first, then by colours.

    Every such Y is reached from ``label`` by removing one colour at a time through sets
    with the acceptance of ``label`` (all sets strictly between Y and ``label`` have it, by
    maximality), so a search through those sets finds them all.
    """
    value = acc(label)
    seen = {label}
    stack = [label]
    found: list[frozenset[int]] = []
    while stack:
        current = stack.pop()
        for colour in sorted(current):
            smaller = current - {colour}
            if smaller in seen:
                continue
            seen.add(smaller)
            if acc(smaller) != value:
                found.append(smaller)
            else:
                stack.append(smaller)
    maximal = [y for y in found if not any(y < z for z in found)]
    maximal.sort(key=lambda y: (-len(y), sorted(y)))
    return maximal


def _preorder(children: list[list[int]]) -> list[int]:
    order: list[int] = []
    stack = [0]
    while stack:
        node = stack.pop()
        order.append(node)
        stack.extend(reversed(children[node]))
    return order


def to_parity(el: ELAutomaton, letters: Sequence[Letter] | None = None, *,
              per_scc: bool = True) -> Automaton:
    """The min-even parity automaton of ``el`` over ``letters`` (default: all 2^|aps|
    letters in the order of :func:`all_letters`), by the Zielonka tree (module docstring).

    The result reads ``letters[i]`` on ``step[q][i]``, is complete over ``letters``, has only
    reachable states, and accepts exactly the words over ``letters`` that ``el`` accepts.
    Letters must be distinct subsets of ``el.aps``.
    """
    alphabet = _check_letters(el, all_letters(el.aps) if letters is None else letters)
    if el.initial is None:
        return Automaton(el.aps, alphabet, 0,
                         (tuple((0, REJECTING_SINK_PRIORITY) for _ in alphabet),), (SINK_NAME,))
    relevant = acc_colours(el.acceptance)
    graph = _explore(el, alphabet, relevant)
    component = strongly_connected_components(
        [[t for t, _ in row] for row in graph.rows])
    merged: dict[int, Mapping[int, frozenset[int]]] = {}
    if per_scc:
        graph, merged = _merge_equal_colours(graph, component)
    trees = _trees(el, graph, component, per_scc, merged)
    return _product(el, alphabet, graph, component, trees, per_scc)


def _check_letters(el: ELAutomaton, letters: Sequence[Letter]) -> tuple[Letter, ...]:
    alphabet = tuple(frozenset(letter) for letter in letters)
    if len(set(alphabet)) != len(alphabet):
        raise ValueError("to_parity: repeated letter")
    aps = frozenset(el.aps)
    for letter in alphabet:
        if not letter <= aps:
            raise ValueError(f"to_parity: letter {sorted(letter)} has propositions outside "
                             f"{list(el.aps)}")
    return alphabet


@dataclass
class _Graph:
    """The reachable part of an EL automaton over an alphabet, with a sink for missing edges.

    ``states[i]`` is the EL state of local vertex i (None for the sink, which is last if
    present); ``rows[i][k] = (local target, relevant colours)`` on letter k.
    """

    states: list[int | None]
    rows: list[list[tuple[int, frozenset[int]]]]

    def is_sink(self, vertex: int) -> bool:
        return self.states[vertex] is None


def _explore(el: ELAutomaton, alphabet: tuple[Letter, ...], relevant: frozenset[int]) -> _Graph:
    assert el.initial is not None
    local = {el.initial: 0}
    states: list[int | None] = [el.initial]
    rows: list[list[tuple[int, frozenset[int]]]] = []
    sink = -1
    i = 0
    while i < len(states):
        q = states[i]
        row: list[tuple[int, frozenset[int]]] = []
        if q is None:
            row = [(i, frozenset())] * len(alphabet)
        else:
            for letter in alphabet:
                edge = el.step(q, letter)
                if edge is None:
                    if sink < 0:
                        sink = len(states)
                        states.append(None)
                    row.append((sink, frozenset()))
                    continue
                target, colours = edge
                if not 0 <= target < el.num_states:
                    raise ValueError(f"to_parity: edge from {q} to {target}, out of range")
                if target not in local:
                    local[target] = len(states)
                    states.append(target)
                row.append((local[target], frozenset(colours) & relevant))
        rows.append(row)
        i += 1
    return _Graph(states, rows)


@dataclass(frozen=True)
class _MergedAcc:
    """An acceptance condition over representative colours: each stands for the colours of
    ``classes[representative]``, which lie on exactly the same edges of one SCC."""

    acceptance: Acc
    classes: Mapping[int, frozenset[int]]

    def holds(self, colours: frozenset[int]) -> bool:
        return self.acceptance.holds(frozenset().union(*(self.classes[c] for c in colours)))


def _merge_equal_colours(graph: _Graph, component: list[int]
                         ) -> tuple[_Graph, dict[int, Mapping[int, frozenset[int]]]]:
    """Per SCC, the colours that lie on exactly the same edges inside it merged into one
    (the least), and the classes of the SCCs where some were merged.

    A run that ends in an SCC sees a colour infinitely often exactly when it takes one of the
    colour's edges inside that SCC infinitely often, so colours with the same edges there are
    seen infinitely often together and the condition cannot tell them apart: the tree over
    the representatives, with acc(S) read as acc(union of their classes), gives the same
    language.  Rabin and Streett conditions whose pairs share edges (a 10-pair condition on
    two edges: 10! leaves) shrink to the number of distinct edge sets.
    """
    edges: dict[int, dict[int, list[tuple[int, int]]]] = {}
    for v, row in enumerate(graph.rows):
        if graph.is_sink(v):
            continue
        for k, (target, colours) in enumerate(row):
            if component[target] == component[v]:
                for colour in colours:
                    edges.setdefault(component[v], {}).setdefault(colour, []).append((v, k))
    representative: dict[int, dict[int, int]] = {}
    classes: dict[int, Mapping[int, frozenset[int]]] = {}
    for comp, where in edges.items():
        groups: dict[tuple[tuple[int, int], ...], list[int]] = {}
        for colour, places in where.items():
            groups.setdefault(tuple(places), []).append(colour)
        if len(groups) == len(where):
            continue
        representative[comp] = {c: min(group) for group in groups.values() for c in group}
        classes[comp] = {min(group): frozenset(group) for group in groups.values()}
    if not classes:
        return graph, classes
    rows = []
    for v, row in enumerate(graph.rows):
        new = representative.get(component[v]) if not graph.is_sink(v) else None
        rows.append(row if new is None else [
            (t, frozenset(new[c] for c in colours)) if component[t] == component[v]
            else (t, colours) for t, colours in row])
    return _Graph(graph.states, rows), classes


def _trees(el: ELAutomaton, graph: _Graph, component: list[int], per_scc: bool,
           merged: Mapping[int, Mapping[int, frozenset[int]]]
           ) -> dict[int, ZielonkaTree | None]:
    """One tree per component (key: component number), or one for all (key -1); None for a
    component with no cycle, which needs no tree."""
    if not per_scc:
        colours = frozenset().union(*(c for v, row in enumerate(graph.rows)
                                      if not graph.is_sink(v) for _, c in row))
        return {-1: zielonka_tree(el.acceptance, colours)}
    inside: dict[int, set[int]] = {}
    for v, row in enumerate(graph.rows):
        if graph.is_sink(v):
            continue
        for target, colours in row:
            if component[target] == component[v]:
                inside.setdefault(component[v], set()).update(colours)
    trees: dict[int, ZielonkaTree | None] = {}
    for comp, seen in inside.items():
        acceptance = el.acceptance if comp not in merged else _MergedAcc(el.acceptance,
                                                                         merged[comp])
        trees[comp] = zielonka_tree(acceptance, seen)
    return trees


def _product(el: ELAutomaton, alphabet: tuple[Letter, ...], graph: _Graph, component: list[int],
             trees: dict[int, ZielonkaTree | None], per_scc: bool) -> Automaton:
    def tree_of(vertex: int) -> ZielonkaTree | None:
        return trees.get(-1 if not per_scc else component[vertex])

    def entry(vertex: int) -> tuple[int, int]:
        if graph.is_sink(vertex):
            return vertex, -1
        tree = tree_of(vertex)
        return vertex, tree.leftmost_leaf() if tree is not None else -1

    index: dict[tuple[int, int], int] = {}
    order: list[tuple[int, int]] = []

    def number(state: tuple[int, int]) -> int:
        if state not in index:
            index[state] = len(order)
            order.append(state)
        return index[state]

    number(entry(0))
    memo: dict[tuple[int, int, frozenset[int]], tuple[int, int]] = {}
    steps: list[list[list[int]]] = []
    transient: list[tuple[int, int]] = []
    i = 0
    while i < len(order):
        vertex, leaf = order[i]
        row: list[list[int]] = []
        if graph.is_sink(vertex):
            row = [[i, REJECTING_SINK_PRIORITY] for _ in alphabet]
        else:
            tree = tree_of(vertex)
            for k, (target, colours) in enumerate(graph.rows[vertex]):
                same = tree is not None and not graph.is_sink(target) and (
                    not per_scc or component[target] == component[vertex])
                if same:
                    assert tree is not None
                    key = (id(tree), leaf, colours)
                    if key not in memo:
                        memo[key] = tree.step(leaf, colours)
                    new_leaf, level = memo[key]
                    row.append([number((target, new_leaf)), tree.priority(level)])
                else:
                    row.append([number(entry(target)), -1])
                    transient.append((i, k))
        steps.append(row)
        i += 1
    used = [p for row in steps for _, p in row if p >= 0]
    filler = min(used) if used else 0
    for q, k in transient:
        steps[q][k][1] = filler
    names = tuple(_name(el, graph, tree_of(v) if not graph.is_sink(v) else None, v, leaf)
                  for v, leaf in order)
    return Automaton(el.aps, alphabet, 0,
                     tuple(tuple((t, p) for t, p in row) for row in steps), names)


def _name(el: ELAutomaton, graph: _Graph, tree: ZielonkaTree | None, vertex: int,
          leaf: int) -> str:
    q = graph.states[vertex]
    if q is None:
        return SINK_NAME
    base = el.name(q)
    if tree is None or len(tree.leaves) == 1:
        return base
    return f"{base} #{tree.leaves.index(leaf)}"
