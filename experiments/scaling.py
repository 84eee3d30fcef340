"""Scaling families beyond the paper: the explicit engine, the symbolic engine (its default
layout), the symbolic engine's antichain layout and (for the reachability families) Storm's
almost-sure search, side by side, each size in its own subprocess with a time limit; a family
stops growing for an engine at its first timeout.

Engines (``--engines``, :data:`ENGINE_RUNS`): ``explicit``, ``symbolic`` (``--engine
symbolic``, the layout it chooses is recorded) and ``antichain`` (``--engine symbolic
--layout antichain``); ``--storm`` adds ``storm``.  The explicit and symbolic runs pass
``--no-check``; the antichain runs do not, so their times include the check of the
certificate (``controller_checked``).

Families (generators in ``models/generators/``):

* ``grid``: the unknown-start N x N grid (``unknown_grid.py``, reach-avoid, YES), N = 8, 16,
  32, 64, 128, 256; its belief supports are rectangles, about N^4 / 1.5 of them;
* ``grid-slip``: the same with slipping moves (NO), N = 8, 16, 32, 64, 128, 256;
* ``obstacles``: the unknown-start grid with :data:`OBSTACLES` obstacle cells drawn inside
  the border ring by a random generator seeded with N (``--obstacles``), N = 8, 12, 16, 32,
  64, 128;
* ``lamps``: the 8 x 8 unknown-start grid with K hidden lamps that switch at random (the same
  supports as ``grid``, each 2^K times larger), K = 0, 2, 4, ..., 20;
* ``rocksample``: RockSample[n, k] with fuel capacity c (``rocksample.py``, the paper's
  objective F G !"penalty", coBuchi: the general pipeline), growing k; the antichain layout
  covers reachability and Buchi objectives only, so it does not run here.

Writes ``results/scaling.csv``, ``scaling.md`` (the largest instance each engine solves per
family, then one row per family and size: states, supports, product states, verdicts, times
per engine, the symbolic engine's layout, the ratios symbolic/explicit and explicit/antichain,
peak memory, BDD nodes, antichain elements and peak blocks), ``scaling.png`` (time against
states, log-log) and ``scaling_largest.png`` (the largest instance solved, per family and
engine).

    python -m experiments.scaling [--timeout 600] [--families grid,lamps] [--repeat 1] \
        [--engines explicit,symbolic,antichain] [--first K] [--storm --storm-timeout 600] \
        [--out DIR]
    python -m experiments.scaling --from-csv results/scaling.csv --storm --storm-timeout 600
"""

from __future__ import annotations

import argparse
import csv
import random
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from experiments.plot import largest_solved, time_vs_size
from experiments.runner import Job, run_job

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
GENERATORS = ROOT / "models" / "generators"
RESULTS = HERE / "results"
ENGINE_RUNS = {"explicit": ("explicit", None), "symbolic": ("symbolic", None),
               "antichain": ("symbolic", "antichain")}
"""Engine name -> (``--engine``, ``--layout``; None: the tool's default)."""
ENGINES = tuple(ENGINE_RUNS)
CHECKED = frozenset({"antichain"})
"""Engines run with the check of their answer (the others with ``--no-check``)."""
OBSTACLES = 10
"""Obstacle cells of each grid of the ``obstacles`` family."""
GRID_SIZES = (8, 16, 32, 64, 128, 256)
"""N of the ``grid`` and ``grid-slip`` families."""
FAMILIES = ("grid", "grid-slip", "obstacles", "lamps", "rocksample")
ANTICHAIN_STATS = ("antichain_elements", "peak_blocks", "outer_rounds")
COLUMNS = ["family", "size", "engine", "status", "verdict", "states", "supports", "max_support",
           "product_states", "time_s", "solver_s", "peak_rss_mb", "bdd_peak_nodes", "layout",
           "controller_checked", *ANTICHAIN_STATS, "antichain_given_up"]


@dataclass(frozen=True)
class Instance:
    """One size of a family: how to generate it and which property to check."""

    family: str
    size: str
    generator: tuple[str, ...]
    props: str
    storm_prop: str | None = None
    antichain: bool = True
    """Whether the objective is reachability or Buchi (the antichain layout applies)."""


def obstacle_cells(n: int) -> str:
    """:data:`OBSTACLES` cells of the N x N grid off its border ring, drawn by a generator
    seeded with ``n``, as ``unknown_grid.py --obstacles`` reads them."""
    inner = [(x, y) for y in range(1, n - 1) for x in range(1, n - 1)]
    return " ".join(f"{x},{y}" for x, y in sorted(random.Random(n).sample(inner, OBSTACLES)))


def instances(families: Sequence[str], first: int | None = None) -> Iterator[Instance]:
    """The sizes of each family, smallest first (only the ``first`` smallest if given)."""
    grid_props = str(ROOT / "models" / "prism" / "unknown_grid.props")
    reach_avoid = '!"trap" U "goal"'
    rock_props = str(ROOT / "models" / "prism" / "rocksample.props")
    table = {
        "grid": [Instance("grid", f"N={n}", ("unknown_grid.py", str(n)), grid_props,
                          f"Pmax=? [{reach_avoid}]") for n in GRID_SIZES],
        "grid-slip": [Instance("grid-slip", f"N={n}", ("unknown_grid.py", str(n), "--slip",
                                                       "0.1"), grid_props)
                      for n in GRID_SIZES],
        "obstacles": [Instance("obstacles", f"N={n}", ("unknown_grid.py", str(n), "--obstacles",
                                                       obstacle_cells(n)), grid_props,
                               f"Pmax=? [{reach_avoid}]") for n in (8, 12, 16, 32, 64, 128)],
        "lamps": [Instance("lamps", f"K={k}", ("unknown_grid.py", "8", "--lamps", str(k)),
                           grid_props) for k in range(0, 21, 2)],
        "rocksample": [Instance("rocksample", f"RS[{n},{k}] c={c}",
                                ("rocksample.py", str(n), str(k), str(c)), rock_props,
                                antichain=False)
                       for n, k, c in ((4, 2, 4), (4, 3, 4), (4, 4, 4), (5, 4, 5), (5, 5, 5),
                                       (6, 6, 6), (7, 7, 7))],
    }
    for family in families:
        yield from table[family][:first]


def generate(instance: Instance, folder: Path) -> Path:
    """Write the instance's PRISM file into ``folder``."""
    path = folder / f"{instance.family}_{instance.size.replace(' ', '_')}.prism"
    script, *arguments = instance.generator
    subprocess.run([sys.executable, str(GENERATORS / script), *arguments, "-o", str(path)],
                   check=True)
    return path


def record(instance: Instance, engine: str, outcome: Any) -> dict[str, Any]:
    """One CSV row from a runner outcome."""
    result = outcome.result or {}
    row = {"family": instance.family, "size": instance.size, "engine": engine,
           "status": outcome.status, "verdict": result.get("verdict"),
           "time_s": outcome.time_s, "solver_s": outcome.solver_s}
    for key in ("states", "supports", "max_support", "product_states", "bdd_peak_nodes",
                "layout", "peak_rss_mb", "controller_checked", "antichain_given_up"):
        row[key] = result.get(key)
    row.update({key: (result.get("antichain") or {}).get(key) for key in ANTICHAIN_STATS})
    return row


def engine_job(instance: Instance, path: Path, engine: str, args: argparse.Namespace) -> Job:
    """The runner job of ``engine`` (a key of :data:`ENGINE_RUNS`) on the instance."""
    name, layout = ENGINE_RUNS[engine]
    check = () if engine in CHECKED else ("--no-check",)
    return Job(f"{instance.family} {instance.size}", path, ("--props", instance.props, *check),
               engine=name, layout=layout, timeout_s=args.timeout, memory_mb=args.memory_mb)


def engines_for(instance: Instance, args: argparse.Namespace) -> list[str]:
    """The engines of ``--engines`` that apply to the instance, and Storm if asked for."""
    engines = [e for e in args.engines if instance.antichain or e != "antichain"]
    return engines + (["storm"] if args.storm and instance.storm_prop else [])


def storm_record(instance: Instance, path: Path, timeout: float) -> dict[str, Any]:
    """Storm's almost-sure policy search on the instance (reachability families only)."""
    from tests.test_storm_verdicts import Row, StormRun, storm_answers   # (needs pytest)

    row = Row(path.name, "", instance.storm_prop, True, True, None, "")
    start = time.perf_counter()
    search, _ = storm_answers(StormRun(path, row, True, timeout).result())
    seconds = time.perf_counter() - start
    status = "ok" if isinstance(search, bool) else str(search)
    return {"family": instance.family, "size": instance.size, "engine": "storm",
            "status": status, "verdict": search if isinstance(search, bool) else None,
            "time_s": seconds if status == "ok" else None,
            "solver_s": seconds if status == "ok" else None}


def run(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Every instance with every engine, until each engine's first timeout in a family (in
    sequence: which sizes run depends on the earlier outcomes)."""
    rows: list[dict[str, Any]] = []
    stopped: set[tuple[str, str]] = set()
    with tempfile.TemporaryDirectory() as folder:
        for instance in instances(args.families, args.first):
            engines = [e for e in engines_for(instance, args)
                       if (instance.family, e) not in stopped]
            if not engines:
                continue
            path = generate(instance, Path(folder))
            for engine in engines:
                if engine == "storm":
                    row = storm_record(instance, path, args.storm_timeout)
                else:
                    row = record(instance, engine,
                                 run_job(engine_job(instance, path, engine, args), args.repeat))
                print(f"{instance.family} {instance.size} {engine}: {row['status']} "
                      f"{row.get('solver_s')}", file=sys.stderr, flush=True)
                rows.append(row)
                if row["status"] != "ok":
                    stopped.add((instance.family, engine))
    return rows


def write(rows: list[dict[str, Any]], out: Path, args: argparse.Namespace) -> None:
    """CSV, Markdown (the limits, the largest instance each engine solves per family, then one
    line per family and size) and the plot (every engine, Storm included)."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "scaling.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    by_key: dict[tuple[str, str], dict[str, dict[str, Any]]] = {}
    for row in rows:
        by_key.setdefault((row["family"], row["size"]), {})[row["engine"]] = row
    engines = [e for e in (*ENGINES, "storm") if any(r["engine"] == e for r in rows)]
    storm = (f"; Storm's almost-sure policy search (`analyze_for_initial_states`, with its "
             f"build of the model) {args.storm_timeout:g} s on the reachability families"
             if "storm" in engines else "")
    lines = ["# Scaling families: " + " vs ".join(e.replace("storm", "Storm") for e in engines),
             "",
             f"Limits per run: {args.timeout:g} s and {args.memory_mb} MB for our engines"
             f"{storm}.  Medians of {args.repeat}; solver seconds (parsing left out; the "
             "symbolic engine's BDD build of a PRISM program is in parse); explicit and "
             "symbolic with `--no-check`, antichain (`--engine symbolic --layout antichain`) "
             "with the check of its certificate included.  symbolic: the layout the default "
             "`--engine symbolic` chose.  A timeout or memory stop ends the family for that "
             "engine.  " + antichain_note(rows) + "MB: the tool's peak RSS (below about 110 MB "
             "it is the launching script's size inherited at the fork).  Written by "
             f"`experiments/scaling.py` on this machine, {args.conditions}.",
             "",
             "## Largest instance solved", "",
             "| family | engine | largest solved | states | solver s | next size |",
             "|---|---|---|---|---|---|"]
    best = largest(rows, by_key)
    lines += [_largest_line(key, value) for key, value in best.items()]
    lines += ["", "## Every run", "", *runs_table(by_key, engines)]
    (out / "scaling.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    points = [dict(r, input=r["family"], states=instance_sizes(by_key[(r["family"], r["size"])])
                   .get("states")) for r in rows]
    time_vs_size(points, out / "scaling.png", "time against states", x_key="states")
    largest_solved({key: states for key, (_, states, _) in best.items() if states},
                   out / "scaling_largest.png", "largest instance solved within the limits")


def antichain_note(rows: list[dict[str, Any]]) -> str:
    """The sentence naming the families without antichain runs (coBuchi objectives), if
    the antichain ran at all."""
    if not any(r["engine"] == "antichain" for r in rows):
        return ""
    skipped = sorted({i.family for i in instances(list(dict.fromkeys(r["family"] for r in rows)))
                      if not i.antichain})
    return (f"No antichain runs on {', '.join(skipped)}: its objective is coBuchi, the "
            "antichain layout covers reachability and Buchi objectives only.  ") if skipped else ""


def runs_table(by_key: dict[tuple[str, str], dict[str, dict[str, Any]]],
               engines: list[str]) -> list[str]:
    """The "Every run" table: sizes, verdicts, seconds per engine, the ratios, memory and the
    symbolic engines' work (BDD nodes, antichain elements and peak blocks)."""
    ratios = [(a, b) for a, b in (("symbolic", "explicit"), ("explicit", "antichain"))
              if a in engines and b in engines]
    ours = [e for e in engines if e != "storm"]
    header = ["family", "size", "states", "supports", "product states", "verdict",
              *(f"{e} s" for e in engines), *(["symbolic layout"] * ("symbolic" in engines)),
              *(f"{a}/{b}" for a, b in ratios), *(f"{e} MB" for e in ours),
              *(["BDD peak nodes"] * ("symbolic" in engines)),
              *(["antichain elements", "peak blocks"] * ("antichain" in engines))]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for (family, size), at in by_key.items():
        runs = [at.get(e, {}) for e in engines]
        sizes = instance_sizes(at)
        verdicts = {str(x.get("verdict")) for x in runs if x.get("status") == "ok"}
        symbolic, antichain = at.get("symbolic", {}), at.get("antichain", {})
        cells = [family, size, sizes.get("states"), sizes.get("supports"),
                 sizes.get("product_states"), "/".join(sorted(verdicts)) or "-",
                 *(_seconds(x) for x in runs),
                 *([symbolic.get("layout")] * ("symbolic" in engines)),
                 *(_ratio(at.get(a, {}), at.get(b, {})) for a, b in ratios),
                 *(at.get(e, {}).get("peak_rss_mb") for e in ours),
                 *([symbolic.get("bdd_peak_nodes")] * ("symbolic" in engines)),
                 *([antichain.get("antichain_elements"), antichain.get("peak_blocks")]
                   * ("antichain" in engines))]
        lines.append("| " + " | ".join("" if v is None else str(v) for v in cells) + " |")
    return lines


def _ratio(a: dict[str, Any], b: dict[str, Any]) -> str:
    """a's solver seconds over b's, if both finished."""
    return f"{a['solver_s'] / b['solver_s']:.2f}" if a.get("solver_s") and b.get("solver_s") \
        else ""


def instance_sizes(engines: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The sizes of one instance: from the first of the explicit, symbolic and antichain runs
    that finished (the antichain lists no supports)."""
    return next((engines[e] for e in ENGINES if engines.get(e, {}).get("status") == "ok"), {})


def largest(rows: list[dict[str, Any]], by_key: dict[tuple[str, str], dict[str, dict[str, Any]]]
            ) -> dict[tuple[str, str], tuple[dict[str, Any] | None, Any, dict[str, Any] | None]]:
    """(family, engine) -> (its last solved run, that instance's states, the run that stopped
    the family for it or None)."""
    found = {}
    for family, engine in dict.fromkeys((r["family"], r["engine"]) for r in rows):
        runs = [r for r in rows if (r["family"], r["engine"]) == (family, engine)]
        solved = [r for r in runs if r["status"] == "ok"]
        best = solved[-1] if solved else None
        states = instance_sizes(by_key[(family, best["size"])]).get("states") if best else None
        found[(family, engine)] = best, states, next((r for r in runs if r["status"] != "ok"),
                                                      None)
    return found


def _largest_line(key: tuple[str, str], value: tuple[Any, Any, Any]) -> str:
    best, states, stop = value
    return "| " + " | ".join(str(v) for v in (
        *key, best["size"] if best else "none", "" if states is None else states,
        f"{float(best['solver_s']):.3g}" if best else "",
        f"{stop['size']}: {stop['status']}" if stop else "all sizes solved")) + " |"


def _seconds(row: dict[str, Any]) -> str:
    if not row:
        return ""
    if row.get("status") != "ok":
        return str(row.get("status"))
    return f"{float(row['solver_s']):.3g}"


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per run")
    parser.add_argument("--memory-mb", type=int, default=16000, help="memory limit per run")
    parser.add_argument("--repeat", type=int, default=1, help="runs per job (medians)")
    parser.add_argument("--families", type=_names(FAMILIES), default=list(FAMILIES),
                        help=f"comma-separated, of {','.join(FAMILIES)} (default all)")
    parser.add_argument("--engines", type=_names(ENGINES), default=list(ENGINES),
                        help=f"comma-separated, of {','.join(ENGINES)} (default all; "
                             "--storm adds Storm)")
    parser.add_argument("--first", type=int, metavar="K",
                        help="only the K smallest sizes of each family (smoke runs)")
    parser.add_argument("--storm", action="store_true",
                        help="also Storm's search on the reachability families")
    parser.add_argument("--storm-timeout", type=float, default=120.0,
                        help="seconds for Storm's search per instance (default 120)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--conditions", default="alone",
                        help="what else ran on the machine, for the header (default: alone)")
    parser.add_argument("--from-csv", type=Path, metavar="CSV",
                        help="run nothing: write the tables and the plot from an earlier run's "
                             "scaling.csv (give that run's limits, for the header)")
    args = parser.parse_args(argv)
    write(read_rows(args.from_csv) if args.from_csv else run(args), args.out, args)


def _names(choices: Sequence[str]) -> Any:
    """An argparse type: a comma-separated list of some of ``choices``."""
    def parse(text: str) -> list[str]:
        names = text.split(",")
        if not set(names) <= set(choices):
            raise argparse.ArgumentTypeError(f"expected some of {','.join(choices)}")
        return names
    return parse


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of a scaling.csv, numbers as numbers and empty cells as None."""
    def value(text: str) -> Any:
        if text in ("", "None"):
            return None
        for kind in (int, float):
            try:
                return kind(text)
            except ValueError:
                pass
        return {"True": True, "False": False}.get(text, text)
    with open(path, encoding="utf-8") as f:
        return [{k: value(v) if k not in ("family", "size") else v for k, v in r.items()}
                for r in csv.DictReader(f)]


if __name__ == "__main__":
    main()
