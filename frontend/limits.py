"""``--timeout``, ``--max-memory`` and ``--max-nodes``: stop a run cleanly, from Python code,
with a message.

The time limit is a SIGALRM timer.  The memory and node limits are a watchdog thread that
polls the resident set size and the live BDD nodes every 5 ms (reading /dev/zero grows the
process by about 15 MB in 20 ms) and signals the main thread (SIGUSR1, SIGUSR2) when one
exceeds its limit; raising there, rather than letting an allocation fail under RLIMIT_AS,
leaves enough memory to unwind and report.  Input files also check the memory limit after
every chunk they read (``textfile.BETWEEN_CHUNKS``), and the explicit builders every 256 new
states (:func:`check_states`), which does not depend on the watchdog being scheduled in time.  Either way :class:`LimitReached` is raised in the main thread.
``--max-states`` is checked by the explicit builders themselves (:func:`check_states`).
:func:`add_limit_arguments` and :func:`positive_integer` read the limits' values: positive,
finite, ASCII digits only.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import signal
import threading
from collections.abc import Callable
from types import TracebackType
from typing import Any

from . import textfile
from .textfile import quote

POLL_SECONDS = 0.005
MAX_SECONDS = 10**9
"""The largest ``--timeout`` (about 31 years; larger values overflow the system's timer)."""
MAX_DIGITS = 18
_INTEGER = re.compile(r"[0-9]{1,%d}" % MAX_DIGITS)
_SECONDS = re.compile(r"([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]{1,3})?")


class LimitReached(Exception):
    """A time or memory limit stopped the run; the message names the limit."""


class StateLimitReached(LimitReached):
    """The explicit engine created more states than ``--max-states`` allows."""


MEMORY_CHECK_EVERY = 256
""":func:`check_states` checks the memory limit itself once in this many calls."""
_state_calls = [0]


def check_states(count: int, limit: int | None, what: str, statistics: str) -> None:
    """Stop with :class:`StateLimitReached` when ``count`` states of ``what`` (e.g. "the
    belief-observation product") exceed ``limit``; None means no limit.  The builders call
    this for every new state, so once in :data:`MEMORY_CHECK_EVERY` calls it also checks the
    memory limit in the main thread (``textfile.BETWEEN_CHUNKS``): a builder that allocates
    fast on a busy machine does not outrun the watchdog."""
    if limit is not None and count > limit:
        raise StateLimitReached(f"limit of {limit} states (--max-states) reached by {what} "
                                f"({statistics})")
    _state_calls[0] += 1
    if _state_calls[0] % MEMORY_CHECK_EVERY == 0:
        for check in textfile.BETWEEN_CHUNKS:
            check()


def add_limit_arguments(parser: argparse.ArgumentParser) -> None:
    """``--timeout`` and ``--max-memory``, for every subcommand that reads a model."""
    parser.add_argument("--timeout", type=positive_seconds, metavar="SECONDS",
                        help="stop cleanly (exit status 3) after this many seconds")
    parser.add_argument("--max-memory", type=positive_integer, metavar="MB",
                        help="stop cleanly (exit status 3) when the process needs more memory "
                             "than this")


def positive_integer(text: str) -> int:
    """An option value that must be a positive integer (ASCII digits, at most 18 of them)."""
    if not _INTEGER.fullmatch(text) or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, found {quote(text)}")
    return int(text)


def positive_seconds(text: str) -> float:
    """A ``--timeout`` value: a positive, finite number of seconds up to :data:`MAX_SECONDS`."""
    if not _SECONDS.fullmatch(text) or not 0 < float(text) <= MAX_SECONDS:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, at most "
                                         f"{MAX_SECONDS}, found {quote(text)}")
    return float(text)


def resident_mb() -> float:
    """Current resident memory of this process in MB (peak RSS where /proc is missing)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as statm:
            pages = int(statm.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def peak_resident_mb() -> float:
    """Peak resident memory of this process in MB: VmHWM, which starts afresh at exec (the
    rusage peak also counts the parent's pages copied before the exec of a subprocess)."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


REPEAT_SECONDS = 0.5
"""A limit's signal is sent again this often (the timer repeats, the watchdog keeps
polling) until the run leaves the limits: Python ignores an exception raised while it runs
a finalizer (a BDD freed by the garbage collector, say), so one signal may be lost."""


class Limits:
    """Context manager enforcing the limits (None means no limit); the signal of a limit
    that is reached repeats until the block is left (:data:`REPEAT_SECONDS`)."""

    def __init__(self, timeout: float | None, max_memory_mb: int | None,
                 max_nodes: int | None = None,
                 live_nodes: Callable[[], int] | None = None) -> None:
        self.timeout = timeout
        self.max_memory_mb = max_memory_mb
        self.max_nodes = max_nodes if live_nodes is not None else None
        self.live_nodes = live_nodes
        self._stop = threading.Event()
        self._watchdog: threading.Thread | None = None

    def __enter__(self) -> "Limits":
        if self.timeout is not None:
            signal.signal(signal.SIGALRM, self._raise(f"time limit of {self.timeout:g} s"))
            signal.setitimer(signal.ITIMER_REAL, self.timeout, REPEAT_SECONDS)
        if self.max_memory_mb is not None:
            signal.signal(signal.SIGUSR1, self._raise(f"memory limit of {self.max_memory_mb} MB"))
            textfile.BETWEEN_CHUNKS.append(self._check_memory)
        if self.max_nodes is not None:
            signal.signal(signal.SIGUSR2, self._raise(f"limit of {self.max_nodes} BDD nodes"))
        if self.max_memory_mb is not None or self.max_nodes is not None:
            self._watchdog = threading.Thread(target=self._watch, daemon=True)
            self._watchdog.start()
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self.timeout is not None:
            signal.setitimer(signal.ITIMER_REAL, 0)
        self._stop.set()
        if self._watchdog is not None:
            self._watchdog.join()
        if self._check_memory in textfile.BETWEEN_CHUNKS:
            textfile.BETWEEN_CHUNKS.remove(self._check_memory)

    def _check_memory(self) -> None:
        """The memory limit now, in the main thread (between the chunks of a read)."""
        if self.max_memory_mb is not None and resident_mb() > self.max_memory_mb:
            raise LimitReached(f"memory limit of {self.max_memory_mb} MB reached")

    @staticmethod
    def _raise(limit: str) -> Any:
        def handler(signum: int, frame: Any) -> None:
            raise LimitReached(f"{limit} reached")
        return handler

    def _watch(self) -> None:
        wait = POLL_SECONDS
        while not self._stop.wait(wait):
            wait = POLL_SECONDS
            if self.max_memory_mb is not None and resident_mb() > self.max_memory_mb:
                os.kill(os.getpid(), signal.SIGUSR1)
                wait = REPEAT_SECONDS                       # then again, if still above
            elif self.max_nodes is not None and self.live_nodes() > self.max_nodes:
                os.kill(os.getpid(), signal.SIGUSR2)
                wait = REPEAT_SECONDS
