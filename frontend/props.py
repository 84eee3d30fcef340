"""Properties in the PRISM/Storm property language, with path formulas as LTL syntax trees.

A properties file (``*.props``) is a sequence of properties and ``const`` declarations, each
property optionally named and optionally followed by ``;`` (properties may also just follow each
other, as in PRISM's semicolon-less files).  ``//`` and ``/* */`` are comments::

    const int K;                                  // declared here, defined elsewhere (-const)
    const double p = 0.5;
    "reach": Pmax=? [ "notbad" U "goal" ];
    P>=1 [ F s<=2 & t=1 ]
    R{"steps"}min=? [ F "goal" ]                  // parsed; refused later
    filter(state, Pmin=? [ F t=1 ], s=2&t=0)      // parsed; refused later

Operators: ``P``, ``Pmin``, ``Pmax``, ``P min``, ``P max`` and ``R``, ``Rmin``, ``Rmax``,
``R{"name"}``, ``R{"name"}min`` ..., each with ``=?`` or a bound ``<``, ``<=``, ``>``, ``>=`` and a
number, around a path formula in ``[ ]``; ``filter(op, query[, states])`` and
``multi(query, ...)``.  Step-bounded operators (``F<=k``) and nested ``P``/``R`` operators are
rejected with a message.  As in PRISM, keywords (``P``, ``R``, ``F``, ``G``, ``X``, ``U``,
``W``, ``min``, ``max``, ``true``, ``const``, ``filter``, ``multi`` ...) are reserved: they are
never names.

**Path formulas and precedence (PRISM's, which Storm shares).**  From weakest to strongest:

1. ``U``, ``W``, ``R`` (until, weak until, release): binary and *non-associative*
   (``a U b U c`` is an error; write parentheses);
2. ``X``, ``F``, ``G``: prefix operators whose operand extends as far to the right as possible,
   that is over every operator below, so ``G "a" & F "b"`` is ``G ("a" & (F "b"))`` and
   ``F "a" U "b"`` is ``(F "a") U "b"``;
3. then PRISM's expression operators: ``c ? a : b``, ``=>`` (right-associative), ``<=>``,
   ``|``, ``&``, ``!``, ``= !=``, ``< <= > >=``, ``+ -``, ``* /``, unary ``-``.

PRISM accepts a prefix operator only at the start of an operand of ``U`` or ``[``/``(``
(``"a" & F "b"`` is a syntax error there); Storm and this parser also accept it as an operand
of ``!``, ``&``, ``|``, ``=>`` and ``<=>``, with the reading above.  Wherever PRISM accepts a
formula, both read it the same way.

**The LTL tree.**  Every maximal sub-formula without a temporal operator becomes one
:class:`Atom` holding a PRISM expression (:mod:`frontend.prism_ast`), or a :class:`BoolConst`
for a bare ``true``/``false``; Boolean connectives above temporal operators become :class:`Not`,
:class:`And`, :class:`Or`, :class:`Implies` and :class:`Iff`.  So ``!"bad" U "goal"`` is
``Until(Atom(!"bad"), Atom("goal"))`` and ``s<=2 & t=1`` is a single atom.  A temporal formula
as an operand of a non-Boolean operator (``(F "a") + 1``) is an error.

**Bare LTL (``--ltl``).**  :func:`parse_ltl` reads a path formula without a ``P`` operator, in
the syntax above extended by Spot's: ``->`` and ``<->`` (as ``=>`` and ``<=>``), ``xor``
(between ``|`` and ``&``, left-associative), ``M`` (strong release, with ``U``), and ``[]``,
``<>`` for ``G``, ``F``.  The precedence stays PRISM's (so ``G "a" & F "b"`` is still
``G ("a" & (F "b"))``); atoms are PRISM expressions, so Spot's bare ``a`` is the PRISM name
``a`` and labels are written ``"a"``.  Only this parser reserves ``M`` and ``xor``.  Between two
state formulas, ``xor`` is the PRISM expression ``!(l <=> r)``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from typing import Any, ClassVar, Sequence, Union

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedToken, VisitError

from almostsure.frontend.errors import InputError, line_column
from almostsure.frontend.textfile import ascii_digits, bounded_int, check_nesting, quote, read_text
from almostsure.frontend.prism_ast import (INT_LIMIT, Binary, Call, Constant, Expr, Ite, LabelRef, Literal,
                                Name, Pos, Unary)

# --------------------------------------------------------------------------------- LTL tree


@dataclass(frozen=True)
class Atom:
    """A state formula: a Boolean PRISM expression over variables, constants and labels."""

    expr: Expr

    @property
    def pos(self) -> Pos:
        return self.expr.pos


@dataclass(frozen=True)
class BoolConst:
    """``true`` or ``false`` standing alone as a formula."""

    value: bool
    pos: Pos


@dataclass(frozen=True)
class _UnaryFormula:
    operand: Formula
    pos: Pos
    symbol: ClassVar[str]


@dataclass(frozen=True)
class _BinaryFormula:
    left: Formula
    right: Formula
    pos: Pos
    symbol: ClassVar[str]


class Not(_UnaryFormula):
    """``!f`` (f temporal)."""

    symbol = "!"


class Next(_UnaryFormula):
    """``X f``."""

    symbol = "X"


class Eventually(_UnaryFormula):
    """``F f``."""

    symbol = "F"


class Globally(_UnaryFormula):
    """``G f``."""

    symbol = "G"


class And(_BinaryFormula):
    """``f & g``."""

    symbol = "&"


class Or(_BinaryFormula):
    """``f | g``."""

    symbol = "|"


class Implies(_BinaryFormula):
    """``f => g``."""

    symbol = "=>"


class Iff(_BinaryFormula):
    """``f <=> g``."""

    symbol = "<=>"


class Until(_BinaryFormula):
    """``f U g``: g eventually holds, and f holds at every step before."""

    symbol = "U"


class WeakUntil(_BinaryFormula):
    """``f W g`` = (f U g) | G f."""

    symbol = "W"


class Release(_BinaryFormula):
    """``f R g`` = !(!f U !g): g holds up to and including the first step where f holds."""

    symbol = "R"


class Xor(_BinaryFormula):
    """``f xor g`` = !(f <=> g) (Spot syntax, :func:`parse_ltl` only)."""

    symbol = "xor"


class StrongRelease(_BinaryFormula):
    """``f M g`` = !(!f W !g) = g U (f & g): f eventually holds, and g holds up to and including
    that step (Spot syntax, :func:`parse_ltl` only)."""

    symbol = "M"


Formula = Union[Atom, BoolConst, Not, Next, Eventually, Globally, And, Or, Implies, Iff, Xor,
                Until, WeakUntil, Release, StrongRelease]

_TEMPORAL = (_UnaryFormula, _BinaryFormula)
"""The operator nodes of the LTL tree.  The parser makes them only at or above a temporal
operator, so a parse result that is none of these is a PRISM expression."""
_Parsed = Union[Expr, Formula]
"""What the parser builds for a sub-formula: an expression, or an LTL operator node."""
_UNARY_FORMULAS = {cls.symbol: cls for cls in (Not, Next, Eventually, Globally)}
_BINARY_FORMULAS = {cls.symbol: cls for cls in (And, Or, Implies, Iff, Xor, Until, WeakUntil,
                                                  Release, StrongRelease)}


def show(formula: Formula) -> str:
    """``formula`` fully parenthesised: each operator with its operands in one pair of
    parentheses, e.g. ``(G ("a" & (F "b")))``; atoms as by :func:`show_expr`."""
    if isinstance(formula, Atom):
        return show_expr(formula.expr)
    if isinstance(formula, BoolConst):
        return "true" if formula.value else "false"
    if isinstance(formula, Not):
        return f"(!{show(formula.operand)})"
    if isinstance(formula, _UnaryFormula):
        return f"({formula.symbol} {show(formula.operand)})"
    return f"({show(formula.left)} {formula.symbol} {show(formula.right)})"


def show_expr(expr: Expr) -> str:
    """A PRISM expression fully parenthesised: ``((s <= 2) & (t = 1))``, ``!"bad"``."""
    if isinstance(expr, Literal):
        return str(expr.value).lower() if isinstance(expr.value, bool) else repr(expr.value)
    if isinstance(expr, Name):
        return expr.name
    if isinstance(expr, LabelRef):
        return f'"{expr.name}"'
    if isinstance(expr, Unary):
        return f"{expr.op}{show_expr(expr.operand)}"
    if isinstance(expr, Binary):
        return f"({show_expr(expr.left)} {expr.op} {show_expr(expr.right)})"
    if isinstance(expr, Ite):
        return f"({show_expr(expr.cond)} ? {show_expr(expr.then)} : {show_expr(expr.else_)})"
    if expr.func == "%":                                    # Storm's modulo operator
        return f"({show_expr(expr.args[0])} % {show_expr(expr.args[1])})"
    return f"{expr.func}({', '.join(show_expr(arg) for arg in expr.args)})"


# ------------------------------------------------------------------------------- properties

Bound = Union[tuple[str], tuple[str, float]]
"""``("=?",)`` for a query, or a comparison and a number such as ``(">=", 1.0)``."""


@dataclass(frozen=True)
class Property:
    """One property of a properties file.

    ``kind`` is "P" or "R" (the operator), or "filter" / "multi" for the forms that are parsed,
    so that the numbering matches PRISM's ``-prop N``, but not kept (their ``operator``,
    ``bound`` and ``path`` are None).  ``operator`` is "max", "min" or None (plain ``P``/``R``);
    ``bound`` see :data:`Bound`; ``path`` the LTL tree of the path formula; ``text`` the
    property as written (with its name, if any); ``pos`` where it starts in ``file``;
    ``constants`` every ``const`` declaration of the file.
    """

    name: str | None
    kind: str
    operator: str | None
    bound: Bound | None
    path: Formula | None
    text: str
    pos: Pos
    file: str
    constants: tuple[Constant, ...] = ()


@dataclass(frozen=True)
class _Query:
    """A property before its name, text and position are attached."""

    kind: str
    operator: str | None = None
    bound: Bound | None = None
    path: Formula | None = None


GRAMMAR = r"""
start: (property | constant | ";")*
single: property ";"*

property: [LABEL ":"] _query
_query: prob | reward | filter | multi
prob: prob_op bound "[" path "]"
reward: reward_op bound "[" path "]"
!prob_op: "P" ["min" | "max"] | "Pmin" | "Pmax"
!reward_op: "R" ["{" LABEL "}"] ["min" | "max"] | "Rmin" | "Rmax"
!bound: EQ "?" | (LT | LE | GT | GE) NUMBER
filter: "filter" "(" filter_op "," _query ["," ite_c] ")"
!filter_op: NAME | "min" | "max"
multi: "multi" "(" _query ("," _query)* ")"
constant: "const" [const_type] NAME [EQ ite_c] ";"
!const_type: "int" | "double" | "bool"

?path: ite | ite until_op [time_bound] ite -> temporal_binary
!until_op: "U" | "W" | "R"
temporal_unary: prefix_op [time_bound] ite
!prefix_op: "X" | "F" | "G"
time_bound: (LT | LE | GT | GE | EQ) _bound_value | "[" _bound_value "," _bound_value "]"
_bound_value: NUMBER | NAME

// *_c: closed formulas; *_o: formulas ending in a prefix operator, whose operand reaches to
// the right end (so an open formula is never the left operand of a binary operator).
?ite: ite_c | implies_o
?ite_c: implies_c | implies_c "?" implies_c ":" ite_c -> conditional
?implies_c: iff_c | iff_c "=>" implies_c -> implies
?implies_o: iff_o | iff_c "=>" implies_o -> implies
?iff_c: or_c | iff_c "<=>" or_c -> iff
?iff_o: or_o | iff_c "<=>" or_o -> iff
?or_c: and_c | or_c "|" and_c -> disjunction
?or_o: and_o | or_c "|" and_o -> disjunction
?and_c: not_c | and_c "&" not_c -> conjunction
?and_o: not_o | and_c "&" not_o -> conjunction
?not_c: equality | "!" not_c -> negation
?not_o: temporal_unary | "!" not_o -> negation
?equality: relation | equality (EQ | NE) relation -> binary
?relation: sum | relation (LT | LE | GT | GE) sum -> binary
?sum: product | sum (PLUS | MINUS) product -> binary
?product: unary_minus | product (TIMES | DIVIDE) unary_minus -> binary
?unary_minus: atom | MINUS unary_minus -> minus
?atom: NUMBER -> number
     | "true" -> true
     | "false" -> false
     | NAME -> name
     | LABEL -> label
     | function "(" ite_c ("," ite_c)* ")" -> call
     | "(" path ")"
!function: NAME | "min" | "max"

EQ: "="
NE: "!="
LT: "<"
LE: "<="
GT: ">"
GE: ">="
PLUS: "+"
MINUS: "-"
TIMES: "*"
DIVIDE: "/"
NUMBER: /([0-9]*\.)?[0-9]+([eE][-+]?[0-9]+)?/
NAME: /[A-Za-z_][A-Za-z0-9_]*/
LABEL: /"[^"\\\n]+"/
LINE_COMMENT: /\/\/[^\n]*/
BLOCK_COMMENT: /\/\*(.|\n)*?\*\//
%ignore /[ \t\r\n\f]+/
%ignore LINE_COMMENT
%ignore BLOCK_COMMENT
"""

LTL_GRAMMAR = GRAMMAR + r"""
ltl: path
%extend until_op: "M"
%extend prefix_op: "[]" | "<>"
%override ?implies_c: iff_c | iff_c ("=>" | "->") implies_c -> implies
%override ?implies_o: iff_o | iff_c ("=>" | "->") implies_o -> implies
%override ?iff_c: or_c | iff_c ("<=>" | "<->") or_c -> iff
%override ?iff_o: or_o | iff_c ("<=>" | "<->") or_o -> iff
%override ?or_c: xor_c | or_c "|" xor_c -> disjunction
%override ?or_o: xor_o | or_c "|" xor_o -> disjunction
?xor_c: and_c | xor_c "xor" and_c -> exclusive_or
?xor_o: and_o | xor_c "xor" and_o -> exclusive_or
"""
"""The grammar of :func:`parse_ltl`: :data:`GRAMMAR` with Spot's operators (module docstring).
A separate parser, so that properties files keep PRISM's keywords and messages."""

_PARSER = Lark(GRAMMAR, parser="lalr", lexer="basic", start=["start", "single"],
               propagate_positions=True, maybe_placeholders=True)
_LTL_PARSER = Lark(LTL_GRAMMAR, parser="lalr", lexer="basic", start="ltl",
                   propagate_positions=True, maybe_placeholders=True)
_TERMINALS = {id(parser): {terminal.name: terminal for terminal in parser.terminals}
              for parser in (_PARSER, _LTL_PARSER)}
_SPOT_PREFIX = {"[]": "G", "<>": "F"}
_TERMINAL_WORDS = {"NAME": "a name", "NUMBER": "a number", "LABEL": 'a quoted name ("goal")',
                   "$END": "end of input"}


def parse_property(text: str, file: str = "<--prop>") -> Property:
    """Parse one property (as given on the command line); errors are :class:`InputError`."""
    return _parse(text, file, "single")


def parse_ltl(text: str, file: str = "<--ltl>") -> Formula:
    """Parse a bare LTL path formula (no ``P`` operator) in PRISM or Spot syntax (module
    docstring); errors are :class:`InputError`."""
    return _parse(text, file, "ltl", _LTL_PARSER)


def parse_properties(text: str, file: str = "<input>") -> tuple[Property, ...]:
    """Parse the properties file ``text``; every property carries the file's constants."""
    items = _parse(text, file, "start")
    constants = tuple(item for item in items if isinstance(item, Constant))
    _check_unique([c.name for c in constants], [c.pos for c in constants], "constant", file)
    properties = [item for item in items if isinstance(item, Property)]
    named = [p for p in properties if p.name is not None]
    _check_unique([p.name for p in named], [p.pos for p in named], "property name", file)
    return tuple(Property(p.name, p.kind, p.operator, p.bound, p.path, p.text, p.pos, p.file,
                          constants) for p in properties)


def read_properties(path: str | os.PathLike) -> tuple[Property, ...]:
    """Read and parse the properties file at ``path`` (UTF-8, optional byte-order mark)."""
    return parse_properties(read_text(path), str(path))


def select_property(props: Sequence[Property], name_or_index: str, file: str) -> Property:
    """The property ``name_or_index`` names: a 1-based index as PRISM's ``-prop N``, or the name
    of a property ``"name": ...`` (quotes optional).  The error lists what exists."""
    choice = name_or_index.strip()
    if ascii_digits(choice):
        index = bounded_int(choice, len(props))
        if 1 <= index <= len(props):
            return props[index - 1]
        wanted = f"property {choice}"
    else:
        name = choice[1:-1] if len(choice) >= 2 and choice[0] == choice[-1] == '"' else choice
        for prop in props:
            if prop.name == name:
                return prop
        wanted = f'property "{name}"'
    if not props:
        raise InputError(f"no {wanted}: the file has no properties", file)
    listing = "; ".join(f"{i} {_one_line(p.text)}" for i, p in enumerate(props, start=1))
    count = f"{len(props)} propert{'y' if len(props) == 1 else 'ies'}"
    raise InputError(f"no {wanted}; the file has {count}: {listing}", file)


def probability_reading(prop: Property) -> tuple[Property, str | None]:
    """``prop`` as the probability-1 question this tool decides, with the reading to print
    (None for a P property, returned as it is).

    ``Rmin=? [F φ]`` (any reward structure, ``R{"r"}min``) is finite exactly when some
    controller reaches φ almost surely, and finite memory suffices for that: it is read as
    ``Pmax>=1 [F φ]``.  ``Rmax=? [F φ]`` is read the same way, saying that it is finite only
    when every controller reaches φ.  Every other reward property is an InputError at its
    position, naming the P property that decides its finiteness where there is one.
    """
    if prop.kind != "R":
        return prop, None
    path = prop.path
    other = _reward_only_path(path)
    if other is not None:
        raise _refusal(prop, f"{other} rewards have no probability-1 reading; almostsure reads "
                             "Rmin=? [F φ] and Rmax=? [F φ] (as Pmax>=1 [F φ])")
    if not (isinstance(path, Eventually) and isinstance(path.operand, (Atom, BoolConst))):
        raise _refusal(prop, "almostsure reads reward properties Rmin=? [F φ] and Rmax=? [F φ] "
                             "with a state formula φ (as Pmax>=1 [F φ]); this path formula has "
                             "no probability-1 reading")
    target = show(path.operand)
    equivalent = f"Pmax>=1 [F {target}]"
    if prop.bound != ("=?",):
        relation, value = prop.bound
        raise _refusal(prop, f"the reward bound {relation}{value:g} asks for a number, which "
                             "almostsure does not compute; whether the expected reward can be "
                             f"finite is {equivalent}")
    if prop.operator is None:
        raise _refusal(prop, "R=? needs min or max in a POMDP (as in PRISM and Storm); "
                             f"Rmin=? [F {target}] is read as {equivalent}")
    if prop.operator == "min":
        reading = (f"{equivalent}: the minimal expected reward is finite iff some controller "
                   f"reaches {target} almost surely")
    else:
        reading = (f"{equivalent}: some controller reaches {target} almost surely, so its "
                   "expected reward is finite (Rmax=? itself is finite only if every "
                   "controller does)")
    return replace(prop, kind="P", operator="max", bound=(">=", 1.0)), reading


_REWARD_ONLY = {"C": "cumulative", "I": "instantaneous", "S": "long-run average"}


def _reward_only_path(path: Formula | None) -> str | None:
    """The kind of a reward-only path formula (PRISM's ``C``, ``C<=k``, ``I=k``, ``S``, which
    this parser reads as atoms over names C, I, S), or None."""
    expr = path.expr if isinstance(path, Atom) else None
    if isinstance(expr, Binary) and expr.op in ("<=", "=") and isinstance(expr.left, Name):
        expr = expr.left
    if isinstance(expr, Name) and expr.name in _REWARD_ONLY:
        return _REWARD_ONLY[expr.name]
    return None


def _refusal(prop: Property, message: str) -> InputError:
    return InputError(message, prop.file, prop.pos.line, prop.pos.column)


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _check_unique(names: list[str], positions: list[Pos], what: str, file: str) -> None:
    """InputError at the second occurrence of a repeated name."""
    first: dict[str, Pos] = {}
    for name, pos in zip(names, positions):
        if name in first:
            raise InputError(f'duplicate {what} "{name}" (first defined at line '
                             f"{first[name].line})", file, pos.line, pos.column)
        first[name] = pos


# ---------------------------------------------------------------------------------- parsing


def _parse(text: str, file: str, start: str, parser: Lark = _PARSER) -> Any:
    """Parse ``text`` from grammar symbol ``start`` of ``parser`` and build the objects."""
    check_nesting(text, file)
    try:
        tree = parser.parse(text, start=start)
        return _Builder(text, file).transform(tree)
    except (UnexpectedCharacters, UnexpectedToken) as err:
        raise _syntax_error(err, text, file, start, parser) from None
    except VisitError as err:
        if isinstance(err.orig_exc, InputError):
            raise err.orig_exc from None
        raise
    except RecursionError:
        raise InputError("the property is nested too deeply", file) from None


def _syntax_error(err: UnexpectedCharacters | UnexpectedToken, text: str, file: str,
                  start: str, parser: Lark) -> InputError:
    """``expected ..., found ...`` with lark's terminal names replaced by their text."""
    if isinstance(err, UnexpectedCharacters):
        found = f"'{err.char}'"
        expected = _accepted_at(text, err.pos_in_stream, start, parser)
        line, column = err.line, err.column
    elif err.token.type == "$END":
        found, expected = "end of input", err.accepts or err.expected
        line, column = line_column(text, len(text.rstrip()))
    else:
        found, expected = f"'{err.token}'", err.accepts or err.expected
        line, column = err.token.line, err.token.column
    return InputError(f"expected {_alternatives(expected, parser)}, found {found}", file, line,
                      column)


def _accepted_at(text: str, offset: int, start: str, parser: Lark) -> set[str]:
    """The terminals the parser accepts at ``offset``, where the lexer found no token (the
    lexer's own list is that of several parser states)."""
    interactive = parser.parse_interactive(text[:offset], start=start)
    interactive.exhaust_lexer()
    return interactive.accepts()


def _alternatives(terminals: set[str], parser: Lark) -> str:
    """``'(', 'F' or a name``: quoted symbols first, then the kinds of token, each sorted."""
    words = sorted(_TERMINAL_WORDS[t] for t in terminals if t in _TERMINAL_WORDS)
    symbols = sorted(f"'{_TERMINALS[id(parser)][t].pattern.value}'" for t in terminals
                     if t not in _TERMINAL_WORDS)
    items = symbols + words
    return items[0] if len(items) == 1 else f"{', '.join(items[:-1])} or {items[-1]}"


def _pos(meta) -> Pos:
    return Pos(meta.line, meta.column)


@v_args(meta=True, inline=True)
class _Builder(Transformer):
    """Lark tree -> :class:`Property` / :class:`Constant` / LTL tree / PRISM expressions.

    Sub-results are PRISM expressions as long as no temporal operator occurs below them, and
    LTL formulas above (see the module docstring).
    """

    def __init__(self, text: str, file: str) -> None:
        super().__init__()
        self._text = text
        self._file = file

    def _error(self, message: str, pos: Pos) -> InputError:
        return InputError(message, self._file, pos.line, pos.column)

    def _expr(self, value: _Parsed, operator: str) -> Expr:
        """``value`` as an expression; a temporal formula is an error here."""
        if isinstance(value, _TEMPORAL):
            raise self._error(f"the temporal formula {show(value)} cannot be an operand of "
                              f"'{operator}'", value.pos)
        return value

    # top level

    def start(self, _meta, *items: Property | Constant) -> list[Property | Constant]:
        return list(items)

    def single(self, _meta, prop: Property) -> Property:
        return prop

    def ltl(self, _meta, path: _Parsed) -> Formula:
        return _formula(path)

    def property(self, meta, name: Token | None, query: _Query) -> Property:
        text = self._text[meta.start_pos:meta.end_pos]
        return Property(None if name is None else name[1:-1], query.kind, query.operator,
                        query.bound, query.path, text, _pos(meta), self._file)

    def prob(self, _meta, operator: str | None, bound: Bound, path: _Parsed) -> _Query:
        return _Query("P", operator, bound, _formula(path))

    def reward(self, _meta, operator: str | None, bound: Bound, path: _Parsed) -> _Query:
        return _Query("R", operator, bound, _formula(path))

    def prob_op(self, _meta, *tokens) -> str | None:
        return _optimisation(tokens)

    def reward_op(self, _meta, *tokens) -> str | None:
        return _optimisation(tokens)

    def bound(self, _meta, relation: Token, value: Token) -> Bound:
        return ("=?",) if value == "?" else (str(relation), float(value))

    def filter(self, _meta, *_children) -> _Query:
        return _Query("filter")

    def multi(self, _meta, *_queries) -> _Query:
        return _Query("multi")

    def constant(self, meta, type_: Token | None, name: Token, _eq: Token | None,
                 value: _Parsed | None) -> Constant:
        return Constant(str(name), None if type_ is None else str(type_),
                        None if value is None else self._expr(value, "const"), _pos(meta))

    def const_type(self, _meta, token: Token) -> Token:
        return token

    # temporal operators

    def temporal_unary(self, meta, operator: str, bound: Pos | None,
                       operand: _Parsed) -> Formula:
        self._no_time_bound(operator, bound)
        return _UNARY_FORMULAS[operator](_formula(operand), _pos(meta))

    def temporal_binary(self, meta, left: _Parsed, operator: str, bound: Pos | None,
                        right: _Parsed) -> Formula:
        self._no_time_bound(operator, bound)
        return _BINARY_FORMULAS[operator](_formula(left), _formula(right), _pos(meta))

    def prefix_op(self, _meta, token: Token) -> str:
        return _SPOT_PREFIX.get(str(token), str(token))

    def until_op(self, _meta, token: Token) -> str:
        return str(token)

    def time_bound(self, meta, *_tokens) -> Pos:
        return _pos(meta)

    def _no_time_bound(self, operator: str, bound: Pos | None) -> None:
        if bound is not None:
            raise self._error(f"step-bounded temporal operators ('{operator}<=k') are not "
                              "supported; almost-sure objectives are unbounded", bound)

    # Boolean connectives: expressions while temporal-free, LTL nodes above temporal operators

    def negation(self, meta, operand: _Parsed) -> _Parsed:
        if isinstance(operand, _TEMPORAL):
            return Not(operand, _pos(meta))
        return Unary("!", operand, _pos(meta))

    def conjunction(self, meta, left: _Parsed, right: _Parsed) -> _Parsed:
        return _connective("&", left, right, _pos(meta))

    def disjunction(self, meta, left: _Parsed, right: _Parsed) -> _Parsed:
        return _connective("|", left, right, _pos(meta))

    def implies(self, meta, left: _Parsed, right: _Parsed) -> _Parsed:
        return _connective("=>", left, right, _pos(meta))

    def iff(self, meta, left: _Parsed, right: _Parsed) -> _Parsed:
        return _connective("<=>", left, right, _pos(meta))

    def exclusive_or(self, meta, left: _Parsed, right: _Parsed) -> _Parsed:
        return _connective("xor", left, right, _pos(meta))

    # expressions

    def conditional(self, meta, cond: _Parsed, then: _Parsed, else_: _Parsed) -> Ite:
        return Ite(self._expr(cond, "?"), self._expr(then, "?"), self._expr(else_, "?"),
                   _pos(meta))

    def binary(self, meta, left: _Parsed, operator: Token, right: _Parsed) -> Binary:
        op = str(operator)
        return Binary(op, self._expr(left, op), self._expr(right, op), _pos(meta))

    def minus(self, meta, _minus: Token, operand: _Parsed) -> Unary:
        return Unary("-", self._expr(operand, "-"), _pos(meta))

    def call(self, meta, function: str, *args: _Parsed) -> Call:
        return Call(function, tuple(self._expr(arg, function) for arg in args), _pos(meta))

    def function(self, _meta, token: Token) -> str:
        return str(token)

    def number(self, meta, token: Token) -> Literal:
        text = str(token)
        if any(c in text for c in ".eE"):
            return Literal(float(text), _pos(meta))
        value = bounded_int(text, INT_LIMIT)
        if value > INT_LIMIT:
            raise self._error(f"integer literal {quote(text)} is too large, expected at most "
                              f"{INT_LIMIT}", _pos(meta))
        return Literal(value, _pos(meta))

    def true(self, meta) -> Literal:
        return Literal(True, _pos(meta))

    def false(self, meta) -> Literal:
        return Literal(False, _pos(meta))

    def name(self, meta, token: Token) -> Name:
        return Name(str(token), _pos(meta))

    def label(self, meta, token: Token) -> LabelRef:
        return LabelRef(token[1:-1], _pos(meta))


def _optimisation(tokens: tuple[Token | None, ...]) -> str | None:
    """"max", "min" or None from the tokens of ``Pmax``, ``P min``, ``R{"r"}max``, ``P`` ..."""
    words = "".join(str(t) for t in tokens if t is not None and t.type != "LABEL")
    for operator in ("max", "min"):
        if words.endswith(operator):
            return operator
    return None


def _formula(value: _Parsed) -> Formula:
    """``value`` as an LTL formula: an expression becomes an :class:`Atom` (``true``/``false``
    a :class:`BoolConst`)."""
    if isinstance(value, _TEMPORAL):
        return value
    if isinstance(value, Literal) and isinstance(value.value, bool):
        return BoolConst(value.value, value.pos)
    return Atom(value)


def _connective(op: str, left: _Parsed, right: _Parsed, pos: Pos) -> _Parsed:
    """``left op right``: a PRISM expression if both sides are (``l xor r`` as
    ``!(l <=> r)``), else an LTL node."""
    if isinstance(left, _TEMPORAL) or isinstance(right, _TEMPORAL):
        return _BINARY_FORMULAS[op](_formula(left), _formula(right), pos)
    if op == "xor":
        return Unary("!", Binary("<=>", left, right, pos), pos)
    return Binary(op, left, right, pos)
