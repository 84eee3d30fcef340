"""Frozen objects that the front end produces and both engines consume.

* :class:`ExplicitPomdp` -- a POMDP given state by state (supports only, with priorities):
  G = (S, A, delta, Z, O, s0) of ALGORITHM.md section 1, with a min-parity priority p : S -> N.
* :class:`Controller` -- a finite-state controller in the format of ALGORITHM.md section 7.2:
  nodes, initial nodes, act : node -> non-empty set of actions, and
  upd : (node, action, observation) -> non-empty set of nodes, "uniform over the set".
  Actions and observations are referred to by *name*, so a controller is independent of how
  a model numbers them and can be written by hand or by another tool.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping


@dataclass(frozen=True)
class ExplicitPomdp:
    """A POMDP with a parity objective, by supports.

    ``successors[s][a]`` is Succ(s, a), the non-empty support of delta(s, a); ``observation[s]``
    indexes ``observations``; ``priority[s]`` is p(s) (a play wins iff the minimum priority
    seen infinitely often is even).  States, actions and observations are numbered from 0 and
    carry the names of the input file.
    """

    name: str
    states: tuple[str, ...]
    actions: tuple[str, ...]
    observations: tuple[str, ...]
    observation: tuple[int, ...]
    priority: tuple[int, ...]
    initial: int
    successors: tuple[tuple[frozenset[int], ...], ...]

    def __post_init__(self) -> None:
        n = len(self.states)
        if not (len(self.observation) == len(self.priority) == len(self.successors) == n):
            raise ValueError("ExplicitPomdp: per-state tuples have different lengths")
        if not 0 <= self.initial < n:
            raise ValueError("ExplicitPomdp: initial state out of range")
        for s, row in enumerate(self.successors):
            if len(row) != len(self.actions):
                raise ValueError(f"ExplicitPomdp: state {self.states[s]} lacks an action row")
            for succ in row:
                if not succ or not all(0 <= t < n for t in succ):
                    raise ValueError(f"ExplicitPomdp: bad successor set at state {self.states[s]}")

    @property
    def num_states(self) -> int:
        return len(self.states)


@dataclass(frozen=True)
class Controller:
    """A finite-state controller (ALGORITHM.md section 7.2).

    ``actions[m]`` is act(m), ``update[(m, action, observation)]`` is upd(m, a, z), and
    ``labels[m]`` is a human-readable comment (the belief support and guess of the node);
    the checker never reads labels.  ``weights`` (optional) gives, per node, a positive
    weight for each action of act(m): the node plays a with probability w(a) / sum(w) instead
    of uniformly.  Only which actions have positive probability matters for an almost-sure
    verdict, so the checker never reads weights either (``simulate`` does).
    """

    labels: tuple[str, ...]
    initial: frozenset[int]
    actions: tuple[frozenset[str], ...]
    update: Mapping[tuple[int, str, str], frozenset[int]]
    weights: tuple[Mapping[str, float], ...] | None = None

    @property
    def num_nodes(self) -> int:
        return len(self.actions)


@dataclass(frozen=True)
class ExplicitModel:
    """A POMDP state by state, with probabilities and labels, before any objective is applied.

    ``transitions[s][a]`` is the distribution delta(s, a) as ((t, p), ...) sorted by t, or
    ``()`` when action a is not enabled in s.  ``states[s]`` is a readable name (for PRISM
    models the valuation ``x=3, y=1``), ``observations[z]`` likewise (the valuation of the
    observables); ``labels[name]`` is the set of states where the label holds (PRISM labels, and
    named observables that are Boolean).  ``variables`` and ``valuations[s]`` give the state as
    a tuple of variable values.  An objective (``explicit/objective.py``) turns it into an
    :class:`ExplicitPomdp`.
    """

    name: str
    states: tuple[str, ...]
    actions: tuple[str, ...]
    observations: tuple[str, ...]
    observation: tuple[int, ...]
    initial: int
    transitions: tuple[tuple[tuple[tuple[int, float], ...], ...], ...]
    labels: Mapping[str, frozenset[int]]
    variables: tuple[str, ...] = ()
    valuations: tuple[tuple[int | bool, ...], ...] = ()

    @property
    def num_states(self) -> int:
        return len(self.states)

    @property
    def num_choices(self) -> int:
        """Enabled (state, action) pairs, as Storm counts choices."""
        return sum(1 for row in self.transitions for dist in row if dist)


@dataclass(frozen=True)
class Automaton:
    """A deterministic, complete, transition-based parity automaton with min-even acceptance.

    Letters are sets of atomic propositions (names in ``aps``).  The automaton is built over an
    explicit alphabet ``letters`` (all 2^|aps| letters, or only those a model produces):
    ``step[q][i] = (q', priority)`` is the edge from q on ``letters[i]``.  A run is accepting
    iff the minimum priority seen infinitely often is even.  ``names[q]`` is for output.
    """

    aps: tuple[str, ...]
    letters: tuple[frozenset[str], ...]
    initial: int
    step: tuple[tuple[tuple[int, int], ...], ...]
    names: tuple[str, ...] = ()

    @property
    def num_states(self) -> int:
        return len(self.step)

    def priorities(self) -> frozenset[int]:
        return frozenset(p for row in self.step for _, p in row)
