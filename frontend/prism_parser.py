"""Reader for PRISM-language models (POMDPs, MDPs and DTMCs), the input language of PRISM and Storm.

:func:`parse_program` turns model text into the frozen syntax tree of ``frontend/prism_ast.py``;
names are not resolved and nothing is evaluated (``explicit/prism_build.py`` does that).  The
grammar is :data:`GRAMMAR` (LALR(1), one token of lookahead, a few milliseconds for the
largest models), with PRISM's operator precedence.

The subset is what PRISM and Storm users write for POMDPs: the model types ``pomdp``, ``mdp``
and ``dtmc`` (``probabilistic`` and ``nondeterministic`` are PRISM's old synonyms); constants
(``int``, ``double``, ``bool`` or untyped, with or without value); formulas; labels; global
variables; modules with bounded ``int`` and ``bool`` variables; module renaming; commands with
probabilistic updates; ``observables ... endobservables`` blocks and ``observable "n" = e;``
declarations; reward structures (kept, not used); ``//`` and ``/* */`` comments.

Everything else is refused with an :class:`InputError` at the construct: the model types
``ctmc``, ``pta``, ``popta`` and the PRISM-games and Storm ones; ``init ... endinit``;
``system ... endsystem``; ``rate`` and ``prob`` constants; ``invariant``; ``clock`` and unbounded
``int`` variables; ``player`` blocks; constants of other types; ``observables`` inside a module;
old-style ``func(...)`` calls.  PRISM's keywords are reserved: none of
them can name a variable, constant, formula, module or action.  As in PRISM, an update without
a probability must be the only update of its command, and a quoted name right after
``rewards`` is the name of the reward structure.
"""

from __future__ import annotations

import os
import re
from dataclasses import replace
from functools import lru_cache
from typing import Iterator

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from almostsure.frontend.errors import InputError, line_column
from almostsure.frontend.textfile import bounded_int, check_nesting, quote, read_text
from almostsure.frontend.prism_ast import (INT_LIMIT, Assignment, Binary, Branch, Call, Command,
                                Constant, Expr, Formula, Ite, Label, LabelRef, Literal, Module,
                                Name, Observable, ObservableVariable, Pos, Program,
                                RenamedModule, RewardItem, Rewards, Unary, Variable)

# The grammar: LALR(1) with the basic lexer.  Every terminal is named, so that every token reaches
# the builder (which picks what it needs by position) and syntax errors can print each expected
# terminal by its text.  Operator precedence is PRISM's (prism/src/parser/PrismParser.jj),
# loosest first: c ? a : b (right-assoc), => (right-assoc), <=>, |, &, !, = !=, < <= > >=, + -,
# * /, ^ (right-assoc, as pow) and Storm's % (modulo, not associative, nor mixed with ^, as
# in Storm's grammar), unary -.  Constructs outside the subset are either parsed and
# refused by the builder (model types ctmc/pta/..., unknown constant types, unbounded int
# variables) or refused when the parser meets their keyword (init at the top level, system,
# rate, invariant, clock, ...).
GRAMMAR = r"""
start: item*

?item: model_type
     | constant
     | bad_constant
     | formula
     | label
     | global_var
     | module
     | renamed_module
     | rewards
     | observables
     | observable

model_type: POMDP | MDP | DTMC | CTMC | PROBABILISTIC | NONDETERMINISTIC | STOCHASTIC | PTA | POPTA

constant: CONST const_type? ident (EQ expr)? SEMI
const_type: INT_KW | DOUBLE | BOOL
bad_constant: CONST ident ident (EQ expr)? SEMI

formula: FORMULA ident EQ expr SEMI
label: LABEL (QUOTED | ident) EQ expr SEMI
observable: OBSERVABLE (QUOTED | ident) EQ expr SEMI
observables: OBSERVABLES ident (COMMA ident)* ENDOBSERVABLES

global_var: GLOBAL declaration
declaration: ident COLON var_type (INIT expr)? SEMI
var_type: LBRACK expr DOTS expr RBRACK  -> range_type
        | BOOL                          -> bool_type
        | INT_KW                        -> int_type

module: MODULE ident declaration* command* ENDMODULE
renamed_module: MODULE ident EQ ident LBRACK rename (COMMA rename)* RBRACK ENDMODULE
rename: rename_name EQ rename_name
rename_name: ident | MIN | MAX

command: LBRACK ident? RBRACK expr ARROW updates SEMI
updates: update                                  -> single_update
       | prob_update (PLUS prob_update)*          -> prob_updates
prob_update: expr COLON update
update: assignment (AND assignment)*
      | TRUE                                     -> true_update
assignment: LPAR IDENTPRIME EQ expr RPAR

rewards: REWARDS RNAME? reward_item* ENDREWARDS
reward_item: LBRACK ident? RBRACK expr COLON expr SEMI   -> transition_reward
           | expr COLON expr SEMI                        -> state_reward

// ---- expressions

?expr: ite
?ite: implies
    | implies QMARK implies COLON ite      -> ite
?implies: iff
        | iff IMPLIES implies              -> binary
?iff: or_expr
    | iff IFF or_expr                      -> binary
?or_expr: and_expr
        | or_expr OR and_expr              -> binary
?and_expr: not_expr
         | and_expr AND not_expr           -> binary
?not_expr: eq_expr
         | NOT not_expr                    -> unary
?eq_expr: rel_expr
        | eq_expr (EQ | NE) rel_expr       -> binary
?rel_expr: add_expr
         | rel_expr (LT | LE | GT | GE) add_expr    -> binary
?add_expr: mul_expr
         | add_expr (PLUS | MINUS) mul_expr         -> binary
?mul_expr: pow_expr
         | mul_expr (TIMES | DIVIDE) pow_expr       -> binary
?pow_expr: caret_expr
         | unary_expr PERCENT unary_expr           -> modulo
?caret_expr: unary_expr
           | unary_expr CARET caret_expr           -> power
?unary_expr: atom
           | MINUS unary_expr              -> unary
?atom: INT                                 -> int_literal
     | FLOAT                               -> float_literal
     | TRUE                                -> bool_literal
     | FALSE                               -> bool_literal
     | ident                               -> name
     | QUOTED                              -> label_ref
     | (IDENT | MIN | MAX) LPAR expr (COMMA expr)* RPAR   -> call
     | LPAR expr RPAR                      -> parens

// A name: an identifier, or one of PRISM's keywords that Storm accepts as a name.
ident: IDENT | STORM_NAME

// ---- terminals

POMDP: "pomdp"
MDP: "mdp"
DTMC: "dtmc"
CTMC: "ctmc"
PROBABILISTIC: "probabilistic"
NONDETERMINISTIC: "nondeterministic"
STOCHASTIC: "stochastic"
PTA: "pta"
POPTA: "popta"
CONST: "const"
INT_KW: "int"
DOUBLE: "double"
BOOL: "bool"
FORMULA: "formula"
LABEL: "label"
OBSERVABLE: "observable"
OBSERVABLES: "observables"
ENDOBSERVABLES: "endobservables"
GLOBAL: "global"
INIT: "init"
MODULE: "module"
ENDMODULE: "endmodule"
REWARDS: "rewards"
ENDREWARDS: "endrewards"
TRUE: "true"
FALSE: "false"
MIN: "min"
MAX: "max"

ARROW: "->"
IMPLIES: "=>"
IFF: "<=>"
LE: "<="
GE: ">="
NE: "!="
DOTS: ".."
EQ: "="
LT: "<"
GT: ">"
NOT: "!"
AND: "&"
OR: "|"
PLUS: "+"
MINUS: "-"
TIMES: "*"
DIVIDE: "/"
CARET: "^"
PERCENT: "%"
QMARK: "?"
COLON: ":"
SEMI: ";"
COMMA: ","
LPAR: "("
RPAR: ")"
LBRACK: "["
RBRACK: "]"

IDENTPRIME.2: /[A-Za-z_][A-Za-z0-9_]*'/
IDENT: /[A-Za-z_][A-Za-z0-9_]*/
FLOAT.2: /([0-9]+\.[0-9]+|\.[0-9]+)([eE][-+]?[0-9]+)?|[0-9]+[eE][-+]?[0-9]+/
INT: /[0-9]+/
QUOTED: /"[^"\r\n]*"/

COMMENT: /\/\/[^\n]*/
BLOCK_COMMENT: /\/\*(.|\n)*?\*\//
WS: /[ \t\f\r\n]+/
// RNAME: a quoted name right after "rewards" (retyped by the post-lexer, as PRISM does);
// RESERVED: a PRISM keyword outside the subset (retyped by the post-lexer, never accepted);
// STORM_NAME: a PRISM keyword that Storm accepts as a name (retyped by the post-lexer).
%declare RNAME RESERVED STORM_NAME
%ignore COMMENT
%ignore BLOCK_COMMENT
%ignore WS
"""

# Model-type keywords: the accepted ones (with PRISM's old synonyms) and the refused ones.
MODEL_TYPES = {"pomdp": "pomdp", "mdp": "mdp", "dtmc": "dtmc",
               "probabilistic": "dtmc", "nondeterministic": "mdp"}
_REFUSED_MODEL_TYPES = {"ctmc": "a continuous-time Markov chain",
                        "stochastic": "a continuous-time Markov chain",
                        "pta": "a probabilistic timed automaton",
                        "popta": "a partially observable probabilistic timed automaton"}
# Model types of Storm and PRISM-games, which PRISM itself reads as identifiers.
_FOREIGN_MODEL_TYPES = {"ma": "a Markov automaton (Storm)",
                        "smg": "a stochastic game (PRISM-games)",
                        "csg": "a concurrent stochastic game (PRISM-games)",
                        "tsg": "a turn-based stochastic game (PRISM-games)",
                        "lts": "a labelled transition system"}

# PRISM's keywords that the grammar does not use (prism/src/parser/PrismParser.jj).  Storm's
# parser reserves fewer words (keywordsStruct in storm-parsers/parser/PrismParserGrammar.h):
# the post-lexer turns the ones Storm accepts as names into STORM_NAME tokens (names, with a
# warning), the others into RESERVED tokens, which no rule accepts.
STORM_NAMES = frozenset(
    "A C E F G I P R S U W X filter maxmax maxmin minmax minmin Pmaxmax Pmaxmin Pmax Pminmax "
    "Pminmin Pmin Rmaxmax Rmaxmin Rmax Rminmax Rminmin Rmin".split())
RESERVED_UNUSED = STORM_NAMES | frozenset(
    "clock endinit endinvariant endsystem func invariant prob rate system".split())

# Why a keyword outside the subset is refused, by keyword.
_UNSUPPORTED_KEYWORDS = {
    "system": "'system ... endsystem' is not supported: all modules are composed in parallel, "
              "synchronising on shared actions",
    "endsystem": "'system ... endsystem' is not supported",
    "endinit": "'init ... endinit' is not supported",
    "rate": "'rate' constants (CTMCs) are not supported: write 'const double'",
    "prob": "'prob' constants are not supported: write 'const double'",
    "invariant": "'invariant ... endinvariant' (PTAs) is not supported",
    "endinvariant": "'invariant ... endinvariant' (PTAs) is not supported",
    "clock": "clock variables (PTAs) are not supported",
    "func": "old-style function calls 'func(f, ...)' are not supported: write f(...)",
}

# How terminals are named in "expected ..." messages (the keywords and punctuation are shown
# as their text, taken from the grammar).
_TERMINAL_WORDS = {"IDENT": "an identifier", "IDENTPRIME": "a primed variable (x')",
                   "INT": "an integer", "FLOAT": "a number", "QUOTED": 'a quoted name ("...")',
                   "RNAME": 'a quoted name ("...")', "$END": "end of file"}
_EXPRESSION_START = frozenset({"IDENT", "INT", "FLOAT", "QUOTED", "TRUE", "FALSE", "MIN", "MAX",
                               "LPAR", "MINUS", "NOT"})
_OPERATORS = frozenset({"QMARK", "IMPLIES", "IFF", "OR", "AND", "EQ", "NE", "LT", "LE", "GT",
                        "GE", "PLUS", "MINUS", "TIMES", "DIVIDE", "CARET", "PERCENT"})
_TOP_LEVEL = frozenset({"MODULE", "CONST", "FORMULA", "LABEL", "GLOBAL", "REWARDS"})


def parse_program(text: str, file: str = "<input>") -> Program:
    """Parse PRISM model ``text``; errors are :class:`InputError` located in ``file``."""
    check_nesting(text, file)
    parser = _parser()
    try:
        items = parser.parse(text, on_error=None)
    except _Refused as refused:
        raise InputError(refused.message, file, refused.pos.line, refused.pos.column) from None
    except UnexpectedInput as err:
        raise _syntax_error(err, text, file) from None
    return replace(_program(items, file), storm=_storm_constructs(parser, text, file))


def read_program(path: str | os.PathLike) -> Program:
    """Read and parse the PRISM file at ``path`` (UTF-8, an optional byte-order mark is skipped)."""
    return parse_program(read_text(path), str(path))




# ---- the parser --------------------------------------------------------------------------


class _Refused(Exception):
    """A construct outside the subset, found while parsing (becomes an InputError)."""

    def __init__(self, message: str, pos: Pos) -> None:
        super().__init__(message)
        self.message = message
        self.pos = pos


class _PostLexer:
    """Retypes tokens the grammar cannot tell apart by itself.

    A quoted name right after ``rewards`` becomes RNAME (the name of the reward structure, as
    in PRISM, not a label reference starting the first item), and an identifier that is a
    PRISM keyword outside the subset becomes STORM_NAME if Storm accepts it as a name,
    otherwise RESERVED.
    """

    always_accept = ()

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        previous = None
        for token in stream:
            if token.type == "IDENT" and token.value in RESERVED_UNUSED:
                token.type = "STORM_NAME" if token.value in STORM_NAMES else "RESERVED"
            elif token.type == "QUOTED" and previous == "REWARDS":
                token.type = "RNAME"
            previous = token.type
            yield token


@lru_cache(maxsize=1)
def _parser() -> Lark:
    """The LALR parser with the AST builder inlined (built once, on first use)."""
    return Lark(GRAMMAR, parser="lalr", lexer="basic",
                postlex=_PostLexer(), transformer=_Builder(), maybe_placeholders=False)


def _pos(token: Token) -> Pos:
    """The position of a token."""
    return Pos(token.line, token.column)


def _name_of(token: Token) -> str:
    """The text of a QUOTED token without the quotes; the text must be an identifier."""
    name = token.value[1:-1]
    if not name.isidentifier() or not name.isascii() or name in _keywords():
        raise _Refused(f"invalid quoted name {quote(token.value)}, expected an identifier "
                       "in double quotes", _pos(token))
    return name


def _declared_name(token: Token) -> str:
    """The name of a label or observable: quoted, or bare as Storm allows."""
    return token.value if token.type == "IDENT" else _name_of(token)


class _Builder(Transformer):
    """Builds the prism_ast objects while the LALR parser reduces (inline transformer).

    Top-level items become ``(kind, object)`` pairs; :func:`_program` sorts them into a
    :class:`Program`.
    """

    # -- top level

    def start(self, items: list) -> list:
        return items

    def ident(self, children: list) -> Token:
        return Token.new_borrow_pos("IDENT", children[0].value, children[0])

    def model_type(self, children: list) -> tuple:
        token = children[0]
        if token.value in _REFUSED_MODEL_TYPES:
            raise _Refused(f"unsupported model type '{token.value}' "
                           f"({_REFUSED_MODEL_TYPES[token.value]}), expected pomdp, mdp or dtmc",
                           _pos(token))
        return ("model_type", (MODEL_TYPES[token.value], _pos(token)))

    def constant(self, children: list) -> tuple:
        typ = None
        rest = children[1:]
        if isinstance(rest[0], str) and not isinstance(rest[0], Token):
            typ, rest = rest[0], rest[1:]
        value = rest[2] if len(rest) == 4 else None
        return ("constant", Constant(rest[0].value, typ, value, _pos(children[0])))

    def const_type(self, children: list) -> str:
        return children[0].value

    def bad_constant(self, children: list) -> tuple:
        typ = children[1]
        raise _Refused(f"unsupported constant type {quote(typ.value)}, expected int, double or "
                       "bool (or no type, which means int)", _pos(typ))

    def formula(self, children: list) -> tuple:
        return ("formula", Formula(children[1].value, children[3], _pos(children[0])))

    def label(self, children: list) -> tuple:
        return ("label", Label(_declared_name(children[1]), children[3], _pos(children[0])))

    def observable(self, children: list) -> tuple:
        return ("observable", Observable(_declared_name(children[1]), children[3],
                                         _pos(children[0])))

    def observables(self, children: list) -> tuple:
        names = [ObservableVariable(t.value, _pos(t)) for t in children[1:-1] if t.type == "IDENT"]
        return ("observables", tuple(names))

    def global_var(self, children: list) -> tuple:
        return ("global", children[1])

    # -- modules

    def declaration(self, children: list) -> Variable:
        name = children[0]
        typ, low, high = children[2]
        init = children[4] if len(children) == 6 else None
        return Variable(name.value, typ, low, high, init, _pos(name))

    def range_type(self, children: list) -> tuple:
        return ("int", children[1], children[3])

    def bool_type(self, children: list) -> tuple:
        return ("bool", None, None)

    def int_type(self, children: list) -> tuple:
        raise _Refused("unbounded int variables are not supported, expected a range "
                       "[low..high]", _pos(children[0]))

    def module(self, children: list) -> tuple:
        variables = tuple(c for c in children if isinstance(c, Variable))
        commands = tuple(c for c in children if isinstance(c, Command))
        return ("module", Module(children[1].value, variables, commands, _pos(children[0])))

    def renamed_module(self, children: list) -> tuple:
        renaming = tuple(c for c in children if isinstance(c, tuple))
        return ("module", RenamedModule(children[1].value, children[3].value, renaming,
                                        _pos(children[0])))

    def rename(self, children: list) -> tuple:
        return (children[0], children[2])

    def rename_name(self, children: list) -> str:
        return str(children[0].value)

    def command(self, children: list) -> Command:
        action = children[1].value if children[1].type == "IDENT" else None
        guard, updates = children[-4], children[-2]
        return Command(action, guard, updates, _pos(children[0]))

    def single_update(self, children: list) -> tuple:
        assignments, pos = children[0]
        return (Branch(None, assignments, pos),)

    def prob_updates(self, children: list) -> tuple:
        return tuple(c for c in children if isinstance(c, Branch))

    def prob_update(self, children: list) -> Branch:
        probability, (assignments, _) = children[0], children[2]
        return Branch(probability, assignments, probability.pos)

    def update(self, children: list) -> tuple:
        assignments = tuple(c for c in children if isinstance(c, Assignment))
        seen: dict[str, Assignment] = {}
        for assignment in assignments:
            if assignment.variable in seen:
                first = seen[assignment.variable].pos
                raise _Refused(f"variable '{assignment.variable}' is assigned twice in one "
                               f"update (first at line {first.line}, column {first.column})",
                               assignment.pos)
            seen[assignment.variable] = assignment
        return (assignments, assignments[0].pos)

    def true_update(self, children: list) -> tuple:
        return ((), _pos(children[0]))

    def assignment(self, children: list) -> Assignment:
        return Assignment(children[1].value[:-1], children[3], _pos(children[0]))

    # -- rewards

    def rewards(self, children: list) -> tuple:
        named = isinstance(children[1], Token) and children[1].type == "RNAME"
        name = _name_of(children[1]) if named else None
        items = tuple(c for c in children if isinstance(c, RewardItem))
        return ("rewards", Rewards(name, items, _pos(children[0])))

    def transition_reward(self, children: list) -> RewardItem:
        action = children[1].value if children[1].type == "IDENT" else ""
        return RewardItem(action, children[-4], children[-2], _pos(children[0]))

    def state_reward(self, children: list) -> RewardItem:
        return RewardItem(None, children[0], children[2], children[0].pos)

    # -- expressions

    def ite(self, children: list) -> Ite:
        return Ite(children[0], children[2], children[4], children[0].pos)

    def binary(self, children: list) -> Binary:
        left, op, right = children
        return Binary(str(op.value), left, right, left.pos)

    def unary(self, children: list) -> Unary:
        op, operand = children
        return Unary(str(op.value), operand, _pos(op))

    def power(self, children: list) -> Call:
        base, exponent = children[0], children[2]
        return Call("pow", (base, exponent), base.pos)

    def modulo(self, children: list) -> Call:
        """Storm's ``a % b`` (``frontend.prism_semantics.storm_modulo``)."""
        return Call("%", (children[0], children[2]), children[0].pos)

    def int_literal(self, children: list) -> Literal:
        token = children[0]
        value = bounded_int(token.value, INT_LIMIT)
        if value > INT_LIMIT:
            raise _Refused(f"integer literal {quote(token.value)} is too large, expected at "
                           f"most {INT_LIMIT}", _pos(token))
        return Literal(value, _pos(token))

    def float_literal(self, children: list) -> Literal:
        return Literal(float(children[0].value), _pos(children[0]))

    def bool_literal(self, children: list) -> Literal:
        return Literal(children[0].type == "TRUE", _pos(children[0]))

    def name(self, children: list) -> Name:
        return Name(str(children[0].value), _pos(children[0]))

    def label_ref(self, children: list) -> LabelRef:
        return LabelRef(_name_of(children[0]), _pos(children[0]))

    def call(self, children: list) -> Call:
        func = children[0]
        args = tuple(c for c in children[2:] if not isinstance(c, Token))
        return Call(str(func.value), args, _pos(func))

    def parens(self, children: list) -> Expr:
        return replace(children[1], pos=_pos(children[0]))


# ---- Storm's dialect ----------------------------------------------------------------------


def _storm_constructs(parser: Lark, text: str, file: str) -> tuple[str, ...]:
    """The constructs of Storm's dialect that PRISM refuses, in a file that parsed, each as
    ``file:line:column: what`` (the first use of each keyword as a name; every label or
    observable named without quotes)."""
    if not _MAYBE_STORM.search(text):
        return ()
    notes: list[str] = []
    seen: set[str] = set()
    previous = None
    for token in parser.lex(text):
        where = f"{file}:{token.line}:{token.column}"
        if token.type == "STORM_NAME" and token.value not in seen:
            seen.add(token.value)
            notes.append(f"{where}: '{token.value}' is a PRISM keyword, which PRISM refuses "
                         "as a name; read as Storm reads it, as a name")
        elif token.type == "PERCENT" and "%" not in seen:
            seen.add("%")
            notes.append(f"{where}: the modulo operator '%', which PRISM refuses; read as "
                         "Storm reads it: a % b is mod(a, b), binding tighter than * and /, "
                         "and for a < 0 the remainder of a / b rounded towards zero, plus b "
                         "(so -3 % 3 is 3)")
        elif token.type == "IDENT" and previous in ("LABEL", "OBSERVABLE"):
            notes.append(f"{where}: {previous.lower()} name '{token.value}' without quotes, "
                         f"which PRISM refuses; read as Storm reads it, as \"{token.value}\"")
        previous = token.type
    return tuple(notes)


# A cheap test before lexing again: a keyword Storm accepts as a name, an unquoted name
# after ``label`` or ``observable``, or a ``%``.
_MAYBE_STORM = re.compile(r"\b(?:%s)\b|\b(?:label|observable)\s+[A-Za-z_]|%%"
                          % "|".join(sorted(STORM_NAMES)))


# ---- the program -------------------------------------------------------------------------


def _program(items: list, file: str) -> Program:
    """Sort the top-level items into a :class:`Program`, checking the model type."""
    kinds: dict[str, list] = {key: [] for key in ("model_type", "constant", "formula", "label",
                                                  "global", "module", "observables",
                                                  "observable", "rewards")}
    for kind, item in items:
        kinds[kind].append(item)
    types = kinds["model_type"]
    if not types:
        raise InputError("missing model type, expected 'pomdp', 'mdp' or 'dtmc' at the start of "
                         "the file", file, 1, 1)
    if len(types) > 1:
        first, second = types[0][1], types[1][1]
        raise InputError(f"second model type '{types[1][0]}' (the first is at line "
                         f"{first.line}, column {first.column}), expected exactly one",
                         file, second.line, second.column)
    return Program(file=file, model_type=types[0][0], constants=tuple(kinds["constant"]),
                   formulas=tuple(kinds["formula"]), labels=tuple(kinds["label"]),
                   globals=tuple(kinds["global"]), modules=tuple(kinds["module"]),
                   observable_variables=tuple(v for block in kinds["observables"] for v in block),
                   observables=tuple(kinds["observable"]), rewards=tuple(kinds["rewards"]))


# ---- syntax errors -----------------------------------------------------------------------


def _syntax_error(err: UnexpectedInput, text: str, file: str) -> InputError:
    """Translate a lark exception into a readable :class:`InputError`."""
    if isinstance(err, UnexpectedCharacters):
        return InputError(_character_message(text, err.pos_in_stream), file, err.line,
                          err.column)
    if isinstance(err, UnexpectedEOF):
        line, column = line_column(text, len(text))
        return InputError(f"unexpected end of file, {_expected(err.expected)}", file, line,
                          column)
    assert isinstance(err, UnexpectedToken)
    token = err.token
    expected = _accepted(err)
    if token.type == "$END":
        line, column = line_column(text, len(text))
        return InputError(f"{_expected(expected)}, found end of file", file, line, column)
    start = token.start_pos or 0
    if text.startswith("/*", start) or (start > 0 and text.startswith("/*", start - 1)):
        line, column = line_column(text, start if text.startswith("/*", start) else start - 1)
        return InputError("unterminated comment: '/*' without '*/'", file, line, column)
    if token.type in ("PERCENT", "CARET") and "TIMES" in expected:   # after a % b or a ^ b
        return InputError(f"'{token.value}' after a '%' or '^' operation needs parentheses "
                          "(as in Storm's grammar, '%' takes neither a '%' nor a '^' operation "
                          "as its operand): write (a % b) % c or (a ^ b) % c",
                          file, token.line, token.column)
    return InputError(_token_message(token, expected), file, token.line, token.column)


def _accepted(err: UnexpectedToken) -> set[str]:
    """The terminals the parser would accept instead of ``err.token``.

    ``err.expected`` is the action table of the LALR state, which (as LALR merges states) may
    list terminals that only fit other contexts; simulating each candidate on a copy of the
    parser stack keeps the ones that really fit.
    """
    expected = set(err.expected)
    interactive = getattr(err, "interactive_parser", None)
    if interactive is not None:
        try:
            accepted = set(interactive.accepts())
        except Exception:  # noqa: BLE001 - any failure: fall back to the state's table
            return expected
        if accepted:
            return accepted
    return expected


def _character_message(text: str, offset: int) -> str:
    """The message for text that no token matches."""
    char = text[offset]
    if text.startswith("/*", offset):
        return "unterminated comment: '/*' without '*/'"
    if char == '"':
        return "unterminated quoted name: '\"' without a closing '\"' on the same line"
    if char == "'":
        return "unexpected character \"'\" (a prime belongs right after a variable name: x')"
    shown = repr(char) if char.isprintable() and not char.isspace() else f"U+{ord(char):04X}"
    return f"unexpected character {shown}"


def _token_message(token: Token, expected: set[str]) -> str:
    """The message for a token the grammar does not accept here."""
    value = str(token.value)
    at_top = bool(expected & _TOP_LEVEL)
    if token.type == "RESERVED":
        if value in _UNSUPPORTED_KEYWORDS:
            return _UNSUPPORTED_KEYWORDS[value]
        return f"'{value}' is a reserved PRISM keyword, {_expected(expected)}"
    if token.type == "IDENT" and at_top:
        if value in _FOREIGN_MODEL_TYPES:
            return (f"unsupported model type '{value}' ({_FOREIGN_MODEL_TYPES[value]}), "
                    "expected pomdp, mdp or dtmc")
        if value == "player":
            return "'player ... endplayer' (PRISM-games) is not supported"
    if token.type in ("OBSERVABLES", "OBSERVABLE") and "ENDMODULE" in expected:
        return (f"'{value}' inside a module is not supported: declare observables at the top "
                "level of the file")
    if token.type == "INIT" and at_top:
        return ("'init ... endinit' is not supported: give each variable its initial value with "
                "'init' in its declaration")
    found = quote(value)
    if "IDENT" in expected and value.isidentifier() and token.type != "IDENT":
        found += " (a reserved keyword)"
    return f"{_expected(expected)}, found {found}"


def _expected(expected: set[str] | frozenset[str]) -> str:
    """``expected X``, ``expected X or Y`` or ``expected one of X, Y, Z`` for terminal names."""
    names = set(expected) - {"STORM_NAME"}  # a kind of identifier
    words = []
    if {"IDENT", "INT", "LPAR"} <= names:
        names -= _EXPRESSION_START
        words.append("an expression")
    if {"PLUS", "TIMES"} <= names:
        names -= _OPERATORS
        words.append("an operator")
    shown = sorted((_terminal_text(name) for name in names), key=_display_order)
    items = shown + words
    if not items:
        return "unexpected input"
    if len(items) == 1:
        return f"expected {items[0]}"
    if len(items) == 2:
        return f"expected {items[0]} or {items[1]}"
    return "expected one of " + ", ".join(items)


def _display_order(text: str) -> tuple[int, str]:
    """Punctuation and keywords (quoted) first, then descriptions."""
    return (0 if text.startswith("'") else 1, text)


@lru_cache(maxsize=1)
def _keywords() -> frozenset[str]:
    """All PRISM keywords: those of the grammar and the reserved ones it does not use."""
    used = {t.pattern.value for t in _parser().terminals
            if t.pattern.type == "str" and t.pattern.value.isidentifier()}
    return frozenset(used) | RESERVED_UNUSED


@lru_cache(maxsize=None)
def _terminal_text(name: str) -> str:
    """How terminal ``name`` appears in a message: its quoted text, or a description."""
    if name in _TERMINAL_WORDS:
        return _TERMINAL_WORDS[name]
    for terminal in _parser().terminals:
        if terminal.name == name and terminal.pattern.type == "str":
            return f"'{terminal.pattern.value}'"
    return name.lower()
