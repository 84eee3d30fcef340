"""Exit statuses of the ``almostsure`` command, and the one line that explains each failure.

0 winning (``verify``: accepted), 1 not winning (rejected), 2 bad input or usage, 3 stopped
by a limit (or out of memory), 4 internal error, 5 a controller found (YES) whose independent
check a limit stopped, 130 interrupted (Ctrl-C), 143 terminated
(SIGTERM).  An internal error is one line naming the exception and the file its report was
saved to (the command line, the versions and the traceback, ready for a bug report); with
``--debug`` (:func:`add_debug_argument`) the traceback is also printed on standard error.
Standard output and standard error never fail on a character they cannot encode (it is
written as an escape), and a full standard output (an ``OSError`` without a file name:
reading and writing files give :class:`InputError`) is a one-line error.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Callable

from .errors import InputError, printable
from .limits import LimitReached

EXIT_WINNING, EXIT_NOT_WINNING, EXIT_ERROR, EXIT_LIMIT, EXIT_INTERNAL = 0, 1, 2, 3, 4
EXIT_UNCHECKED = 5
"""``check``: a controller was found (YES), but a limit stopped its independent check."""
EXIT_INTERRUPTED, EXIT_TERMINATED = 128 + signal.SIGINT, 128 + signal.SIGTERM


def add_debug_argument(parser: argparse.ArgumentParser) -> None:
    """``--debug``: the traceback of an internal error on standard error, after its line."""
    parser.add_argument("--debug", action="store_true",
                        help="on an internal error (exit status 4), also print the traceback "
                             "on stderr (it is always saved to the file the error names)")


class Terminated(BaseException):
    """SIGTERM, raised in the main thread like KeyboardInterrupt (so clean-ups run)."""


def entry(load_main: Callable[[], Callable[[], int]]) -> int:
    """The ``almostsure`` command (the console script): ``load_main()`` imports the command
    line and gives its ``main``; Ctrl-C and SIGTERM while it starts up give the same one line
    and status as later, instead of a traceback or a silent death."""
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        main = load_main()
    except KeyboardInterrupt:
        return _report("stopped", "interrupted", EXIT_INTERRUPTED)
    except Terminated:
        return _report("stopped", "terminated (SIGTERM)", EXIT_TERMINATED)
    finally:
        signal.signal(signal.SIGTERM, previous)
    return main()


def run_command(command: Callable[[argparse.Namespace], int], args: argparse.Namespace,
                user_errors: tuple[type[Exception], ...] = (InputError,)) -> int:
    """``command(args)``'s status, or the status and one stderr line of what stopped it."""
    for stream in (sys.stdout, sys.stderr):
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        status = command(args)
        sys.stdout.flush()
        return status
    except user_errors as err:
        return _report("error", err, EXIT_ERROR)
    except LimitReached as err:             # --max-states while verify or simulate load the model
        return _report("stopped", err, EXIT_LIMIT)
    except MemoryError:
        return _report("stopped", "out of memory", EXIT_LIMIT)
    except KeyboardInterrupt:
        return _report("stopped", "interrupted", EXIT_INTERRUPTED)
    except Terminated:
        return _report("stopped", "terminated (SIGTERM)", EXIT_TERMINATED)
    except BrokenPipeError:                 # output piped into a command that stopped reading
        _silence_stdout()
        return EXIT_ERROR
    except OSError as err:                  # files are InputErrors: this is standard output
        if err.filename is not None:
            return _internal(err, getattr(args, "debug", False))
        _silence_stdout()
        return _report("error", f"cannot write the standard output: {err.strerror}",
                       EXIT_ERROR)
    except Exception as err:                # noqa: BLE001 - every other failure is a bug
        return _internal(err, getattr(args, "debug", False))
    finally:
        signal.signal(signal.SIGTERM, previous)


def _terminate(signum: int, frame: object) -> None:
    raise Terminated


def _report(kind: str, what: object, status: int) -> int:
    print(f"almostsure: {kind}: {what}", file=sys.stderr)
    return status


def _internal(err: BaseException, debug: bool = False) -> int:
    """One line naming the exception and the file its report was saved to (and, with
    ``debug``, the traceback after it)."""
    import tempfile                         # here, as in _bug_report: a shorter start-up
    import traceback
    trace = "".join(traceback.format_exception(err))
    text = _bug_report(trace)
    try:
        fd, path = tempfile.mkstemp(prefix="almostsure-traceback-", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8", errors="backslashreplace") as out:
            out.write(text)
        where = f"traceback saved to {path}"
    except OSError as save_error:
        where = f"traceback not saved ({save_error.strerror})"
    try:
        message = printable(str(err))[:200]
    except Exception:                       # noqa: BLE001 - str() of a broken exception
        message = "?"
    status = _report("internal error", f"{type(err).__name__}: {message}; {where}",
                     EXIT_INTERNAL)
    if debug:
        sys.stderr.write(trace)
    return status


def _bug_report(trace: str) -> str:
    """What a bug report needs: the command line, the working folder, the versions and the
    traceback."""
    import importlib.metadata               # here: it costs the start-up 40 ms
    import platform
    try:
        version = importlib.metadata.version("almostsure")
    except importlib.metadata.PackageNotFoundError:
        version = "unknown (not installed)"
    command = " ".join(os.fsdecode(a) if isinstance(a, bytes) else a for a in sys.argv)
    try:
        folder = os.getcwd()
    except OSError as err:                  # the working folder was removed
        folder = f"unknown ({err.strerror})"
    return (f"command: {command}\nworking folder: {folder}\nalmostsure {version}, Python "
            f"{platform.python_version()}, {platform.platform()}\n\n{trace}")


def _silence_stdout() -> None:
    """Send what is left of standard output to /dev/null, so that the interpreter's own flush
    at exit does not fail a second time."""
    try:
        fd = sys.stdout.fileno()
    except (OSError, ValueError):
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)
