"""Abstract syntax of the PRISM language subset (POMDP dialect of PRISM and Storm).

The parser (``frontend/prism_parser.py``) produces these frozen objects; builders (the explicit
one in ``explicit/prism_build.py``, the symbolic one later) consume them.  Every node carries
its position, so that semantic errors (undefined names, out-of-range updates, probabilities
that do not sum to 1) can name the file, line and column.  Names are not resolved here:
a :class:`Name` may denote a constant, a formula or a variable.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

INT_LIMIT = 2**31 - 1
"""The largest integer literal of models and properties (PRISM's ints are Java's)."""


@dataclass(frozen=True)
class Pos:
    """1-based line and column of a construct in its file."""

    line: int
    column: int


# ----------------------------------------------------------------------------- expressions

@dataclass(frozen=True)
class Literal:
    """An int, double (Python float) or bool literal."""

    value: int | float | bool
    pos: Pos


@dataclass(frozen=True)
class Name:
    """An identifier: constant, formula or variable (resolved by the builder)."""

    name: str
    pos: Pos


@dataclass(frozen=True)
class LabelRef:
    """A quoted label or observable name, ``"goal"`` (in labels and properties)."""

    name: str
    pos: Pos


@dataclass(frozen=True)
class Unary:
    """``!e`` or ``-e``."""

    op: str
    operand: "Expr"
    pos: Pos


@dataclass(frozen=True)
class Binary:
    """Binary operators: ``+ - * /``, ``= != < <= > >=``, ``& | => <=>``."""

    op: str
    left: "Expr"
    right: "Expr"
    pos: Pos


@dataclass(frozen=True)
class Ite:
    """``cond ? then : else_``."""

    cond: "Expr"
    then: "Expr"
    else_: "Expr"
    pos: Pos


@dataclass(frozen=True)
class Call:
    """Built-in functions: ``min max floor ceil pow mod log`` (``func(args)``)."""

    func: str
    args: tuple["Expr", ...]
    pos: Pos


Expr = Union[Literal, Name, LabelRef, Unary, Binary, Ite, Call]


# ---------------------------------------------------------------------------- declarations

@dataclass(frozen=True)
class Constant:
    """``const [int|double|bool] name [= value];`` (type None: untyped, which is int)."""

    name: str
    type: str | None
    value: Expr | None
    pos: Pos


@dataclass(frozen=True)
class Formula:
    """``formula name = expr;``: an inline macro."""

    name: str
    expr: Expr
    pos: Pos


@dataclass(frozen=True)
class Label:
    """``label "name" = expr;``."""

    name: str
    expr: Expr
    pos: Pos


@dataclass(frozen=True)
class Variable:
    """``name : [low..high] [init e];`` (type "int") or ``name : bool [init e];`` ("bool").

    ``init`` None means the lower bound (false for bool).
    """

    name: str
    type: str
    low: Expr | None
    high: Expr | None
    init: Expr | None
    pos: Pos


@dataclass(frozen=True)
class Assignment:
    """``(x' = e)``."""

    variable: str
    expr: Expr
    pos: Pos


@dataclass(frozen=True)
class Branch:
    """``p : (x'=e) & (y'=f)``; probability None means 1; no assignments means ``true``."""

    probability: Expr | None
    assignments: tuple[Assignment, ...]
    pos: Pos


@dataclass(frozen=True)
class Command:
    """``[action] guard -> branches;``; action None for ``[]``."""

    action: str | None
    guard: Expr
    branches: tuple[Branch, ...]
    pos: Pos


@dataclass(frozen=True)
class Module:
    """``module name ... endmodule``."""

    name: str
    variables: tuple[Variable, ...]
    commands: tuple[Command, ...]
    pos: Pos


@dataclass(frozen=True)
class RenamedModule:
    """``module name = base [old=new, ...] endmodule``."""

    name: str
    base: str
    renaming: tuple[tuple[str, str], ...]
    pos: Pos


@dataclass(frozen=True)
class Observable:
    """``observable "name" = expr;``: a named observable expression."""

    name: str
    expr: Expr
    pos: Pos


@dataclass(frozen=True)
class ObservableVariable:
    """One variable listed in an ``observables ... endobservables`` block."""

    name: str
    pos: Pos


@dataclass(frozen=True)
class RewardItem:
    """``[action] guard : value;`` (action None: a state reward; "" for ``[]``)."""

    action: str | None
    guard: Expr
    value: Expr
    pos: Pos


@dataclass(frozen=True)
class Rewards:
    """``rewards ["name"] ... endrewards``: parsed and kept, not used by the engines."""

    name: str | None
    items: tuple[RewardItem, ...]
    pos: Pos


@dataclass(frozen=True)
class Program:
    """A whole model file, declarations in file order within each kind.

    ``model_type`` is "pomdp", "mdp" or "dtmc".  ``observable_variables`` are the variables of
    all ``observables`` blocks, ``observables`` the named ``observable "n" = e;`` declarations.
    A POMDP with neither is fully observable only if the file says so by listing variables;
    that decision belongs to the builder.  ``storm`` lists the constructs of Storm's dialect
    that PRISM refuses (``file:line:column: what``), which the builders report as warnings.
    """

    file: str
    model_type: str
    constants: tuple[Constant, ...]
    formulas: tuple[Formula, ...]
    labels: tuple[Label, ...]
    globals: tuple[Variable, ...]
    modules: tuple[Module | RenamedModule, ...]
    observable_variables: tuple[ObservableVariable, ...]
    observables: tuple[Observable, ...]
    rewards: tuple[Rewards, ...]
    storm: tuple[str, ...] = ()
