r"""Relational operations: the only callers of and_exists / or_forall / let (BDD.md 6.1).

Generic steps (quantification, renaming, images, partitioned relational products, the
forward closure :func:`reachable`) used by every stage; the operators of ALGORITHM.md 6.6
built from them live with the belief-observation POMDP (:mod:`symbolic.belief`).
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass

from . import backend, budget
from .backend import Bdd


@dataclass(frozen=True)
class Relation:
    """The conjunction of ``parts``, listed from the source side to the target side."""

    parts: tuple[Bdd, ...]
    supports: tuple[frozenset[str], ...]

    @staticmethod
    def of(*parts: Bdd) -> Relation:
        return Relation(parts, tuple(frozenset(p.support) for p in parts))


def cluster(parts: tuple[Bdd, ...], limit: int) -> tuple[Bdd, ...]:
    """Conjoin consecutive parts as long as a cluster stays within ``limit`` nodes (the
    conjunction is unchanged; fewer, larger parts mean fewer relational products)."""
    clusters: list[Bdd] = []
    for part in parts:
        if clusters:
            joined = clusters[-1] & part
            if joined.dag_size <= limit:
                clusters[-1] = joined
                continue
        clusters.append(part)
    return tuple(clusters)


def exist(u: Bdd, qvars: Collection[str]) -> Bdd:
    r"""\E qvars: u."""
    return backend.and_exists(u, u.bdd.true, qvars)


def relprod(u: Bdd, v: Bdd, qvars: Collection[str]) -> Bdd:
    r"""\E qvars: u /\ v."""
    return backend.and_exists(u, v, qvars)


def chain(u: Bdd, relation: Relation, qvars: Collection[str], backward: bool = False) -> Bdd:
    r"""\E qvars: u /\ parts[0] /\ ... /\ parts[n-1], conjoining in order (in reverse order if
    ``backward``) and quantifying each variable right after the last part that mentions it."""
    order = list(zip(relation.parts, relation.supports))
    if backward:
        order.reverse()
    later: list[frozenset[str]] = [frozenset()] * len(order)
    for i in range(len(order) - 2, -1, -1):
        later[i] = later[i + 1] | order[i + 1][1]
    pending = frozenset(qvars)
    for (part, _), after in zip(order, later):
        now = pending - after
        u = backend.and_exists(u, part, now)
        pending -= now
    return u


def rename(u: Bdd, renaming: Mapping[str, str]) -> Bdd:
    """u with variables renamed (e.g. primed -> unprimed)."""
    return backend.let(u, dict(renaming))


def cofactor(u: Bdd, values: Mapping[str, bool]) -> Bdd:
    """u with the given variables fixed."""
    return backend.let(u, dict(values))


def image(relation: Bdd, u: Bdd, qvars: Collection[str], unprime: Mapping[str, str]) -> Bdd:
    r"""(\E qvars: u /\ relation) with primed variables renamed back: the successors of u."""
    return rename(relprod(u, relation, qvars), unprime)


def reachable(initial: Bdd, post: Callable[[Bdd], Bdd]) -> tuple[Bdd, int]:
    r"""mu X. initial \/ post(X); returns X and the number of rounds (each round checks the
    time budget of ``budget.within``, if one is set)."""
    x = frontier = initial
    rounds = 0
    while frontier != initial.bdd.false:
        budget.check({"rounds": rounds})
        rounds += 1
        frontier = post(frontier) & ~x
        x |= frontier
    return x, rounds
