"""Checking several properties in one run, as PRISM and Storm do: ``--props FILE`` without
``--property``, ``--prop`` given more than once, or a properties file named after the model
(or with ``--prop FILE``, as Storm allows).

:func:`properties_to_check` reads the options (first folding the positional properties file
into ``--props``) and returns one set of options per property when there are several, in
file order; :func:`check_each` runs the single-property ``check`` on each of them and prints a
table (``--json``: a JSON list, one result object per property, each with its ``index``,
``name`` and ``property``; an error has ``error`` and ``status`` instead of the result).  The
exit status is that of the worst answer: an error (2), then a stopped run (3), then NO (1).
Each property is a run of its own (the model is read again); warnings are printed once.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from almostsure.frontend.errors import InputError
from almostsure.frontend.outputs import OUTPUT_OPTIONS as _OUTPUTS

# Exit statuses from the best to the worst answer.
_SEVERITY = (0, 5, 1, 3, 2)


def _is_file(text: str) -> bool:
    """Does ``text`` name a regular file (a property text, however long, is not one)?"""
    try:
        return Path(text).is_file()
    except (OSError, ValueError):           # too long for a file name, or a NUL byte
        return False


def properties_to_check(args: argparse.Namespace) -> list[argparse.Namespace] | None:
    """The options of each property to check, or None when there is one (or none) and the
    single-property run applies.  A properties file given after the model, or as the one
    ``--prop`` (Storm's ``--prop FILE``), becomes ``--props``."""
    from almostsure.frontend.props import read_properties
    from .loading import printed_warnings
    positional = getattr(args, "props_file", None)
    if args.prop is not None and len(args.prop) == 1 and _is_file(args.prop[0]):
        positional, args.prop = positional or args.prop[0], None
    if positional is not None:
        if args.props is not None and args.props != positional:
            raise InputError(f"two properties files: {positional} and --props {args.props}",
                             args.file)
        args.props, args.props_file = positional, None
    printed_warnings(args)  # one set of printed warnings, shared by the copies below
    if args.prop is not None and len(args.prop) > 1 and args.props is None:
        runs = [_with(args, prop=[text], prop_index=i) for i, text in enumerate(args.prop)]
    elif args.props is not None and args.prop is None and args.property is None:
        count = len(read_properties(args.props))
        if count < 2:
            return None
        runs = [_with(args, property=str(index)) for index in range(1, count + 1)]
    else:
        return None
    given = [f"--{option}" for option in _OUTPUTS if getattr(args, option)]
    if given:
        raise InputError(f"{', '.join(given)} with {len(runs)} properties: choose one with "
                         "--property NAME_OR_INDEX (or give one --prop)", args.file)
    return runs


def check_each(runs: list[argparse.Namespace], check: Callable[[argparse.Namespace], int],
               as_json: bool, errors: tuple[type[Exception], ...] = (InputError,)) -> int:
    """Run ``check`` (the single-property command, returning its exit status) on each set of
    options, print the table or the JSON list, and return the worst exit status; ``errors``
    are the exceptions that end one property with status 2 (the others go on), except an
    error in the model file, which ends the run."""
    rows = [_run(options, check, errors) for options in runs]
    if as_json:
        print(json.dumps(rows, indent=1))
    else:
        print(_table(rows))
    return max((row["status"] for row in rows), key=_SEVERITY.index)


def _with(args: argparse.Namespace, **changes: Any) -> argparse.Namespace:
    """A copy of the options with ``changes`` and the machine-readable output on."""
    return argparse.Namespace(**dict(vars(args), json=True, quiet=True, **changes))


def _run(options: argparse.Namespace, check: Callable[[argparse.Namespace], int],
         errors: tuple[type[Exception], ...]) -> dict[str, Any]:
    """One property: its index, name and text, then the ``--json`` result object (or the
    error that stopped it), and the exit status."""
    prop = _property_of(options)
    row: dict[str, Any] = {"index": prop[0], "name": prop[1], "property": prop[2]}
    out = io.StringIO()
    start = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out):
            status = check(options)
    except errors as err:
        if getattr(err, "file", None) == options.file:
            raise  # the model's own error: the same for every property
        return dict(row, error=str(err), status=2, time_s=round(time.perf_counter() - start, 6))
    text = out.getvalue()
    row.update(json.loads(text) if text.strip() else
               {"error": "no result (see the message above)",
                "time_s": round(time.perf_counter() - start, 6)})
    return dict(row, status=status)


def _property_of(options: argparse.Namespace) -> tuple[int, str | None, str]:
    """(1-based index, name, text) of the property ``options`` select."""
    from almostsure.frontend.props import read_properties
    if options.property is None:
        return options.prop_index + 1, None, options.prop[0]
    props = read_properties(options.props)
    prop = props[int(options.property) - 1]
    text = prop.text.split(":", 1)[1] if prop.name is not None else prop.text
    return int(options.property), prop.name, " ".join(text.split())


def _shortened(text: str, width: int = 60) -> str:
    """``text`` cut to ``width`` characters (ending in ``...``) for the table."""
    return text if len(text) <= width else text[:width - 3] + "..."


def _table(rows: list[dict[str, Any]]) -> str:
    """The text table: one line per property."""
    header = ("#", "name", "property", "verdict", "states", "product", "time")
    lines = [header]
    for row in rows:
        if "error" in row:
            verdict, states, product = "error", "-", "-"
        else:
            verdict = "YES" if row["verdict"] else "NO"
            states, product = str(row["states"]), str(row["product_states"])
        lines.append((str(row["index"]), row["name"] or "-", _shortened(row["property"]),
                      verdict, states, product, f"{row['time_s']:.3f}s"))
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    text = ["  ".join(cell.ljust(width) for cell, width in zip(line, widths)).rstrip()
            for line in lines]
    errors = [f"{row['index']}: {row['error']}" for row in rows if "error" in row]
    return "\n".join(text + (["errors:"] + errors if errors else []))
