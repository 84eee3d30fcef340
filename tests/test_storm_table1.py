"""Storm's qualitative analysis against ours on the reachability rows of the seed's Table 1.

Which rows.  Storm's almost-sure POMDP analysis checks ``P [F target]`` and ``P [a U b]``
only.  Of the Table 1 objectives on our PRISM models (models/prism, ``.props`` files) these
are reachability or co-safety: **liveness** ``F "inD"`` (given to Storm as it is) and, through
a product with their automaton, **sequencing and avoiding obstacles** (a nested until) and
**coverage** ``F "inA" & F "inB" & F "inC"``, for Hallway, Hallway 2 and Maze A, B, C: 15
rows.  The product file (experiments/cosafety_product.py: the model plus a module that runs
our automaton for the formula on the labels of the state each step leaves, and
``label "accept"``) is one PRISM file that both tools read, with ``Pmax=? [ F "accept" ]``.
The other rows are not reachability: recurrence, recurrence and avoidance (Büchi and coBüchi
conditions), the Space Shuttle, the Cheese mazes and the Grids (goal infinitely often,
poison / traps finitely often) and RockSample (``F G !"penalty"``).

What is pinned (:data:`TABLE1_ROWS`) and checked as in tests/test_storm_verdicts.py: our
verdict (explicit engine, controller checked), Storm's search and region, the MDP value, and
the number of states of the file (ours, and Storm's, whose build is pruned by the property:
states reachable only through the target are left out).  Storm's search does not finish
within a minute on three sequencing products (``TIMEOUT``, measured by
experiments/storm_verdicts.py; not run here): two where we say yes (Maze A, Maze C: cases
Storm leaves open, our controllers are checked) and Hallway 2, where we say no.

The product of each of the 15 rows has exactly the state count of the paper's Table 1 (|S| of
the authors' product files, which read the labels one step late as this product does), and
our verdict on it equals our verdict on the model with the LTL formula.
"""

from __future__ import annotations

import csv
import gzip
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import pytest

from almostsure.frontend.errors import InputError
from almostsure.frontend.props import parse_ltl
from experiments.cosafety_product import REACH_ACCEPT, product_text, write_product
from tests.test_symbolic_prism import run_check
from tests.test_storm_verdicts import (REFUSED, TEST_STORM_SECONDS, TIMEOUT, Row, StormRun,
                                 our_result, storm_answers)

ROOT = Path(__file__).resolve().parents[1]

PRISM = ROOT / "models" / "prism"


class Table1Row(NamedTuple):
    """One Table 1 row given to Storm, and its pinned answers."""

    case: str              # as in experiments/table1_rows.csv
    objective: str         # the property name in the .props file
    model: str             # file name in models/prism
    props: str
    ours: bool
    mdp: str               # Storm's Pmax on the fully observable MDP
    search: bool | str     # Storm's analyze_for_initial_states, or TIMEOUT
    region: bool | None
    states: int            # our states of the file both read (the model, or the product)
    storm_states: int      # Storm's: its build is pruned by the property

    @property
    def id(self) -> str:
        return f"{self.case} {self.objective}"

    @property
    def via_product(self) -> bool:
        return self.objective != "liveness"


def _rows() -> list[Table1Row]:
    answers = {  # (ours, search, region, states, storm_states); every MDP value is 1
        ("Hallway", "liveness"): (True, True, True, 62, 59),
        ("Hallway", "sequencing"): (True, True, True, 276, 219),
        ("Hallway", "coverage"): (True, True, True, 453, 402),
        ("Hallway 2", "liveness"): (True, True, True, 94, 91),
        ("Hallway 2", "sequencing"): (False, TIMEOUT, None, 436, 347),
        ("Hallway 2", "coverage"): (True, True, True, 709, 626),
        ("Maze A", "liveness"): (True, True, True, 85, 85),
        ("Maze A", "sequencing"): (True, TIMEOUT, None, 371, 307),
        ("Maze A", "coverage"): (True, True, True, 573, 509),
        ("Maze B", "liveness"): (True, True, True, 81, 74),
        ("Maze B", "sequencing"): (True, True, True, 380, 308),
        ("Maze B", "coverage"): (True, True, True, 641, 580),
        ("Maze C", "liveness"): (True, True, True, 57, 54),
        ("Maze C", "sequencing"): (True, TIMEOUT, None, 267, 215),
        ("Maze C", "coverage"): (True, True, True, 439, 417),
    }
    files = {"Hallway": ("hallway.prism", "hallway.props"),
             "Hallway 2": ("hallway2.prism", "hallway.props"),
             "Maze A": ("mazeA.prism", "maze.props"), "Maze B": ("mazeB.prism", "maze.props"),
             "Maze C": ("mazeC.prism", "maze.props")}
    return [Table1Row(case, objective, *files[case], ours, "1", *storm)
            for (case, objective), (ours, *storm) in answers.items()]


TABLE1_ROWS = _rows()
LIVENESS = 'Pmax=? [ F "inD" ]'


def storm_input(row: Table1Row, workdir: Path) -> tuple[Path, str]:
    """The file both tools read for ``row`` and its reachability property (the product is
    written into ``workdir``)."""
    if not row.via_product:
        return PRISM / row.model, LIVENESS
    out = workdir / f"{Path(row.model).stem}_{row.objective}.prism"
    return write_product(PRISM / row.model, PRISM / row.props, row.objective, out), REACH_ACCEPT


def storm_row(row: Table1Row, path: Path, prop: str) -> Row:
    """``row`` as a row of tests/test_storm_verdicts.py (for :class:`StormRun`)."""
    return Row(str(path), "", prop, row.ours, row.search, row.region, row.mdp)


def paper_states() -> dict[tuple[str, str], int]:
    """|S| of Table 1 per (case, row) from experiments/table1_rows.csv."""
    with open(ROOT / "experiments" / "table1_rows.csv", encoding="utf-8") as f:
        return {(r["case_study"], r["row"]): int(r["states"]) for r in csv.DictReader(f)}


PAPER_ROW = {"sequencing": "seq. and avoid. obstacles", "coverage": "coverage",
             "liveness": "liveness"}


def test_the_table_obeys_the_rules() -> None:
    assert len({row.id for row in TABLE1_ROWS}) == len(TABLE1_ROWS) == 15
    for row in TABLE1_ROWS:
        if row.search is True or row.region:
            assert row.ours, f"{row.id}: Storm says yes, we say no"
        assert row.search is not False, f"{row.id}: a case Storm misses, list it"
        assert (row.search in (TIMEOUT, REFUSED)) == (row.region is None)


@pytest.mark.parametrize("row", TABLE1_ROWS, ids=lambda r: r.id)
def test_product_has_the_paper_size_and_the_ltl_verdict(row: Table1Row, tmp_path: Path) -> None:
    """The product file of every row (liveness too, although Storm reads the model itself
    there) has the paper's |S| and our verdict."""
    path = write_product(PRISM / row.model, PRISM / row.props, row.objective,
                         tmp_path / "product.prism")
    product = our_result(path, storm_row(row, path, REACH_ACCEPT))
    assert product["states"] == paper_states()[(row.case, PAPER_ROW[row.objective])]
    if row.via_product:
        assert product["states"] == row.states
    assert product["verdict"] is row.ours
    assert product["controller_checked"] is (True if row.ours else None)
    assert _ltl_verdict(row) is row.ours


def _ltl_verdict(row: Table1Row) -> bool:
    """Our verdict on the model with the row's LTL property (from the .props file)."""
    status, result, err = run_check([str(PRISM / row.model), "--props", str(PRISM / row.props),
                                     "--property", row.objective])
    assert status in (0, 1), err
    return result["verdict"]


@pytest.mark.parametrize("row", [r for r in TABLE1_ROWS if r.search != TIMEOUT],
                         ids=lambda r: r.id)
def test_storm_as_pinned(row: Table1Row, tmp_path: Path) -> None:
    path, prop = storm_input(row, tmp_path)
    pinned = storm_row(row, path, prop)
    storm = StormRun(path, pinned, True, TEST_STORM_SECONDS)
    ours = our_result(path, pinned)  # meanwhile
    found = storm.result()
    assert (ours["verdict"], ours["states"]) == (row.ours, row.states)
    assert found.get("mdp") == row.mdp, found
    assert found.get("storm_states") == row.storm_states, found
    assert storm_answers(found) == (row.search, row.region), found


MODEL = """pomdp
observables x endobservables
module m
  x : [0..2] init 0;
  [go] x<2 -> (x'=x+1);
  [go] x=2 -> true;
endmodule
label "one" = x=1;
label "two" = x=2;
"""


@pytest.mark.parametrize("text, formula, where, message", [
    (MODEL, 'G F "one"', "m.prism: ", '(G (F "one")) is not co-safety: its automaton does not '
     "accept exactly the words that reach an accepting sink"),
    (MODEL, 'F "three"', "m.prism:1:3: ", '"three" is not a label of the model (labels: one, '
     "two)"),
    (MODEL.replace("[go] x=2", "[] x=2"), 'F "two"', "m.prism:6:3: ",
     "an unlabelled command steps without the automaton; give it an action"),
    (MODEL.replace('"two"', '"accept"'), 'F "one"', "m.prism: ",
     'the model already has a label "accept"'),
])
def test_product_refuses(text: str, formula: str, where: str, message: str) -> None:
    with pytest.raises(InputError) as error:
        product_text(text, "m.prism", parse_ltl(formula))
    assert str(error.value) == where + message


def test_product_of_a_sequence(tmp_path: Path) -> None:
    """The chain x = 0, 1, 2, 2, ...: the automaton reads the labels one step late, so
    F ("one" & F "two") has the product states (x, q) = (0, start), (1, start),
    (2, seen one), (2, accept); F ("two" & F "one") never accepts."""
    path = tmp_path / "p.prism"
    for formula, verdict, states in (('F ("one" & (F "two"))', True, 4),
                                     ('F ("two" & (F "one"))', False, 4)):
        path.write_text(product_text(MODEL, "m.prism", parse_ltl(formula)), encoding="utf-8")
        result = our_result(path, Row(str(path), "", REACH_ACCEPT, True, True, True, "1"))
        assert (result["verdict"], result["states"]) == (verdict, states), formula


def test_storm_verdicts_script_lists_a_case_storm_does_not_answer(tmp_path: Path) -> None:
    """experiments/storm_verdicts.py end to end on one row: Maze C sequencing, where Storm's
    search gets 2 s (it needs more than a minute) and we say yes: the row is counted as "no
    answer" and our controller, written next to the table, passes ``almostsure verify``."""
    command = [sys.executable, "-m", "experiments.storm_verdicts", "--group",
               "table1", "--only", "mazeC.prism x sequencing", "--storm-timeout", "2",
               "--timeout", "60", "--out", str(tmp_path), "--output", "t"]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=180, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    with open(tmp_path / "t.csv", encoding="utf-8") as f:
        (record,) = csv.DictReader(f)
    assert {key: record[key] for key in ("group", "file", "ours", "controller_checked",
                                         "ours_symbolic", "storm_search", "storm_misses",
                                         "as_pinned")} == {
        "group": "table1", "file": "models/prism/mazeC.prism x sequencing automaton",
        "ours": "True", "controller_checked": "True", "ours_symbolic": "True",
        "storm_search": "timeout", "storm_misses": "no answer", "as_pinned": "True"}
    table = (tmp_path / "t.md").read_text(encoding="utf-8")
    assert ("- Cases Storm misses (we say yes, its search says no): 0; no answer from Storm "
            "within its limit where we say yes: 1; Storm refuses the model and we say yes: 0.  "
            "Our checked controllers for them are in t_misses/ next to this table (gzipped "
            "JSON: `gunzip -k` it, then `almostsure verify MODEL ... CONTROLLER.json`).") in table
    assert "- As pinned in the tests (our verdict, Storm's answers within this run's limit, " \
           "the MDP value): 1 of 1." in table
    (packed,) = (tmp_path / "t_misses").iterdir()
    controller = tmp_path / "controller.json"
    controller.write_bytes(gzip.decompress(packed.read_bytes()))
    product = write_product(PRISM / "mazeC.prism", PRISM / "maze.props", "sequencing",
                            tmp_path / "product.prism")
    verify = subprocess.run([sys.executable, "-m", "almostsure", "verify", str(product),
                             "--prop", REACH_ACCEPT, str(controller)], capture_output=True,
                            text=True, cwd=ROOT, timeout=120)
    assert verify.returncode == 0, verify.stdout + verify.stderr


def test_storm_reads_the_model_formulas_in_a_property_as_we_do() -> None:
    """``F inD`` (the formula the label "inD" is defined by) is ``F "inD"`` for both tools."""
    path = PRISM / "mazeC.prism"
    row = Row(str(path), "", "Pmax=? [ F inD ]", True, True, True, "1")
    found = StormRun(path, row, True, TEST_STORM_SECONDS).result()
    assert (storm_answers(found), found.get("mdp"), found.get("storm_states")) == \
        ((True, True), "1", 54)
    assert (our_result(path, row)["verdict"], our_result(path, row)["states"]) == (True, 57)
