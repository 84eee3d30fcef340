"""Reader for the PPS text format, the input format of the ICRA 2015 tool PPS.

A PPS file is a sequence of tokens ``KEY: [ body ] #`` (whitespace and newlines between
and inside tokens do not matter; the ``#`` after the last token may be missing)::

    NAME: [<free text>] #
    OBSERVATIONS: [<obs>,<obs>,...] #
    STATES: [{<state>;<priority>;<obs>;T|F},...] #      T marks an initial state
    ACTIONS: [<act>,<act>,...] #
    TRANSITIONS: [<state>,<action>,{<succ>;<succ>;...}] #  one or more per (state, action)

Keywords are case-insensitive (``NAME`` and ``Name`` both occur).  ``NAME`` is optional
(the file stem is used without it); OBSERVATIONS, STATES and ACTIONS must each occur
exactly once, OBSERVATIONS before STATES, and STATES and ACTIONS before the first
TRANSITIONS.  Names are runs of characters other than whitespace and ``[]{};,#:``.
Only supports are stored: a TRANSITIONS line gives a set of possible successors, and
several lines for the same (state, action) are unioned.  A successor set may end with
``;``.  OBSERVATIONS may repeat names or list names no state uses; the observations of
the result are the distinct names in first-occurrence order, used or not.
Every (state, action) pair needs a TRANSITIONS line.

A file with several initial states gets one extra state, named ``__init__`` (with
underscores appended if that name is taken), with a fresh observation of the same name and
the largest priority of the file.  Its successor set under every action is the set of
states marked ``T``; it is put *last* in the state tuple and is the initial state.
"""

from __future__ import annotations

import os
import re
from pathlib import PurePath

from almostsure.frontend.errors import InputError, line_column
from almostsure.frontend.textfile import quote, read_text
from almostsure.frontend.ir import ExplicitPomdp

KEYWORDS = ("NAME", "OBSERVATIONS", "STATES", "ACTIONS", "TRANSITIONS")
_KEYWORD_LIST = ", ".join(KEYWORDS)
_PUNCTUATION = frozenset("[]{};,#:")
_TOKEN = re.compile(r"[][{};,#:]|[^][{};,#:\s]+")
_ASCII_MAP = re.compile(r"[01+A-D\s]+")
_DIGITS = re.compile(r"[0-9]+")
_MAX_PRIORITY_DIGITS = 9
_FLAGS = {"T": True, "t": True, "F": False, "f": False}
_EOF = ""
_FRESH_INITIAL = "__init__"


def parse_pps(text: str, file: str = "<input>") -> ExplicitPomdp:
    """Parse PPS model ``text``; errors are :class:`InputError` located in ``file``."""
    return _Parser(text, file).parse()


def read_pps(path: str | os.PathLike) -> ExplicitPomdp:
    """Read and parse the PPS file at ``path`` (UTF-8, an optional byte-order mark is skipped)."""
    return parse_pps(read_text(path), str(path))




class _Parser:
    """Recursive-descent parser over a token list; builds the model while reading.

    ``tokens[i]`` is a punctuation character or a name; the list ends with ``_EOF`` at
    offset ``len(text)``.  Parse positions are token indices.  ``state_entry[s]`` is the
    index of the '{' that opens the STATES entry of state ``s`` (its name is the next token),
    ``action_at[a]`` the index of the name of action ``a``, and ``successors[s, a]`` the union
    of the successor sets read so far for state ``s`` and action ``a``.
    """

    def __init__(self, text: str, file: str) -> None:
        self.text = text
        self.file = file
        self.tokens: list[str] = []
        self.offsets: list[int] = []
        for match in _TOKEN.finditer(text):
            self.tokens.append(match.group())
            self.offsets.append(match.start())
        self.tokens.append(_EOF)
        self.offsets.append(len(text))
        self.pos = 0
        self.keys_seen: dict[str, int] = {}
        self.name: str | None = None
        self.observations: dict[str, int] = {}
        self.states: dict[str, int] = {}
        self.state_entry: list[int] = []
        self.observation: list[int] = []
        self.priority: list[int] = []
        self.initial: list[int] = []
        self.actions: dict[str, int] = {}
        self.action_at: list[int] = []
        self.successors: dict[tuple[int, int], set[int]] = {}

    # ---- tokens and errors -------------------------------------------------------------

    def error(self, message: str, index: int) -> InputError:
        """An :class:`InputError` at the start of token ``index``."""
        line, column = line_column(self.text, self.offsets[index])
        return InputError(message, self.file, line, column)

    def where(self, index: int) -> str:
        """``line L, column C`` of token ``index``, for messages that refer back."""
        line, column = line_column(self.text, self.offsets[index])
        return f"line {line}, column {column}"

    def found(self, index: int) -> str:
        """Description of token ``index`` for a 'found ...' message."""
        token = self.tokens[index]
        return "end of file" if token == _EOF else quote(token)

    def is_word(self, index: int) -> bool:
        """Whether token ``index`` is a name (not punctuation, not the end)."""
        token = self.tokens[index]
        return token != _EOF and token not in _PUNCTUATION

    def expect(self, punctuation: str, context: str) -> None:
        """Consume ``punctuation`` or fail with 'expected ... {context}, found ...'."""
        if self.tokens[self.pos] != punctuation:
            raise self.error(f"expected '{punctuation}' {context}, found {self.found(self.pos)}",
                             self.pos)
        self.pos += 1

    def word(self, what: str) -> int:
        """Consume a name and return its token index, or fail with 'expected {what}'."""
        index = self.pos
        if not self.is_word(index):
            raise self.error(f"expected {what}, found {self.found(index)}", index)
        self.pos += 1
        return index

    def list_end(self, what: str) -> bool:
        """After a list item: consume ',' (False, more follow) or ']' (True, list done)."""
        token = self.tokens[self.pos]
        if token not in (",", "]"):
            raise self.error(f"expected ',' or ']' after {what}, found {self.found(self.pos)}",
                             self.pos)
        self.pos += 1
        return token == "]"

    # ---- file structure ----------------------------------------------------------------

    def parse(self) -> ExplicitPomdp:
        """Parse the whole file and build the model."""
        self.check_start()
        while self.tokens[self.pos] != _EOF:
            self.section()
        self.check_required_keys()
        return self.build()

    def check_start(self) -> None:
        """Reject an empty file and an ASCII maze map with a message of their own."""
        if self.tokens[0] == _EOF:
            raise InputError("empty file, expected a PPS model ('KEY: [ ... ] #' with KEY one of "
                             f"{_KEYWORD_LIST})", self.file, 1, 1)
        if _ASCII_MAP.fullmatch(self.text):
            raise self.error("this looks like an ASCII maze map (rows of 0/1/+/A-D), not a PPS "
                             f"model: expected 'KEY: [' with KEY one of {_KEYWORD_LIST}, found "
                             f"{self.found(0)}", 0)

    def section(self) -> None:
        """Parse one ``KEY: [ body ] #`` (the ``#`` may be missing at the end of the file)."""
        index = self.pos
        if not self.is_word(index):
            raise self.error(f"expected a key (one of {_KEYWORD_LIST}), found {self.found(index)}",
                             index)
        written = self.tokens[index]
        key = written.upper()
        if key not in KEYWORDS:
            raise self.error(f"unknown key {quote(written)}, expected one of {_KEYWORD_LIST}",
                             index)
        self.check_order(key, index)
        self.pos += 1
        self.expect(":", f"after key {quote(written)}")
        self.expect("[", f"after '{written}:'")
        body = {"NAME": self.name_body, "OBSERVATIONS": self.observations_body,
                "STATES": self.states_body, "ACTIONS": self.actions_body,
                "TRANSITIONS": self.transition_body}[key]
        body()
        if self.tokens[self.pos] != _EOF:
            self.expect("#", f"after '{written}: [ ... ]'")

    def check_order(self, key: str, index: int) -> None:
        """Reject a repeated key and a key whose prerequisites have not appeared yet."""
        if key in self.keys_seen and key != "TRANSITIONS":
            raise self.error(f"repeated key {quote(self.tokens[index])} (first at "
                             f"{self.where(self.keys_seen[key])}), expected {key} only once",
                             index)
        needs = {"STATES": ("OBSERVATIONS",), "TRANSITIONS": ("STATES", "ACTIONS")}
        for needed in needs.get(key, ()):
            if needed not in self.keys_seen:
                raise self.error(f"found {key} before {needed}, expected '{needed}: [ ... ] #' "
                                 "earlier in the file", index)
        self.keys_seen.setdefault(key, index)

    def check_required_keys(self) -> None:
        """At the end of the file: OBSERVATIONS, STATES and ACTIONS must have appeared."""
        for key in ("OBSERVATIONS", "STATES", "ACTIONS"):
            if key not in self.keys_seen:
                raise self.error(f"missing key {key}, expected '{key}: [ ... ] #' before the "
                                 "end of the file", self.pos)

    # ---- bodies ------------------------------------------------------------------------

    def name_body(self) -> None:
        """``NAME: [free text]``: everything up to the next ']' (spaces and commas allowed)."""
        start = self.pos
        while self.tokens[self.pos] not in ("]", "[", "#", _EOF):
            self.pos += 1
        if self.tokens[self.pos] != "]":
            raise self.error(f"expected ']' to close the NAME, found {self.found(self.pos)}",
                             self.pos)
        self.name = self.text[self.offsets[start - 1] + 1:self.offsets[self.pos]].strip()
        self.pos += 1

    def observations_body(self) -> None:
        """``OBSERVATIONS: [o, o, ...]``; repeated names are merged."""
        while True:
            index = self.word("an observation name")
            self.observations.setdefault(self.tokens[index], len(self.observations))
            if self.list_end("observation name"):
                return

    def actions_body(self) -> None:
        """``ACTIONS: [a, a, ...]``; a repeated name is an error."""
        while True:
            index = self.word("an action name")
            name = self.tokens[index]
            if name in self.actions:
                raise self.error(f"duplicate action {quote(name)} (first at "
                                 f"{self.where(self.action_at[self.actions[name]])})", index)
            self.actions[name] = len(self.actions)
            self.action_at.append(index)
            if self.list_end("action name"):
                return

    def states_body(self) -> None:
        """``STATES: [{...}, {...}, ...]``."""
        while True:
            self.read_state_entry()
            if self.list_end("state entry"):
                return

    def read_state_entry(self) -> None:
        """One state entry ``{name; priority; observation; T|F}``."""
        entry = self.pos
        self.expect("{", "to start a state entry")
        index = self.word("a state name")
        name = self.tokens[index]
        if name in self.states:
            first = self.state_entry[self.states[name]] + 1
            raise self.error(f"duplicate state {quote(name)} (first at {self.where(first)})",
                             index)
        self.expect(";", "after the state name")
        priority = self.read_priority()
        self.expect(";", "after the priority")
        observation = self.read_observation(name)
        self.expect(";", "after the observation")
        initial = self.read_flag()
        self.expect("}", "after the initial-state flag")
        self.states[name] = len(self.states)
        self.state_entry.append(entry)
        self.priority.append(priority)
        self.observation.append(observation)
        if initial:
            self.initial.append(self.states[name])

    def read_priority(self) -> int:
        """A priority: a non-negative integer of at most ``_MAX_PRIORITY_DIGITS`` digits."""
        index = self.pos
        token = self.tokens[index]
        if not _DIGITS.fullmatch(token):
            raise self.error(f"expected a non-negative integer priority, found "
                             f"{self.found(index)}", index)
        if len(token.lstrip("0")) > _MAX_PRIORITY_DIGITS:
            raise self.error(f"priority {quote(token)} is too large, expected at most "
                             f"{_MAX_PRIORITY_DIGITS} digits", index)
        self.pos += 1
        return int(token.lstrip("0") or "0")

    def read_observation(self, state: str) -> int:
        """The observation of ``state``: a name declared in OBSERVATIONS."""
        index = self.word("an observation name")
        name = self.tokens[index]
        if name not in self.observations:
            raise self.error(f"undeclared observation {quote(name)} of state {quote(state)} "
                             "(not listed in OBSERVATIONS)", index)
        return self.observations[name]

    def read_flag(self) -> bool:
        """The initial-state flag ``T`` or ``F`` (either case)."""
        index = self.pos
        if self.tokens[index] not in _FLAGS:
            raise self.error(f"expected T or F (initial-state flag), found {self.found(index)}",
                             index)
        self.pos += 1
        return _FLAGS[self.tokens[index]]

    def transition_body(self) -> None:
        """``TRANSITIONS: [state, action, {succ; succ; ...}]``, unioned into the model."""
        index = self.word("a state name")
        state = self.states.get(self.tokens[index])
        if state is None:
            raise self.error(f"undefined state {quote(self.tokens[index])} in TRANSITIONS "
                             "(not listed in STATES)", index)
        self.expect(",", "after the state of a transition")
        index = self.word("an action name")
        action = self.actions.get(self.tokens[index])
        if action is None:
            raise self.error(f"undefined action {quote(self.tokens[index])} in TRANSITIONS "
                             "(not listed in ACTIONS)", index)
        self.expect(",", "after the action of a transition")
        successors = self.read_successor_set(state, action)
        self.expect("]", "after the successor set")
        self.successors.setdefault((state, action), set()).update(successors)

    def read_successor_set(self, state: int, action: int) -> set[int]:
        """``{succ; succ; ...}`` with an optional trailing ';'; never empty."""
        self.expect("{", "to start the successor set")
        if self.tokens[self.pos] == "}":
            raise self.error(f"empty successor set for state {quote(self.state_name(state))} "
                             f"and action {quote(self.action_name(action))}, expected at least "
                             "one state name", self.pos)
        successors: set[int] = set()
        while self.tokens[self.pos] != "}":
            index = self.word("a successor state name")
            successor = self.states.get(self.tokens[index])
            if successor is None:
                raise self.error(f"undefined successor state {quote(self.tokens[index])} in "
                                 f"TRANSITIONS of state {quote(self.state_name(state))} and "
                                 f"action {quote(self.action_name(action))} "
                                 "(not listed in STATES)", index)
            successors.add(successor)
            if self.tokens[self.pos] != "}":
                self.expect(";", "or '}' after a successor state name")
        self.pos += 1
        return successors

    # ---- the model ---------------------------------------------------------------------

    def state_name(self, state: int) -> str:
        """The name of state number ``state``."""
        return self.tokens[self.state_entry[state] + 1]

    def action_name(self, action: int) -> str:
        """The name of action number ``action``."""
        return self.tokens[self.action_at[action]]

    def successor_row(self, state: int) -> tuple[frozenset[int], ...]:
        """The successor sets of ``state`` under each action; each must have been given."""
        row = []
        for action in range(len(self.actions)):
            successors = self.successors.get((state, action))
            if successors is None:
                raise self.error(f"no TRANSITIONS entry for state "
                                 f"{quote(self.state_name(state))} and action "
                                 f"{quote(self.action_name(action))}, expected one for every "
                                 "state and action", self.state_entry[state])
            row.append(frozenset(successors))
        return tuple(row)

    def build(self) -> ExplicitPomdp:
        """Check completeness and the initial states, then freeze the model."""
        rows = [self.successor_row(state) for state in range(len(self.states))]
        states = list(self.states)
        observations = list(self.observations)
        if not self.initial:
            raise self.error("no initial state, expected one STATES entry marked T",
                             self.keys_seen["STATES"])
        if len(self.initial) == 1:
            initial = self.initial[0]
        else:
            initial = len(states)
            marked = frozenset(self.initial)
            states.append(_fresh(_FRESH_INITIAL, self.states))
            self.observation.append(len(observations))
            observations.append(_fresh(_FRESH_INITIAL, self.observations))
            self.priority.append(max(self.priority))
            rows.append((marked,) * len(self.actions))
        name = self.name if self.name is not None else PurePath(self.file).stem
        return ExplicitPomdp(name=name, states=tuple(states), actions=tuple(self.actions),
                             observations=tuple(observations),
                             observation=tuple(self.observation), priority=tuple(self.priority),
                             initial=initial, successors=tuple(rows))


def _fresh(name: str, taken: dict[str, int]) -> str:
    """``name``, with underscores appended until it is not in ``taken``."""
    while name in taken:
        name += "_"
    return name
