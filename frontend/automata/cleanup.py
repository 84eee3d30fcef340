"""Clean-up of deterministic min-even parity automata (LTL.md 3.2 step 7).

Every function takes and returns a complete deterministic :class:`frontend.ir.Automaton` and
preserves its language (over its letters); none changes the alphabet.

* :func:`reachable_part`: drop unreachable states, number the rest breadth first.
* :func:`collapse_sinks`: states from which every run accepts (no reachable cycle has an odd
  least priority) become one accepting sink (self-loops of priority 0); states from which every
  run rejects become one rejecting sink (priority 1).
* :func:`compress_priorities`: Carton–Maceiras priority reduction per strongly connected
  component (Carton & Maceiras, "Computing the Rabin index of a parity automaton", 1999; Spot's
  ``reduce_parity``).  In an SCC with least priority m, the m-edges get the least value >= base
  with the parity of m (base 0 at the top); the other edges get the same value unless they lie
  in an SCC of the graph without the m-edges, which is treated recursively with that value as
  base.  A cycle's new least priority is then the value given to the least priority of the
  deepest such SCC containing it, which has the parity of the old least priority: every
  cycle keeps its acceptance, and each SCC uses the fewest priorities its cycle structure
  allows.  Edges on no cycle are taken at most once per run; they get the least priority
  used (0 or 1).
* :func:`merge_equivalent_states`: Moore partition refinement: states are merged while they
  have equal signatures letter -> (block of the target, priority).  The coarsest such
  partition is a bisimulation that respects priorities, so runs map to runs with the same
  priorities.  (Exact minimisation of DPAs is NP-hard, Schewe 2010.)
* :func:`minimize`: all of the above, repeated until the number of states no longer drops.
"""

from __future__ import annotations

from almostsure.frontend.automata.graph import strongly_connected_components
from almostsure.frontend.ir import Automaton

ACCEPTING_SINK_PRIORITY = 0
REJECTING_SINK_PRIORITY = 1


def minimize(a: Automaton) -> Automaton:
    """A smaller automaton with the same language: :func:`collapse_sinks`, then
    :func:`merge_equivalent_states` and :func:`compress_priorities` until no state is saved;
    states are numbered breadth first from the initial state (which is 0).

    Merging comes first: the priority compression is computed on the cycles of the graph, and
    on a graph that is not yet a quotient it can give bisimilar states different priorities
    (an edge on no cycle of its level may take any value at least that level's)."""
    current = compress_priorities(merge_equivalent_states(collapse_sinks(reachable_part(a))))
    while True:
        merged = merge_equivalent_states(current)
        if merged.num_states == current.num_states:
            return current
        current = compress_priorities(merged)


def reachable_part(a: Automaton) -> Automaton:
    """The states reachable from the initial state, numbered breadth first (initial 0), each
    row in letter order."""
    order = [a.initial]
    number = {a.initial: 0}
    for q in order:
        for target, _ in a.step[q]:
            if target not in number:
                number[target] = len(order)
                order.append(target)
    step = tuple(tuple((number[t], p) for t, p in a.step[q]) for q in order)
    names = tuple(a.names[q] for q in order) if a.names else ()
    return Automaton(a.aps, a.letters, 0, step, names)


# ---------------------------------------------------------------- cycles of a given parity


def _cycle_states(a: Automaton, odd: bool) -> set[int]:
    """The states on some cycle whose least priority is odd (``odd``) or even.

    For each priority p of that parity: keep the edges of priority >= p; a state is on such a
    cycle iff its SCC there contains an edge of priority p.
    """
    found: set[int] = set()
    for p in sorted(a.priorities()):
        if (p % 2 == 1) != odd:
            continue
        succ = [[t for t, q in row if q >= p] for row in a.step]
        component = strongly_connected_components(succ)
        hit = {component[s] for s, row in enumerate(a.step)
               for t, q in row if q == p and component[t] == component[s]}
        found.update(s for s in range(a.num_states) if component[s] in hit)
    return found


def _reaching(a: Automaton, targets: set[int]) -> set[int]:
    """The states from which some state of ``targets`` is reachable."""
    back: list[list[int]] = [[] for _ in range(a.num_states)]
    for s, row in enumerate(a.step):
        for t, _ in row:
            back[t].append(s)
    seen = set(targets)
    stack = list(targets)
    while stack:
        for s in back[stack.pop()]:
            if s not in seen:
                seen.add(s)
                stack.append(s)
    return seen


def universal_states(a: Automaton) -> set[int]:
    """The states from which every run is accepting."""
    return set(range(a.num_states)) - _reaching(a, _cycle_states(a, odd=True))


def empty_states(a: Automaton) -> set[int]:
    """The states from which every run is rejecting."""
    return set(range(a.num_states)) - _reaching(a, _cycle_states(a, odd=False))


def collapse_sinks(a: Automaton) -> Automaton:
    """Merge all states with a universal language into one accepting sink and all states with
    an empty language into one rejecting sink; the result is :func:`reachable_part`."""
    sinks: dict[int, tuple[int, int]] = {}
    for states, priority in ((universal_states(a), ACCEPTING_SINK_PRIORITY),
                             (empty_states(a), REJECTING_SINK_PRIORITY)):
        if states:
            representative = min(states)
            for s in states:
                sinks[s] = (representative, priority)
    if not sinks:
        return reachable_part(a)
    step = []
    for s, row in enumerate(a.step):
        if s in sinks:
            representative, priority = sinks[s]
            step.append(tuple((representative, priority) for _ in row))
        else:
            step.append(tuple((sinks[t][0] if t in sinks else t, p) for t, p in row))
    names = a.names
    if names:
        sink_name = {ACCEPTING_SINK_PRIORITY: "true", REJECTING_SINK_PRIORITY: "false"}
        names = tuple(sink_name[sinks[s][1]] if s in sinks else name
                      for s, name in enumerate(names))
    start = sinks[a.initial][0] if a.initial in sinks else a.initial
    return reachable_part(Automaton(a.aps, a.letters, start, tuple(step), names))


# ---------------------------------------------------------------- priorities


def compress_priorities(a: Automaton) -> Automaton:
    """Carton–Maceiras priority reduction per SCC (module docstring); edges on no cycle get
    the least priority used on cycles (0 if there are none)."""
    edges = [(s, k, t, p) for s, row in enumerate(a.step) for k, (t, p) in enumerate(row)]
    new: list[int | None] = [None] * len(edges)
    work: list[tuple[list[int], int]] = [(list(range(len(edges))), 0)]
    while work:
        subset, base = work.pop()
        for group in _scc_groups(edges, subset):
            least = min(edges[e][3] for e in group)
            value = base if base % 2 == least % 2 else base + 1
            for e in group:
                new[e] = value
            rest = [e for e in group if edges[e][3] > least]
            if rest:
                work.append((rest, value))
    assigned = [v for v in new if v is not None]
    filler = min(assigned) if assigned else 0
    rows = [list(row) for row in a.step]
    for e, (s, k, t, _) in enumerate(edges):
        assigned_value = new[e]
        rows[s][k] = (t, filler if assigned_value is None else assigned_value)
    return Automaton(a.aps, a.letters, a.initial, tuple(tuple(row) for row in rows), a.names)


def _scc_groups(edges: list[tuple[int, int, int, int]], subset: list[int]) -> list[list[int]]:
    """The edges of ``subset`` grouped by the SCC (of the graph made of ``subset``) that
    contains both of their ends; edges between SCCs are left out."""
    local: dict[int, int] = {}
    for e in subset:
        s, _, t, _ = edges[e]
        local.setdefault(s, len(local))
        local.setdefault(t, len(local))
    succ: list[list[int]] = [[] for _ in local]
    for e in subset:
        s, _, t, _ = edges[e]
        succ[local[s]].append(local[t])
    component = strongly_connected_components(succ)
    groups: dict[int, list[int]] = {}
    for e in subset:
        s, _, t, _ = edges[e]
        if component[local[s]] == component[local[t]]:
            groups.setdefault(component[local[s]], []).append(e)
    return list(groups.values())


# ---------------------------------------------------------------- states


def merge_equivalent_states(a: Automaton) -> Automaton:
    """The quotient by the coarsest partition in which states of a block have the same
    signature letter -> (block of the target, priority) (Moore's algorithm); each block keeps
    the name of its first state; the result is :func:`reachable_part`."""
    block = [0] * a.num_states
    count = 1
    while True:
        signatures: dict[tuple, int] = {}
        refined = []
        for s, row in enumerate(a.step):
            signature = (block[s], tuple((block[t], p) for t, p in row))
            refined.append(signatures.setdefault(signature, len(signatures)))
        block = refined
        if len(signatures) == count:
            break
        count = len(signatures)
    first: dict[int, int] = {}
    for s in range(a.num_states):
        first.setdefault(block[s], s)
    step = tuple(tuple((block[t], p) for t, p in a.step[first[b]]) for b in range(count))
    names = tuple(a.names[first[b]] for b in range(count)) if a.names else ()
    return reachable_part(Automaton(a.aps, a.letters, block[a.initial], step, names))
