"""Sizes of our LTL-to-DPA translation, next to Spot's where Spot is installed.

For the seed paper's objectives (LTL.md 2.2) and for 50 random formulas of size 20 (3 APs,
every operator, a fixed seed; the generator is this script's own, so the formulas do not depend
on whether Spot is installed): our states, our number of priorities and our translation time
(median of 3), and, if ``import spot`` works, the states, acceptance sets and time of
``spot.translate(f, 'deterministic', 'parity min even', 'complete')`` (transition-based) and
whether the two languages are equal.  Writes ``results/ltl_sizes.csv`` and ``.md``.

    python -m experiments.ltl_sizes [--random 50] [--size 20] [--seed 2015]
"""

from __future__ import annotations

import argparse
import csv
import random
import statistics
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

from almostsure.frontend.automata.hoa import write_hoa
from almostsure.frontend.prism_ast import Name, Pos
from almostsure.frontend.props import (And, Atom, BoolConst, Eventually, Formula, Globally, Iff,
                            Implies, Next, Not, Or, Release, StrongRelease, Until, WeakUntil,
                            Xor, parse_ltl, show_expr)
from almostsure.frontend.ltl.translate import translate

RESULTS = HERE / "results"
COLUMNS = ["name", "formula", "states", "priorities", "time_s", "spot_states", "spot_sets",
           "spot_time_s", "equivalent"]
SEED_FORMULAS = [  # LTL.md 2.2, parenthesised so that PRISM's precedence reads them as Spot does
    ("reach", "F t"),
    ("safety", "G l"),
    ("reach_avoid", "!(o1 | o2) U t"),
    ("sequencing", "F (s1 & (F (s2 & (F s3))))"),
    ("seq_avoid_hallway", "(!c U a) & (F (a & (F (b & (F d))))) & (G !c)"),
    ("coverage", "(F a) & (F b) & (F c)"),
    ("recurrence", "(G F a) & (G F c)"),
    ("recurrence_avoid", "(G F a) & (G F d) & (F G !b) & (F G !c)"),
    ("response", "G (r -> F g)"),
    ("streett_fairness", "((G F a) -> (G F b)) & ((G F c) -> (G F d))"),
]
POS = Pos(1, 1)
UNARY = [Not, Next, Eventually, Globally]
BINARY = [And, Or, Implies, Iff, Xor, Until, WeakUntil, Release, StrongRelease]
SPOT_BINARY = {And: "&", Or: "|", Implies: "->", Iff: "<->", Xor: "xor", Until: "U",
               WeakUntil: "W", Release: "R", StrongRelease: "M"}


def random_formula(rng: random.Random, size: int, aps: list[str]) -> Formula:
    """A random LTL tree with exactly ``size`` nodes (leaves: an AP, rarely true/false)."""
    if size == 1:
        if rng.random() < 0.1:
            return BoolConst(rng.random() < 0.5, POS)
        return Atom(Name(rng.choice(aps), POS))
    if size == 2 or rng.random() < 0.3:
        return rng.choice(UNARY)(random_formula(rng, size - 1, aps), POS)
    left = rng.randint(1, size - 2)
    return rng.choice(BINARY)(random_formula(rng, left, aps),
                              random_formula(rng, size - 1 - left, aps), POS)


def spot_text(formula: Formula) -> str:
    """The formula in Spot's syntax, fully parenthesised."""
    if isinstance(formula, Atom):
        return show_expr(formula.expr)
    if isinstance(formula, BoolConst):
        return "true" if formula.value else "false"
    if isinstance(formula, Not):
        return f"!({spot_text(formula.operand)})"
    if isinstance(formula, (Next, Eventually, Globally)):
        return f"{formula.symbol} ({spot_text(formula.operand)})"
    op = SPOT_BINARY[type(formula)]
    return f"({spot_text(formula.left)}) {op} ({spot_text(formula.right)})"


def timed(function, repeat: int = 3):
    """(result, median seconds) of ``repeat`` calls."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return result, statistics.median(times)


def measure(name: str, formula: Formula, spot) -> dict[str, object]:
    automaton, seconds = timed(lambda: translate(formula))
    row: dict[str, object] = {"name": name, "formula": spot_text(formula),
                              "states": automaton.num_states,
                              "priorities": len(automaton.priorities()),
                              "time_s": round(seconds, 5)}
    if spot is not None:
        text = spot_text(formula)
        theirs, spot_seconds = timed(lambda: spot.translate(
            spot.formula(text), "deterministic", "parity min even", "complete"))
        row.update(spot_states=theirs.num_states(), spot_sets=theirs.num_sets(),
                   spot_time_s=round(spot_seconds, 5),
                   equivalent=spot.are_equivalent(spot.automaton(write_hoa(automaton)),
                                                  spot.formula(text)))
    return row


def write_results(rows: list[dict[str, object]], args: argparse.Namespace,
                  spot_version: str | None, wall: float) -> None:
    RESULTS.mkdir(exist_ok=True)
    with open(RESULTS / "ltl_sizes.csv", "w", newline="") as out:
        writer = csv.DictWriter(out, COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    lines = ["# LTL to DPA: our translator's sizes, and Spot's", "",
             f"`python -m experiments.ltl_sizes --random {args.random} --size {args.size} "
             f"--seed {args.seed}`; times are medians of 3 runs in one process. "
             f"Spot: {spot_version or 'not installed'} (transition-based, "
             "`'deterministic', 'parity min even', 'complete'`).", ""]
    for group, chosen in (("seed objectives", [r for r in rows if r["name"] != "random"]),
                          (f"random formulas of size {args.size}",
                           [r for r in rows if r["name"] == "random"])):
        ours = sum(r["states"] for r in chosen)
        summary = f"**{group.capitalize()}**: {len(chosen)} formulas, {ours} states in all"
        if spot_version:
            theirs = sum(r["spot_states"] for r in chosen)
            close = sum(r["states"] <= r["spot_states"] + 1 for r in chosen)
            same = sum(bool(r["equivalent"]) for r in chosen)
            summary += (f" (Spot: {theirs}); at most Spot + 1 states: {close}; "
                        f"same language as Spot: {same}")
        summary += f"; our translation time in all: {sum(r['time_s'] for r in chosen):.3f} s."
        lines += [summary, ""]
    lines += [f"Wall time of the benchmark: {wall:.1f} s.", "",
              "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for row in rows:
        cells = [str(row.get(c, "")) for c in COLUMNS]
        cells[1] = "`" + cells[1].replace("|", "\\|") + "`"
        lines.append("| " + " | ".join(cells) + " |")
    (RESULTS / "ltl_sizes.md").write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--random", type=int, default=50, help="number of random formulas")
    parser.add_argument("--size", type=int, default=20, help="nodes per random formula")
    parser.add_argument("--seed", type=int, default=2015)
    args = parser.parse_args()
    try:
        import spot
    except ImportError:
        spot = None
    started = time.perf_counter()
    rows = [measure(name, parse_ltl(text), spot) for name, text in SEED_FORMULAS]
    rng = random.Random(args.seed)
    rows += [measure("random", random_formula(rng, args.size, ["p0", "p1", "p2"]), spot)
             for _ in range(args.random)]
    for row in rows:
        print(" ".join(f"{c}={row.get(c, '')}" for c in COLUMNS))
    write_results(rows, args, spot.version() if spot else None,
                  time.perf_counter() - started)


if __name__ == "__main__":
    main()
