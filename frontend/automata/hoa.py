"""Reader and writer for the Hanoi Omega-Automata format, HOA v1 (adl/hoaf; LTL.md section 4).

**Reader.**  :func:`parse_hoa` reads one *deterministic* automaton with any acceptance
condition into an :class:`~frontend.automata.emerson_lei.ELAutomaton`;
:func:`frontend.automata.zielonka.to_parity` then gives the min-even parity automaton.  The
whole of HOA v1 is read:

* tokens: whitespace, nested ``/* */`` comments, C-like strings (``\\x`` stands for ``x``),
  integers ``0|[1-9][0-9]*``, identifiers, ``name:`` header names, ``@alias`` names,
  ``! & | ( ) [ ] { }``, ``--BODY--``, ``--END--`` and ``--ABORT--`` (which discards the
  automaton being read);
* header items in any order after ``HOA: v1``: ``States:``, ``Start:``, ``AP:``, ``Alias:``,
  ``Acceptance:`` (mandatory; ``Inf``, ``Fin``, ``!`` on a set, ``&``, ``|``, ``t``, ``f``,
  parentheses), ``acc-name:``, ``tool:``, ``name:``, ``properties:``; other header names that
  start with a lower-case letter are skipped, upper-case ones are refused (they change the
  meaning); each header name appears at most once except ``Start:``, ``Alias:`` and
  ``properties:``;
* ``acc-name:`` is informative, but a known name (``Buchi``, ``co-Buchi``,
  ``generalized-Buchi n``, ``generalized-co-Buchi n``, ``Streett n``, ``Rabin n``,
  ``generalized-Rabin n k1 .. kn``, ``parity min|max even|odd n``, ``all``, ``none``) that
  contradicts ``Acceptance:`` is an error (compared as Boolean functions of the sets seen
  infinitely often); ``properties:`` are ignored (determinism and completeness are checked,
  not trusted);
* the body: ``State: [label]? n "name"? {sets}?`` followed by edges ``[label]? target
  {sets}?``; labels on the state (then on no edge), on every edge, or implicit (no label
  anywhere and exactly 2^|AP| edges, edge i reading the letter whose AP j holds iff bit j of i
  is 1); label expressions ``t``, ``f``, AP numbers, ``@alias``, ``!``, ``&``, ``|`` and
  parentheses (``!`` binds tighter than ``&``, ``&`` than ``|``);
* acceptance is transition-based: sets on a state belong to all its outgoing edges.  With
  ``move_state_sets=True`` (the default) they are put on the state's *incoming* edges
  instead, which changes no language (a run visits a state infinitely often iff it enters it
  infinitely often) and lets state-based inputs minimise as well as transition-based ones;
  ``Fin(!x)``/``Inf(!x)`` use a fresh colour ``m + x`` (m sets declared) on every edge that is
  *not* in set x, computed before moving.

Refused: several initial states, conjunctions of states (alternation), and two edges of one
state that read a common letter with different targets or sets ("nondeterministic
automaton: ...").  Missing edges are allowed (the automaton is completed with a rejecting
sink by :func:`~frontend.automata.zielonka.to_parity`); no ``Start:`` means the empty language.
With no ``States:``, the states are 0 .. the largest number used.  Errors are
:class:`~frontend.errors.InputError` with line and column.

**Writer.**  :func:`write_hoa` prints a min-even parity :class:`~frontend.ir.Automaton` as
HOA v1 with ``acc-name: parity min even k``, one set per edge (its priority) and explicit
labels: the letters of a state that go to the same (target, priority) are joined into a
small DNF over AP numbers (prime implicants, then a greedy cover).  Atomic propositions are
named as Spot and PRISM name them (:func:`hoa_ap_names`): a name stays itself, a PRISM label
``"a"`` is the proposition ``a``, and any other atom (a Boolean expression such as
``(x = 3)``) gets a fresh name ``p0``, ``p1``, ... with the mapping in a comment of the header
(``/* p0 = (x = 3) */``).
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from itertools import combinations
from typing import Callable, Union

from almostsure.frontend.automata.emerson_lei import (Acc, AndAcc, ELAutomaton, FalseAcc, Fin, Inf, Letter,
                                           OrAcc, TrueAcc, acc_and, acc_or, parity_condition)
from almostsure.frontend.errors import InputError, line_column
from almostsure.frontend.textfile import ascii_digits, bounded_int, read_text
from almostsure.frontend.ir import Automaton

_SHOWN_LENGTH = 40
_MAX_INT = 2 ** 31 - 1
_MAX_CHECKED_SETS = 16
_MAX_SIMPLIFIED_APS = 12
_MAX_NESTING = 100  # levels of '(' and '!' in a label or an acceptance condition

_TOKEN = re.compile(r"""
    (?P<ws>[ \t\r\n]+)
  | (?P<body>--BODY--) | (?P<end>--END--) | (?P<abort>--ABORT--)
  | (?P<header>[A-Za-z_][0-9A-Za-z_-]*:)
  | (?P<ident>[A-Za-z_][0-9A-Za-z_-]*)
  | (?P<int>[0-9]+)
  | (?P<aname>@[0-9A-Za-z_-]+)
  | (?P<punct>[!&|()\[\]{}])
""", re.VERBOSE)

INT, STRING, IDENT, HEADER, ANAME, PUNCT = "int", "string", "ident", "header", "aname", "punct"
BODY, END, ABORT, EOF = "body", "end", "abort", "eof"


@dataclass(frozen=True)
class _Token:
    """``kind`` (above); ``text``: the source text, except for strings (their value) and header
    names (without the colon); ``offset`` in the source."""

    kind: str
    text: str
    offset: int


def parse_hoa(text: str, file: str = "<input>", *, move_state_sets: bool = True) -> ELAutomaton:
    """The single automaton of HOA ``text`` (module docstring); errors name ``file``."""
    parser = _Parser(text, file, move_state_sets)
    automata = parser.stream()
    if not automata:
        raise parser.error("expected an automaton ('HOA: v1'), found end of file",
                           parser.tokens[-1])
    if len(automata) > 1:
        raise parser.error("expected one automaton, found a second 'HOA:' (a stream of "
                           "several automata: use parse_hoa_stream)", parser.starts[1])
    return automata[0]


def parse_hoa_stream(text: str, file: str = "<input>", *,
                     move_state_sets: bool = True) -> list[ELAutomaton]:
    """All automata of a HOA stream, in order (aborted ones left out)."""
    return _Parser(text, file, move_state_sets).stream()


def read_hoa(path: str | os.PathLike, *, move_state_sets: bool = True) -> ELAutomaton:
    """Read and parse the HOA file at ``path`` (UTF-8, an optional byte-order mark is
    skipped)."""
    return parse_hoa(read_text(path), str(path), move_state_sets=move_state_sets)


# ---------------------------------------------------------------- label expressions


@dataclass(frozen=True)
class _Const:
    value: bool


@dataclass(frozen=True)
class _Ap:
    number: int
    token: _Token


@dataclass(frozen=True)
class _Not:
    operand: Label


@dataclass(frozen=True)
class _Binary:
    op: str  # "&" or "|"
    left: Label
    right: Label


Label = Union[_Const, _Ap, _Not, _Binary]
"""A label expression; ``_Ap`` keeps its token for error messages."""


def _label_aps(label: Label) -> set[int]:
    """The AP numbers a label mentions."""
    if isinstance(label, _Ap):
        return {label.number}
    if isinstance(label, _Not):
        return _label_aps(label.operand)
    if isinstance(label, _Binary):
        return _label_aps(label.left) | _label_aps(label.right)
    return set()


def _compile(label: Label) -> Callable[[int], bool]:
    """The label as a test on letters given as bit masks (bit j: AP j holds)."""
    if isinstance(label, _Const):
        value = label.value
        return lambda mask: value
    if isinstance(label, _Ap):
        bit = 1 << label.number
        return lambda mask: bool(mask & bit)
    if isinstance(label, _Not):
        inner = _compile(label.operand)
        return lambda mask: not inner(mask)
    left, right = _compile(label.left), _compile(label.right)
    if label.op == "&":
        return lambda mask: left(mask) and right(mask)
    return lambda mask: left(mask) or right(mask)


# ---------------------------------------------------------------- the parser


class _Aborted(Exception):
    """``--ABORT--`` at token ``index``."""

    def __init__(self, index: int) -> None:
        super().__init__(index)
        self.index = index


@dataclass
class _Edge:
    label: Label | None
    target: int
    sets: frozenset[int]
    token: _Token


@dataclass
class _State:
    token: _Token
    label: Label | None = None
    name: str | None = None
    sets: frozenset[int] = frozenset()
    edges: list[_Edge] = field(default_factory=list)

    @property
    def implicit(self) -> bool:
        """Whether the edges have implicit labels (no label on the state or any edge)."""
        return self.label is None and bool(self.edges) and self.edges[0].label is None

    def labels(self) -> list[Label]:
        """The label of every edge (the state's label if it has one); not for implicit
        labels."""
        result = []
        for e in self.edges:
            label = self.label if self.label is not None else e.label
            assert label is not None
            result.append(label)
        return result


@dataclass
class _Header:
    """What the header of one automaton declares."""

    seen: dict[str, _Token] = field(default_factory=dict)
    num_states: int | None = None
    starts: list[tuple[int, _Token]] = field(default_factory=list)
    aps: list[str] = field(default_factory=list)
    ap_token: _Token | None = None
    aliases: dict[str, tuple[Label, _Token]] = field(default_factory=dict)
    alias_labels: list[Label] = field(default_factory=list)
    num_sets: int | None = None
    acceptance: Acc | None = None
    negated: set[int] = field(default_factory=set)
    acc_name: list[_Token] = field(default_factory=list)
    name: str | None = None


class _Parser:
    """Recursive descent over a token list (the last token is EOF)."""

    def __init__(self, text: str, file: str, move_state_sets: bool) -> None:
        self.text = text
        self.file = file
        self.move_state_sets = move_state_sets
        self.tokens = self.tokenize()
        self.pos = 0
        self.depth = 0
        self.starts: list[_Token] = []

    # ---- tokens and errors

    def error(self, message: str, token: _Token) -> InputError:
        line, column = line_column(self.text, token.offset)
        return InputError(message, self.file, line, column)

    def error_at(self, message: str, offset: int) -> InputError:
        line, column = line_column(self.text, offset)
        return InputError(message, self.file, line, column)

    def where(self, token: _Token) -> str:
        line, column = line_column(self.text, token.offset)
        return f"line {line}, column {column}"

    @staticmethod
    def found(token: _Token) -> str:
        """Description of ``token`` for a 'found ...' message."""
        if token.kind == EOF:
            return "end of file"
        if token.kind == STRING:
            return f'the string "{_shorten(token.text)}"'
        if token.kind == HEADER:
            return f"'{token.text}:'"
        return f"'{_shorten(token.text)}'"

    @contextmanager
    def nested(self, token: _Token, what: str) -> Iterator[None]:
        """One more level of '(' or '!' at ``token`` in ``what``; too many is an error."""
        self.depth += 1
        if self.depth > _MAX_NESTING:
            raise self.error(f"{what} nested more than {_MAX_NESTING} levels deep, expected a "
                             f"flatter expression", token)
        try:
            yield
        finally:
            self.depth -= 1

    def tokenize(self) -> list[_Token]:
        text, pos = self.text, 0
        tokens: list[_Token] = []
        while pos < len(text):
            if text.startswith("/*", pos):
                pos = self.skip_comment(pos)
                continue
            if text[pos] == '"':
                pos = self.read_string(pos, tokens)
                continue
            match = _TOKEN.match(text, pos)
            if match is None:
                raise self.error_at(f"unexpected character {text[pos]!r}, expected a HOA token",
                                    pos)
            kind = match.lastgroup or ""
            if kind == "header":
                tokens.append(_Token(HEADER, match.group()[:-1], pos))
            elif kind == "int":
                digits = match.group()
                if len(digits) > 1 and digits[0] == "0":
                    raise self.error_at(f"invalid number '{digits}', expected an integer "
                                        "without leading zeros", pos)
                if bounded_int(digits, _MAX_INT) > _MAX_INT:
                    raise self.error_at(f"number {digits} is too large, expected at most "
                                        f"{_MAX_INT}", pos)
                tokens.append(_Token(INT, digits, pos))
            elif kind != "ws":
                tokens.append(_Token(kind, match.group(), pos))
            pos = match.end()
        tokens.append(_Token(EOF, "", len(text)))
        return tokens

    def skip_comment(self, start: int) -> int:
        """The offset after the (nested) comment that opens at ``start``."""
        depth, pos = 0, start
        while pos < len(self.text):
            if self.text.startswith("/*", pos):
                depth += 1
                pos += 2
            elif self.text.startswith("*/", pos):
                depth -= 1
                pos += 2
                if depth == 0:
                    return pos
            else:
                pos += 1
        raise self.error_at("unterminated comment, expected '*/' before the end of file", start)

    def read_string(self, start: int, tokens: list[_Token]) -> int:
        """Append the string token that opens at ``start``; return the offset after it."""
        value: list[str] = []
        pos = start + 1
        while pos < len(self.text):
            char = self.text[pos]
            if char == '"':
                tokens.append(_Token(STRING, "".join(value), start))
                return pos + 1
            if char == "\\" and pos + 1 < len(self.text):
                value.append(self.text[pos + 1])
                pos += 2
                continue
            value.append(char)
            pos += 1
        raise self.error_at("unterminated string, expected '\"' before the end of file", start)

    def peek(self) -> _Token:
        token = self.tokens[self.pos]
        if token.kind == ABORT:
            raise _Aborted(self.pos)
        return token

    def advance(self) -> _Token:
        token = self.peek()
        self.pos += 1
        return token

    def is_punct(self, char: str) -> bool:
        token = self.peek()
        return token.kind == PUNCT and token.text == char

    def expect_punct(self, char: str, context: str) -> _Token:
        token = self.peek()
        if token.kind != PUNCT or token.text != char:
            raise self.error(f"expected '{char}' {context}, found {self.found(token)}", token)
        return self.advance()

    def expect_int(self, what: str) -> tuple[int, _Token]:
        token = self.peek()
        if token.kind != INT:
            raise self.error(f"expected {what}, found {self.found(token)}", token)
        self.advance()
        return int(token.text), token

    def expect_string(self, what: str) -> str:
        token = self.peek()
        if token.kind != STRING:
            raise self.error(f"expected {what}, found {self.found(token)}", token)
        self.advance()
        return token.text

    # ---- stream

    def stream(self) -> list[ELAutomaton]:
        """The automata of the whole text."""
        automata = []
        while self.tokens[self.pos].kind != EOF:
            if self.tokens[self.pos].kind == ABORT:
                self.pos += 1
                continue
            start = self.pos
            try:
                automaton = self.automaton()
            except _Aborted as aborted:
                self.pos = aborted.index + 1
                continue
            self.starts.append(self.tokens[start])
            automata.append(automaton)
        return automata

    def automaton(self) -> ELAutomaton:
        token = self.peek()
        if token.kind != HEADER or token.text != "HOA":
            raise self.error(f"expected 'HOA:' at the start of an automaton, found "
                             f"{self.found(token)}", token)
        self.advance()
        version = self.peek()
        if version.kind != IDENT:
            raise self.error(f"expected a format version after 'HOA:' (v1), found "
                             f"{self.found(version)}", version)
        if version.text != "v1":
            raise self.error(f"unsupported HOA version '{_shorten(version.text)}', expected v1",
                             version)
        self.advance()
        header = _Header()
        while self.peek().kind != BODY:
            self.header_item(header)
        body_token = self.advance()
        self.check_header(header, body_token)
        states = self.body(header)
        return self.build(header, states)

    # ---- header

    def header_item(self, header: _Header) -> None:
        token = self.peek()
        if token.kind != HEADER:
            raise self.error(f"expected a header item ('name:') or '--BODY--', found "
                             f"{self.found(token)}", token)
        name = token.text
        if name in header.seen and name not in ("Start", "Alias", "properties"):
            raise self.error(f"repeated header '{name}:' (first at "
                             f"{self.where(header.seen[name])}), expected it at most once",
                             token)
        header.seen.setdefault(name, token)
        self.advance()
        if name == "States":
            header.num_states, _ = self.expect_int("a number of states after 'States:'")
        elif name == "Start":
            self.start_item(header)
        elif name == "AP":
            self.ap_item(header, token)
        elif name == "Alias":
            self.alias_item(header)
        elif name == "Acceptance":
            self.acceptance_item(header)
        elif name == "acc-name":
            first = self.peek()
            if first.kind != IDENT:
                raise self.error(f"expected an acceptance name after 'acc-name:', found "
                                 f"{self.found(first)}", first)
            while self.peek().kind in (IDENT, INT):
                header.acc_name.append(self.advance())
        elif name == "tool":
            self.expect_string("a tool name (a string) after 'tool:'")
            if self.peek().kind == STRING:
                self.advance()
        elif name == "name":
            header.name = self.expect_string("a name (a string) after 'name:'")
        elif name == "properties":
            while self.peek().kind == IDENT:
                self.advance()
        elif name == "State":
            raise self.error("expected '--BODY--' before the first 'State:'", token)
        elif name[0].isupper():
            raise self.error(f"unsupported header '{name}:', expected HOA v1 headers (States:, "
                             "Start:, AP:, Alias:, Acceptance: or a lower-case name that may be "
                             "ignored); an upper-case header changes the meaning of the "
                             "automaton", token)
        else:
            while self.peek().kind in (IDENT, INT, STRING):
                self.advance()

    def start_item(self, header: _Header) -> None:
        state, token = self.expect_int("an initial state number after 'Start:'")
        if self.is_punct("&"):
            raise self.error("alternating automaton: 'Start:' gives a conjunction of states, "
                             "expected a single initial state (only deterministic automata are "
                             "accepted)", self.peek())
        for other, other_token in header.starts:
            if other != state:
                raise self.error(f"nondeterministic automaton: a second initial state {state} "
                                 f"(the first, {other}, is at {self.where(other_token)}), "
                                 "expected at most one (only deterministic automata are "
                                 "accepted)", token)
        header.starts.append((state, token))

    def ap_item(self, header: _Header, token: _Token) -> None:
        count, _ = self.expect_int("a number of atomic propositions after 'AP:'")
        names: list[str] = []
        for _ in range(count):
            item = self.peek()
            if item.kind != STRING:
                raise self.error(f"expected {count} atomic proposition names (strings) after "
                                 f"'AP: {count}', found {self.found(item)}", item)
            if item.text in names:
                raise self.error(f'duplicate atomic proposition "{_shorten(item.text)}", '
                                 "expected distinct names in 'AP:'", item)
            names.append(item.text)
            self.advance()
        extra = self.peek()
        if extra.kind == STRING:
            raise self.error(f"expected {count} atomic proposition names after 'AP: {count}', "
                             f'found a further name "{_shorten(extra.text)}"', extra)
        header.aps = names
        header.ap_token = token

    def alias_item(self, header: _Header) -> None:
        token = self.peek()
        if token.kind != ANAME:
            raise self.error(f"expected an alias name (@name) after 'Alias:', found "
                             f"{self.found(token)}", token)
        self.advance()
        if token.text in header.aliases:
            first = header.aliases[token.text][1]
            raise self.error(f"alias '{token.text}' is already defined (at {self.where(first)}), "
                             "expected each alias to be defined once", token)
        label = self.label_expr(header, check_aps=False)
        header.aliases[token.text] = (label, token)
        header.alias_labels.append(label)

    def acceptance_item(self, header: _Header) -> None:
        header.num_sets, _ = self.expect_int("a number of acceptance sets after 'Acceptance:'")
        header.acceptance = self.acc_or(header)

    def acc_or(self, header: _Header) -> Acc:
        parts = [self.acc_and(header)]
        while self.is_punct("|"):
            self.advance()
            parts.append(self.acc_and(header))
        return parts[0] if len(parts) == 1 else OrAcc(tuple(parts))

    def acc_and(self, header: _Header) -> Acc:
        parts = [self.acc_atom(header)]
        while self.is_punct("&"):
            self.advance()
            parts.append(self.acc_atom(header))
        return parts[0] if len(parts) == 1 else AndAcc(tuple(parts))

    def acc_atom(self, header: _Header) -> Acc:
        token = self.peek()
        if token.kind == PUNCT and token.text == "(":
            self.advance()
            with self.nested(token, "acceptance condition"):
                inner = self.acc_or(header)
            self.expect_punct(")", "to close the parenthesis in the acceptance condition")
            return inner
        if token.kind == IDENT and token.text in ("t", "f"):
            self.advance()
            return TrueAcc() if token.text == "t" else FalseAcc()
        if token.kind == IDENT and token.text in ("Inf", "Fin"):
            self.advance()
            self.expect_punct("(", f"after '{token.text}'")
            negated = self.is_punct("!")
            if negated:
                self.advance()
            number, number_token = self.expect_int(f"an acceptance set number in "
                                                   f"'{token.text}(...)'")
            self.check_set(header, number, number_token)
            self.expect_punct(")", f"to close '{token.text}('")
            assert header.num_sets is not None
            colour = header.num_sets + number if negated else number
            if negated:
                header.negated.add(number)
            return Inf(colour) if token.text == "Inf" else Fin(colour)
        raise self.error(f"expected an acceptance condition (Inf(n), Fin(n), t, f or '('), "
                         f"found {self.found(token)}", token)

    def check_set(self, header: _Header, number: int, token: _Token) -> None:
        assert header.num_sets is not None
        if number >= header.num_sets:
            raise self.error(f"acceptance set {number} is out of range, expected a set number "
                             f"below {header.num_sets} (the number of sets in 'Acceptance:')",
                             token)

    def check_header(self, header: _Header, body: _Token) -> None:
        """After the header: mandatory items, ranges, aliases, acc-name consistency."""
        if header.acceptance is None:
            raise self.error("missing 'Acceptance:' header, expected it before '--BODY--'", body)
        for state, token in header.starts:
            self.check_state(header, state, token)
        for label in header.alias_labels:
            self.check_label_aps(header, label)
        if header.acc_name:
            self.check_acc_name(header)

    def check_state(self, header: _Header, state: int, token: _Token) -> None:
        if header.num_states is not None and state >= header.num_states:
            raise self.error(f"state {state} is out of range, expected a state number below "
                             f"{header.num_states} ('States: {header.num_states}')", token)

    def check_label_aps(self, header: _Header, label: Label) -> None:
        if isinstance(label, _Ap):
            if label.number >= len(header.aps):
                count = len(header.aps)
                declared = f"'AP:' declares {count}" if header.ap_token else "there is no 'AP:'"
                raise self.error(f"atomic proposition {label.number} is out of range, expected "
                                 f"a number below {count} ({declared})", label.token)
        elif isinstance(label, _Not):
            self.check_label_aps(header, label.operand)
        elif isinstance(label, _Binary):
            self.check_label_aps(header, label.left)
            self.check_label_aps(header, label.right)

    def check_acc_name(self, header: _Header) -> None:
        tokens = header.acc_name
        named = _named_condition(tokens[0].text, [t.text for t in tokens[1:]])
        if named is None or header.negated:
            return
        condition, count = named
        assert header.acceptance is not None and header.num_sets is not None
        universe = max(count, header.num_sets)
        if universe > _MAX_CHECKED_SETS:
            return
        for mask in range(1 << universe):
            subset = frozenset(c for c in range(universe) if mask >> c & 1)
            if condition.holds(subset) != header.acceptance.holds(subset):
                text = " ".join(t.text for t in tokens)
                raise self.error(f"'acc-name: {text}' does not match 'Acceptance: "
                                 f"{header.num_sets} {header.acceptance}' (acc-name is "
                                 "informative only: correct it or remove it)", tokens[0])

    # ---- labels

    def label(self, header: _Header) -> Label:
        self.expect_punct("[", "to open a label")
        expr = self.label_expr(header, check_aps=True)
        self.expect_punct("]", "to close the label")
        return expr

    def label_expr(self, header: _Header, check_aps: bool) -> Label:
        parts = [self.label_and(header, check_aps)]
        while self.is_punct("|"):
            self.advance()
            parts.append(self.label_and(header, check_aps))
        return _balanced("|", parts)

    def label_and(self, header: _Header, check_aps: bool) -> Label:
        parts = [self.label_unary(header, check_aps)]
        while self.is_punct("&"):
            self.advance()
            parts.append(self.label_unary(header, check_aps))
        return _balanced("&", parts)

    def label_unary(self, header: _Header, check_aps: bool) -> Label:
        token = self.peek()
        if token.kind == PUNCT and token.text == "!":
            self.advance()
            with self.nested(token, "label"):
                return _Not(self.label_unary(header, check_aps))
        if token.kind == PUNCT and token.text == "(":
            self.advance()
            with self.nested(token, "label"):
                inner = self.label_expr(header, check_aps)
            self.expect_punct(")", "to close the parenthesis in the label")
            return inner
        if token.kind == IDENT and token.text in ("t", "f"):
            self.advance()
            return _Const(token.text == "t")
        if token.kind == INT:
            self.advance()
            label: Label = _Ap(int(token.text), token)
            if check_aps:
                self.check_label_aps(header, label)
            return label
        if token.kind == ANAME:
            self.advance()
            if token.text not in header.aliases:
                raise self.error(f"undefined alias '{token.text}', expected an alias defined "
                                 "by an earlier 'Alias:' line", token)
            return header.aliases[token.text][0]
        raise self.error(f"expected a label expression (t, f, a proposition number, an @alias, "
                         f"'!' or '('), found {self.found(token)}", token)

    def acc_sig(self, header: _Header) -> frozenset[int]:
        self.expect_punct("{", "to open the acceptance sets")
        sets = set()
        while self.peek().kind == INT:
            number, token = self.expect_int("an acceptance set number")
            self.check_set(header, number, token)
            sets.add(number)
        self.expect_punct("}", "to close the acceptance sets (set numbers, then '}')")
        return frozenset(sets)

    # ---- body

    def body(self, header: _Header) -> dict[int, _State]:
        states: dict[int, _State] = {}
        token = self.peek()
        while token.kind == HEADER and token.text == "State":
            self.state(header, states)
            token = self.peek()
        if token.kind != END:
            what = "an edge, 'State:'" if states else "'State:'"
            raise self.error(f"expected {what} or '--END--', found {self.found(token)}", token)
        self.advance()
        return states

    def state(self, header: _Header, states: dict[int, _State]) -> None:
        self.advance()
        label = self.label(header) if self.is_punct("[") else None
        number, token = self.expect_int("a state number after 'State:'")
        self.check_state(header, number, token)
        if number in states:
            raise self.error(f"state {number} is defined twice (first at "
                             f"{self.where(states[number].token)}), expected one 'State: "
                             f"{number}'", token)
        state = states[number] = _State(token, label)
        if self.peek().kind == STRING:
            state.name = self.advance().text
        if self.is_punct("{"):
            state.sets = self.acc_sig(header)
        while self.peek().kind == INT or self.is_punct("["):
            self.edge(header, number, state)
        if state.implicit:
            letters = 1 << len(header.aps)
            if len(state.edges) != letters:
                raise self.error(f"state {number} has {len(state.edges)} edges with implicit "
                                 f"labels, expected {letters} (one per letter, 2^{len(header.aps)}"
                                 f" for {len(header.aps)} atomic propositions)", token)

    def edge(self, header: _Header, number: int, state: _State) -> None:
        start = self.peek()
        label = None
        if self.is_punct("["):
            if state.label is not None:
                raise self.error(f"unexpected label on an edge of state {number}, which has a "
                                 "state label: expected either a state label or edge labels",
                                 start)
            label = self.label(header)
        if state.edges and state.label is None and (state.edges[0].label is None) != (
                label is None):
            if label is None:
                raise self.error(f"expected a label '[...]' on this edge: the other edges of "
                                 f"state {number} have labels", start)
            raise self.error(f"unexpected label on this edge: the first edge of state {number} "
                             "has none (implicit labels)", start)
        target, target_token = self.expect_int("a target state number")
        self.check_state(header, target, target_token)
        if self.is_punct("&"):
            raise self.error("alternating automaton: an edge to a conjunction of states, "
                             "expected a single target state (only deterministic automata are "
                             "accepted)", self.peek())
        sets = self.acc_sig(header) if self.is_punct("{") else frozenset()
        state.edges.append(_Edge(label, target, sets, start))

    # ---- the automaton

    def build(self, header: _Header, states: dict[int, _State]) -> ELAutomaton:
        used = [s for s, _ in header.starts] + list(states)
        used += [e.target for state in states.values() for e in state.edges]
        count = header.num_states if header.num_states is not None else (
            max(used) + 1 if used else 0)
        aps = tuple(header.aps)
        assert header.acceptance is not None and header.num_sets is not None
        colours = self.edge_colours(header, states)
        table: dict[int, tuple[list[Callable[[int], bool]] | None, list]] = {}
        for number, state in states.items():
            edges = [(e.target, colours[id(e)]) for e in state.edges]
            if state.implicit:
                table[number] = (None, edges)
            else:
                self.check_deterministic(aps, number, state, colours)
                table[number] = ([_compile(label) for label in state.labels()], edges)
        index = {ap: j for j, ap in enumerate(aps)}

        def step(q: int, letter: Letter) -> tuple[int, frozenset[int]] | None:
            entry = table.get(q)
            if entry is None:
                return None
            mask = sum(1 << index[ap] for ap in letter if ap in index)
            tests, edges = entry
            if tests is None:
                return edges[mask]
            for test, edge in zip(tests, edges):
                if test(mask):
                    return edge
            return None

        names: tuple[str, ...] = ()
        if any(state.name is not None for state in states.values()):
            names = tuple(_state_name(states.get(q), q) for q in range(count))
        initial = header.starts[0][0] if header.starts else None
        return ELAutomaton(aps, count, initial, step, header.acceptance, names)

    def edge_colours(self, header: _Header, states: dict[int, _State]) -> dict[int, frozenset]:
        """The colours of every edge (by ``id``): its own sets, the sets of its source state
        (or, with ``move_state_sets``, of its target state), and the complement colour
        m + x of each negated set x the edge is not in (module docstring)."""
        assert header.num_sets is not None
        m = header.num_sets
        colours = {}
        for state in states.values():
            for e in state.edges:
                literal = e.sets | state.sets
                complement = frozenset(m + x for x in header.negated if x not in literal)
                if self.move_state_sets:
                    target = states.get(e.target)
                    moved = e.sets | (target.sets if target is not None else frozenset())
                else:
                    moved = literal
                colours[id(e)] = moved | complement
        return colours

    def check_deterministic(self, aps: tuple[str, ...], number: int, state: _State,
                            colours: dict[int, frozenset]) -> None:
        """Refuse two edges of ``state`` that share a letter and differ in target or sets
        (explicit or state labels; implicit labels are deterministic by construction).  Two
        labels overlap iff some assignment of the propositions they mention satisfies both."""
        labelled = [(e, _compile(label), _label_aps(label))
                    for e, label in zip(state.edges, state.labels())]
        for (e1, t1, v1), (e2, t2, v2) in combinations(labelled, 2):
            if (e1.target, colours[id(e1)]) == (e2.target, colours[id(e2)]):
                continue
            variables = sorted(v1 | v2)
            for assignment in range(1 << len(variables)):
                mask = sum(1 << v for k, v in enumerate(variables) if assignment >> k & 1)
                if t1(mask) and t2(mask):
                    letter = ", ".join(aps[j] for j in range(len(aps)) if mask >> j & 1)
                    raise self.error(
                        f"nondeterministic automaton: state {number} has two edges on letter "
                        f"{{{letter}}}: to {_describe(e1)} ({self.where(e1.token)}) and to "
                        f"{_describe(e2)} ({self.where(e2.token)}) (only deterministic automata "
                        "are accepted)", e2.token)


def _balanced(op: str, parts: list[Label]) -> Label:
    """``parts[0] op parts[1] op ...`` as a tree of logarithmic depth (``&`` and ``|`` are
    associative), so that long chains do not exhaust the recursion of the evaluators."""
    while len(parts) > 1:
        parts = [_Binary(op, *parts[i:i + 2]) if i + 1 < len(parts) else parts[i]
                 for i in range(0, len(parts), 2)]
    return parts[0]


def _state_name(state: _State | None, number: int) -> str:
    return state.name if state is not None and state.name is not None else str(number)


def _describe(edge: _Edge) -> str:
    sets = " {" + " ".join(str(s) for s in sorted(edge.sets)) + "}" if edge.sets else ""
    return f"{edge.target}{sets}"


def _shorten(text: str) -> str:
    return text if len(text) <= _SHOWN_LENGTH else text[:_SHOWN_LENGTH - 3] + "..."


def _named_condition(name: str, params: list[str]) -> tuple[Acc, int] | None:
    """The canonical condition and number of sets of ``acc-name: name params``, or None if the
    name is not one of HOA's or its parameters do not fit (or are too large to check)."""
    numbers = [bounded_int(p, _MAX_INT) for p in params if ascii_digits(p)]
    if any(n > _MAX_CHECKED_SETS for n in numbers):
        return None
    if name in ("Buchi", "co-Buchi"):  # Owl writes "co-Buchi 1"
        return (Inf(0) if name == "Buchi" else Fin(0)), 1
    if name == "all":
        return TrueAcc(), 0
    if name == "none":
        return FalseAcc(), 0
    if name == "parity":
        if len(params) != 3 or params[0] not in ("min", "max") or params[1] not in (
                "even", "odd") or not ascii_digits(params[2]):
            return None
        n = numbers[0]
        return parity_condition(params[0] == "min", params[1] == "even", n), n
    if len(numbers) != len(params) or not numbers:
        return None
    n = numbers[0]
    if name == "generalized-Buchi" and len(numbers) == 1:
        return acc_and(*(Inf(i) for i in range(n))), n
    if name == "generalized-co-Buchi" and len(numbers) == 1:
        return acc_or(*(Fin(i) for i in range(n))), n
    if name == "Streett" and len(numbers) == 1:
        return acc_and(*(acc_or(Fin(2 * i), Inf(2 * i + 1)) for i in range(n))), 2 * n
    if name == "Rabin" and len(numbers) == 1:
        return acc_or(*(acc_and(Fin(2 * i), Inf(2 * i + 1)) for i in range(n))), 2 * n
    if name == "generalized-Rabin" and len(numbers) == n + 1:
        pairs, colour = [], 0
        for k in numbers[1:]:
            pairs.append(acc_and(Fin(colour), *(Inf(colour + 1 + j) for j in range(k))))
            colour += k + 1
        return acc_or(*pairs), colour
    return None


# ---------------------------------------------------------------- writer


def write_hoa(a: Automaton, name: str = "") -> str:
    """``a`` as HOA v1 text: ``parity min even k`` with k = largest priority + 1, each edge in
    the one set of its priority, explicit labels (module docstring)."""
    nvars = len(a.aps)
    masks = [sum(1 << j for j, ap in enumerate(a.aps) if ap in letter) for letter in a.letters]
    priorities = a.priorities()
    count = max(priorities) + 1 if priorities else 0
    complete = len(set(masks)) == 1 << nvars
    names = hoa_ap_names(a.aps)
    lines = ["HOA: v1"]
    if name:
        lines.append(f"name: {_quote(name)}")
    lines += [f"States: {a.num_states}", f"Start: {a.initial}",
              " ".join([f"AP: {nvars}"] + [_quote(ap) for ap in names])]
    lines += [f"/* {new} = {_comment(ap)} */" for ap, new in zip(a.aps, names)
              if new != ap and new != _label_name(ap)]
    lines += [
              f"acc-name: parity min even {count}",
              f"Acceptance: {count} {parity_condition(True, True, count)}",
              "properties: trans-labels explicit-labels trans-acc colored"
              + (" complete" if complete else "") + " deterministic",
              "--BODY--"]
    for q, row in enumerate(a.step):
        head = f"State: {q}"
        if a.names:
            head += f" {_quote(a.names[q])}"
        lines.append(head)
        groups: dict[tuple[int, int], list[int]] = {}
        for mask, edge in zip(masks, row):
            groups.setdefault(edge, []).append(mask)
        for (target, priority), group in groups.items():
            lines.append(f"[{_dnf(set(group), nvars)}] {target} {{{priority}}}")
    lines.append("--END--")
    return "\n".join(lines) + "\n"


_HOA_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def hoa_ap_names(aps: tuple[str, ...]) -> list[str]:
    """The HOA name of each atomic proposition: an identifier stays itself, a quoted PRISM
    label ``"a"`` becomes ``a``, every other atom (and a label whose name is taken) the first
    free ``p<k>``."""
    wanted = [ap if _HOA_NAME.fullmatch(ap) else _label_name(ap) for ap in aps]
    counts: dict[str | None, int] = {}
    for name in wanted:
        counts[name] = counts.get(name, 0) + 1
    taken = {name for name in wanted if name is not None and counts[name] == 1}
    fresh = (f"p{k}" for k in range(len(aps) + len(taken) + 1) if f"p{k}" not in taken)
    return [name if name in taken else next(fresh) for name in wanted]


def _label_name(ap: str) -> str | None:
    """``a`` for the AP text ``"a"`` of a PRISM label, else None."""
    inner = ap[1:-1] if len(ap) >= 2 and ap[0] == ap[-1] == '"' else ""
    return inner if _HOA_NAME.fullmatch(inner) else None


def _comment(text: str) -> str:
    """``text`` made safe inside a HOA comment (which ends at the first ``*/``)."""
    return text.replace("*/", "* /")


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _dnf(minterms: set[int], nvars: int) -> str:
    """A small DNF over AP numbers for exactly the letters ``minterms`` (bit masks)."""
    cubes = _cover(minterms, nvars)
    return " | ".join(_cube(value, care, nvars) for value, care in cubes)


def _cube(value: int, care: int, nvars: int) -> str:
    literals = [(str(j) if value >> j & 1 else f"!{j}") for j in range(nvars) if care >> j & 1]
    return "&".join(literals) if literals else "t"


def _cover(minterms: set[int], nvars: int) -> list[tuple[int, int]]:
    """Cubes (value, care mask) whose union is exactly ``minterms``: the prime implicants
    (Quine–McCluskey), essential ones first, then greedily by the number of letters still
    uncovered; with many propositions, the minterms themselves."""
    full = (1 << nvars) - 1
    if len(minterms) == 1 << nvars:
        return [(0, 0)]
    if nvars > _MAX_SIMPLIFIED_APS:
        return [(m, full) for m in sorted(minterms)]
    current = {(m, full) for m in minterms}
    primes: set[tuple[int, int]] = set()
    while current:
        merged: set[tuple[int, int]] = set()
        following: set[tuple[int, int]] = set()
        for value, care in current:
            for j in range(nvars):
                bit = 1 << j
                if care & bit and not value & bit and (value | bit, care) in current:
                    following.add((value, care & ~bit))
                    merged.add((value, care))
                    merged.add((value | bit, care))
        primes |= current - merged
        current = following

    def covers(cube: tuple[int, int]) -> set[int]:
        value, care = cube
        return {m for m in minterms if m & care == value}

    cover_of = {cube: covers(cube) for cube in primes}
    chosen: list[tuple[int, int]] = []
    remaining = set(minterms)
    for m in sorted(minterms):
        owners = [cube for cube in primes if m in cover_of[cube]]
        if len(owners) == 1 and owners[0] not in chosen:
            chosen.append(owners[0])
            remaining -= cover_of[owners[0]]
    while remaining:
        best = max(sorted(primes), key=lambda cube: len(cover_of[cube] & remaining))
        chosen.append(best)
        remaining -= cover_of[best]
    chosen.sort(key=lambda cube: (bin(cube[1]).count("1"), -cube[0], cube[1]))
    return chosen
