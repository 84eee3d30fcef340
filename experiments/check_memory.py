"""Peak memory of the independent check against the solver's (issue 18, item 3).

For each instance, three runs of ``almostsure check ... --json`` in fresh processes (explicit
engine): ``--no-check`` (the solver and the controller extraction alone), the default (the
post-processed controller: the deterministic candidate is checked, then the minimised one) and
``--raw-controller`` (the extracted, uniform controller checked as it is: the largest product
chain).  ``peak_rss_mb`` is the process's VmHWM.  Writes ``results/check_memory.md``.

    python -m experiments.check_memory [--timeout 300]
"""

from __future__ import annotations

import argparse
import datetime
import json
import shlex
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
EXTERNAL = ROOT.parent / "shared" / "external-models"
CAV21 = 'Pmax=? ["notbad" U "goal"]'
INSTANCES = [
    ("gridstorm avoid N=6,RADIUS=3",
     [str(EXTERNAL / "gridstorm-cav21/avoid.nm"), "--const", "N=6,RADIUS=3", "--prop", CAV21]),
    ("gridstorm obstacle N=8",
     [str(EXTERNAL / "gridstorm-cav21/obstacle.nm"), "--const", "N=8", "--prop", CAV21]),
    ("T1 RS[4,3] capacity 4", shlex.split(
        "models/prism/rocksample4_3_4.prism --parity '(start | \"penalty\") ? 1 : 2'")),
    ("T1 Maze B rec. and avoid.", shlex.split(
        "models/prism/mazeB.prism --props models/prism/maze.props --property recurrence_avoid")),
    ("T1 Maze A coverage", shlex.split(
        "models/prism/mazeA.prism --props models/prism/maze.props --property coverage")),
]
MODES = {"solver (--no-check)": ["--no-check"], "default": [],
         "--raw-controller": ["--raw-controller"]}


def peak(args: list[str], extra: list[str], timeout: float) -> tuple[float | None, str]:
    try:
        done = subprocess.run(["nice", "-n", "10", sys.executable, "-m", "almostsure",
                               "check", *args, "--json", "--quiet", "--timeout", str(timeout),
                               *extra], capture_output=True, text=True, cwd=ROOT,
                              timeout=timeout + 30)
    except subprocess.TimeoutExpired:
        return None, "timeout"
    if done.returncode != 0:
        return None, f"exit {done.returncode}"
    result = json.loads(done.stdout)
    return result["peak_rss_mb"], f"{result['controller_output_nodes']} nodes"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout", type=float, default=300.0)
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args()
    lines = ["# Peak memory of the check", "",
             f"{datetime.date.today()}; peak resident memory (MB) of `almostsure check` in a "
             "fresh process, explicit engine.  The machine was shared with other jobs (memory "
             "is not affected by the load, times would be).  Regenerate with "
             "`python -m experiments.check_memory`.", "",
             "| instance | " + " | ".join(MODES) + " | default / solver | raw / solver |",
             "|---|" + "---:|" * (len(MODES) + 2)]
    for name, argv in INSTANCES:
        cells, peaks = [], []
        for extra in MODES.values():
            value, what = peak(argv, extra, args.timeout)
            peaks.append(value)
            cells.append("-" if value is None else f"{value:.0f} ({what})")
        ratios = ["-" if None in (p, peaks[0]) else f"{p / peaks[0]:.2f}" for p in peaks[1:]]
        lines.append(f"| {name} | " + " | ".join(cells + ratios) + " |")
        print(lines[-1], flush=True)
    lines += ["", "Before issue 18 the checker kept the product chain in Python lists and a "
              "per-node table of upd over every observation: avoid N=6,RADIUS=3 needed "
              "1,444 MB with the extracted controller (measured on this machine the same "
              "day), 5.3 times the solver's 272 MB."]
    args.out.mkdir(exist_ok=True)
    (args.out / "check_memory.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
