"""Our verdicts next to Storm's qualitative analysis, on the same files, on every almost-sure
reachability or reach-avoid instance we have.

Two groups of rows:

* ``external``: every row of tests/test_storm_verdicts.py (``ROWS``: third-party PRISM POMDPs
  with their reachability or reach-avoid property), slow rows included;
* ``table1``: the reachability rows of the seed's Table 1 on our PRISM models
  (tests/test_storm_table1.py, ``TABLE1_ROWS``): liveness as it is, sequencing and coverage
  through the product with their automaton (experiments/cosafety_product.py), so that both
  tools read one PRISM file with ``Pmax=? [ F "accept" ]``.

For each row: our explicit and symbolic engines through the command line in a subprocess
each (``almostsure check ... --json``, with ``--timeout``; a Storm YES with one of our NOs
stops the script, naming the row), then Storm in a forked process with a wall-clock limit:
the exact maximal probability on the fully observable MDP, and the iterative policy search
``analyze_for_initial_states`` with the initial belief support queried in the winning region
it leaves.  Unlike the tests, the search also runs on the rows pinned as ``timeout``: this
script is where "does not finish within a minute" is measured.  The tools run one after the
other, so the times do not disturb each other; ``storm_search_s`` counts Storm's build of the
model, the canonic form and the preparation too, ``ours_s`` the tool's own total (parsing,
building, solving, controller extraction and its independent check; without Python's
start-up), and ``storm/ours`` is their ratio.  Where we say yes and Storm's search
does not (no, or no answer within its limit), our checked controller is written to
``results/storm_verdicts_misses/`` (the ``--output`` name) and the case is counted.
Writes ``results/storm_verdicts.csv`` and ``.md``; the last column says whether everything
observed equals the pinned row.  Needs a Python with stormpy (and pytest, for the import).

    python -m experiments.storm_verdicts [--storm-timeout 60] [--timeout 600] [--only TEXT]
        [--group all|external|table1]
    python -m experiments.storm_verdicts --timeouts-only --storm-timeout 300 \
        --output storm_verdicts_timeouts_300s
"""

from __future__ import annotations

import argparse
import csv
import gzip
import os
import platform
import re
import shutil
import statistics
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

from tests.test_storm_table1 import TABLE1_ROWS, storm_input, storm_row
from tests.test_storm_verdicts import (CAV21_STORM_LOG, REFUSED, ROWS, TIMEOUT,
                                 Row, StormRun, storm_answers, storm_path)

from experiments.runner import TIMEOUT as RUN_TIMEOUT, Job, run_check

MODELS = ROOT.parent / "shared" / "external-models"
RESULTS = HERE / "results"
KEPT_BYTES = 1_000_000
"""Our controllers for the cases Storm misses are kept up to this size, gzipped."""
COLUMNS = ["group", "file", "constants", "property", "source", "states", "ours",
           "controller_checked", "ours_s", "ours_symbolic", "ours_symbolic_s", "storm_states",
           "storm_search", "storm_region", "storm_search_s", "storm/ours", "storm_mdp",
           "prism_result", "cav21_storm_log_s", "storm_misses", "as_pinned"]


class Instance(NamedTuple):
    """A pinned row with the file our engines read, the file Storm reads and a title."""

    group: str
    row: Row
    ours_file: Path
    storm_file: Path
    title: str
    source: str


def instances(group: str, workdir: Path) -> Iterator[Instance]:
    """The rows of ``group`` (all, external, table1), the products written into ``workdir``."""
    if group in ("all", "external"):
        for row in ROWS:
            yield Instance("external", row, MODELS / row.file, storm_path(MODELS, row, workdir),
                           row.file, row.source)
    if group in ("all", "table1"):
        for pinned in TABLE1_ROWS:
            path, prop = storm_input(pinned, workdir)
            title = f"models/prism/{pinned.model}" + (
                f" x {pinned.objective} automaton" if pinned.via_product else "")
            yield Instance("table1", storm_row(pinned, path, prop), path, path, title,
                           f"Table 1 {pinned.id}")


def check_args(row: Row) -> tuple[str, ...]:
    """The ``almostsure check`` options of a pinned row: its property, options, constants."""
    return ("--prop", row.prop, *row.options, *(("--const", row.constants) if row.constants
                                                 else ()))


def ours(instance: Instance, timeout: float, engine: str | None = None,
         controller: Path | None = None) -> tuple[dict | None, float, str]:
    """Our CLI in a subprocess (runner.py, no memory limit) with ``engine`` (None: the
    explicit default), writing the controller to ``controller`` if given: (result object or
    None, the tool's own total time (the subprocess's if there is no result), status)."""
    output = ("--controller", str(controller)) if controller else ()
    job = Job(instance.title, instance.ours_file, (*check_args(instance.row), *output),
              engine=engine, timeout_s=timeout, memory_mb=None)
    run = run_check(job)
    status = f"timeout ({timeout:g} s)" if run.status == RUN_TIMEOUT else run.status
    return run.result, run.result["time_s"] if run.result else run.wall_s, status


def measure(instance: Instance, args: argparse.Namespace, workdir: Path,
            misses: Path) -> dict[str, object]:
    """Both our engines and Storm on ``instance``: one table row; our controller into
    ``misses`` when Storm's search does not say yes and we do."""
    row = instance.row
    controller = workdir / "controller.json"
    controller.unlink(missing_ok=True)
    result, seconds, status = ours(instance, args.timeout, controller=controller)
    symbolic, symbolic_s, symbolic_status = ours(instance, args.symbolic_timeout or args.timeout,
                                                 "symbolic")
    storm = StormRun(instance.storm_file, row, True, args.storm_timeout).result()
    search, region = storm_answers(storm)
    verdict = result["verdict"] if result else status
    symbolic_verdict = symbolic["verdict"] if symbolic else symbolic_status
    for name, answer in (("explicit", verdict), ("symbolic", symbolic_verdict)):
        if search is True and answer is False:
            raise SystemExit(f"storm_verdicts.py: Storm's search wins on {instance.title} "
                             f"{row.prop} and our {name} engine says NO: a bug in almostsure")
    missed = miss_kind(verdict, search)
    if missed:
        keep_controller(controller, misses / controller_name(instance.title, row.constants,
                                                             row.prop))
    pinned = (verdict == row.ours and storm.get("mdp") == row.mdp
              and (search, region) == (row.search, row.region))
    log = CAV21_STORM_LOG.get((row.file, row.constants))
    storm_s = storm.get("search_s")
    return {
        "group": instance.group, "file": instance.title, "constants": row.constants,
        "property": row.prop, "source": instance.source,
        "states": result["states"] if result else "",
        "ours": verdict, "controller_checked": result["controller_checked"] if result else "",
        "ours_s": f"{seconds:.2f}", "ours_symbolic": symbolic_verdict,
        "ours_symbolic_s": f"{symbolic_s:.2f}", "storm_states": storm.get("storm_states", ""),
        "storm_search": search if search != REFUSED else "refused: " + storm.get("error", ""),
        "storm_region": "" if region is None else region,
        "storm_search_s": f"{storm_s:.2f}" if storm_s is not None else
        (f">{args.storm_timeout:g}" if search == TIMEOUT else ""),
        "storm/ours": f"{storm_s / seconds:.2f}" if storm_s is not None and result else "",
        "storm_mdp": storm.get("mdp", storm.get("error", "")),
        "prism_result": row.prism[0] if row.prism else "",
        "cav21_storm_log_s": f"yes, {log:g}" if log is not None else "",
        "storm_misses": missed,
        "as_pinned": pinned,
    }


def miss_kind(ours: object, search: object) -> str:
    """Where we say yes and Storm's search does not: "yes" (it says no), "no answer" (its
    time limit), "refused" (it refuses the model); else ""."""
    if ours is not True or search is True:
        return ""
    text = str(search)
    return "yes" if text == "False" else "no answer" if text == TIMEOUT else \
        "refused" if text.startswith(REFUSED) else ""


def controller_name(file: str, constants: str, prop: str) -> str:
    """The file name of our controller for a row."""
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", f"{file} {constants} {prop}").strip("_") + ".json.gz"


def keep_controller(controller: Path, target: Path) -> None:
    """Our controller, gzipped, as ``target``, unless that is above :data:`KEPT_BYTES`."""
    target.parent.mkdir(parents=True, exist_ok=True)
    data = gzip.compress(controller.read_bytes(), mtime=0)
    if len(data) <= KEPT_BYTES:
        target.write_bytes(data)


def summary(rows: list[dict[str, object]], misses: Path) -> list[str]:
    """The counts under the title: Storm's answers against ours, and the time ratios."""
    yes = [r for r in rows if r["ours"] is True]
    not_kept = [f"{r['file']} {r['constants']}".strip() for r in rows if r["storm_misses"] and
                not (misses / controller_name(r["file"], r["constants"], r["property"])).exists()]
    ratios = [float(r["storm/ours"]) for r in rows if r["storm/ours"]]
    both = [float(r["storm/ours"]) for r in yes if r["storm/ours"] and r["storm_search"] is True]
    lines = [f"- {len(rows)} instances; we say yes on {len(yes)} (every controller checked: "
             f"{all(r['controller_checked'] is True for r in yes)}), no on "
             f"{sum(r['ours'] is False for r in rows)}.",
             f"- Storm's search says yes on {sum(r['storm_search'] is True for r in rows)}; "
             f"we say yes on {sum(r['storm_search'] is True and r['ours'] is True for r in rows)}"
             " of them (a Storm yes with our no stops the script).",
             f"- Cases Storm misses (we say yes, its search says no): "
             f"{sum(r['storm_misses'] == 'yes' for r in rows)}; no answer from Storm within "
             f"its limit where we say yes: {sum(r['storm_misses'] == 'no answer' for r in rows)}"
             f"; Storm refuses the model and we say yes: "
             f"{sum(r['storm_misses'] == 'refused' for r in rows)}.  Our checked controllers "
             f"for them are in {misses.name}/ next to this table (gzipped JSON: "
             f"`gunzip -k` it, then `almostsure verify MODEL ... CONTROLLER.json`)"
             + (f"; not kept, above {KEPT_BYTES // 10**6} MB gzipped: {', '.join(not_kept)}"
                if not_kept else "") + ".",
             f"- Storm refuses {sum(str(r['storm_search']).startswith(REFUSED) for r in rows)}.",
             f"- As pinned in the tests (our verdict, Storm's answers within this run's limit, "
             f"the MDP value): {sum(r['as_pinned'] is True for r in rows)} of {len(rows)}"
             + "".join(f"; not {r['file']} {r['constants']} (Storm: {r['storm_search']})"
                       for r in rows if r["as_pinned"] is not True) + "."]
    if ratios:
        lines.append(f"- storm/ours time (Storm's build and search against our parse, solve "
                     f"and check): median {statistics.median(ratios):.2f} over {len(ratios)} "
                     f"instances where Storm answered"
                     + (f", {statistics.median(both):.2f} where both say yes" if both else "")
                     + ".")
    return lines


def cell(value: object) -> str:
    if value is None:
        return "-"
    text = {True: "yes", False: "no"}.get(value, value) if isinstance(value, bool) else value
    return str(text).replace("|", "\\|")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--storm-timeout", type=float, default=60.0)
    parser.add_argument("--timeout", type=float, default=600.0, help="for our engines")
    parser.add_argument("--symbolic-timeout", type=float,
                        help="for our symbolic engine, if shorter (default: --timeout)")
    parser.add_argument("--only", default="", help="only rows whose file contains this")
    parser.add_argument("--group", choices=("all", "external", "table1"), default="all")
    parser.add_argument("--timeouts-only", action="store_true",
                        help="only the rows pinned as timeout (to try a longer limit)")
    parser.add_argument("--output", default="storm_verdicts",
                        help="file name stem under --out (default storm_verdicts)")
    parser.add_argument("--out", type=Path, default=RESULTS, help="folder (default results/)")
    parser.add_argument("--from-csv", type=Path, metavar="CSV",
                        help="run nothing: redo the tables from an earlier run's CSV (give "
                             "that run's limits and --load, for the header)")
    parser.add_argument("--load", type=float, help="with --from-csv: that run's load average")
    args = parser.parse_args()
    misses = args.out / f"{args.output}_misses"
    if args.from_csv:
        write_tables(read_rows(args.from_csv), args, misses, args.load or 0.0)
        return
    rows = []
    load = os.getloadavg()[0]
    shutil.rmtree(misses, ignore_errors=True)
    with tempfile.TemporaryDirectory() as workdir:
        for instance in instances(args.group, Path(workdir)):
            row = instance.row
            if args.only in instance.title and (row.search == TIMEOUT or not args.timeouts_only):
                rows.append(measure(instance, args, Path(workdir), misses))
                print(" | ".join(cell(rows[-1][c]) for c in COLUMNS), flush=True)
    write_tables(rows, args, misses, load)


def write_tables(rows: list[dict[str, object]], args: argparse.Namespace, misses: Path,
                 load: float) -> None:
    """``--output``.csv and .md under ``--out``."""
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / f"{args.output}.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    import stormpy  # noqa: PLC0415 - only for the version line
    lines = [f"# Our verdicts and Storm's qualitative analysis ({len(rows)} instances)", "",
             f"stormpy {stormpy.__version__}, Python {platform.python_version()}, "
             f"{platform.machine()}, {os.cpu_count()} CPUs, load average {load:.1f} at the "
             f"start; Storm's limit {args.storm_timeout:g} s, ours {args.timeout:g} s (symbolic "
             f"{args.symbolic_timeout or args.timeout:g} s); "
             f"generated by experiments/storm_verdicts.py.", "", *summary(rows, misses), "",
             "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(cell(r[c]) for c in COLUMNS) + " |" for r in rows]
    (args.out / f"{args.output}.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_rows(path: Path) -> list[dict[str, object]]:
    """The rows of an earlier run's CSV (True/False as booleans), the derived column
    ``storm_misses`` recomputed."""
    def value(text: str) -> object:
        return {"True": True, "False": False}.get(text, text)
    with open(path, encoding="utf-8") as f:
        rows = [{k: value(v) for k, v in r.items()} for r in csv.DictReader(f)]
    for r in rows:
        r["storm_misses"] = miss_kind(r["ours"], r["storm_search"])
    return rows

if __name__ == "__main__":
    main()
