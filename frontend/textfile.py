"""Reading user text files, with the project's errors: one function for every reader.

Files are read in chunks of 1 MB, so that ``--timeout`` and ``--max-memory`` stop the read
of a FIFO or of ``/dev/zero``, and no file may exceed :data:`MAX_INPUT_BYTES`; ``-`` is the
standard input.  Line endings may be LF, CRLF or CR (old Mac files): the readers see LF.
"""

from __future__ import annotations

import codecs
import os
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager

from .errors import InputError, line_column

STDIN = "-"
CHUNK_BYTES = 2**20
MAX_INPUT_BYTES = 64 * 2**20
"""The largest input file (64 MB; the largest model of the suites is under 5 MB)."""


BETWEEN_CHUNKS: list[Callable[[], None]] = []
"""Checks run after every chunk read (and by ``frontend.limits.check_states`` in the
builders): :class:`frontend.limits.Limits` puts its memory check here, so that a read stops
at ``--max-memory`` without waiting for the watchdog (which a busy machine may run too late
while chunks of ``/dev/zero`` arrive)."""

_STDIN_TEXT: list[str] = []
"""Standard input, once read: a later read of ``-`` in the same process (the properties file
of a run that checks each property) gets the same text."""


def read_text(path: str | os.PathLike) -> str:
    """The text of ``path`` (``-``: standard input, read once per process) as UTF-8 (an
    optional byte-order mark is skipped), with every line ending made LF.

    A file that cannot be read, is too large, or holds an undecodable byte (located at its
    line and column, in characters) is an :class:`InputError`.
    """
    if str(path) in _GIVEN:
        return _GIVEN[str(path)]
    if str(path) == STDIN:
        if not _STDIN_TEXT:
            _STDIN_TEXT.append(_read(path))
        return _STDIN_TEXT[0]
    return _read(path)


def _read(path: str | os.PathLike) -> str:
    file = str(path)
    decoder = codecs.getincrementaldecoder("utf-8-sig")()
    chunks: list[bytes] = []
    parts: list[str] = []
    size = 0
    try:
        with (open(sys.stdin.fileno(), "rb", closefd=False) if file == STDIN
              else open(path, "rb")) as stream:
            while chunk := stream.read(CHUNK_BYTES):
                size += len(chunk)
                if size > MAX_INPUT_BYTES:
                    raise InputError(f"the file is larger than {MAX_INPUT_BYTES // 2**20} MB, "
                                     "expected a smaller input file", file)
                chunks.append(chunk)
                parts.append(_decoded(decoder, chunk, chunks, file))
                for check in BETWEEN_CHUNKS:
                    check()
            parts.append(_decoded(decoder, b"", chunks, file, final=True))
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror}", file) from None
    text = "".join(parts)
    return text.replace("\r\n", "\n").replace("\r", "\n") if "\r" in text else text


def _decoded(decoder: codecs.IncrementalDecoder, chunk: bytes, chunks: list[bytes], file: str,
             final: bool = False) -> str:
    """The next piece of text; an undecodable byte is located in the whole of ``chunks``."""
    try:
        return decoder.decode(chunk, final)
    except UnicodeDecodeError as err:
        failure = err
    data = b"".join(chunks)
    try:
        data.decode("utf-8-sig")             # the same first error, at its offset in the file
    except UnicodeDecodeError as err:
        failure = err
    line_start = data.rfind(b"\n", 0, failure.start) + 1
    line = data.count(b"\n", 0, failure.start) + 1
    column = len(data[line_start:failure.start].decode("utf-8", errors="replace")) + 1
    raise InputError(f"invalid UTF-8 byte 0x{data[failure.start]:02x}, expected a UTF-8 text "
                     f"file", file, line, column)


MAX_NESTING = 10_000
"""The deepest nesting of brackets the expression parsers accept (they take quadratic time
in it: 10^5 levels cost over 20 s)."""


def check_nesting(text: str, file: str) -> None:
    """An :class:`InputError` at the first ``(`` or ``[`` nested deeper than MAX_NESTING."""
    depth = 0
    for offset, char in enumerate(text):
        if char in "([":
            depth += 1
            if depth > MAX_NESTING:
                line, column = line_column(text, offset)
                raise InputError(f"brackets nested more than {MAX_NESTING} deep, expected a "
                                 "flatter expression", file, line, column)
        elif char in ")]" and depth:
            depth -= 1


def bounded_int(digits: str, limit: int) -> int:
    """The value of ``digits`` (ASCII digits), or ``limit + 1`` when it exceeds ``limit``: a
    huge literal is never converted (Python refuses more than 4300 digits)."""
    significant = digits.lstrip("0")
    return int(significant or "0") if len(significant) <= len(str(limit)) else limit + 1


def ascii_digits(text: str) -> bool:
    """Only ASCII digits (``str.isdigit`` also accepts superscripts such as ``²``)."""
    return text.isascii() and text.isdigit()


def listing(names: Sequence[str], limit: int = 10) -> str:
    """``names`` for a message, comma-separated; past ``limit`` of them, ``...``."""
    return ", ".join(names[:limit]) + (", ..." if len(names) > limit else "")


def quote(text: str, limit: int = 40) -> str:
    """``text`` in single quotes for a message, shortened to ``limit`` characters."""
    if len(text) > limit:
        text = text[:limit - 3] + "..."
    return f"'{text}'"


_GIVEN: dict[str, str] = {}
"""Texts given by name instead of files (:func:`given_texts`)."""


@contextmanager
def given_texts(texts: Mapping[str, str]) -> Iterator[None]:
    """Within the block, :func:`read_text` of a name in ``texts`` gives its text (line
    endings made LF) instead of reading a file: the library API's models given as strings,
    read by the same readers with the same messages (which cite the name)."""
    saved = dict(_GIVEN)
    _GIVEN.update({name: text.replace("\r\n", "\n").replace("\r", "\n")
                   for name, text in texts.items()})
    try:
        yield
    finally:
        _GIVEN.clear()
        _GIVEN.update(saved)
