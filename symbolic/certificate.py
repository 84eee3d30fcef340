r"""Certificates of the antichain method and their checker (ANTICHAIN.md 5).

A :class:`Certificate` for Reach(T) or Buchi(T) on a POMDP with priorities {0, 1}
(T = p^-1(0)) holds, per observation class c, the antichain Z[c] of winning supports, the
allowed antichains A(c, a) (action a is played at a support Y of class c iff Y lies inside
an element of A(c, a)), and ranked blocks (c, Y, P, rank, action, parent).  The controller it
certifies keeps the current belief support as its memory and plays uniformly (or with any
fixed positive weights) over the actions allowed there.

:func:`check_certificate` verifies, with BDD inclusions only and none of the solver's code
(Post(Y, a) and PreE_a are computed here from the transition relation):

1. every element of Z[c], A(c, a) and every block lies in C_c, P inside Y; the initial
   support {s0} lies inside an element of Z[O(s0)];
2. every allowed element A of A(c, a) lies inside an element of Z[c], and for every class z
   Post(A, a) /\ C_z is empty or inside an element of Z[z] (allowed actions keep Z; by
   monotonicity, at every Y inside A);
3. every element M of Z[c] lies inside an element of some A(c, a) (there is a move);
4. every block of rank 0 has P inside T;
5. a block of rank k > 0 names an action a and a parent j of rank < k of class z; Y lies
   inside an element of A(c, a), Post(Y, a) /\ C_z inside Y_j, and P inside PreE_a(P_j);
6. every M in Z[c] is covered: M lies inside the union of the P_j of the blocks j of class c
   with M inside Y_j.

Then the controller never leaves Z (1-3), and every (s, Y') with Y' inside M in Z lies in
down(Y_j, P_j) of a block (6), whose action is played at Y' and moves s, with positive
probability, into down(Y_parent, P_parent) (5); ranks fall to 0, that is T (4), within the
number of ranks with probability bounded below, so T is reached almost surely, and again
after every visit (Z is never left): the Buchi condition, and reachability when T is
absorbing.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import ops
from .backend import Bdd
from .compile import SymbolicPomdp


@dataclass(frozen=True)
class Block:
    """A block down(Y, P) of class ``cls``: rank 0, or made by ``action`` from ``parent``."""

    cls: int
    y: Bdd
    p: Bdd
    rank: int
    action: int | None = None
    parent: int | None = None


@dataclass(frozen=True)
class Certificate:
    """Z (per class), the allowed antichains by (class, action), the blocks, and whether
    the objective is reachability or Buchi of p^-1(0)."""

    objective: str
    region: tuple[tuple[Bdd, ...], ...]
    allowed: dict[tuple[int, int], tuple[Bdd, ...]]
    blocks: tuple[Block, ...]

    @property
    def size(self) -> dict[str, int]:
        """Antichain elements, allowed elements and blocks."""
        return {"antichain_elements": sum(map(len, self.region)),
                "allowed_elements": sum(map(len, self.allowed.values())),
                "blocks": len(self.blocks)}


@dataclass(frozen=True)
class CertificateCheck:
    """The verdict of :func:`check_certificate`: ``ok``, and the first failed condition."""

    ok: bool
    message: str


class _Model:
    """Post and PreE of one model, computed from its transition relation."""

    def __init__(self, m: SymbolicPomdp) -> None:
        enc = m.enc
        self.m, self.false = m, enc.bdd.false
        self.current = enc.vars(m.state)
        self.primed = enc.vars(m.state, primed=True)
        self.to_next, self.to_now = enc.priming(m.state), enc.unpriming(m.state)
        self.trans = [ops.relprod(m.trans, enc.eq("a", k), enc.vars(["a"]))
                      for k in range(m.num_actions)]

    def post(self, y: Bdd, a: int) -> Bdd:
        r"""Post(Y, a) = \E h. Y(h) /\ T_a(h, h'), unprimed."""
        return ops.rename(ops.relprod(y, self.trans[a], self.current), self.to_now)

    def pre_e(self, p: Bdd, a: int) -> Bdd:
        r"""PreE_a(P) = \E h'. T_a(h, h') /\ P(h')."""
        return ops.relprod(self.trans[a], ops.rename(p, self.to_next), self.primed)

    def inside(self, u: Bdd, v: Bdd) -> bool:
        return u & ~v == self.false


def _inside_some(model: _Model, u: Bdd, family: tuple[Bdd, ...]) -> bool:
    return any(model.inside(u, v) for v in family)


def check_certificate(m: SymbolicPomdp, cert: Certificate) -> CertificateCheck:
    """Conditions 1 to 6 of the module docstring; the first that fails is reported."""
    model = _Model(m)
    try:
        _check(model, m, cert)
    except _Failed as failed:
        return CertificateCheck(False, str(failed))
    size = cert.size
    return CertificateCheck(True, f"certificate accepted ({size['antichain_elements']} "
                                  f"winning supports, {size['allowed_elements']} allowed, "
                                  f"{size['blocks']} ranked blocks)")


class _Failed(Exception):
    """A condition of the certificate does not hold."""


def _check(model: _Model, m: SymbolicPomdp, cert: Certificate) -> None:
    classes, false = m.observation, model.false
    if set(m.priority) - {0, 1}:
        raise _Failed("condition 0: the objective's priorities are not within {0, 1}")
    target = m.priority.get(0, false)
    if cert.objective not in ("reach", "buchi"):
        raise _Failed(f"condition 0: unknown objective {cert.objective!r}")
    if len(cert.region) != len(classes):
        raise _Failed("condition 1: the region does not have one antichain per observation")
    for c, family in enumerate(cert.region):
        for u in family:
            if u == false or not model.inside(u, classes[c]):
                raise _Failed(f"condition 1: a winning support of observation "
                              f"{m.observations[c]} is empty or lies outside it")
    for (c, a), family in cert.allowed.items():
        for u in family:
            if not model.inside(u, classes[c]):
                raise _Failed(f"condition 1: an allowed support of observation "
                              f"{m.observations[c]} lies outside it")
    c0 = next(c for c, cc in enumerate(classes) if model.inside(m.initial, cc))
    if not _inside_some(model, m.initial, cert.region[c0]):
        raise _Failed("condition 1: the initial support is not inside a winning support")
    for (c, a), family in cert.allowed.items():
        for u in family:
            where = f"action {m.actions[a]} at observation {m.observations[c]}"
            if not _inside_some(model, u, cert.region[c]):
                raise _Failed(f"condition 2: an allowed support of {where} is not inside a "
                              "winning support")
            after = model.post(u, a)
            for z, cz in enumerate(classes):
                nxt = after & cz
                if nxt != false and not _inside_some(model, nxt, cert.region[z]):
                    raise _Failed(f"condition 2: {where} leads to observation "
                                  f"{m.observations[z]} outside the winning supports")
    for c, family in enumerate(cert.region):
        for u in family:
            if not any(_inside_some(model, u, cert.allowed.get((c, a), ()))
                       for a in range(m.num_actions)):
                raise _Failed(f"condition 3: a winning support of observation "
                              f"{m.observations[c]} has no allowed action")
    for j, b in enumerate(cert.blocks):
        _check_block(model, m, cert, j, b, target)
    for c, family in enumerate(cert.region):
        mine = [b for b in cert.blocks if b.cls == c]
        for u in family:
            covered = false
            for b in mine:
                if model.inside(u, b.y):
                    covered |= b.p
            if not model.inside(u, covered):
                raise _Failed(f"condition 6: a winning support of observation "
                              f"{m.observations[c]} has a state in no block above it")


def _check_block(model: _Model, m: SymbolicPomdp, cert: Certificate, j: int, b: Block,
                 target: Bdd) -> None:
    classes = m.observation
    if not 0 <= b.cls < len(classes) or not model.inside(b.y, classes[b.cls]) \
            or not model.inside(b.p, b.y):
        raise _Failed(f"condition 1: block {j} does not lie in its observation, or its P "
                      "is not inside its Y")
    if b.rank == 0:
        if not model.inside(b.p, target):
            raise _Failed(f"condition 4: block {j} of rank 0 has a state outside the target")
        return
    if b.action is None or b.parent is None or not 0 <= b.parent < len(cert.blocks) \
            or not 0 <= b.action < m.num_actions:
        raise _Failed(f"condition 5: block {j} of rank {b.rank} names no action or parent")
    parent = cert.blocks[b.parent]
    if parent.rank >= b.rank:
        raise _Failed(f"condition 5: block {j} of rank {b.rank} has a parent of rank "
                      f"{parent.rank}")
    if not _inside_some(model, b.y, cert.allowed.get((b.cls, b.action), ())):
        raise _Failed(f"condition 5: the action {m.actions[b.action]} of block {j} is not "
                      "allowed at its support")
    if not model.inside(model.post(b.y, b.action) & classes[parent.cls], parent.y):
        raise _Failed(f"condition 5: from block {j}, action {m.actions[b.action]} leads "
                      f"outside the support of its parent block {b.parent}")
    if not model.inside(b.p, model.pre_e(parent.p, b.action)):
        raise _Failed(f"condition 5: a state of block {j} has no {m.actions[b.action]}-"
                      f"successor in its parent block {b.parent}")
