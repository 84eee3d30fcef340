"""From a model and a property to the parity POMDP the engine solves.

* :func:`classify` reads a :class:`~frontend.props.Property` as an :class:`Objective`
  (reachability, reach-avoid or safety on sets of states);
* :func:`apply_objective` encodes an objective on an :class:`~frontend.ir.ExplicitModel` as
  priorities, giving the :class:`~frontend.ir.ExplicitPomdp` of ``explicit.solver.solve``;
* :func:`states_satisfying` evaluates a state formula (a PRISM expression) on every state of a
  model, and :func:`constant_values` the ``const`` declarations of a properties file.

**Which question is answered.**  almostsure decides whether *some* finite-memory controller
satisfies the path formula with probability 1 from the initial state.  That is the meaning of
``Pmax>=1 [phi]`` and ``P>=1 [phi]``, and of ``Pmax=? [phi]`` / ``P=? [phi]`` read as "is the
maximum 1, attained by a controller" (for the reachability, reach-avoid and safety objectives
here, finite memory suffices whenever any controller wins almost surely, ALGORITHM.md 8.1; a
supremum 1 that no controller attains, limit-sure winning, reads as NO).
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

from almostsure.frontend.errors import InputError
from almostsure.frontend.ir import ExplicitModel, ExplicitPomdp
from almostsure.frontend.prism_ast import (Binary, Call, Constant, Expr, Ite, LabelRef, Literal, Name, Pos,
                                Unary)
from almostsure.frontend.props import (Atom, BoolConst, Eventually, Formula, Globally, Property, Until,
                            show_expr)

Value = int | float | bool
KINDS = ("reach", "reach_avoid", "safety")
FORMULA_EXPECTED = "a state formula must be Boolean"
PRIORITY_EXPECTED = "a priority must be an integer expression"
SINK = "⊥"


@dataclass(frozen=True)
class Objective:
    """An objective on the states S of a model, with T = ``target`` and B = ``avoid``.

    * "reach", ``F T``: some state of T is visited (B = ∅);
    * "reach_avoid", ``A U T``: a state of T is visited and every state before it is in A;
      B = S \\ (A ∪ T), the states that lose the play when they come first;
    * "safety", ``G A``: only states of A are visited; T = ∅ and B = S \\ A.
    """

    kind: str
    target: frozenset[int]
    avoid: frozenset[int] = frozenset()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Objective: unknown kind {self.kind!r}")
        if self.target & self.avoid:
            raise ValueError("Objective: target and avoid sets overlap")
        if self.kind == "safety" and self.target:
            raise ValueError("Objective: a safety objective has no target")


# ---------------------------------------------------------------------------- classification


def classify(prop: Property,
             states_satisfying: Callable[[Expr], frozenset[int]]) -> Objective | None:
    """The objective of ``prop``, with ``states_satisfying(e)`` = {s ∈ S | s ⊨ e}, or None when
    the path formula is general LTL (to be translated to a parity automaton).

    Recognised path formulas, with state formulas φ, φ1, φ2 (no temporal operator):
    ``F φ`` -> reach(T = ⟦φ⟧); ``φ1 U φ2`` -> reach-avoid(A = ⟦φ1⟧, T = ⟦φ2⟧), a plain reach
    when A ∪ T = S (``true U φ``); ``G φ`` -> safety(A = ⟦φ⟧).  Questions: ``P``/``Pmax`` with
    ``=?`` or ``>=1`` (see the module docstring); every other property is an InputError at its
    position: ``Pmin``, ``R``, ``filter``, ``multi`` and other bounds.
    """
    _check_question(prop)
    path = prop.path

    def sat(formula: Formula) -> frozenset[int]:
        if isinstance(formula, BoolConst):
            return states_satisfying(Literal(formula.value, formula.pos))
        return states_satisfying(formula.expr)

    if isinstance(path, Eventually) and _is_state(path.operand):
        return Objective("reach", sat(path.operand))
    if isinstance(path, Until) and _is_state(path.left) and _is_state(path.right):
        target = sat(path.right)
        avoid = sat(BoolConst(True, path.pos)) - sat(path.left) - target
        return Objective("reach_avoid" if avoid else "reach", target, avoid)
    if isinstance(path, Globally) and _is_state(path.operand):
        return Objective("safety", frozenset(),
                         sat(BoolConst(True, path.pos)) - sat(path.operand))
    return None


def _is_state(formula: Formula) -> bool:
    return isinstance(formula, (Atom, BoolConst))


def _check_question(prop: Property) -> None:
    """InputError unless ``prop`` asks whether some controller wins with probability 1."""
    if prop.kind == "filter":
        raise _refusal(prop, "filter(...) properties are not supported; almostsure answers for "
                             "the initial state (give the P operator alone)")
    if prop.kind == "multi":
        raise _refusal(prop, "multi-objective properties (multi(...)) are not supported")
    if prop.kind == "R":
        raise _refusal(prop, "reward properties (R operator) are not supported; almostsure "
                             "decides probability-1 objectives (use P)")
    if prop.operator == "min":
        raise _refusal(prop, "Pmin asks about every controller; almostsure decides whether "
                             "some controller wins almost surely")
    if prop.bound not in (("=?",), (">=", 1.0)):
        relation, value = prop.bound
        raise _refusal(prop, f"the probability bound {relation}{value:g} is not supported; "
                             "almostsure decides whether some controller wins with probability "
                             "1 (use Pmax=? or P>=1)")


def _refusal(prop: Property, message: str) -> InputError:
    return InputError(message, prop.file, prop.pos.line, prop.pos.column)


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


def fresh_name(name: str, taken: Sequence[str]) -> str:
    while name in taken:
        name += "'"
    return name


# -------------------------------------------------------------------------------- evaluation

Compiled = tuple[str, Callable[[int], Value]]
"""The type ("bool", "int" or "double") of an expression and its value in state s."""


def states_satisfying(model: ExplicitModel, expr: Expr,
                      constants: Mapping[str, Value] | None = None,
                      file: str = "<--prop>") -> frozenset[int]:
    """⟦expr⟧ = {s ∈ S | s ⊨ expr} for a Boolean PRISM expression over the model's variables
    (``model.variables`` / ``model.valuations``), ``constants`` and labels (``"name"`` holds in
    ``model.labels[name]``; ``"init"``, if the model has no such label, in the initial state).
    Unknown names and type errors are InputErrors at their position in ``file``."""
    value = _compiled(model, expr, "bool", FORMULA_EXPECTED, constants, file)
    return frozenset(s for s in range(model.num_states) if value(s))


def state_priorities(model: ExplicitModel, expr: Expr,
                     constants: Mapping[str, Value] | None = None,
                     file: str = "<--parity>") -> tuple[int, ...]:
    """p(s) = ⟦expr⟧(s) for an integer PRISM expression (``--parity``); p(s) must be >= 0."""
    value = _compiled(model, expr, "int", PRIORITY_EXPECTED, constants, file)
    priorities = tuple(value(s) for s in range(model.num_states))
    for s, p in enumerate(priorities):
        if p < 0:
            raise _at(f"priority {p} of state {model.states[s]} is negative; priorities are "
                      f"natural numbers", expr.pos, file)
    return priorities


def _compiled(model: ExplicitModel, expr: Expr, kind: str, wrong: str,
              constants: Mapping[str, Value] | None, file: str) -> Callable[[int], Value]:
    """``expr`` compiled over the states of ``model``; an InputError unless of type ``kind``."""
    compiler = _Compiler(model.variables, model.valuations, _labels(model),
                         constants or {}, file)
    return _of_kind(compiler, expr, kind, wrong)


def check_expression(expr: Expr, kind: str, wrong: str, variables: Sequence[str],
                     sample: Sequence[int | bool], labels: Sequence[str],
                     constants: Mapping[str, Value], file: str) -> None:
    """The InputError that :func:`states_satisfying` (``kind`` "bool") or
    :func:`state_priorities` ("int") raises for ``expr`` (unknown names and labels, types;
    ``wrong`` says what was expected), for a model given by its variable names, one state's
    values (for their types), its label names and its constants: the symbolic engine's
    check, so that both engines give the same messages."""
    compiler = _Compiler(variables, [sample], {name: frozenset() for name in ("init", *labels)},
                         constants, file)
    _of_kind(compiler, expr, kind, wrong)


def _of_kind(compiler: _Compiler, expr: Expr, kind: str, wrong: str) -> Callable[[int], Value]:
    found, value = compiler.compile(expr)
    if found != kind:
        raise compiler.error(f"{wrong}, but {show_expr(expr)} is {found}", expr.pos)
    return value


def constant_values(declared: Sequence[Constant], given: Mapping[str, Value],
                    file: str) -> dict[str, Value]:
    """``given`` (the model's constants and those set on the command line) extended by the
    ``const`` declarations of a properties file, in order: ``const double p = 1/2;`` is
    evaluated, ``const int K;`` must be in ``given``.  Values take the declared type (an int
    is accepted for a double)."""
    values = dict(given)
    for constant in declared:
        if constant.value is None:
            if constant.name not in values:
                raise _at(f"constant {constant.name} has no value", constant.pos, file)
            value, kind = values[constant.name], _type_of(values[constant.name])
        else:
            if constant.name in values:
                raise _at(f"constant {constant.name} is already defined", constant.pos, file)
            kind, compiled = _Compiler((), (), {}, values, file).compile(constant.value)
            value = compiled(0)
        values[constant.name] = _coerce(value, kind, constant, file)
    return values


def _coerce(value: Value, kind: str, constant: Constant, file: str) -> Value:
    """``value`` (of type ``kind``) as the declared type of ``constant`` (untyped: int)."""
    declared = constant.type or "int"
    if declared == kind:
        return value
    if declared == "double" and kind == "int":
        return float(value)
    raise _at(f"constant {constant.name} is declared {declared} but its value is {kind}",
              constant.pos, file)


def _labels(model: ExplicitModel) -> Mapping[str, frozenset[int]]:
    """The model's labels, with PRISM's built-in ``"init"`` unless the model defines it."""
    return {"init": frozenset({model.initial}), **model.labels}


def _type_of(value: Value) -> str:
    return "bool" if isinstance(value, bool) else "int" if isinstance(value, int) else "double"


def _at(message: str, pos: Pos, file: str) -> InputError:
    return InputError(message, file, pos.line, pos.column)


_BOOL = ("bool",)
_NUMERIC = ("int", "double")
_LOGIC: dict[str, Callable[[Callable[[int], Value], Callable[[int], Value]],
                           Callable[[int], Value]]] = {
    "&": lambda f, g: lambda s: f(s) and g(s),
    "|": lambda f, g: lambda s: f(s) or g(s),
    "=>": lambda f, g: lambda s: not f(s) or g(s),
    "<=>": lambda f, g: lambda s: f(s) == g(s),
}
_COMPARISONS: dict[str, Callable[[Value, Value], bool]] = {
    "=": lambda a, b: a == b, "!=": lambda a, b: a != b,
    "<": lambda a, b: a < b, "<=": lambda a, b: a <= b,
    ">": lambda a, b: a > b, ">=": lambda a, b: a >= b,
}
_ARITHMETIC: dict[str, Callable[[Value, Value], Value]] = {
    "+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b,
}
_ARITY = {"min": 2, "max": 2, "floor": 1, "ceil": 1, "pow": 2, "mod": 2, "log": 2}
_VARIADIC = ("min", "max")


class _Compiler:
    """Type-checks a PRISM expression once and turns it into a function of the state index.

    Types are PRISM's: "bool", "int", "double"; int mixes with double (giving double), ``/``
    always gives double, ``floor``/``ceil`` give int, ``min``/``max`` (two or more arguments)
    and ``pow`` give int for int arguments, ``mod`` takes ints, ``log(x, b)`` is double.
    """

    def __init__(self, variables: Sequence[str], valuations: Sequence[Sequence[int | bool]],
                 labels: Mapping[str, frozenset[int]], constants: Mapping[str, Value],
                 file: str) -> None:
        self._variables = {name: i for i, name in enumerate(variables)}
        self._valuations = valuations
        self._labels = labels
        self._constants = constants
        self._file = file

    def error(self, message: str, pos: Pos) -> InputError:
        return _at(message, pos, self._file)

    def compile(self, expr: Expr) -> Compiled:
        match expr:
            case Literal(value=value):
                return _type_of(value), lambda s: value
            case Name():
                return self._name(expr)
            case LabelRef():
                return self._label(expr)
            case Unary(op="!"):
                return "bool", _negate(self._typed(expr.operand, _BOOL, "!")[1])
            case Unary():
                kind, value = self._typed(expr.operand, _NUMERIC, "-")
                return kind, lambda s: -value(s)
            case Binary():
                return self._binary(expr)
            case Ite():
                return self._ite(expr)
            case Call():
                return self._call(expr)
        raise TypeError(f"not a PRISM expression: {expr!r}")

    def _name(self, expr: Name) -> Compiled:
        if expr.name in self._variables:
            i = self._variables[expr.name]
            valuations = self._valuations
            return _type_of(valuations[0][i]), lambda s: valuations[s][i]
        if expr.name in self._constants:
            value = self._constants[expr.name]
            return _type_of(value), lambda s: value
        known = ", ".join(list(self._variables) + list(self._constants)) or "none"
        raise self.error(f"unknown name {expr.name} (variables and constants: {known})",
                         expr.pos)

    def _label(self, expr: LabelRef) -> Compiled:
        if expr.name not in self._labels:
            known = ", ".join(f'"{name}"' for name in self._labels)
            raise self.error(f'unknown label "{expr.name}" (labels: {known})', expr.pos)
        return "bool", self._labels[expr.name].__contains__

    def _typed(self, expr: Expr, kinds: tuple[str, ...], op: str) -> Compiled:
        """``expr`` compiled, with an InputError unless its type is one of ``kinds``."""
        compiled = self.compile(expr)
        self._check(expr, compiled[0], kinds, op)
        return compiled

    def _check(self, expr: Expr, kind: str, kinds: tuple[str, ...], op: str) -> None:
        if kind not in kinds:
            wanted = "Boolean" if kinds == _BOOL else "a number"
            raise self.error(f"the operand {show_expr(expr)} of {op} must be {wanted}, "
                             f"but it is {kind}", expr.pos)

    def _binary(self, expr: Binary) -> Compiled:
        op = expr.op
        left_kind, left = self.compile(expr.left)
        kinds = _BOOL if op in _LOGIC or (op in ("=", "!=") and left_kind == "bool") \
            else _NUMERIC
        self._check(expr.left, left_kind, kinds, op)
        right_kind, right = self._typed(expr.right, kinds, op)
        if op in _LOGIC:
            return "bool", _LOGIC[op](left, right)
        if op in _COMPARISONS:
            compare = _COMPARISONS[op]
            return "bool", lambda s: compare(left(s), right(s))
        if op == "/":
            return "double", self._divide(left, right, expr.pos)
        apply = _ARITHMETIC[op]
        kind = "int" if left_kind == right_kind == "int" else "double"
        return kind, lambda s: apply(left(s), right(s))

    def _divide(self, left: Callable[[int], Value], right: Callable[[int], Value],
                pos: Pos) -> Callable[[int], Value]:
        def divide(s: int) -> Value:
            denominator = right(s)
            if denominator == 0:
                raise self.error("division by zero", pos)
            return left(s) / denominator
        return divide

    def _ite(self, expr: Ite) -> Compiled:
        _, cond = self._typed(expr.cond, _BOOL, "?")
        (then_kind, then), (else_kind, else_) = self.compile(expr.then), self.compile(expr.else_)
        if then_kind == else_kind:
            kind = then_kind
        elif then_kind in _NUMERIC and else_kind in _NUMERIC:
            kind = "double"
        else:
            raise self.error(f"the branches of ? : have types {then_kind} and {else_kind}",
                             expr.pos)
        return kind, lambda s: then(s) if cond(s) else else_(s)

    def _call(self, expr: Call) -> Compiled:
        func, count = expr.func, len(expr.args)
        if func not in _ARITY:
            raise self.error(f"unknown function {func} (functions: {', '.join(_ARITY)})",
                             expr.pos)
        if count < _ARITY[func] or (func not in _VARIADIC and count != _ARITY[func]):
            wanted = f"at least {_ARITY[func]}" if func in _VARIADIC else _ARITY[func]
            raise self.error(f"{func} takes {wanted} arguments, not {count}", expr.pos)
        compiled = [self._typed(arg, _NUMERIC, func) for arg in expr.args]
        args = [value for _, value in compiled]
        all_int = all(kind == "int" for kind, _ in compiled)
        if func in _VARIADIC:
            pick = min if func == "min" else max
            return ("int" if all_int else "double"), lambda s: pick(a(s) for a in args)
        if func in ("floor", "ceil"):
            rounding = math.floor if func == "floor" else math.ceil
            return "int", lambda s: rounding(args[0](s))
        if func == "mod" and not all_int:
            raise self.error("mod takes int arguments", expr.pos)
        operation = {"mod": operator.mod, "log": math.log,
                     "pow": _int_power if all_int else math.pow}[func]
        kind = "double" if func == "log" or not all_int else "int"
        return kind, self._checked(lambda s: operation(args[0](s), args[1](s)), expr)

    def _checked(self, function: Callable[[int], Value], expr: Call) -> Callable[[int], Value]:
        """``function`` with arithmetic errors (log of 0, mod 0, ...) as InputErrors."""
        def checked(s: int) -> Value:
            try:
                return function(s)
            except (ArithmeticError, ValueError) as err:
                raise self.error(f"{show_expr(expr)} is undefined ({err})", expr.pos) from None
        return checked


def _negate(value: Callable[[int], Value]) -> Callable[[int], Value]:
    return lambda s: not value(s)


def _int_power(base: int, exponent: int) -> int:
    if exponent < 0:
        raise ValueError("negative exponent of an int power")
    return base ** exponent
