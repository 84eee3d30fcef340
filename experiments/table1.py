"""Table 1 of the seed paper: both engines, on the paper's PPS files and on our PRISM models.

Every row of ``table1_rows.csv`` (the 43 rows of the paper's Table 1) is run with every engine
of ``--engines`` on every input of ``--inputs``: ``pps``, the authors' file
(``shared/external-models/pps-icra15/``), and ``prism``, our PRISM model of the case study
with its objective (column ``prism_args``: the model, then ``--props``/``--property``,
``--const`` or ``--parity``; empty where ``models/prism`` has no model of the row yet).  Each
run is ``almostsure check ... --json`` in its own subprocess with a time and a memory limit
(``runner.py``), ``--repeat`` times; the tables report medians.

Writes, under ``--out`` (default ``results/``): ``table1.csv`` (one line per row, input and
engine), ``table1.md`` (times and verdicts, totals, sizes) and ``table1_time_vs_size.png``
(time against product size, log-log).  An engine may carry a belief layout:
``--engines explicit,symbolic:full``; ``antichain`` is ``symbolic:antichain``, the layout for
reachability and Buchi objectives: on the rows whose objective needs the general pipeline
the tool refuses it and the cell says ``n/a``.

    python -m experiments.table1 [--timeout 60] [--memory-mb 8000] [--repeat 3] [--jobs N]
        [--dask ADDRESS] [--rows TEXT ...] [--engines explicit,symbolic,antichain]
        [--inputs pps,prism] [--out DIR]
"""

from __future__ import annotations

import argparse
import csv
import datetime
import os
import platform
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent

from experiments import plot
from experiments.runner import ROOT, Job, Outcome, add_arguments, executor_from_args, run_jobs

ROWS_FILE = HERE / "table1_rows.csv"
PPS_DIR = ROOT.parent / "shared" / "external-models" / "pps-icra15"
INPUTS = ("pps", "prism")
NO_MODEL = "no PRISM model"
NOT_APPLICABLE = "n/a"
"""The cell of a layout that does not apply to the row's objective."""
REFUSALS = ("error: the antichain layout solves reachability and Buchi objectives",)
"""How the tool refuses a layout for an objective (symbolic/solver.py, NotApplicable)."""
ALIASES = {"antichain": "symbolic:antichain"}
"""Engine names that stand for an engine with a layout."""
PLOT_NAME = "table1_time_vs_size.png"
SIZES = ("states", "parity_states", "reduced_states", "supports", "max_support",
         "product_states", "bdd_peak_nodes")
"""``states`` is the model's (as Storm builds it); ``parity_states`` the POMDP solved (with
the automaton and the losing sink), the paper's |S|."""
COLUMNS = ["case_study", "row", "paper_time_s", "input", "engine", "status", "verdict",
           "time_s", "solver_s", "wall_s", "ratio_ours_paper", "ratio_symbolic_explicit",
           "verdicts_agree", *SIZES, "controller_nodes", "controller_checked", "method",
           "peak_rss_mb", "runs", "command"]

Row = dict[str, str]
Record = dict[str, Any]


# ---- rows and jobs ---------------------------------------------------------------------------


def load_rows(filters: Sequence[str] = ()) -> list[Row]:
    """The rows of ``table1_rows.csv`` whose "case study row" or file contains one of
    ``filters`` (case-insensitive; all rows if none)."""
    rows = list(csv.DictReader(ROWS_FILE.open(encoding="utf-8")))
    wanted = [f.lower() for f in filters]
    return [r for r in rows if not wanted or any(
        w in f"{r['case_study']} {r['row']}".lower() or w in r["file"].lower() for w in wanted)]


def split_engine(spec: str) -> tuple[str, str | None]:
    """``symbolic:full`` -> (``symbolic``, ``full``); ``explicit`` -> (``explicit``, None);
    an alias (:data:`ALIASES`) as what it stands for."""
    engine, _, layout = ALIASES.get(spec, spec).partition(":")
    return engine, layout or None


def make_job(row: Row, source: str, spec: str, args: argparse.Namespace) -> Job | None:
    """The job of ``row`` on input ``source`` with engine ``spec`` (None: no PRISM model)."""
    if source == "pps":
        model, options = PPS_DIR / row["file"], []
    elif row["prism_args"]:
        first, *options = shlex.split(row["prism_args"])
        model = ROOT / first
    else:
        return None
    engine, layout = split_engine(spec)
    return Job(f"{row['case_study']} {row['row']} {source}", model, tuple(options), engine,
               layout, args.timeout, args.memory_mb)


def plan(rows: Sequence[Row], args: argparse.Namespace) -> list[tuple[int, str, str, Job | None]]:
    """(row index, input, engine, job) for every cell of the table, row by row."""
    return [(i, source, spec, make_job(row, source, spec, args))
            for i, row in enumerate(rows) for source in args.inputs for spec in args.engines]


# ---- records ---------------------------------------------------------------------------------


def status_text(outcome: Outcome | None, args: argparse.Namespace) -> str:
    """``ok``, ``timeout (60 s)``, ``memory (8000 MB)``, ``error: ...``, no PRISM model or
    n/a (the layout does not apply to the objective)."""
    if outcome is None:
        return NO_MODEL
    if outcome.status.startswith(REFUSALS):
        return NOT_APPLICABLE
    return {"timeout": f"timeout ({args.timeout:g} s)",
            "memory": f"memory ({args.memory_mb} MB)"}.get(outcome.status, outcome.status)


def record(row: Row, source: str, spec: str, outcome: Outcome | None,
           args: argparse.Namespace) -> Record:
    """One line of table1.csv (ratios and agreement are filled in by :func:`compare`)."""
    rec: Record = {"case_study": row["case_study"], "row": row["row"],
                   "paper_time_s": float(row["paper_time_s"]), "input": source, "engine": spec,
                   "status": status_text(outcome, args)}
    if outcome is None:
        return rec
    rec["command"] = shlex.join([_shown_path(outcome.job.model), *outcome.job.args])
    if not outcome.ok or outcome.result is None:
        return rec
    result = outcome.result
    rec.update({key: result.get(key) for key in (*SIZES, "verdict", "controller_nodes",
                                                  "controller_checked", "method")})
    rec.update(time_s=outcome.time_s, solver_s=outcome.solver_s, wall_s=outcome.wall_s,
               peak_rss_mb=outcome.peak_rss_mb, runs=outcome.runs,
               ratio_ours_paper=_ratio(outcome.time_s, rec["paper_time_s"]))
    return rec


def _shown_path(path: Path) -> str:
    """``path`` relative to the repository (``../shared/...`` beside it) if it is inside."""
    for base, prefix in ((ROOT, ""), (ROOT.parent, "../")):
        if path.is_relative_to(base):
            return prefix + str(path.relative_to(base))
    return str(path)


def _ratio(a: float | None, b: float | None) -> float | None:
    return round(a / b, 4) if a is not None and b else None


def compare(records: list[Record]) -> None:
    """Fill in ratio_symbolic_explicit (against explicit on the same row and input) and
    verdicts_agree (over all inputs and engines of the row)."""
    by_row: dict[tuple[str, str], list[Record]] = {}
    for rec in records:
        by_row.setdefault((rec["case_study"], rec["row"]), []).append(rec)
    for group in by_row.values():
        verdicts = {rec["verdict"] for rec in group if rec.get("verdict") is not None}
        explicit = {rec["input"]: rec.get("time_s") for rec in group if rec["engine"] == "explicit"}
        for rec in group:
            rec["verdicts_agree"] = len(verdicts) <= 1 if verdicts else None
            if rec["engine"] != "explicit":
                rec["ratio_symbolic_explicit"] = _ratio(rec.get("time_s"),
                                                        explicit.get(rec["input"]))


def run_table(rows: Sequence[Row], args: argparse.Namespace) -> list[Record]:
    """Run every cell of the table; its records, in table order."""
    cells = plan(rows, args)
    jobs = [job for *_, job in cells if job is not None]
    executor = executor_from_args(args)
    try:
        outcomes = iter(run_jobs(jobs, args.repeat, executor))
    finally:
        executor.close()
    records = [record(rows[i], source, spec, next(outcomes) if job else None, args)
               for i, source, spec, job in cells]
    compare(records)
    return records


# ---- output ----------------------------------------------------------------------------------


def write_csv(records: Sequence[Record], path: Path) -> None:
    """table1.csv: one line per row, input and engine."""
    with path.open("w", newline="", encoding="utf-8") as out:
        writer = csv.DictWriter(out, COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows({key: rec.get(key, "") for key in COLUMNS} for rec in records)


def _cell(value: Any) -> str:
    """A Markdown table cell."""
    if value is None or value == "":
        return "-"
    if isinstance(value, bool):
        return "YES" if value else "NO"
    if isinstance(value, float):
        return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"
    return str(value).replace("|", "\\|")


def _time_cell(rec: Record) -> str:
    """The time of a record, or why there is none (errors are footnoted)."""
    if rec.get("time_s") is not None:
        return _cell(rec["time_s"])
    return "error" if rec["status"].startswith("error") else rec["status"]


def _verdict_cell(group: Sequence[Record]) -> str:
    """The row's verdict, or DISAGREE with every verdict."""
    done = [rec for rec in group if rec.get("verdict") is not None]
    if not done:
        return "-"
    if all(rec["verdicts_agree"] for rec in done):
        return _cell(done[0]["verdict"])
    return "**DISAGREE** " + ", ".join(f"{r['input']}/{r['engine']} {_cell(r['verdict'])}"
                                      for r in done)


def _table(header: Sequence[str], lines: Sequence[Sequence[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(line) + " |" for line in lines)]


def _groups(records: Sequence[Record]) -> list[list[Record]]:
    """The records row by row, in table order."""
    groups: dict[tuple[str, str], list[Record]] = {}
    for rec in records:
        groups.setdefault((rec["case_study"], rec["row"]), []).append(rec)
    return list(groups.values())


def times_table(records: Sequence[Record], args: argparse.Namespace) -> list[str]:
    """One line per row: paper time, our time per input and engine, verdict, ratios."""
    cells = [(source, spec) for source in args.inputs for spec in args.engines]
    others = [spec for spec in args.engines if spec != "explicit"]
    ratios = [(source, spec) for source in args.inputs for spec in others
              if "explicit" in args.engines]
    header = ["case study", "row", "paper s", *(f"{s} {e} s" for s, e in cells), "verdict",
              *(f"{e}/explicit {s}" for s, e in ratios),
              *(f"{e} pps/paper" for e in args.engines if "pps" in args.inputs)]
    lines = []
    for group in _groups(records):
        at = {(rec["input"], rec["engine"]): rec for rec in group}
        lines.append([group[0]["case_study"], group[0]["row"], _cell(group[0]["paper_time_s"]),
                      *(_time_cell(at[c]) for c in cells), _verdict_cell(group),
                      *(_cell(at[c].get("ratio_symbolic_explicit")) for c in ratios),
                      *(_cell(at["pps", e].get("ratio_ours_paper"))
                        for e in args.engines if "pps" in args.inputs)])
    return _table(header, lines)


def sizes_table(records: Sequence[Record], args: argparse.Namespace) -> list[str]:
    """One line per row and input: sizes (from the first engine that reports each) and the
    largest peak RSS over the engines."""
    header = ["case study", "row", "input", *(s.replace("_", " ") for s in SIZES),
              "controller nodes", "peak RSS MB"]
    lines = []
    for group in _groups(records):
        for source in args.inputs:
            recs = [rec for rec in group if rec["input"] == source]
            if recs[0]["status"] == NO_MODEL:
                continue
            first = {key: next((r[key] for r in recs if r.get(key) is not None), None)
                     for key in (*SIZES, "controller_nodes")}
            rss = max((r["peak_rss_mb"] for r in recs if r.get("peak_rss_mb")), default=None)
            lines.append([recs[0]["case_study"], recs[0]["row"], source,
                          *(_cell(first[key]) for key in (*SIZES, "controller_nodes")),
                          _cell(rss)])
    return _table(header, lines)


def totals(records: Sequence[Record], args: argparse.Namespace) -> list[str]:
    """Per input and engine: rows solved, timeouts and the other failures, total times."""
    lines = []
    for source in args.inputs:
        for spec in args.engines:
            recs = [r for r in records if (r["input"], r["engine"]) == (source, spec)
                    and r["status"] not in (NO_MODEL, NOT_APPLICABLE)]
            solved = [r for r in recs if r.get("time_s") is not None]
            timeouts = len([r for r in recs if r["status"].startswith("timeout")])
            lines.append([source, spec, f"{len(solved)} of {len(recs)}", str(timeouts),
                          str(len(recs) - len(solved) - timeouts),
                          f"{sum(r['solver_s'] for r in solved):.2f}",
                          f"{sum(r['time_s'] for r in solved):.2f}",
                          f"{sum(r['paper_time_s'] for r in solved):.1f}"])
    return _table(["input", "engine", "solved", "timeouts", "other failures", "solver s",
                   "total s", "paper s (same rows)"], lines)


def footnotes(records: Sequence[Record]) -> list[str]:
    """The error messages (with the cells that gave each), and the rows whose verdicts
    disagree."""
    errors: dict[str, list[str]] = {}
    for r in records:
        if r["status"].startswith("error"):
            errors.setdefault(r["status"], []).append(
                f"{r['case_study']} {r['row']} {r['input']}/{r['engine']}")
    notes = [f"- {_cell(message)}: {', '.join(cells)}" for message, cells in errors.items()]
    disagree = sorted({f"{r['case_study']} {r['row']}" for r in records
                       if r.get("verdicts_agree") is False})
    if disagree:
        notes.insert(0, "- **Verdicts disagree** on: " + ", ".join(disagree))
    return ["", "Errors and disagreements:", "", *notes] if notes else []


def write_markdown(records: Sequence[Record], args: argparse.Namespace, path: Path,
                   wall: float, load: float) -> None:
    """table1.md: how it was run, the totals, the times and verdicts, the sizes."""
    rows = len(_groups(records))
    lines = [
        f"# Table 1: {', '.join(args.engines)} on {', '.join(args.inputs)} ({rows} rows)", "",
        f"`{args.command_line}` on {datetime.date.today()}: median of "
        f"{args.repeat} run(s) per cell, each `almostsure check ... --json` in its own "
        f"subprocess (time limit {args.timeout:g} s, memory limit {args.memory_mb} MB), "
        f"{'Dask ' + args.dask if args.dask else f'{args.jobs} job(s) at a time'}; Python "
        f"{platform.python_version()}, {platform.machine()}, {os.cpu_count()} CPUs, load "
        f"average {load:.1f} at the start; wall time {wall:.0f} s.", "",
        "Times (s) are the tool's own total (parsing included, Python start-up not); solver s "
        "(totals, plot, `table1.csv`) leaves out parsing. pps: the authors' file of the row; "
        f"prism: our PRISM model with its objective (`table1_rows.csv`, column prism_args; \"{NO_MODEL}\" "
        f"where there is none yet; \"{NOT_APPLICABLE}\" where the engine's layout does not "
        "apply to the row's objective: antichain, whose layout solves reachability and Buchi "
        "objectives only). verdict: YES/NO if every cell that finished agrees. "
        "symbolic/explicit, antichain/explicit: time ratios on the same input; pps/paper: "
        "our time over the "
        "paper's. Every cell in `table1.csv`, with the exact command.", "",
        "## Totals", "", *totals(records, args), "",
        "## Times and verdicts", "", *times_table(records, args), *footnotes(records), "",
        "## Sizes", "", "As reported by `--json` (the product of an LTL objective for prism "
        "inputs, so not the paper's |S| for Maze and Hallway: see tests/test_case_studies.py).",
        "", *sizes_table(records, args), "",
        f"![time against product size]({PLOT_NAME})", ""]
    path.write_text("\n".join(lines), encoding="utf-8")


# ---- command line ----------------------------------------------------------------------------


def _list(choices: Sequence[str] | None = None):
    """An argparse type: a comma-separated list (checked against ``choices``)."""
    def parse(text: str) -> list[str]:
        items = [item.strip() for item in text.split(",") if item.strip()]
        bad = [i for i in items if choices and i not in choices]
        if bad or not items:
            raise argparse.ArgumentTypeError(f"expected a list of {', '.join(choices or [])}")
        return items
    return parse


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    parser.add_argument("--rows", action="append", default=[], metavar="TEXT",
                        help="only rows whose 'case study row' or file contains TEXT "
                             "(repeatable)")
    parser.add_argument("--engines", type=_list(), default=["explicit", "symbolic", "antichain"],
                        help="engines, comma-separated; ENGINE:LAYOUT passes --layout, "
                             "antichain is symbolic:antichain (default "
                             "explicit,symbolic,antichain)")
    parser.add_argument("--inputs", type=_list(INPUTS), default=list(INPUTS),
                        help="pps (the authors' files), prism (our models); default both")
    parser.add_argument("--out", type=Path, default=HERE / "results",
                        help="output folder (default experiments/results)")
    return parser.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    args.command_line = shlex.join(["python", "experiments/table1.py",
                                    *(sys.argv[1:] if argv is None else argv)])
    if "pps" in args.inputs and not PPS_DIR.is_dir():
        sys.exit(f"table1: {PPS_DIR} not found (shared/external-models next to the repository)")
    rows = load_rows(args.rows)
    if not rows:
        sys.exit("table1: no row matches --rows")
    load, start = os.getloadavg()[0], time.perf_counter()
    records = run_table(rows, args)
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(records, args.out / "table1.csv")
    write_markdown(records, args, args.out / "table1.md", time.perf_counter() - start, load)
    plot.time_vs_size(records, args.out / PLOT_NAME,
                      title=f"Table 1: solver time against product size ({len(rows)} rows)")


if __name__ == "__main__":
    main()
