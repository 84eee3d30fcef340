"""Reader for Cassandra's ``.POMDP`` format (pomdp-solve, pomdp.org), as an :class:`ExplicitModel`.

The lexical rules and the grammar are those of pomdp-solve's ``src/mdp/scanner.l`` and
``parser.y`` (summarised in ``shared/external-models/README.md``, "Format 2")::

    discount: 0.95                  # preamble, any order, each line at most once:
    values: reward                  #   discount (in [0, 1]) and values (reward | cost) and
    states: s0 s1 s2                #   states and actions are required; observations is
    actions: 3                      #   optional (without it the file is an MDP).  A count
    observations: left right        #   numbers the items 0, 1, ...; names cannot start
    start: 0.5 0.5 0                #   with a digit.  The start belief is optional.
    T: a : s : s' 0.3               # single entry;  T: a : s <row>;  T: a <matrix>
    O: a : s' : z 1.0               # single entry;  O: a : s' <row>; O: a <matrix>
    R: a : s : s' : z -1            # rewards: checked for syntax and entry counts, dropped

``#`` starts a comment.  Numbers are ``[0-9]+`` with an optional ``.digits`` and exponent
(``1.``, ``1e-3``, not ``.5``); probabilities are unsigned and must lie in [0, 1].  Every
action, state or observation position takes a declared name, a 0-based index or ``*`` (all).
A T row is ``uniform``, ``reset`` (the start belief) or |S| probabilities, a T matrix is
``uniform``, ``identity`` or |S|x|S| probabilities; an O row is ``uniform`` or |Z|
probabilities and an O matrix ``uniform`` or |S|x|Z|.  Entries never given are 0 and the last
specification of an entry wins.  At the end every row T(a, s, .) and O(a, s', .) must sum to 1
within 1e-5, and so must the start belief.  The start forms are ``start: <|S| probabilities>``,
``start: uniform``, ``start: <state name>`` (probability 1), ``start include: <states>``
(uniform over them), ``start exclude: <states>`` (uniform over the others), and nothing
(uniform over all states).

**The model.**  Observations in this format are probabilistic: O(a, s', z) is the probability
of observing z when action a lands in s'.  They become deterministic state-based observations
by the product construction of ALGORITHM.md section 1: a state of the result is a pair
(s', z), "in s', having just observed z", named ``s'|z`` and observing z, and
(s, z) --a--> (s', z') has probability T(a, s, s') * O(a, s', z').  A fresh initial state
``init`` with its own observation ``init`` (underscores are appended if the file has an
observation of that name) stands for the start belief b0 before anything has been observed:
under action a it moves to (s', z') with probability sum_s b0(s) T(a, s, s') O(a, s', z').
Only the part reachable from ``init`` is built, breadth first (``init`` is state 0, actions in
file order, successors in order of (s', z')).  Items given by a count are named ``0``, ``1``,
... as pomdp-solve numbers them.  The observations are the file's, in file order (used or
not), then ``init``.  ``labels[x]`` holds the states whose first component is the file's state
x (empty if none is reachable), so objectives can be written over the file's state names;
``init`` carries no label.  ``variables`` is ``("state", "obs")`` and a valuation is the pair
of file indices, ``(-1, -1)`` for ``init``.  Probabilities are kept as written (rows are not
renormalised) and zero entries are dropped.

**MDPs.**  A file without ``observations:`` is an MDP (O entries are then an error, and R
entries take the MDP forms ``R: a : s : s' <number>``, ``R: a : s <|S| numbers>`` and
``R: a <|S|x|S| numbers>``).  Its states are the file's states, all of them and in file
order, each observed exactly (observation i is the name of state i); ``labels[x]`` is the
singleton of state x and the valuation of state i is ``(i,)`` over ``variables == ("state",)``.  If the
start belief puts all its mass on one state, that state is initial.  Otherwise a fresh state
``init`` (underscores appended if a state has that name; observation of the same name,
valuation ``(-1,)``, no label) is appended and is initial; under every action it moves to
the start belief (ALGORITHM.md section 1: nature draws the start state, which the controller
then sees).  As in pomdp-solve, ``start: <one integer>`` in an MDP is a state index.  Unlike
pomdp-solve, the other start forms are accepted for MDPs too.

Every action is enabled in every state: each T row must sum to 1, so a row that is never
given (sum 0) is an error.  Errors are :class:`InputError` at the offending token, the first
in file order, as "expected ..., found ..."; row sums are checked after the whole file, T rows
(action by action, state by state) before O rows, each located at the last value written to
that row (or at the end of the file when nothing was written).  A count is at most
:data:`MAX_COUNT`.  ``start: <one integer>`` in a POMDP with several states is rejected, as
pomdp-solve does (too few entries), with a hint to write ``start include: <state>``.
Files are read as UTF-8 (an optional byte-order mark is skipped); non-ASCII text can only
occur in comments.
"""

from __future__ import annotations

import os
import re
from pathlib import PurePath

from almostsure.frontend.errors import InputError, line_column
from almostsure.frontend.textfile import ascii_digits, bounded_int, quote, read_text
from almostsure.frontend.ir import ExplicitModel

RESERVED = frozenset(("discount", "values", "states", "actions", "observations", "T", "O", "R",
                      "uniform", "identity", "reward", "cost", "start", "include", "exclude",
                      "reset"))
PREAMBLE = ("discount", "values", "states", "actions", "observations")
TOLERANCE = 1e-5
MAX_COUNT = 1_000_000
MAX_PAIRS = 2_000_000
"""The most state-action pairs a file may declare (their T and O tables are allocated)."""

_FLOAT = r"[0-9]+(?:\.[0-9]*(?:[eE][+-]?[0-9]+)?|[eE][+-]?[0-9]+)"
_TOKEN = re.compile(rf"[ \t\r\n]+|#[^\n]*|({_FLOAT})|([0-9]+)|([A-Za-z][A-Za-z0-9_-]*)|"
                    r"([*:+-])|(.)", re.DOTALL)
_GROUP_KIND = {1: "float", 2: "int", 5: "bad"}
_NUMBER = frozenset(("int", "float"))
_SIGNED = frozenset(("int", "float", "+", "-"))
_REFERENCE = frozenset(("int", "name", "*"))
_EOF = ""
_FRESH_INITIAL = "init"
_PLURAL = {"state": "states", "action": "actions", "observation": "observations"}
_ORDER_HINT = " (the preamble and 'start' must come before all T, O and R entries)"


def parse_cassandra(text: str, file: str = "<input>") -> ExplicitModel:
    """Parse Cassandra ``.POMDP`` ``text``; errors are :class:`InputError` located in ``file``."""
    return _Parser(text, file).parse()


def read_cassandra(path: str | os.PathLike) -> ExplicitModel:
    """Read and parse the ``.POMDP`` file at ``path`` (UTF-8; a byte-order mark is skipped)."""
    return parse_cassandra(read_text(path), str(path))




def _number(value: float) -> str:
    """A sum or probability for a message: up to 6 significant digits."""
    return f"{value:.6g}"


def _many(number: int, word: str) -> str:
    """``1 probability``, ``2 probabilities``, ``3 numbers``."""
    if number == 1:
        return f"1 {word}"
    return f"{number} {word[:-1]}ies" if word.endswith("y") else f"{number} {word}s"


def _fresh(name: str, taken: set[str]) -> str:
    """``name``, with underscores appended until it is not in ``taken``."""
    while name in taken:
        name += "_"
    return name


def _tokenize(text: str) -> tuple[list[str], list[str], list[int]]:
    """Token kinds, texts and offsets, ending with an end-of-file token at ``len(text)``.

    A kind is ``int``, ``float``, ``name``, a reserved word, one of ``* : + -``, ``bad`` (a
    character no token can start with; the parser reports it when it gets there) or ``""``.
    """
    kinds: list[str] = []
    texts: list[str] = []
    offsets: list[int] = []
    for match in _TOKEN.finditer(text):
        group = match.lastindex
        if group is None:
            continue
        token = match.group(group)
        if group == 3:
            kinds.append(token if token in RESERVED else "name")
        elif group == 4:
            kinds.append(token)
        else:
            kinds.append(_GROUP_KIND[group])
        texts.append(token)
        offsets.append(match.start())
    kinds.append(_EOF)
    texts.append(_EOF)
    offsets.append(len(text))
    return kinds, texts, offsets


class _Parser:
    """Recursive-descent parser over the token lists; fills the tables while reading.

    ``names[kind]`` are the state, action and observation names (``str(i)`` for a count;
    no ``observation`` entry in an MDP) and ``lookup[kind]`` maps declared names to indices.
    ``trans[a][s]`` is the row T(a, s, .) as {s': p} with the zero entries left out, and
    ``trans_at[a][s]`` the token index of the last value written to it (-1: never); ``obs``
    and ``obs_at`` likewise for O(a, s', .).  ``belief`` is the start belief.
    """

    def __init__(self, text: str, file: str) -> None:
        self.text = text
        self.file = file
        self.kinds, self.texts, self.offsets = _tokenize(text)
        self.pos = 0
        self.seen: dict[str, int] = {}
        self.names: dict[str, tuple[str, ...]] = {}
        self.lookup: dict[str, dict[str, int]] = {}
        self.belief: list[float] = []
        self.trans: list[list[dict[int, float]]] = []
        self.trans_at: list[list[int]] = []
        self.obs: list[list[dict[int, float]]] = []
        self.obs_at: list[list[int]] = []
        self.single: str | None = None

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
        kind = self.kinds[index]
        if kind == _EOF:
            return "end of file"
        shown = quote(self.texts[index])
        if kind == "bad":
            if self.texts[index] == "." and ascii_digits(
                    self.text[self.offsets[index] + 1:][:1]):
                return f"{shown} (a number needs a digit before the point, as in 0.5)"
            return f"{shown} (not allowed outside a comment)"
        return shown

    def found_name(self, index: int) -> str:
        """:meth:`found`, saying so when a name was expected and a reserved word appears."""
        reserved = " (a reserved word)" if self.kinds[index] in RESERVED else ""
        return self.found(index) + reserved

    def fail(self, expected: str, index: int | None = None, after: str = "") -> InputError:
        """'expected {expected}, found <token>{after}' at token ``index`` (default: current)."""
        index = self.pos if index is None else index
        return self.error(f"expected {expected}, found {self.found(index)}{after}", index)

    def at(self, kind: str) -> bool:
        """Whether the current token is of ``kind``."""
        return self.kinds[self.pos] == kind

    def expect(self, kind: str, context: str) -> int:
        """Consume a token of ``kind`` (a reserved word or punctuation) and return its index."""
        if not self.at(kind):
            raise self.fail(f"'{kind}' {context}")
        self.pos += 1
        return self.pos - 1

    def count(self, kind: str) -> int:
        """How many states, actions or observations the preamble declares."""
        return len(self.names[kind])

    # ---- file structure ----------------------------------------------------------------

    def parse(self) -> ExplicitModel:
        """Parse the whole file, check the distributions and build the model."""
        self.preamble()
        self.start()
        self.single = None
        while not self.at(_EOF):
            self.entry()
        self.check_rows()
        if "observation" in self.names:
            return self.build_product()
        return self.build_mdp()

    def preamble(self) -> None:
        """The preamble lines in any order, then the check that the required ones are there."""
        while self.kinds[self.pos] in PREAMBLE:
            key = self.kinds[self.pos]
            if key in self.seen:
                raise self.error(f"expected each preamble line once, found a second "
                                 f"'{key}:' (first at {self.where(self.seen[key])})", self.pos)
            self.seen[key] = self.pos
            self.pos += 1
            self.expect(":", f"after '{key}'")
            if key == "discount":
                self.discount()
            elif key == "values":
                if self.kinds[self.pos] not in ("reward", "cost"):
                    raise self.fail("'reward' or 'cost' after 'values:'")
                self.pos += 1
            else:
                self.declare(key[:-1])
        if self.kinds[self.pos] not in ("start", "T", "O", "R", _EOF):
            raise self.fail("a preamble line (discount:, values:, states:, actions:, "
                            "observations:), 'start', 'T', 'O', 'R' or the end of the file")
        for key, form in (("discount", "discount: <number>"),
                          ("values", "values: reward' or 'values: cost"),
                          ("states", "states: <count or names>"),
                          ("actions", "actions: <count or names>")):
            if key not in self.seen:
                raise self.fail(f"'{form}' in the preamble (before 'start', T, O and R)")
        self.allocate()

    def discount(self) -> None:
        """``discount: <number>``, which must lie in [0, 1]."""
        first = self.pos
        value = self.signed_number("a discount factor (a number from 0 to 1)")
        if not 0.0 <= value <= 1.0:
            shown = quote("".join(self.texts[first:self.pos]))
            raise self.error(f"expected a discount factor from 0 to 1, found {shown}", first)

    def declare(self, kind: str) -> None:
        """``states:``, ``actions:`` or ``observations:``: a count or one or more names."""
        plural = _PLURAL[kind]
        if self.at("int"):
            text = self.texts[self.pos]
            number = bounded_int(text, MAX_COUNT)
            if not 1 <= number <= MAX_COUNT:
                raise self.fail(f"a number of {plural} from 1 to {MAX_COUNT}")
            self.pos += 1
            self.names[kind] = tuple(str(i) for i in range(number))
            self.lookup[kind] = {}
            return
        if not self.at("name"):
            raise self.error(f"expected a number of {plural} or {kind} names after "
                             f"'{plural}:', found {self.found_name(self.pos)}", self.pos)
        lookup: dict[str, int] = {}
        first_at: dict[str, int] = {}
        while self.at("name"):
            name = self.texts[self.pos]
            if name in lookup:
                raise self.error(f"expected distinct {kind} names, found {quote(name)} again "
                                 f"(first at {self.where(first_at[name])})", self.pos)
            lookup[name] = len(lookup)
            first_at[name] = self.pos
            self.pos += 1
        self.names[kind] = tuple(lookup)
        self.lookup[kind] = lookup

    def allocate(self) -> None:
        """Empty T and O tables, now that the sizes are known (refused beyond MAX_PAIRS)."""
        states, actions = self.count("state"), self.count("action")
        if states * actions > MAX_PAIRS:
            raise self.error(f"{states} states and {actions} actions make {states * actions} "
                             f"state-action pairs, expected at most {MAX_PAIRS}",
                             self.seen["actions"])
        self.trans = [[{} for _ in range(states)] for _ in range(actions)]
        self.trans_at = [[-1] * states for _ in range(actions)]
        if "observation" in self.names:
            self.obs = [[{} for _ in range(states)] for _ in range(actions)]
            self.obs_at = [[-1] * states for _ in range(actions)]

    # ---- numbers and references --------------------------------------------------------

    def signed_number(self, what: str) -> float:
        """``number := ['+'|'-'] (INT | FLOAT)``."""
        sign = 1.0
        if self.kinds[self.pos] in ("+", "-"):
            sign = -1.0 if self.at("-") else 1.0
            self.pos += 1
        if self.kinds[self.pos] not in _NUMBER:
            raise self.fail(what)
        self.pos += 1
        return sign * float(self.texts[self.pos - 1])

    def probability(self, what: str) -> float:
        """``prob := INT | FLOAT``, unsigned, in [0, 1]."""
        kind = self.kinds[self.pos]
        if kind not in _NUMBER:
            if kind in ("+", "-"):
                raise self.fail("a probability (an unsigned number from 0 to 1)")
            raise self.fail(what)
        value = float(self.texts[self.pos])
        if not 0.0 <= value <= 1.0:
            raise self.fail("a probability from 0 to 1")
        self.pos += 1
        return value

    def probabilities(self, number: int, what: str) -> tuple[list[float], list[int]]:
        """Exactly ``number`` probabilities for ``what``, and the token index of each."""
        values: list[float] = []
        where: list[int] = []
        while len(values) < number:
            if self.kinds[self.pos] not in _SIGNED:
                raise self.error(f"expected {_many(number, 'probability')} for {what}, found "
                                 f"{len(values)} and then {self.found(self.pos)}", self.pos)
            where.append(self.pos)
            values.append(self.probability("a probability"))
        if self.kinds[self.pos] in _SIGNED:
            raise self.error(f"expected exactly {_many(number, 'probability')} for {what}, "
                             f"found one more: {self.found(self.pos)}", self.pos)
        return values, where

    def numbers(self, number: int, what: str) -> None:
        """Exactly ``number`` (signed) numbers for ``what``: a reward matrix, dropped."""
        for done in range(number):
            if self.kinds[self.pos] not in _SIGNED:
                raise self.error(f"expected {_many(number, 'number')} for {what}, found {done} "
                                 f"and then {self.found(self.pos)}", self.pos)
            self.signed_number("a number after the sign")
        if self.kinds[self.pos] in _SIGNED:
            raise self.error(f"expected exactly {_many(number, 'number')} for {what}, found one "
                             f"more: {self.found(self.pos)}", self.pos)

    def describe(self, kind: str) -> str:
        """What may stand for a ``kind``: a declared name, an index or ``*``."""
        last = self.count(kind) - 1
        names = f"a name from '{_PLURAL[kind]}:', " if self.lookup[kind] else ""
        article = "an" if kind[0] in "aeiou" else "a"
        return f"{article} {kind} ({names}an index from 0 to {last}, or '*')"

    def reference(self, kind: str, wildcard: bool = True) -> range | tuple[int, ...]:
        """A state, action or observation: an index, a declared name or (if allowed) ``*``."""
        token, text = self.kinds[self.pos], self.texts[self.pos]
        number = self.count(kind)
        if token == "*" and wildcard:
            self.pos += 1
            return range(number)
        if token == "int":
            index = bounded_int(text, number)
            if index < number:
                self.pos += 1
                return (index,)
            raise self.error(f"expected {self.describe(kind)}, found {quote(text)} "
                             "(out of range)", self.pos)
        if token == "name":
            index = self.lookup[kind].get(text)
            if index is not None:
                self.pos += 1
                return (index,)
            why = f"not a declared {kind}" if self.lookup[kind] else \
                f"this file numbers its {_PLURAL[kind]}"
            raise self.error(f"expected {self.describe(kind)}, found {quote(text)} ({why})",
                             self.pos)
        if token == "*":
            raise self.fail(f"a {kind} name or index", after=" ('*' is not allowed in a start "
                            "list)")
        raise self.error(f"expected {self.describe(kind)}, found {self.found_name(self.pos)}",
                         self.pos)

    def label(self, kind: str, indices: range | tuple[int, ...]) -> str:
        """A reference as the file wrote it, for messages (``*`` for a wildcard)."""
        return "*" if isinstance(indices, range) else self.names[kind][indices[0]]

    # ---- start -------------------------------------------------------------------------

    def start(self) -> None:
        """The optional start belief (uniform over all states when absent)."""
        states = self.count("state")
        if not self.at("start"):
            self.belief = [1.0 / states] * states
            return
        start = self.pos
        self.pos += 1
        if self.kinds[self.pos] in ("include", "exclude"):
            self.start_list(start)
            return
        self.expect(":", "or 'include:' or 'exclude:' after 'start'")
        kind = self.kinds[self.pos]
        mdp = "observation" not in self.names
        if kind == "uniform":
            self.pos += 1
            self.belief = [1.0 / states] * states
        elif kind == "name":
            (state,) = self.reference("state")
            self.belief = [0.0] * states
            self.belief[state] = 1.0
            if self.at("name"):
                first = self.names["state"][state]
                raise self.fail(f"'T', 'O', 'R' or the end of the file after 'start: {first}'",
                                after=" (for several start states write 'start include: "
                                f"{first} {self.texts[self.pos]} ...')")
        elif mdp and kind == "int" and self.kinds[self.pos + 1] not in _SIGNED:
            (state,) = self.reference("state")
            self.belief = [0.0] * states
            self.belief[state] = 1.0
        elif kind in _SIGNED:
            if not mdp and states > 1 and kind == "int" and self.kinds[self.pos + 1] not in \
                    _SIGNED:
                raise self.error(f"expected {states} probabilities for the start belief, found 1 "
                                 f"and then {self.found(self.pos + 1)} (for a single start "
                                 f"state write 'start include: {self.texts[self.pos]}')",
                                 self.pos + 1)
            self.belief = self.probabilities(states, "the start belief")[0]
            total = sum(self.belief)
            if abs(total - 1.0) > TOLERANCE:
                raise self.error(f"expected the start belief to sum to 1 (within {TOLERANCE:g}), "
                                 f"found {_number(total)}", start)
        else:
            hint = " ('reset' is allowed only in a T row)" if kind == "reset" else ""
            raise self.fail(f"{states} probabilities, 'uniform' or a state name after 'start:'",
                            after=hint)

    def start_list(self, start: int) -> None:
        """``start include: <states>`` or ``start exclude: <states>``."""
        mode = self.kinds[self.pos]
        self.pos += 1
        self.expect(":", f"after 'start {mode}'")
        states = self.count("state")
        listed = [False] * states
        if self.kinds[self.pos] not in _REFERENCE:
            raise self.fail(f"one or more state names or indices after 'start {mode}:'")
        while self.kinds[self.pos] in _REFERENCE:
            (state,) = self.reference("state", wildcard=False)
            listed[state] = True
        chosen = [flag == (mode == "include") for flag in listed]
        if not any(chosen):
            raise self.error(f"expected at least one state left by 'start exclude:', found all "
                             f"{states} excluded", start)
        share = 1.0 / sum(chosen)
        self.belief = [share if flag else 0.0 for flag in chosen]

    # ---- T, O and R entries ------------------------------------------------------------

    def entry(self) -> None:
        """One T, O or R entry."""
        kind = self.kinds[self.pos]
        if kind not in ("T", "O", "R"):
            after = f" after the entry '{self.single}'" if self.single else ""
            hint = ""
            if kind in PREAMBLE or kind == "start":
                hint = _ORDER_HINT
            elif self.single and kind in _SIGNED:
                hint = " (a single entry takes one number)"
            raise self.fail(f"'T', 'O', 'R' or the end of the file{after}", after=hint)
        self.single = None
        if kind == "O" and "observation" not in self.names:
            raise self.fail("'T', 'R' or the end of the file",
                            after=" (an MDP: the preamble declares no observations)")
        self.pos += 1
        self.expect(":", f"after '{kind}'")
        {"T": self.transition, "O": self.observation, "R": self.reward}[kind]()

    def transition(self) -> None:
        """``T: a : s : s' p``, ``T: a : s <row>`` or ``T: a <matrix>``."""
        actions = self.reference("action")
        parts = ["T: " + self.label("action", actions)]
        if not self.at(":"):
            self.transition_matrix(actions, parts[0])
            return
        self.pos += 1
        sources = self.reference("state")
        parts.append(self.label("state", sources))
        if not self.at(":"):
            self.transition_row(actions, sources, " : ".join(parts))
            return
        self.pos += 1
        targets = self.reference("state")
        parts.append(self.label("state", targets))
        self.single = " : ".join(parts)
        where = self.pos
        value = self.probability(f"a probability after '{self.single}'")
        for a in actions:
            rows, at = self.trans[a], self.trans_at[a]
            for s in sources:
                row = rows[s]
                for t in targets:
                    if value:
                        row[t] = value
                    else:
                        row.pop(t, None)
                at[s] = where

    def transition_row(self, actions: range | tuple[int, ...], sources: range | tuple[int, ...],
                       what: str) -> None:
        """``T: a : s`` followed by ``uniform``, ``reset`` or |S| probabilities."""
        states = self.count("state")
        kind, where = self.kinds[self.pos], self.pos
        if kind == "uniform":
            self.pos += 1
            row = dict.fromkeys(range(states), 1.0 / states)
        elif kind == "reset":
            self.pos += 1
            row = {t: p for t, p in enumerate(self.belief) if p}
        elif kind in _SIGNED:
            values, places = self.probabilities(states, what)
            row = {t: p for t, p in enumerate(values) if p}
            where = places[-1]
        else:
            hint = " ('identity' is allowed only for a whole matrix)" if kind == "identity" else ""
            raise self.fail(f"':', 'uniform', 'reset' or {states} probabilities after '{what}'",
                            after=hint)
        for a in actions:
            for s in sources:
                self.trans[a][s] = dict(row)
                self.trans_at[a][s] = where

    def transition_matrix(self, actions: range | tuple[int, ...], what: str) -> None:
        """``T: a`` followed by ``uniform``, ``identity`` or |S|x|S| probabilities."""
        states = self.count("state")
        kind = self.kinds[self.pos]
        if kind in ("uniform", "identity"):
            self.pos += 1
            uniform = dict.fromkeys(range(states), 1.0 / states)
            rows = [uniform if kind == "uniform" else {s: 1.0} for s in range(states)]
            places = [self.pos - 1] * states
        elif kind in _SIGNED:
            values, where = self.probabilities(states * states, f"{what} ({states} rows of "
                                               f"{states})")
            rows = [{t: p for t, p in enumerate(values[s * states:(s + 1) * states]) if p}
                    for s in range(states)]
            places = where[states - 1::states]
        else:
            hint = " ('reset' is allowed only in a row 'T: action : state reset')" \
                if kind == "reset" else ""
            raise self.fail(f"':', 'uniform', 'identity' or {states * states} probabilities "
                            f"after '{what}'", after=hint)
        for a in actions:
            for s in range(states):
                self.trans[a][s] = dict(rows[s])
                self.trans_at[a][s] = places[s]

    def observation(self) -> None:
        """``O: a : s' : z p``, ``O: a : s' <row>`` or ``O: a <matrix>``."""
        actions = self.reference("action")
        parts = ["O: " + self.label("action", actions)]
        if not self.at(":"):
            self.observation_rows(actions, range(self.count("state")), parts[0], True)
            return
        self.pos += 1
        targets = self.reference("state")
        parts.append(self.label("state", targets))
        if not self.at(":"):
            self.observation_rows(actions, targets, " : ".join(parts), False)
            return
        self.pos += 1
        seen = self.reference("observation")
        parts.append(self.label("observation", seen))
        self.single = " : ".join(parts)
        where = self.pos
        value = self.probability(f"a probability after '{self.single}'")
        for a in actions:
            rows, at = self.obs[a], self.obs_at[a]
            for t in targets:
                row = rows[t]
                for z in seen:
                    if value:
                        row[z] = value
                    else:
                        row.pop(z, None)
                at[t] = where

    def observation_rows(self, actions: range | tuple[int, ...],
                         targets: range | tuple[int, ...], what: str, matrix: bool) -> None:
        """``uniform`` or the probabilities of a row (``O: a : s'``) or matrix (``O: a``)."""
        observations = self.count("observation")
        kind = self.kinds[self.pos]
        if kind == "uniform":
            self.pos += 1
            rows = [dict.fromkeys(range(observations), 1.0 / observations)] * len(targets)
            places = [self.pos - 1] * len(targets)
        elif kind in _SIGNED:
            number = observations * len(targets)
            shape = f" ({len(targets)} rows of {observations})" if matrix else ""
            values, where = self.probabilities(number, what + shape)
            rows = [{z: p for z, p in enumerate(values[i:i + observations]) if p}
                    for i in range(0, number, observations)]
            places = where[observations - 1::observations]
        else:
            hint = ""
            if kind == "reset":
                hint = " ('reset' is allowed only in a T row)"
            elif kind == "identity":
                hint = " ('identity' is allowed only for T)"
            size = observations * len(targets)
            raise self.fail(f"':', 'uniform' or {size} probabilities after '{what}'", after=hint)
        for a in actions:
            for i, t in enumerate(targets):
                self.obs[a][t] = dict(rows[i])
                self.obs_at[a][t] = places[i]

    def reward(self) -> None:
        """An R entry: its references and the number of its values are checked, then dropped."""
        mdp = "observation" not in self.names
        states = self.count("state")
        observations = 1 if mdp else self.count("observation")
        actions = self.reference("action")
        what = "R: " + self.label("action", actions)
        if not self.at(":"):
            if not mdp:
                raise self.fail(f"':' after '{what}'",
                                after=" (a reward matrix for a whole action is for MDPs only)")
            self.numbers(states * states, f"{what} ({states} rows of {states})")
            return
        self.pos += 1
        what += " : " + self.label("state", self.reference("state"))
        if not self.at(":"):
            shape = "" if mdp else f" ({states} rows of {observations})"
            self.numbers(states * observations, what + shape)
            return
        self.pos += 1
        what += " : " + self.label("state", self.reference("state"))
        if not self.at(":"):
            self.numbers(observations, what)
            return
        if mdp:
            raise self.fail(f"a reward after '{what}'", after=" (an MDP has no observations)")
        self.pos += 1
        what += " : " + self.label("observation", self.reference("observation"))
        self.single = what
        self.signed_number(f"a reward after '{what}'")

    # ---- checks and the model ----------------------------------------------------------

    def check_rows(self) -> None:
        """Every T row, then every O row, must sum to 1 within :data:`TOLERANCE`."""
        tables = [("T", self.trans, self.trans_at)]
        if "observation" in self.names:
            tables.append(("O", self.obs, self.obs_at))
        for letter, table, places in tables:
            for a, rows in enumerate(table):
                for s, row in enumerate(rows):
                    total = sum(row.values())
                    if abs(total - 1.0) <= TOLERANCE:
                        continue
                    what = f"{letter}: {self.names['action'][a]} : {self.names['state'][s]}"
                    where = places[a][s]
                    if where < 0:
                        raise self.error(f"expected the probabilities of {what} to sum to 1 "
                                         f"(within {TOLERANCE:g}), found 0 (no {letter} entry "
                                         "sets this row)", len(self.kinds) - 1)
                    raise self.error(f"expected the probabilities of {what} to sum to 1 (within "
                                     f"{TOLERANCE:g}), found {_number(total)} (last set here)",
                                     where)

    def name(self) -> str:
        """The model name: the file stem."""
        return PurePath(self.file).stem

    def build_mdp(self) -> ExplicitModel:
        """The MDP: the file's states, each observed exactly (see the module docstring)."""
        states = list(self.names["state"])
        actions = len(self.names["action"])
        transitions = [tuple(tuple(sorted(self.trans[a][s].items())) for a in range(actions))
                       for s in range(len(states))]
        support = [s for s, p in enumerate(self.belief) if p]
        valuations: list[tuple[int, ...]] = [(s,) for s in range(len(states))]
        labels = {name: frozenset((s,)) for s, name in enumerate(states)}
        if len(support) == 1:
            initial = support[0]
        else:
            initial = len(states)
            states.append(_fresh(_FRESH_INITIAL, set(states)))
            start = tuple((s, p) for s, p in enumerate(self.belief) if p)
            transitions.append((start,) * actions)
            valuations.append((-1,))
        return ExplicitModel(name=self.name(), states=tuple(states),
                             actions=self.names["action"], observations=tuple(states),
                             observation=tuple(range(len(states))), initial=initial,
                             transitions=tuple(transitions), labels=labels,
                             variables=("state",), valuations=tuple(valuations))

    def product_step(self, a: int, source: dict[int, float]) -> list[tuple[int, float]]:
        """The distribution over keys s' * |Z| + z' after action ``a`` from belief ``source``."""
        observations = self.count("observation")
        landing: dict[int, float] = {}
        for s, weight in source.items():
            for t, p in self.trans[a][s].items():
                landing[t] = landing.get(t, 0.0) + weight * p
        out = []
        for t in sorted(landing):
            p = landing[t]
            row = self.obs[a][t]
            for z in sorted(row):
                q = p * row[z]
                if q > 0.0:
                    out.append((t * observations + z, q))
        return out

    def build_product(self) -> ExplicitModel:
        """The reachable part of the product with the observations (see the module docstring)."""
        state_names = self.names["state"]
        observation_names = self.names["observation"]
        observations = len(observation_names)
        actions = range(len(self.names["action"]))
        start = {s: p for s, p in enumerate(self.belief) if p}
        keys = [-1]
        index: dict[int, int] = {}
        steps: dict[int, list[list[tuple[int, float]]]] = {}
        transitions = []
        for key in keys:
            source = key // observations
            step = steps.get(source)
            if step is None:
                belief = start if key < 0 else {source: 1.0}
                step = [self.product_step(a, belief) for a in actions]
                if key >= 0:
                    steps[source] = step
            row = []
            for dist in step:
                out = []
                for target, p in dist:
                    j = index.get(target)
                    if j is None:
                        j = index[target] = len(keys)
                        keys.append(target)
                    out.append((j, p))
                out.sort()
                row.append(tuple(out))
            transitions.append(tuple(row))
        initial_name = _fresh(_FRESH_INITIAL, set(observation_names))
        names = ["init"]
        observation = [observations]
        valuations: list[tuple[int, ...]] = [(-1, -1)]
        members: list[list[int]] = [[] for _ in state_names]
        for i, key in enumerate(keys[1:], start=1):
            s, z = divmod(key, observations)
            names.append(f"{state_names[s]}|{observation_names[z]}")
            observation.append(z)
            valuations.append((s, z))
            members[s].append(i)
        labels = {name: frozenset(members[s]) for s, name in enumerate(state_names)}
        return ExplicitModel(name=self.name(), states=tuple(names), actions=self.names["action"],
                             observations=(*observation_names, initial_name),
                             observation=tuple(observation), initial=0,
                             transitions=tuple(transitions), labels=labels,
                             variables=("state", "obs"), valuations=tuple(valuations))
