"""PRISM state formulas and integer expressions evaluated on the states of a model:
:func:`states_satisfying` (⟦φ⟧ = {s | s ⊨ φ}), :func:`state_priorities` (``--parity``),
:func:`check_expression` (the same type and name checks without states, for the BDD engine's
messages) and :func:`constant_values` (the ``const`` declarations of a properties file).
Engine-neutral: both engines and the loaders use them.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping, Sequence

from .errors import InputError
from .ir import ExplicitModel
from .prism_ast import Binary, Call, Constant, Expr, Ite, LabelRef, Literal, Name, Pos, Unary
from .props import show_expr

Value = int | float | bool
FORMULA_EXPECTED = "a state formula must be Boolean"
PRIORITY_EXPECTED = "a priority must be an integer expression"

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
_ARITY = {"min": 2, "max": 2, "floor": 1, "ceil": 1, "pow": 2, "mod": 2, "log": 2, "%": 2}
# "%": Storm's modulo operator in a model's formula (the parser's Call("%", (a, b))).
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
            known = ", ".join(name for name in _ARITY if name != "%")
            raise self.error(f"unknown function {func} (functions: {known})",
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
        if func in ("mod", "%") and not all_int:
            raise self.error(f"{func} takes int arguments", expr.pos)
        operation = {"mod": operator.mod, "%": _storm_modulo, "log": math.log,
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


def _storm_modulo(a: int, b: int) -> int:
    """Storm's ``a % b`` (``frontend.prism_semantics.storm_modulo``)."""
    if b == 0:
        raise ZeroDivisionError("modulo by zero")
    r = abs(a) % abs(b)
    return r if a >= 0 else -r + b


def _int_power(base: int, exponent: int) -> int:
    if exponent < 0:
        raise ValueError("negative exponent of an int power")
    return base ** exponent
