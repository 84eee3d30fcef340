"""Our verdicts against Storm's qualitative analysis, on every reachability and reach-avoid
property that comes with the third-party PRISM-language POMDPs (stormpy 2.0).

For each instance (file, constants, property) three answers are pinned in :data:`ROWS`:

* **ours**: the verdict of ``almostsure check FILE --const ... --prop ... --json`` (the CLI,
  in-process); every YES must come with ``controller_checked`` true.
* **Storm's search**: ``analyze_for_initial_states(k)`` of Storm's iterative policy search
  (``IterativePolicySearch``, an extension of Chatterjee, Chmelík and Davies, AAAI 2016) on
  the model built by ``stormpy.build_model(program, properties)`` (pruned by the property),
  made canonic and prepared (``prepare_for_qualitative_search`` makes the states absorbing
  from which even the fully observable MDP cannot reach the target almost surely).  The
  lookahead ``k`` is the number of states, as in Storm's CLI (``--lookaheadhorizon 0``) and
  its QualitativeAnalysisTest; with the default real-valued ranking Storm replaces it by 10
  anyway.  True means: Storm found a memoryless observation-based (randomised) policy, with
  switching to earlier policies, that reaches the target almost surely from the initial
  state.  The search is sound and incomplete, so False proves nothing.  Next to it, **Storm's
  region**: whether the initial belief support is in the winning region that the same call
  leaves behind (``last_winning_region``, queried with ``WinningRegionQueryInterface``);
  Storm's CLI prints it as "Initial state is safe!".
* **the MDP value**: Storm's maximal probability of the property on the POMDP read as a
  fully observable MDP (``model_checking(..., force_fully_observable=True)``, exact
  arithmetic), an upper bound on what any observation-based controller achieves.

The rules, checked on the pinned table by :func:`test_the_table_obeys_the_rules` and the
table checked against both tools by :func:`test_verdicts_as_pinned`:

1. Storm's search (or region) says yes => we say yes.
2. We say yes and Storm's search says no => the case is in :data:`STORM_MISSES` (and our
   controller passed the independent checker, as for every YES).
3. The MDP value is below 1 => we say no.
4. PRISM's ``// RESULT:`` (prism-tests-pomdps) or the qualitative reading of the folder's
   SOURCES.md => our verdict.  A Pmax strictly below 1 (upper bound of PRISM's interval)
   means no; 1.0 means yes here (guess-multi N>=3, where the expected number of guesses is
   finite, so the value is attained, not a limit); a finite Rmin means some policy reaches
   the target almost surely (PRISM reports Infinity otherwise), so yes.
5. The CAV'21 artifact's logs (Storm of 2021, same search, "From initial state, one can
   almost-surely reach the target") => we say yes (:data:`CAV21_STORM_LOG`).

Which properties.  Every ``Pmax=? [F ...]`` and ``P.. [a U b]`` of the folders' ``.props``
files and of PRISM's ``// RESULT:`` files; the CAV'21 property ``Pmax=? ["notbad" U
"goal"]`` with the constants of gridstorm-cav21/SOURCES.md (both instances of each model,
and rocks3.nm with N=4, which only Storm and our ``--disabled-to-sink`` build); for Storm's
own test files (no ``.props``) the properties and constants of Storm's tests
(QualitativeAnalysisTest.cpp: simple.prism ``F "goal"`` with slippery 0.4 and 0, maze2.prism
``F "goal"`` and ``!"bad" U "goal"`` with sl 0.4 and 0, plus sl=0.3 of the CAV'21 README;
BeliefExplorationAPITest.cpp: refuel.prism ``"notbad" U "goal"`` with N=4, and N=5 of our
builder table).  Reward properties ``R..[F φ]`` (grid, maze, network, guess-multi,
mdp_simple, simple2) are not probability properties, but their target φ is: each such
target appears once as ``Pmax=? [F φ]`` (marked "target of R" below).  Not compared: Pmin
and ``filter`` properties (crypt ``Pmin=? [F correct=1]``, mdp_simple's ``Pmin`` and
``filter(state, Pmin..)``), which ask about every controller: we refuse them.

Workarounds for Storm, as in tests/test_prism_storm.py (reused from there): avoid.nm's
observables are renamed, the guess tests of prism-tests-pomdps get their observables block
first.  PRISM lets a property name an observable like a label (``"target"`` in gridworld and
maze); Storm refuses that ("Terminal states refer to illegal label 'target'"), so Storm gets
the observable's expression instead (:func:`test_storm_refuses_observables_as_labels`).

Storm runs in a forked process with a one-minute limit.  Where its search does not finish
within a minute on the reference machine (``TIMEOUT``: crypt4, crypt6, avoid N=7, evade,
rocks2; measured by experiments/storm_verdicts.py) the tests do not run it; the MDP value and
our verdict are still checked.  The searches that did finish get twice that in the tests.
Storm refuses rocks3.nm (``REFUSED``: one observation enables different numbers of actions).

**The case Storm misses** (:data:`STORM_MISSES`): mdp_simple.prism ``Pmax=? [ F t=1 ]`` is
fully observable and playing ``a`` five times reaches ``t=1`` surely; PRISM says 1.0, we say
yes, Storm's ``analyze_for_initial_states`` says False while its own winning region contains
the initial state.  The cause is at the end of ``IterativePolicySearch::analyze`` (Storm
829f82a, src/storm-pomdp/analysis/IterativePolicySearch.cpp): when the SMT search never
succeeds under the assumption "the initial states are covered" (here nothing is left to
find: graph preprocessing, ``analyseProb1Max``, already made the initial state a target),
the answer is ``winningRegion.query(z, I_z)`` for *every* observation z, with ``I_z`` the
initial states observed as z, and for an observation without initial states ``I_z`` is
empty and the query is false when z has no winning support at all, as the observation of a
losing sink (``t=2``) has.  :func:`test_storm_search_misses_an_initial_state_won_by_graph_analysis`
is a three-state reproducer, with two variants that Storm gets right.
"""

from __future__ import annotations

import contextlib
import io
import json
import multiprocessing
import os
import time
from fractions import Fraction
from pathlib import Path
from typing import Any, NamedTuple

import pytest

from almostsure.cli import main as cli_main
from tests.test_prism_storm import (_OBSERVABLES_LAST, _avoid_without_clashes, _observables_first,
                              storm_program)

stormpy = pytest.importorskip("stormpy")
import stormpy.datastructures  # noqa: E402
import stormpy.pomdp  # noqa: E402

STORM_SECONDS = 60.0  # Storm's limit: a search that does not finish within it is TIMEOUT
TEST_STORM_SECONDS = 2 * STORM_SECONDS  # the tests' limit, with room for a loaded machine
TIMEOUT = "timeout"  # Storm's search does not finish within STORM_SECONDS: not run by the tests
REFUSED = "refused"  # Storm's search refuses the model


class Row(NamedTuple):
    """One instance and its pinned answers."""

    file: str
    constants: str
    prop: str
    ours: bool
    search: bool | str     # analyze_for_initial_states, or TIMEOUT / REFUSED
    region: bool | None    # initial belief support in Storm's last winning region
    mdp: str               # Storm's exact Pmax on the fully observable MDP
    prism: tuple[str, bool] | None = None   # PRISM's result and its qualitative reading
    source: str = ""       # where the property comes from
    storm_prop: str | None = None           # the property as given to Storm, if different
    options: tuple[str, ...] = ()           # extra options for our CLI
    slow: bool = False

    @property
    def id(self) -> str:
        return row_id(self.file, self.constants, self.prop)


def row_id(file: str, constants: str, prop: str) -> str:
    """The test id of an instance: ``file[constants]property``."""
    return f"{file}[{constants}]{prop}"


K2T3 = "K=2,T=3"
NETWORK = "Pmax=? [ F sched=0 & t=T-1 & k=K-1 ]"
CAV21 = 'Pmax=? ["notbad" U "goal"]'
RMIN = "target of R"

ROWS: tuple[Row, ...] = (
    # ---- prism-examples-pomdps -----------------------------------------------------------
    Row("prism-examples-pomdps/crypt/crypt3.prism", "", "Pmax=? [ F correct=1 ]",
        False, False, False, "1", source="crypt.props"),
    Row("prism-examples-pomdps/crypt/crypt4.prism", "", "Pmax=? [ F correct=1 ]",
        False, TIMEOUT, None, "1", source="crypt.props"),
    Row("prism-examples-pomdps/crypt/crypt6.prism", "", "Pmax=? [ F correct=1 ]",
        False, TIMEOUT, None, "1", source="crypt.props", slow=True),
    Row("prism-examples-pomdps/gridworld/3x3grid.prism", "", 'Pmax=? [ F "target" ]',
        True, True, True, "1", source=f"grid.props ({RMIN})", storm_prop="Pmax=? [ F target ]"),
    Row("prism-examples-pomdps/gridworld/4x4grid.prism", "", 'Pmax=? [ F "target" ]',
        True, True, True, "1", source=f"grid.props ({RMIN})", storm_prop="Pmax=? [ F target ]"),
    Row("prism-examples-pomdps/gridworld/3x3grid_bounded.prism", "K=2", 'Pmax=? [ F "target" ]',
        False, False, False, "3/4", source="grid_bounded.props",
        storm_prop="Pmax=? [ F target ]"),
    Row("prism-examples-pomdps/gridworld/4x4grid_bounded.prism", "K=2", 'Pmax=? [ F "target" ]',
        False, False, False, "1/3", source="grid_bounded.props",
        storm_prop="Pmax=? [ F target ]"),
    *(Row(f"prism-examples-pomdps/network/network{n}{kind}.prism", K2T3, NETWORK,
          True, True, True, "1", source=f"network{'_priorities' * ('prio' in kind)}.props "
                                        f"({RMIN})")
      for n in (2, 3) for kind in ("", "_noidle", "_priorities", "_priorities_noidle")),
    *(Row("prism-examples-pomdps/simple/guess-multi.prism", f"N={n}", 'Pmax=? [ F "correct" ]',
          n >= 3, n >= 3, n >= 3, "1", source="guess-multi.props (\"should be 1 for N>=3\")")
      for n in (1, 2, 3, 4)),
    Row("prism-examples-pomdps/simple/guess.prism", "", 'Pmax=? [ F "correct" ]',
        False, False, False, "1", source="guess.props"),
    Row("prism-examples-pomdps/simple/maze.prism", "", 'Pmax=? [ F "target" ]',
        True, True, True, "1", source=f"maze.props ({RMIN})", storm_prop="Pmax=? [ F s=10 ]"),
    Row("prism-examples-pomdps/simple/maze2.prism", "", 'Pmax=? [ F "target" ]',
        True, True, True, "1", source=f"maze.props ({RMIN})", storm_prop="Pmax=? [ F s=13 ]"),
    # ---- prism-tests-pomdps: the // RESULT lines ----------------------------------------
    Row("prism-tests-pomdps/3x3grid.prism", "", "Pmax=? [ F o=2 ]",
        True, True, True, "1", ("Rmin [2.8496094277343733,2.8750000000000004]", True),
        source=RMIN),
    Row("prism-tests-pomdps/3x3grid_bounded.prism", "K=2", "Pmax=? [ F o=2 ]",
        False, False, False, "3/4", ("[0.37500000000000006,0.375000078125]", False)),
    Row("prism-tests-pomdps/crypt3.prism", "", "Pmax=? [ F correct=1 ]",
        False, False, False, "1", ("0.5", False)),
    *(Row("prism-tests-pomdps/guess-multi.prism", f"N={n}", 'Pmax=? [ F "correct" ]',
          n >= 3, n >= 3, n >= 3, "1", (value, n >= 3))
      for n, value in ((1, "0.6"), (2, "0.9"), (3, "1.0"), (4, "1.0"))),
    Row("prism-tests-pomdps/guess.prism", "", 'Pmax=? [ F "correct" ]',
        False, False, False, "1", ("0.6", False)),
    Row("prism-tests-pomdps/maze.prism", "", 'Pmax=? [ F "target" ]',
        True, True, True, "1", ("Rmin 4.3", True), source=RMIN,
        storm_prop="Pmax=? [ F s=10 ]"),
    Row("prism-tests-pomdps/maze2.prism", "", 'Pmax=? [ F "target" ]',
        True, True, True, "1", ("Rmin [5.69230763076923,5.692307692307692]", True),
        source=RMIN, storm_prop="Pmax=? [ F s=13 ]"),
    Row("prism-tests-pomdps/mdp_simple.prism", "", "Pmax=? [ F t=1 ]",
        True, False, True, "1", ("1.0", True)),
    Row("prism-tests-pomdps/mdp_simple.prism", "", "Pmax=? [ s<=2 U t=1 ]",
        False, False, False, "3/10", ("0.3", False)),
    Row("prism-tests-pomdps/mdp_simple.prism", "", "Pmax=? [ F t>0 ]",
        True, True, True, "1", ("Rmin 1.0", True), source=RMIN),
    *(Row(f"prism-tests-pomdps/network2{kind}.prism", K2T3, NETWORK,
          True, True, True, "1", ("R intervals", True), source=RMIN)
      for kind in ("", "_noidle", "_priorities", "_priorities_noidle")),
    Row("prism-tests-pomdps/nonobs-target.prism", "", "Pmax=? [ F o=2 ]",
        False, False, False, "1", ("0.5", False)),
    # PRISM refuses the unobservable target; Storm and we do not
    Row("prism-tests-pomdps/nonobs-target.prism", "", "Pmax=? [ F o>=2&s=2 ]",
        False, False, False, "1/2", None, source="nonobs-target.prism.props (PRISM: "
                                                  "Error:observable)"),
    # ---- storm-testfiles-pomdp: the properties of Storm's own tests --------------------
    *(Row("storm-testfiles-pomdp/simple.prism", f"slippery={sl}", 'Pmax=? [ F "goal" ]',
          False, False, False, "1", source="QualitativeAnalysisTest.cpp")
      for sl in ("0.4", "0.0")),
    *(Row("storm-testfiles-pomdp/maze2.prism", f"sl={sl}", prop, goal, goal, goal, mdp,
          source="QualitativeAnalysisTest.cpp" if sl != "0.3" else "CAV'21 README")
      for sl in ("0.0", "0.3", "0.4")
      for prop, goal, mdp in (('Pmax=? [ F "goal" ]', True, "1"),
                              ('Pmax=? [ !"bad" U "goal" ]', False, "11/13"))),
    Row("storm-testfiles-pomdp/refuel.prism", "N=4", 'Pmax=? [ "notbad" U "goal" ]',
        False, False, False, "19/31", source="BeliefExplorationAPITest.cpp"),
    Row("storm-testfiles-pomdp/refuel.prism", "N=5", 'Pmax=? [ "notbad" U "goal" ]',
        False, False, False, "3651/4375", source="BeliefExplorationAPITest.cpp (N of our builder "
                                         "table)"),
    Row("storm-testfiles-pomdp/simple2.prism", "", 'Pmax=? [ F "goal" ]',
        True, True, True, "1", source=f"BeliefExplorationAPITest.cpp ({RMIN})"),
    # ---- gridstorm-cav21: the CAV'21 instances ------------------------------------------
    Row("gridstorm-cav21/avoid.nm", "N=6,RADIUS=3", CAV21, True, True, True, "1", slow=True),
    Row("gridstorm-cav21/avoid.nm", "N=7,RADIUS=4", CAV21, True, TIMEOUT, None, "1",
        slow=True),
    Row("gridstorm-cav21/evade.nm", "N=6,RADIUS=2", CAV21, True, TIMEOUT, None, "1",
        slow=True),
    Row("gridstorm-cav21/evade.nm", "N=7,RADIUS=2", CAV21, True, TIMEOUT, None, "1",
        slow=True),
    Row("gridstorm-cav21/intercept.nm", "N=7,RADIUS=1", CAV21, True, True, True, "1",
        slow=True),
    Row("gridstorm-cav21/intercept.nm", "N=7,RADIUS=2", CAV21, True, True, True, "1",
        slow=True),
    Row("gridstorm-cav21/obstacle.nm", "N=6", CAV21, True, True, True, "1"),
    Row("gridstorm-cav21/obstacle.nm", "N=8", CAV21, True, True, True, "1", slow=True),
    Row("gridstorm-cav21/refuel.nm", "N=6,ENERGY=8", CAV21, True, True, True, "1", slow=True),
    Row("gridstorm-cav21/refuel.nm", "N=7,ENERGY=7", CAV21, True, True, True, "1"),
    Row("gridstorm-cav21/rocks2.nm", "N=4", CAV21, True, TIMEOUT, None, "1", slow=True),
    Row("gridstorm-cav21/rocks2.nm", "N=6", CAV21, True, TIMEOUT, None, "1", slow=True),
    Row("gridstorm-cav21/rocks3.nm", "N=4", CAV21, True, REFUSED, None, "1",
        source="no instance anywhere; N=4 as for rocks2", options=("--disabled-to-sink",)),
)

# We say yes, Storm's analyze_for_initial_states says no (each YES controller is checked).
STORM_MISSES: dict[str, str] = {
    row_id("prism-tests-pomdps/mdp_simple.prism", "", "Pmax=? [ F t=1 ]"):
        "fully observable; the initial state is already a target after Storm's graph "
        "preprocessing, and the observations of the t=2 sinks have no winning support: "
        "analyze_for_initial_states returns False, the winning region it leaves contains "
        "the initial state (see the module docstring)",
}

# Storm's refusals (the start of the message).
STORM_REFUSALS = {
    "gridstorm-cav21/rocks3.nm": "AmbiguousModelException: Observation 33 sometimes provides "
                                 "one action, but in state 461 provides 4 actions",
}

# The CAV'21 artifact's Storm logs (sjunges/shielding-POMDPs, commit 35f886ec, files
# logfiles/iterative/<model>-<constants>-initial.log): every instance "From initial state, one
# can almost-surely reach the target", with the total time of the search in seconds.
CAV21_STORM_LOG: dict[tuple[str, str], float] = {
    ("gridstorm-cav21/avoid.nm", "N=6,RADIUS=3"): 10.428,
    ("gridstorm-cav21/avoid.nm", "N=7,RADIUS=4"): 40.206,
    ("gridstorm-cav21/evade.nm", "N=6,RADIUS=2"): 48.857,
    ("gridstorm-cav21/evade.nm", "N=7,RADIUS=2"): 576.424,
    ("gridstorm-cav21/intercept.nm", "N=7,RADIUS=1"): 11.169,
    ("gridstorm-cav21/intercept.nm", "N=7,RADIUS=2"): 1.583,
    ("gridstorm-cav21/obstacle.nm", "N=6"): 0.174,
    ("gridstorm-cav21/obstacle.nm", "N=8"): 0.620,
    ("gridstorm-cav21/refuel.nm", "N=6,ENERGY=8"): 2.062,
    ("gridstorm-cav21/refuel.nm", "N=7,ENERGY=7"): 1.642,
    ("gridstorm-cav21/rocks2.nm", "N=4"): 17.421,
    ("gridstorm-cav21/rocks2.nm", "N=6"): 225.862,
}


# ---- running both tools ------------------------------------------------------------------------


def our_result(path: Path, row: Row) -> dict[str, Any]:
    """The ``--json`` object of ``almostsure check`` on the row (run in this process)."""
    argv = ["check", str(path), "--prop", row.prop, "--json", "--quiet", *row.options]
    if row.constants:
        argv += ["--const", row.constants]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = cli_main(argv)
    assert status in (0, 1), err.getvalue()
    return json.loads(out.getvalue())


def storm_path(models: Path, row: Row, workdir: Path) -> Path:
    """The file Storm reads: the original, or the copy that works around its refusals."""
    path = models / row.file
    if row.file.endswith("avoid.nm"):
        return _avoid_without_clashes(path, workdir)
    if row.file in _OBSERVABLES_LAST:
        return _observables_first(path, workdir)
    return path


def _storm_work(path: str, constants: str, prop: str, search: bool, conn) -> None:
    """In the forked process: send the MDP value, then the search's answers (or the error)."""
    os.dup2(2, 1)  # Storm's messages must not mix with a caller's stdout
    try:
        # a fresh program for each build: building adds the observables to its expressions
        program = storm_program(Path(path), constants)
        properties = stormpy.parse_properties(prop, program)
        exact = stormpy.build_model[stormpy.Rational](program, properties)
        value = stormpy.model_checking(exact, properties[0], only_initial_states=True,
                                       force_fully_observable=True)
        conn.send({"mdp": str(value.get_value(exact.initial_states[0]))})
        if not search:
            return
        start = time.perf_counter()
        program = storm_program(Path(path), constants)
        properties = stormpy.parse_properties(prop, program)
        model = stormpy.build_model(program, properties)
        conn.send({"storm_states": model.nr_states})
        canonic = stormpy.pomdp.make_canonic(model)
        prepared = stormpy.pomdp.prepare_for_qualitative_search(canonic, properties[0])
        solver = stormpy.pomdp.create_iterative_policy_search(prepared, properties[0])
        found = solver.analyze_for_initial_states(prepared.nr_states)
        query = stormpy.pomdp.WinningRegionQueryInterface(prepared, solver.last_winning_region)
        initial = stormpy.datastructures.BitVector(prepared.nr_states,
                                                   list(prepared.initial_states))
        conn.send({"search": bool(found), "region": bool(query.is_in_winning_region(initial)),
                   "search_s": time.perf_counter() - start})
    except Exception as error:  # noqa: BLE001 - reported to the parent
        conn.send({"error": f"{error}"})
    finally:
        conn.close()


class StormRun:
    """Storm on one instance in a forked process, started now, collected by :meth:`result`."""

    def __init__(self, path: Path, row: Row, search: bool, seconds: float = STORM_SECONDS):
        context = multiprocessing.get_context("fork")
        self._receive, send = context.Pipe(duplex=False)
        prop = row.storm_prop or row.prop
        self._process = context.Process(target=_storm_work,
                                        args=(str(path), row.constants, prop, search, send))
        self._process.start()
        send.close()
        self._deadline = time.monotonic() + seconds
        self._search = search

    def result(self) -> dict[str, Any]:
        """mdp; storm_states, search, region, search_s (search run); error; timeout."""
        found: dict[str, Any] = {}
        while "error" not in found and ("search" not in found if self._search else
                                        "mdp" not in found):
            if not self._receive.poll(max(self._deadline - time.monotonic(), 0)):
                found["timeout"] = True
                break
            try:
                found.update(self._receive.recv())
            except EOFError:
                found.setdefault("error", "the Storm process ended without an answer")
        if self._process.is_alive():
            self._process.kill()
        self._process.join()
        self._receive.close()
        return found


def storm_answers(found: dict[str, Any]) -> tuple[bool | str, bool | None]:
    """(search, region) of a :meth:`StormRun.result`, TIMEOUT/REFUSED when there is none."""
    if "search" in found:
        return found["search"], found["region"]
    return (TIMEOUT if found.get("timeout") else REFUSED), None


# ---- the tests -----------------------------------------------------------------------------


def test_the_table_obeys_the_rules() -> None:
    assert len({row.id for row in ROWS}) == len(ROWS)
    for row in ROWS:
        if row.search is True or row.region:
            assert row.ours, f"{row.id}: Storm says yes, we say no"
        if row.ours and row.search is False:
            assert row.id in STORM_MISSES, f"{row.id}: a case Storm misses, not listed"
        if Fraction(row.mdp) < 1:
            assert not row.ours, f"{row.id}: the MDP value is {row.mdp}, we say yes"
        if row.prism is not None:
            assert row.ours == row.prism[1], f"{row.id}: PRISM's {row.prism[0]}"
        if (row.file, row.constants) in CAV21_STORM_LOG:
            assert row.ours, f"{row.id}: Storm's CAV'21 log says yes"
        assert (row.search in (TIMEOUT, REFUSED)) == (row.region is None)
        assert (row.search == REFUSED) == (row.file in STORM_REFUSALS)
    ids = {row.id: row for row in ROWS}
    for case in STORM_MISSES:
        assert ids[case].ours and ids[case].search is False
    assert {(row.file, row.constants) for row in ROWS if row.prop == CAV21} >= set(
        CAV21_STORM_LOG)


@pytest.mark.parametrize("row", [pytest.param(row, id=row.id, marks=pytest.mark.slow)
                                 if row.slow else pytest.param(row, id=row.id)
                                 for row in ROWS])
def test_verdicts_as_pinned(external_models: Path, tmp_path: Path, row: Row) -> None:
    search = row.search != TIMEOUT  # a search known not to finish within a minute is not run
    path = storm_path(external_models, row, tmp_path)
    if row.slow:  # one after the other: some of Storm's searches take most of their minute
        ours = our_result(external_models / row.file, row)
        found = StormRun(path, row, search, TEST_STORM_SECONDS).result()
    else:
        storm = StormRun(path, row, search, TEST_STORM_SECONDS)
        ours = our_result(external_models / row.file, row)  # meanwhile
        found = storm.result()
    assert ours["verdict"] is row.ours
    assert ours["controller_checked"] is (True if row.ours else None)
    assert found.get("mdp") == row.mdp, found
    if not search:
        return
    if row.search == REFUSED:
        assert found["error"].startswith(STORM_REFUSALS[row.file])
        return
    assert "timeout" not in found, f"Storm's search took more than {TEST_STORM_SECONDS:g} s"
    assert storm_answers(found) == (row.search, row.region), found


def test_storm_refuses_observables_as_labels(external_models: Path) -> None:
    program = storm_program(external_models / "prism-examples-pomdps" / "simple" /
                            "maze.prism", "")
    properties = stormpy.parse_properties('Pmax=? [ F "target" ]', program)
    with pytest.raises(Exception, match="Terminal states refer to illegal label 'target'"):
        stormpy.build_model(program, properties)


TINY = """pomdp
observables s endobservables
module m
  s : [0..2] init 0;
  [a] s=0 -> (s'=1);
  [b] s=0 -> (s'=2);
  [] s>0 -> true;
endmodule
label "goal" = s=1;
"""


def test_storm_search_misses_an_initial_state_won_by_graph_analysis(tmp_path: Path) -> None:
    """Three states, fully observable: ``a`` reaches the goal surely, ``b`` a losing sink."""
    path = tmp_path / "tiny.prism"
    path.write_text(TINY, encoding="utf-8")
    row = Row(str(path), "", 'Pmax=? [ F "goal" ]', True, False, True, "1")
    assert storm_answers(StormRun(path, row, True).result()) == (False, True)
    ours = our_result(path, row)
    assert ours["verdict"] is True and ours["controller_checked"] is True
    # the sink observed as the goal: that observation has a winning support, Storm says yes
    path.write_text(TINY.replace("observables s endobservables", 'observable "start" = s=0;'),
                    encoding="utf-8")
    assert storm_answers(StormRun(path, row, True).result()) == (True, True)
    # without the sink, every observation is winning: Storm says yes
    path.write_text(TINY.replace("(s'=2)", "(s'=1)"), encoding="utf-8")
    assert storm_answers(StormRun(path, row, True).result()) == (True, True)
