r"""The explanation of a NO on BDDs: ``explicit/explain.py``'s, without listing the model.

For a parity POMDP M on BDDs (``symbolic.compile.SymbolicPomdp``), with E(X) the states that
have an edge into X over an enabled action (the losing sink, if any, left out),

    G_k   = nu Z. mu Y. S_k /\ ((P_k /\ E(Z)) \/ E(Y))     S_k = p >= k,  P_k = p = k, k even
    alive = mu X. (\/_k G_k) \/ E(X)                       lost = states \ alive

``lost`` are the states from which no path satisfies the objective (:func:`sure_losses`, the
twin of ``explicit.explain.sure_losses``).  :func:`explain_no` searches breadth first, as the
explicit one does, over belief supports as BDDs: an action is played at B only where no state
of B leads to the sink under it, and each observation of its image gives the next belief.  The
first belief that meets ``lost`` is reported, its states named (at most ``MAX_LISTED``), with
the same JSON object as the explicit explanation plus ``belief_states`` (its size).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from itertools import islice
from typing import Any

from . import ops
from .backend import Bdd
from .compile import SymbolicPomdp
from .ops import reachable

MAX_LISTED = 100
"""At most this many states of a belief are named (``belief_states`` gives the size)."""

MAX_BELIEFS = 20_000
"""The search looks at most at this many beliefs."""


def _live(m: SymbolicPomdp) -> Bdd:
    """The states other than the sink."""
    if "sink" in m.state:
        return m.states & ~m.enc.var("sink", 0)
    return m.states


def sure_losses(m: SymbolicPomdp) -> Bdd:
    """The states from which no path over enabled actions satisfies the min-even parity
    objective of ``m`` (the sink included): the formula of the module docstring."""
    enc, bdd = m.enc, m.enc.bdd
    live = _live(m)
    prime = enc.priming(m.state)
    qvars = enc.vars(m.state, primed=True) | enc.vars(["a"])

    def edge_into(x: Bdd) -> Bdd:
        return ops.relprod(m.trans, ops.rename(x & live, prime), qvars) & live

    good = bdd.false
    for k in sorted(p for p in m.priority if p % 2 == 0):
        above = live & _union(u for p, u in m.priority.items() if p >= k)
        exact = live & m.priority[k]
        z = above
        while True:
            y = bdd.false
            while True:
                new_y = above & ((exact & edge_into(z)) | edge_into(y))
                if new_y == y:
                    break
                y = new_y
            if y == z:
                break
            z = y
        good |= z
    alive = reachable(good, edge_into)[0]
    return m.states & ~alive


def _union(parts) -> Bdd:
    total = None
    for u in parts:
        total = u if total is None else total | u
    return total


def _names(m: SymbolicPomdp, u: Bdd, project: Callable[[str], str]) -> tuple[list[str], bool]:
    """The names of at most MAX_LISTED states of ``u`` (each name once), and whether some
    state of ``u`` is left out."""
    codes = list(islice(m.enc.rows(u, list(m.state)), MAX_LISTED + 1))
    names = list(dict.fromkeys(project(m.name_of(code)) for code in codes[:MAX_LISTED]))
    return names, len(codes) > MAX_LISTED


def explain_no(m: SymbolicPomdp, objective: str, project: Callable[[str], str] = str,
               max_beliefs: int = MAX_BELIEFS) -> dict[str, Any]:
    """Why no controller satisfies ``objective`` with probability 1 (the module docstring):
    the object of ``explicit.explain.explain_no`` (``steps``, ``belief``, ``lost_states``,
    ``text``) plus ``belief_states``; ``project`` maps a state's name to the name shown (the
    model's state of a product state)."""
    enc, bdd = m.enc, m.enc.bdd
    lost = sure_losses(m)
    unprime = enc.unpriming(m.state)
    current = enc.vars(m.state) | enc.vars(["a"])
    nvars = len(enc.vars(m.state))
    to_sink = [ops.exist(m.trans & enc.eq("a", a) & enc.var("sink", 0, primed=True),
                         enc.vars(m.state, primed=True) | enc.vars(["a"]))
               if "sink" in m.state else bdd.false for a in range(m.num_actions)]
    moves = [m.trans & enc.eq("a", a) for a in range(m.num_actions)]
    parent: dict[Bdd, tuple[Bdd, int, int] | None] = {m.initial: None}
    queue = deque([m.initial])
    found = None
    while queue and len(parent) <= max_beliefs:
        belief = queue.popleft()
        if belief & lost != bdd.false:
            found = belief
            break
        for a in range(m.num_actions):
            if belief & to_sink[a] != bdd.false:
                continue                    # not enabled in some state of the belief
            after = ops.rename(ops.exist(belief & moves[a], current), unprime)
            for z, members in enumerate(m.observation):
                nxt = after & members
                if nxt != bdd.false and nxt not in parent:
                    parent[nxt] = (belief, a, z)
                    queue.append(nxt)
    size = lambda u: int(bdd.count(u, nvars=nvars))  # noqa: E731
    initial, cut = _names(m, m.initial, project)
    shown = _braces(initial, cut, size(m.initial))
    if found is None:
        stop = (f"none of the first {max_beliefs} beliefs reachable by enabled actions holds a "
                f"state from which every continuation misses {objective} (the search stopped "
                "there)" if queue else
                "no belief reachable by enabled actions holds a state from which every "
                f"continuation misses {objective}, so the loss comes from chance and from what "
                "the controller cannot observe")
        return {"steps": [], "belief": initial, "belief_states": size(m.initial),
                "lost_states": [], "text": [f"the initial belief {shown} is losing; {stop}"]}
    steps = []
    belief = found
    while parent[belief] is not None:
        belief, a, z = parent[belief]
        steps.append({"action": m.actions[a], "observation": m.observations[z]})
    steps.reverse()
    names, cut = _names(m, found, project)
    losing, lost_cut = _names(m, found & lost, project)
    lost_shown = (_braces(losing, lost_cut, size(found & lost))
                  if len(losing) > 1 or lost_cut else losing[0])
    cause = f"no continuation from {lost_shown} satisfies {objective}"
    text = [f"the initial belief {shown} is losing"]
    if steps:
        sequence = ", ".join(f"{step['action']} -> {step['observation']}" for step in steps)
        text.append(f"after {sequence}: the belief is {_braces(names, cut, size(found))}, and "
                    f"{cause}")
    else:
        text[0] += f": {cause}"
    return {"steps": steps, "belief": names, "belief_states": size(found),
            "lost_states": losing, "text": text}


def _braces(names: Sequence[str], cut: bool, count: int) -> str:
    """'{x=1, y=2; x=3, y=1}', with '; ... (N states in all)' when not every state is named."""
    more = f"; ... ({count} states in all)" if cut else ""
    return "{" + "; ".join(names) + more + "}"
