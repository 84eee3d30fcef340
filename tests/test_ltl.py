"""Tests of the LTL translator (frontend/ltl/) and of the bare LTL parser (props.parse_ltl).

The oracle is independent of the translator: a direct evaluator of LTL on lasso words
u v^omega (LTL.md 5.1), an exact equivalence check of two DPAs by their product (LTL.md 5.4),
and, where Spot is installed, Spot's own DPAs.  Random formulas come from hypothesis (all
operators, 2-3 APs) and from Spot's ``randltl``.
"""

from __future__ import annotations

import itertools
import random
from collections import deque
from pathlib import Path
from typing import Sequence

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from almostsure.frontend.automata.emerson_lei import all_letters
from almostsure.frontend.automata.graph import strongly_connected_components
from almostsure.frontend.automata.hoa import parse_hoa, read_hoa, write_hoa
from almostsure.frontend.automata.zielonka import to_parity
from almostsure.frontend.errors import InputError
from almostsure.frontend.ir import Automaton
from almostsure.frontend.ltl import after, master, monitors, nnf
from almostsure.frontend.ltl.translate import atom_expressions, atoms, translate
from almostsure.frontend.prism_ast import Binary, Expr, LabelRef, Literal, Name, Pos, Unary
from almostsure.frontend.props import (And, Atom, BoolConst, Eventually, Formula, Globally, Iff, Implies,
                            Next, Not, Or, Release, StrongRelease, Until, WeakUntil, Xor,
                            parse_ltl, show, show_expr)

Letter = frozenset[str]
Word = Sequence[Letter]

# ------------------------------------------------------------------------- lasso semantics


def holds(formula: Formula, prefix: Word, cycle: Word) -> bool:
    """Whether prefix . cycle^omega satisfies ``formula`` (LTL.md 5.1): positions 0..n-1 of
    the lasso, succ(n-1) = |prefix|; U, M, F least and W, R, G greatest fixpoints over the
    positions, n+1 rounds from all-false / all-true."""
    word = list(prefix) + list(cycle)
    n = len(word)
    succ = list(range(1, n)) + [len(prefix)]

    def fixpoint(start: bool, equation) -> list[bool]:
        value = [start] * n
        for _ in range(n + 1):
            value = [equation(value, i) for i in range(n)]
        return value

    def values(f: Formula) -> list[bool]:
        if isinstance(f, Atom):
            return [_state_holds(f.expr, letter) for letter in word]
        if isinstance(f, BoolConst):
            return [f.value] * n
        if isinstance(f, Not):
            return [not v for v in values(f.operand)]
        if isinstance(f, (Next, Eventually, Globally)):
            a = values(f.operand)
            if isinstance(f, Next):
                return [a[succ[i]] for i in range(n)]
            if isinstance(f, Eventually):
                return fixpoint(False, lambda v, i: a[i] or v[succ[i]])
            return fixpoint(True, lambda v, i: a[i] and v[succ[i]])
        a, b = values(f.left), values(f.right)
        pointwise = {And: lambda x, y: x and y, Or: lambda x, y: x or y,
                     Implies: lambda x, y: not x or y, Iff: lambda x, y: x == y,
                     Xor: lambda x, y: x != y}
        if type(f) in pointwise:
            return [pointwise[type(f)](x, y) for x, y in zip(a, b)]
        until = lambda v, i: b[i] or (a[i] and v[succ[i]])  # noqa: E731
        release = lambda v, i: b[i] and (a[i] or v[succ[i]])  # noqa: E731
        equation, start = {Until: (until, False), WeakUntil: (until, True),
                           Release: (release, True), StrongRelease: (release, False)}[type(f)]
        return fixpoint(start, equation)

    return values(formula)[0]


def _state_holds(expr: Expr, letter: Letter) -> bool:
    """A Boolean PRISM expression on a letter: connectives evaluated, any other expression
    is an atomic proposition named by its text."""
    if isinstance(expr, Literal):
        return bool(expr.value)
    if isinstance(expr, Unary) and expr.op == "!":
        return not _state_holds(expr.operand, letter)
    if isinstance(expr, Binary) and expr.op in ("&", "|", "=>", "<=>"):
        x, y = _state_holds(expr.left, letter), _state_holds(expr.right, letter)
        return {"&": x and y, "|": x or y, "=>": not x or y, "<=>": x == y}[expr.op]
    return show_expr(expr) in letter


def accepts(automaton: Automaton, prefix: Word, cycle: Word) -> bool:
    """Run the DPA on prefix . cycle^omega (LTL.md 5.2): read the prefix, then the cycle until
    a pair (state, position in the cycle) repeats; accept iff the least priority on the
    repeated part is even."""
    column = {letter: i for i, letter in enumerate(automaton.letters)}
    state = automaton.initial
    for letter in prefix:
        state = automaton.step[state][column[letter]][0]
    seen: dict[tuple[int, int], int] = {}
    priorities: list[int] = []
    position = 0
    while (state, position) not in seen:
        seen[state, position] = len(priorities)
        state, priority = automaton.step[state][column[cycle[position]]]
        priorities.append(priority)
        position = (position + 1) % len(cycle)
    return min(priorities[seen[state, position]:]) % 2 == 0


# ------------------------------------------------------------------- exact DPA equivalence


def difference(a: Automaton, b: Automaton) -> tuple[list[Letter], list[Letter]] | None:
    """A lasso in L(a) minus L(b), or None (LTL.md 5.4).  Both are complete DPAs over the same
    letters.  For each even priority pa of a and odd pb of b, keep the reachable product edges
    whose a-priority is >= pa and b-priority >= pb; a strongly connected part with an edge of
    a-priority pa and one of b-priority pb carries a cycle through both: a accepts it, b not.
    """
    assert a.letters == b.letters
    index: dict[tuple[int, int], int] = {(a.initial, b.initial): 0}
    order = [(a.initial, b.initial)]
    edges: list[list[tuple[int, int, int]]] = []  # per state: (target, pa, pb) per letter
    for qa, qb in order:
        row = []
        for (ta, pa), (tb, pb) in zip(a.step[qa], b.step[qb]):
            target = index.setdefault((ta, tb), len(order))
            if target == len(order):
                order.append((ta, tb))
            row.append((target, pa, pb))
        edges.append(row)
    for pa in sorted(p for p in a.priorities() if p % 2 == 0):
        for pb in sorted(p for p in b.priorities() if p % 2 == 1):
            kept = [[(k, t) for k, (t, x, y) in enumerate(row) if x >= pa and y >= pb]
                    for row in edges]
            component = strongly_connected_components([[t for _, t in row] for row in kept])
            for scc in set(component):
                inside = [(s, k, t) for s, row in enumerate(kept) for k, t in row
                          if component[s] == component[t] == scc]
                first = next(((s, k, t) for s, k, t in inside if edges[s][k][1] == pa), None)
                second = next(((s, k, t) for s, k, t in inside if edges[s][k][2] == pb), None)
                if first and second:
                    return _lasso(a.letters, edges, kept, first, second)
    return None


def _lasso(letters, edges, kept, first, second) -> tuple[list[Letter], list[Letter]]:
    """A path to the source of ``first``, then a cycle through ``first`` and ``second``
    inside the kept edges."""
    def path(source: int, target: int, allowed) -> list[int]:
        back = {source: None}
        queue = deque([source])
        while target not in back:
            s = queue.popleft()
            for k, t in allowed(s):
                if t not in back:
                    back[t] = (s, k)
                    queue.append(t)
        steps = []
        while back[target] is not None:
            target, k = back[target]
            steps.append(k)
        return steps[::-1]

    everything = lambda s: [(k, t) for k, (t, _, _) in enumerate(edges[s])]  # noqa: E731
    inside = lambda s: kept[s]  # noqa: E731
    (s1, k1, t1), (s2, k2, t2) = first, second
    prefix = path(0, s1, everything)
    cycle = [k1] + path(t1, s2, inside) + [k2] + path(t2, s1, inside)
    return [letters[k] for k in prefix], [letters[k] for k in cycle]


def complement(a: Automaton) -> Automaton:
    """The complement of a complete DPA: every priority plus one."""
    return Automaton(a.aps, a.letters, a.initial,
                     tuple(tuple((t, p + 1) for t, p in row) for row in a.step), a.names)


def assert_equivalent(ours: Automaton, other: Automaton, formula: Formula) -> None:
    """Same language, or fail with a counterexample lasso and the oracle's verdict."""
    for x, y, what in ((ours, other, "ours accepts, the other rejects"),
                       (other, ours, "the other accepts, ours rejects")):
        lasso = difference(x, y)
        if lasso is not None:
            prefix, cycle = lasso
            pytest.fail(f"{show(formula)}: {what} {_word(prefix, cycle)}; the lasso evaluator "
                        f"says {holds(formula, prefix, cycle)}")


def _word(prefix: Word, cycle: Word) -> str:
    letter = lambda x: "{" + ",".join(sorted(x)) + "}"  # noqa: E731
    return " ".join(map(letter, prefix)) + " (" + " ".join(map(letter, cycle)) + ")^w"


# -------------------------------------------------------------------------------- helpers

POS = Pos(1, 1)


def label(name: str) -> Atom:
    return Atom(LabelRef(name, POS))


def is_complete_dpa(a: Automaton) -> bool:
    return (0 <= a.initial < a.num_states and a.num_states == len(a.step)
            and all(len(row) == len(a.letters) and all(0 <= t < a.num_states and p >= 0
                                                        for t, p in row) for row in a.step))


def lassos(letters: Sequence[Letter], length: int):
    """Every lasso u v^omega with |u| + |v| <= length."""
    for n in range(1, length + 1):
        for word in itertools.product(letters, repeat=n):
            for loop in range(n):
                yield list(word[:loop]), list(word[loop:])


def formulas(aps: Sequence[str], max_leaves: int) -> st.SearchStrategy[Formula]:
    """Random LTL trees over the labels ``aps``, with every operator and constants."""
    leaves = st.one_of(st.sampled_from(aps).map(label),
                       st.sampled_from(aps).map(label),
                       st.booleans().map(lambda value: BoolConst(value, POS)))

    def extend(children: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
        unary = st.tuples(st.sampled_from([Not, Next, Eventually, Globally]), children)
        binary = st.tuples(st.sampled_from([And, Or, Implies, Iff, Xor, Until, WeakUntil,
                                            Release, StrongRelease]), children, children)
        return st.one_of(unary.map(lambda t: t[0](t[1], POS)),
                         binary.map(lambda t: t[0](t[1], t[2], POS)))

    return st.recursive(leaves, extend, max_leaves=max_leaves)


# ------------------------------------------------------------------------- parse_ltl (Spot)


@pytest.mark.parametrize("text, expected", [
    ('"a" -> "b"', '("a" => "b")'),
    ('F "a" -> G "b"', '(F ("a" => (G "b")))'),
    ('(F "a") <-> (G "b")', '((F "a") <=> (G "b"))'),
    ('(F "a") xor (G "b") | "c"', '(((F "a") xor (G "b")) | "c")'),
    ('"a" xor "b"', '!("a" <=> "b")'),
    ('"a" & "b" xor "c"', '!(("a" & "b") <=> "c")'),
    ('"a" M "b"', '("a" M "b")'),
    ('"a" M X "b"', '("a" M (X "b"))'),
    ('[] <> "a"', '(G (F "a"))'),
    ('<>[] x=3', '(F (G (x = 3)))'),
    ('true U "a"', '(true U "a")'),
    ('G F a', '(G (F a))'),
    ('G "a" & F "b"', '(G ("a" & (F "b")))'),
    ('"a" U "b"', '("a" U "b")'),
    ('// comment\n F "a"', '(F "a")'),
])
def test_parse_ltl(text: str, expected: str) -> None:
    assert show(parse_ltl(text)) == expected


@pytest.mark.parametrize("cls, text", [(Xor, '"b" xor X "a"'), (StrongRelease, '"b" M "a"'),
                                       (Implies, '"b" -> X "a"'), (Iff, '"b" <-> X "a"'),
                                       (Globally, '[] "a"'), (Eventually, '<> "a"')])
def test_parse_ltl_nodes(cls: type, text: str) -> None:
    assert type(parse_ltl(text)) is cls


@pytest.mark.parametrize("text, expected", [
    ('P=? [F "a"]', "<--ltl>:1:1: expected '!', '(', '-', '<>', 'F', 'G', 'X', '[]', 'false', "
                    "'max', 'min', 'true', a name, a number or a quoted name (\"goal\"), "
                    "found 'P'"),
    ('"a" U "b" U "c"', "<--ltl>:1:11: expected end of input, found 'U'"),
    ('F<=3 "a"', "<--ltl>:1:2: step-bounded temporal operators ('F<=k') are not supported; "
                 "almost-sure objectives are unbounded"),
])
def test_parse_ltl_errors(text: str, expected: str) -> None:
    with pytest.raises(InputError) as info:
        parse_ltl(text)
    assert str(info.value) == expected


def test_parse_ltl_error_names_the_file() -> None:
    with pytest.raises(InputError) as info:
        parse_ltl('F (', "spec.ltl")
    assert str(info.value).startswith("spec.ltl:1:4: expected")


# --------------------------------------------------------------------------------- atoms


def test_atoms_are_the_elementary_state_formulas() -> None:
    formula = parse_ltl('G (x=3 & !"bad" -> F("goal" | y>1)) & F "bad"')
    assert atoms(formula) == ("(x = 3)", '"bad"', '"goal"', "(y > 1)")
    expressions = atom_expressions(formula)
    assert expressions['"goal"'] == LabelRef("goal", Pos(1, 22))
    assert isinstance(expressions["(x = 3)"], Binary)
    assert atoms(parse_ltl("F b & true")) == ("b",) and atom_expressions(
        parse_ltl("F b"))["b"] == Name("b", Pos(1, 3))


def test_default_alphabet_and_given_letters() -> None:
    formula = parse_ltl('F "t"')
    full = translate(formula)
    assert full.aps == ('"t"',) and full.letters == all_letters(['"t"'])
    letters = (frozenset({'"t"', "other"}), frozenset({"other"}))
    a = translate(formula, letters)
    assert a.letters == letters and is_complete_dpa(a)
    assert accepts(a, [], [letters[0]]) and not accepts(a, [], [letters[1]])
    only = translate(formula, [frozenset()])
    assert only.num_states == 1 and only.priorities() == {1}


# ------------------------------------------------------------------- formulas and classes


def node(text: str) -> nnf.Node:
    return nnf.to_nnf(parse_ltl(text))


@pytest.mark.parametrize("text, expected", [
    ('!("a" U "b")', '!"a" R !"b"'),
    ('!("a" W "b")', '!"a" M !"b"'),
    ('!("a" M "b")', '!"a" W !"b"'),
    ('!X F "a"', 'X G !"a"'),
    ('!("a" -> G "b")', '"a" & F !"b"'),
    ('"a" <-> X "b"', '("a" & X "b") | (!"a" & X !"b")'),
    ('!(x=1 & !"g" | "h")', '(!(x = 1) | "g") & !"h"'),
    ('"a" & !"a"', "false"),
    ('true U "a"', 'F "a"'),
    ('"a" W false', 'G "a"'),
    ('false R "a"', 'G "a"'),
    ('"a" M true', 'F "a"'),
    ('(F F "a") | G G "b"', 'F "a" | G "b"'),
    ('G F G "a"', 'F G "a"'),
    ('X G F "a"', 'G F "a"'),
    ('"a" U F "b"', 'F "b"'),
    ('"a" R (F G "b")', 'F G "b"'),
])
def test_negation_normal_form(text: str, expected: str) -> None:
    assert nnf.show(node(text)) == expected


def test_nodes_are_interned() -> None:
    assert node('F ("a" & "b")') is node('F ("b" & "a")')
    assert nnf.negate(nnf.negate(node('"a" U G "b"'))) is node('"a" U G "b"')


def test_after_function() -> None:
    a, b = frozenset({'"a"'}), frozenset({'"b"'})
    phi = node('"a" U G "b"')
    assert after.step(phi, a) is phi
    assert nnf.show(after.step(phi, b)) == 'G "b"'
    assert nnf.show(after.step(phi, a | b)) == 'G "b" | ("a" U G "b")'
    assert after.step(node('X X "a"'), b) is node('X "a"')
    assert after.step(node('"a" M "b"'), a | b) is nnf.TRUE


def test_canonical_forms_are_unique() -> None:
    fa, fb, gc = (node(t) for t in ('F "a"', 'F "b"', 'G "c"'))
    assert after.canonical(nnf.conj(nnf.disj(fa, fb), fa)) is fa
    assert after.canonical(nnf.conj(nnf.disj(fa, fb), nnf.disj(fa, gc))) is \
        after.canonical(nnf.disj(fa, nnf.conj(fb, gc)))
    assert after.canonical(nnf.disj(fa, nnf.conj(fa, gc))) is fa
    table = after.truth_table(nnf.disj(fa, fb), (fa, fb))
    assert table == 0b1110


@pytest.mark.parametrize("text, kind", [
    ('F "t"', "CoSafety"), ('G "l"', "Safety"), ('!("o1" | "o2") U "t"', "CoSafety"),
    ('G F "a"', "InfinitelyOften"), ('X G F "a"', "InfinitelyOften"),
    ('F G "a"', "AlmostAlways"), ('G ("r" -> F "g")', "Breakpoint"),
    ('F ("a" & G "b")', "Breakpoint"), ('"a" U G "b"', "MasterMonitor"),
    ('G (F "a" | X G "b")', "MasterMonitor"),
])
def test_leaf_kinds(text: str, kind: str) -> None:
    tree = monitors.decompose(node(text), master.MasterMonitor)
    assert isinstance(tree, monitors.Leaf) and type(tree.monitor).__name__ == kind


def test_decomposition_merges_leaves_of_one_kind() -> None:
    tree = monitors.decompose(node('((G F "a") & (G F "d") & (F G !"b") & (F G !"c"))'),
                              master.MasterMonitor)
    assert isinstance(tree, monitors.Junction)
    kinds = sorted(type(child.monitor).__name__ for child in tree.children)
    assert kinds == ["AlmostAlways", "InfinitelyOften", "InfinitelyOften"]
    merged = monitors.decompose(node('(F "a") & (F "b") & (G "c") & (G "d")'),
                                master.MasterMonitor)
    assert sorted(type(c.monitor).__name__ for c in merged.children) == ["CoSafety", "Safety"]


def test_advice_functions() -> None:
    """f[X]nu and f[Y]mu (J. ACM 2020), and the G-scoped fixpoints the pairs come from."""
    phi = node('G ((F "a") | ("b" U "c"))')
    fa, bc = node('F "a"'), node('"b" U "c"')
    assert master.weaken(phi, frozenset({fa})) is nnf.TRUE
    assert master.weaken(phi, frozenset({bc})) is node('G ("b" W "c")')
    assert master.weaken(phi, frozenset()) is nnf.FALSE
    assert master.weaken(node('"a" M "b"'), frozenset({node('"a" M "b"')})) is node('"a" R "b"')
    psi, gb = node('"a" W X G "b"'), node('G "b"')
    assert master.strengthen(psi, frozenset({gb})) is nnf.TRUE
    assert master.strengthen(psi, frozenset()) is nnf.FALSE
    assert master.strengthen(psi, frozenset({psi})) is nnf.TRUE
    assert master.strengthen(node('"a" R "b"'), frozenset()) is node('"a" M "b"')
    assert master.scoped_fixpoints(node('F G "a"')) == ()
    assert set(master.scoped_fixpoints(phi)) == {fa, bc}
    assert set(master.scoped_fixpoints(node('G F ("a" U ("b" R "c"))'))) == \
        {node('F ("a" U ("b" R "c"))'), node('"a" U ("b" R "c")'), node('"b" R "c"')}


# ----------------------------------------------------------------- automata vs the oracle

SEED = {  # name -> (formula, our states, Spot's transition-based DPA states, LTL.md 2.2)
    "reach": ('F "t"', 2, 2),
    "safety": ('G "l"', 2, 2),
    "reach_avoid": ('!("o1" | "o2") U "t"', 3, 3),
    "sequencing": ('F ("s1" & (F ("s2" & (F "s3"))))', 4, 4),
    "seq_avoid_hallway": ('(!"c" U "a") & (F ("a" & (F ("b" & (F "d"))))) & (G !"c")', 5, 5),
    "coverage": ('(F "a") & (F "b") & (F "c")', 8, 8),
    "recurrence": ('(G F "a") & (G F "c")', 2, 2),
    "recurrence_avoid": ('(G F "a") & (G F "d") & (F G !"b") & (F G !"c")', 2, 2),
    "response": ('G ("r" -> F "g")', 2, 2),
    "streett_fairness": ('((G F "a") -> (G F "b")) & ((G F "c") -> (G F "d"))', 2, 2),
}
"""The seed paper's objectives (formulas parenthesised so that PRISM's precedence reads them
as Spot does)."""


@pytest.mark.parametrize("name", sorted(SEED))
def test_seed_objective_sizes(name: str) -> None:
    text, ours, spot_states = SEED[name]
    a = translate(parse_ltl(text))
    assert is_complete_dpa(a)
    assert a.num_states == ours <= spot_states + 1


@pytest.mark.parametrize("name", sorted(SEED))
def test_seed_objectives_on_every_short_lasso(name: str) -> None:
    formula = parse_ltl(SEED[name][0])
    a = translate(formula)
    letters = a.letters if len(a.aps) <= 2 else a.letters[::3]
    for prefix, cycle in lassos(letters, 3 if len(a.aps) <= 3 else 2):
        assert accepts(a, prefix, cycle) == holds(formula, prefix, cycle), \
            f"{name}: {_word(prefix, cycle)}"


MIXED = ['"a" U G "b"', 'G ("a" | F G "b")', '("a" U "b") W X G "c"', 'F ("a" M G F "b")',
         '(G F "a") xor (F G "b")', 'X ("a" R F ("b" & X G "a"))', 'G ("a" -> X ("b" U "a"))',
         '("a" W "b") U ("b" M X "a")', 'F G ("a" | X G F "b")', 'G (F "a" & F !"a")']
"""Formulas outside phase 1 (phase 2, the Master Theorem) and mixtures."""


@pytest.mark.parametrize("text", MIXED)
def test_phase2_formulas_on_every_lasso_up_to_length_4(text: str) -> None:
    formula = parse_ltl(text)
    a = translate(formula)
    assert is_complete_dpa(a)
    for prefix, cycle in lassos(a.letters, 4):
        assert accepts(a, prefix, cycle) == holds(formula, prefix, cycle), _word(prefix, cycle)


@pytest.mark.parametrize("text", MIXED + [SEED[name][0] for name in sorted(SEED)])
def test_negation_gives_the_complement(text: str) -> None:
    formula = parse_ltl(text)
    assert_equivalent(translate(Not(formula, POS)), complement(translate(formula)),
                      Not(formula, POS))


def test_equivalent_rewritings_give_equivalent_automata() -> None:
    pairs = [('"a" U "b"', '("a" W "b") & F "b"'), ('"a" R "b"', '!(!"a" U !"b")'),
             ('"a" M "b"', '"b" U ("a" & "b")'), ('G F ("a" & X "b")', 'G F ("a" & X "b") | false'),
             ('F G "a"', '!G F !"a"'), ('X F G "a"', 'F G "a"')]
    for left, right in pairs:
        letters = all_letters(['"a"', '"b"'])
        assert_equivalent(translate(parse_ltl(left), letters), translate(parse_ltl(right), letters),
                          parse_ltl(left))


def test_state_formulas_with_prism_expressions() -> None:
    formula = parse_ltl('G (x=1 -> F (y>2 & !b))')
    a = translate(formula)
    assert a.aps == ("(x = 1)", "(y > 2)", "b")
    for prefix, cycle in lassos(a.letters, 2):
        assert accepts(a, prefix, cycle) == holds(formula, prefix, cycle)


SETTINGS = settings(max_examples=2000, deadline=None, derandomize=True)


def _random_lassos(letters: Sequence[Letter], seed: int, count: int) -> list:
    """``count`` lassos u v^omega with |u| <= 4 and 1 <= |v| <= 4, from a seeded generator
    (drawing them through hypothesis would cost more than the translation)."""
    rng = random.Random(seed)
    return [([rng.choice(letters) for _ in range(rng.randint(0, 4))],
             [rng.choice(letters) for _ in range(rng.randint(1, 4))]) for _ in range(count)]


def _check_on_lassos(formula: Formula, aps: Sequence[str], seed: int, count: int) -> None:
    letters = all_letters([f'"{ap}"' for ap in aps])
    a = translate(formula, letters)
    assert is_complete_dpa(a)
    for prefix, cycle in _random_lassos(letters, seed, count):
        assert accepts(a, prefix, cycle) == holds(formula, prefix, cycle), \
            f"{show(formula)} on {_word(prefix, cycle)}"


@SETTINGS
@given(formulas(["a", "b"], max_leaves=5), st.integers(0, 2**32))
def test_random_formulas_two_aps(formula: Formula, seed: int) -> None:
    _check_on_lassos(formula, ["a", "b"], seed, 30)


@SETTINGS
@given(formulas(["a", "b", "c"], max_leaves=5), st.integers(0, 2**32))
def test_random_formulas_three_aps(formula: Formula, seed: int) -> None:
    _check_on_lassos(formula, ["a", "b", "c"], seed, 30)


@pytest.mark.slow
@settings(max_examples=20000, deadline=None, derandomize=True)
@given(formulas(["a", "b", "c"], max_leaves=8), st.integers(0, 2**32))
def test_random_formulas_large_sweep(formula: Formula, seed: int) -> None:
    _check_on_lassos(formula, ["a", "b", "c"], seed, 100)


# ------------------------------------------------------------------- golden files and Spot

GOLDEN = "hoa/generated-spot-2.13"


@pytest.mark.parametrize("name", sorted(SEED))
def test_seed_objectives_equal_spot_golden_files(name: str, external_models: Path) -> None:
    """Our DPA vs Spot's (LTL.md 5.6), read by frontend.automata.hoa; the files name the APs
    without quotes, so the formula is read with PRISM names instead of labels."""
    formula = parse_ltl(SEED[name][0].replace('"', ""))
    ours = translate(formula)
    for kind in ("tba", "sba"):
        golden = to_parity(read_hoa(external_models / GOLDEN / f"{name}-{kind}-dpa-minEven.hoa"),
                           ours.letters)
        assert_equivalent(ours, golden, formula)


def _from_spot(spot, f, labels: bool = False) -> Formula:
    """A Spot formula as an LTL tree of frontend.props (APs as PRISM names, or labels)."""
    kind = f.kind()
    children = [_from_spot(spot, child, labels) for child in f]
    if kind in (spot.op_tt, spot.op_ff):
        return BoolConst(kind == spot.op_tt, POS)
    if kind == spot.op_ap:
        return Atom(LabelRef(f.ap_name(), POS) if labels else Name(f.ap_name(), POS))
    unary = {spot.op_Not: Not, spot.op_X: Next, spot.op_F: Eventually, spot.op_G: Globally}
    if kind in unary:
        return unary[kind](children[0], POS)
    binary = {spot.op_U: Until, spot.op_W: WeakUntil, spot.op_R: Release, spot.op_M: StrongRelease,
              spot.op_Implies: Implies, spot.op_Equiv: Iff, spot.op_Xor: Xor,
              spot.op_And: And, spot.op_Or: Or}
    result = children[0]
    for child in children[1:]:  # And / Or are n-ary in Spot
        result = binary[kind](result, child, POS)
    return result


def _spot_dpa(spot, text: str, aps: Sequence[str], letters: Sequence[Letter]) -> Automaton:
    """Spot's colored min-even DPA for ``text``, read letter by letter into an Automaton."""
    import buddy
    a = spot.translate(spot.formula(text), "deterministic", "parity min even", "complete",
                       "colored")
    cubes = [spot.formula_to_bdd(spot.formula(" & ".join(ap if ap in letter else f"!{ap}"
                                                         for ap in aps) or "1"),
                                 a.get_dict(), a) for letter in letters]
    step = []
    for q in range(a.num_states()):
        row = []
        for cube in cubes:
            edge = next(e for e in a.out(q) if (e.cond & cube) != buddy.bddfalse)
            row.append((edge.dst, list(edge.acc.sets())[0]))
        step.append(tuple(row))
    return Automaton(tuple(aps), tuple(letters), a.get_init_state_number(), tuple(step))


def _randltl(spot, count: int, seed: int, size: int) -> list[str]:
    """``count`` random formulas over p0, p1, p2 as text (Spot mutates formula objects that
    it translates, so only text is kept)."""
    return [str(f) for f in spot.randltl(3, count, seed=seed, tree_size=size)]


def test_random_spot_formulas_are_equivalent_to_spot() -> None:
    """Every formula of randltl is translated (phase 2 where needed) and has Spot's language:
    exact product check against Spot's DPA (with a counterexample) and spot.are_equivalent on
    our automaton written as HOA."""
    spot = pytest.importorskip("spot")
    aps = ["p0", "p1", "p2"]
    letters = all_letters(aps)
    phase2 = 0
    for text in _randltl(spot, 300, seed=7, size=15):
        formula = _from_spot(spot, spot.formula(text))
        tree = monitors.decompose(nnf.to_nnf(formula), master.MasterMonitor)
        phase2 += any(isinstance(m, master.MasterMonitor) for m in _monitors(tree))
        ours = translate(formula, letters)
        assert_equivalent(ours, _spot_dpa(spot, text, aps, letters), formula)
        assert spot.are_equivalent(spot.automaton(write_hoa(ours)), spot.formula(text)), text
    assert phase2 >= 30


def _monitors(tree: monitors.Tree) -> list[monitors.Monitor]:
    if isinstance(tree, monitors.Leaf):
        return [tree.monitor]
    return [m for child in tree.children for m in _monitors(child)]


@pytest.mark.slow
def test_large_random_spot_formulas_are_equivalent_to_spot() -> None:
    spot = pytest.importorskip("spot")
    aps = ["p0", "p1", "p2"]
    letters = all_letters(aps)
    for text in _randltl(spot, 300, seed=11, size=20) + _randltl(spot, 1500, seed=3, size=12):
        formula = _from_spot(spot, spot.formula(text))
        assert_equivalent(translate(formula, letters), _spot_dpa(spot, text, aps, letters),
                          formula)


@pytest.mark.parametrize("name", sorted(SEED))
def test_seed_objectives_against_spot(name: str) -> None:
    """At most one state more than Spot, and the same language."""
    spot = pytest.importorskip("spot")
    text = SEED[name][0].replace('"', "")
    ours = translate(parse_ltl(text))
    theirs = _spot_dpa(spot, text, ours.aps, ours.letters)
    assert ours.num_states <= theirs.num_states + 1
    assert theirs.num_states == SEED[name][2]
    assert_equivalent(ours, theirs, parse_ltl(text))


def test_hoa_exchange_with_spot() -> None:
    """Our HOA read by Spot, and Spot's HOA read by us, on 200 random formulas: ours over the
    labels "p0", "p1", "p2" (named p0, p1, p2 in the HOA) equivalent to the formula by Spot's
    check; Spot's read by us equal in language to our own translation (and, written back,
    equivalent by Spot's check)."""
    spot = pytest.importorskip("spot")
    labelled = all_letters(('"p0"', '"p1"', '"p2"'))
    for text in _randltl(spot, 200, seed=16, size=12):
        ours = translate(_from_spot(spot, spot.formula(text), labels=True), labelled)
        hoa = write_hoa(ours, text)
        assert '\\"' not in hoa.split("--BODY--")[0].split("\n", 2)[2], text
        assert spot.are_equivalent(spot.automaton(hoa), spot.formula(text)), text
        theirs = spot.translate(spot.formula(text), "deterministic", "parity min even",
                                "complete").to_str("hoa")
        el = parse_hoa(theirs, "<spot>")
        back = to_parity(el, all_letters(el.aps))
        assert spot.are_equivalent(spot.automaton(write_hoa(back)), spot.formula(text)), text
        formula = _from_spot(spot, spot.formula(text))
        if set(el.aps) == set(atoms(formula)):  # Spot keeps every proposition
            assert_equivalent(translate(formula, all_letters(el.aps)), back, formula)


def test_hoa_names_expression_atoms() -> None:
    formula = parse_ltl('(G F (x = 1)) & (F "p0") & (F p1) & (G (y > 2))')
    hoa = write_hoa(translate(formula))
    assert hoa.splitlines()[3:7] == [
        'AP: 4 "p2" "p0" "p1" "p3"', "/* p2 = (x = 1) */", "/* p3 = (y > 2) */",
        "acc-name: parity min even 2"]
