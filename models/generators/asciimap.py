"""Reading the ASCII maps of the ICRA 2015 case studies, shared by ``maze.py`` and ``hallway.py``.

A map is a grid of single-character tokens separated by blanks, one row per line: ``1`` wall,
``0`` free, ``+`` a free start cell, ``A``-``D`` a free cell of that region.  Cells are
addressed ``(x, y)``: x is the column and y the row, both counted from 0 at the top-left
corner (so row 0 and column 0 are the border wall of every map), and *north* is ``y - 1``.
This is the addressing of the authors' product files (``5x2x0`` is x=5, y=2 in the mazes,
``s1x4xNx0`` is y=1, x=4 in the hallways).
"""

from __future__ import annotations

import sys

from dataclasses import dataclass
from pathlib import Path

# direction name -> (dx, dy); order N, E, S, W is the PRISM encoding 0, 1, 2, 3
DIRECTIONS = {"N": (0, -1), "E": (1, 0), "S": (0, 1), "W": (-1, 0)}
REGIONS = "ABCD"


@dataclass(frozen=True)
class Map:
    width: int
    height: int
    free: frozenset[tuple[int, int]]
    start: tuple[tuple[int, int], ...]
    regions: dict[str, tuple[tuple[int, int], ...]]

    def is_free(self, x: int, y: int) -> bool:
        return (x, y) in self.free

    def blocked(self, direction: str) -> list[tuple[int, int]]:
        """The free cells from which a step in ``direction`` runs into a wall (or off the map)."""
        dx, dy = DIRECTIONS[direction]
        return sorted((c for c in self.free if not self.is_free(c[0] + dx, c[1] + dy)),
                      key=lambda c: (c[1], c[0]))


def read_map(path: str | Path) -> Map:
    rows = [line.split() for line in Path(path).read_text(encoding="utf-8").splitlines()
            if line.strip()]
    width = max(len(row) for row in rows)
    free: set[tuple[int, int]] = set()
    start: list[tuple[int, int]] = []
    regions: dict[str, list[tuple[int, int]]] = {r: [] for r in REGIONS}
    for y, row in enumerate(rows):
        for x, token in enumerate(row):
            if token == "1":
                continue
            if token not in "0+" + REGIONS or len(token) != 1:
                raise SystemExit(f"{path}:{y + 1}: unexpected map token {token!r}")
            free.add((x, y))
            if token == "+":
                start.append((x, y))
            elif token in REGIONS:
                regions[token].append((x, y))
    start.sort(key=lambda c: (c[1], c[0]))
    by_row = lambda c: (c[1], c[0])  # noqa: E731
    return Map(width, len(rows), frozenset(free), tuple(start),
               {r: tuple(sorted(cells, key=by_row)) for r, cells in regions.items()})


def cells_expr(cells: list[tuple[int, int]] | tuple[tuple[int, int], ...], x: str = "x",
               y: str = "y") -> str:
    """A PRISM expression true exactly at ``cells``: per row, runs of adjacent columns."""
    if not cells:
        return "false"
    by_row: dict[int, list[int]] = {}
    for cx, cy in cells:
        by_row.setdefault(cy, []).append(cx)
    terms = []
    for cy in sorted(by_row):
        xs = sorted(set(by_row[cy]))
        runs: list[tuple[int, int]] = []
        for cx in xs:
            if runs and runs[-1][1] == cx - 1:
                runs[-1] = (runs[-1][0], cx)
            else:
                runs.append((cx, cx))
        parts = [f"{x}={a}" if a == b else f"({a}<={x}&{x}<={b})" for a, b in runs]
        cols = parts[0] if len(parts) == 1 else "(" + "|".join(parts) + ")"
        terms.append(f"({y}={cy}&{cols})")
    return terms[0][1:-1] if len(terms) == 1 else "|".join(terms)


def uniform(updates: list[str]) -> str:
    """``1/n:u1 + ... + 1/n:un`` (one update alone gets no probability)."""
    if len(updates) == 1:
        return updates[0]
    n = len(updates)
    return "\n      + ".join(f"1/{n}:{u}" for u in updates)


def emit(text: str, output: str | None) -> int:
    """Write a generated file to ``output``, or to standard output; the exit status 0."""
    if output:
        with open(output, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0
