r"""The controller a certificate of the antichain method stands for (ANTICHAIN.md 5).

Its memory is the current belief support Y (one BDD image per step: Upd(Y, a, z) =
Post(Y, a) /\ C_z); at Y of class c it plays the actions a with Y inside an element of
A(c, a), the allowed antichains of the certificate.  :class:`SupportMemory` is that
controller, :class:`LazyController` runs it (``simulate``); :func:`listed_controller` lists
it, the supports reachable from {s0} under it as nodes, as a ``frontend.ir.Controller`` for
the product-chain checker and the controller file, as long as there are at most ``limit``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from almostsure.frontend.ir import Controller

from . import ops
from .backend import Bdd
from .certificate import Certificate
from .compile import SymbolicPomdp

LABEL_STATES = 5
"""Supports of at most this many states are labelled with their states, larger ones with
their size."""


class SupportMemory:
    """The certified controller of one model: actions played at a support, and the update."""

    def __init__(self, m: SymbolicPomdp, cert: Certificate) -> None:
        enc = m.enc
        self.m, self.cert, self.false = m, cert, enc.bdd.false
        self.current, self.to_now = enc.vars(m.state), enc.unpriming(m.state)
        self.trans = [ops.relprod(m.trans, enc.eq("a", k), enc.vars(["a"]))
                      for k in range(m.num_actions)]

    def class_of(self, y: Bdd) -> int:
        """The observation class of a non-empty support."""
        return next(c for c, cc in enumerate(self.m.observation) if y & cc != self.false)

    def allowed_actions(self, y: Bdd) -> list[int]:
        """The actions played at support Y: those a with Y inside an element of A(c, a)."""
        c = self.class_of(y)
        return [a for a in range(self.m.num_actions)
                if any(y & ~u == self.false for u in self.cert.allowed.get((c, a), ()))]

    def progress_action(self, y: Bdd) -> int | None:
        """The action of the lowest-ranked block (rank > 0) above Y whose P meets Y: it
        moves those states of Y, with positive probability, one rank closer to the target
        (None when no such block exists, for instance when Y lies in the target)."""
        c = self.class_of(y)
        best = None
        for b in self.cert.blocks:
            if b.cls == c and b.rank > 0 and (best is None or b.rank < best.rank) \
                    and y & ~b.y == self.false and y & b.p != self.false:
                best = b
        return None if best is None else best.action

    def update(self, y: Bdd, a: int) -> dict[int, Bdd]:
        r"""{z: Upd(Y, a, z)} over the classes z that can be observed after a at Y."""
        after = ops.rename(ops.relprod(y, self.trans[a], self.current), self.to_now)
        return {z: after & cz for z, cz in enumerate(self.m.observation)
                if after & cz != self.false}


def count_supports(m: SymbolicPomdp, cap: int) -> int | None:
    """The number of belief supports reachable from {s0} under any actions, or None if it
    is more than ``cap`` (breadth first, stopping there)."""
    memory = SupportMemory(m, Certificate("reach", (), {}, ()))
    seen, frontier = {m.initial}, [m.initial]
    while frontier:
        layer, frontier = frontier, []
        for y in layer:
            for a in range(m.num_actions):
                for nxt in memory.update(y, a).values():
                    if nxt not in seen:
                        if len(seen) == cap:
                            return None
                        seen.add(nxt)
                        frontier.append(nxt)
    return len(seen)


def listed_controller(m: SymbolicPomdp, cert: Certificate, limit: int) -> Controller | None:
    """The supports reachable from {s0} under the certified controller as a listed
    controller (None if there are more than ``limit``)."""
    memory = SupportMemory(m, cert)
    index: dict[Bdd, int] = {m.initial: 0}
    order = [m.initial]
    acts: list[frozenset[str]] = []
    moves: dict[tuple[int, str, str], frozenset[int]] = {}
    i = 0
    while i < len(order):
        y = order[i]
        played = memory.allowed_actions(y)
        acts.append(frozenset(m.actions[a] for a in played))
        for a in played:
            for z, nxt in memory.update(y, a).items():
                if nxt not in index:
                    if len(order) == limit:
                        return None
                    index[nxt] = len(order)
                    order.append(nxt)
                moves[(i, m.actions[a], m.observations[z])] = frozenset({index[nxt]})
        i += 1
    return Controller(tuple(_label(m, y) for y in order), frozenset({0}), tuple(acts), moves)


def _label(m: SymbolicPomdp, y: Bdd) -> str:
    size = int(m.enc.bdd.count(y, nvars=len(m.enc.vars(m.state))))
    if size > LABEL_STATES:
        return f"Y=({size} states)"
    return "Y={" + ", ".join(m.name_of(code) for code in sorted(m.enc.rows(y, m.state))) + "}"


PROGRESS_SHARE = 0.9
"""The probability the running controller gives the progress action of a support."""


class LazyController:
    """The certified controller with the interface of ``frontend.ir.Controller`` (``initial``,
    ``actions[node]``, ``update.get((node, action, observation))``) and ``weights[node]``
    (action -> positive weight, favouring progress), its nodes (supports) numbered as they
    are first met: for running it on models of any number of supports."""

    def __init__(self, m: SymbolicPomdp, cert: Certificate) -> None:
        self.m, self.memory = m, SupportMemory(m, cert)
        self.supports: list[Bdd] = [m.initial]
        self.index: dict[Bdd, int] = {m.initial: 0}
        self.initial = frozenset({0})
        self.actions = _Lazy(self._actions)
        self.weights = _Lazy(self._weights)
        self.update = _Lazy(self._update)
        self.observation = {name: z for z, name in enumerate(m.observations)}
        self.action = {name: a for a, name in enumerate(m.actions)}

    def _actions(self, node: int) -> frozenset[str]:
        return frozenset(self.m.actions[a]
                         for a in self.memory.allowed_actions(self.supports[node]))

    def _weights(self, node: int) -> dict[str, float]:
        """Positive weights over the node's actions: the progress action (if any) gets
        PROGRESS_SHARE of the mass.  Only which actions have positive weight matters for the
        almost-sure guarantee, so any weights keep it."""
        actions = self.actions[node]
        best = self.memory.progress_action(self.supports[node])
        if best is None or len(actions) == 1:
            return {a: 1.0 for a in actions}
        rest = (1 - PROGRESS_SHARE) / (len(actions) - 1)
        return {a: PROGRESS_SHARE if a == self.m.actions[best] else rest for a in actions}

    def _update(self, key: tuple[int, str, str]) -> frozenset[int] | None:
        node, action, observation = key
        nxt = self.memory.update(self.supports[node], self.action[action]).get(
            self.observation[observation])
        if nxt is None:
            return None
        if nxt not in self.index:
            self.index[nxt] = len(self.supports)
            self.supports.append(nxt)
        return frozenset({self.index[nxt]})


class _Lazy:
    """``f`` as a read-only mapping, each value computed once."""

    def __init__(self, f: Callable[[Any], Any]) -> None:
        self.f = f
        self.values: dict[Any, Any] = {}

    def __getitem__(self, key: Any) -> Any:
        if key not in self.values:
            self.values[key] = self.f(key)
        return self.values[key]

    def get(self, key: Any, default: Any = None) -> Any:
        value = self[key]
        return default if value is None else value
