"""Build times of the explicit PRISM builder on the third-party PRISM models, next to Storm's.

Every model file of ``shared/external-models`` (prism-examples-pomdps, prism-tests-pomdps,
storm-testfiles-pomdp, gridstorm-cav21) with the constants of the folders' SOURCES.md (both
CAV'21 instances of each Gridstorm model) is parsed and built ``--repeat`` times, each time in
a fresh subprocess with a time limit; the table reports medians.  When stormpy is importable
(run the script with a Python that has it), the same subprocess parses and builds the file
with Storm (all labels, reward models and choice labels, no state valuations, no
property-driven pruning) and the table gives Storm's times and the ratio of the build times.
Two Storm limitations are worked around on a temporary copy, as in tests/test_prism_storm.py:
avoid.nm's observables "dir"/"dir2" are renamed (Storm refuses observables named like
variables) and PRISM's guess tests get their observables block first (Storm refuses it after
the module).  Writes ``results/prism_build_times.csv`` and ``.md``.

    python -m experiments.prism_build_times [--timeout 120] [--repeat 3]
"""

from __future__ import annotations

import argparse
import csv
import json
import platform
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

from experiments.runner import OK, TIMEOUT, last_line, run_process

HERE = Path(__file__).resolve().parent
MODELS = HERE.parents[1] / "shared" / "external-models"
RESULTS = HERE / "results"
K2T3 = "K=2,T=3"
INSTANCES: list[tuple[str, str]] = [
    ("gridstorm-cav21/avoid.nm", "N=6,RADIUS=3"), ("gridstorm-cav21/avoid.nm", "N=7,RADIUS=4"),
    ("gridstorm-cav21/evade.nm", "N=6,RADIUS=2"), ("gridstorm-cav21/evade.nm", "N=7,RADIUS=2"),
    ("gridstorm-cav21/intercept.nm", "N=7,RADIUS=1"),
    ("gridstorm-cav21/intercept.nm", "N=7,RADIUS=2"),
    ("gridstorm-cav21/obstacle.nm", "N=6"), ("gridstorm-cav21/obstacle.nm", "N=8"),
    ("gridstorm-cav21/refuel.nm", "N=6,ENERGY=8"), ("gridstorm-cav21/refuel.nm", "N=7,ENERGY=7"),
    ("gridstorm-cav21/rocks2.nm", "N=4"), ("gridstorm-cav21/rocks2.nm", "N=6"),
    ("gridstorm-cav21/rocks3.nm", "N=4"),
    *[(f"prism-examples-pomdps/crypt/crypt{i}.prism", "") for i in (3, 4, 5, 6)],
    ("prism-examples-pomdps/gridworld/3x3grid.prism", ""),
    ("prism-examples-pomdps/gridworld/3x3grid_bounded.prism", "K=2"),
    ("prism-examples-pomdps/gridworld/4x4grid.prism", ""),
    ("prism-examples-pomdps/gridworld/4x4grid_bounded.prism", "K=2"),
    *[(f"prism-examples-pomdps/network/network{i}{kind}.prism", K2T3) for i in (2, 3)
      for kind in ("", "_noidle", "_priorities", "_priorities_noidle")],
    *[("prism-examples-pomdps/simple/guess-multi.prism", f"N={n}") for n in (1, 2, 3, 4)],
    ("prism-examples-pomdps/simple/guess.prism", ""),
    ("prism-examples-pomdps/simple/maze.prism", ""),
    ("prism-examples-pomdps/simple/maze2.prism", ""),
    ("prism-tests-pomdps/3x3grid.prism", ""), ("prism-tests-pomdps/3x3grid_bounded.prism", "K=2"),
    ("prism-tests-pomdps/crypt3.prism", ""),
    *[("prism-tests-pomdps/guess-multi.prism", f"N={n}") for n in (1, 2, 3, 4)],
    ("prism-tests-pomdps/guess.prism", ""), ("prism-tests-pomdps/maze.prism", ""),
    ("prism-tests-pomdps/maze2.prism", ""), ("prism-tests-pomdps/mdp_simple.prism", ""),
    *[(f"prism-tests-pomdps/network2{kind}.prism", K2T3)
      for kind in ("", "_noidle", "_priorities", "_priorities_noidle")],
    ("prism-tests-pomdps/nonobs-target.prism", ""),
    ("storm-testfiles-pomdp/globalvars.prism", ""),
    ("storm-testfiles-pomdp/maze2.prism", "sl=0.3"),
    ("storm-testfiles-pomdp/maze2.prism", "sl=0.0"),
    ("storm-testfiles-pomdp/refuel.prism", "N=5"),
    ("storm-testfiles-pomdp/simple.prism", "slippery=0.4"),
    ("storm-testfiles-pomdp/simple2.prism", ""),
]
# Why Storm builds what we (and PRISM) refuse.
REFUSED_NOTES = {
    "storm-testfiles-pomdp/globalvars.prism": "Storm: no observables, one observation",
    "prism-examples-pomdps/crypt/crypt5.prism": "Storm without exploration checks stores guess=4 "
                                                "in 2 bits",
    "gridstorm-cav21/rocks3.nm": "Storm does not check that an observation fixes the actions",
}
COLUMNS = ["file", "constants", "status", "states", "choices", "transitions", "observations",
           "grammar_s", "parse_s", "build_s", "storm_parse_s", "storm_build_s", "ratio_build_ours_storm",
           "storm_states", "storm_choices", "storm_observations", "storm_note"]


# ---- one measurement (runs in the subprocess) --------------------------------------------------


def measure_one(file: str, constants: str) -> dict[str, object]:
    """Parse and build one instance with our builder and (if available) Storm."""
    from almostsure.explicit.prism_build import build_explicit
    from almostsure.frontend.constants import parse_constants
    from almostsure.frontend.errors import InputError
    from almostsure.frontend.prism_parser import parse_program, read_program

    path = MODELS / file
    start = time.perf_counter()
    parse_program("dtmc module m x : bool; endmodule")
    record: dict[str, object] = {"grammar_s": time.perf_counter() - start}
    start = time.perf_counter()
    try:
        program = read_program(path)
        parsed = time.perf_counter()
        result = build_explicit(program, parse_constants(constants))
        built = time.perf_counter()
        record.update(status="ok", states=result.stats["states"],
                      choices=result.stats["choices"], transitions=result.stats["transitions"],
                      observations=result.stats["observations"], parse_s=parsed - start,
                      build_s=built - parsed)
    except InputError as err:
        record.update(status="refused: " + err.message[:70])
    record.update(measure_storm(path, constants))
    if file in REFUSED_NOTES and "storm_build_s" in record:
        record["storm_note"] = REFUSED_NOTES[file]
    return record


def measure_storm(path: Path, constants: str) -> dict[str, object]:
    """Storm's parse and build times (empty if stormpy is not importable)."""
    try:
        import stormpy
    except ImportError:
        return {}
    note = ""
    with tempfile.TemporaryDirectory() as tmp:
        text = path.read_text(encoding="utf-8")
        if path.name == "avoid.nm":
            text = text.replace('observable "dir"', 'observable "dirobs"').replace(
                'observable "dir2"', 'observable "dir2obs"')
            note = "observables dir, dir2 renamed"
        elif path.parent.name == "prism-tests-pomdps" and path.name.startswith("guess"):
            block = re.search(r"observables[^;]*?endobservables", text)
            assert block is not None
            text = "pomdp\n" + block.group() + "\n" + text[len("pomdp"):block.start()] + \
                text[block.end():]
            note = "observables block moved first"
        copy = Path(tmp) / path.name
        copy.write_text(text, encoding="utf-8")
        try:
            start = time.perf_counter()
            program = stormpy.parse_prism_program(str(copy))
            if constants:
                program = stormpy.instantiate_constants(program, constants)[0]
            parsed = time.perf_counter()
            options = stormpy.BuilderOptions()
            options.set_build_all_labels()
            options.set_build_all_reward_models()
            options.set_build_choice_labels()
            model = stormpy.build_model(program, options=options)
            built = time.perf_counter()
        except Exception as err:  # noqa: BLE001 - report whatever Storm says
            return {"storm_note": f"Storm error: {str(err).splitlines()[0][:80]}"}
    return {"storm_parse_s": parsed - start, "storm_build_s": built - parsed,
            "storm_states": model.nr_states, "storm_choices": model.nr_choices,
            "storm_observations": getattr(model, "nr_observations", ""), "storm_note": note}


# ---- the driver ------------------------------------------------------------------------------


def run_once(file: str, constants: str, timeout: float) -> dict[str, object]:
    """One subprocess measurement (runner.py: PYTHONHASHSEED fixed, killed at the limit)."""
    command = [sys.executable, str(Path(__file__).resolve()), "--one", file, constants]
    proc = run_process(command, timeout_s=timeout, cwd=HERE.parent, ok_codes=(0,))
    if proc.status == TIMEOUT and proc.returncode is None:
        return {"status": f"timeout ({timeout:g} s)"}
    if proc.status != OK:
        return {"status": "error: " + last_line(proc.stderr)[:80]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def measure(file: str, constants: str, args: argparse.Namespace) -> dict[str, object]:
    """Medians over ``args.repeat`` subprocess runs."""
    runs = [run_once(file, constants, args.timeout) for _ in range(args.repeat)]
    record: dict[str, object] = {"file": file, "constants": constants, **runs[-1]}
    for key in ("grammar_s", "parse_s", "build_s", "storm_parse_s", "storm_build_s"):
        values = [r[key] for r in runs if key in r]
        if values:
            record[key] = round(statistics.median(values), 4)
    if record.get("build_s") and record.get("storm_build_s"):
        record["ratio_build_ours_storm"] = round(record["build_s"] / record["storm_build_s"], 1)
    return record


def write_tables(records: list[dict[str, object]], args: argparse.Namespace,
                 wall: float) -> None:
    """Write the CSV and the Markdown table."""
    RESULTS.mkdir(exist_ok=True)
    with open(RESULTS / "prism_build_times.csv", "w", newline="", encoding="utf-8") as out:
        writer = csv.DictWriter(out, COLUMNS)
        writer.writeheader()
        for record in records:
            writer.writerow({key: record.get(key, "") for key in COLUMNS})
    built = [r for r in records if r.get("status") == "ok"]
    with_storm = [r for r in built if r.get("storm_build_s")]
    same = [r for r in with_storm if (r["states"], r["choices"], r["observations"]) ==
            (r.get("storm_states"), r.get("storm_choices"), r.get("storm_observations"))]
    slowest = max(built, key=lambda r: r["build_s"])
    lines = [
        "# Build times of the explicit PRISM builder (and Storm's)",
        "",
        f"Medians of {args.repeat} runs per instance, one subprocess each (timeout "
        f"{args.timeout:g} s), `python -m experiments.prism_build_times`; Python "
        f"{platform.python_version()}, lark {_lark_version()}, stormpy "
        f"{_stormpy_version() or 'not installed'}. grammar_s: loading the grammar and making "
        "the LALR tables, once per process (measured on a one-line model); parse_s, build_s: "
        "our parse of the file and our build (constants, type checks, code generation, "
        "exploration, the ExplicitModel). "
        "storm_parse_s: Storm's parse and constant definition; storm_build_s: Storm's sparse "
        "build with all labels, reward models and choice labels (no state valuations). "
        "ratio: build_s / storm_build_s.",
        "",
        f"Instances built: {len(built)} of {len(records)} (the others are refused, as PRISM "
        f"refuses them: see tests/test_prism_build.py). Same states, choices and observations "
        f"as Storm: {len(same)} of the {len(with_storm)} that Storm built. Slowest build: "
        f"{slowest['file']} {slowest['constants']} ({slowest['states']} states, "
        f"{slowest['build_s']} s). Our build time over all built instances: "
        f"{sum(r['build_s'] for r in built):.2f} s; Storm's over the same: "
        f"{sum(r.get('storm_build_s') or 0 for r in built):.2f} s. Wall time of the benchmark: "
        f"{wall:.0f} s.",
        "",
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    for record in records:
        lines.append("| " + " | ".join(str(record.get(key, "")) for key in COLUMNS) + " |")
    (RESULTS / "prism_build_times.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def _lark_version() -> str:
    """The installed lark version."""
    import lark
    return lark.__version__


def _stormpy_version() -> str | None:
    """The installed stormpy version, or None."""
    try:
        import stormpy
    except ImportError:
        return None
    return getattr(stormpy, "__version__", "?")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--one", nargs=2, metavar=("FILE", "CONSTANTS"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure_one(*args.one)))
        return
    start = time.perf_counter()
    records = []
    for file, constants in INSTANCES:
        record = measure(file, constants, args)
        records.append(record)
        print(f"{file} {constants}: {record.get('status')} {record.get('states', '')} states, "
              f"build {record.get('build_s', '-')} s, Storm {record.get('storm_build_s', '-')} s",
              flush=True)
    write_tables(records, args, time.perf_counter() - start)


if __name__ == "__main__":
    main()
