"""Generate a PRISM-language POMDP for RockSample[n,k] with fuel capacity c (ICRA 2015 variant).

    python models/generators/rocksample.py 4 2 3 > models/prism/rocksample4_2_3.prism
    almostsure check models/prism/rocksample4_2_3.prism --parity '(start | "penalty") ? 1 : 2'
    almostsure check models/prism/rocksample4_2_3.prism --props models/prism/rocksample.props

Seed paper: Chatterjee, Chmelik, Gupta, Kanodia, "Qualitative analysis of POMDPs with temporal
logic specifications for robotics applications" (ICRA 2015), case study "RockSample problems"
and its appendix (a modification of Smith and Simmons' RockSample).  Model, as the appendix
describes it and as the authors' files ``pps-icra15/RockSample/RS4_<k>_<c>.txt`` encode it
(those files were read to settle what the appendix leaves open):

* an n x n grid (x the column, y the row, both from 0 at the top-left corner, north is y-1)
  with k rocks at fixed, known cells; the rover starts at a known cell with a full tank;
* per rock two hidden bits: ``g_i`` (the rock is good) and ``a_i`` (good and not used since
  the last refill round: "temporarily bad" is ``g_i & !a_i``); a unique initial state
  (``start``) from which every action moves uniformly to the start cell with ``a = g`` for
  each set g of good rocks with 1 <= |g| <= max_good;
* four deterministic actions north, east, south, west (into the border: no move); every
  step uses one unit of fuel (an empty tank stays empty; the rover still moves);
* a rock is sampled in the state where the rover stands on it; it is observed good
  (``a_i``) or bad; after sampling a good rock the tank is full again (the next state has
  fuel c) and the rock becomes temporarily bad, and when no rock is available any more all
  good rocks become available again (``a := g``);
* observations: the start state, a good sample, a bad sample, nothing (4 observations);
* priorities (the paper's): 1 at a bad sample (temporarily bad rocks included), with an empty
  tank, and at the start state; 2 everywhere else: from some point on, never sample a bad
  rock and never run dry.  Label ``"penalty"``; ``--parity '(start | "penalty") ? 1 : 2'``
  gives the authors' priorities, ``rocksample.props`` the same objective as LTL
  (``F G !"penalty"``).

What the authors' files fix beyond the appendix: the rocks and the start cell of RS[4,2] and
RS[4,3] (the appendix's figures; ``ROCKS`` below), the full tank after a good sample, and the
initial good sets: every non-empty set for k=2, but only sets of at most two rocks for k=3
(``--max-good 2``; "all three rocks good" does not occur in RS4_3_*.txt).  Their files list
the whole cross product of the features (positions x rock bits x fuel levels, restricted to
at most two set bits in g and in a), reachable or not; this PRISM model has only the
reachable states (tests/test_models_scaling.py pins both counts).

For other n and k the rocks are placed by a seeded pseudo-random draw (``--seed``) unless
``--rocks`` gives them; the start cell is (0, (n-1)//2) unless ``--start`` gives it.
"""

from __future__ import annotations

import argparse
import itertools
import random
import sys

from asciimap import DIRECTIONS, emit, uniform

PARITY = '(start | "penalty") ? 1 : 2'
ACTIONS = {"north": "N", "east": "E", "south": "S", "west": "W"}
# The paper's figures RS[4,2] and RS[4,3] (read with the authors' files): rock cells (x, y)
# in the order of the rock bits of the authors' state names, and the start cell.
ROCKS = {(4, 2): ((1, 1), (3, 3)), (4, 3): ((1, 0), (2, 2), (0, 3))}
PAPER_START = (0, 1)


def cells(text: str) -> list[tuple[int, int]]:
    return [tuple(int(v) for v in cell.split(",")) for cell in text.split()]


def default_rocks(n: int, k: int, start: tuple[int, int], seed: int) -> list[tuple[int, int]]:
    if (n, k) in ROCKS and start == PAPER_START:
        return list(ROCKS[n, k])
    free = [(x, y) for y in range(n) for x in range(n) if (x, y) != start]
    return random.Random(seed).sample(free, k)


def generate(n: int, k: int, c: int, rocks: list[tuple[int, int]], start: tuple[int, int],
             max_good: int, command: str) -> str:
    if len(set(rocks)) != k or start in rocks:
        raise SystemExit("rocksample.py: the rocks must be k different cells, not the start")
    if not all(0 <= v < n for cell in [*rocks, start] for v in cell):
        raise SystemExit("rocksample.py: a rock or the start cell is off the grid")
    if not (1 <= max_good <= k and c >= 1):
        raise SystemExit("rocksample.py: need 1 <= max_good <= k and c >= 1")
    rock_list = " ".join(f"{x},{y}" for x, y in rocks)
    good_sets = [g for size in range(1, max_good + 1)
                 for g in itertools.combinations(range(k), size)]
    out: list[str] = []
    w = out.append
    w(f"// RockSample[{n},{k}] with fuel capacity {c}: a case study of Chatterjee, Chmelik, Gupta,")
    w("// Kanodia, \"Qualitative analysis of POMDPs with temporal logic specifications for")
    w("// robotics applications\" (ICRA 2015), section \"RockSample problems\" and its appendix.")
    w("// Generated by models/generators/rocksample.py; do not edit, regenerate:")
    w(f"//   {command}")
    w("//")
    if (n, k) in ROCKS and list(rocks) == list(ROCKS[n, k]) and start == PAPER_START:
        w(f"// The paper's instance RS[{n},{k}], capacity {c}: the reachable part of the authors'")
        w(f"// file pps-icra15/RockSample/RS{n}_{k}_{c}.txt (which also lists unreachable states).")
    w(f"// A {n}x{n} grid (x column, y row from the top left, north is y-1), rocks at (x,y) =")
    w(f"// {rock_list}, start cell {start[0]},{start[1]} with a full tank ({c}).  Hidden per rock")
    w("// i: g_i good, a_i good and available.  From the initial state (start) every action draws")
    w(f"// the good rocks uniformly among the {len(good_sets)} sets of 1 to {max_good} rocks,"
      " with a = g.")
    w("// Moves are deterministic (into the border: no move) and use one unit of fuel (an")
    w("// empty tank stays empty).  Standing on a rock samples it: observed good (a_i) or bad;")
    w("// after a good sample the tank is full again and a_i becomes false, and when no rock")
    w("// is available any more, a := g.  Observed: start, good sample, bad sample, nothing.")
    w("// Objective (the paper's priorities: 1 at a bad sample, with an empty tank, and at")
    w("// start, else 2):")
    w(f"//   almostsure check rocksample{n}_{k}_{c}.prism --parity '{PARITY}'")
    w("// or, as LTL, rocksample.props: Pmax=? [ F G !\"penalty\" ]")
    w("")
    w("pomdp")
    w("")
    w("observables start endobservables")
    w('observable "sample" = at_rock ? (good_here ? 2 : 1) : 0;  // 0 none, 1 bad, 2 good')
    w("")
    w(f"const int N = {n};")
    w(f"const int CAP = {c};  // fuel capacity")
    w("")
    for i, (x, y) in enumerate(rocks):
        w(f"formula at{i} = x={x} & y={y};")
    w("formula at_rock = !start & (" + " | ".join(f"at{i}" for i in range(k)) + ");")
    w("formula good_here = !start & (" + " | ".join(f"(at{i} & a{i})" for i in range(k)) + ");")
    w("// the good sample uses the last available rock: all good rocks become available again")
    w("formula last = good_here & " + "+".join(f"(a{i} ? 1 : 0)" for i in range(k)) + " = 1;")
    w("formula penalty = !start & ((at_rock & !good_here) | f=0);")
    w("")
    w("module rover")
    w("  start : bool init true;")
    w(f"  x : [0..N-1] init {start[0]};")
    w(f"  y : [0..N-1] init {start[1]};")
    w("  f : [0..CAP] init CAP;")
    for i in range(k):
        w(f"  g{i} : bool init false;  // rock {i} at {rocks[i][0]},{rocks[i][1]} is good")
    for i in range(k):
        w(f"  a{i} : bool init false;  // rock {i} is good and available")
    w("")
    bit = lambda i, g: str(i in g).lower()  # noqa: E731
    draws = ["(start'=false)" + "".join(f"&(g{i}'={bit(i, g)})&(a{i}'={bit(i, g)})"
                                        for i in range(k)) for g in good_sets]
    for a in ACTIONS:
        w(f"  [{a}] start -> {uniform(draws)};")
    w("")
    rest = "&(f'=good_here ? CAP : max(f-1, 0))" + "".join(
        f"&(a{i}'=last ? g{i} : a{i} & !at{i})" for i in range(k))
    for a, d in ACTIONS.items():
        dx, dy = DIRECTIONS[d]
        var = "x" if dx else "y"
        move = f"max({var}-1, 0)" if dx + dy < 0 else f"min({var}+1, N-1)"
        w(f"  [{a}] !start -> ({var}'={move}){rest};")
    w("endmodule")
    w("")
    w('label "penalty" = penalty;')
    w('label "good_sample" = good_here;')
    w('label "bad_sample" = at_rock & !good_here;')
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("n", type=int, help="the grid is n x n")
    parser.add_argument("k", type=int, help="number of rocks")
    parser.add_argument("c", type=int, help="fuel capacity")
    parser.add_argument("--rocks", help='rock cells "x,y x,y ..." (default: the paper\'s for '
                        "RS[4,2] and RS[4,3], else a seeded random placement)")
    parser.add_argument("--start", help='start cell "x,y" (default 0,(n-1)//2)')
    parser.add_argument("--max-good", type=int,
                        help="largest number of good rocks drawn (default k)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random placement")
    parser.add_argument("-o", "--output", help="write here instead of standard output")
    args = parser.parse_args(argv)
    start = cells(args.start)[0] if args.start else (0, (args.n - 1) // 2)
    rocks = cells(args.rocks) if args.rocks else default_rocks(args.n, args.k, start, args.seed)
    max_good = args.k if args.max_good is None else args.max_good
    command = f"python models/generators/rocksample.py {args.n} {args.k} {args.c}"
    for flag, value in (("--rocks", args.rocks), ("--start", args.start)):
        if value:
            command += f" {flag} \"{value}\""
    if args.max_good is not None:
        command += f" --max-good {args.max_good}"
    if args.seed and not args.rocks:
        command += f" --seed {args.seed}"
    text = generate(args.n, args.k, args.c, rocks, start, max_good, command)
    return emit(text, args.output)


if __name__ == "__main__":
    sys.exit(main())
