r"""Fixpoints on BDDs (ALGORITHM.md 6.2, 6.3 and 6.9), one short function each.

The operators Allow, Pre, Apre and ObsCover are those of :mod:`symbolic.belief`.  Least
fixpoints run by frontiers: Apre(Z, X) distributes over unions in X, so each round only
needs the predecessors of the states that are new.  Every function reports its rounds and
the largest iterate (in BDD nodes) in ``stats``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from . import belief
from .backend import Bdd, nodes
from .belief import BeliefPomdp


@dataclass(frozen=True)
class Winning:
    """A region of observations, AllowR of it, and how it was computed."""

    region: Bdd
    allowed: Bdd
    stats: dict[str, int] = field(default_factory=dict)


def safe_region(g: BeliefPomdp) -> Winning:
    r"""W_safe = nu W. Live /\ Pre(W), Live = {o | Gamma(o) != {}} = ~Dead   (6.2)."""
    w = g.observations & ~g.dead
    rounds, peak = 0, 0
    while True:
        rounds += 1
        allowed = belief.allow(g, w)
        w_next = w & belief.pre(g, allowed)
        peak = max(peak, nodes(w), nodes(allowed))
        if w_next == w:
            return Winning(w, allowed, {"rounds": rounds, "peak_iterate_nodes": peak})
        w = w_next


def positive_reach(g: BeliefPomdp, z: Bdd, allowed: Bdd, start: Bdd) -> tuple[Bdd, int, int]:
    r"""mu X. start \/ Apre(Z, X), given ``allowed`` = AllowR(Z); returns X, rounds, peak."""
    x = frontier = start
    rounds, peak = 0, nodes(start)
    while frontier != start.bdd.false:
        rounds += 1
        frontier = belief.apre(g, z, allowed, frontier) & ~x
        x |= frontier
        peak = max(peak, nodes(x))
    return x, rounds, peak


def _outer(g: BeliefPomdp, z: Bdd, start_of: Callable[[Bdd, Bdd], Bdd]) -> Winning:
    r"""nu Z. z /\ ObsCover(mu X. start_of(Z, AllowR(Z)) \/ Apre(Z, X)), X afresh per round."""
    rounds = inner = peak = 0
    while True:
        rounds += 1
        allowed = belief.allow(g, z)
        x, steps, top = positive_reach(g, z, allowed, start_of(z, allowed))
        inner += steps
        peak = max(peak, top, nodes(z), nodes(allowed))
        z_next = z & belief.obs_cover(g, x)
        if z_next == z:
            return Winning(z, allowed, {"rounds": rounds, "inner_rounds": inner,
                                        "peak_iterate_nodes": peak})
        z = z_next


def almost_sure_reach(g: BeliefPomdp, target: Bdd, within: Bdd) -> Winning:
    r"""Z* = nu Z. W /\ ObsCover( mu X. (T /\ Z o Obs) \/ Apre(Z, X) ).

    With W = W_safe and T = T-hat this is ALGORITHM.md 6.3 (coBuchi); with W = all
    observations it is Reach(T) of 6.9.
    """
    return _outer(g, within, lambda z, allowed: target & z)


def almost_sure_buchi(g: BeliefPomdp, target: Bdd, within: Bdd) -> Winning:
    r"""Z* = nu Z. W /\ ObsCover( mu X. (T /\ (Z /\ Pre(Z)) o Obs) \/ Apre(Z, X) )   (6.9,
    Buchi, with W = all observations or a set known to contain Z*)."""
    return _outer(g, within, lambda z, allowed: target & z & belief.pre(g, allowed))
