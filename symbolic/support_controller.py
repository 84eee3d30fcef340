r"""The controller a certificate of the antichain method stands for (ANTICHAIN.md 5).

Its memory is the current belief support Y (one BDD image per step: Upd(Y, a, z) =
Post(Y, a) /\ C_z); at Y of class c it plays the actions a with Y inside an element of
A(c, a), the allowed antichains of the certificate.  :class:`SupportMemory` is that
controller; :func:`listed_controller` lists
it, the supports reachable from {s0} under it as nodes, as a ``frontend.ir.Controller`` for
the product-chain checker and the controller file, as long as there are at most ``limit``.
"""

from __future__ import annotations

from frontend.ir import Controller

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
