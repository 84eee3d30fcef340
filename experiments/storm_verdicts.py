"""Our verdicts next to Storm's qualitative analysis on the third-party PRISM POMDPs.

Runs every row of tests/test_storm_verdicts.py (``ROWS``: file, constants, reachability or
reach-avoid property), slow rows included: our explicit and symbolic engines through the
command line in a subprocess each (``almostsure check ... --json``, with ``--timeout``; a
Storm YES with one of our NOs stops the script, naming the row), then Storm in a forked
process with a wall-clock limit: the exact maximal probability on the fully observable MDP,
and the iterative policy search ``analyze_for_initial_states`` with the initial belief
support queried in the winning region it leaves.  Unlike the tests, the search also runs on
the rows pinned as ``timeout``: this script is where "does not finish within a minute" is
measured.  The two tools run one after the other, so the times do not disturb each other;
``storm_search_s`` counts Storm's build of the model, the canonic form and the preparation
too, ``ours_s`` the whole subprocess.
Writes ``results/storm_verdicts.csv`` and ``.md``; the last column says whether everything
observed equals the pinned row.  Needs a Python with stormpy (and pytest, for the import).

    python experiments/storm_verdicts.py [--storm-timeout 60] [--timeout 600] [--only TEXT]
    python experiments/storm_verdicts.py --timeouts-only --storm-timeout 300 \
        --output storm_verdicts_timeouts_300s
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from test_storm_verdicts import (CAV21_STORM_LOG, REFUSED, ROWS, STORM_MISSES,  # noqa: E402
                                 TIMEOUT, Row, StormRun, storm_answers, storm_path)

from runner import TIMEOUT as RUN_TIMEOUT, Job, run_check  # noqa: E402

MODELS = ROOT.parent / "shared" / "external-models"
RESULTS = HERE / "results"
COLUMNS = ["file", "constants", "property", "source", "states", "ours", "controller_checked",
           "ours_s", "ours_symbolic", "ours_symbolic_s", "storm_states", "storm_search",
           "storm_region", "storm_search_s", "storm_mdp", "prism_result", "cav21_storm_log_s",
           "storm_misses", "as_pinned"]


def ours(row: Row, timeout: float, engine: str | None = None) -> tuple[dict | None, float, str]:
    """Our CLI in a subprocess (runner.py, no memory limit) with ``engine`` (None: the
    explicit default): (result object or None, seconds, status)."""
    constants = ("--const", row.constants) if row.constants else ()
    job = Job(row.file, MODELS / row.file, ("--prop", row.prop, *row.options, *constants),
              engine=engine, timeout_s=timeout, memory_mb=None)
    run = run_check(job)
    status = f"timeout ({timeout:g} s)" if run.status == RUN_TIMEOUT else run.status
    return run.result, run.wall_s, status


def measure(row: Row, args: argparse.Namespace, workdir: Path) -> dict[str, object]:
    result, seconds, status = ours(row, args.timeout)
    symbolic, symbolic_s, symbolic_status = ours(row, args.symbolic_timeout or args.timeout,
                                                 "symbolic")
    storm = StormRun(storm_path(MODELS, row, workdir), row, True, args.storm_timeout).result()
    search, region = storm_answers(storm)
    verdict = result["verdict"] if result else status
    symbolic_verdict = symbolic["verdict"] if symbolic else symbolic_status
    for name, answer in (("explicit", verdict), ("symbolic", symbolic_verdict)):
        if search is True and answer is False:
            raise SystemExit(f"storm_verdicts.py: Storm's search wins on {row.id} and our "
                             f"{name} engine says NO: a bug in almostsure")
    pinned = (verdict == row.ours and storm.get("mdp") == row.mdp
              and (search, region) == (row.search, row.region))
    log = CAV21_STORM_LOG.get((row.file, row.constants))
    return {
        "file": row.file, "constants": row.constants, "property": row.prop,
        "source": row.source, "states": result["states"] if result else "",
        "ours": verdict, "controller_checked": result["controller_checked"] if result else "",
        "ours_s": f"{seconds:.2f}", "ours_symbolic": symbolic_verdict,
        "ours_symbolic_s": f"{symbolic_s:.2f}", "storm_states": storm.get("storm_states", ""),
        "storm_search": search if search != REFUSED else "refused: " + storm.get("error", ""),
        "storm_region": "" if region is None else region,
        "storm_search_s": f"{storm['search_s']:.2f}" if "search_s" in storm else
        (f">{args.storm_timeout:g}" if search == TIMEOUT else ""),
        "storm_mdp": storm.get("mdp", storm.get("error", "")),
        "prism_result": row.prism[0] if row.prism else "",
        "cav21_storm_log_s": f"yes, {log:g}" if log is not None else "",
        "storm_misses": "yes" if row.id in STORM_MISSES else "",
        "as_pinned": pinned,
    }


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
    parser.add_argument("--timeouts-only", action="store_true",
                        help="only the rows pinned as timeout (to try a longer limit)")
    parser.add_argument("--output", default="storm_verdicts",
                        help="file name stem under results/ (default storm_verdicts)")
    args = parser.parse_args()
    rows = []
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as workdir:
        for row in ROWS:
            if args.only in row.file and (row.search == TIMEOUT or not args.timeouts_only):
                rows.append(measure(row, args, Path(workdir)))
                print(" | ".join(cell(rows[-1][c]) for c in COLUMNS), flush=True)
    RESULTS.mkdir(exist_ok=True)
    with open(RESULTS / f"{args.output}.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    import stormpy  # noqa: PLC0415 - only for the version line
    lines = [f"# Our verdicts and Storm's qualitative analysis ({len(rows)} instances)", "",
             f"stormpy {stormpy.__version__}, Python {platform.python_version()}, "
             f"{platform.machine()}, {os.cpu_count()} CPUs, load average {load:.1f} at the "
             f"start; Storm's limit {args.storm_timeout:g} s, ours {args.timeout:g} s (symbolic "
             f"{args.symbolic_timeout or args.timeout:g} s); "
             f"generated by experiments/storm_verdicts.py.", "",
             "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(cell(r[c]) for c in COLUMNS) + " |" for r in rows]
    (RESULTS / f"{args.output}.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
