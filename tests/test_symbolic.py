"""The BDD engine (symbolic/) against the explicit reference engine (ALGORITHM.md 7.4).

Both layouts of ALGORITHM.md 6.6 ("hybrid" and "full") must give the explicit engine's
verdicts, sizes and controller node counts everywhere, and every YES controller must pass
the independent checker on the original parity POMDP: on the hand-checked examples, on the
paper's PPS files (Table 1) and on random POMDPs.  The stages are checked one by one too.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

from tests.examples import EXAMPLES
from almostsure.explicit import cobuchi as explicit_cobuchi
from almostsure.explicit import fixpoints as explicit_fixpoints
from almostsure.explicit import product as explicit_product
from almostsure.explicit.check import check_controller
from almostsure.frontend.priorities import normalise
from almostsure.frontend.methods import NotApplicable as ExplicitNotApplicable
from almostsure.explicit.solver import fast_path as explicit_fast_path
from almostsure.explicit.solver import solve
from almostsure.frontend.ir import ExplicitPomdp
from almostsure.frontend.pps import read_pps
from almostsure.symbolic import backend, bits, ops
from almostsure.symbolic.belief import guess_product, support_product
from almostsure.symbolic.cobuchi import CoBuchiPomdp, cobuchi_as_is, normalised, parity_to_cobuchi
from almostsure.symbolic.compile import compile_explicit
from almostsure.symbolic.encoding import Encoding
from almostsure.symbolic.fixpoints import almost_sure_reach, safe_region
from almostsure.frontend.methods import NotApplicable
from almostsure.symbolic.solver import solve_symbolic
from almostsure.symbolic.layouts import GUESS_LAYOUTS
from almostsure.symbolic.supports import LAYOUTS, layout, reachable_states
from tests.test_random import pomdps
from tests.test_table1 import ROWS, VERDICTS

SIZES = ("states", "reduced_states", "supports", "max_support", "product_states",
         "controller_nodes")
BACKENDS = ["cudd", "autoref"]
PPS = "pps-icra15"


def agree(g: ExplicitPomdp, layout_name: str, method: str) -> None:
    """Same verdict, method and sizes as the explicit engine; YES controllers pass the check.
    The sets layout refuses the general pipeline (it has no guess product)."""
    explicit = solve(g, method=method)
    if layout_name not in GUESS_LAYOUTS and explicit.method == "general":
        with pytest.raises(NotApplicable, match="the sets layout solves reachability and Buchi"):
            solve_symbolic(g, layout=layout_name, method=method)
        return
    symbolic = solve_symbolic(g, layout=layout_name, method=method)
    assert symbolic.verdict is explicit.verdict
    assert symbolic.method == explicit.method
    for key in SIZES:
        assert symbolic.stats.get(key) == explicit.stats.get(key), key
    if symbolic.verdict:
        result = check_controller(g, symbolic.controller)
        assert result.ok, result.explain()
    else:
        assert symbolic.controller is None


def methods_for(g: ExplicitPomdp) -> list[str]:
    kind = explicit_fast_path(g, normalise(g.priority))
    return ["general", "auto"] + {"reach": ["reach", "buchi"], "buchi": ["buchi"], None: []}[kind]


# --- whole pipeline ---------------------------------------------------------------------------

@pytest.mark.parametrize("layout_name", GUESS_LAYOUTS)
@pytest.mark.parametrize("name", list(EXAMPLES))
def test_example_verdict_and_controller(name: str, layout_name: str) -> None:
    example = EXAMPLES[name]
    solution = solve_symbolic(example.pomdp, layout=layout_name, method="general")
    assert solution.verdict is example.verdict
    assert solution.verdict is solve(example.pomdp, method="general").verdict
    assert solution.stats["reduced_states"] == example.reduced_states
    if example.verdict:
        result = check_controller(example.pomdp, solution.controller)
        assert result.ok, result.explain()


@pytest.mark.parametrize("layout_name", LAYOUTS)
@pytest.mark.parametrize("name", list(EXAMPLES))
def test_sizes_equal_the_explicit_engines(name: str, layout_name: str) -> None:
    """supports, max_support, product_states (and controller nodes) are defined alike in both
    engines: supports of H (of G on a fast path), states (q, Y, R) of G-hat reachable from
    iota (states (s, Y) on a fast path), nodes reachable under Allow(., Z*)."""
    g = EXAMPLES[name].pomdp
    for method in methods_for(g):
        agree(g, layout_name, method)


# Measured wall times (s) of solve_symbolic on the Table 1 rows, on a shared 2-core machine.
# hybrid: every row within 12 s, the Maze A and Maze B rows above 2 s.
# full: under 2 s for the rows below; 4-100 s for the others, except those in FULL_OUT_OF_REACH.
SLOW_HYBRID = ("Maze1/", "Maze2/")
FAST_FULL = ("Space_shuttle/", "Cheese maze", "4x4_grid/", "Hallway/hallwayAut1.txt",
             "Hallway/hallwayAut4.txt", "Hallway2/hallway2Aut1.txt", "Maze3/maze3Aut1.txt",
             "Maze3/maze3Aut5.txt")
FULL_OUT_OF_REACH = ("RockSample/RS4_2_4.txt", "RockSample/RS4_3_3.txt", "RockSample/RS4_3_4.txt",
                     "Maze1/maze1Aut2.txt", "Maze1/maze1Aut3.txt", "Maze1/maze1Aut4.txt",
                     "Maze1/maze1Aut5.txt", "Maze2/maze2Aut2.txt", "Maze2/maze2Aut3.txt",
                     "Maze2/maze2Aut5.txt")


def _table1_params() -> list:
    """Every Table 1 row with both layouts; rows slower than a few seconds are marked slow.

    The full layout keeps K bits per support, K the largest observation class (up to 3185
    positions here), and its relations grow with the spread of successor positions; on the
    rows of FULL_OUT_OF_REACH it did not finish within 120 s, so only the hybrid layout runs
    them.
    """
    params = []
    for row in ROWS:
        file = row["file"]
        for name in GUESS_LAYOUTS:
            slow = (file.startswith(SLOW_HYBRID) if name == "hybrid"
                    else not file.startswith(FAST_FULL))
            if name == "full" and file.startswith(FULL_OUT_OF_REACH):
                continue
            params.append(pytest.param(row, name, id=f"{row['case_study']}-{row['row']}-{name}",
                                       marks=[pytest.mark.slow] if slow else []))
    return params


@pytest.mark.parametrize("row, layout_name", _table1_params())
def test_table1_row(row: dict[str, str], layout_name: str, external_models: Path) -> None:
    g = read_pps(external_models / PPS / row["file"])
    solution = solve_symbolic(g, layout=layout_name, method="general")
    assert solution.stats["states"] == int(row["states"])
    assert solution.stats["reduced_states"] == int(row["reduced_states"])
    assert solution.verdict is VERDICTS[row["file"]]
    explicit = solve(g, method="general")
    for key in SIZES:
        assert solution.stats.get(key) == explicit.stats.get(key), key
    if solution.verdict:
        result = check_controller(g, solution.controller)
        assert result.ok, result.explain()


SETS_SLOW = ("Maze1/", "Maze2/")
"""Rows where the sets layout takes 3 to 25 s: flat supports over a binary state index."""


@pytest.mark.parametrize("row", [pytest.param(
    row, id=f"{row['case_study']}-{row['row']}-sets",
    marks=[pytest.mark.slow] if row["file"].startswith(SETS_SLOW) else []) for row in ROWS])
def test_table1_row_with_the_sets_layout(row: dict[str, str], external_models: Path) -> None:
    """The rows with a fast path (reachability or Buchi); the others are refused."""
    agree(read_pps(external_models / PPS / row["file"]), "sets", "auto")


@settings(max_examples=100, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(pomdps())
def test_random_pomdps_agree_with_the_explicit_engine(g: ExplicitPomdp) -> None:
    for layout_name in LAYOUTS:
        for method in ("general", "auto"):
            agree(g, layout_name, method)


@pytest.mark.parametrize("name", ["E3b", "E6", "E7", "E10", "E12"])
def test_autoref_backend_gives_the_same_answers(name: str) -> None:
    g = EXAMPLES[name].pomdp
    for layout_name in GUESS_LAYOUTS:
        cudd = solve_symbolic(g, layout=layout_name, method="general", bdd="cudd")
        autoref = solve_symbolic(g, layout=layout_name, method="general", bdd="autoref")
        assert (cudd.stats["bdd_backend"], autoref.stats["bdd_backend"]) == ("cudd", "autoref")
        assert autoref.verdict is cudd.verdict
        for key in SIZES:
            assert autoref.stats.get(key) == cudd.stats.get(key), key


def test_refusals_match_the_explicit_engine() -> None:
    for name, method in [("E5", "reach"), ("E9", "reach"), ("E7", "buchi")]:
        g = EXAMPLES[name].pomdp
        with pytest.raises(ExplicitNotApplicable) as explicit:
            solve(g, method=method)
        with pytest.raises(NotApplicable) as symbolic:
            solve_symbolic(g, method=method)
        assert str(symbolic.value) == str(explicit.value)
    with pytest.raises(ValueError, match="unknown layout 'mixed'"):
        solve_symbolic(EXAMPLES["E5"].pomdp, layout="mixed")
    with pytest.raises(ValueError, match="unknown method 'fast'"):
        solve_symbolic(EXAMPLES["E5"].pomdp, method="fast")


def test_statistics_are_reported() -> None:
    solution = solve_symbolic(EXAMPLES["E7"].pomdp, method="general")
    assert solution.stats["bdd_backend"] == "cudd"
    assert solution.stats["bdd_peak_nodes"] > 0
    assert solution.stats["iterations"]["reach_rounds"] >= 1
    assert set(solution.times) == {"compile", "reduce", "supports", "product", "fixpoints",
                                   "controller"}


# --- stages -----------------------------------------------------------------------------------

@pytest.fixture(params=BACKENDS)
def enc(request: pytest.FixtureRequest) -> Encoding:
    return Encoding(backend.new_bdd(request.param))


def _values(enc: Encoding, u, name: str) -> set[int]:
    return {v for (v,) in enc.rows(u, [name])}


def test_integer_builders_agree_with_enumeration(enc: Encoding) -> None:
    enc.declare([("x", 5, False)])
    bdd, names = enc.bdd, enc.bits("x")
    for values in [set(), {0}, {31}, {3, 4, 5, 17, 30}, set(range(0, 32, 3))]:
        assert _values(enc, bits.from_values(bdd, names, values), "x") == values
    assert _values(enc, bits.less_than(bdd, names, 11), "x") == set(range(11))
    chosen = bits.table(bdd, names, [bdd.true if v % 4 == 1 else bdd.false for v in range(20)])
    assert _values(enc, chosen, "x") == {v for v in range(20) if v % 4 == 1}
    assert _values(enc, bits.at_least(bdd, names, 3), "x") == {
        v for v in range(32) if v.bit_count() >= 3}
    assert _values(enc, enc.eq("x", 22), "x") == {22}


def test_shims_agree_on_both_backends(enc: Encoding) -> None:
    enc.declare([("x", 3, True)])
    bdd = enc.bdd
    u = bits.from_values(bdd, enc.concat(["x"]) + enc.bits("x", primed=True),
                         [(v << 3) | ((v + 1) % 8) for v in range(8)])       # x' = x + 1
    start = bits.from_values(bdd, enc.bits("x"), [2, 5])
    post = ops.rename(backend.and_exists(u, start, enc.vars(["x"])), enc.unpriming(["x"]))
    assert _values(enc, post, "x") == {3, 6}
    target = bits.from_values(bdd, enc.bits("x", primed=True), [0, 1, 2, 3])
    always = backend.or_forall(~u, target, enc.vars(["x"], primed=True))   # all successors in
    assert _values(enc, always, "x") == {7, 0, 1, 2}
    assert backend.stats(bdd)["backend"] == backend.backend_name(bdd)


def test_cubes_cover_the_function_once(enc: Encoding) -> None:
    enc.declare([("x", 4, False)])
    u = bits.from_values(enc.bdd, enc.bits("x"), [1, 2, 3, 8, 9, 15])
    found = [v for cube in backend.cubes(u) for v in enc.decode(cube, "x")]
    assert sorted(found) == [1, 2, 3, 8, 9, 15]


def test_groups_are_interleaved_with_their_primes(enc: Encoding) -> None:
    enc.declare([("a", 2, False)])
    enc.declare([("y", 2, True), ("r", 2, True), ("rho", 2, False)])
    levels = enc.bdd.var_levels
    order = sorted(levels, key=levels.get)
    assert order == ["a_0", "a_1", "y_0", "y_0'", "r_0", "r_0'", "rho_0",
                     "y_1", "y_1'", "r_1", "r_1'", "rho_1"]
    with pytest.raises(ValueError, match="group y is already declared"):
        enc.declare([("y", 1, True)])


@pytest.mark.parametrize("name", ["E1", "E6", "E7"])
def test_compiled_transitions_are_the_models(name: str) -> None:
    g = EXAMPLES[name].pomdp
    m = compile_explicit(g)
    rows = set(m.enc.rows(m.trans, ["s", "a", ("s", True)]))
    assert rows == {(s, a, t) for s in range(g.num_states) for a in range(len(g.actions))
                    for t in g.successors[s][a]}
    for z in range(len(g.observations)):
        assert _values(m.enc, m.observation[z], "s") == {
            s for s in range(g.num_states) if g.observation[s] == z}


def _symbolic_h(g: ExplicitPomdp) -> CoBuchiPomdp:
    m = normalised(compile_explicit(g))
    return cobuchi_as_is(m) if set(m.priority) <= {1, 2} else parity_to_cobuchi(m)


def _explicit_h(g: ExplicitPomdp) -> explicit_cobuchi.CoBuchiPomdp:
    priorities = normalise(g.priority)
    return (explicit_cobuchi.cobuchi_as_is(g, priorities) if set(priorities) <= {1, 2}
            else explicit_cobuchi.parity_to_cobuchi(g, priorities))


@pytest.mark.parametrize("name", ["E5", "E7", "E8", "E10", "E11b"])
def test_reduction_matches_the_explicit_one(name: str) -> None:
    """Reachable states of H, their successors and Good, compared by name."""
    g = EXAMPLES[name].pomdp
    h, expected = _symbolic_h(g), _explicit_h(g)
    enc, base = h.pomdp.enc, h.pomdp
    reach = reachable_states(base)
    codes = list(enc.rows(reach, base.state))
    names = {code: base.name_of(code) for code in codes}
    assert sorted(names.values()) == sorted(expected.pomdp.names)
    good = {names[c] for c in enc.rows(reach & h.good, base.state)}
    assert good == {expected.pomdp.names[q] for q in range(len(expected.pomdp.names))
                    if expected.good >> q & 1}
    index = {n: q for q, n in enumerate(expected.pomdp.names)}
    for code in codes:
        source = base.trans
        for group, value in zip(base.state, code):
            source = source & enc.eq(group, value)
        image = ops.exist(source, enc.vars(base.state))
        for a in range(len(g.actions)):
            succ = {names[tuple(t)] for (_, *t) in enc.rows(image & enc.eq("a", a),
                                                          ["a"] + [(s, True) for s in base.state])}
            mask = expected.pomdp.succ[index[names[code]]][a]
            assert succ == {expected.pomdp.names[q] for q in range(len(expected.pomdp.names))
                            if mask >> q & 1}


@pytest.mark.parametrize("layout_name", GUESS_LAYOUTS)
@pytest.mark.parametrize("name", ["E3b", "E6", "E7", "E8", "E10", "E12"])
def test_layouts_enumerate_the_explicit_supports(name: str, layout_name: str) -> None:
    g = EXAMPLES[name].pomdp
    h, expected = _symbolic_h(g), _explicit_h(g)
    supports = layout(layout_name, h.pomdp, {"good": h.good}, guesses=True)
    found = set()
    for values in supports.enc.rows(supports.supports, supports.support):
        _, at = supports.describe(values)
        found.add(frozenset(h.pomdp.name_of(code) for code in at.values()))
    names = expected.pomdp.names
    assert found == {frozenset(names[q] for q in range(len(names)) if y >> q & 1)
                     for y in expected.pomdp.reachable_supports()}
    assert supports.num_supports == len(found)
    layer, layers = {1 << expected.pomdp.initial}, 0
    seen = set(layer)
    while layer:
        layers += 1
        layer = {nxt for y in layer for a in range(len(g.actions))
                 for _, nxt in expected.pomdp.updates(y, a)} - seen
        seen |= layer
    assert supports.rounds == layers


@pytest.mark.parametrize("layout_name", GUESS_LAYOUTS)
@pytest.mark.parametrize("name", ["E5", "E6", "E7", "E8", "E12"])
def test_safe_and_winning_regions_have_the_explicit_sizes(name: str, layout_name: str) -> None:
    """Action-phase observations <Y, R> in W_safe and in Z*, counted in both engines."""
    g = EXAMPLES[name].pomdp
    gh_explicit = explicit_product.guess_product(_explicit_h(g))
    safe_explicit = explicit_fixpoints.safe_region(gh_explicit)
    safe_inside = list(safe_explicit.inside)
    win_explicit = explicit_fixpoints.almost_sure_reach(gh_explicit, within=safe_explicit)

    def acts(inside: list[bool]) -> int:
        return sum(1 for o, key in enumerate(gh_explicit.keys) if key.kind == "act" and inside[o])

    h = _symbolic_h(g)
    gh = guess_product(layout(layout_name, h.pomdp, {"good": h.good}, guesses=True))
    safe = safe_region(gh)
    win = almost_sure_reach(gh, gh.target, within=safe.region)
    act = ~gh.layout.enc.var("phase", 0)
    assert gh.count(safe.region & act, hidden=False) == acts(safe_inside)
    assert gh.count(win.region & act, hidden=False) == acts(win_explicit.inside)


@pytest.mark.parametrize("layout_name", GUESS_LAYOUTS)
@pytest.mark.parametrize("name", ["E5", "E12"])
def test_dead_observations_are_those_without_a_move(name: str, layout_name: str) -> None:
    h = _symbolic_h(EXAMPLES[name].pomdp)
    gh = guess_product(layout(layout_name, h.pomdp, {"good": h.good}, guesses=True))
    stuck = gh.observations & ~ops.exist(gh.moves, gh.move_vars)
    assert gh.observations & gh.dead == stuck
    assert stuck != gh.layout.enc.bdd.false      # E5: guess R = {g}, play c: b is forced


@pytest.mark.parametrize("layout_name", LAYOUTS)
def test_support_product_counts_states_and_supports(layout_name: str) -> None:
    g = EXAMPLES["E4"].pomdp
    m = normalised(compile_explicit(g))
    gh = support_product(layout(layout_name, m, {"target": m.priority[0]}, guesses=False))
    assert gh.count(gh.states) == solve(g, method="reach").stats["product_states"]

