"""Reading user text files, with the project's errors: one function for every reader."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from .errors import InputError


def read_text(path: str | os.PathLike) -> str:
    """The text of ``path`` as UTF-8 (an optional byte-order mark is skipped).

    A file that cannot be read, or an undecodable byte (located at its line and column, in
    characters), is an :class:`InputError`.
    """
    file = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror}", file) from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line_start = data.rfind(b"\n", 0, err.start) + 1
        line = data.count(b"\n", 0, err.start) + 1
        column = len(data[line_start:err.start].decode("utf-8", errors="replace")) + 1
        raise InputError(f"invalid UTF-8 byte 0x{data[err.start]:02x}, expected a UTF-8 text "
                         f"file", file, line, column) from None


def listing(names: Sequence[str], limit: int = 10) -> str:
    """``names`` for a message, comma-separated; past ``limit`` of them, ``...``."""
    return ", ".join(names[:limit]) + (", ..." if len(names) > limit else "")


def quote(text: str, limit: int = 40) -> str:
    """``text`` in single quotes for a message, shortened to ``limit`` characters."""
    if len(text) > limit:
        text = text[:limit - 3] + "..."
    return f"'{text}'"
