"""From a model and an objective to the parity POMDP the explicit engine solves:
:func:`apply_objective` encodes an :class:`~frontend.objectives.Objective` on an
:class:`~frontend.ir.ExplicitModel` as priorities (absorbing target and avoid states, the
losing sink for disabled actions), :func:`with_priorities` any priority function, giving the
:class:`~frontend.ir.ExplicitPomdp` of ``explicit.solver.solve``.
"""

from __future__ import annotations

from collections.abc import Sequence

from almostsure.frontend.ir import ExplicitModel, ExplicitPomdp
from almostsure.frontend.objectives import SINK, Objective, fresh_name

# ---------------------------------------------------------------------------------- encoding


def apply_objective(model: ExplicitModel, objective: Objective) -> ExplicitPomdp:
    """The parity POMDP of ``objective`` on ``model`` (min-parity: a play wins iff the least
    priority seen infinitely often is even).

    With T = ``target`` and B = ``avoid``, every state of T ∪ B is made absorbing
    (Succ(s, a) = {s} for every action a) and

    * p(s) = 0 on T and p(s) = 1 on B;
    * on the other states p(s) = 1 for reach and reach-avoid (Büchi {0, 1} with the closed set
      T = p⁻¹(0), so the engine's reachability fast path applies, ALGORITHM.md 8.2: a play
      wins iff it enters T, and a play entering B stays there at priority 1), and p(s) = 0 for
      safety (a play that stays in A sees only 0 and wins; one that leaves A is absorbed in B
      at priority 1 and loses).

    Elsewhere Succ(s, a) = Supp δ(s, a), and an action that is not enabled in s
    (``transitions[s][a] == ()``) leads to one fresh absorbing sink ⊥ with priority 1 and its
    own observation ⊥, added only when some such pair exists.  The controller sees ⊥ only
    after the fact; when the enabled actions depend only on the observation (as PRISM requires
    of POMDPs), a winning controller never plays a disabled action, so the sink changes no
    answer.  Otherwise playing an action that may be disabled loses.

    States, actions and observations keep the model's names (⊥ gets primes if the name is
    taken).  Unlike PRISM, which rejects a reachability target that is not observable
    (``Error:observable`` on ``prism-tests-pomdps/nonobs-target.prism``), any set of states
    may be a target or avoid set: belief supports keep track of hidden targets.
    """
    n = model.num_states
    if any(not 0 <= s < n for s in objective.target | objective.avoid):
        raise ValueError("apply_objective: objective state out of range")
    inner = 0 if objective.kind == "safety" else 1
    priority = [0 if s in objective.target else 1 if s in objective.avoid else inner
                for s in range(n)]
    return with_priorities(model, priority, objective.target | objective.avoid)


def with_priorities(model: ExplicitModel, priority: Sequence[int],
                    absorbing: frozenset[int] = frozenset()) -> ExplicitPomdp:
    """The parity POMDP (model, p): Succ(s, a) = Supp delta(s, a), or {s} for s in ``absorbing``.

    An action that is not enabled in s (``transitions[s][a] == ()``) leads to one fresh
    absorbing sink ⊥ with its own observation and an odd priority (the largest odd number not
    above max p + 1, so the number of priorities used by the reduction does not grow), added
    only when some such pair exists.
    """
    n = model.num_states
    needs_sink = any(not dist for s in range(n) if s not in absorbing
                     for dist in model.transitions[s])
    sink = n if needs_sink else None
    successors = [_successors(model, s, s in absorbing, sink) for s in range(n)]
    priority = list(priority)
    states, observations, observation = model.states, model.observations, model.observation
    if sink is not None:
        successors.append(tuple(frozenset({sink}) for _ in model.actions))
        top = max(priority, default=1)
        priority.append(top if top % 2 == 1 else top + 1)
        states += (fresh_name(SINK, states),)
        observation += (len(observations),)
        observations += (fresh_name(SINK, observations),)
    return ExplicitPomdp(name=model.name, states=states, actions=model.actions,
                         observations=observations, observation=observation,
                         priority=tuple(priority), initial=model.initial,
                         successors=tuple(successors))


def _successors(model: ExplicitModel, s: int, absorbing: bool,
                sink: int | None) -> tuple[frozenset[int], ...]:
    """Succ(s, a) for every action a: {s} if absorbing, {⊥} if a is disabled, else Supp δ(s, a)."""
    if absorbing:
        return tuple(frozenset({s}) for _ in model.actions)
    return tuple(frozenset(t for t, p in dist if p > 0) if dist else frozenset({sink})
                 for dist in model.transitions[s])
