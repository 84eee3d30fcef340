"""Generate a PRISM-language POMDP: an N x N grid whose start cell is unknown (a scaling family).

    python models/generators/unknown_grid.py 4 > models/prism/unknown_grid4.prism
    python models/generators/unknown_grid.py 4 --slip 0.1 > models/prism/unknown_grid4_slip.prism
    almostsure check models/prism/unknown_grid4.prism --props models/prism/unknown_grid.props

Not a case study of the seed paper: a family that grows in N with little PRISM text, for
comparing the explicit engine with the BDD engine (issue 5, "where BDDs must win").  Model:

* cells (x, y), x the column and y the row, both from 0 at the top-left corner, north is
  y - 1 (the addressing of ``asciimap.py``); the goal is the bottom-right corner (N-1, N-1)
  and a trap is the cell west of it, (N-2, N-1); ``--obstacles`` adds wall cells;
* the start cell is uniform over the free cells other than the goal and the trap, drawn in
  two steps of N branches each (action ``place``: first x, then y); a draw that lands on the
  goal, the trap or an obstacle starts the draw again, so the start cell is exactly uniform;
* four actions north, east, south, west; a move into the border or an obstacle leaves the
  position unchanged; the goal and the trap are absorbing;
* observations: the drawing phase, and whether the robot is at the goal or at the trap;
  everywhere else the robot sees nothing;
* labels "goal" and "trap"; the property file ``unknown_grid.props`` asks the almost-sure
  reach-avoid question ``Pmax=? [ !"trap" U "goal" ]``.

Noise-free (the default) the answer is YES: N-1 moves north and N-1 moves west bring every
start cell to the top-left corner without passing the trap (it lies in the bottom row, and
only east and south moves enter it), so the belief support is a single cell; then east
along the top row and south down the last column reach the goal.  The belief supports are
(roughly) rectangles, so their number grows like N^4.

``--slip P``: every move goes in the intended direction with probability 1-P and otherwise,
with probability P/3 each, stays or goes to one of the two lateral cells (as a step in that
direction would).  The answer is NO: staying is possible under every action, so no cell ever
leaves the belief support, which is always all start cells; the goal can only be entered
from the trap or, moving south or (by a lateral slip) east or west, from the cells next to
it, and every action is risky from some start cell: east from (N-3, N-1) enters the trap,
south from (N-2, N-2), and north and west enter it by a lateral slip from the same two cells.
So the first move already ends in the trap with positive probability.

``--lamps K``: K lamps in the room, each switching on or off at random (probability 1/2)
at every step, which the robot can neither see nor use (one module ``lampI`` each,
synchronised on every action).  The answer does not change, but every belief support holds
all 2^K lamp settings: a family whose supports grow by the factor 2^K at the same shape,
which isolates what a support's size costs each engine (states N^2 * 2^K, supports as
without lamps).
"""

from __future__ import annotations

import argparse
import sys

from asciimap import DIRECTIONS, cells_expr, emit, uniform

PROPERTY = 'Pmax=? [ !"trap" U "goal" ]'
ACTIONS = {"north": "N", "east": "E", "south": "S", "west": "W"}
LATERAL = {"N": "EW", "S": "EW", "E": "NS", "W": "NS"}


def cells(text: str) -> list[tuple[int, int]]:
    """``"x,y x,y ..."`` as a sorted list of cells."""
    return sorted(tuple(int(v) for v in cell.split(",")) for cell in text.split())


def step(d: str, n: int, obstacles: set[tuple[int, int]]) -> str:
    """The update of a step in direction ``d`` (the position stays at a border or obstacle)."""
    dx, dy = DIRECTIONS[d]
    var, delta = ("x", dx) if dx else ("y", dy)
    move = f"max({var}-1, 0)" if delta < 0 else f"min({var}+1, N-1)"
    if not obstacles:
        return f"({var}'={move})"
    blocked = [(x, y) for x in range(n) for y in range(n)
               if (x, y) not in obstacles and (x + dx, y + dy) in obstacles]
    if not blocked:
        return f"({var}'={move})"
    return f"({var}'=block{d} ? {var} : {move})"


def lamps(k: int) -> list[str]:
    """K modules of one hidden Boolean each, set at random on every action."""
    if k == 0:
        return []
    out = ["module lamp1", "  on1 : bool init false;"]
    out += [f"  [{a}] true -> 0.5:(on1'=true) + 0.5:(on1'=false);" for a in ("place", *ACTIONS)]
    out += ["endmodule", ""]
    out += [f"module lamp{i} = lamp1 [on1=on{i}] endmodule" for i in range(2, k + 1)]
    return out + [""]


def generate(n: int, slip: float | None, obstacles: list[tuple[int, int]], command: str,
             hidden_lamps: int = 0) -> str:
    if n < 3:
        raise SystemExit("unknown_grid.py: N must be at least 3")
    goal, trap = (n - 1, n - 1), (n - 2, n - 1)
    walls = set(obstacles)
    for c in walls:
        if not (0 <= c[0] < n and 0 <= c[1] < n) or c in (goal, trap):
            raise SystemExit(f"unknown_grid.py: obstacle {c} is off the grid, the goal or the trap")
    invalid = sorted(walls | {goal, trap}, key=lambda c: (c[1], c[0]))
    out: list[str] = []
    w = out.append
    kind = "noise-free moves" if slip is None else f"moves that slip with probability {slip:g}"
    w(f"// Unknown-start grid {n}x{n}, {kind}: the robot does not know where it starts and")
    w("// must reach the goal without entering the trap next to it (a scaling family for the")
    w("// explicit and the BDD engine; not a case study of the seed paper).")
    w("// Generated by models/generators/unknown_grid.py; do not edit, regenerate:")
    w(f"//   {command}")
    w("//")
    w(f"// Cells (x, y): column x, row y from the top-left corner, north is y-1.  Goal ({goal[0]},"
      f" {goal[1]}),")
    w(f"// trap ({trap[0]}, {trap[1]}) west of it, both observed and absorbing"
      + (f"; obstacles {' '.join(f'{x},{y}' for x, y in obstacles)}." if obstacles else "."))
    w("// Phase 0 draws x, phase 1 draws y (action place, N branches each); a draw on the goal,")
    w("// the trap or an obstacle starts again, so the start is uniform over the other cells.")
    w("// Then phase 2: north, east, south, west; a move into the border or an obstacle does")
    w("// nothing.  Outside the goal and the trap the robot observes nothing.")
    if hidden_lamps:
        w(f"// {hidden_lamps} hidden lamps switch on or off at random (probability 1/2) at every"
          " step;")
        w("// the robot neither sees nor uses them: every belief support holds all their"
          " settings.")
    if slip is None:
        w("// Answer YES: N-1 moves north and N-1 west put every start cell in the top-left")
        w("// corner without crossing the trap (only east and south moves enter it); from")
        w("// there, east along the top row and south down the last column reach the goal.")
    else:
        w("// Slips: a move goes as intended with probability 1-SLIP, else (SLIP/3 each) stays")
        w("// or goes to one of the two lateral cells.  Answer NO: staying is possible under")
        w("// every action, so the belief support is always all start cells, and from them")
        w(f"// every action may enter the trap: east from ({n - 3}, {n - 1}), south from"
          f" ({n - 2}, {n - 2}), north")
        w("// and west by a lateral slip from these two cells.")
    w("// Objective (unknown_grid.props):")
    w(f"//   {PROPERTY}")
    w("")
    w("pomdp")
    w("")
    w("observables phase endobservables")
    w('observable "at_goal" = goal;')
    w('observable "at_trap" = trap;')
    w("")
    w(f"const int N = {n};")
    if slip is not None:
        w(f"const double SLIP = {slip:g};")
    w("")
    w(f"formula goal = phase=2 & x={goal[0]} & y={goal[1]};")
    w(f"formula trap = phase=2 & x={trap[0]} & y={trap[1]};")
    if walls:
        w("// blockX: the neighbour in direction X is an obstacle")
        for d in "NESW":
            dx, dy = DIRECTIONS[d]
            blocked = [(x, y) for x in range(n) for y in range(n)
                       if (x, y) not in walls and (x + dx, y + dy) in walls]
            if blocked:
                w(f"formula block{d} = {cells_expr(blocked)};")
    w("")
    w("module robot")
    w("  phase : [0..2] init 0;  // 0 draw x, 1 draw y, 2 move")
    w("  x : [0..N-1] init 0;")
    w("  y : [0..N-1] init 0;")
    w("")
    w("  [place] phase=0 -> " + uniform([f"(x'={i})&(y'=0)&(phase'=1)" for i in range(n)]) + ";")
    rows = []
    for j in range(n):
        bad = [(x, y) for x, y in invalid if y == j]
        here = cells_expr(bad).removeprefix(f"y={j}&")  # one row: a condition on x
        here = here if here.startswith("(") else f"({here})"
        rows.append(f"(y'={j})&(phase'={here} ? 0 : 2)" if bad else f"(y'={j})&(phase'=2)")
    w("  [place] phase=1 -> " + uniform(rows) + ";")
    w("")
    for a, d in ACTIONS.items():
        if slip is None:
            update = step(d, n, walls)
        else:
            branches = [f"(1-SLIP):{step(d, n, walls)}", "SLIP/3:true"]
            branches += [f"SLIP/3:{step(e, n, walls)}" for e in LATERAL[d]]
            update = " + ".join(branches)
        w(f"  [{a}] phase=2 & !goal & !trap -> {update};")
    for a in ACTIONS:
        w(f"  [{a}] goal | trap -> true;")
    w("endmodule")
    w("")
    out += lamps(hidden_lamps)
    w('label "goal" = goal;')
    w('label "trap" = trap;')
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("n", type=int, help="the grid is N x N (N >= 3)")
    parser.add_argument("--slip", type=float, help="slip probability of every move")
    parser.add_argument("--obstacles", default="", help='obstacle cells: "x,y x,y ..."')
    parser.add_argument("--lamps", type=int, default=0,
                        help="hidden lamps that switch at random at every step (default 0)")
    parser.add_argument("-o", "--output", help="write here instead of standard output")
    args = parser.parse_args(argv)
    command = f"python models/generators/unknown_grid.py {args.n}"
    if args.slip is not None:
        command += f" --slip {args.slip:g}"
    if args.obstacles:
        command += f" --obstacles \"{args.obstacles}\""
    if args.lamps:
        command += f" --lamps {args.lamps}"
    text = generate(args.n, args.slip, cells(args.obstacles), command, args.lamps)
    return emit(text, args.output)


if __name__ == "__main__":
    sys.exit(main())
