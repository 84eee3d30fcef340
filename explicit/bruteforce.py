"""Brute-force search over small controllers (ALGORITHM.md sections 7.4 and 9.3).

A test oracle: every controller found here is accepted by the independent checker of
:mod:`explicit.check`, so whenever :func:`find_winning_controller` returns one, the solver must
answer YES.  (Failure to find one proves nothing outside the families searched.)

Three families, each enumerated deterministically, with action supports (non-empty subsets of
A, played uniformly) listed largest first, then in model order:

* observation-memoryless: node = current observation z, act(z) any support, upd(z, a, z') = {z'};
* belief-support: node = reachable belief support Y (BFS from {s0} with
  Upd(Y, a, z) = Post(Y, a) ∩ O⁻¹(z), section 1), act(Y) any support,
  upd(Y, a, z) = {Upd(Y, a, z)};
* two-node: node = (bit, current observation), act(bit, z) any support, and the bit is flipped
  on a chosen set F of keys (bit, a, z'):  upd((b, z), a, z') = {(b xor [(b, a, z') in F], z')}.

Every node encodes the current observation, so the initial node encodes O(s0).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from itertools import combinations, islice, product

from almostsure.explicit.check import check_controller
from almostsure.frontend.ir import Controller, ExplicitPomdp

Update = dict[tuple[int, str, str], frozenset[int]]


def action_supports(pomdp: ExplicitPomdp) -> list[frozenset[str]]:
    """All non-empty subsets of A, largest first, then lexicographically in model order."""
    acts = pomdp.actions
    return [frozenset(acts[i] for i in chosen)
            for size in range(len(acts), 0, -1)
            for chosen in combinations(range(len(acts)), size)]


def _controllers(labels: Sequence[str], initial: int, update: Update,
                 supports: Sequence[frozenset[str]]) -> Iterator[Controller]:
    """One controller per choice of act(m) in ``supports`` for every node m (last node fastest),
    all with the given labels, initial node and update."""
    for acts in product(supports, repeat=len(labels)):
        yield Controller(tuple(labels), frozenset({initial}), acts, update)


def observation_memoryless_controllers(pomdp: ExplicitPomdp) -> Iterator[Controller]:
    """Controllers whose node is the current observation: node z plays act(z), and
    upd(z, a, z') = {z'}; the initial node is O(s0)."""
    obs = pomdp.observations
    update = {(z, a, name): frozenset({z2}) for z in range(len(obs)) for a in pomdp.actions
              for z2, name in enumerate(obs)}
    labels = [f"obs {name}" for name in obs]
    return _controllers(labels, pomdp.observation[pomdp.initial], update,
                        action_supports(pomdp))


def belief_supports(pomdp: ExplicitPomdp) -> tuple[list[frozenset[int]], Update]:
    """The belief supports reachable from {s0}, in BFS order, and their update
    upd(i, a, z) = {index of Upd(Y_i, a, z)} for every non-empty Upd(Y_i, a, z)."""
    supports = [frozenset({pomdp.initial})]
    index = {supports[0]: 0}
    update: Update = {}
    i = 0
    while i < len(supports):                    # ``supports`` grows while we iterate
        for a, action in enumerate(pomdp.actions):
            post = frozenset().union(*(pomdp.successors[s][a] for s in supports[i]))
            for z, name in enumerate(pomdp.observations):
                new = frozenset(t for t in post if pomdp.observation[t] == z)
                if not new:
                    continue
                if new not in index:
                    index[new] = len(supports)
                    supports.append(new)
                update[(i, action, name)] = frozenset({index[new]})
        i += 1
    return supports, update


def belief_support_controllers(pomdp: ExplicitPomdp, limit: int) -> Iterator[Controller]:
    """The first ``limit`` controllers whose node is the current belief support, each support
    playing any non-empty action support."""
    supports, update = belief_supports(pomdp)
    labels = ["{" + ",".join(pomdp.states[s] for s in sorted(y)) + "}" for y in supports]
    return islice(_controllers(labels, 0, update, action_supports(pomdp)), limit)


def _successor_observations(pomdp: ExplicitPomdp) -> list[int]:
    """The observations z' that can be observed after a move: O(s') for s' in some Succ(s, a)."""
    return sorted({pomdp.observation[t] for row in pomdp.successors for sup in row for t in sup})


def _two_node_update(pomdp: ExplicitPomdp, flips: Iterable[tuple[int, str, int]]) -> Update:
    """upd((b, z), a, z') = {(b xor [(b, a, z') in flips], z')}, node (b, z) being b·|Z| + z."""
    num_obs = len(pomdp.observations)
    flipped = set(flips)
    return {(b * num_obs + z, a, name): frozenset({(b ^ ((b, a, z2) in flipped)) * num_obs + z2})
            for b in (0, 1) for z in range(num_obs) for a in pomdp.actions
            for z2, name in enumerate(pomdp.observations)}


def two_node_controllers(pomdp: ExplicitPomdp, limit: int) -> Iterator[Controller]:
    """The first ``limit`` two-node controllers: node (b, z) with b in {0, 1} and z the current
    observation, initial node (0, O(s0)), any action support per node, and a deterministic bit
    update that flips b on a non-empty set F of keys (b, a, z') (z' a successor observation).

    Order: by |F| = 1, 2, ...; for each size, every choice of action supports, and for each of
    those every F of that size.  F = {} is left out: the bit then stays 0 and the controller is
    observation-memoryless.
    """
    num_obs = len(pomdp.observations)
    labels = [f"bit {b}, obs {name}" for b in (0, 1) for name in pomdp.observations]
    observed = _successor_observations(pomdp)
    keys = [(b, a, z) for b in (0, 1) for a in pomdp.actions for z in observed]
    initial = pomdp.observation[pomdp.initial]
    supports = action_supports(pomdp)

    def family() -> Iterator[Controller]:
        for size in range(1, len(keys) + 1):
            for acts in product(supports, repeat=2 * num_obs):
                for flips in combinations(keys, size):
                    yield Controller(tuple(labels), frozenset({initial}), acts,
                                     _two_node_update(pomdp, flips))

    return islice(family(), limit)


def find_winning_controller(pomdp: ExplicitPomdp, limit: int = 3000) -> Controller | None:
    """The first controller accepted by :func:`check_controller` among the first ``limit``
    candidates of each family, tried in the order observation-memoryless, belief-support,
    two-node; ``None`` if there is none."""
    families = (islice(observation_memoryless_controllers(pomdp), limit),
                belief_support_controllers(pomdp, limit),
                two_node_controllers(pomdp, limit))
    for family in families:
        for controller in family:
            if check_controller(pomdp, controller).ok:
                return controller
    return None
