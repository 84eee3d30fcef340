"""A POMDP on BDDs before an objective is applied: ``SymbolicModel``, the twin of
``frontend.ir.ExplicitModel``.

Made by ``symbolic/prism_encode.py`` (straight from a PRISM program, no state enumeration),
by ``symbolic/compile.py`` (``compile_model``, from an explicit model) and by the automaton
product (``symbolic/automaton.py``).  ``symbolic/objective.py`` turns it into the
``SymbolicPomdp`` (with priorities) that the solver takes.

Only supports matter for almost-sure questions, so the transition function is the relation
T(s, a, s') = "a is enabled in s and delta(s, a)(s') > 0".
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from almostsure.frontend.prism_ast import Expr

from . import ops
from .backend import Bdd
from .encoding import Encoding, StateCode


@dataclass(frozen=True)
class SymbolicModel:
    """A POMDP by BDDs over the state groups ``state`` (each with a primed copy) and the
    action group ``a`` (action k is the value k of ``a``).

    ``states`` are the reachable states, ``initial`` the one initial state, ``trans`` =
    T(state, a, state'), ``observation[z]`` = O^-1(z) inside ``states`` (a partition of
    ``states``, named by ``observations``), ``labels[name]`` the states where a label holds.
    ``name_of(code)`` names a state given the values of its groups (as ``Encoding.rows``
    decodes them), e.g. ``x=3, y=1``.  ``evaluate(expr)``, where given, is the set of states
    satisfying a Boolean PRISM expression over the model's variables, constants, formulas
    and labels (InputError, with the expression's position, when it is not one);
    ``check(expr, kind, wrong)`` raises the explicit engine's InputError unless ``expr`` is a
    well-formed expression of type ``kind`` ("bool", "int"; ``wrong`` says what was expected).
    ``warnings`` are those of the build, for the command line to print.
    """

    enc: Encoding
    name: str
    actions: tuple[str, ...]
    state: tuple[str, ...]
    states: Bdd
    initial: Bdd
    trans: Bdd
    observations: tuple[str, ...]
    observation: tuple[Bdd, ...]
    labels: Mapping[str, Bdd]
    name_of: Callable[[StateCode], str]
    evaluate: Callable[[Expr], Bdd] | None = None
    check: Callable[[Expr, str, str], None] | None = None
    warnings: tuple[str, ...] = ()

    @property
    def num_actions(self) -> int:
        return len(self.actions)

    @property
    def state_vars(self) -> frozenset[str]:
        """The bits of the current state."""
        return self.enc.vars(self.state)

    def enabled(self) -> Bdd:
        r"""E(s, a) = \E s'. T(s, a, s')."""
        return ops.exist(self.trans, self.enc.vars(self.state, primed=True))

    def count(self, u: Bdd) -> int:
        """The number of states in ``u`` (a BDD over the current state bits)."""
        return int(self.enc.bdd.count(u, nvars=len(self.state_vars)))
