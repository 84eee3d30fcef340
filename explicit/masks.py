"""Sets of states as Python integers (bit q set <=> state q in the set).

The explicit engine works on bitmasks because belief supports are unions and intersections
of successor sets, which are single machine-level operations on integers.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from almostsure.frontend.limits import check_states


def bits(mask: int) -> Iterator[int]:
    """The members of ``mask`` in increasing order."""
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


def mask_of(members: Iterable[int]) -> int:
    """The bitmask of a set of state indices."""
    mask = 0
    for q in members:
        mask |= 1 << q
    return mask


def submasks(mask: int) -> Iterator[int]:
    """Every subset of ``mask``, from ``mask`` itself down to 0."""
    sub = mask
    while True:
        yield sub
        if sub == 0:
            return
        sub = (sub - 1) & mask


@dataclass(frozen=True)
class MaskPomdp:
    """A POMDP by supports, with successor sets as bitmasks.

    ``succ[q][a]`` = Succ(q, a), ``pred[q][a]`` = {p | q in Succ(p, a)}, ``obs[q]`` = O(q),
    ``classes[z]`` = O^-1(z).  ``names[q]`` and ``obs_names[z]`` are for output only.
    """

    names: tuple[str, ...]
    obs_names: tuple[str, ...]
    num_actions: int
    succ: tuple[tuple[int, ...], ...]
    pred: tuple[tuple[int, ...], ...]
    obs: tuple[int, ...]
    classes: tuple[int, ...]
    initial: int

    @staticmethod
    def build(names: tuple[str, ...], obs_names: tuple[str, ...], num_actions: int,
              succ: list[list[int]], obs: list[int], initial: int) -> "MaskPomdp":
        """Derive predecessor masks and observation classes from successor masks."""
        n = len(names)
        pred = [[0] * num_actions for _ in range(n)]
        for q in range(n):
            for a in range(num_actions):
                for t in bits(succ[q][a]):
                    pred[t][a] |= 1 << q
        classes = [0] * len(obs_names)
        for q, z in enumerate(obs):
            classes[z] |= 1 << q
        return MaskPomdp(names, obs_names, num_actions, tuple(map(tuple, succ)),
                         tuple(map(tuple, pred)), tuple(obs), tuple(classes), initial)

    def post(self, support: int, action: int) -> int:
        """Post(Y, a) = union of Succ(q, a) over q in Y."""
        result = 0
        succ = self.succ
        for q in bits(support):
            result |= succ[q][action]
        return result

    def split(self, mask: int) -> list[tuple[int, int]]:
        """The non-empty pieces (z, mask & O^-1(z)) of ``mask``, by increasing z."""
        pieces = []
        obs, classes = self.obs, self.classes
        while mask:
            q = (mask & -mask).bit_length() - 1
            z = obs[q]
            piece = mask & classes[z]
            pieces.append((z, piece))
            mask &= ~piece
        pieces.sort()
        return pieces

    def updates(self, support: int, action: int) -> list[tuple[int, int]]:
        """Upd(Y, a, z) = Post(Y, a) & O^-1(z) for every z that can be observed next."""
        return self.split(self.post(support, action))

    def reachable_supports(self, max_states: int | None = None) -> list[int]:
        """Belief supports reachable from {q0} by Upd, in breadth-first order; more than
        ``max_states`` of them stop the search (:class:`frontend.limits.StateLimitReached`)."""
        start = 1 << self.initial
        seen = {start}
        order = [start]
        for support in order:
            for a in range(self.num_actions):
                for _, nxt in self.updates(support, a):
                    if nxt not in seen:
                        seen.add(nxt)
                        order.append(nxt)
                        check_states(len(order), max_states, "the belief supports",
                                     f"{len(order)} supports found")
        return order
