"""The semantics of PRISM-language programs shared by the builders: symbol tables, constants,
module renaming, formula expansion, variable ranges, type checking and the error messages.

:class:`Semantics` resolves a :class:`Program` (constants given as ``--const`` texts): it
evaluates constants, expands renamed modules (formulas expanded first, as in PRISM), registers
variables with their bounds and initial values, and type-checks every command, formula, label,
observable and reward item with PRISM's rules, compiling each expression to Python source over
``v0, v1, ...`` with constants folded (:class:`Code`).  The explicit builder
(``explicit/prism_build.py``) runs that source; the symbolic one (``symbolic/prism_encode.py``)
evaluates the syntax trees on BDDs with the same runtime functions (:data:`RUNTIME`) and type
rules (:func:`arithmetic_type`, :func:`ite_type`, :func:`call_spec`).  The messages of errors
found while building (out-of-range updates, bad probabilities, deadlocks, observations that do
not determine the enabled actions) are made here too, so that both builders word them alike.
"""

from __future__ import annotations

import math
import operator
import re
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping

from almostsure.frontend.errors import InputError
from almostsure.frontend.textfile import quote
from almostsure.frontend.prism_ast import (Assignment, Binary, Branch, Call, Command, Expr, Ite, LabelRef,
                                Literal, Module, Name, Pos, Program, RenamedModule, Unary,
                                Variable)

UNLABELLED = "[]"
DEADLOCK = "[deadlock]"
PROBABILITY_TOLERANCE = 1e-6
BUILTIN_LABELS = ("init", "deadlock")
FUNCTIONS = ("min", "max", "floor", "ceil", "pow", "mod", "log")
_ARITY = {"min": (1, None), "max": (1, None), "floor": (1, 1), "ceil": (1, 1), "pow": (2, 2),
          "mod": (2, 2), "log": (2, 2), "%": (2, 2)}
# "%" is Storm's modulo operator, a % b (the parser's Call("%", (a, b))), not a function name.
_ARTICLE = {"int": "an int", "double": "a double", "bool": "a Boolean"}
_MODEL_ARTICLE = {"mdp": "an mdp", "dtmc": "a dtmc"}
_INT_VALUE = re.compile(r"[+-]?[0-9]+")
MAX_INT_BITS = 4096
"""The largest int a constant expression may reach (bits); PRISM's own ints have 32."""
_DOUBLE_VALUE = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")


# ---- compiled expressions --------------------------------------------------------------------

# Python precedence levels used to print minimal parentheses.
_P_ITE, _P_OR, _P_AND, _P_NOT, _P_CMP, _P_ADD, _P_MUL, _P_NEG, _P_ATOM = range(1, 10)


@dataclass(frozen=True)
class Code:
    """A compiled expression: Python source over ``v0, v1, ...``, its type, and its value if
    it is constant (``src`` is then a literal)."""

    src: str
    type: str
    prec: int
    const: bool = False
    value: Any = None


class EvalError(Exception):
    """An arithmetic error while evaluating an expression (becomes an InputError)."""

    def __init__(self, message: str, pos: tuple[int, int]) -> None:
        super().__init__(message)
        self.message = message
        self.pos = pos


def divide(a: float, b: float) -> float:
    """PRISM's ``/``: always double division, with Java's results for a zero divisor."""
    try:
        return a / b
    except ZeroDivisionError:
        if a != a or a == 0:
            return math.nan
        return math.copysign(math.inf, a) * math.copysign(1.0, b)
    except OverflowError:
        return float(a) / float(b)


def modulo(a: int, b: int, pos: tuple[int, int]) -> int:
    """PRISM's ``mod``: divisor must be positive, result in [0, b)."""
    if b <= 0:
        raise EvalError(f"mod with non-positive divisor {b}", pos)
    return a % b


def storm_modulo(a: int, b: int, pos: tuple[int, int]) -> int:
    """Storm's ``a % b``: ``a >= 0 ? r : r + b`` with r the remainder of a / b rounded
    towards zero (C++'s ``%``), as stormpy's build shows it (tests/test_prism_storm.py):
    the result of ``mod`` for b > 0 except that -3 % 3 is 3; b < 0 is allowed."""
    if b == 0:
        raise EvalError("modulo by zero in '%'", pos)
    r = abs(a) % abs(b)
    return r if a >= 0 else -r + b


def int_power(a: int, b: int, pos: tuple[int, int]) -> int:
    """PRISM's ``pow`` of two ints: an int, negative exponents are errors."""
    if b < 0:
        raise EvalError(f"negative exponent {b} in pow of two ints (write pow(x, y) with a "
                         "double to get a double)", pos)
    if abs(a) > 1 and (b > 64 or (abs(a).bit_length() - 1) * b > MAX_INT_BITS):
        raise EvalError(f"integer overflow in pow({a}, {b})", pos)
    return a ** b


def float_power(a: float, b: float) -> float:
    """``pow`` with a double argument (Java's Math.pow: NaN, not an exception)."""
    try:
        return math.pow(a, b)
    except ValueError:
        return math.nan
    except OverflowError:
        return math.inf


def _rounded(x: float, how: Callable[[float], int], name: str, pos: tuple[int, int]) -> int:
    """``floor`` or ``ceil`` of a double as an int; infinite and NaN values are errors."""
    try:
        return how(x)
    except (ValueError, OverflowError):
        raise EvalError(f"{name} of {x} is not an integer", pos) from None


def floor_of(x: float, pos: tuple[int, int]) -> int:
    return _rounded(x, math.floor, "floor", pos)


def toward_zero(x: float, pos: tuple[int, int]) -> int:
    """A double rounded towards zero, as Storm's builder stores an int expression that divides
    (C++'s cast); infinite and NaN values are errors."""
    try:
        return math.trunc(x)
    except (ValueError, OverflowError):
        raise EvalError(f"the value {x} of an int expression that divides is not finite",
                        pos) from None


def ceil_of(x: float, pos: tuple[int, int]) -> int:
    return _rounded(x, math.ceil, "ceil", pos)


def logarithm(x: float, b: float) -> float:
    """PRISM's ``log(x, b)`` = ln x / ln b, NaN for a bad base, Java's ln for 0 and negatives."""
    if not (b > 0) or b == 1 or math.isinf(b):
        return math.nan

    def ln(y: float) -> float:
        if y != y or y < 0:
            return math.nan
        if y == 0:
            return -math.inf
        return math.log(y)
    return divide(ln(x), ln(b))


RUNTIME = {"_div": divide, "_mod": modulo, "_smod": storm_modulo, "_ipow": int_power,
           "_fpow": float_power, "_floor": floor_of, "_ceil": ceil_of, "_trunc": toward_zero,
           "_log": logarithm,
           "_INF": math.inf, "_NAN": math.nan, "_EvalError": EvalError}


ARITHMETIC: dict[str, Callable[[Any, Any], Any]] = {
    "+": operator.add, "-": operator.sub, "*": operator.mul, "/": divide}
"""The binary arithmetic operators on values (PRISM's ``/`` is :func:`divide`)."""
COMPARISON: dict[str, Callable[[Any, Any], bool]] = {
    "==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
    ">": operator.gt, ">=": operator.ge}
"""The comparisons on values, by their Python operator (PRISM's ``=`` is ``==``)."""


def arithmetic_type(op: str, a: str, b: str) -> str:
    """The type of ``a op b`` for ``+ - * /``: ``/`` and any double give a double."""
    return "double" if op == "/" or "double" in (a, b) else "int"


def ite_type(then: str, else_: str) -> str:
    """The type of ``c ? then : else_`` (an int and a double give a double)."""
    return then if then == else_ else "double"


def call_spec(func: str, types: list[str]
              ) -> tuple[str, Callable[..., Any] | None, str, bool]:
    """(result type, implementation, name in generated code, whether the implementation also
    takes the call's position) of a built-in function applied to arguments of ``types``
    (checked already); implementation None when the call is its only argument (``min`` or
    ``max`` of one argument, ``floor`` or ``ceil`` of an int)."""
    if func in ("min", "max"):
        typ = "double" if "double" in types else "int"
        if len(types) == 1:
            return typ, None, "", False
        return (typ, min, "min", False) if func == "min" else (typ, max, "max", False)
    if func in ("floor", "ceil"):
        if types[0] == "int":
            return "int", None, "", False
        return "int", floor_of if func == "floor" else ceil_of, f"_{func}", True
    if func == "pow":
        if types[0] == types[1] == "int":
            return "int", int_power, "_ipow", True
        return "double", float_power, "_fpow", False
    if func == "mod":
        return "int", modulo, "_mod", True
    if func == "%":
        return "int", storm_modulo, "_smod", True
    return "double", logarithm, "_log", False


def literal(value: Any, typ: str) -> Code:
    """The code of a constant value; OverflowError for an int of more than
    :data:`MAX_INT_BITS` bits."""
    if typ == "int" and not isinstance(value, bool) and abs(value).bit_length() > MAX_INT_BITS:
        raise OverflowError(f"an int of {value.bit_length()} bits")
    if typ == "bool":
        return Code("True" if value else "False", "bool", _P_ATOM, True, bool(value))
    if typ == "double":
        value = float(value)
        if value != value:
            src = "_NAN"
        elif math.isinf(value):
            src = "_INF" if value > 0 else "-_INF"
        else:
            src = repr(value)
    else:
        src = str(value)
    prec = _P_NEG if src.startswith("-") else _P_ATOM
    return Code(src, typ, prec, True, value)


def _wrap(code: Code, prec: int) -> str:
    """``code.src``, parenthesised if it binds less tightly than ``prec``."""
    return code.src if code.prec >= prec else f"({code.src})"


def show_value(value: Any) -> str:
    """A value as PRISM prints it (true/false for Booleans)."""
    if value is True:
        return "true"
    if value is False:
        return "false"
    return str(value)


# ---- the builder -----------------------------------------------------------------------------


@dataclass
class Var:
    """A state variable: index in the state tuple, type, bounds, initial value, owner module."""

    index: int
    name: str
    type: str
    low: int
    high: int
    init: int | bool
    module: int | None
    pos: Pos


@dataclass
class ModuleDef:
    """A module after renaming: its variables' names and its commands."""

    name: str
    variables: tuple[Variable, ...]
    commands: tuple[Command, ...]
    pos: Pos
    base: str | None = None
    actions: list[str] = field(default_factory=list)


@dataclass
class Cmd:
    """A compiled command: guard, and per branch the probability and the assignments."""

    id: int
    module: int
    action: str | None
    pos: Pos
    guard: Code
    branches: list[tuple[Code, dict[int, Code]]]


class Semantics:
    """One run of :func:`build_explicit` (holds the symbol tables and the compiled parts)."""

    def __init__(self, program: Program, constants: Mapping[str, str], fix_deadlocks: bool,
                 disabled_to_sink: bool) -> None:
        self.program = program
        self.file = program.file
        self.given = dict(constants)
        self.fix_deadlocks = fix_deadlocks
        self.disabled_to_sink = disabled_to_sink
        self.warnings: list[str] = list(program.storm)
        self.kinds: dict[str, tuple[str, Pos]] = {}
        self.constant_decls = {c.name: c for c in program.constants}
        self.constant_values: dict[str, Code] = {}
        self.formulas = {f.name: f for f in program.formulas}
        self.formula_cache: dict[tuple[str, bool], Code] = {}
        self.quoted: dict[str, tuple[str, Pos, Expr]] = {}
        self.quoted_cache: dict[str, Code] = {}
        self.quoted_stack: list[str] = []
        self.variables: dict[str, Var] = {}
        self.modules: list[ModuleDef] = []
        self.commands: list[Cmd] = []
        self.labels_order: list[str] = []
        self.truncated: set[Assignment] = set()  # int updates that divide, read as Storm does

    # ---- the whole analysis

    def resolve(self) -> tuple[list[tuple[str, Code]], list[tuple[str, Code]]]:
        """Check and compile the whole program; returns the compiled labels and observables
        (none unless a POMDP), in file order."""
        program = self.program
        self.check_model_type()
        for f in program.formulas:
            self.declare(f.name, "formula", f.pos)
        for c in program.constants:
            self.declare(c.name, "constant", c.pos)
        self.check_formula_cycles()
        self.resolve_modules()
        self.resolve_constants()
        self.resolve_variables()
        self.collect_quoted()
        self.compile_commands()
        for f in program.formulas:
            self.compile(Name(f.name, f.pos), Scope())
        labels = self.labels()
        observables = self.observables() if program.model_type == "pomdp" else []
        self.check_rewards()
        return labels, observables

    def ordered_variables(self) -> list[Var]:
        """The variables in state order (globals, then each module's, in file order)."""
        return sorted(self.variables.values(), key=lambda v: v.index)

    # ---- errors

    def error(self, message: str, pos: Pos | None) -> InputError:
        """An :class:`InputError` in the program's file at ``pos`` (None: no location)."""
        if pos is None:
            return InputError(message, self.file)
        return InputError(message, self.file, pos.line, pos.column)

    def state_text(self, state: tuple) -> str:
        """``x=3, y=1, b=true`` for a state given as the values of all variables, in order."""
        return ", ".join(f"{v.name}={show_value(value)}"
                         for v, value in zip(self.ordered_variables(), state))

    def command_note(self, cmd: Cmd) -> str:
        """`` (command of module 'M2', renamed from 'M1')`` for commands of renamed modules."""
        m = self.modules[cmd.module]
        return "" if m.base is None else \
            f" (command of module '{m.name}', renamed from '{m.base}')"

    def bad_probabilities(self, cmd: Cmd, state: tuple, values: list[float]) -> InputError:
        """The error for probabilities ``values`` of ``cmd`` in ``state`` that are not finite,
        negative or do not sum to 1."""
        text, where = self.state_text(state), self.command_note(cmd)
        for j, v in enumerate(values, start=1):
            if not math.isfinite(v):
                return self.error(f"probability {v} of update {j} is not finite in state "
                                  f"({text}){where}", cmd.pos)
            if v < 0:
                return self.error(f"probability {v} of update {j} is negative in state "
                                  f"({text}){where}", cmd.pos)
        return self.error(f"probabilities sum to {sum(values)!r}, expected 1, in state "
                          f"({text}){where}", cmd.pos)

    def evaluation_error(self, err: EvalError, state: tuple) -> InputError:
        """An error of the runtime functions (``mod``, ``pow``, ``floor``, ``ceil``) in a state."""
        return self.error(f"{err.message} in state ({self.state_text(state)})", Pos(*err.pos))

    def arithmetic_error(self, err: Exception, state: tuple) -> InputError:
        """An arithmetic exception of Python's while evaluating an expression in a state."""
        return self.error(f"arithmetic error ({err}) in state ({self.state_text(state)})", None)

    def out_of_range(self, var: Var, value: int, state: tuple, cmd: Cmd) -> InputError:
        """``cmd`` sets ``var`` to ``value``, outside its range, in ``state``."""
        return self.error(f"value {value} of variable '{var.name}' is out of its range "
                          f"[{var.low}..{var.high}] after an update in state "
                          f"({self.state_text(state)}){self.command_note(cmd)}", cmd.pos)

    def deadlock_error(self, state: tuple) -> InputError:
        """No command is enabled in ``state`` and deadlocks are not fixed."""
        return self.error(f"deadlock in state ({self.state_text(state)}): no command is enabled "
                          "(deadlocks get a self-loop unless --no-fix-deadlocks is given)", None)

    def observation_conflict(self, states: tuple[str, str], observation: str,
                             enabled: tuple[tuple[str, ...], tuple[str, ...]]) -> InputError:
        """Two states (by name) with one observation enable different actions (by name)."""
        first, second = (", ".join(names) or "none" for names in enabled)
        return self.error(
            f"states ({states[0]}) and ({states[1]}) have the same observation ({observation}) "
            f"but enable different actions: {first} vs {second} (PRISM requires the same "
            "actions; the disabled-to-sink option keeps such models)", None)

    # ---- names

    def declare(self, name: str, kind: str, pos: Pos) -> None:
        """Register an identifier; names of formulas, constants and variables are unique."""
        if name in self.kinds:
            other, where = self.kinds[name]
            raise self.error(f"duplicate name '{name}': already used for {_a(other)} at line "
                             f"{where.line}, column {where.column}", pos)
        self.kinds[name] = (kind, pos)

    def declare_quoted(self, name: str, kind: str, pos: Pos, expr: Expr) -> None:
        """Register a label or observable name; they share one namespace (as in PRISM)."""
        if name in self.quoted:
            other, where, _ = self.quoted[name]
            raise self.error(f'duplicate name "{name}": already used for {_a(other)} at line '
                             f"{where.line}, column {where.column}", pos)
        self.quoted[name] = (kind, pos, expr)

    # ---- model type and observables

    def check_model_type(self) -> None:
        """POMDPs must declare observables, MDPs and DTMCs must not (PRISM's rule)."""
        p = self.program
        has_observables = bool(p.observable_variables or p.observables)
        if p.model_type == "pomdp" and not has_observables:
            self.warnings.append(f"{self.file}: a pomdp without observables ('observables ... "
                                 "endobservables' or 'observable \"name\" = ...;'), which PRISM "
                                 "refuses; read as Storm reads it, with one observation for "
                                 "all states")
        if p.model_type != "pomdp" and has_observables:
            first = min([v.pos for v in p.observable_variables] + [o.pos for o in p.observables],
                        key=lambda q: (q.line, q.column))
            why = ("PRISM would read an mdp with observables as a pomdp; declare it 'pomdp'"
                   if p.model_type == "mdp" else "only a pomdp can")
            raise self.error(f"{_MODEL_ARTICLE[p.model_type]} cannot declare observables "
                             f"({why})", first)

    # ---- constants

    def resolve_constants(self) -> None:
        """Check the given values and evaluate every constant (in dependency order)."""
        for name, text in self.given.items():
            decl = self.constant_decls.get(name)
            if decl is None:
                raise self.error(f"unknown constant '{name}' given with --const (the model "
                                 "declares no such constant)", None)
            if decl.value is not None:
                raise self.error(f"constant '{name}' has a value in the file, it cannot also be "
                                 "given with --const", decl.pos)
        for decl in self.program.constants:
            if decl.value is None and decl.name not in self.given:
                raise self.error(f"undefined constant '{decl.name}' (give it with --const "
                                 f"{decl.name}=...)", decl.pos)
        for decl in self.program.constants:
            self.constant(decl.name, [])

    def constant(self, name: str, stack: list[str]) -> Code:
        """The value of constant ``name`` (evaluating the constants it depends on first)."""
        if name in self.constant_values:
            return self.constant_values[name]
        decl = self.constant_decls[name]
        if name in stack:
            cycle = " -> ".join(stack[stack.index(name):] + [name])
            raise self.error(f"cyclic dependency in the definition of constant '{name}' "
                             f"({cycle})", decl.pos)
        typ = decl.type or "int"
        if decl.value is None:
            code = self.given_value(name, typ, decl.pos)
        else:
            scope = Scope(constants_only=True, stack=stack + [name])
            code = self.compile(decl.value, scope)
            if typ == "int":
                code = self.storm_int(decl.value, code, scope,
                                      f"the definition of constant '{name}'")
            if not _castable(code.type, typ):
                raise self.error(f"type mismatch in the definition of constant '{name}': "
                                 f"expected {_ARTICLE[typ]} value, found {_ARTICLE[code.type]} "
                                 "expression", decl.value.pos)
            code = literal(code.value, typ)
        self.constant_values[name] = code
        return code

    def given_value(self, name: str, typ: str, pos: Pos) -> Code:
        """The command-line value of constant ``name``, checked against its type."""
        text = self.given[name]
        if typ == "int" and _INT_VALUE.fullmatch(text):
            sign, digits = ("-" if text[0] == "-" else ""), text.lstrip("+-").lstrip("0")
            try:
                return literal(int(sign + (digits or "0")), "int")
            except (OverflowError, ValueError):         # beyond MAX_INT_BITS, or 4300 digits
                raise self.error(f"value {quote(text)} given for constant '{name}' is too "
                                 f"large, expected at most {MAX_INT_BITS} bits", pos) from None
        if typ == "double" and _DOUBLE_VALUE.fullmatch(text):
            return literal(float(text), "double")
        if typ == "bool" and text in ("true", "false"):
            return literal(text == "true", "bool")
        raise self.error(f"value '{text}' given for constant '{name}' is not {_ARTICLE[typ]}",
                         pos)

    def storm_int(self, expr: Expr, code: Code, scope: "Scope", what: str) -> Code:
        """A constant expression where an int is expected, read as Storm reads it if PRISM
        refuses it only for a division: Storm's ``/`` of two ints is an int (C++'s quotient,
        rounded towards zero), PRISM's is a double.  ``code`` is PRISM's reading."""
        if code.type != "double" or scope.int_division:
            return code
        storm = self.compile(expr, replace(scope, int_division=True))
        if storm.type != "int":
            return code
        self.warnings.append(
            f"{self.file}:{expr.pos.line}:{expr.pos.column}: {what} divides integers with "
            "'/', a double in PRISM, which refuses it here; read as Storm reads it, as an int "
            f"(the quotient rounded towards zero: {storm.value})")
        return storm

    def divides_ints_only(self, e: Expr) -> bool:
        """Whether ``e`` is a double only because it divides: no double literal, constant,
        variable or formula, no ``log`` (Storm's type of it is then int)."""
        if isinstance(e, Literal):
            return not isinstance(e.value, float)
        if isinstance(e, Name) and e.name in self.formulas:
            return self.divides_ints_only(self.formulas[e.name].expr)
        if isinstance(e, Name):
            return self.compile(e, Scope()).type != "double"
        if isinstance(e, Unary):
            operands = [e.operand]
        elif isinstance(e, Binary):
            operands = [e.left, e.right]
        elif isinstance(e, Ite):
            operands = [e.cond, e.then, e.else_]
        elif isinstance(e, Call):
            operands = list(e.args) if e.func != "log" else [Literal(0.0, e.pos)]
        else:
            operands = []
        return all(self.divides_ints_only(x) for x in operands)

    def storm_truncation(self, a: Assignment, code: Code, what: str) -> Code:
        """An int update whose expression divides ints, read as Storm's builder reads it: the
        value computed in doubles, then rounded towards zero (PRISM refuses the double)."""
        pos = (a.expr.pos.line, a.expr.pos.column)
        self.truncated.add(a)
        self.warnings.append(
            f"{self.file}:{pos[0]}:{pos[1]}: {what} divides integers with '/', a double in "
            "PRISM, which refuses it; read as Storm reads it, the value rounded towards zero")
        if code.const:
            try:
                return literal(toward_zero(code.value, pos), "int")
            except EvalError as err:
                raise self.error(err.message, a.expr.pos) from None
        return Code(f"_trunc({code.src}, {pos!r})", "int", _P_ATOM)

    # ---- formulas, labels and observables

    def check_formula_cycles(self) -> None:
        """Formulas may use each other but not in a cycle."""
        state: dict[str, int] = {}

        def visit(name: str, path: list[str]) -> None:
            if state.get(name) == 2:
                return
            if state.get(name) == 1:
                cycle = " -> ".join(path[path.index(name):] + [name])
                raise self.error(f"cyclic dependency in formula '{name}' ({cycle})",
                                 self.formulas[name].pos)
            state[name] = 1
            for used in _names(self.formulas[name].expr):
                if used in self.formulas:
                    visit(used, path + [name])
            state[name] = 2
        for name in self.formulas:
            visit(name, [])

    def expand_formulas(self, expr: Expr) -> Expr:
        """``expr`` with every formula name replaced by its (expanded) definition."""
        def sub(e: Expr) -> Expr | None:
            if isinstance(e, Name) and e.name in self.formulas:
                return self.expand_formulas(self.formulas[e.name].expr)
            return None
        return map_expr(expr, sub)

    # ---- modules and renaming

    def resolve_modules(self) -> None:
        """Turn renamed modules into modules; register all variables (globals first)."""
        plain = {m.name: m for m in self.program.modules if isinstance(m, Module)}
        done: dict[str, ModuleDef] = {}
        names: dict[str, Pos] = {}
        for m in self.program.modules:
            if m.name in names:
                where = names[m.name]
                raise self.error(f"duplicate module name '{m.name}' (first at line {where.line}, "
                                 f"column {where.column})", m.pos)
            names[m.name] = m.pos
            if isinstance(m, Module):
                module = ModuleDef(m.name, m.variables, m.commands, m.pos)
            else:
                module = self.rename(m, plain, done)
            done[m.name] = module
            self.modules.append(module)
        if not self.modules:
            raise self.error("the model has no module, expected at least one "
                             "'module ... endmodule'", None)

    def rename(self, m: RenamedModule, plain: dict[str, Module],
               done: dict[str, ModuleDef]) -> ModuleDef:
        """The module ``m`` defines by renaming its base module."""
        if m.base in done:
            base = done[m.base]
        elif m.base in plain:
            b = plain[m.base]
            base = ModuleDef(b.name, b.variables, b.commands, b.pos)
        elif any(x.name == m.base for x in self.program.modules):
            raise self.error(f"module '{m.base}' is defined by renaming after module "
                             f"'{m.name}', so it cannot be renamed here", m.pos)
        else:
            raise self.error(f"no module '{m.base}' to rename (in the definition of module "
                             f"'{m.name}')", m.pos)
        mapping: dict[str, str] = {}
        for old, new in m.renaming:
            if old in mapping:
                raise self.error(f"'{old}' is renamed twice in the definition of module "
                                 f"'{m.name}'", m.pos)
            mapping[old] = new
        for v in base.variables:
            if v.name not in mapping:
                raise self.error(f"module '{m.name}' must rename variable '{v.name}' of module "
                                 f"'{base.name}'", m.pos)
        redirect = {old: new for old, new in mapping.items() if old in self.formulas}
        for old, new in redirect.items():
            self.warnings.append(
                f"module '{m.name}' renames formula '{old}' to '{new}': PRISM refuses this; as "
                f"in Storm, the module uses '{new}' where '{m.base}' uses '{old}'")

        def ren(e: Expr) -> Expr:
            return _rename_expr(self.expand_formulas(_rename_expr(e, redirect)), mapping)
        variables = tuple(replace(v, name=mapping[v.name],
                                  low=None if v.low is None else ren(v.low),
                                  high=None if v.high is None else ren(v.high),
                                  init=None if v.init is None else ren(v.init))
                          for v in base.variables)
        commands = tuple(
            replace(c, action=None if c.action is None else mapping.get(c.action, c.action),
                    guard=ren(c.guard),
                    branches=tuple(replace(b, probability=None if b.probability is None
                                           else ren(b.probability),
                                           assignments=tuple(
                                               Assignment(mapping.get(a.variable, a.variable),
                                                          ren(a.expr), a.pos)
                                               for a in b.assignments))
                                   for b in c.branches))
            for c in base.commands)
        return ModuleDef(m.name, variables, commands, m.pos, base=base.name)

    def resolve_variables(self) -> None:
        """Register the variables (globals, then module locals) with bounds and initial values."""
        decls: list[tuple[Variable, int | None]] = [(v, None) for v in self.program.globals]
        for i, m in enumerate(self.modules):
            decls += [(v, i) for v in m.variables]
        for v, _ in decls:
            self.declare(v.name, "variable", v.pos)
        for index, (v, module) in enumerate(decls):
            self.variables[v.name] = self.variable(index, v, module)
        if not self.variables:
            raise self.error("the model has no variable, expected at least one", None)

    def variable(self, index: int, v: Variable, module: int | None) -> Var:
        """The bounds and initial value of declaration ``v``."""
        scope = Scope(constants_only=True)
        if v.type == "bool":
            low, high, init = 0, 1, False
            if v.init is not None:
                code = self.compile(v.init, scope)
                if code.type != "bool":
                    raise self.error(f"the initial value of variable '{v.name}' must be "
                                     f"Boolean, found {_ARTICLE[code.type]} expression",
                                     v.init.pos)
                init = code.value
            return Var(index, v.name, "bool", low, high, init, module, v.pos)
        assert v.low is not None and v.high is not None
        low, high = (self.int_constant(e, f"the {what} bound of variable '{v.name}'")
                     for e, what in ((v.low, "lower"), (v.high, "upper")))
        if low > high:
            raise self.error(f"empty range [{low}..{high}] for variable '{v.name}'", v.pos)
        init = low
        if v.init is not None:
            init = self.int_constant(v.init, f"the initial value of variable '{v.name}'")
            if not low <= init <= high:
                raise self.error(f"initial value {init} of variable '{v.name}' is out of its "
                                 f"range [{low}..{high}]", v.init.pos)
        return Var(index, v.name, "int", low, high, init, module, v.pos)

    def int_constant(self, expr: Expr, what: str) -> int:
        """The value of a constant int expression (for bounds and initial values)."""
        scope = Scope(constants_only=True)
        code = self.storm_int(expr, self.compile(expr, scope), scope, what)
        if code.type != "int":
            raise self.error(f"{what} must be an int, found {_ARTICLE[code.type]} expression",
                             expr.pos)
        assert code.const, "constant expressions are folded"
        return code.value

    # ---- commands

    def compile_commands(self) -> None:
        """Type-check every command and record the module alphabets."""
        scope = Scope()
        for mi, m in enumerate(self.modules):
            for c in m.commands:
                guard = self.compile(c.guard, scope)
                if guard.type != "bool":
                    raise self.error(f"expected a Boolean guard, found {_ARTICLE[guard.type]} "
                                     "expression", c.guard.pos)
                branches = []
                for b in c.branches:
                    if b.probability is None:
                        prob = literal(1.0, "double")
                    else:
                        prob = self.compile(b.probability, scope)
                        if prob.type == "bool":
                            raise self.error("expected a numeric probability, found a Boolean "
                                             "expression", b.probability.pos)
                    branches.append((prob, self.assignments(mi, m, c, b)))
                self.commands.append(Cmd(len(self.commands), mi, c.action, c.pos, guard,
                                          branches))
                if c.action is not None and c.action not in m.actions:
                    m.actions.append(c.action)
                if c.action is not None and c.action not in self.labels_order:
                    self.labels_order.append(c.action)
        self.check_global_writers()

    def assignments(self, mi: int, m: ModuleDef, c: Command, b: Branch) -> dict[int, Code]:
        """The compiled assignments of one update, by variable index."""
        result: dict[int, Code] = {}
        for a in b.assignments:
            var = self.variables.get(a.variable)
            if var is None:
                kind = self.kinds.get(a.variable, ("",))[0]
                what = f"{_a(kind)}, not a variable" if kind else "not declared"
                raise self.error(f"cannot assign to '{a.variable}': it is {what}", a.pos)
            if var.module is not None and var.module != mi:
                raise self.error(f"module '{m.name}' cannot modify variable '{var.name}' of "
                                 f"module '{self.modules[var.module].name}'", a.pos)
            code = self.compile(a.expr, Scope())
            if var.type == "int" and code.type == "double" and self.divides_ints_only(a.expr):
                code = self.storm_truncation(a, code, f"the update of variable '{var.name}'")
            if code.type != var.type:
                raise self.error(f"type error in the update of variable '{var.name}': expected "
                                 f"{_ARTICLE[var.type]} value, found {_ARTICLE[code.type]} "
                                 "expression", a.expr.pos)
            result[var.index] = code
        return result

    def check_global_writers(self) -> None:
        """Two modules synchronising on an action cannot both write one global variable."""
        writers: dict[tuple[str, int], Cmd] = {}
        for cmd in self.commands:
            if cmd.action is None:
                continue
            for _, assigned in cmd.branches:
                for index in assigned:
                    key = (cmd.action, index)
                    other = writers.setdefault(key, cmd)
                    if other.module != cmd.module:
                        var = next(v for v in self.variables.values() if v.index == index)
                        raise self.error(
                            f"modules '{self.modules[other.module].name}' and "
                            f"'{self.modules[cmd.module].name}' both write global variable "
                            f"'{var.name}' in action [{cmd.action}] (the other command is at "
                            f"line {other.pos.line}, column {other.pos.column})", cmd.pos)

    # ---- labels, observables and rewards

    def collect_quoted(self) -> None:
        """Register labels and observables (one namespace) before compiling any of them."""
        p = self.program
        items = [(label.pos, label.name, "label", label.expr) for label in p.labels]
        items += [(ov.pos, ov.name, "observable", Name(ov.name, ov.pos))
                  for ov in p.observable_variables]
        items += [(ob.pos, ob.name, "observable", ob.expr) for ob in p.observables]
        for pos, name, kind, expr in sorted(items, key=lambda item: (item[0].line, item[0].column)):
            if kind == "label" and name in BUILTIN_LABELS:
                raise self.error(f'cannot define a label called "{name}": it is a built-in '
                                 "label", pos)
            self.declare_quoted(name, kind, pos, expr)

    def observables(self) -> list[tuple[str, Code]]:
        """The observables in file order, compiled (ints or Booleans)."""
        items: list[tuple[Pos, str, Expr, bool]] = []
        for ov in self.program.observable_variables:
            items.append((ov.pos, ov.name, Name(ov.name, ov.pos), True))
        for ob in self.program.observables:
            items.append((ob.pos, ob.name, ob.expr, False))
        items.sort(key=lambda item: (item[0].line, item[0].column))
        result = []
        for pos, name, expr, is_variable in items:
            if is_variable and name not in self.variables:
                kind = self.kinds.get(name, ("",))[0]
                what = f"{_a(kind)}, not a variable" if kind else "not declared"
                raise self.error(f"'{name}' in observables is {what}", pos)
            code = self.quoted_code(name)
            if code.type == "double":
                raise self.error(f'observable "{name}" must be an int or Boolean expression, '
                                 "found a double expression", expr.pos)
            result.append((name, code))
        return result

    def labels(self) -> list[tuple[str, Code]]:
        """The labels, compiled (Booleans)."""
        result = []
        for label in self.program.labels:
            code = self.quoted_code(label.name)
            if code.type != "bool":
                raise self.error(f'label "{label.name}" must be Boolean, found '
                                 f"{_ARTICLE[code.type]} expression", label.expr.pos)
            result.append((label.name, code))
        return result

    def quoted_code(self, name: str) -> Code:
        """The compiled definition of a label or observable (label references allowed)."""
        if name in self.quoted_cache:
            return self.quoted_cache[name]
        kind, pos, expr = self.quoted[name]
        if name in self.quoted_stack:
            cycle = " -> ".join(self.quoted_stack[self.quoted_stack.index(name):] + [name])
            raise self.error(f'cyclic dependency in {kind} "{name}" ({cycle})', pos)
        self.quoted_stack.append(name)
        try:
            code = self.compile(expr, Scope(labels=True))
        finally:
            self.quoted_stack.pop()
        self.quoted_cache[name] = code
        return code

    def check_rewards(self) -> None:
        """Reward structures are not used, but must be well-typed with distinct names."""
        names: dict[str, Pos] = {}
        for r in self.program.rewards:
            if r.name is not None:
                if r.name in names:
                    where = names[r.name]
                    raise self.error(f'duplicate reward structure name "{r.name}" (first at line '
                                     f"{where.line}, column {where.column})", r.pos)
                names[r.name] = r.pos
            for item in r.items:
                guard = self.compile(item.guard, Scope())
                if guard.type != "bool":
                    raise self.error("the guard of a reward item must be Boolean, found "
                                     f"{_ARTICLE[guard.type]} expression", item.guard.pos)
                value = self.compile(item.value, Scope())
                if value.type == "bool":
                    raise self.error("the value of a reward item must be an int or double, "
                                     "found a Boolean expression", item.value.pos)

    # ---- expression compiler

    def compile(self, e: Expr, scope: "Scope") -> Code:
        """Type-check and compile ``e`` (constants folded)."""
        if isinstance(e, Literal):
            typ = "bool" if isinstance(e.value, bool) else \
                "int" if isinstance(e.value, int) else "double"
            return literal(e.value, typ)
        if isinstance(e, Name):
            return self.compile_name(e, scope)
        if isinstance(e, LabelRef):
            if not scope.labels:
                raise self.error(f'label reference "{e.name}" is only allowed in labels and '
                                 "observables", e.pos)
            if e.name not in self.quoted:
                extra = " (a built-in label, not usable in the model)" \
                    if e.name in BUILTIN_LABELS else ""
                raise self.error(f'undefined label "{e.name}"{extra}', e.pos)
            return self.quoted_code(e.name)
        if isinstance(e, Unary):
            return self.compile_unary(e, scope)
        if isinstance(e, Binary):
            return self.compile_binary(e, scope)
        if isinstance(e, Ite):
            return self.compile_ite(e, scope)
        if isinstance(e, Call):
            return self.compile_call(e, scope)
        raise AssertionError(f"unknown expression {e!r}")

    def compile_name(self, e: Name, scope: "Scope") -> Code:
        """A constant (its value), a formula (its definition) or a variable (``v<i>``)."""
        name = e.name
        if name in self.constant_decls:
            if scope.stack is not None:
                return self.constant(name, scope.stack)
            return self.constant_values[name]
        if name in self.formulas:
            key = (name, scope.labels)
            if key in self.formula_cache and not scope.constants_only:
                return self.formula_cache[key]
            code = self.compile(self.formulas[name].expr, scope)
            if not scope.constants_only:
                self.formula_cache[key] = code
            return code
        var = self.variables.get(name)
        if scope.constants_only and (var is not None or self.is_variable_name(name)):
            raise self.error(f"'{name}' is a variable, expected a constant expression here",
                             e.pos)
        if var is not None:
            return Code(f"v{var.index}", var.type, _P_ATOM)
        raise self.error(f"undefined name '{name}'", e.pos)

    def is_variable_name(self, name: str) -> bool:
        """Whether ``name`` is declared as a variable anywhere (before variables are resolved)."""
        if any(v.name == name for v in self.program.globals):
            return True
        return any(v.name == name for m in self.modules for v in m.variables) or any(
            isinstance(m, Module) and any(v.name == name for v in m.variables)
            for m in self.program.modules)

    def compile_unary(self, e: Unary, scope: "Scope") -> Code:
        a = self.compile(e.operand, scope)
        if e.op == "!":
            if a.type != "bool":
                raise self.error(f"operator '!' expects a Boolean operand, found "
                                 f"{_ARTICLE[a.type]} expression", e.operand.pos)
            if a.const:
                return literal(not a.value, "bool")
            return Code(f"not {_wrap(a, _P_NOT)}", "bool", _P_NOT)
        if a.type == "bool":
            raise self.error("operator '-' expects an int or double operand, found a Boolean "
                             "expression", e.operand.pos)
        if a.const:
            return literal(-a.value, a.type)
        return Code(f"-{_wrap(a, _P_NEG)}", a.type, _P_NEG)

    def compile_binary(self, e: Binary, scope: "Scope") -> Code:
        op = e.op
        a = self.compile(e.left, scope)
        b = self.compile(e.right, scope)
        if op in ("&", "|", "=>", "<=>"):
            for operand, code in ((e.left, a), (e.right, b)):
                if code.type != "bool":
                    raise self.error(f"operator '{op}' expects Boolean operands, found "
                                     f"{_ARTICLE[code.type]} expression", operand.pos)
            return _logical(op, a, b)
        if op in ("=", "!="):
            numeric = a.type != "bool" and b.type != "bool"
            if not (numeric or a.type == b.type == "bool"):
                raise self.error(f"operator '{op}' cannot compare {_ARTICLE[a.type]} with "
                                 f"{_ARTICLE[b.type]} expression", e.pos)
            return _comparison("==" if op == "=" else "!=", a, b)
        for operand, code in ((e.left, a), (e.right, b)):
            if code.type == "bool":
                raise self.error(f"operator '{op}' expects int or double operands, found a "
                                 "Boolean expression", operand.pos)
        if op in ("<", "<=", ">", ">="):
            return _comparison(op, a, b)
        typ = arithmetic_type(op, a.type, b.type)
        if op == "/" and scope.int_division and a.type == b.type == "int":
            return self.storm_quotient(e, a, b)
        if a.const and b.const:
            try:
                return literal(ARITHMETIC[op](a.value, b.value), typ)
            except (OverflowError, ValueError):
                raise self.error(f"arithmetic overflow in '{op}'", e.pos) from None
        if op == "/":
            if b.const and b.value != 0:
                return Code(f"{_wrap(a, _P_MUL)} / {_wrap(b, _P_NEG)}", typ, _P_MUL)
            return Code(f"_div({a.src}, {b.src})", typ, _P_ATOM)
        prec = _P_MUL if op == "*" else _P_ADD
        return Code(f"{_wrap(a, prec)} {op} {_wrap(b, prec + 1)}", typ, prec)

    def storm_quotient(self, e: Binary, a: Code, b: Code) -> Code:
        """Storm's ``a / b`` of two constant ints: an int, rounded towards zero."""
        assert a.const and b.const, "only constant expressions divide as Storm does"
        if b.value == 0:
            raise self.error("division by zero in an integer division", e.pos)
        quotient = abs(a.value) // abs(b.value)
        return literal(quotient if (a.value < 0) == (b.value < 0) else -quotient, "int")

    def compile_ite(self, e: Ite, scope: "Scope") -> Code:
        c = self.compile(e.cond, scope)
        if c.type != "bool":
            raise self.error(f"the condition of '? :' must be Boolean, found "
                             f"{_ARTICLE[c.type]} expression", e.cond.pos)
        t = self.compile(e.then, scope)
        f = self.compile(e.else_, scope)
        if (t.type == "bool") != (f.type == "bool"):
            raise self.error(f"the two branches of '? :' have incompatible types: "
                             f"{_ARTICLE[t.type]} and {_ARTICLE[f.type]} expression", e.then.pos)
        typ = ite_type(t.type, f.type)
        if c.const:
            chosen = t if c.value else f
            return literal(chosen.value, typ) if chosen.const else replace(chosen, type=typ)
        return Code(f"{_wrap(t, _P_OR)} if {_wrap(c, _P_OR)} else {_wrap(f, _P_ITE)}", typ,
                     _P_ITE)

    def compile_call(self, e: Call, scope: "Scope") -> Code:
        func = e.func
        if func not in _ARITY:
            known = ", ".join(FUNCTIONS)
            raise self.error(f"unknown function '{func}', expected one of {known}", e.pos)
        low, high = _ARITY[func]
        n = len(e.args)
        if n < low or (high is not None and n > high):
            want = f"{low}" if low == high else f"at least {low}"
            raise self.error(f"function '{func}' expects {want} argument"
                             f"{'s' if want != '1' else ''}, found {n}", e.pos)
        args = [self.compile(a, scope) for a in e.args]
        what = "the modulo operator '%'" if func == "%" else f"function '{func}'"
        for arg, code in zip(e.args, args):
            if code.type == "bool":
                raise self.error(f"{what} expects int or double arguments, found a "
                                 "Boolean expression", arg.pos)
            if func in ("mod", "%") and code.type != "int":
                raise self.error(f"{what} expects int arguments, found "
                                 f"{_ARTICLE[code.type]} expression", arg.pos)
        pos = (e.pos.line, e.pos.column)
        typ, impl, src_name, with_pos = call_spec(func, [a.type for a in args])
        if impl is None:
            return args[0]
        if all(a.const for a in args):
            values = [a.value for a in args] + ([pos] if with_pos else [])
            try:
                return literal(impl(*values), typ)
            except EvalError as err:
                raise self.error(err.message, e.pos) from None
            except (OverflowError, ValueError):
                raise self.error(f"arithmetic overflow in '{func}'", e.pos) from None
        srcs = [a.src for a in args] + ([repr(pos)] if with_pos else [])
        return Code(f"{src_name}({', '.join(srcs)})", typ, _P_ATOM)


@dataclass(frozen=True)
class Scope:
    """Where an expression is compiled: only constants allowed (``stack``: the constants being
    evaluated, for cycle detection), or label references allowed; ``int_division``: ``/`` of
    two ints is Storm's integer division."""

    constants_only: bool = False
    labels: bool = False
    stack: list[str] | None = None
    int_division: bool = False


def _a(kind: str) -> str:
    """``kind`` with its indefinite article."""
    return ("an " if kind[:1] in "aeiou" else "a ") + kind


def _castable(source: str, target: str) -> bool:
    """Whether a value of type ``source`` may define a constant of type ``target``."""
    return source == target or (source == "int" and target == "double")


def _logical(op: str, a: Code, b: Code) -> Code:
    """``& | => <=>`` of two Boolean codes, folded where one side is constant."""
    if op == "=>":
        a = literal(not a.value, "bool") if a.const else Code(f"not {_wrap(a, _P_NOT)}",
                                                                 "bool", _P_NOT)
        op = "|"
    if op == "<=>":
        return _comparison("==", a, b)
    if op == "&":
        if a.const:
            return b if a.value else literal(False, "bool")
        if b.const and b.value:
            return a
        return Code(f"{_wrap(a, _P_AND)} and {_wrap(b, _P_NOT)}", "bool", _P_AND)
    if a.const:
        return literal(True, "bool") if a.value else b
    if b.const and not b.value:
        return a
    return Code(f"{_wrap(a, _P_OR)} or {_wrap(b, _P_AND)}", "bool", _P_OR)


def _comparison(op: str, a: Code, b: Code) -> Code:
    """A comparison (never chained: operands are parenthesised unless arithmetic or atoms)."""
    if a.const and b.const:
        return literal(COMPARISON[op](a.value, b.value), "bool")
    return Code(f"{_wrap(a, _P_ADD)} {op} {_wrap(b, _P_ADD)}", "bool", _P_CMP)


def model_formulas(program: Program) -> Callable[[Expr], Expr]:
    """The expansion of the model's ``formula`` names in a property's expressions (PRISM and
    Storm let properties use them): each name replaced by its expanded definition, whose
    root takes the position of the name, so that a mistake (an integer formula used as a
    state formula) is reported where the property uses it.  Definitions are type-checked
    and free of cycles when the model is built, which comes first."""
    formulas = {f.name: f.expr for f in program.formulas}

    def expand(expr: Expr) -> Expr:
        def sub(e: Expr) -> Expr | None:
            if isinstance(e, Name) and e.name in formulas:
                return replace(expand(formulas[e.name]), pos=e.pos)
            return None
        return map_expr(expr, sub) if formulas else expr
    return expand


def map_expr(e: Expr, sub: Callable[[Expr], Expr | None]) -> Expr:
    """``e`` rebuilt bottom-up, with ``sub(node)`` replacing a node when it returns non-None."""
    replaced = sub(e)
    if replaced is not None:
        return replaced
    if isinstance(e, Unary):
        return replace(e, operand=map_expr(e.operand, sub))
    if isinstance(e, Binary):
        return replace(e, left=map_expr(e.left, sub), right=map_expr(e.right, sub))
    if isinstance(e, Ite):
        return replace(e, cond=map_expr(e.cond, sub), then=map_expr(e.then, sub),
                       else_=map_expr(e.else_, sub))
    if isinstance(e, Call):
        return replace(e, args=tuple(map_expr(a, sub) for a in e.args))
    return e


def _rename_expr(e: Expr, mapping: dict[str, str]) -> Expr:
    """``e`` with identifiers and function names renamed (PRISM's module renaming)."""
    def sub(x: Expr) -> Expr | None:
        if isinstance(x, Name) and x.name in mapping:
            return Name(mapping[x.name], x.pos)
        if isinstance(x, Call) and x.func in mapping:
            return Call(mapping[x.func], tuple(_rename_expr(a, mapping) for a in x.args), x.pos)
        return None
    return map_expr(e, sub)


def _names(e: Expr) -> set[str]:
    """The identifiers occurring in ``e``."""
    found: set[str] = set()

    def sub(x: Expr) -> Expr | None:
        if isinstance(x, Name):
            found.add(x.name)
        return None
    map_expr(e, sub)
    return found


def probabilities_ok(values: list[float]) -> bool:
    """PRISM's check of one command's probabilities: finite, non-negative, summing to 1."""
    if not all(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 for v in values):
        return False
    return abs(sum(values) - 1.0) <= PROBABILITY_TOLERANCE


def deadlock_warning(count: int) -> str:
    """The warning for ``count`` deadlock states that got a self-loop."""
    return (f"{count} deadlock state{'s' if count != 1 else ''} got a self-loop "
            "(--no-fix-deadlocks makes this an error)")


def article(typ: str) -> str:
    """"an int", "a double" or "a Boolean"."""
    return _ARTICLE[typ]


def observation_text(names: list[str], values: tuple) -> str:
    """``o=1, g=false``: an observation by the values of the observables ``names``."""
    return ", ".join(f"{n}={show_value(x)}" for n, x in zip(names, values))
