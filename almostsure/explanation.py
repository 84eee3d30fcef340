"""The explanation of a NO, by either engine, in the user's terms.

``explicit.explain.explain_no`` works on the parity POMDP state by state: a shortest sequence
of enabled actions and observations to a belief holding a state from which no path satisfies
the objective (never through the losing sink).  A model the BDD engine solved is built state
by state for it up to EXPLAIN_STATES states (and ``--max-states``), so both engines give the
same explanation there; beyond, ``symbolic.explain.explain_no`` runs the same search on BDDs.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

from almostsure.frontend.limits import StateLimitReached
from almostsure.frontend.report import objective_words

if TYPE_CHECKING:
    from .api import Request
    from .loading import Loaded
    from .loading_symbolic import SymbolicLoaded

EXPLAIN_STATES = 100_000
"""The BDD engine's NO is explained on the model built state by state (as the explicit
engine explains it) up to this many states (and ``--max-states``), on BDDs beyond."""


def explanation(loaded: Loaded | SymbolicLoaded, request: Request) -> dict[str, Any]:
    """The explanation of a NO on ``loaded`` (see the module docstring)."""
    from almostsure.explicit.explain import explain_no
    from .loading import Loaded, load_model
    product = "automaton_states" in loaded.info
    if not isinstance(loaded, Loaded):
        m = loaded.pomdp
        bound = min(request.max_states or EXPLAIN_STATES, EXPLAIN_STATES)
        try:
            if m.enc.bdd.count(m.states, nvars=len(m.enc.vars(m.state))) > bound:
                raise StateLimitReached("explained on BDDs")
            loaded = load_model(replace(request, max_states=bound))
        except StateLimitReached:
            from almostsure.symbolic.explain import explain_no as symbolic_explain
            return symbolic_explain(m, objective_text(loaded, request),
                                    _model_state if product else str)
    g = loaded.pomdp
    names = [_model_state(name) for name in g.states] if product else None
    return explain_no(g, objective_text(loaded, request), sink_index(loaded), names)


def _model_state(name: str) -> str:
    """The model's state of a product state named ``s | q``."""
    return name.split(" | ", 1)[0]


def objective_text(loaded: Loaded | SymbolicLoaded, request: Request) -> str:
    """The objective as the user wrote it: the ``ltl`` text, else
    ``frontend.report.objective_words``."""
    if request.ltl is not None:
        return " ".join(request.ltl.split())
    return objective_words(loaded.describe)


def sink_index(loaded: Loaded) -> int | None:
    """The losing sink that ``with_priorities`` added for disabled actions, if any (the last
    state of the parity POMDP)."""
    model = loaded.model
    if model is None or loaded.pomdp.num_states == model.num_states:
        return None
    return model.num_states


def has_sink(loaded: Loaded | SymbolicLoaded) -> bool:
    """Did the objective add the losing sink (either engine)?"""
    from .loading import Loaded
    if isinstance(loaded, Loaded):
        return sink_index(loaded) is not None
    return "sink" in loaded.pomdp.state
