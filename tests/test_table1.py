"""The 43 rows of the seed paper's Table 1, on the paper's own PPS files.

For every row: the state count and the count after the reduction equal the paper's, the
verdict is the pinned one, the full pipeline and the fast path agree, and every YES
controller passes the independent checker on the original parity POMDP.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from almostsure.explicit.check import check_controller
from almostsure.explicit.solver import solve
from almostsure.frontend.pps import read_pps

ROWS_FILE = Path(__file__).resolve().parents[1] / "experiments" / "table1_rows.csv"
ROWS = list(csv.DictReader(ROWS_FILE.open(encoding="utf-8")))

# Established by this engine (the seed reports times only); every YES is re-checked below.
VERDICTS = {
    "Space_shuttle/Space_shuttle - easy.txt": True,
    "Space_shuttle/Space_shuttle - medium.txt": True,
    "Space_shuttle/Space_shuttle - hard.txt": True,
    "Cheese maze 11 states/cheese_maze_problem_easy_spawn.txt": True,
    "Cheese maze 11 states/cheese_maze_problem_medium_spawn.txt": True,
    "Cheese maze 11 states/cheese_maze_hard_spawn.txt": True,
    "Cheese maze 23 states/cheese_maze_problem_easy_spawn.txt": True,
    "Cheese maze 23 states/cheese_maze_problem_medium_spawn.txt": True,
    "Cheese maze 23 states/cheese_maze_problem_hard_spawn.txt": False,
    "4x4_grid/4x4_grid - easy.txt": True,
    "5x5_grid/5x5_grid - easy.txt": True,
    "6x6_grid/6x6_grid - easy.txt": True,
    "7x7_grid/7x7_grid.txt": True,
    "8x8_grid/8x8_grid.txt": True,
    "RockSample/RS4_2_3.txt": False,
    "RockSample/RS4_2_4.txt": True,
    "RockSample/RS4_3_3.txt": False,
    "RockSample/RS4_3_4.txt": True,
    "Hallway/hallwayAut1.txt": True,
    "Hallway/hallwayAut2.txt": True,
    "Hallway/hallwayAut3.txt": True,
    "Hallway/hallwayAut4.txt": True,
    "Hallway/hallwayAut5.txt": True,
    "Hallway2/hallway2Aut1.txt": True,
    "Hallway2/hallway2Aut2.txt": False,
    "Hallway2/hallway2Aut3.txt": True,
    "Hallway2/hallway2Aut4.txt": True,
    "Hallway2/hallway2Aut5.txt": True,
    "Maze1/maze1aut1.txt": True,
    "Maze1/maze1Aut2.txt": True,
    "Maze1/maze1Aut3.txt": True,
    "Maze1/maze1Aut4.txt": True,
    "Maze1/maze1Aut5.txt": True,
    "Maze2/maze2Aut1.txt": True,
    "Maze2/maze2Aut2.txt": True,
    "Maze2/maze2Aut3.txt": True,
    "Maze2/maze2Aut4.txt": True,
    "Maze2/maze2Aut5.txt": True,
    "Maze3/maze3Aut1.txt": True,
    "Maze3/maze3Aut2.txt": True,
    "Maze3/maze3Aut3.txt": True,
    "Maze3/maze3Aut4.txt": True,
    "Maze3/maze3Aut5.txt": False,   # priorities {1, 3}: every play loses
}


def test_table_has_the_papers_43_rows() -> None:
    assert len(ROWS) == 43
    assert [row["file"] for row in ROWS] == list(VERDICTS)
    assert len({row["case_study"] for row in ROWS}) == 11


@pytest.mark.parametrize("row", ROWS, ids=[f"{r['case_study']}-{r['row']}" for r in ROWS])
def test_row(row: dict[str, str], external_models: Path) -> None:
    model = read_pps(external_models / "pps-icra15" / row["file"])
    general = solve(model, method="general")
    assert general.stats["states"] == int(row["states"])
    assert general.stats["reduced_states"] == int(row["reduced_states"])
    assert general.verdict is VERDICTS[row["file"]]
    fast = solve(model, method="auto")
    assert fast.verdict is general.verdict
    for solution in (general, fast):
        if solution.verdict:
            result = check_controller(model, solution.controller)
            assert result.ok, result.explain()
        else:
            assert solution.controller is None
