r"""Smaller, goal-directed witness controllers, for both engines (issue 18).

The solvers extract the *uniform* controller of ALGORITHM.md 7.1: every node plays every
action that keeps the almost-sure guarantee, uniformly.  For an almost-sure verdict only the
graph of a controller matters (which actions have positive probability at which node, which
nodes may follow), so the same guarantee holds for any positive weights, and often for far
fewer choices.  This module works on the common object :class:`frontend.ir.Controller`
together with the original parity POMDP G (the one the independent checker reads), so it
serves the explicit engine, the BDD engine and the antichain layout's listed controller alike.

1. **Reachable configurations.**  Y(m), the states s such that (s, m) is reachable in G|C,
   is the least solution of  s0 in Y(m0) for m0 initial, and  s in Y(m), a in act(m),
   t in Succ(s, a), m' in upd(m, a, O(t))  =>  t in Y(m');  one bitmask per node
   (:func:`node_supports`).

2. **Ranks (goal-directed weights).**  Let p* be the least even priority of G and
   Goal = { (s, m) | s in Y(m), p(s) = p* }.  Layer 0 of the backward breadth-first search
   of G|C is Goal, layer k+1 the configurations with an edge into layer k (the least
   fixpoint  mu X. Goal \/ Pre(X), ranked by iteration): d(s, m) is the rank.  An action a
   of node m is *progressing* at s in Y(m) when it realises the rank, that is, some move
   (a, t, m') with m' in upd(m, a, O(t)) goes from (s, m) to rank d(s, m) - 1 (for a goal
   configuration: the first layer it is a predecessor of, the return distance).  Write
   v(s, m, a) = 1 + min { d(t, m') | t in Succ(s, a), m' in upd(m, a, O(t)) } (the layer at
   which the search first meets (s, m) through a; 4 (L + 1) if never, L the number of
   layers).  The *progress action* sigma(m) minimises  cost(m, a) = sum over s in Y(m) of
   v(s, m, a)  (the whole support's distance to the goal after a), then maximises the
   number of states of Y(m) at which a is progressing, then comes first in the model's
   action order.  (Maximising that number alone was tried first: on Maze A liveness and
   recurrence-and-avoidance it picked deterministic controllers the checker rejects, where
   the cost rule's are accepted.)  The progress successor nu(m, a, z) in upd(m, a, z) is the
   next node through which most of the progress moves go (then the lowest node number).
   The *weighted* controller is the uniform one with weight PROGRESS_SHARE on sigma(m) and
   the rest shared equally by the other actions of m (:func:`weighted`): every allowed action
   keeps a positive probability, so it wins exactly when the uniform one does.

3. **Deterministic controller.**  act'(m) = {sigma(m)}, upd'(m, sigma(m), z) =
   {nu(m, sigma(m), z)}, the initial node of least rank of s0, restricted to the nodes
   reachable under these choices (:func:`deterministic`).  It may lose (the rank is a
   heuristic: a single action need not make progress at every state of the support), so it
   is kept only when the independent checker accepts it; otherwise the weighted controller is
   the output ("randomised").  Before that, step 3b repairs it (:func:`mixed`): the nodes of
   every bad bottom SCC the checker finds play as the weighted controller does (all allowed
   actions and next nodes), the others stay deterministic; checked again, up to MAX_REPAIRS
   rounds.  Only the output's graph matters, so this is still a witness when accepted.

4. **Minimisation** (:func:`minimise`), as for DFAs (Moore's partition refinement): start
   from the partition by (act(m), weights of m); split blocks until every two nodes of a
   block have, for every (action, observation), updates into the same set of blocks.  The
   quotient controller plays act([m]) and moves to {[m'] | m' in upd(m, a, z)}; its graph
   G|C' is the quotient of G|C by the bisimulation (s, m) ~ (s, m') for m ~ m', so it wins
   exactly when C does (nodes have no priorities of their own: priorities live in the
   states).  It is re-checked all the same.  A merged node keeps the label of its first
   member (the support and the guess, as a comment) and says how many nodes it stands for.

:func:`shrink` runs 1 to 4 with a checker given by the caller and returns the output with
every size.  Nodes are renumbered breadth first from the initial nodes (actions sorted by
name, observations in the model's order), so that equal controllers get equal numbers.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from almostsure.frontend.ir import Controller, ExplicitPomdp

MAX_REPAIRS = 8
"""Rounds of step 3b (each one more check) before the weighted controller is output."""
PROGRESS_SHARE = 0.9
"""The probability the weighted controller gives the progress action of a node that has other
actions too (as the certificate's running controller does)."""


@dataclass(frozen=True)
class Progress:
    """The ranks of step 2: ``action[m]`` is sigma(m), ``successor[(m, a, z)]`` is
    nu(m, a, z), ``initial_rank[m]`` the rank of (s0, m) for an initial node m (None if it
    never reaches the goal), ``layers`` the number of ranks."""

    action: tuple[str, ...]
    successor: dict[tuple[int, str, str], int]
    initial_rank: dict[int, int | None]
    layers: int


@dataclass(frozen=True)
class Shrunk:
    """The output of :func:`shrink`.

    ``kind`` is ``"deterministic"`` (one action per node, one next node per action and
    observation) or ``"randomised"`` (the deterministic one was rejected: the repaired one of
    step 3b, or the weighted controller).  ``sizes`` has the nodes of the ``uniform``
    (extracted), ``weighted`` (the same graph), ``deterministic`` (after trimming, whether
    accepted or not) and ``minimised`` (the output) controllers, and ``randomised_nodes``
    (output nodes with more than one action); ``deterministic_accepted`` says whether the
    checker accepted the deterministic one; ``check`` is the checker's result on the output.
    """

    controller: Controller
    kind: str
    sizes: dict[str, int]
    deterministic_accepted: bool
    check: Any
    checks: int


def _bits(mask: int):
    """The positions of the set bits of ``mask``, lowest first."""
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


def node_supports(g: ExplicitPomdp, c: Controller) -> list[int]:
    """Y(m) for every node m as a bitmask over G's states (step 1), by a worklist over nodes:
    only the states new at a node are propagated.  Updates that are missing are skipped (the
    checker reports them)."""
    obs_name = g.observations
    aindex = {a: i for i, a in enumerate(g.actions)}
    n = c.num_nodes
    y = [0] * n
    pending = [0] * n
    work: list[int] = []
    for m in c.initial:
        y[m] |= 1 << g.initial
        pending[m] |= 1 << g.initial
        work.append(m)
    moves = [sorted((aindex[a], a) for a in c.actions[m] if a in aindex) for m in range(n)]
    while work:
        m = work.pop()
        new, pending[m] = pending[m], 0
        if not new:
            continue
        for s in _bits(new):
            for a, name in moves[m]:
                for t in g.successors[s][a]:
                    nxt = c.update.get((m, name, obs_name[g.observation[t]]))
                    if not nxt:
                        continue
                    bit = 1 << t
                    for m2 in nxt:
                        if not y[m2] & bit:
                            y[m2] |= bit
                            if not pending[m2]:
                                work.append(m2)
                            pending[m2] |= bit
    return y


def goal_states(g: ExplicitPomdp) -> int:
    """The states of the least even priority p* of G, as a bitmask (step 2)."""
    even = [p for p in g.priority if p % 2 == 0]
    if not even:
        return 0
    best = min(even)
    return sum(1 << s for s, p in enumerate(g.priority) if p == best)


def progress(g: ExplicitPomdp, c: Controller, y: list[int] | None = None) -> Progress:
    """sigma and nu of step 2, by the layered backward search of G|C (module docstring)."""
    if y is None:
        y = node_supports(g, c)
    n = c.num_nodes
    aindex = {a: i for i, a in enumerate(g.actions)}
    obs_mask = [0] * len(g.observations)
    for s, z in enumerate(g.observation):
        obs_mask[z] |= 1 << s
    zindex = {z: i for i, z in enumerate(g.observations)}
    pred: list[dict[int, list[int]]] = [defaultdict(list) for _ in g.actions]
    for s, row in enumerate(g.successors):
        for a, succ in enumerate(row):
            for t in succ:
                pred[a][t].append(s)
    into: list[list[tuple[int, str, int, str]]] = [[] for _ in range(n)]   # m' -> (m, a, ..)
    for (m, a, z), nxt in c.update.items():
        if a in aindex and z in zindex:
            for m2 in nxt:
                into[m2].append((m, a, zindex[z], z))
    goal = goal_states(g)
    done = [y[m] & goal for m in range(n)]       # rank assigned
    seen = [0] * n                               # progressing actions assigned
    seen_by: dict[tuple[int, str], int] = defaultdict(int)     # (m, a) -> states hit via a
    cost: dict[tuple[int, str], int] = defaultdict(int)        # (m, a) -> sum of v(s, m, a)
    score: list[dict[str, int]] = [defaultdict(int) for _ in range(n)]
    via: dict[tuple[int, str, str], dict[int, int]] = defaultdict(lambda: defaultdict(int))
    initial_rank: dict[int, int | None] = {m: None for m in c.initial}
    for m in c.initial:
        if done[m] >> g.initial & 1:
            initial_rank[m] = 0
    frontier = {m: done[m] for m in range(n) if done[m]}
    layer = 0
    while frontier:
        layer += 1
        hits: dict[int, int] = defaultdict(int)
        for m2, reached in frontier.items():
            for m, a, zi, z in into[m2]:
                targets = reached & obs_mask[zi]
                if not targets:
                    continue
                back = 0
                for t in _bits(targets):
                    for s in pred[aindex[a]].get(t, ()):
                        back |= 1 << s
                back &= y[m]
                fresh = back & ~seen_by[(m, a)]
                if fresh:
                    seen_by[(m, a)] |= fresh
                    cost[(m, a)] += layer * fresh.bit_count()
                back &= ~seen[m]
                if not back:
                    continue
                count = back.bit_count()
                score[m][a] += count
                via[(m, a, z)][m2] += count
                hits[m] |= back
        frontier = {}
        for m, back in hits.items():
            seen[m] |= back
            new = back & ~done[m]
            if new:
                done[m] |= new
                frontier[m] = new
                if m in initial_rank and initial_rank[m] is None and new >> g.initial & 1:
                    initial_rank[m] = layer
    actions = []
    never = 4 * (layer + 1)                 # v(s, m, a) when a never leads towards the goal
    for m in range(n):
        size = y[m].bit_count()

        def total(a: str) -> int:
            hit = seen_by.get((m, a), 0)
            return cost.get((m, a), 0) + never * (size - hit.bit_count())
        actions.append(min(c.actions[m], key=lambda a: (total(a), -score[m].get(a, 0),
                                                       aindex.get(a, len(aindex)), a)))
    successor = {}
    for (m, a, z), nxt in c.update.items():
        counts = via.get((m, a, z), {})
        successor[(m, a, z)] = min(nxt, key=lambda m2: (-counts.get(m2, 0), m2))
    return Progress(tuple(actions), successor, initial_rank, layer)


def weighted(c: Controller, prog: Progress) -> Controller:
    """The uniform controller with weight PROGRESS_SHARE on the progress action of every
    node that has other actions (those share the rest equally)."""
    weights = []
    for m, acts in enumerate(c.actions):
        best = prog.action[m]
        if len(acts) == 1:
            weights.append({best: 1.0})
        else:
            rest = round((1 - PROGRESS_SHARE) / (len(acts) - 1), 12)
            weights.append({a: PROGRESS_SHARE if a == best else rest for a in sorted(acts)})
    return Controller(c.labels, c.initial, c.actions, c.update, tuple(weights))


def deterministic(g: ExplicitPomdp, c: Controller, prog: Progress) -> Controller:
    """Step 3: one action and one next node everywhere, trimmed to the reachable nodes."""
    return trim(g, deterministic_untrimmed(c, prog))


def deterministic_untrimmed(c: Controller, prog: Progress) -> Controller:
    """Step 3 before trimming: the nodes keep their numbers."""
    ranked = sorted(c.initial, key=lambda m: (prog.initial_rank[m] is None,
                                             prog.initial_rank[m] or 0, m))
    update = {key: frozenset({prog.successor[key]}) for key in c.update
              if key[1] == prog.action[key[0]]}
    actions = tuple(frozenset({a}) for a in prog.action)
    return Controller(c.labels, frozenset(ranked[:1]), actions, update)


def trim(g: ExplicitPomdp, c: Controller) -> Controller:
    """The nodes reachable from the initial ones through act and upd, numbered breadth first
    (actions by name, observations in G's order); labels and weights follow their nodes."""
    return _trim(g, c)[0]


def _trim(g: ExplicitPomdp, c: Controller) -> tuple[Controller, list[int]]:
    """:func:`trim`, and the old number of every new node."""
    zorder = {z: i for i, z in enumerate(g.observations)}
    keys: dict[int, list[tuple[str, str]]] = defaultdict(list)
    for m, a, z in c.update:
        keys[m].append((a, z))
    for m in keys:
        keys[m].sort(key=lambda k: (k[0], zorder.get(k[1], len(zorder)), k[1]))
    number: dict[int, int] = {}
    order: list[int] = []
    for m in sorted(c.initial):
        number[m] = len(order)
        order.append(m)
    i = 0
    while i < len(order):
        m = order[i]
        for a, z in keys.get(m, ()):
            if a not in c.actions[m]:
                continue
            for m2 in sorted(c.update[(m, a, z)]):
                if m2 not in number:
                    number[m2] = len(order)
                    order.append(m2)
        i += 1
    update = {(number[m], a, z): frozenset(number[x] for x in nxt)
              for (m, a, z), nxt in c.update.items() if m in number and a in c.actions[m]}
    weights = None if c.weights is None else tuple(c.weights[m] for m in order)
    return Controller(tuple(c.labels[m] for m in order), frozenset(number[m] for m in c.initial),
                      tuple(c.actions[m] for m in order), update, weights), order


def mixed(g: ExplicitPomdp, c: Controller, prog: Progress, randomised: set[int]
          ) -> tuple[Controller, list[int]]:
    """Step 3b: the deterministic controller, except at the nodes of ``randomised``, which
    play as the weighted controller does (every allowed action, PROGRESS_SHARE on the progress
    action, every allowed next node); trimmed, with the old number of every new node."""
    det = deterministic_untrimmed(c, prog)
    heavy = weighted(c, prog)
    actions = tuple(c.actions[m] if m in randomised else det.actions[m]
                    for m in range(c.num_nodes))
    update = {key: nxt for key, nxt in det.update.items() if key[0] not in randomised}
    update.update({key: nxt for key, nxt in c.update.items() if key[0] in randomised})
    weights = tuple(heavy.weights[m] if m in randomised else {prog.action[m]: 1.0}
                    for m in range(c.num_nodes))
    return _trim(g, Controller(c.labels, det.initial, actions, update, weights))


def minimise(g: ExplicitPomdp, c: Controller) -> Controller:
    """Step 4: the quotient by the coarsest partition that separates different (actions,
    weights) and is stable under the updates (Moore's refinement, one round per pass until the
    number of blocks stops growing), then trimmed and renumbered."""
    n = c.num_nodes
    moves: list[list[tuple[str, str, frozenset[int]]]] = [[] for _ in range(n)]
    for (m, a, z), nxt in sorted(c.update.items()):
        moves[m].append((a, z, nxt))

    def own(m: int) -> tuple:
        w = () if c.weights is None else tuple(sorted(c.weights[m].items()))
        return tuple(sorted(c.actions[m])), w

    block = _renumber([own(m) for m in range(n)])
    while True:
        signature = [(block[m], tuple((a, z, tuple(sorted({block[x] for x in nxt})))
                                      for a, z, nxt in moves[m])) for m in range(n)]
        refined = _renumber(signature)
        if max(refined, default=-1) == max(block, default=-1):
            break
        block = refined
    members: dict[int, list[int]] = defaultdict(list)
    for m in range(n):
        members[block[m]].append(m)
    count = len(members)
    reps = [members[b][0] for b in range(count)]
    labels = []
    for b in range(count):
        label = c.labels[reps[b]]
        if len(members[b]) > 1:
            label += f" (and {len(members[b]) - 1} equivalent nodes)"
        labels.append(label)
    update = {(b, a, z): frozenset(block[x] for x in nxt)
              for b in range(count) for a, z, nxt in moves[reps[b]]}
    weights = None if c.weights is None else tuple(c.weights[reps[b]] for b in range(count))
    quotient = Controller(tuple(labels), frozenset(block[m] for m in c.initial),
                          tuple(c.actions[reps[b]] for b in range(count)), update, weights)
    return trim(g, quotient)


def _renumber(keys: list) -> list[int]:
    """Block numbers 0, 1, ... in order of first occurrence of each distinct key."""
    numbers: dict[Any, int] = {}
    return [numbers.setdefault(k, len(numbers)) for k in keys]


Check = Callable[[ExplicitPomdp, Controller], Any]
"""The independent checker: returns an object with ``ok`` (``explicit.check``'s CheckResult)."""


def shrink(g: ExplicitPomdp, c: Controller, check: Check) -> Shrunk:
    """Steps 1 to 4 (module docstring): the deterministic controller if ``check`` accepts
    it, else the weighted one; minimised, and re-checked.  If the checker rejects even the
    weighted controller (which has the uniform one's graph), that result is returned with
    ``check.ok`` false, for the caller to report as an internal error."""
    prog = progress(g, c)
    heavy = weighted(c, prog)
    det = deterministic(g, c, prog)
    checks = 1
    result = check(g, det)
    accepted = bool(result.ok)
    output, kind = (det, "deterministic") if accepted else (heavy, "randomised")
    if not accepted:                          # step 3b: randomise where the check failed
        randomised: set[int] = set()
        candidate, order, verdict = det, list(range(det.num_nodes)), result
        for _ in range(MAX_REPAIRS):
            bad = {order[node] for node in getattr(verdict, "bad_nodes", ())} - randomised
            if not bad:
                break
            randomised |= bad
            candidate, order = mixed(g, c, prog, randomised)
            verdict = check(g, candidate)
            checks += 1
            if verdict.ok:
                output = candidate
                break
    small = minimise(g, output)
    final = check(g, small)
    checks += 1
    if not final.ok and small.num_nodes != output.num_nodes:   # keep what was accepted
        if accepted:
            final, small = result, output
        else:
            final, small = check(g, output), output
            checks += 1
    sizes = {"uniform": c.num_nodes, "weighted": heavy.num_nodes,
             "deterministic": det.num_nodes, "minimised": small.num_nodes,
             "randomised_nodes": sum(len(a) > 1 for a in small.actions)}
    return Shrunk(small, kind, sizes, accepted, final, checks)
