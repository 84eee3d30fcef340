"""Almost-sure parity in fully observable MDPs, an oracle independent of the POMDP pipeline.

ALGORITHM.md 7.4: the play wins almost surely iff it reaches WEC almost surely, where WEC is the
union over even 2i of the maximal end components of the sub-MDP on {s | p(s) >= 2i} that
contain a state of priority 2i.  Almost-sure reachability of T in an MDP:
nu Z. mu X. T | {s | some a with Succ(s, a) <= Z and Succ(s, a) & X non-empty}.
"""

from __future__ import annotations

from almostsure.frontend.ir import ExplicitPomdp


def _sccs(nodes: set[int], edges: dict[int, set[int]]) -> list[set[int]]:
    """Strongly connected components (iterative Tarjan)."""
    index: dict[int, int] = {}
    low: dict[int, int] = {}
    stack: list[int] = []
    on_stack: set[int] = set()
    result: list[set[int]] = []
    for root in sorted(nodes):
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(edges[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    component = set()
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        component.add(w)
                        if w == v:
                            break
                    result.append(component)
    return result


def maximal_end_components(g: ExplicitPomdp, allowed: set[int]) -> list[set[int]]:
    """MECs of the sub-MDP on ``allowed``.

    Refine candidate parts: drop states with no action staying in the part; a part that is
    one SCC under its staying actions is a MEC, otherwise each SCC becomes a candidate.
    """
    candidates, result = [set(allowed)], []
    while candidates:
        part = candidates.pop()
        actions = {s: [a for a in range(len(g.actions)) if g.successors[s][a] <= part]
                   for s in part}
        kept = {s for s in part if actions[s]}
        if kept != part:
            if kept:
                candidates.append(kept)
            continue
        edges = {s: set().union(*(g.successors[s][a] for a in actions[s])) for s in part}
        components = _sccs(part, edges)
        if len(components) == 1:
            result.append(part)
        else:
            candidates.extend(components)
    return result


def almost_sure_reach(g: ExplicitPomdp, target: set[int]) -> set[int]:
    """nu Z. mu X. T | {s | exists a: Succ(s, a) <= Z and Succ(s, a) & X != {}}."""
    z = set(range(g.num_states))
    while True:
        x = set(target) & z
        changed = True
        while changed:
            changed = False
            for s in z - x:
                if any(row <= z and row & x for row in g.successors[s]):
                    x.add(s)
                    changed = True
        if x == z:
            return z
        z = x


def mdp_parity_wins(g: ExplicitPomdp) -> bool:
    """Does the fully observable MDP ``g`` win its parity objective almost surely?"""
    wec: set[int] = set()
    for level in sorted({p for p in g.priority if p % 2 == 0}):
        region = {s for s in range(g.num_states) if g.priority[s] >= level}
        for mec in maximal_end_components(g, region):
            if any(g.priority[s] == level for s in mec):
                wec |= mec
    return g.initial in almost_sure_reach(g, wec)
