"""The antichain layout on the external PRISM POMDPs with reachability properties, beside the
explicit engine, the default symbolic engine, ``--engine auto`` and Storm's search.

The rows are those of tests/test_storm_verdicts.py (``ROWS``: the 13 CAV'21 gridstorm
instances with ``Pmax=? ["notbad" U "goal"]`` and the constants of gridstorm-cav21/SOURCES.md,
and the other third-party PRISM files with their reachability or reach-avoid properties),
read through experiments/storm_verdicts.py (``instances("external", ...)``, the files
Storm reads).  Per row, in this order and one after the other (the times do not disturb each
other), each of our runs ``almostsure check ... --json`` in its own subprocess with
``--timeout`` (experiments/runner.py, ``--repeat`` runs, medians):

* ``explicit``: ``--engine explicit``;
* ``symbolic``: ``--engine symbolic`` with its default layout (the JSON ``layout`` says which
  one ran; ``antichain_given_up`` when the antichain passed its time budget and the listing
  layout finished);
* ``antichain``: ``--engine symbolic --layout antichain``;
* ``auto``: ``--engine auto`` (the JSON ``engine``, and ``layout`` for the symbolic engine,
  say what it chose);

then Storm's iterative policy search (``StormRun`` of tests/test_storm_verdicts.py, in a
forked process with ``--storm-timeout``; its time counts its build of the model, the canonic
form and the preparation).  Our times are the tool's own total: parsing, building, solving and
the independent check of every YES (the certificate check for the antichain layout), without
Python's start-up.  Every finished verdict must equal the pinned ``ours`` of the row; the
script writes its tables and then exits with status 1 if one does not.

Writes ``results/antichain_external.csv`` and ``.md`` (under ``--out``): per row the states
and observations, each engine's time (or ``timeout``) and verdict, the symbolic layout and
the auto choice, Storm's search time and answer, the ratios symbolic/explicit and
auto/explicit, and the 1-minute load average at the row's start; the Markdown header states
the machine and the load.  Needs a Python with stormpy (the rows live in a test module that
imports it); ``--no-storm`` leaves Storm's search out.

    python -m experiments.antichain_external [--timeout 60] [--storm-timeout 60] \
        [--repeat 1] [--only TEXT ...] [--no-storm] [--out DIR] [--conditions TEXT]
    python -m experiments.antichain_external --from-csv results/antichain_external.csv
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent

from experiments.runner import Job, Outcome, run_job
from experiments.storm_verdicts import Instance, check_args, instances
from tests.test_storm_verdicts import StormRun, storm_answers

RESULTS = HERE / "results"
NAME = "antichain_external"
ENGINES = {"explicit": ("explicit", None), "symbolic": ("symbolic", None),
           "antichain": ("symbolic", "antichain"), "auto": ("auto", None)}
"""Column -> (``--engine``, ``--layout``; None: the tool's default)."""
RATIOS = (("symbolic", "explicit"), ("auto", "explicit"))
COLUMNS = ["file", "constants", "property", "states", "observations", "pinned",
           *(f"{e}{suffix}" for e in ENGINES for suffix in ("_s", "_verdict")),
           "symbolic_layout", "auto_choice", "antichain_elements", "storm_search",
           "storm_search_s", *(f"{a}/{b}" for a, b in RATIOS), "as_pinned", "load"]


def our_runs(instance: Instance, args: argparse.Namespace) -> dict[str, Outcome]:
    """Every engine of :data:`ENGINES` on the instance, one after the other."""
    return {column: run_job(Job(instance.title, instance.ours_file, check_args(instance.row),
                                engine, layout, args.timeout, args.memory_mb), args.repeat)
            for column, (engine, layout) in ENGINES.items()}


def seconds(outcome: Outcome, timeout: float) -> str:
    """The median total time, ``timeout (60 s)``, or the failure."""
    if outcome.ok:
        return f"{outcome.time_s:.2f}"
    return f"timeout ({timeout:g} s)" if outcome.status == "timeout" else outcome.status


def chosen(result: dict[str, Any] | None) -> str:
    """What a run used: ``explicit`` or ``symbolic:LAYOUT`` (``(antichain given up)``)."""
    if not result:
        return ""
    if result["engine"] != "symbolic":
        return result["engine"]
    return f"symbolic:{result['layout']}" + (" (antichain given up)"
                                             if result.get("antichain_given_up") else "")


def storm_search(instance: Instance, timeout: float) -> tuple[object, str]:
    """Storm's search on the instance: (its answer, or timeout / refused: message; seconds)."""
    found = StormRun(instance.storm_file, instance.row, True, timeout).result()
    search, _ = storm_answers(found)
    if "search_s" in found:
        return search, f"{found['search_s']:.2f}"
    return (f"{search}: {found['error']}" if "error" in found else search), ""


def measure(instance: Instance, args: argparse.Namespace) -> dict[str, object]:
    """One table row: our four runs, then Storm's search (unless ``--no-storm``)."""
    load = os.getloadavg()[0]
    outcomes = our_runs(instance, args)
    results = {column: outcome.result for column, outcome in outcomes.items()}
    first = next((r for r in results.values() if r), {})
    row = instance.row
    record: dict[str, object] = {
        "file": instance.title, "constants": row.constants, "property": row.prop,
        "states": first.get("states", ""), "observations": first.get("observations", ""),
        "pinned": row.ours, "symbolic_layout": chosen(results["symbolic"]),
        "auto_choice": chosen(results["auto"]),
        "antichain_elements": ((results["antichain"] or {}).get("antichain") or {}).get(
            "antichain_elements", ""),
        "load": f"{load:.1f}"}
    for column, outcome in outcomes.items():
        record[f"{column}_s"] = seconds(outcome, args.timeout)
        record[f"{column}_verdict"] = outcome.verdict if outcome.ok else ""
    for a, b in RATIOS:
        x, y = outcomes[a], outcomes[b]
        record[f"{a}/{b}"] = f"{x.time_s / y.time_s:.2f}" if x.ok and y.ok and y.time_s else ""
    record["as_pinned"] = as_pinned(record)
    record["storm_search"], record["storm_search_s"] = (
        storm_search(instance, args.storm_timeout) if args.storm else ("not run", ""))
    return record


def as_pinned(record: dict[str, object]) -> bool:
    """Whether every verdict that was given equals the pinned one."""
    return all(record[f"{e}_verdict"] in ("", record["pinned"]) for e in ENGINES)


def summary(records: Sequence[dict[str, object]], args: argparse.Namespace) -> list[str]:
    """The counts under the title: decided rows per engine, verdicts, the ratios."""
    lines = [f"- {len(records)} rows; every finished verdict as pinned: "
             f"{all(r['as_pinned'] is True for r in records)}"
             + "".join(f"; **not** {r['file']} {r['constants']}"
                       for r in records if r["as_pinned"] is not True) + "."]
    for engine in ENGINES:
        times = [float(r[f"{engine}_s"]) for r in records if r[f"{engine}_verdict"] != ""]
        lines.append(f"- {engine}: {len(times)} of {len(records)} decided within "
                     f"{args.timeout:g} s" + (f", at most {max(times):.2f} s" if times else "")
                     + ".")
    for a, b in RATIOS:
        ratios = [float(r[f"{a}/{b}"]) for r in records if r[f"{a}/{b}"]]
        if ratios:
            lines.append(f"- {a}/{b}: median {statistics.median(ratios):.2f}, largest "
                         f"{max(ratios):.2f} over {len(ratios)} rows where both finished; "
                         f"above 1.5 on {sum(x > 1.5 for x in ratios)}.")
    return lines


def cell(value: object) -> str:
    """A Markdown table cell (booleans as yes/no)."""
    text = {True: "yes", False: "no"}.get(value, value) if isinstance(value, bool) else value
    return "-" if text in ("", None) else str(text).replace("|", "\\|")


def write_tables(records: Sequence[dict[str, object]], args: argparse.Namespace) -> None:
    """``antichain_external.csv`` and ``.md`` under ``--out``."""
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / f"{NAME}.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(records)
    loads = [float(r["load"]) for r in records if r["load"]]
    storm = (f"Storm's search {args.storm_timeout:g} s ({storm_version()})" if args.storm
             else "Storm's search not run")
    lines = [f"# The antichain layout on the external PRISM POMDPs ({len(records)} rows)", "",
             f"Python {platform.python_version()}, {platform.machine()}, {os.cpu_count()} CPUs; "
             f"1-minute load average at the rows' starts {min(loads, default=0):.1f} to "
             f"{max(loads, default=0):.1f} (column load), {args.conditions}; limits: ours "
             f"{args.timeout:g} s per run, {args.memory_mb} MB, median of {args.repeat}; "
             f"{storm}.  Times: the tool's own total (parsing, solving, the check of every YES; "
             "without Python's start-up).  symbolic: `--engine symbolic` with its default "
             "layout (which one: symbolic layout); antichain: `--layout antichain`; auto: "
             "`--engine auto` (its choice: auto choice).  Generated by "
             "experiments/antichain_external.py.", "", *summary(records, args), "",
             "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS),
             *("| " + " | ".join(cell(r[c]) for c in COLUMNS) + " |" for r in records)]
    (args.out / f"{NAME}.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def storm_version() -> str:
    """``stormpy X.Y`` (imported only for this line)."""
    import stormpy  # noqa: PLC0415

    return f"stormpy {stormpy.__version__}"


def read_rows(path: Path) -> list[dict[str, object]]:
    """The records of an earlier run's CSV (True/False as booleans)."""
    with open(path, encoding="utf-8") as f:
        return [{k: {"True": True, "False": False}.get(v, v) for k, v in r.items()}
                for r in csv.DictReader(f)]


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout", type=float, default=60.0,
                        help="seconds per run of ours (default 60)")
    parser.add_argument("--memory-mb", type=int, default=8000,
                        help="memory limit per run of ours, MB (default 8000)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per engine, medians")
    parser.add_argument("--storm-timeout", type=float, default=60.0,
                        help="seconds for Storm's search (default 60)")
    parser.add_argument("--no-storm", dest="storm", action="store_false",
                        help="leave Storm's search out")
    parser.add_argument("--only", action="append", default=[], metavar="TEXT",
                        help="only rows whose file[constants]property contains TEXT "
                             "(repeatable)")
    parser.add_argument("--out", type=Path, default=RESULTS, help="folder (default results/)")
    parser.add_argument("--conditions", default="nothing else running",
                        help="what else ran on the machine, for the header")
    parser.add_argument("--from-csv", type=Path, metavar="CSV",
                        help="run nothing: redo the tables from an earlier run's CSV (give "
                             "that run's limits and --conditions, for the header)")
    return parser.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    if args.from_csv:
        records = read_rows(args.from_csv)
    else:
        records = []
        with tempfile.TemporaryDirectory() as workdir:
            for instance in instances("external", Path(workdir)):
                if not args.only or any(text in instance.row.id for text in args.only):
                    records.append(measure(instance, args))
                    print(" | ".join(cell(records[-1][c]) for c in COLUMNS), file=sys.stderr,
                          flush=True)
    write_tables(records, args)
    return 0 if all(r["as_pinned"] is True for r in records) else 1


if __name__ == "__main__":
    sys.exit(main())
