"""Witness controllers before and after post-processing (issue 18), on every YES instance.

Instances: the Table 1 rows on our PRISM models (``table1_rows.csv``, column ``prism_args``)
and the third-party PRISM files with reachability or reach-avoid properties, the CAV'21
gridstorm instances among them (``tests/test_storm_verdicts.py``, ``ROWS`` with our answer
YES).  For each, in subprocesses with ``--timeout`` (explicit engine):

1. ``almostsure check ... --raw-controller --controller U.json --json``: the extracted
   controller (uniform over every allowed action) and its JSON size;
2. ``almostsure check ... --controller C.json --json``: the output controller (deterministic
   if the checker accepts it, else weighted; minimised) and ``controller_sizes``;
3. for reachability objectives, ``almostsure simulate MODEL X.json --steps 200 --runs 1000
   --seed 1`` on both: the fraction of runs that reach the target within 200 steps and the
   mean steps to it.

Writes ``results/controllers.csv`` and ``results/controllers.md`` (medians over the rows).

    python -m experiments.controllers [--timeout 120] [--only TEXT] [--skip-slow] [--runs 1000]
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import os
import platform
import re
import shlex
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
EXTERNAL = ROOT.parent / "shared" / "external-models"
TOOL = [sys.executable, "-m", "almostsure"]
COLUMNS = ["instance", "objective", "verdict", "uniform", "weighted", "deterministic",
           "minimised", "randomised_nodes", "kind", "deterministic_found", "json_uniform_bytes",
           "json_output_bytes", "reach_uniform", "steps_uniform", "reach_output",
           "steps_output", "check_s", "peak_rss_mb", "note"]


def table1_instances() -> list[tuple[str, list[str], bool]]:
    """(name, model and objective arguments, reachability?) of the Table 1 rows."""
    rows = csv.DictReader((HERE / "table1_rows.csv").open(encoding="utf-8"))
    out = []
    for row in rows:
        if row["prism_args"]:
            out.append((f"T1 {row['case_study']} {row['row']}", shlex.split(row["prism_args"]),
                        False))
    return out


def external_instances(skip_slow: bool) -> list[tuple[str, list[str], bool]]:
    """The third-party reachability rows we answer YES (``test_storm_verdicts.ROWS``)."""
    from tests.test_storm_verdicts import ROWS  # needs stormpy, as the tests do
    out = []
    for row in ROWS:
        if row.ours is not True or (skip_slow and row.slow):
            continue
        args = [str(EXTERNAL / row.file), "--prop", row.prop, *row.options]
        if row.constants:
            args += ["--const", row.constants]
        out.append((f"{row.file}[{row.constants}]", args, True))
    return out


def run(argv: list[str], timeout: float) -> tuple[int, str, str]:
    try:
        done = subprocess.run(["nice", "-n", "10", *TOOL, *argv], capture_output=True,
                              text=True, cwd=ROOT, timeout=timeout + 30)
    except subprocess.TimeoutExpired:
        return -1, "", "timeout"
    return done.returncode, done.stdout, done.stderr


SIM = re.compile(r"(\d+) of (\d+) runs reached the target \(([0-9.]+)\)(?:; mean steps to it "
                 r"([0-9.]+))?")


def simulate(args: list[str], controller: Path, runs: int, timeout: float
             ) -> tuple[float | None, float | None]:
    """(fraction reaching the target within 200 steps, mean steps to it)."""
    model, rest = args[0], args[1:]
    code, out, _ = run(["simulate", model, str(controller), *rest, "--steps", "200",
                        "--runs", str(runs), "--seed", "1", "--timeout", str(timeout)], timeout)
    match = SIM.search(out)
    if code != 0 or match is None:
        return None, None
    return float(match.group(3)), (float(match.group(4)) if match.group(4) else None)


def measure(name: str, args: list[str], reach: bool, timeout: float, runs: int,
            work: Path) -> dict:
    record: dict = {"instance": name, "objective": "reach" if reach else "parity/LTL",
                    "note": ""}
    raw, out = work / "uniform.json", work / "output.json"
    for path in (raw, out):
        path.unlink(missing_ok=True)
    base = [*args, "--json", "--quiet", "--timeout", str(timeout)]
    code, text, err = run(["check", *base, "--raw-controller", "--controller", str(raw)],
                          timeout)
    if code not in (0, 1):
        record["note"] = f"uniform: exit {code} {err.strip()[-80:]}"
        return record
    uniform = json.loads(text)
    record["verdict"] = uniform["verdict"]
    if not uniform["verdict"]:
        record["note"] = "NO"
        return record
    code, text, err = run(["check", *base, "--controller", str(out)], timeout)
    if code != 0:
        record["note"] = f"output: exit {code} {err.strip()[-80:]}"
        return record
    result = json.loads(text)
    sizes = result["controller_sizes"] or {}
    record.update({key: sizes.get(key) for key in ("uniform", "weighted", "deterministic",
                                                  "minimised", "randomised_nodes")})
    record.update(kind=result["controller_kind"],
                  deterministic_found=result["controller_kind"] == "deterministic",
                  json_uniform_bytes=raw.stat().st_size, json_output_bytes=out.stat().st_size,
                  check_s=round(result["times_s"].get("check", 0.0), 3),
                  peak_rss_mb=result["peak_rss_mb"])
    record["reach_output"], record["steps_output"] = simulate(args, out, runs, timeout)
    if record["reach_output"] is not None or reach:      # a reachability objective
        record["objective"] = "reach"
        record["reach_uniform"], record["steps_uniform"] = simulate(args, raw, runs, timeout)
    return record


def median(values: list[float]) -> str:
    values = [v for v in values if v is not None]
    return f"{statistics.median(values):g}" if values else "-"


def write(records: list[dict], out: Path, args: argparse.Namespace) -> None:
    out.mkdir(exist_ok=True)
    with (out / "controllers.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(records)
    for r in records:
        if r.get("kind") == "deterministic" and r.get("randomised_nodes") is None:
            r["randomised_nodes"] = 0           # rows of a run before the column existed
    yes = [r for r in records if r.get("minimised")]
    reach = [r for r in yes if r["objective"] == "reach" and r.get("reach_output") is not None]
    lines = ["# Witness controllers before and after post-processing", "",
             f"{datetime.date.today()}, {platform.processor() or platform.machine()}, "
             f"Python {platform.python_version()}; explicit engine, `--timeout "
             f"{args.timeout:g}`, simulations `--steps 200 --runs {args.runs} --seed 1`.  "
             "The machine was shared with other jobs (2 cores, 4 agents): times are "
             "indicative only.  Regenerate with `python -m experiments.controllers`.", "",
             f"{len(yes)} YES instances with a controller; medians: uniform "
             f"{median([r['uniform'] for r in yes])} nodes, deterministic "
             f"{median([r['deterministic'] for r in yes])}, output (minimised) "
             f"{median([r['minimised'] for r in yes])}; ratio uniform/output "
             f"{median([r['uniform'] / r['minimised'] for r in yes])}; JSON "
             f"{median([r['json_uniform_bytes'] for r in yes])} -> "
             f"{median([r['json_output_bytes'] for r in yes])} bytes.  Deterministic "
             f"controller accepted on {sum(bool(r['deterministic_found']) for r in yes)} of "
             f"{len(yes)}.", "",
             f"Reachability instances ({len(reach)}): median fraction of runs reaching the "
             f"target within 200 steps {median([r['reach_uniform'] for r in reach])} "
             f"(uniform) -> {median([r['reach_output'] for r in reach])} (output); "
             f"at least 0.99 with the output controller on "
             f"{sum(r['reach_output'] >= 0.99 for r in reach)} of {len(reach)}.", "",
             "PAYNT: not installed on this machine (`pip show paynt`: not found; not in "
             "/work/.library/env/machines/python.md), so there is no PAYNT column.", "",
             "Notes.  `-` in a simulation column: not a reachability objective, or the 1000 "
             "runs did not finish within the time limit (the simulator tracks the belief "
             "support at every step).  The peak memory of the check is in "
             "`check_memory.md`.  The issue's rover model (a RockSample variant of 3,241 "
             "states) is not among the files here; the RockSample-like rows are the Table 1 "
             "RS rows and gridstorm rocks2/rocks3.  Where the deterministic controller is "
             "rejected, the output randomises the nodes of its bad bottom SCCs only "
             "(`randomised nodes`).", "",
             "Columns: nodes of the extracted (uniform) controller (the weighted one has the "
             "same graph), of the deterministic candidate (trimmed), of the output "
             "(minimised), and how many output nodes play more than one action.", "",
             "| instance | uniform | det. | output | randomised nodes | kind | JSON bytes "
             "(uniform -> output) | reach 200 (uniform -> output) | mean steps (uniform -> "
             "output) | note |",
             "|---|---:|---:|---:|---:|---|---|---|---|---|"]
    for r in records:
        def cell(key: str) -> str:
            value = r.get(key)
            return "-" if value is None else str(value)
        lines.append(f"| {r['instance']} | {cell('uniform')} | {cell('deterministic')} | "
                     f"{cell('minimised')} | {cell('randomised_nodes')} | {cell('kind')} | "
                     f"{cell('json_uniform_bytes')} -> "
                     f"{cell('json_output_bytes')} | {cell('reach_uniform')} -> "
                     f"{cell('reach_output')} | {cell('steps_uniform')} -> "
                     f"{cell('steps_output')} | {r.get('note', '')} |")
    (out / "controllers.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def _previous(path: Path) -> list[dict]:
    """The records of an earlier run (numbers as numbers, empty cells as None)."""
    if not path.exists():
        return []
    out = []
    for row in csv.DictReader(path.open(encoding="utf-8")):
        record: dict = {}
        for key, text in row.items():
            if text == "":
                record[key] = None
            elif text in ("True", "False"):
                record[key] = text == "True"
            else:
                try:
                    record[key] = float(text) if "." in text else int(text)
                except ValueError:
                    record[key] = text
        record["note"] = record.get("note") or ""
        out.append(record)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--only", action="append", default=[])
    parser.add_argument("--skip-slow", action="store_true")
    parser.add_argument("--groups", default="table1,external")
    parser.add_argument("--out", type=Path, default=HERE / "results")
    parser.add_argument("--merge", action="store_true",
                        help="replace the selected rows in the existing controllers.csv and "
                             "keep the others")
    args = parser.parse_args()
    instances = []
    if "table1" in args.groups:
        instances += table1_instances()
    if "external" in args.groups:
        instances += external_instances(args.skip_slow)
    if args.only:
        instances = [i for i in instances if any(o.lower() in i[0].lower() for o in args.only)]
    records = _previous(args.out / "controllers.csv") if args.merge else []
    with tempfile.TemporaryDirectory() as tmp:
        for name, argv, reach in instances:
            record = measure(name, argv, reach, args.timeout, args.runs, Path(tmp))
            print(json.dumps(record), flush=True)
            at = [i for i, r in enumerate(records) if r["instance"] == name]
            if at:
                records[at[0]] = record
            else:
                records.append(record)
            write(records, args.out, args)
    os.sync()


if __name__ == "__main__":
    main()
