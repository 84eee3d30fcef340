"""The project's error type for user mistakes: always a file, a line, a column and a reason."""

from __future__ import annotations

import re
import sys
from typing import Iterable

_CONTROL = re.compile(r"[\x00-\x1f\x7f]")
_MAX_WORD = 200
_LONG_WORD = re.compile(r"\S{%d,}" % (_MAX_WORD + 1))


class InputError(Exception):
    """A mistake in user input, reported as ``file:line:column: message``.

    ``line`` and ``column`` are 1-based; either may be ``None`` when the mistake has no
    single location (for example a model with no initial state).  The message is made
    :func:`printable`, so that it stays one short line whatever the input holds.
    """

    def __init__(self, message: str, file: str = "<input>", line: int | None = None,
                 column: int | None = None) -> None:
        message = printable(message)
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.column = column

    def __str__(self) -> str:
        where = self.file
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        return f"{where}: {self.message}"


def print_warnings(warnings: Iterable[str], printed: set[str]) -> None:
    """Print each warning on stderr (``almostsure: warning: ...``) unless it is in ``printed``,
    the warnings of this run printed so far (a model built twice warns once)."""
    for warning in warnings:
        if warning not in printed:
            printed.add(warning)
            print(f"almostsure: warning: {printable(warning)}", file=sys.stderr)


def line_column(text: str, offset: int) -> tuple[int, int]:
    """1-based (line, column) of character ``offset`` in ``text``."""
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return line, column


def printable(message: str) -> str:
    """``message`` with control characters escaped (``\\x00``) and every run of more than
    200 non-blank characters (a huge name from a hostile file) cut short with ``...``."""
    message = _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", message)
    return _LONG_WORD.sub(lambda m: m.group()[:_MAX_WORD - 3] + "...", message)
