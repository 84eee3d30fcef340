"""Start-up time of the installed command: wall time of ``almostsure --help``, ``almostsure
check --help``, ``import almostsure`` and the README's first ``check`` on the bundled
example, each run ``--runs`` times in a fresh process; medians (and min/max) are written to
experiments/results/startup.md beside the goals of issue 15 (--help under 0.3 s, the
example's check under 1 s).

    python -m experiments.startup [--runs 9] [--out experiments/results/startup.md]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "models" / "pps" / "learn_then_exploit.txt"
GOALS = {"almostsure --help": 0.3, "almostsure check EXAMPLE": 1.0}


def command() -> list[str]:
    """The installed console command (beside this interpreter), else ``python -m``."""
    script = Path(sys.executable).parent / "almostsure"
    return [str(script)] if script.exists() else [sys.executable, "-m", "almostsure"]


def _load() -> str:
    """The 1-minute load average (other work on the machine inflates the times)."""
    try:
        return Path("/proc/loadavg").read_text().split()[0]
    except OSError:
        return "unknown"


def timed(argv: list[str], runs: int, cwd: Path) -> list[float]:
    """Wall seconds of ``runs`` fresh runs of ``argv`` (each must exit 0)."""
    seconds = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(argv, cwd=cwd, check=True, capture_output=True, timeout=60)
        seconds.append(time.perf_counter() - start)
    return seconds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=9)
    parser.add_argument("--out", type=Path, default=ROOT / "experiments" / "results" /
                        "startup.md")
    args = parser.parse_args(argv)
    tool = command()
    cases = {
        "almostsure --help": [*tool, "--help"],
        "almostsure check --help": [*tool, "check", "--help"],
        "import almostsure": [sys.executable, "-c", "import almostsure"],
        "almostsure check EXAMPLE": [*tool, "check", str(EXAMPLE), "--controller",
                                     "controller.json"],
    }
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for name, case in cases.items():
            seconds = timed(case, args.runs, Path(work))
            median = statistics.median(seconds)
            goal = GOALS.get(name)
            met = "" if goal is None else ("met" if median < goal else "MISSED")
            rows.append((name, median, min(seconds), max(seconds), goal, met))
            print(f"{name}: median {median:.3f} s", file=sys.stderr)
    lines = ["# Start-up time of the command (issue 15)", "",
             f"{args.runs} fresh processes each, wall time; {platform.python_version()} on "
             f"{platform.machine()}, `{' '.join(Path(p).name for p in tool)}`; example: "
             f"`{EXAMPLE.relative_to(ROOT)}`; load average {_load()} at the start. Written "
             "by `experiments/startup.py`.", "",
             "| run | median s | min s | max s | goal s | |", "|---|---|---|---|---|---|"]
    lines += [f"| `{name}` | {median:.3f} | {low:.3f} | {high:.3f} | "
              f"{'' if goal is None else goal} | {met} |"
              for name, median, low, high, goal, met in rows]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print(args.out.read_text(), end="")
    return 0 if all(met != "MISSED" for *_, met in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
