"""Tests of frontend/automata: Emerson-Lei automata, the Zielonka-tree conversion to min-even
parity, the clean-up, the exact equivalence check and the HOA reader/writer.

The HOA files are those of ``../shared/external-models/hoa`` (see its SOURCES.md); tests that
need them skip when the folder is absent, and tests that need Spot skip without it.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import external_models_dir
from almostsure.frontend.automata.cleanup import (collapse_sinks, compress_priorities,
                                       merge_equivalent_states, minimize, reachable_part)
from almostsure.frontend.automata.emerson_lei import (AndAcc, ELAutomaton, FalseAcc, Fin, Inf, OrAcc,
                                           TrueAcc, acc_colours, all_letters, parity_condition)
from almostsure.frontend.automata.hoa import parse_hoa, parse_hoa_stream, read_hoa, write_hoa
from almostsure.frontend.automata.parity import (accepts_lasso, are_equivalent, complement,
                                      counterexample, cycle_priorities, find_difference)
from almostsure.frontend.automata.zielonka import to_parity, zielonka_tree
from almostsure.frontend.errors import InputError
from almostsure.frontend.ir import Automaton

HOA_DIR = external_models_dir() / "hoa"
GENERATED = HOA_DIR / "generated-spot-2.13"
INVALID = HOA_DIR / "invalid" / "hoars-simpledpa-undeclared-set.hoa"
FILES = sorted(str(p.relative_to(HOA_DIR)) for p in HOA_DIR.rglob("*.hoa")
               if "invalid" not in p.parts) if HOA_DIR.is_dir() else []

# Files with the same language (SOURCES.md and generated-spot-2.13/README.md).
EQUIVALENT_GROUPS = [
    ["prism-GFa_and_FGb-dpa.hoa", "prism-GFa_and_FGb-dra.hoa"],
    ["spot-parity2-GFaGFb-pminodd3.hoa", "spot-parity2-GFaGFb-pmaxeven3.hoa",
     "spot-parity2-GFaGFb-streett1.hoa"],
] + [[f"generated-spot-2.13/{name}-sba-dpa-minEven.hoa",
      f"generated-spot-2.13/{name}-tba-dpa-minEven.hoa"]
     for name in ("coverage", "reach", "reach_avoid", "recurrence", "recurrence_avoid",
                  "response", "safety", "seq_avoid_hallway", "sequencing", "streett_fairness")]

# Files whose condition is a parity condition (however it is written): the Zielonka tree
# must be a chain and the conversion must not add priorities or states.
PARITY_FILES = [f for f in FILES if f.startswith(("generated-spot-2.13/", "spot-parity2-",
                                                   "prism-GFa_and_FGb-dpa", "owl-gfg"))]

# minimize(to_parity(file)) sizes (states) for the generated Spot files, -sba- / -tba-, and
# Spot's own sizes (generated-spot-2.13/README.md).  Moving state-based sets onto incoming
# edges lets the -sba- files shrink towards the -tba- sizes.
MINIMIZED_SIZES = {
    "coverage": (8, 8), "reach": (2, 2), "reach_avoid": (3, 3), "recurrence": (2, 2),
    "recurrence_avoid": (4, 2), "response": (2, 2), "safety": (2, 2),
    "seq_avoid_hallway": (5, 5), "sequencing": (4, 4), "streett_fairness": (9, 2),
}
SPOT_SIZES = {
    "coverage": (8, 8), "reach": (2, 2), "reach_avoid": (3, 3), "recurrence": (5, 2),
    "recurrence_avoid": (9, 2), "response": (2, 2), "safety": (2, 2),
    "seq_avoid_hallway": (5, 5), "sequencing": (4, 4), "streett_fairness": (31, 2),
}

needs_files = pytest.mark.skipif(not HOA_DIR.is_dir(),
                                 reason="shared/external-models/hoa not found next to the "
                                        "repository")


def load(name: str, **options) -> ELAutomaton:
    return read_hoa(HOA_DIR / name, **options)


def assert_equivalent(a: Automaton, b: Automaton, what: str = "") -> None:
    """Exact equivalence, with a counterexample lasso in the failure message."""
    word = counterexample(a, b)
    assert word is None, (f"{what}: languages differ on {word} (first accepts: "
                          f"{accepts_lasso(a, word.prefix, word.cycle)}, second accepts: "
                          f"{accepts_lasso(b, word.prefix, word.cycle)})")


# ================================================================ every HOA file


@needs_files
@pytest.mark.parametrize("name", FILES)
def test_every_file_reads_converts_and_minimizes(name: str) -> None:
    el = load(name)
    dpa = to_parity(el)
    assert dpa.initial == 0 and dpa.letters == all_letters(el.aps)
    assert all(len(row) == len(dpa.letters) for row in dpa.step)
    assert all(0 <= t < dpa.num_states for row in dpa.step for t, _ in row)
    small = minimize(dpa)
    assert small.num_states <= dpa.num_states
    assert len(small.priorities()) <= len(dpa.priorities())
    assert_equivalent(dpa, small, f"{name}: minimize")
    assert_equivalent(dpa, to_parity(el, per_scc=False), f"{name}: single tree")
    assert_equivalent(dpa, to_parity(load(name, move_state_sets=False)),
                      f"{name}: state sets on outgoing edges")


@needs_files
def test_invalid_file_is_rejected_with_its_message() -> None:
    with pytest.raises(InputError) as caught:
        read_hoa(INVALID)
    assert str(caught.value) == (
        f"{INVALID}:5:38: acceptance set 2 is out of range, expected a set number below 2 "
        "(the number of sets in 'Acceptance:')")


@needs_files
@pytest.mark.parametrize("group", EQUIVALENT_GROUPS, ids=lambda g: g[0].split("/")[-1])
def test_documented_pairs_are_equivalent(group: list[str]) -> None:
    automata = [to_parity(load(name)) for name in group]
    for name, other in zip(group[1:], automata[1:]):
        assert_equivalent(automata[0], other, f"{group[0]} vs {name}")


@needs_files
def test_different_languages_give_a_checked_counterexample() -> None:
    a = to_parity(load("prism-GFa_and_FGb-dpa.hoa"))
    b = to_parity(load("spot-parity2-GFaGFb-streett1.hoa"))  # G(Fa & Fb): same APs a, b
    assert not are_equivalent(a, b) and are_equivalent(a, minimize(a))
    word = counterexample(a, b)
    assert word is not None
    assert accepts_lasso(a, word.prefix, word.cycle) != accepts_lasso(b, word.prefix, word.cycle)
    inside = find_difference(a, complement(a))
    assert inside is not None and accepts_lasso(a, inside.prefix, inside.cycle)
    assert not accepts_lasso(complement(a), inside.prefix, inside.cycle)


@needs_files
@pytest.mark.parametrize("name", PARITY_FILES)
def test_parity_conditions_give_a_chain(name: str) -> None:
    el = load(name)
    colours = acc_colours(el.acceptance)
    tree = zielonka_tree(el.acceptance, colours)
    assert all(len(kids) <= 1 for kids in tree.children), tree
    dpa = to_parity(el, per_scc=False)
    reachable = reachable_part(dpa).num_states
    assert dpa.num_states == reachable
    sink = any(el.step(q, letter) is None for q in range(el.num_states)
               for letter in all_letters(el.aps))
    assert dpa.num_states == el.num_states + sink
    uncoloured = any((edge := el.step(q, letter)) is not None and not edge[1] & colours
                     for q in range(el.num_states) for letter in all_letters(el.aps))
    assert len(dpa.priorities() - {1 if sink else -1}) <= len(colours) + uncoloured


@needs_files
def test_implicit_labels_and_state_sets() -> None:
    el = load("storm-automaton_Fandp0Xp1-dra.hoa", move_state_sets=False)  # F(p0 & X p1)
    assert el.initial == 2 and el.aps == ("p0", "p1")
    assert el.step(2, frozenset({"p0"})) == (1, frozenset())
    assert el.step(0, frozenset()) == (0, frozenset({1}))
    owl = load("owl-rabin4-dra.hoa")
    assert [owl.step(0, letter) for letter in all_letters(owl.aps)] == [
        (0, frozenset({i})) for i in range(8)]


@needs_files
def test_owl_file_without_states_header() -> None:
    el = load("owl-gfg-helpful-languages-first-dca.hoa")
    assert el.num_states == 6 and el.names[1] == "2"
    assert el.acceptance == Fin(0)


# ================================================================ lassos: EL vs parity

LASSO_FILES = [f for f in FILES if "generated" not in f] + [
    f"generated-spot-2.13/{n}-sba-dpa-minEven.hoa" for n in ("recurrence_avoid",
                                                             "streett_fairness")]


@st.composite
def lassos(draw, letters: int):
    index = st.integers(0, letters - 1)
    return (draw(st.lists(index, max_size=4)), draw(st.lists(index, min_size=1, max_size=4)))


@needs_files
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_parity_agrees_with_emerson_lei_on_lassos(data) -> None:
    name = data.draw(st.sampled_from(LASSO_FILES))
    el, literal = _file_automata(name)
    dpa, small = _file_parity(name)
    letters = all_letters(el.aps)
    for _ in range(10):
        prefix, cycle = data.draw(lassos(len(letters)))
        u, v = [letters[i] for i in prefix], [letters[i] for i in cycle]
        expected = literal.accepts_lasso(u, v)
        assert el.accepts_lasso(u, v) == expected
        assert accepts_lasso(dpa, u, v) == expected, (name, u, v)
        assert accepts_lasso(small, u, v) == expected, (name, u, v)


_CACHE: dict = {}


def _file_automata(name: str) -> tuple[ELAutomaton, ELAutomaton]:
    if ("el", name) not in _CACHE:
        _CACHE["el", name] = (load(name), load(name, move_state_sets=False))
    return _CACHE["el", name]


def _file_parity(name: str) -> tuple[Automaton, Automaton]:
    if ("dpa", name) not in _CACHE:
        dpa = to_parity(_file_automata(name)[0])
        _CACHE["dpa", name] = (dpa, minimize(dpa))
    return _CACHE["dpa", name]


# ================================================================ round trip and Spot


@needs_files
@pytest.mark.parametrize("name", FILES)
def test_write_hoa_parses_back_equivalent(name: str) -> None:
    dpa, small = _file_parity(name)
    for automaton in (dpa, small):
        text = write_hoa(automaton, name)
        back = to_parity(parse_hoa(text))
        assert back.aps == automaton.aps
        assert_equivalent(automaton, back, f"{name}: written and read back")
        assert write_hoa(minimize(back), name) == write_hoa(minimize(automaton), name)


@needs_files
@pytest.mark.parametrize("name", FILES)
def test_spot_agrees(name: str) -> None:
    spot = pytest.importorskip("spot")
    dpa, small = _file_parity(name)
    original = spot.automaton(str(HOA_DIR / name))
    for automaton in (dpa, small):
        ours = spot.automaton(write_hoa(automaton, name))
        assert ours.is_deterministic() and ours.prop_complete().is_true()
        assert spot.are_equivalent(original, ours), name


@needs_files
@pytest.mark.parametrize("name", sorted(MINIMIZED_SIZES))
def test_minimize_reaches_spot_sizes(name: str) -> None:
    for k, kind in enumerate(("sba", "tba")):
        el = load(f"generated-spot-2.13/{name}-{kind}-dpa-minEven.hoa")
        size = minimize(to_parity(el)).num_states
        assert size == MINIMIZED_SIZES[name][k]
        assert size <= SPOT_SIZES[name][k]


# ================================================================ Zielonka tree


def test_zielonka_tree_of_rabin_2() -> None:
    # (Fin 0 & Inf 1) | (Fin 2 & Inf 3): root rejects; children {0,1,3} and {1,2,3}.
    acc = OrAcc((AndAcc((Fin(0), Inf(1))), AndAcc((Fin(2), Inf(3)))))
    tree = zielonka_tree(acc, range(4))
    assert not tree.accepting
    assert [sorted(tree.labels[c]) for c in tree.children[0]] == [[0, 1, 3], [1, 2, 3]]
    assert [[sorted(tree.labels[n]) for n in tree.branch(leaf)] for leaf in tree.leaves] == [
        [[0, 1, 2, 3], [0, 1, 3], [0, 1], [1], []],
        [[0, 1, 2, 3], [1, 2, 3], [2, 3], [3], []]]
    first, second = tree.leaves
    # (new leaf, level) per colour set; the same levels as Spot 2.13's zielonka_tree::step.
    expected = {
        first: {(): (first, 4), (0,): (first, 2), (1,): (first, 3), (2,): (second, 0),
                (3,): (first, 1), (0, 1): (first, 2), (1, 3): (first, 1),
                (0, 1, 2, 3): (second, 0)},
        second: {(): (second, 4), (0,): (first, 0), (1,): (second, 1), (2,): (second, 2),
                 (3,): (second, 3), (0, 1): (first, 0), (1, 3): (second, 1),
                 (0, 1, 2, 3): (first, 0)}}
    for leaf, table in expected.items():
        for colours, result in table.items():
            assert tree.step(leaf, frozenset(colours)) == result, (leaf, colours)
    assert [tree.priority(level) for level in range(5)] == [1, 2, 3, 4, 5]


def test_edge_rule_needs_all_colours_of_an_edge() -> None:
    # Inf(0) & Inf(1) with one edge carrying both colours: every word is accepted.  A rule
    # taking the deepest node containing *some* colour of the edge would stay in leaf {0}
    # and reject.
    el = ELAutomaton((), 1, 0, {(0, frozenset()): (0, frozenset({0, 1}))},
                     AndAcc((Inf(0), Inf(1))))
    for per_scc in (True, False):
        dpa = to_parity(el, per_scc=per_scc)
        assert dpa.priorities() == {0}  # the two leaves alternate, always at the root
        assert minimize(dpa).step == (((0, 0),),)
    tree = zielonka_tree(el.acceptance, {0, 1})
    first, second = tree.leaves
    assert [sorted(tree.labels[first]), sorted(tree.labels[second])] == [[0], [1]]
    assert tree.step(first, frozenset({0, 1})) == (second, 0)
    assert tree.step(first, frozenset({1})) == (second, 0)
    assert tree.step(first, frozenset({0})) == (first, 1)
    assert tree.step(first, frozenset()) == (first, 1)


def _rabin_on_two_edges(pairs: int) -> ELAutomaton:
    """One state; on a every Inf colour of a Rabin condition with ``pairs`` pairs, on !a
    every Fin colour (a HOA file of about 360 bytes for 10 pairs)."""
    acc = OrAcc(tuple(AndAcc((Fin(2 * i), Inf(2 * i + 1))) for i in range(pairs)))
    odd, even = frozenset(range(1, 2 * pairs, 2)), frozenset(range(0, 2 * pairs, 2))
    return ELAutomaton.from_table(("a",), all_letters(("a",)),
                                  [[(0, odd) if "a" in letter else (0, even)
                                    for letter in all_letters(("a",))]], acc)


def test_colours_on_the_same_edges_are_merged() -> None:
    """Issue 17's slow corner: the Zielonka tree of 10 Rabin pairs has 10! leaves, but on two
    edges the pairs' colours fall into two classes (every Inf colour, every Fin colour), so
    the per-SCC tree has two colours and the automaton of FG a (one state, !a of priority 1,
    a of priority 2) comes at once.  The single tree (no merging) agrees where it is small
    enough to build."""
    for pairs in (1, 2, 3, 4):
        el = _rabin_on_two_edges(pairs)
        assert_equivalent(to_parity(el), to_parity(el, per_scc=False), f"{pairs} pairs")
    el = _rabin_on_two_edges(10)
    began = time.perf_counter()
    dpa = to_parity(el)
    assert time.perf_counter() - began < 1
    assert dpa.num_states == 1 and sorted(dpa.priorities()) == [1, 2]
    for prefix, cycle, accepted in (([], [{"a"}], True), ([], [set()], False),
                                    ([set()], [{"a"}, set()], False), ([set()], [{"a"}], True)):
        u, v = [frozenset(x) for x in prefix], [frozenset(x) for x in cycle]
        assert el.accepts_lasso(u, v) == accepted
        assert accepts_lasso(dpa, u, v) == accepted


def test_generalized_buchi_cycles_through_its_leaves() -> None:
    # GFa & GFb as one state with colours {0} on a, {1} on b: two DPA states (Spot's size).
    aps = ("a", "b")
    table = [[(0, frozenset({0}) if "a" in l else frozenset()) if "b" not in l
              else (0, frozenset({1}) | (frozenset({0}) if "a" in l else frozenset()))
              for l in all_letters(aps)]]
    el = ELAutomaton.from_table(aps, all_letters(aps), table, AndAcc((Inf(0), Inf(1))))
    dpa = minimize(to_parity(el))
    assert dpa.num_states == 2 and dpa.priorities() == {0, 1}


def test_trivial_conditions_and_empty_language() -> None:
    for acc, priority in ((TrueAcc(), 0), (FalseAcc(), 1)):
        el = ELAutomaton(("a",), 1, 0, lambda q, l: (0, frozenset()), acc)
        assert to_parity(el).step == (((0, priority), (0, priority)),)
    nothing = ELAutomaton(("a",), 2, None, lambda q, l: (1, frozenset()), TrueAcc())
    assert to_parity(nothing).step == (((0, 1), (0, 1)),)


def test_missing_edges_go_to_a_rejecting_sink() -> None:
    el = ELAutomaton(("a",), 1, 0, {(0, frozenset({"a"})): (0, frozenset())}, TrueAcc())
    dpa = to_parity(el)
    assert dpa.names == ("0", "sink")
    assert dpa.step == (((1, 0), (0, 0)), ((1, 1), (1, 1)))


def test_restricted_alphabet() -> None:
    el = ELAutomaton(("a", "b"), 1, 0, lambda q, l: (0, frozenset({0}) if "a" in l else
                                                     frozenset()), Inf(0))
    dpa = to_parity(el, [frozenset({"a", "b"}), frozenset()])
    assert dpa.letters == (frozenset({"a", "b"}), frozenset())
    assert dpa.step == (((0, 0), (0, 1)),)
    with pytest.raises(ValueError, match="outside"):
        to_parity(el, [frozenset({"c"})])


def test_parity_condition_formulas() -> None:
    assert str(parity_condition(True, True, 4)) == "Inf(0) | (Fin(1) & (Inf(2) | Fin(3)))"
    assert str(parity_condition(True, False, 3)) == "Fin(0) & (Inf(1) | Fin(2))"
    assert str(parity_condition(False, True, 3)) == "Inf(2) | (Fin(1) & Inf(0))"
    assert str(parity_condition(False, False, 2)) == "Inf(1) | Fin(0)"
    assert str(parity_condition(True, True, 0)) == "t"
    assert str(parity_condition(False, True, 0)) == "f"


# ================================================================ random EL automata

ACC_LEAVES = st.one_of(st.builds(Inf, st.integers(0, 3)), st.builds(Fin, st.integers(0, 3)),
                       st.just(TrueAcc()), st.just(FalseAcc()))
ACCEPTANCE = st.recursive(
    ACC_LEAVES, lambda parts: st.one_of(
        st.builds(lambda p: AndAcc(tuple(p)), st.lists(parts, min_size=2, max_size=3)),
        st.builds(lambda p: OrAcc(tuple(p)), st.lists(parts, min_size=2, max_size=3))),
    max_leaves=6)


@st.composite
def emerson_lei(draw) -> ELAutomaton:
    aps = ("a", "b")[:draw(st.integers(0, 2))]
    letters = all_letters(aps)
    n = draw(st.integers(1, 4))
    edge = st.tuples(st.integers(0, n - 1), st.frozensets(st.integers(0, 3), max_size=3))
    missing = st.integers(0, 7).map(lambda k: k == 0)  # about one edge in eight is missing
    table = [[None if draw(missing) else draw(edge) for _ in letters] for _ in range(n)]
    return ELAutomaton.from_table(aps, letters, table, draw(ACCEPTANCE))


@settings(max_examples=100, deadline=None)
@given(el=emerson_lei(), data=st.data())
def test_random_emerson_lei_to_parity(el: ELAutomaton, data) -> None:
    letters = all_letters(el.aps)
    dpa = to_parity(el)
    single = to_parity(el, per_scc=False)
    small = minimize(dpa)
    for _ in range(15):
        prefix, cycle = data.draw(lassos(len(letters)))
        u, v = [letters[i] for i in prefix], [letters[i] for i in cycle]
        expected = el.accepts_lasso(u, v)
        assert accepts_lasso(dpa, u, v) == expected, (u, v)
        assert accepts_lasso(single, u, v) == expected, (u, v)
        assert accepts_lasso(small, u, v) == expected, (u, v)
    assert_equivalent(dpa, single, "per-SCC vs single tree")
    assert_equivalent(dpa, small, "minimize")
    assert len(small.priorities()) <= len(acc_colours(el.acceptance)) + 2


@settings(max_examples=40, deadline=None)
@given(el=emerson_lei())
def test_random_emerson_lei_against_spot(el: ELAutomaton) -> None:
    spot = pytest.importorskip("spot")
    text = _emerson_lei_hoa(el)
    ours = write_hoa(minimize(to_parity(el)))
    assert spot.are_equivalent(spot.automaton(text), spot.automaton(ours)), text
    assert_equivalent(to_parity(el), to_parity(parse_hoa(text)), "EL written as HOA")


def _emerson_lei_hoa(el: ELAutomaton) -> str:
    """``el`` as HOA text, with its own Emerson-Lei condition and one edge per letter."""
    letters = all_letters(el.aps)
    lines = ["HOA: v1", f"States: {el.num_states}", f"Start: {el.initial}",
             " ".join([f"AP: {len(el.aps)}"] + [f'"{ap}"' for ap in el.aps]),
             f"Acceptance: 4 {el.acceptance}", "--BODY--"]
    for q in range(el.num_states):
        lines.append(f"State: {q}")
        for i, letter in enumerate(letters):
            edge = el.step(q, letter)
            if edge is not None:
                label = "&".join(str(j) if i >> j & 1 else f"!{j}"
                                 for j in range(len(el.aps))) or "t"
                sets = " ".join(str(c) for c in sorted(edge[1]))
                lines.append(f"[{label}] {edge[0]} {{{sets}}}")
    lines.append("--END--")
    return "\n".join(lines) + "\n"


# ================================================================ clean-up


@st.composite
def parity_automata(draw, letters: int | None = None) -> Automaton:
    aps = ("a", "b")[:draw(st.integers(0, 2))] if letters is None else ("a",)
    alphabet = all_letters(aps)
    n = draw(st.integers(1, 6))
    edge = st.tuples(st.integers(0, n - 1), st.integers(0, 4))
    step = tuple(tuple(draw(edge) for _ in alphabet) for _ in range(n))
    return Automaton(aps, alphabet, 0, step)


@settings(max_examples=150, deadline=None)
@given(a=parity_automata())
def test_cleanup_steps_preserve_the_language(a: Automaton) -> None:
    for step in (reachable_part, collapse_sinks, compress_priorities, merge_equivalent_states,
                 minimize):
        assert_equivalent(a, step(a), step.__name__)
    small = minimize(a)
    assert minimize(small).num_states == small.num_states
    assert min(small.priorities()) in (0, 1)


@settings(max_examples=100, deadline=None)
@given(a=parity_automata(), b=parity_automata(), data=st.data())
def test_equivalence_check_against_lassos(a: Automaton, b: Automaton, data) -> None:
    word = counterexample(a, b)
    letters = all_letters(("a", "b"))
    if word is not None:
        assert (accepts_lasso(a, word.prefix, word.cycle)
                != accepts_lasso(b, word.prefix, word.cycle))
        return
    for _ in range(10):
        prefix, cycle = data.draw(lassos(4))
        u, v = [letters[i] for i in prefix], [letters[i] for i in cycle]
        assert accepts_lasso(a, u, v) == accepts_lasso(b, u, v)


def test_compress_priorities_carton_maceiras() -> None:
    # One state, letters {} and {a}: loops 3 and 5 (all cycles odd) become one priority 1;
    # loops 2 and 5 keep two priorities, shifted to 0 and 1.
    letters = all_letters(("a",))
    odd = Automaton(("a",), letters, 0, (((0, 3), (0, 5)),))
    assert compress_priorities(odd).step == (((0, 1), (0, 1)),)
    mixed = Automaton(("a",), letters, 0, (((0, 2), (0, 5)),))
    assert compress_priorities(mixed).step == (((0, 0), (0, 1)),)
    # Two SCCs: 0 -> 1 on a (transient edge); state 0 loops with 4 and 6, state 1 with 7, 8.
    two = Automaton(("a",), letters, 0, (((0, 4), (1, 6)), ((1, 7), (1, 8))))
    assert compress_priorities(two).step == (((0, 0), (1, 0)), ((1, 1), (1, 2)))


def test_collapse_sinks() -> None:
    letters = all_letters(("a",))
    # States 1 and 2 accept everything (priorities 0 and 2 only), state 3 nothing.
    a = Automaton(("a",), letters, 0, (((1, 1), (3, 1)), ((2, 2), (1, 0)), ((1, 0), (2, 2)),
                                       ((3, 1), (3, 3))), ("s0", "s1", "s2", "s3"))
    b = collapse_sinks(a)
    assert b.step == (((1, 1), (2, 1)), ((1, 0), (1, 0)), ((2, 1), (2, 1)))
    assert b.names == ("s0", "true", "false")
    assert minimize(a).num_states == 3


def test_cycle_priorities_and_lasso() -> None:
    letters = all_letters(("a",))
    a = Automaton(("a",), letters, 0, (((0, 1), (1, 2)), ((0, 3), (1, 0))))
    assert cycle_priorities(a, [frozenset()], [frozenset({"a"}), frozenset()]) == [2, 3]
    assert not accepts_lasso(a, [], [frozenset()])
    assert accepts_lasso(a, [frozenset({"a", "zz"})], [frozenset({"a"})])


# ================================================================ HOA reader: features

HEADER = 'HOA: v1\nStates: 2\nStart: 0\nAP: 2 "a" "b"\nAcceptance: 1 Inf(0)\n--BODY--\n'


def test_aliases_comments_and_escaped_strings() -> None:
    text = ('HOA: v1 /* a /* nested */ comment */\nname: "GFa & GF(b & c)"\nStates: 1\n'
            'Start: 0\nacc-name: generalized-Buchi 2\nAcceptance: 2 (Inf(0) & Inf(1))\n'
            'AP: 3 "a" "b" "c\\"q\\\\"\nAlias: @a 0\nAlias: @bc 1 & 2\n--BODY--\nState: 0\n'
            '[!@a & !@bc] 0\n[@a & !@bc]  0 {0}\n[!@a & @bc]  0 {1}\n[@a & @bc]   0 {0 1}\n'
            '--END--\n')
    el = parse_hoa(text)
    assert el.aps == ("a", "b", 'c"q\\')
    assert el.step(0, frozenset({"a", "b"})) == (0, frozenset({0}))
    assert el.step(0, frozenset({"b", 'c"q\\'})) == (0, frozenset({1}))
    assert minimize(to_parity(el)).num_states == 2


def test_state_labels_and_state_sets() -> None:
    text = ('HOA: v1\nStates: 2\nStart: 0\nacc-name: Buchi\nAcceptance: 1 Inf(0)\nAP: 1 "a"\n'
            '--BODY--\nState: [0] 0 {0}\n  0 1\nState: [!0] 1\n  0 1\n--END--\n')
    with pytest.raises(InputError, match="state 0 has two edges on letter {a}"):
        parse_hoa(text)
    text = text.replace("  0 1\n", "  0\n")
    literal = parse_hoa(text, move_state_sets=False)
    assert literal.step(0, frozenset({"a"})) == (0, frozenset({0}))
    assert literal.step(0, frozenset()) is None
    moved = parse_hoa(text)
    assert moved.step(1, frozenset()) == (0, frozenset({0}))


def test_negated_sets_use_complement_colours() -> None:
    # Fin(!0): finitely many edges outside set 0; set 0 is on state 0 (all its edges).
    text = ('HOA: v1\nStates: 2\nStart: 0\nAcceptance: 1 Fin(!0)\nAP: 1 "a"\n--BODY--\n'
            'State: 0 {0}\n[0] 0\n[!0] 1\nState: 1\n[t] 0\n--END--\n')
    for move in (True, False):
        el = parse_hoa(text, move_state_sets=move)
        assert el.acceptance == Fin(1)
        assert el.step(1, frozenset()) == (0, frozenset({1}) | (frozenset({0}) if move
                                                                 else frozenset()))
        dpa = to_parity(el)
        assert accepts_lasso(dpa, [], [frozenset({"a"})])
        assert not accepts_lasso(dpa, [], [frozenset()])


def test_start_without_states_header_abort_and_streams() -> None:
    one = 'HOA: v1\nAcceptance: 0 t\n--BODY--\nState: 1\n[t] 0\n--END--\n'
    el = parse_hoa(one)
    assert el.num_states == 2 and el.initial is None
    assert to_parity(el).step == (((0, 1),),)
    stream = ("HOA: v1 States: 3 --ABORT-- " + HEADER + "--END--\n" + one
              + "HOA: v1 Start: 0 --ABORT--")
    automata = parse_hoa_stream(stream)
    assert [a.num_states for a in automata] == [2, 2]
    with pytest.raises(InputError) as caught:
        parse_hoa(stream, "s.hoa")
    assert str(caught.value) == ("s.hoa:8:1: expected one automaton, found a second 'HOA:' (a "
                                 "stream of several automata: use parse_hoa_stream)")


def test_unknown_lower_case_headers_and_properties_are_ignored() -> None:
    text = HEADER.replace("--BODY--", 'comment: "x" 3 t ident\nproperties: deterministic\n'
                          'properties: complete\ntool: "me" "1.0"\n--BODY--')
    el = parse_hoa(text + "State: 0\n[t] 0 {0}\n--END--\n")
    assert el.step(0, frozenset({"b"})) == (0, frozenset({0}))
    assert el.step(1, frozenset()) is None


def test_acc_name_variants_that_agree() -> None:
    for name, acceptance in (("co-Buchi 1", "1 Fin(0)"), ("Streett 1", "2 Fin(0) | Inf(1)"),
                             ("Rabin 2", "4 (Fin(0)&Inf(1)) | (Fin(2)&Inf(3))"),
                             ("generalized-Rabin 2 1 2", "5 (Fin(0)&Inf(1))|(Fin(2)&Inf(3)&Inf(4))"),
                             ("parity max odd 3", "3 Fin(2) & (Inf(1) | Fin(0))"),
                             ("all", "0 t"), ("none", "0 f"), ("Muller 2", "2 Inf(0)")):
        text = HEADER.replace("Acceptance: 1 Inf(0)", f"acc-name: {name}\n"
                              f"Acceptance: {acceptance}")
        parse_hoa(text + "--END--\n")


# ================================================================ HOA reader: errors

ERRORS = {
    "syntax error": (HEADER + "State: 0\n[0 & ] 1\n--END--\n",
                     "8:6: expected a label expression (t, f, a proposition number, an @alias, "
                     "'!' or '('), found ']'"),
    "undefined alias": (HEADER.replace("--BODY--", "Alias: @x 0\n--BODY--")
                        + "State: 0\n[@y] 1\n--END--\n",
                        "9:2: undefined alias '@y', expected an alias defined by an earlier "
                        "'Alias:' line"),
    "state out of range": (HEADER + "State: 0\n[0] 2\n--END--\n",
                           "8:5: state 2 is out of range, expected a state number below 2 "
                           "('States: 2')"),
    "nondeterminism": (HEADER + "State: 0\n[0] 1\n[1] 0 {0}\n--END--\n",
                       "9:1: nondeterministic automaton: state 0 has two edges on letter "
                       "{a, b}: to 1 (line 8, column 1) and to 0 {0} (line 9, column 1) (only "
                       "deterministic automata are accepted)"),
    "alternation": (HEADER.replace("Start: 0", "Start: 0 & 1") + "--END--\n",
                    "3:10: alternating automaton: 'Start:' gives a conjunction of states, "
                    "expected a single initial state (only deterministic automata are "
                    "accepted)"),
    "universal edge": (HEADER + "State: 0\n[0] 0&1\n--END--\n",
                       "8:6: alternating automaton: an edge to a conjunction of states, "
                       "expected a single target state (only deterministic automata are "
                       "accepted)"),
    "missing --END--": (HEADER + "State: 0\n[0] 1\n",
                        "9:1: expected an edge, 'State:' or '--END--', found end of file"),
    "acceptance set": (HEADER + "State: 0\n[0] 1 {1}\n--END--\n",
                       "8:8: acceptance set 1 is out of range, expected a set number below 1 "
                       "(the number of sets in 'Acceptance:')"),
    "several starts": (HEADER.replace("Start: 0", "Start: 0\nStart: 1") + "--END--\n",
                       "4:8: nondeterministic automaton: a second initial state 1 (the first, "
                       "0, is at line 3, column 8), expected at most one (only deterministic "
                       "automata are accepted)"),
    "upper-case header": (HEADER.replace("--BODY--", "Foo: 1\n--BODY--") + "--END--\n",
                          "6:1: unsupported header 'Foo:', expected HOA v1 headers (States:, "
                          "Start:, AP:, Alias:, Acceptance: or a lower-case name that may be "
                          "ignored); an upper-case header changes the meaning of the "
                          "automaton"),
    "repeated header": (HEADER.replace("--BODY--", "States: 2\n--BODY--") + "--END--\n",
                        "6:1: repeated header 'States:' (first at line 2, column 1), expected "
                        "it at most once"),
    "implicit labels": (HEADER + "State: 0\n0 1 0\n--END--\n",
                        "7:8: state 0 has 3 edges with implicit labels, expected 4 (one per "
                        "letter, 2^2 for 2 atomic propositions)"),
    "mixed labels": (HEADER + "State: 0\n[0] 1\n0\n--END--\n",
                     "9:1: expected a label '[...]' on this edge: the other edges of state 0 "
                     "have labels"),
    "state defined twice": (HEADER + "State: 0\nState: 0\n--END--\n",
                            "8:8: state 0 is defined twice (first at line 7, column 8), "
                            "expected one 'State: 0'"),
    "unterminated comment": (HEADER + "/* a /* b */\n--END--\n",
                             "7:1: unterminated comment, expected '*/' before the end of file"),
    "acc-name mismatch": (HEADER.replace("Acceptance", "acc-name: co-Buchi\nAcceptance")
                          + "--END--\n",
                          "5:11: 'acc-name: co-Buchi' does not match 'Acceptance: 1 Inf(0)' "
                          "(acc-name is informative only: correct it or remove it)"),
    "proposition out of range": (HEADER + "State: 0\n[2] 1\n--END--\n",
                                 "8:2: atomic proposition 2 is out of range, expected a number "
                                 "below 2 ('AP:' declares 2)"),
    "too few AP names": (HEADER.replace('AP: 2 "a" "b"', 'AP: 3 "a" "b"') + "--END--\n",
                         "5:1: expected 3 atomic proposition names (strings) after 'AP: 3', "
                         "found 'Acceptance:'"),
    "missing Acceptance": (HEADER.replace("Acceptance: 1 Inf(0)\n", "") + "--END--\n",
                           "5:1: missing 'Acceptance:' header, expected it before '--BODY--'"),
    "missing --BODY--": (HEADER.replace("--BODY--\n", "") + "State: 0\n--END--\n",
                         "6:1: expected '--BODY--' before the first 'State:'"),
    "acceptance syntax": (HEADER.replace("Inf(0)", "Inf 0"),
                          "5:19: expected '(' after 'Inf', found '0'"),
    "version": ("HOA: v2\n", "1:6: unsupported HOA version 'v2', expected v1"),
    "empty file": ("", "1:1: expected an automaton ('HOA: v1'), found end of file"),
    "leading zero": (HEADER + "State: 0\n[0] 01\n--END--\n",
                     "8:5: invalid number '01', expected an integer without leading zeros"),
    "bad character": (HEADER + "State: 0\n[0] 1 ;\n--END--\n",
                      "8:7: unexpected character ';', expected a HOA token"),
}


@pytest.mark.parametrize("case", sorted(ERRORS))
def test_error_messages(case: str) -> None:
    text, expected = ERRORS[case]
    with pytest.raises(InputError) as caught:
        parse_hoa(text, "x.hoa")
    assert str(caught.value) == f"x.hoa:{expected}"


def test_read_hoa_file_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read file"):
        read_hoa(tmp_path / "missing.hoa")
    bad = tmp_path / "bad.hoa"
    bad.write_bytes(b"HOA: v1\n\xff")
    with pytest.raises(InputError) as caught:
        read_hoa(bad)
    assert str(caught.value) == (f"{bad}:2:1: invalid UTF-8 byte 0xff, expected a UTF-8 text "
                                 "file")


# ================================================================ HOA writer


def test_write_hoa_text() -> None:
    letters = all_letters(("a", "b"))
    a = Automaton(("a", "b"), letters, 0,
                  (((0, 1), (1, 0), (0, 1), (1, 0)), ((1, 2), (1, 2), (1, 2), (1, 2))),
                  ("start", 'say "hi"'))
    assert write_hoa(a, "demo") == (
        'HOA: v1\nname: "demo"\nStates: 2\nStart: 0\nAP: 2 "a" "b"\n'
        "acc-name: parity min even 3\nAcceptance: 3 Inf(0) | (Fin(1) & Inf(2))\n"
        "properties: trans-labels explicit-labels trans-acc colored complete deterministic\n"
        '--BODY--\nState: 0 "start"\n[!0] 0 {1}\n[0] 1 {0}\nState: 1 "say \\"hi\\""\n'
        "[t] 1 {2}\n--END--\n")


@settings(max_examples=100, deadline=None)
@given(on=st.frozensets(st.integers(0, 15), min_size=1))
def test_written_labels_are_exact(on: frozenset[int]) -> None:
    aps = ("p", "q", "r", "s")
    letters = all_letters(aps)
    step = (tuple((0, 0) if i in on else (0, 1) for i in range(16)),)
    a = Automaton(aps, letters, 0, step)
    text = write_hoa(a)
    back = parse_hoa(text)
    for i, letter in enumerate(letters):
        assert back.step(0, letter) == (0, frozenset({0 if i in on else 1}))
    assert text.count("\n[") <= 2


def test_write_hoa_over_a_restricted_alphabet() -> None:
    letters = (frozenset({"a"}), frozenset())
    a = Automaton(("a", "b"), letters, 0, (((0, 0), (0, 1)),))
    text = write_hoa(a)
    assert "complete" not in text and "[0&!1] 0 {0}" in text and "[!0&!1] 0 {1}" in text
    assert parse_hoa(text).step(0, frozenset({"b"})) is None
