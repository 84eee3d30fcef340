"""Values of a model's undefined constants given on the command line (``--const N=4,p=0.5``),
for both engines' PRISM builders."""

from __future__ import annotations

import re

from .errors import InputError

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_CONST_FILE = "--const"


def parse_constants(text: str) -> dict[str, str]:
    """Parse ``N=4,M=2,p=0.5`` into ``{"N": "4", "M": "2", "p": "0.5"}`` (values unchecked).

    Errors are :class:`InputError` in file ``--const`` at line 1 and the column of the item.
    """
    result: dict[str, str] = {}
    if not text.strip():
        return result
    offset = 0
    for item in text.split(","):
        column = offset + len(item) - len(item.lstrip()) + 1
        offset += len(item) + 1
        stripped = item.strip()
        if "=" not in stripped:
            shown = f"'{stripped}'" if stripped else "nothing"
            raise InputError(f"expected NAME=VALUE, found {shown}", _CONST_FILE, 1, column)
        name, value = (part.strip() for part in stripped.split("=", 1))
        if not _IDENT.fullmatch(name):
            raise InputError(f"invalid constant name '{name}', expected an identifier",
                             _CONST_FILE, 1, column)
        if not value:
            raise InputError(f"missing value for constant '{name}'", _CONST_FILE, 1, column)
        if name in result:
            raise InputError(f"constant '{name}' is given twice", _CONST_FILE, 1, column)
        result[name] = value
    return result
