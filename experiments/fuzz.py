"""Long differential runs: random cases through every oracle of tests/differential.py.

    nice -n 19 python -m experiments.fuzz --seed S --budget SECONDS [--cases N] [--jobs J]
        [--dask ADDRESS] [--first I] [--storm-every K] [--output NAME]

Runs cases I, I+1, ... of seed S (``differential.random_case``; the same index gives the same
case everywhere, so a case of the summary is rerun with ``check_case(S, index)``) on the
executors of experiments/runner.py (J forked worker processes, or a Dask cluster) until N
cases are done or SECONDS have passed, whichever comes first.  Every K-th
case (default 10) is a reachability objective and also goes to Storm.  A disagreement is
shrunk and written to tests/regressions/ by the worker.  A progress line every 10 s: cases
done, cases/s, disagreements.  Writes ``results/NAME.md`` and ``.json`` (default NAME
fuzz_summary): cases per oracle, seconds per oracle, disagreements with their reproducers,
time, seed, machine.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import resource
import shlex
import signal
import sys
import threading
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

from tests.differential import storm_available
from experiments.runner import make_executor

RESULTS = HERE / "results"
CASE_SECONDS = 900
"""A case (oracles and shrinking) still running after this long is abandoned as a timeout."""
PROGRESS_SECONDS = 10.0
LONG_BUDGET = 5400
LONG_RUN = (f"nice -n 19 python -m experiments.fuzz --seed 2 --budget {LONG_BUDGET} "
            "--cases 100000 --jobs 2")
"""The 100,000-case run (experiments/README.md)."""


class CaseTimeout(Exception):
    """Raised in a worker by the alarm of :data:`CASE_SECONDS`."""


def _alarm(signum: int, frame: Any) -> None:
    raise CaseTimeout


def run_case(seed: int, storm_every: int, index: int) -> dict[str, Any]:
    """One case in a worker: :func:`differential.check_case` as a dict, or a timeout (after
    :data:`CASE_SECONDS`, where the worker runs the case in its main thread; Dask's worker
    threads cannot take a signal, so there the case runs unlimited)."""
    from tests.differential import check_case  # noqa: PLC0415 - on a Dask worker

    alarm = threading.current_thread() is threading.main_thread()
    if alarm:
        signal.signal(signal.SIGALRM, _alarm)
        signal.alarm(CASE_SECONDS)
    try:
        return asdict(check_case(seed, index, storm_every))
    except CaseTimeout:
        return {"origin": f"seed {seed} case {index}", "timeout": True}
    finally:
        if alarm:
            signal.alarm(0)


@dataclass
class Tally:
    """Everything the summary reports, accumulated over finished cases."""

    cases: int = 0
    runs: Counter = field(default_factory=Counter)
    seconds: Counter = field(default_factory=Counter)
    disagreements: list[dict[str, Any]] = field(default_factory=list)
    timeouts: list[str] = field(default_factory=list)
    executor: str = ""  # where the cases ran (runner.Executor)

    def add(self, result: dict[str, Any]) -> None:
        self.cases += 1
        if result.get("timeout"):
            self.timeouts.append(result["origin"])
            return
        self.runs.update(result["oracles"])
        self.seconds.update(result["times"])
        if result["disagreements"]:
            self.disagreements.append({key: result[key] for key in
                                       ("origin", "disagreements", "reproducer")})


def run(args: argparse.Namespace) -> tuple[Tally, float]:
    """Run the cases on the executor of ``--jobs`` / ``--dask`` (runner.py; local workers are
    forked processes), at most 4 per worker in flight; returns the tally and the wall-clock
    seconds."""
    tally, start = Tally(), time.perf_counter()
    last = start
    executor = make_executor(args.jobs, args.dask, processes=True)
    tally.executor = str(executor)
    window = 4 * max(args.jobs, 1) if not args.dask else 4 * _dask_workers(executor)
    try:
        for _, result in executor.imap(functools.partial(run_case, args.seed, args.storm_every),
                                       case_indices(args, start), window):
            tally.add(result)
            if time.perf_counter() - last >= PROGRESS_SECONDS:
                last = time.perf_counter()
                print(progress(tally, last - start), flush=True)
    finally:
        executor.close()
    return tally, time.perf_counter() - start


def case_indices(args: argparse.Namespace, start: float) -> Iterator[int]:
    """``--first``, ``--first`` + 1, ... until ``--cases`` are taken or ``--budget`` seconds
    have passed since ``start`` (checked when the executor asks for the next case)."""
    index = args.first
    while (not args.cases or index < args.first + args.cases) and \
            time.perf_counter() - start < args.budget:
        yield index
        index += 1


def _dask_workers(executor: Any) -> int:
    return max(len(executor.client.scheduler_info()["workers"]), 1)


def progress(tally: Tally, elapsed: float) -> str:
    """One progress line."""
    return (f"{elapsed:7.0f} s  {tally.cases} cases  {tally.cases / max(elapsed, 1e-9):.1f} "
            f"cases/s  {len(tally.disagreements)} disagreements  {len(tally.timeouts)} timeouts")


def processor_seconds() -> float:
    """User and system seconds of this process and its finished children: the workers, and
    the Storm processes they started (on Dask: of this machine only)."""
    return sum(u.ru_utime + u.ru_stime for u in (resource.getrusage(resource.RUSAGE_SELF),
                                                  resource.getrusage(resource.RUSAGE_CHILDREN)))


def summary(args: argparse.Namespace, tally: Tally, elapsed: float, load: float,
            cpu: float) -> dict:
    """The JSON summary; ``cpu`` the processor seconds of the workers.  The projected rate on
    an idle machine is ``cpus`` times the cases per processor second."""
    per_cpu_s = tally.cases / cpu if cpu else 0.0
    oracles = {name: {"cases": tally.runs[name], "seconds": round(tally.seconds[name], 2),
                      "cases_per_s": round(tally.runs[name] / tally.seconds[name], 1)
                      if tally.seconds[name] else None}
               for name in sorted(set(tally.runs) | set(tally.seconds))}
    return {
        "command": "nice -n 19 python -m experiments.fuzz " + shlex.join(sys.argv[1:]),
        "seed": args.seed, "first_case": args.first, "cases": tally.cases,
        "budget_s": args.budget, "elapsed_s": round(elapsed, 1),
        "cases_per_s": round(tally.cases / elapsed, 2) if elapsed else None,
        "cpu_s": round(cpu, 1), "cases_per_cpu_s": round(per_cpu_s, 2),
        "idle_machine_cases_per_s": round(per_cpu_s * (os.cpu_count() or 1), 1),
        "jobs": args.jobs, "executor": tally.executor, "storm_every": args.storm_every,
        "storm": storm_available(),
        "machine": {"platform": platform.platform(), "python": platform.python_version(),
                    "cpus": os.cpu_count(), "load_average_at_start": round(load, 2)},
        "oracles": oracles, "disagreements": tally.disagreements, "timeouts": tally.timeouts,
    }


def markdown(data: dict) -> str:
    """The Markdown summary."""
    machine = data["machine"]
    lines = [f"# Differential fuzzing: {data['cases']} cases, seed {data['seed']}", "",
             f"`{data['command']}`: {data['elapsed_s']} s ({data['executor']}), "
             f"{data['cases_per_s']} cases/s; Storm on every {data['storm_every']}th case "
             f"(stormpy {'installed' if data['storm'] else 'missing'}).  {machine['platform']}, "
             f"Python {machine['python']}, {machine['cpus']} CPUs, load average "
             f"{machine['load_average_at_start']} at the start.  Generated by "
             "experiments/fuzz.py.", "",
             f"Processor time {data['cpu_s']} s (this process, its workers and Storm), "
             f"{data['cases_per_cpu_s']} cases per processor second: "
             f"{data['idle_machine_cases_per_s']} cases/s on {machine['cpus']} idle CPUs.", "",
             f"**Disagreements: {len(data['disagreements'])}**, timeouts: "
             f"{len(data['timeouts'])}.", ""]
    for item in data["disagreements"]:
        lines.append(f"- {item['origin']}: {'; '.join(item['disagreements'])} "
                     f"(reproducer `{item['reproducer']}`)")
    lines += [f"- timeout: {origin}" for origin in data["timeouts"]]
    lines += ["", "Per oracle: cases it ran on, seconds spent in it (summed over the workers), "
              "and cases per second of its own time.", "",
              "| oracle | cases | seconds | cases/s |", "|---|---:|---:|---:|"]
    lines += [f"| {name} | {o['cases']} | {o['seconds']} | {o['cases_per_s']} |"
              for name, o in data["oracles"].items()]
    rate = data["idle_machine_cases_per_s"]
    lines += ["", f"**The 100,000-case run** takes about {100_000 / rate / 60:.0f} minutes at "
              f"{rate} cases/s (the idle-machine rate above; the budget stops it after "
              f"{LONG_BUDGET // 60} minutes in any case), and rewrites this file:", "",
              "```sh", LONG_RUN, "```"]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--budget", type=float, required=True, help="seconds")
    parser.add_argument("--cases", type=int, default=0, help="at most this many (0: no limit)")
    parser.add_argument("--jobs", type=int, default=1,
                        help="worker processes on this machine (default 1: in this process)")
    parser.add_argument("--dask", metavar="ADDRESS",
                        help="run the cases on this Dask scheduler (tcp://host:8786)")
    parser.add_argument("--first", type=int, default=0, help="index of the first case")
    parser.add_argument("--storm-every", type=int, default=10,
                        help="every K-th case is a reachability case for Storm (0: no Storm)")
    parser.add_argument("--output", default="fuzz_summary", help="file stem under results/")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    tally, elapsed = run(args)
    data = summary(args, tally, elapsed, load, processor_seconds())
    print(progress(tally, elapsed))
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{args.output}.json").write_text(json.dumps(data, indent=1) + "\n",
                                                 encoding="utf-8")
    (RESULTS / f"{args.output}.md").write_text(markdown(data), encoding="utf-8")


if __name__ == "__main__":
    main()
