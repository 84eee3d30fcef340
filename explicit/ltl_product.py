"""Product of a POMDP with a deterministic parity automaton (LTL.md 3.5), state by state.

For a model G with labelling L(s) = {ap | s in ap_states[ap]} and a transition-based min-even
DPA A = (Q, q0, delta, prio), the product has states (s, q, p):

* initial (s0, q, p) with (q, p) = delta(q0, L(s0))  -- so ``F t`` holds at once if t in L(s0);
* (s, q, p) --a--> (s', q', p') with probability delta_G(s, a)(s') and (q', p') = delta(q, L(s'));
* priority of (s, q, p) = p, the priority of the automaton edge that entered it;
* observation of (s, q, p) = O(s): the automaton state is *not* observable (it would leak
  label information the controller does not have).

Only the reachable part is built, breadth first.  A play of the product wins the parity
objective iff the corresponding play of G satisfies the automaton's language.
"""

from __future__ import annotations

from collections.abc import Mapping

from almostsure.frontend.ir import Automaton, ExplicitModel


def letter_of(model: ExplicitModel, ap_states: Mapping[str, frozenset[int]],
              aps: tuple[str, ...], s: int) -> frozenset[str]:
    """L(s): the atomic propositions that hold in state s."""
    return frozenset(ap for ap in aps if s in ap_states[ap])


def automaton_product(model: ExplicitModel, automaton: Automaton,
                      ap_states: Mapping[str, frozenset[int]]) -> tuple[ExplicitModel, tuple[int, ...]]:
    """The product model (with probabilities and lifted labels) and its state priorities."""
    letter_index = {letter: i for i, letter in enumerate(automaton.letters)}
    letters = [letter_index[letter_of(model, ap_states, automaton.aps, s)]
               for s in range(model.num_states)]
    index: dict[tuple[int, int, int], int] = {}
    order: list[tuple[int, int, int]] = []

    def state(s: int, q_prev: int) -> int:
        q, p = automaton.step[q_prev][letters[s]]
        key = (s, q, p)
        if key not in index:
            index[key] = len(order)
            order.append(key)
        return index[key]

    state(model.initial, automaton.initial)
    transitions = []
    i = 0
    while i < len(order):
        s, q, _ = order[i]
        transitions.append(tuple(tuple(sorted((state(t, q), prob) for t, prob in dist
                                              if prob > 0))
                                 for dist in model.transitions[s]))
        i += 1
    names = automaton.names or tuple(f"q{q}" for q in range(automaton.num_states))
    product = ExplicitModel(
        name=model.name,
        states=tuple(f"{model.states[s]} | {names[q]}" for s, q, _ in order),
        actions=model.actions,
        observations=model.observations,
        observation=tuple(model.observation[s] for s, _, _ in order),
        initial=0,
        transitions=tuple(transitions),
        labels={name: frozenset(i for i, (s, _, _) in enumerate(order) if s in members)
                for name, members in model.labels.items()},
        variables=model.variables,
        valuations=tuple(model.valuations[s] for s, _, _ in order) if model.valuations else ())
    return product, tuple(p for _, _, p in order)
