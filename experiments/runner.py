"""Common machinery of the experiment scripts: run ``almostsure check`` on many jobs.

A :class:`Job` is one model file with its command-line arguments, an engine and limits.  Each
run is ``python -m frontend.cli check FILE ARGS --json --quiet`` in its own subprocess, with a
wall-clock limit (the subprocess is killed ``GRACE_S`` after it) and an address-space limit
(``RLIMIT_AS``, a backstop at twice the memory limit), and with ``--timeout`` and
``--max-memory`` passed to the tool itself so that it normally stops cleanly first.  A run ends
``ok`` (the JSON result object), ``timeout``, ``memory`` or ``error: <last stderr line>``.
:func:`run_job` repeats a job and takes medians; :func:`run_jobs` runs many jobs on an
executor and prints one progress line per finished job on stderr.

Executors (:func:`make_executor`): sequential (the default: clean timings), a local pool
running ``N`` jobs at a time (``--jobs N``; every job is its own subprocess, so the pool's
workers are threads that wait on them), or a Dask cluster (``--dask ADDRESS``, through
``distributed.Client``; every task runs :func:`run_job` on a worker, which starts the same
subprocess there; workers must see the repository and the model files at the same paths).
``Executor.imap`` runs any function on a stream of items with a bounded number in flight:
experiments/fuzz.py runs its random cases through the same executors (a pool of forked
processes there, since a case is Python work, not a subprocess).

    from experiments.runner import Job, add_arguments, limits_from_args, make_executor, run_jobs
    jobs = [Job("shuttle", Path("models/prism/shuttle.prism"), ("--parity", "...")), ...]
    outcomes = run_jobs(jobs, repeat=3, executor=make_executor(jobs=2))
    outcomes[0].status, outcomes[0].result["verdict"], outcomes[0].time_s

Lower level, for scripts that run other commands: :func:`run_process`.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import functools
import json
import multiprocessing
import os
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
GRACE_S = 10.0            # the tool's own --timeout fires first; kill this much later
OK, TIMEOUT, MEMORY = "ok", "timeout", "memory"
MEMORY_MARKERS = ("MemoryError", "memory limit", "std::bad_alloc", "out of memory",
                  "Cannot allocate memory")


# ---- jobs and results ------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Job:
    """One ``almostsure check`` invocation.

    ``engine`` and ``layout`` become ``--engine``/``--layout`` (None: the tool's default);
    ``timeout_s`` and ``memory_mb`` are the limits (``memory_mb=None``: none).
    """

    name: str
    model: Path
    args: tuple[str, ...] = ()
    engine: str | None = None
    layout: str | None = None
    timeout_s: float = 60.0
    memory_mb: int | None = 8000

    @property
    def label(self) -> str:
        """``name`` and the engine, for progress lines."""
        return " ".join(filter(None, (self.name, self.engine, self.layout)))


@dataclasses.dataclass(frozen=True)
class Process:
    """What :func:`run_process` saw: ``status`` is ok (exit status 0 or 1 unless told
    otherwise), timeout (killed at the wall-clock limit) or error/memory (by stderr)."""

    status: str
    returncode: int | None
    stdout: str
    stderr: str
    wall_s: float


@dataclasses.dataclass(frozen=True)
class Run:
    """One run of a :class:`Job`: the status and, when ``ok``, the JSON result object."""

    status: str
    result: dict[str, Any] | None
    wall_s: float


@dataclasses.dataclass(frozen=True)
class Outcome:
    """A job run ``repeat`` times (stopping at the first run that is not ``ok``).

    ``status`` is that of the last run; ``result`` the last JSON object (sizes, verdict);
    ``time_s`` (the tool's total), ``solver_s`` (total minus parsing) and ``wall_s`` (the
    subprocess, Python start-up included) are medians over the ``ok`` runs, ``peak_rss_mb``
    the largest.  ``runs`` counts the ``ok`` runs.
    """

    job: Job
    status: str
    result: dict[str, Any] | None
    runs: int
    time_s: float | None = None
    solver_s: float | None = None
    wall_s: float | None = None
    peak_rss_mb: float | None = None

    @property
    def ok(self) -> bool:
        """True if every repetition finished with a verdict."""
        return self.status == OK

    @property
    def verdict(self) -> bool | None:
        """The verdict, or None if the job did not finish."""
        return self.result["verdict"] if self.ok and self.result else None


# ---- one subprocess --------------------------------------------------------------------------


def _limit_address_space(memory_mb: int) -> Callable[[], None]:
    """A preexec function setting RLIMIT_AS to ``memory_mb`` (non-Linux fallback)."""
    def limit() -> None:
        size = memory_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (size, size))
    return limit


def _backstop_mb(memory_mb: int) -> int:
    """The RLIMIT_AS behind the tool's own --max-memory (resident memory): virtual memory
    exceeds resident memory, so leave room for the tool to stop cleanly first."""
    return 2 * memory_mb if memory_mb >= 1024 else memory_mb + 1024


def run_process(argv: Sequence[str], *, timeout_s: float | None, memory_mb: int | None = None,
                cwd: Path = ROOT, ok_codes: tuple[int, ...] = (0, 1)) -> Process:
    """Run ``argv`` with a wall-clock limit and an address-space limit of ``memory_mb``.

    The limit is set with ``prlimit`` on the child right after it starts, not in a preexec
    function, which is unsafe in threads (pool and Dask workers are threads).  PYTHONHASHSEED
    is fixed, so that runs repeat exactly.
    """
    env = dict(os.environ, PYTHONHASHSEED="0")
    use_prlimit = memory_mb is not None and hasattr(resource, "prlimit")
    preexec = None if memory_mb is None or use_prlimit else _limit_address_space(memory_mb)
    start = time.perf_counter()
    proc = subprocess.Popen(list(argv), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            cwd=cwd, env=env, preexec_fn=preexec, text=True, errors="replace")
    if use_prlimit:
        size = memory_mb * 1024 * 1024
        try:
            resource.prlimit(proc.pid, resource.RLIMIT_AS, (size, size))
        except ProcessLookupError:      # already finished
            pass
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        return Process(TIMEOUT, None, out, err, time.perf_counter() - start)
    wall = time.perf_counter() - start
    if proc.returncode in ok_codes:
        return Process(OK, proc.returncode, out, err, wall)
    if proc.returncode == UNCHECKED:        # the verdict, but a limit stopped its check: the
        return Process(_failure(out, proc.returncode), proc.returncode, out, err, wall)
    return Process(_failure(err, proc.returncode), proc.returncode, out, err, wall)


UNCHECKED = 5
"""``check``'s exit status when a limit stopped the independent check of a YES (the JSON's
``check_stopped`` names the limit): the run counts as stopped by that limit."""


def last_line(text: str) -> str:
    """The last non-empty line of ``text`` (``?`` if none)."""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return lines[-1] if lines else "?"


def _failure(stderr: str, returncode: int) -> str:
    """``timeout``, ``memory`` or ``error: ...`` for a failed subprocess."""
    if "time limit" in stderr:
        return TIMEOUT
    if any(marker in stderr for marker in MEMORY_MARKERS):
        return MEMORY
    if returncode < 0:
        return f"error: killed by signal {-returncode} ({last_line(stderr)})"
    return "error: " + last_line(stderr).removeprefix("almostsure: ").removeprefix("error: ")


# ---- one check -------------------------------------------------------------------------------


@functools.cache
def cli_options() -> frozenset[str]:
    """The options ``almostsure check`` knows (read once per process from its --help)."""
    proc = run_process([sys.executable, "-m", "almostsure", "check", "--help"],
                       timeout_s=60, ok_codes=(0,))
    return frozenset(word.strip("[],") for word in proc.stdout.split()
                     if word.startswith(("--", "[--")))


def check_command(job: Job) -> list[str]:
    """The command line of one run of ``job``.

    ``--engine explicit`` is left out while the tool has no ``--engine`` option (the explicit
    engine is then the only one); any other engine or layout is always passed.
    """
    command = [sys.executable, "-m", "almostsure", "check", str(job.model), *job.args,
               "--json", "--quiet", "--timeout", f"{job.timeout_s:g}"]
    if job.memory_mb is not None:
        command += ["--max-memory", str(job.memory_mb)]
    if job.engine is not None and (job.engine != "explicit" or "--engine" in cli_options()):
        command += ["--engine", job.engine]
    if job.layout is not None:
        command += ["--layout", job.layout]
    return command


def run_check(job: Job) -> Run:
    """One run of ``job`` in its own subprocess."""
    memory = None if job.memory_mb is None else _backstop_mb(job.memory_mb)
    proc = run_process(check_command(job), timeout_s=job.timeout_s + GRACE_S, memory_mb=memory)
    if proc.status != OK:
        return Run(proc.status, None, proc.wall_s)
    try:
        return Run(OK, json.loads(proc.stdout), proc.wall_s)
    except json.JSONDecodeError:
        return Run("error: no JSON on stdout: " + last_line(proc.stdout + proc.stderr),
                   None, proc.wall_s)


def _median(values: list[float]) -> float | None:
    return round(statistics.median(values), 6) if values else None


def run_job(job: Job, repeat: int = 1) -> Outcome:
    """``job`` run ``repeat`` times, one after the other; medians (see :class:`Outcome`)."""
    runs: list[Run] = []
    for _ in range(max(1, repeat)):
        runs.append(run_check(job))
        if runs[-1].status != OK:
            break
    done = [r for r in runs if r.result is not None]
    results = [r.result for r in done]
    return Outcome(
        job, runs[-1].status, results[-1] if results else None, len(done),
        time_s=_median([r["time_s"] for r in results]),
        solver_s=_median([r["time_s"] - r["times_s"].get("parse", 0.0) for r in results]),
        wall_s=_median([r.wall_s for r in done]),
        peak_rss_mb=max((r.get("peak_rss_mb") or 0.0 for r in results), default=None))


# ---- executors -------------------------------------------------------------------------------


class Executor:
    """Runs a function on many items, sequentially here; :meth:`imap` yields (index, result)
    as the calls finish.  Subclasses run the calls on workers."""

    def imap(self, function: Callable[[Any], Any], items: Iterable[Any],
             window: int | None = None) -> Iterator[tuple[int, Any]]:
        """``function(item)`` for each item, taken from ``items`` only when a worker can start
        it (at most ``window`` calls submitted and unfinished; None: no limit), so that
        ``items`` may be a generator that decides when to stop."""
        for i, item in enumerate(items):
            yield i, function(item)

    def close(self) -> None:
        """Release the workers (nothing to do here)."""

    def __str__(self) -> str:
        return "sequential"


class _FutureExecutor(Executor):
    """The windowed :meth:`imap` over futures: subclasses say how to submit and wait."""

    def imap(self, function: Callable[[Any], Any], items: Iterable[Any],
             window: int | None = None) -> Iterator[tuple[int, Any]]:
        source = enumerate(items)
        index: dict[Any, int] = {}
        exhausted = False
        while True:
            while not exhausted and (window is None or len(index) < window):
                try:
                    i, item = next(source)
                except StopIteration:
                    exhausted = True
                    break
                index[self._submit(function, item)] = i
            if not index:
                return
            for future in self._first_done(list(index)):
                yield index.pop(future), future.result()

    def _submit(self, function: Callable[[Any], Any], item: Any) -> Any:
        raise NotImplementedError

    def _first_done(self, futures: list[Any]) -> Iterable[Any]:
        raise NotImplementedError


class PoolExecutor(_FutureExecutor):
    """``workers`` calls at a time on this machine: threads (``processes=False``, for jobs
    that are subprocesses anyway) or forked worker processes (for work in Python)."""

    def __init__(self, workers: int, processes: bool = False) -> None:
        self.workers = workers
        self.processes = processes
        self._pool = (concurrent.futures.ProcessPoolExecutor(
            workers, mp_context=multiprocessing.get_context("fork")) if processes
            else concurrent.futures.ThreadPoolExecutor(max_workers=workers))

    def _submit(self, function: Callable[[Any], Any], item: Any) -> Any:
        return self._pool.submit(function, item)

    def _first_done(self, futures: list[Any]) -> Iterable[Any]:
        return concurrent.futures.wait(
            futures, return_when=concurrent.futures.FIRST_COMPLETED).done

    def close(self) -> None:
        self._pool.shutdown()

    def __str__(self) -> str:
        return f"{self.workers} local {'processes' if self.processes else 'jobs at a time'}"


class DaskExecutor(_FutureExecutor):
    """Calls as tasks of a Dask cluster: ``address`` (``tcp://host:8786``) or a ``Client``.
    Functions of this module are shipped by value; the workers must see the repository (and
    ``../shared``) at the same paths for everything the calls import."""

    def __init__(self, address: Any) -> None:
        import cloudpickle
        from distributed import Client

        # Workers need not import this file: ship its functions and classes by value.
        cloudpickle.register_pickle_by_value(sys.modules[__name__])
        self._own = not isinstance(address, Client)
        self.client = Client(address) if self._own else address

    def _submit(self, function: Callable[[Any], Any], item: Any) -> Any:
        return self.client.submit(function, item, pure=False)

    def _first_done(self, futures: list[Any]) -> Iterable[Any]:
        from distributed import wait

        return wait(futures, return_when="FIRST_COMPLETED").done

    def close(self) -> None:
        if self._own:
            self.client.close()

    def __str__(self) -> str:
        return f"Dask cluster {self.client.scheduler.address}"


def make_executor(jobs: int = 1, dask: Any = None, processes: bool = False) -> Executor:
    """Dask if ``dask`` (an address or a Client) is given, else a pool of ``jobs`` threads
    (or processes, ``processes``) if ``jobs`` > 1, else sequential."""
    if dask:
        return DaskExecutor(dask)
    return PoolExecutor(jobs, processes) if jobs > 1 else Executor()


# ---- driving many jobs -----------------------------------------------------------------------


def describe(outcome: Outcome) -> str:
    """``YES 0.12 s`` / ``timeout`` / ``error: ...`` for progress lines."""
    if not outcome.ok:
        return outcome.status
    verdict = {True: "YES", False: "NO"}.get(outcome.verdict, str(outcome.verdict))
    return f"{verdict} {outcome.time_s:.3f} s (wall {outcome.wall_s:.2f} s)"


def run_jobs(jobs: Sequence[Job], repeat: int = 1, executor: Executor | None = None,
             progress: bool = True) -> list[Outcome]:
    """Run every job (``repeat`` times each) on ``executor`` (default sequential); the
    outcomes in the order of ``jobs``.  One line per finished job on stderr if ``progress``."""
    executor = executor or Executor()
    outcomes: list[Outcome | None] = [None] * len(jobs)
    width = len(str(len(jobs)))
    calls = executor.imap(functools.partial(run_job, repeat=repeat), jobs)
    for done, (i, outcome) in enumerate(calls, 1):
        outcomes[i] = outcome
        if progress:
            print(f"[{done:{width}}/{len(jobs)}] {jobs[i].label}: {describe(outcome)}",
                  file=sys.stderr, flush=True)
    return [o for o in outcomes if o is not None]


def add_arguments(parser: argparse.ArgumentParser, timeout: float = 60.0,
                  memory_mb: int = 8000, repeat: int = 3) -> None:
    """The options every experiment script shares: limits, repetitions, executor."""
    parser.add_argument("--timeout", type=float, default=timeout,
                        help=f"seconds per run (default {timeout:g})")
    parser.add_argument("--memory-mb", type=int, default=memory_mb,
                        help=f"memory limit per run, MB (default {memory_mb})")
    parser.add_argument("--repeat", type=int, default=repeat,
                        help=f"runs per job, medians reported (default {repeat})")
    parser.add_argument("--jobs", type=int, default=1,
                        help="jobs at a time on this machine (default 1: clean timings)")
    parser.add_argument("--dask", metavar="ADDRESS",
                        help="run the jobs on this Dask scheduler (tcp://host:8786)")


def executor_from_args(args: argparse.Namespace) -> Executor:
    """The executor chosen by the options of :func:`add_arguments`."""
    return make_executor(args.jobs, args.dask)
