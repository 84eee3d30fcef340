r"""PRISM expressions on BDDs: an expression as the partition of the states by its value.

An int, double or Boolean expression e is a :class:`Value`: its static type (PRISM's, as
``frontend/prism_semantics.py`` types it) and the partition {v: [[e = v]]} of the states by
the value v it takes, finite because every variable has a finite range.  A Boolean is the
partition {True: [[e]], False: [[~e]]}.  Operators combine partitions pairwise,

    [[f(a, b) = v]] = \/ { [[a = x]] /\ [[b = y]] | f(x, y) = v },

with the runtime functions of the explicit builder (:data:`frontend.prism_semantics.RUNTIME`),
so that values, including their int or double Python type, are those it computes.  Evaluation
errors of those functions (``mod`` by a non-positive number, ``pow`` with a negative int
exponent, ``floor`` of infinity) do not stop the evaluation: each is kept with the states
where it happens, masked by short-circuit evaluation as Python evaluates the explicit
builder's code (``a & b`` evaluates b only where a holds, ``c ? x : y`` evaluates x only
where c holds), so that the caller can report it in a reachable state.  Constant
subexpressions are folded as the compiler folds them (a constant of type double is a float).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from itertools import product
from typing import Any

from almostsure.frontend.errors import InputError
from almostsure.frontend.prism_ast import Binary, Call, Expr, Ite, LabelRef, Literal, Name, Pos, Unary
from almostsure.frontend.prism_semantics import (ARITHMETIC, COMPARISON, EvalError, Semantics, Var,
                                      arithmetic_type, call_spec, ite_type, literal)

from . import ops
from .backend import Bdd, Manager

MAX_VALUES = 100_000
"""Most distinct values one expression may take, and most value pairs an operator may
combine (the partitions are built value by value)."""

ErrorKey = tuple[str, str, tuple[int, int] | None]
"""An evaluation error: exception class name, message and position (None: no position)."""


class BeyondSymbolic(InputError):
    """A model beyond what the symbolic builder takes (not a mistake in it: too many values
    of one expression, too deep a nesting); the explicit builder may still read it."""


@dataclass(frozen=True)
class Value:
    """An expression on BDDs: ``parts[v]`` = the states where it takes the value v (disjoint,
    none FALSE), ``errors[key]`` = (exception, the states where evaluating it raises that),
    ``const`` whether it is made of constants only (then folded)."""

    type: str
    parts: Mapping[Any, Bdd]
    errors: Mapping[ErrorKey, tuple[Exception, Bdd]]
    const: bool = False

    def holds(self, bdd: Manager) -> Bdd:
        """[[e]] for a Boolean expression."""
        return self.parts.get(True, bdd.false)

    def where(self, test: Callable[[Any], bool], bdd: Manager) -> Bdd:
        r"""\/ {[[e = v]] | test(v)}."""
        u = bdd.false
        for v, part in self.parts.items():
            if test(v):
                u |= part
        return u

    def value_at(self, assignment: Mapping[str, bool]) -> Any:
        """The value in one state (a full assignment of the bits the parts depend on)."""
        for v, part in self.parts.items():
            if ops.cofactor(part, assignment) == part.bdd.true:
                return v
        raise ValueError("the expression has no value in this state")


def constant(value: Any, typ: str, bdd: Manager) -> Value:
    """A constant of type ``typ`` (folded as the compiler folds: a double is a float)."""
    return Value(typ, {literal(value, typ).value: bdd.true}, {}, const=True)


def boolean(u: Bdd) -> Value:
    """The Boolean expression whose truth set is ``u``."""
    parts = {True: u, False: ~u}
    return Value("bool", {v: p for v, p in parts.items() if p != u.bdd.false}, {})


def masked(errors: Mapping[ErrorKey, tuple[Exception, Bdd]], mask: Bdd
           ) -> dict[ErrorKey, tuple[Exception, Bdd]]:
    """The errors restricted to the states of ``mask``."""
    kept = {}
    for key, (err, u) in errors.items():
        u &= mask
        if u != mask.bdd.false:
            kept[key] = (err, u)
    return kept


def merged(*errors: Mapping[ErrorKey, tuple[Exception, Bdd]]
           ) -> dict[ErrorKey, tuple[Exception, Bdd]]:
    """The union of several error maps."""
    out: dict[ErrorKey, tuple[Exception, Bdd]] = {}
    for each in errors:
        for key, (err, u) in each.items():
            out[key] = (err, out[key][1] | u) if key in out else (err, u)
    return out


class Evaluator:
    """Evaluates expressions of one program (names resolved by its :class:`Semantics`) to
    :class:`Value` s; ``variable`` gives a variable's partition, ``label`` the truth set of
    a quoted name (None: the model's own labels and observables, by their definitions).
    Formulas, labels and observables are evaluated once each."""

    def __init__(self, sem: Semantics, bdd: Manager, variable: Callable[[Var], Value],
                 label: Callable[[str], Bdd] | None = None,
                 max_values: int = MAX_VALUES) -> None:
        self.sem = sem
        self.bdd = bdd
        self.variable = variable
        self.label = label
        self.max_values = max_values
        self.formulas: dict[str, Value] = {}
        self.quoted: dict[str, Value] = {}

    def value(self, e: Expr) -> Value:
        """[[e]] (``e`` type-checked already)."""
        if isinstance(e, Literal):
            typ = "bool" if isinstance(e.value, bool) else \
                "int" if isinstance(e.value, int) else "double"
            return constant(e.value, typ, self.bdd)
        if isinstance(e, Name):
            return self.name(e)
        if isinstance(e, LabelRef):
            return self.quoted_name(e.name)
        if isinstance(e, Unary):
            return self.unary(e)
        if isinstance(e, Binary):
            return self.binary(e)
        if isinstance(e, Ite):
            return self.ite(e)
        if isinstance(e, Call):
            return self.call(e)
        raise AssertionError(f"unknown expression {e!r}")

    def truth(self, e: Expr) -> Bdd:
        """[[e]] for a Boolean expression (its errors dropped)."""
        return self.value(e).holds(self.bdd)

    def name(self, e: Name) -> Value:
        """A constant, a formula or a variable (in the compiler's order of precedence)."""
        sem = self.sem
        if e.name in sem.constant_decls:
            code = sem.constant_values[e.name]
            return constant(code.value, code.type, self.bdd)
        if e.name in sem.formulas:
            if e.name not in self.formulas:
                self.formulas[e.name] = self.value(sem.formulas[e.name].expr)
            return self.formulas[e.name]
        var = sem.variables[e.name]
        if var.type != "bool":
            self.check_size(var.high - var.low + 1, e.pos)
        return self.variable(var)

    def quoted_name(self, name: str) -> Value:
        """A label or observable: the model's definition, or the given truth set."""
        if self.label is not None:
            return boolean(self.label(name))
        if name not in self.quoted:
            self.quoted[name] = self.value(self.sem.quoted[name][2])
        return self.quoted[name]

    def unary(self, e: Unary) -> Value:
        """``!a`` or ``-a``."""
        a = self.value(e.operand)
        f = (lambda x: not x) if e.op == "!" else (lambda x: -x)
        return self.apply(f, [a], a.type, e.pos)

    def binary(self, e: Binary) -> Value:
        """Logical operators (short-circuit where Python's are), comparisons, arithmetic."""
        a, b = self.value(e.left), self.value(e.right)
        if e.op in ("&", "|", "=>"):
            return self.logical(e.op, a, b)
        if e.op in ("=", "!=", "<=>"):
            op = "!=" if e.op == "!=" else "=="
            return self.apply(COMPARISON[op], [a, b], "bool", e.pos)
        if e.op in COMPARISON:
            return self.apply(COMPARISON[e.op], [a, b], "bool", e.pos)
        typ = arithmetic_type(e.op, a.type, b.type)
        return self.apply(ARITHMETIC[e.op], [a, b], typ, e.pos)

    def logical(self, op: str, a: Value, b: Value) -> Value:
        r"""a & b, a | b, a => b; b counts only where it is evaluated: where a holds (& and =>)
        or fails (|)."""
        bdd = self.bdd
        x, y = a.holds(bdd), b.holds(bdd)
        if op == "&":
            truth, needed = x & y, x
        elif op == "|":
            truth, needed = x | y, a.parts.get(False, bdd.false)
        else:
            truth, needed = ~x | y, x
        value = boolean(truth)
        if a.const and b.const:
            return constant(value.holds(bdd) == bdd.true, "bool", bdd)
        return Value("bool", value.parts, merged(a.errors, masked(b.errors, needed)))

    def ite(self, e: Ite) -> Value:
        r"""[[c ? x : y = v]] = ([[c]] /\ [[x = v]]) \/ ([[~c]] /\ [[y = v]])."""
        bdd = self.bdd
        c, x, y = self.value(e.cond), self.value(e.then), self.value(e.else_)
        typ = ite_type(x.type, y.type)
        if c.const:
            chosen = x if c.holds(bdd) == bdd.true else y
            if chosen.const:
                (v,) = chosen.parts
                return constant(v, typ, bdd)
            return Value(typ, chosen.parts, chosen.errors)
        yes, no = c.holds(bdd), c.parts.get(False, bdd.false)
        parts: dict[Any, Bdd] = {}
        for side, mask in ((x, yes), (y, no)):
            for v, part in side.parts.items():
                part &= mask
                if part != bdd.false:
                    parts[v] = parts[v] | part if v in parts else part
        self.check_size(len(parts), e.pos)
        return Value(typ, parts, merged(c.errors, masked(x.errors, yes), masked(y.errors, no)))

    def call(self, e: Call) -> Value:
        """A built-in function (``min``/``max`` of several arguments pairwise, left to right)."""
        args = [self.value(a) for a in e.args]
        typ, impl, _, with_pos = call_spec(e.func, [a.type for a in args])
        if impl is None:
            return args[0]
        if with_pos:
            pos = (e.pos.line, e.pos.column)
            return self.apply(lambda *xs: impl(*xs, pos), args, typ, e.pos)
        result = args[0]
        for arg in args[1:]:
            result = self.apply(impl, [result, arg], typ, e.pos)
        return result

    def apply(self, f: Callable[..., Any], args: list[Value], typ: str, at: Pos) -> Value:
        r"""[[f(a, b, ...) = v]] = \/ {[[a = x]] /\ [[b = y]] /\ ... | f(x, y, ...) = v}, with
        the combinations where f raises kept as errors (without their tracebacks, which would
        hold BDDs in a reference cycle; a size error cites ``at``)."""
        bdd = self.bdd
        self.check_size(_product_size(args), at)
        parts: dict[Any, Bdd] = {}
        errors = merged(*(a.errors for a in args))
        for combination in product(*(a.parts.items() for a in args)):
            u = bdd.true
            for _, part in combination:
                u &= part
            if u == bdd.false:
                continue
            try:
                v = f(*(x for x, _ in combination))
            except EvalError as err:
                key: ErrorKey = ("EvalError", err.message, err.pos)
                errors = merged(errors, {key: (err.with_traceback(None), u)})
                continue
            except (OverflowError, ValueError, ZeroDivisionError) as err:
                key = (type(err).__name__, str(err), None)
                errors = merged(errors, {key: (err.with_traceback(None), u)})
                continue
            parts[v] = parts[v] | u if v in parts else u
        self.check_size(len(parts), at)
        if all(a.const for a in args) and len(parts) == 1:
            (v,) = parts
            return constant(v, typ, bdd)
        return Value(typ, parts, errors)

    def check_size(self, count: int, at: Pos) -> None:
        """Refuse an expression with more than ``max_values`` values (or value pairs)."""
        if count > self.max_values:
            err = self.sem.error(f"this expression takes more than {self.max_values} distinct "
                                 "values (or combines more value pairs), too many for the "
                                 "symbolic builder", at)
            raise BeyondSymbolic(err.message, err.file, err.line, err.column)


def _product_size(args: Iterable[Value]) -> int:
    """The number of value combinations of ``args``."""
    n = 1
    for a in args:
        n *= len(a.parts)
    return n


def refile(err: InputError, file: str) -> InputError:
    """The same error, citing ``file`` (for expressions that come from a property)."""
    return InputError(err.message, file, err.line, err.column)
