"""Running a model under a controller (Monte Carlo), with a seeded random generator.

One step from (s, m): a ~ uniform(act(m)) (or the controller's weights over act(m), where it
has them); s' ~ delta(s, a); z = O(s');
m' ~ uniform(upd(m, a, z)).  The simulator also tracks the belief support
Y' = Upd(Y, a, z) of the model itself (independently of the controller's labels).
Probabilities come from the model when it has them, otherwise successors are uniform.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Sequence

from almostsure.frontend.ir import Controller, ExplicitPomdp


@dataclass(frozen=True)
class Step:
    """One point of a trace: the state entered, what the controller saw and did."""

    time: int
    state: int
    observation: int
    node: int
    action: str | None
    support_size: int
    priority: int


Distribution = Sequence[tuple[int, float]]


def _distribution(g: ExplicitPomdp, probabilities, s: int, a: int) -> Distribution:
    if probabilities is not None:
        return probabilities[s][a]
    succ = sorted(g.successors[s][a])
    return [(t, 1 / len(succ)) for t in succ]


def simulate(g: ExplicitPomdp, controller: Controller, steps: int, rng: random.Random,
             probabilities=None) -> Iterator[Step]:
    """The ``steps + 1`` points of a trace of ``steps`` steps, one at a time (a long trace is
    never kept whole); ``probabilities[s][a]`` = ((t, p), ...) if known.

    Raises ValueError when the controller has no update for what happens.
    """
    action_index = {name: a for a, name in enumerate(g.actions)}
    s = g.initial
    node = rng.choice(sorted(controller.initial))
    support = {s}
    for time in range(steps + 1):
        action = _choose(controller, node, rng) if time < steps else None
        yield Step(time, s, g.observation[s], node, action, len(support), g.priority[s])
        if action is None:
            break
        a = action_index[action]
        targets, weights = zip(*_distribution(g, probabilities, s, a))
        s = rng.choices(targets, weights)[0]
        z = g.observation[s]
        support = {t for q in support for t in g.successors[q][a] if g.observation[t] == z}
        choices = controller.update.get((node, action, g.observations[z]))
        if not choices:
            raise ValueError(f"the controller has no update for node {node}, action {action}, "
                             f"observation {g.observations[z]}")
        node = rng.choice(sorted(choices))


def _choose(controller: Controller, node: int, rng: random.Random) -> str:
    """An action of ``node``: uniform, or by the controller's ``weights[node]`` (action ->
    positive weight) where it has them."""
    actions = sorted(controller.actions[node])
    weights = getattr(controller, "weights", None)
    if weights is None:
        return rng.choice(actions)
    return rng.choices(actions, [weights[node][a] for a in actions])[0]


def witnessed(trace: Iterable[Step], steps: int, reach_target: frozenset[int] | None) -> bool:
    """The finite-horizon witness of the objective on a whole trace of ``steps`` steps (read
    to its end, so that the random generator advances as far for every objective).

    Reachability (a closed priority-0 target): the target was entered.  Otherwise: the
    minimum priority over the second half of the trace is even (a proxy for the minimum
    priority seen infinitely often).
    """
    reached, lowest, half = False, None, (steps + 1) // 2
    for step in trace:
        reached = reached or (reach_target is not None and step.state in reach_target)
        if step.time >= half:
            lowest = step.priority if lowest is None else min(lowest, step.priority)
    return reached if reach_target is not None else lowest % 2 == 0
