"""``--engine symbolic`` on PRISM programs against the explicit engine, through the command line.

With ``--engine symbolic`` a PRISM program is encoded straight to BDDs
(``symbolic/prism_encode.py``), its objective applied on BDDs (``frontend/loading_symbolic.py``,
``symbolic/objective.py``, ``symbolic/automaton.py``) and solved by
``symbolic.solver.solve_pomdp``; the explicit engine (the default) is the reference.  For every
PRISM model and property that the other tests use:

* ``models/prism/``: Maze A/B/C and Hallway 1/2 with the six properties of ``maze.props`` /
  ``hallway.props`` (LTL, liveness a reachability), Space Shuttle (three sizes), Cheese Maze and
  Grid with their ``--parity`` expressions (tests/test_case_studies.py), RockSample with
  ``--parity`` and ``rocksample.props`` (LTL ``F G``), the unknown-start grids with
  ``unknown_grid.props`` (reach-avoid), committed and generated (tests/test_models_scaling.py);
* the third-party PRISM and Storm files with the rows of tests/test_storm_verdicts.py
  (reachability and reach-avoid, read in place), with their options (``--disabled-to-sink``);
* ``--ltl`` formulas (tests/test_determinism.py's, and on the corridor of
  tests/test_cli_formats.py, with ``--ltl-backend spot`` too) and ``--hoa`` (that test's
  automaton),

``almostsure check ... --json`` must give, in every layout that applies, exactly the explicit
engine's ``verdict``, ``method``, ``states``, ``sink``, ``parity_states``, ``reduced_states``,
``supports``, ``max_support``, ``product_states``, ``product_observations``,
``controller_nodes`` and ``explanation`` (of a NO), and ``controller_checked``
true on YES (the controller is checked against the explicit build).  Layouts: *sets* only where
the explicit method is a fast path (reach or buchi) or trivial (all priorities of one
parity); on the general pipeline ``--layout sets`` must refuse the objective with the
solver's message; *hybrid* everywhere; *full* where it finishes in
reasonable time (``OUT_OF_REACH``: not run); *antichain* where the explicit method is a fast
path, with the explicit verdict and sizes of the input (it lists no supports).  The default
layout (no ``--layout``) is pinned on models of each kind (``DEFAULT_LAYOUT``).

Error cases give the explicit engine's message on both engines: an undefined label in
``--prop``, an out-of-range update, properties the tool refuses, and the hostile automata of
tests/bad_inputs (``hoa_*.hoa`` on Space Shuttle).
"""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import pytest

from tests import test_bad_inputs as bad_inputs
from tests import test_case_studies as case_studies
from tests import test_determinism as determinism
from tests import test_models_scaling as scaling
from tests import test_prism_build as build_tests
from almostsure.cli import main
from tests.test_cli_formats import CORRIDOR

try:   # the rows need stormpy only to run Storm; without it they are not collected
    from tests.test_storm_verdicts import ROWS as STORM_ROWS
except pytest.skip.Exception:  # pragma: no cover - stormpy missing
    STORM_ROWS = ()

ROOT = Path(__file__).resolve().parents[1]
PRISM = ROOT / "models" / "prism"
BAD = Path(__file__).resolve().parent / "bad_inputs"
LAYOUTS = ("hybrid", "full", "sets", "antichain")
LISTING = ("hybrid", "full", "sets")
"""The layouts that list belief supports: they give the explicit engine's sizes."""
FAST = ("reach", "buchi")
KEYS = ("verdict", "method", "states", "sink", "parity_states", "reduced_states", "supports",
        "max_support", "product_states", "product_observations", "controller_nodes",
        "controller_checked", "explanation")
REFUSAL = ("almostsure: error: the {} layout solves reachability and Buchi objectives "
           "(the (state, support) product); this objective needs recurrence guesses: use "
           "--layout hybrid or full\n")
ANTICHAIN_KEYS = ("verdict", "method", "states", "sink", "parity_states", "reduced_states",
                  "controller_checked", "explanation")
"""What the antichain layout must give as the explicit engine does (it lists no supports;
``controller_checked`` covers its certificate and, on models of at most
symbolic.solver.LISTED_STATES states, its listed controller)."""


class Case(NamedTuple):
    """One model with its objective: ``where`` says how ``file`` is found ("models": under
    ``models/prism``, "external": under the external-models folder, "generated": made by
    ``models/generators/unknown_grid.py`` with the arguments in ``file``, "corridor": the
    corridor of tests/test_cli_formats.py)."""

    id: str
    where: str
    file: str
    options: tuple[str, ...]
    slow: bool = False   # every layout of the case is slow (measured: see the timings below)


def _props(props: str, name: str) -> tuple[str, ...]:
    return ("--props", str(PRISM / props), "--property", name)


def _const(constants: dict[str, str] | str) -> tuple[str, ...]:
    if isinstance(constants, dict):
        constants = ",".join(f"{k}={v}" for k, v in constants.items())
    return ("--const", constants) if constants else ()


GF_EXIT = ('HOA: v1\nStates: 1\nStart: 0\nAP: 1 "exit"\nacc-name: Buchi\n'
           'Acceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0] 0 {0}\n[!0] 0\n--END--\n')
"""The automaton of tests/test_cli_formats.py's ``test_hoa_objective`` (G F "exit")."""

CORRIDOR_OBJECTIVES = {
    "reach": ("--prop", 'Pmax=? [ F "exit" ]'),
    "safety": ("--prop", 'P>=1 [ G !"wall" ]'),
    "ltl-reach-then-walls": ("--ltl", '(F "exit") & (G F "wall")'),
    "ltl-avoid-walls": ("--ltl", '(G !"wall") & (F "exit")'),
    "ltl-prop": ("--prop", 'P>=1 [ (F "exit") & (G F "wall") ]'),
    "ltl-fg": ("--ltl", 'F G ("wall" | x=2)'),
    "ltl-spot": ("--ltl", '(F "exit") & (G F "wall")', "--ltl-backend", "spot"),
    "parity": ("--parity", '((side=0 & x=0) | (side=1 & x=N)) ? 2 : 3'),
    "hoa": ("--hoa", "{hoa}"),
}


def _cases() -> list[Case]:
    cases = []
    for name, (props, _) in case_studies.MODELS.items():
        for objective in (*case_studies.OBJECTIVES, "sequencing_weak"):
            cases.append(Case(f"{name}-{objective}", "models", f"{name}.prism",
                              _props(props, objective)))
    for name, (prism, constants, parity, *_) in case_studies.DIRECT.items():
        cases.append(Case(name, "models", prism, (*_const(constants), "--parity", parity)))
    for name, (prism, *_) in case_studies.SHUTTLES.items():
        cases.append(Case(name, "models", prism, ("--parity", case_studies.SHUTTLE_PARITY)))
    cases.append(Case("shuttle-ltl", "models", "shuttle.prism",
                      tuple(determinism.CASES["prism_ltl_formula"][1:])))
    for n, k, c in scaling.ROCKSAMPLE:
        cases.append(Case(f"RS{n}_{k}_{c}", "models", f"rocksample{n}_{k}_{c}.prism",
                          ("--parity", scaling.ROCK_PARITY)))
    for n, k, c in ((4, 2, 3), (4, 2, 4)):
        cases.append(Case(f"RS{n}_{k}_{c}-props", "models", f"rocksample{n}_{k}_{c}.prism",
                          ("--props", str(PRISM / "rocksample.props"))))
    for file in scaling.COMMITTED:
        if file.startswith("unknown_grid"):
            cases.append(Case(file.removesuffix(".prism"), "models", file,
                              ("--props", scaling.GRID_PROPS)))
    for args in scaling.GRID:
        cases.append(Case("unknown_grid " + " ".join(args), "generated", " ".join(args),
                          ("--props", scaling.GRID_PROPS)))
    for name, options in CORRIDOR_OBJECTIVES.items():
        cases.append(Case(f"corridor-{name}", "corridor", "", ("--const", "N=3", *options)))
    for row in STORM_ROWS:
        cases.append(Case(row.id, "external", row.file,
                          ("--prop", row.prop, *_const(row.constants), *row.options), row.slow))
    return cases


CASES = {case.id: case for case in _cases()}


def case_argv(case: Case, external: Path | None, workdir: Path) -> list[str]:
    """The file and options of ``case`` for ``almostsure check`` (files made in ``workdir``)."""
    if case.where == "models":
        path = PRISM / case.file
    elif case.where == "external":
        assert external is not None
        path = external / case.file
    elif case.where == "generated":
        path = workdir / "grid.prism"
        if not path.exists():
            text = subprocess.run([sys.executable, str(scaling.GENERATORS / "unknown_grid.py"),
                                   *case.file.split()], capture_output=True, text=True,
                                  check=True).stdout
            path.write_text(text, encoding="utf-8")
    else:
        path = workdir / "corridor.prism"
        path.write_text(CORRIDOR, encoding="utf-8")
        (workdir / "gf_exit.hoa").write_text(GF_EXIT, encoding="utf-8")
    options = [o.replace("{hoa}", str(workdir / "gf_exit.hoa")) for o in case.options]
    return [str(path), *options]


def run_check(argv: list[str]) -> tuple[int, dict | None, str]:
    """``almostsure check ARGV --json --quiet`` in this process: status, result, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["check", *argv, "--json", "--quiet"])
    return status, (json.loads(out.getvalue()) if out.getvalue() else None), err.getvalue()


# ---- which layouts run, and which are slow ----------------------------------------------------

# Measured wall times (s) of one ``almostsure check`` on the shared 2-core machine (load 2 to
# 3), symbolic engine, check included.  Cases whose every layout is quick (under about a
# second) are not listed.
SLOW: dict[str, tuple[str, ...]] = {
    **{f"{maze}-{objective}": LAYOUTS for maze in ("mazeA", "mazeB")
       for objective in (*case_studies.OBJECTIVES, "sequencing_weak")},
    **{f"hallway-{objective}": LAYOUTS for objective in ("coverage", "recurrence",
                                                         "recurrence_avoid",
                                                         "sequencing_weak")},
    "hallway2-sequencing_weak": LAYOUTS,
    **{f"mazeC-{objective}": ("full",) for objective in ("sequencing", "recurrence_avoid",
                                                         "sequencing_weak")},
    **{f"hallway2-{objective}": ("full",) for objective in ("coverage", "recurrence_avoid")},
    **{f"grid{n}": ("full",) for n in (4, 5, 6)},
    "RS4_3_3": LAYOUTS,
    "RS4_3_4": LAYOUTS,
    "unknown_grid 8": LAYOUTS,
    "unknown_grid 5 --obstacles 2,1": LAYOUTS,
    **{row.id: LAYOUTS for row in STORM_ROWS if row.file.startswith(
        ("prism-examples-pomdps/network/network3_priorities", "gridstorm-cav21/"))},
}
"""case id -> the layouts of the case that are marked slow (measured: 1.4 to 40 s a run).
Sets and hybrid: Maze A/B 2 to 17 s, crypt6 15 and 32 s, the 5x5 grid with an obstacle 9
and 12 s, obstacle.nm N=6 9 and 40 s; full: Grid 4x4 to 6x6 1.5 to 19 s, Maze C and Hallway
2 2 to 12 s."""

OUT_OF_REACH: dict[str, tuple[str, ...]] = {
    **{f"{maze}-{objective}": ("full",) for maze in ("mazeA", "mazeB")
       for objective in ("sequencing", "coverage", "recurrence", "recurrence_avoid",
                         "sequencing_weak")},
    "mazeC-coverage": ("full",),
    **{f"grid{n}": ("full",) for n in (7, 8)},
    **{f"RS4_{k}_{c}": ("full",) for k in (2, 3) for c in (3, 4)},
    "RS4_2_3-props": ("full",),
    "RS4_2_4-props": ("full",),
    **{row.id: LAYOUTS for row in STORM_ROWS if row.file == "gridstorm-cav21/avoid.nm"
       and row.constants == "N=6,RADIUS=3"},
    **{row.id: ("full",) for row in STORM_ROWS if row.file == "gridstorm-cav21/rocks3.nm"},
    **{f"{maze}-sequencing": ("antichain",) for maze in ("mazeA", "mazeB", "mazeC", "hallway",
                                                         "hallway2")},
    **{row.id: ("antichain",) for row in STORM_ROWS if row.file.startswith(
        ("gridstorm-cav21/avoid", "gridstorm-cav21/evade", "gridstorm-cav21/intercept",
         "gridstorm-cav21/refuel"))},
}
"""case id -> layouts not run: they did not finish within 20 s (the full layout of Maze A
and B beyond liveness, Maze C coverage, Grid 7x7 and 8x8, RockSample, rocks3.nm;
symbolic/README.md: the full layout grows with the largest observation class), or 60 s
(avoid.nm N=6: sets and hybrid stopped in the supports phase, 10226 states); the antichain
layout on the "sequencing and avoiding" rows (over 60 s: the blocks multiply in the one large
class of the product and ObsCover's refinement over them explodes; the default layout gives
up on it after its budget, ``antichain_given_up``) and on the gridstorm models with thousands
of small observation classes (avoid, evade, intercept; refuel: tens of classes of 8 states),
where the meets and blocks multiply (over 60 s; the explicit engine takes 1 to 30 s).  The other
gridstorm-cav21 rows that are slow for Storm were not measured here."""

def _params() -> list:
    params = []
    for case in CASES.values():
        for layout in LAYOUTS:
            if layout in OUT_OF_REACH.get(case.id, ()):
                continue
            slow = case.slow or layout in SLOW.get(case.id, ())
            params.append(pytest.param(case.id, layout, id=f"{case.id}-{layout}",
                                       marks=[pytest.mark.slow] if slow else []))
    return params


_EXPLICIT: dict[str, dict] = {}
"""The explicit engine's result of each case, computed once per session."""


def _explicit(case: Case, argv: list[str]) -> dict:
    if case.id not in _EXPLICIT:
        status, result, err = run_check([*argv, "--engine", "explicit"])
        assert status == (0 if result and result["verdict"] else 1), err
        assert result["controller_checked"] is (True if result["verdict"] else None)
        _EXPLICIT[case.id] = result
    return _EXPLICIT[case.id]


INFO = ("model", "objective", "choices", "observations", "model_states",
        "automaton_states", "automaton_priorities")
"""Keys the loader adds; they must agree as well (absent keys on both sides)."""


@pytest.mark.parametrize(("case_id", "layout"), _params())
def test_symbolic_engine_gives_the_explicit_result(case_id: str, layout: str, tmp_path: Path,
                                                  request: pytest.FixtureRequest) -> None:
    case = CASES[case_id]
    external = request.getfixturevalue("external_models") if case.where == "external" else None
    argv = case_argv(case, external, tmp_path)
    expected = _explicit(case, argv)
    if not expected["verdict"] and not case.slow:   # its explanation is replayed there
        from tests.test_explanations import NO_CASES
        assert case_id in NO_CASES
    fast = expected["method"] in FAST
    symbolic = [*argv, "--engine", "symbolic"]
    if layout in ("sets", "antichain") and expected["method"] == "general":
        assert run_check([*symbolic, "--layout", layout]) == (2, None, REFUSAL.format(layout))
        return
    status, result, err = run_check([*symbolic, "--layout", layout])
    assert status == (0 if expected["verdict"] else 1), err
    assert (result["file"], result["engine"], result["layout"]) == (argv[0], "symbolic", layout)
    keys = KEYS if layout in LISTING else ANTICHAIN_KEYS
    assert {key: result[key] for key in keys} == {key: expected[key] for key in keys}
    if layout == "antichain" and expected["method"] in FAST:
        assert result["supports"] is None
        assert result["antichain"]["outer_rounds"] >= 1
    assert {key: result.get(key) for key in INFO} == {key: expected.get(key) for key in INFO}


DEFAULT_LAYOUT = {
    "unknown_grid 8": "antichain",       # large classes, 2,637 reachable supports
    "unknown_grid4": "sets",             # large classes, 109 reachable supports
    "mazeA-liveness": "antichain",       # large classes (14 states each), 2,265 supports
    "mazeA-recurrence_avoid": "hybrid",  # a coBuchi objective
    "RS4_2_3": "hybrid",                 # a parity objective: recurrence guesses
}
"""case id -> the layout ``symbolic.solver.choose_layout`` must pick for it."""


@pytest.mark.parametrize("case_id", DEFAULT_LAYOUT)
def test_default_layout(case_id: str, tmp_path: Path) -> None:
    argv = case_argv(CASES[case_id], None, tmp_path)
    status, result, err = run_check([*argv, "--engine", "symbolic", "--no-check"])
    assert status in (0, 1), err
    assert result["layout"] == DEFAULT_LAYOUT[case_id]


def test_the_pinned_lists_name_cases() -> None:
    assert set(SLOW) | set(OUT_OF_REACH) <= set(CASES)
    assert all(set(layouts) <= set(LAYOUTS) for layouts in OUT_OF_REACH.values())
    assert all(set(layouts) <= set(LAYOUTS) for layouts in SLOW.values())


# ---- errors: the same message on both engines ------------------------------------------------


def _both_engines(argv: list[str]) -> tuple[tuple[int, dict | None, str], ...]:
    """(status, result, stderr) of the explicit and of the symbolic engine."""
    return run_check(argv), run_check([*argv, "--engine", "symbolic"])


PRISM_ERRORS = build_tests.test_error_message.pytestmark[0].args[1]
"""(old, new, constants, message) of tests/test_prism_build.py: ``BASE`` edited."""


@pytest.mark.parametrize(("old", "new", "constants", "expected"), PRISM_ERRORS)
def test_program_error(old: str, new: str, constants: str, expected: str,
                       tmp_path: Path) -> None:
    path = tmp_path / "m.prism"
    path.write_text(build_tests.BASE.replace(old, new), encoding="utf-8")
    explicit, symbolic = _both_engines([str(path), "--const", constants,
                                        "--prop", 'Pmax=? [ F "goal" ]'])
    assert explicit == symbolic == (2, None, f"almostsure: error: {path}:{expected}\n")


HOSTILE_SUFFIXES = (".prism", ".props", ".hoa", ".ltl")
HOSTILE = sorted(name for name, case in bad_inputs.CASES.items()
                 if Path(name).suffix in HOSTILE_SUFFIXES and case.status == 2)
"""The corpus files of tests/bad_inputs that are PRISM programs or objectives of Space
Shuttle; the ``--max-states`` stops (status 3) are left out: that option bounds the explicit
build, and a counter to 10^9 is no faster on BDDs."""
HOSTILE_GENERATED = sorted(name for name, case in bad_inputs.GENERATED.items()
                           if Path(name).suffix in HOSTILE_SUFFIXES and case.status == 2)


TOO_DEEP = "the model's expressions are nested too deeply for the {} builder\n"


def _hostile(path: Path, case, out: Path) -> None:
    argv = bad_inputs.arguments(path, out)[1:] + list(case.extra)
    at = argv.index("--shield")       # the symbolic engine has no shield
    del argv[at:at + 2]
    explicit, symbolic = _both_engines(argv)
    assert explicit == (case.status, None, case.stderr(path))
    assert list(out.iterdir()) == []
    message = explicit[2]
    if message.endswith(TOO_DEEP.format("explicit")):   # the message names the builder
        message = message.replace(TOO_DEEP.format("explicit"), TOO_DEEP.format("symbolic"))
    assert symbolic == (case.status, None, message)


@pytest.mark.parametrize("name", HOSTILE)
def test_hostile_input(name: str, tmp_path: Path) -> None:
    _hostile(BAD / name, bad_inputs.CASES[name], tmp_path)


@pytest.mark.parametrize("name", HOSTILE_GENERATED)
def test_hostile_generated_input(name: str, tmp_path: Path) -> None:
    path = tmp_path / "in" / name
    path.parent.mkdir()
    path.write_text(bad_inputs.GENERATED_TEXT[name], encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    _hostile(path, bad_inputs.GENERATED[name], out)


SHUTTLE = str(PRISM / "shuttle.prism")
PROPERTY_ONLY = "almostsure decides whether some controller wins"
REFUSED_OBJECTIVES = {
    "undefined label": (("--prop", 'Pmax=? [ F "nowhere" ]'),
                        '<--prop>:1:12: unknown label "nowhere" (labels: "init", "delivery", '
                        '"bump", "deadlock")'),
    "Pmin": (("--prop", 'Pmin=? [ F "delivery" ]'),
             f"<--prop>:1:1: Pmin asks about every controller; {PROPERTY_ONLY} almost surely"),
    "filter": (("--prop", 'filter(state, Pmax=? [ F "delivery" ])'),
               "<--prop>:1:1: filter(...) properties are not supported; almostsure answers for "
               "the initial state (give the P operator alone)"),
    "reward": (("--prop", 'R=? [ F "delivery" ]'),
               '<--prop>:1:1: R=? needs min or max in a POMDP (as in PRISM and Storm); Rmin=? '
               '[F "delivery"] is read as Pmax>=1 [F "delivery"]'),
    "bound": (("--prop", 'P>=0.5 [ F "delivery" ]'),
              f"<--prop>:1:1: the probability bound >=0.5 is not supported; {PROPERTY_ONLY} "
              "with probability 1 (use Pmax=? or P>=1)"),
    "two objectives": (("--prop", 'Pmax=? [ F "delivery" ]', "--ltl", 'F "bump"'),
                       f"{SHUTTLE}: give one objective: --prop or --ltl, not several"),
    "no objective": ((), f"{SHUTTLE}: a PRISM model needs a property: --prop 'Pmax=? [F "
                         "\"goal\"]' or --props FILE.props [--property NAME_OR_INDEX]"),
    "parity not an int": (("--parity", '"bump"'), '--parity:1:1: a priority must be an integer '
                                                  'expression, but "bump" is bool'),
    "parity a double": (("--parity", "s / 2"), "--parity:1:1: a priority must be an integer "
                                               "expression, but (s / 2) is double"),
    # one state with a negative priority: the engines would name different ones otherwise
    "negative priority": (("--parity", "s=10 ? -7 : 2"), "--parity:1:1: priority -7 of state "
                                                         "s=10 is negative; priorities are "
                                                         "natural numbers"),
    "parity unknown name": (("--parity", "x"), "--parity:1:1: unknown name x (variables and "
                            "constants: s, DOCKED_LRV, AT_MRV_FACING, SPACE_TO_MRV, AT_LRV_BACK, "
                            "AT_MRV_BACK, SPACE_TO_LRV, AT_LRV_FACING, DOCKED_MRV, DELIVERED, "
                            "BUMP_LRV, BUMP_MRV)"),
    "temporal parity": (("--parity", 'F "bump"'), '--parity: expected an expression over the '
                        'model\'s variables, found the temporal formula (F "bump")'),
    "hoa unknown ap": (("--hoa", "{door}"), "{door}: atomic proposition 'door' of the automaton "
                       "is not a label of the model (labels: bump, deadlock, delivery, init)"),
    "target": (("--target", "s1"), f"{SHUTTLE}: --target applies only to Cassandra models"),
}

@pytest.mark.parametrize("name", list(REFUSED_OBJECTIVES))
def test_refused_objective(name: str, tmp_path: Path) -> None:
    options, message = REFUSED_OBJECTIVES[name]
    door = tmp_path / "door.hoa"
    door.write_text(GF_EXIT.replace('"exit"', '"door"'), encoding="utf-8")
    argv = [SHUTTLE, *(o.replace("{door}", str(door)) for o in options)]
    explicit, symbolic = _both_engines(argv)
    assert explicit == (2, None, f"almostsure: error: {message.replace('{door}', str(door))}\n")
    assert symbolic == explicit


# ---- the model's formulas in properties --------------------------------------------------------

MAZE_C = str(PRISM / "mazeC.prism")
WITH_FORMULAS = {  # PRISM and Storm let a property use the model's formula names
    "prop": (("--prop", "Pmax=? [ F inD ]"), ("--prop", 'Pmax=? [ F "inD" ]')),
    "reach-avoid": (("--prop", "Pmax=? [ !inC U inD ]"), ("--prop", 'Pmax=? [ !"inC" U "inD" ]')),
    "ltl": (("--ltl", "(G F inA) & (G F inC)"), ("--ltl", '(G F "inA") & (G F "inC")')),
    "parity": (("--parity", "inD ? 2 : (inC ? 1 : 3)"), ("--parity", '"inD" ? 2 : ("inC" ? 1 : 3)')),
}
TIMES = ("time_s", "times_s", "peak_rss_mb", "objective", "why")
"""Keys that may differ: times, and the objective in the user's words (``why``)."""


@pytest.mark.parametrize("name", list(WITH_FORMULAS))
def test_model_formulas_in_properties(name: str) -> None:
    """A formula name in a property means its definition: the same result as with the
    labels (or expression) it stands for, with both engines."""
    with_formulas, with_labels = WITH_FORMULAS[name]
    for engine in ("explicit", "symbolic"):
        results = [run_check([MAZE_C, *options, "--engine", engine])
                   for options in (with_formulas, with_labels)]
        (status, result, err), (status2, result2, _) = results
        assert (status, err) == (0, "")
        assert result["controller_checked"] is True
        assert {k: v for k, v in result.items() if k not in TIMES} == \
            {k: v for k, v in result2.items() if k not in TIMES}


def test_model_formula_of_the_wrong_type(tmp_path: Path) -> None:
    """An integer formula used as a state formula is reported where the property uses it."""
    path = tmp_path / "m.prism"
    path.write_text("pomdp\nobservables x endobservables\nformula next = x + 1;\n"
                    "module m\n  x : [0..2] init 0;\n  [a] x<2 -> (x'=next);\n"
                    "  [a] x=2 -> true;\nendmodule\n", encoding="utf-8")
    explicit, symbolic = _both_engines([str(path), "--prop", "Pmax=? [ F next ]"])
    assert explicit == (2, None, "almostsure: error: <--prop>:1:12: a state formula must be "
                                 "Boolean, but (x + 1) is int\n")
    assert symbolic == explicit


@pytest.mark.parametrize("engine", ["explicit", "symbolic"])
def test_storm_dialect_warnings_printed_once(tmp_path: Path, capsys, engine: str) -> None:
    """Each warning once per run: the symbolic engine's check builds the model again, and two
    properties are two checks."""
    text, constants, warnings = build_tests.STORM_DIALECT["drone"]
    path = tmp_path / "drone.prism"
    path.write_text(text, encoding="utf-8")
    status = main(["check", str(path), "--const", constants, "--engine", engine, "--quiet",
                   "--prop", 'Pmax=? [ F "goal" ]', "--prop", 'Pmax=? [ G !"goal" ]'])
    captured = capsys.readouterr()
    assert captured.err.splitlines() == [f"almostsure: warning: {path}:{w}" for w in warnings]
    table = captured.out.splitlines()
    assert [line.split("]")[1].split()[0] for line in table[1:]] == ["YES", "NO"]
    assert status == 1
