"""Tests of the property parser (frontend/props.py): real property files, precedence, the LTL
tree, named properties and selection, error messages, and fuzzing."""

from __future__ import annotations

import io
import logging
from pathlib import Path

import lark
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from almostsure.frontend.errors import InputError
from almostsure.frontend.prism_ast import Binary, Constant, LabelRef, Literal, Name, Pos
from almostsure.frontend.props import (GRAMMAR, And, Atom, BoolConst, Eventually, Formula, Globally, Iff,
                            Implies, Next, Not, Or, Property, Release, Until, WeakUntil,
                            parse_properties, parse_property, read_properties, select_property,
                            show)


def shown(text: str) -> str:
    """The path formula of ``P>=1 [text]``, fully parenthesised."""
    prop = parse_property(f"P>=1 [ {text} ]")
    assert prop.path is not None
    return show(prop.path)


def error_of(text: str, parse=parse_property) -> str:
    with pytest.raises(InputError) as info:
        parse(text)
    return str(info.value)


# ------------------------------------------------------------------------- real property files

# (file, index) -> (kind, operator, bound, shown path); every property of every file is listed
REAL: dict[tuple[str, int], tuple[str, str | None, tuple | None, str | None]] = {
    ("prism-examples-pomdps/crypt/crypt.props", 1): ("P", "min", ("=?",), "(F (correct = 1))"),
    ("prism-examples-pomdps/crypt/crypt.props", 2): ("P", "max", ("=?",), "(F (correct = 1))"),
    ("prism-examples-pomdps/gridworld/grid.props", 1): ("R", "min", ("=?",), '(F "target")'),
    ("prism-examples-pomdps/gridworld/grid_bounded.props", 1):
        ("P", "max", ("=?",), '(F "target")'),
    ("prism-examples-pomdps/simple/guess-multi.props", 1): ("P", "max", ("=?",), '(F "correct")'),
    ("prism-examples-pomdps/simple/guess-multi.props", 2): ("R", "min", ("=?",), '(F "correct")'),
    ("prism-examples-pomdps/simple/guess.props", 1): ("P", "max", ("=?",), '(F "correct")'),
    ("prism-examples-pomdps/simple/maze.props", 1): ("R", "min", ("=?",), '(F "target")'),
    ("prism-tests-pomdps/3x3grid.prism.props", 1): ("R", "min", ("=?",), "(F (o = 2))"),
    ("prism-tests-pomdps/3x3grid_bounded.prism.props", 1): ("P", "max", ("=?",), "(F (o = 2))"),
    ("prism-tests-pomdps/crypt3.prism.props", 1): ("P", "min", ("=?",), "(F (correct = 1))"),
    ("prism-tests-pomdps/crypt3.prism.props", 2): ("P", "max", ("=?",), "(F (correct = 1))"),
    ("prism-tests-pomdps/guess-multi.prism.props", 1): ("P", "max", ("=?",), '(F "correct")'),
    ("prism-tests-pomdps/guess-multi.prism.props", 2): ("R", "min", ("=?",), '(F "correct")'),
    ("prism-tests-pomdps/guess.prism.props", 1): ("P", "max", ("=?",), '(F "correct")'),
    ("prism-tests-pomdps/maze.prism.props", 1): ("R", "min", ("=?",), '(F "target")'),
    ("prism-tests-pomdps/maze2.prism.props", 1): ("R", "min", ("=?",), '(F "target")'),
    ("prism-tests-pomdps/mdp_simple.prism.props", 1): ("P", "max", ("=?",), "(F (t = 1))"),
    ("prism-tests-pomdps/mdp_simple.prism.props", 2): ("P", "min", ("=?",), "(F (t = 1))"),
    ("prism-tests-pomdps/mdp_simple.prism.props", 3): ("filter", None, None, None),
    ("prism-tests-pomdps/mdp_simple.prism.props", 4):
        ("P", "max", ("=?",), "((s <= 2) U (t = 1))"),
    ("prism-tests-pomdps/mdp_simple.prism.props", 5): ("R", "max", ("=?",), "(F (t > 0))"),
    ("prism-tests-pomdps/mdp_simple.prism.props", 6): ("filter", None, None, None),
    ("prism-tests-pomdps/mdp_simple.prism.props", 7): ("R", "min", ("=?",), "(F (t > 0))"),
    ("prism-tests-pomdps/nonobs-target.prism.props", 1): ("P", "max", ("=?",), "(F (o = 2))"),
    ("prism-tests-pomdps/nonobs-target.prism.props", 2):
        ("P", "max", ("=?",), "(F ((o >= 2) & (s = 2)))"),
}
NETWORK = "(F (((sched = 0) & (t = (T - 1))) & (k = (K - 1))))"
for _file, _operators in {
        "prism-examples-pomdps/network/network.props": ("min", "max"),
        "prism-examples-pomdps/network/network_priorities.props": ("min", "max", "max"),
        "prism-tests-pomdps/network2.prism.props": ("min", "max"),
        "prism-tests-pomdps/network2_noidle.prism.props": ("min", "max"),
        "prism-tests-pomdps/network2_priorities.prism.props": ("min", "max", "max"),
        "prism-tests-pomdps/network2_priorities_noidle.prism.props": ("min", "max", "max")}.items():
    for _index, _operator in enumerate(_operators, start=1):
        REAL[(_file, _index)] = ("R", _operator, ("=?",), NETWORK)


def test_every_real_property_file_parses_as_listed(external_models: Path) -> None:
    files = sorted(external_models.rglob("*.props"))
    assert len(files) == 21
    found = {}
    for path in files:
        for index, prop in enumerate(read_properties(path), start=1):
            key = (path.relative_to(external_models).as_posix(), index)
            found[key] = (prop.kind, prop.operator, prop.bound,
                          None if prop.path is None else show(prop.path))
    assert found == REAL


def test_real_property_positions_and_text(external_models: Path) -> None:
    props = read_properties(external_models / "prism-tests-pomdps/mdp_simple.prism.props")
    assert [p.text for p in props][2:4] == ["filter(state, Pmin=? [ F t=1 ], s=2&t=0)",
                                            "Pmax=? [ s<=2 U t=1 ]"]
    assert [p.pos for p in props][:2] == [Pos(2, 1), Pos(5, 1)]
    assert all(p.file.endswith("mdp_simple.prism.props") and p.name is None for p in props)


@pytest.mark.parametrize("text, expected", [
    ('Pmax=? ["notbad" U "goal"]', '("notbad" U "goal")'),  # gridstorm-cav21/SOURCES.md
    ('Pmax=? [!"bad" U "goal"]', '(!"bad" U "goal")'),     # storm-testfiles-pomdp/SOURCES.md
])
def test_cav21_properties(text: str, expected: str) -> None:
    prop = parse_property(text)
    assert (prop.kind, prop.operator, prop.bound, show(prop.path)) == \
        ("P", "max", ("=?",), expected)


# ---------------------------------------------------------------------- precedence and shape


@pytest.mark.parametrize("text, expected", [
    ('G "a" & F "b"', '(G ("a" & (F "b")))'),
    ('"a" & F "b" | "c"', '("a" & (F ("b" | "c")))'),
    ('(F "a") & (G "b")', '((F "a") & (G "b"))'),
    ('F "a" => G "b"', '(F ("a" => (G "b")))'),
    ('G F "a"', '(G (F "a"))'),
    ('X X "a"', '(X (X "a"))'),
    ('!F "a"', '(!(F "a"))'),
    ('!G "a" | "b"', '(!(G ("a" | "b")))'),
    ('F "a" U "b"', '((F "a") U "b")'),
    ('"a" U F "b"', '("a" U (F "b"))'),
    ('"a" & "b" U "c" | "d"', '(("a" & "b") U ("c" | "d"))'),
    ('("a" U "b") U "c"', '(("a" U "b") U "c")'),
    ('"a" W "b"', '("a" W "b")'),
    ('"a" R X "b"', '("a" R (X "b"))'),
    ('F ("a" U "b") & "c"', '(F (("a" U "b") & "c"))'),
    ('("a" | "b") & F "c"', '(("a" | "b") & (F "c"))'),
    ('true U x=1', '(true U (x = 1))'),
    ('F false', '(F false)'),
    ('F s<=2 & t=1 | !b', '(F (((s <= 2) & (t = 1)) | !b))'),
    ('F x+y*2 < 3-z/4', '(F ((x + (y * 2)) < (3 - (z / 4))))'),
    ('F x-1-2 = -x', '(F (((x - 1) - 2) = -x))'),
    ('F a < b = c', '(F ((a < b) = c))'),
    ('F a => b => c', '(F (a => (b => c)))'),
    ('F a <=> b <=> c', '(F ((a <=> b) <=> c))'),
    ('F a | b & !c', '(F (a | (b & !c)))'),
    ('F c ? x=1 : y=2', '(F (c ? (x = 1) : (y = 2)))'),
    ('F (x+1)=2', '(F ((x + 1) = 2))'),
    ('F min(x, 2) >= max(y, 1, z) & mod(x, 2) = 0', '(F ((min(x, 2) >= max(y, 1, z)) & '
                                                    '(mod(x, 2) = 0)))'),
    ('F x >= 0.5 & y = 1e-3 & z = .5', '(F (((x >= 0.5) & (y = 0.001)) & (z = 0.5)))'),
])
def test_precedence(text: str, expected: str) -> None:
    assert shown(text) == expected


def test_tree_of_globally_and_eventually() -> None:
    prop = parse_property('P>=1 [ G "a" & F "b" ]')
    assert prop.path == Globally(And(Atom(LabelRef("a", Pos(1, 10))),
                                     Eventually(Atom(LabelRef("b", Pos(1, 18))), Pos(1, 16)),
                                     Pos(1, 10)), Pos(1, 8))


def test_state_subformulas_are_single_atoms() -> None:
    prop = parse_property("Pmax=? [ F s<=2 & t=1 ]")
    assert isinstance(prop.path, Eventually)
    atom = prop.path.operand
    assert isinstance(atom, Atom) and atom.pos == Pos(1, 12)
    assert atom.expr == Binary("&", Binary("<=", Name("s", Pos(1, 12)), Literal(2, Pos(1, 15)),
                                           Pos(1, 12)),
                               Binary("=", Name("t", Pos(1, 19)), Literal(1, Pos(1, 21)),
                                      Pos(1, 19)), Pos(1, 12))
    assert parse_property('P=? [ true U "g" ]').path.left == BoolConst(True, Pos(1, 7))


@pytest.mark.parametrize("cls, text", [(Not, '!X "a"'), (Next, 'X "a"'), (Eventually, 'F "a"'),
                                       (Globally, 'G "a"'), (And, '"b" & X "a"'),
                                       (Or, '"b" | X "a"'), (Implies, '"b" => X "a"'),
                                       (Iff, '"b" <=> X "a"'), (Until, '"b" U "a"'),
                                       (WeakUntil, '"b" W "a"'), (Release, '"b" R "a"')])
def test_every_ltl_node(cls: type, text: str) -> None:
    assert type(parse_property(f"P=? [{text}]").path) is cls


def test_grammar_has_no_lalr_conflicts() -> None:
    stream = io.StringIO()
    handler = logging.StreamHandler(stream)
    lark.logger.addHandler(handler)
    level = lark.logger.level
    lark.logger.setLevel(logging.DEBUG)
    try:
        lark.Lark(GRAMMAR, parser="lalr", start=["start", "single"], debug=True)
    finally:
        lark.logger.removeHandler(handler)
        lark.logger.setLevel(level)
    assert "conflict" not in stream.getvalue().lower()


# -------------------------------------------------------------------- operators and bounds


@pytest.mark.parametrize("text, expected", [
    ('Pmax=? [F "a"]', ("P", "max", ("=?",))),
    ('Pmin=? [F "a"]', ("P", "min", ("=?",))),
    ('P=? [F "a"]', ("P", None, ("=?",))),
    ('P max = ? [F "a"]', ("P", "max", ("=?",))),
    ('P min=? [F "a"]', ("P", "min", ("=?",))),
    ('P>=1 [F "a"]', ("P", None, (">=", 1.0))),
    ('Pmax>=1 [F "a"]', ("P", "max", (">=", 1.0))),
    ('P>0.99 [F "a"]', ("P", None, (">", 0.99))),
    ('P<=0 [F "a"]', ("P", None, ("<=", 0.0))),
    ('P<1e-3 [F "a"]', ("P", None, ("<", 0.001))),
    ('Rmin=? [F "a"]', ("R", "min", ("=?",))),
    ('Rmax=? [F "a"]', ("R", "max", ("=?",))),
    ('R=? [F "a"]', ("R", None, ("=?",))),
    ('R{"steps"}min=? [F "a"]', ("R", "min", ("=?",))),
    ('R{"steps"}<=3 [F "a"]', ("R", None, ("<=", 3.0))),
    ('filter(max, Pmax=? [F "a"], "init")', ("filter", None, None)),
    ('filter(forall, P>=1 [F "a"])', ("filter", None, None)),
    ('multi(Pmax=? [F "a"], R{"r"}min=? [F "b"])', ("multi", None, None)),
])
def test_operators_and_bounds(text: str, expected: tuple) -> None:
    prop = parse_property(text)
    assert (prop.kind, prop.operator, prop.bound) == expected
    assert (prop.path is None) == (prop.kind in ("filter", "multi"))


# ------------------------------------------------------------------- files, names, selection

FILE = '''// a properties file
const int K;
const double p = 0.5;  /* a block
comment */ "reach": Pmax=? [ "notbad" U "goal" ];;
P>=1 [ F x=K ]
"safe": Pmax>=1 [ G !"bad" ]
filter(state, Pmin=? [ F "goal" ], "init")'''


def test_file_with_constants_names_comments_and_separators() -> None:
    props = parse_properties(FILE, "f.props")
    assert [(p.name, p.text, p.pos) for p in props] == [
        ("reach", '"reach": Pmax=? [ "notbad" U "goal" ]', Pos(4, 12)),
        (None, "P>=1 [ F x=K ]", Pos(5, 1)),
        ("safe", '"safe": Pmax>=1 [ G !"bad" ]', Pos(6, 1)),
        (None, 'filter(state, Pmin=? [ F "goal" ], "init")', Pos(7, 1))]
    constants = (Constant("K", "int", None, Pos(2, 1)),
                 Constant("p", "double", Literal(0.5, Pos(3, 18)), Pos(3, 1)))
    assert all(p.constants == constants and p.file == "f.props" for p in props)


def test_untyped_constant_and_constant_expression() -> None:
    (prop,) = parse_properties("const N = 2*3; P=? [F x=N]")
    assert prop.constants == (Constant("N", None, Binary("*", Literal(2, Pos(1, 11)),
                                                         Literal(3, Pos(1, 13)), Pos(1, 11)),
                                       Pos(1, 1)),)


def test_read_properties_from_a_file(tmp_path: Path) -> None:
    path = tmp_path / "x.props"
    path.write_text(FILE, encoding="utf-8")
    assert [p.name for p in read_properties(path)] == ["reach", None, "safe", None]
    with pytest.raises(InputError) as info:
        read_properties(tmp_path / "missing.props")
    assert info.value.message == "cannot read file: No such file or directory"


@pytest.mark.parametrize("choice, expected", [("1", "reach"), ("3", "safe"), ("reach", "reach"),
                                              ('"safe"', "safe"), (" 2 ", None)])
def test_select_property(choice: str, expected: str | None) -> None:
    props = parse_properties(FILE, "f.props")
    assert select_property(props, choice, "f.props").name == expected


LISTING = ('the file has 4 properties: 1 "reach": Pmax=? [ "notbad" U "goal" ]; '
           '2 P>=1 [ F x=K ]; 3 "safe": Pmax>=1 [ G !"bad" ]; '
           '4 filter(state, Pmin=? [ F "goal" ], "init")')


@pytest.mark.parametrize("choice, expected", [
    ("5", f"f.props: no property 5; {LISTING}"),
    ("0", f"f.props: no property 0; {LISTING}"),
    ("goal", f'f.props: no property "goal"; {LISTING}'),
])
def test_select_property_errors_list_what_exists(choice: str, expected: str) -> None:
    props = parse_properties(FILE, "f.props")
    with pytest.raises(InputError) as info:
        select_property(props, choice, "f.props")
    assert str(info.value) == expected


def test_select_from_no_properties() -> None:
    with pytest.raises(InputError) as info:
        select_property(parse_properties("// nothing\nconst int K;"), "1", "e.props")
    assert str(info.value) == "e.props: no property 1: the file has no properties"


@pytest.mark.parametrize("text, expected", [
    ('"a": P=? [F "x"]\n"a": P=? [F "y"]',
     'f.props:2:1: duplicate property name "a" (first defined at line 1)'),
    ("const int K;\nconst K = 2;",
     'f.props:2:1: duplicate constant "K" (first defined at line 1)'),
])
def test_duplicates(text: str, expected: str) -> None:
    with pytest.raises(InputError) as info:
        parse_properties(text, "f.props")
    assert str(info.value) == expected


# -------------------------------------------------------------------------- error messages

OPERAND = ("'!', '(', '-', 'F', 'G', 'X', 'false', 'max', 'min', 'true', a name, a number "
           'or a quoted name ("goal")')
QUERY = "'P', 'Pmax', 'Pmin', 'R', 'Rmax', 'Rmin', 'filter', 'multi'"
AFTER_F = ("'!', '(', '-', '<', '<=', '=', '>', '>=', 'F', 'G', 'X', '[', 'false', 'max', "
           "'min', 'true', a name, a number or a quoted name (\"goal\")")  # operand or bound
CLOSED = ("'!', '(', '-', 'false', 'max', 'min', 'true', a name, a number or a quoted name "
          '("goal")')


@pytest.mark.parametrize("text, expected", [
    ('P=? [ "a" U "b" U "c" ]', "<--prop>:1:17: expected ']', found 'U'"),
    ('Pmax=? [ F "a" & ]', f"<--prop>:1:18: expected {OPERAND}, found ']'"),
    ('Pmax=? [ F "goal ]', f"<--prop>:1:12: expected {AFTER_F}, found '\"'"),
    ('Pmax=? [ F @ ]', f"<--prop>:1:12: expected {AFTER_F}, found '@'"),
    ("Pmax=? [ F x=1", "<--prop>:1:15: expected '!=', '&', '*', '+', '-', '/', '<', '<=', "
                       "'<=>', '=', '=>', '>', '>=', '?', 'R', 'U', 'W', ']' or '|', "
                       "found end of input"),
    ("Pmax [ F x=1 ]", "<--prop>:1:6: expected '<', '<=', '=', '>' or '>=', found '['"),
    ("P [ F x=1 ]", "<--prop>:1:3: expected '<', '<=', '=', '>', '>=', 'max' or 'min', "
                    "found '['"),
    ("Pmax>=p [ F x=1 ]", "<--prop>:1:7: expected a number, found 'p'"),
    ("F x=1", f"<--prop>:1:1: expected {QUERY} or a quoted name (\"goal\"), found 'F'"),
    ("", f"<--prop>:1:1: expected {QUERY} or a quoted name (\"goal\"), found end of input"),
    ('P=? [F "a"] P=? [F "b"]', "<--prop>:1:13: expected ';' or end of input, found 'P'"),
    ('"n" Pmax=? [F "a"]', "<--prop>:1:5: expected ':', found 'Pmax'"),
    ("P=? [\n  F x=1 & ]", f"<--prop>:2:11: expected {OPERAND}, found ']'"),
    ('P=? [ F<=5 "a" ]', "<--prop>:1:8: step-bounded temporal operators ('F<=k') are not "
                         "supported; almost-sure objectives are unbounded"),
    ('P=? [ "a" U[0,3] "b" ]', "<--prop>:1:12: step-bounded temporal operators ('U<=k') are "
                               "not supported; almost-sure objectives are unbounded"),
    ('P=? [ (F "a") + 1 = 2 ]', "<--prop>:1:8: the temporal formula (F \"a\") cannot be an "
                                "operand of '+'"),
    ('P=? [ min(F "a", 1) ]', f"<--prop>:1:11: expected {CLOSED}, found 'F'"),
    ('P=? [ F Pmax=? [F "a"] ]', f"<--prop>:1:9: expected {AFTER_F}, found 'Pmax'"),
])
def test_syntax_errors(text: str, expected: str) -> None:
    assert error_of(text) == expected


def test_deep_nesting_is_an_input_error() -> None:
    assert error_of("P=? [" + "F " * 3000 + '"a" ]') == \
        "<--prop>: the property is nested too deeply"
    assert shown("(" * 500 + '"a"' + ")" * 500) == '"a"'


def test_error_in_a_file_names_the_file_and_line() -> None:
    assert error_of('P=? [F "a"]\nconst int;\n', lambda t: parse_properties(t, "p.props")) == \
        "p.props:2:10: expected a name, found ';'"


@pytest.mark.parametrize("text, expected", [
    ("const int F = 1;", "<input>:1:11: expected a name, found 'F'"),
    ("P=? [ F x=G ]", "<input>:1:11: expected '(', '-', 'false', 'max', 'min', 'true', a name, "
                      "a number or a quoted name (\"goal\"), found 'G'"),
])
def test_keywords_are_reserved(text: str, expected: str) -> None:
    assert error_of(text, parse_properties) == expected


# ---------------------------------------------------------------------------------- fuzzing

TOKENS = ['P', 'Pmax', 'Pmin', 'R', 'Rmin', 'R{"r"}', '=?', '>=', '1', '0.5', '[', ']', '(',
          ')', 'F', 'G', 'X', 'U', 'W', '!', '&', '|', '=>', '<=>', '"a"', '"b"', 'x', '=',
          '<', '+', '-', '*', '/', '?', ':', ',', 'true', 'false', 'min', 'max', 'filter',
          'multi', 'const', ';', '"n":', '//c\n', '/*', '*/', '@', '"', '\n']
SETTINGS = settings(max_examples=300, deadline=None, derandomize=True)


@SETTINGS
@given(st.lists(st.sampled_from(TOKENS), max_size=25), st.booleans())
def test_fuzz_accepts_or_raises_input_error(tokens: list[str], as_file: bool) -> None:
    text = " ".join(tokens)
    try:
        result = parse_properties(text) if as_file else (parse_property(text),)
    except InputError as err:
        assert err.line is not None and err.column is not None
        return
    assert all(isinstance(p, Property) for p in result)


@SETTINGS
@given(st.lists(st.sampled_from(TOKENS), max_size=25))
def test_fuzz_inside_brackets(tokens: list[str]) -> None:
    try:
        parse_property(f"Pmax=? [ {' '.join(tokens)} ]")
    except InputError:
        pass


def formulas() -> st.SearchStrategy[Formula]:
    pos = Pos(1, 1)
    atoms = st.one_of(st.sampled_from(["a", "b", "c"]).map(lambda n: Atom(LabelRef(n, pos))),
                      st.booleans().map(lambda v: BoolConst(v, pos)))

    def extend(children: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
        unary = st.tuples(st.sampled_from([Not, Next, Eventually, Globally]), children)
        binary = st.tuples(st.sampled_from([And, Or, Implies, Iff, Until, WeakUntil, Release]),
                           children, children)
        return st.one_of(unary.map(lambda t: t[0](t[1], pos)),
                         binary.map(lambda t: t[0](t[1], t[2], pos)))
    return st.recursive(atoms, extend, max_leaves=8)


def temporal(formula: Formula) -> bool:
    return not isinstance(formula, (Atom, BoolConst))


@SETTINGS
@given(formulas())
def test_shown_formulas_read_back(formula: Formula) -> None:
    """show() is fully parenthesised, so parsing its output gives the same formula back
    (state sub-formulas without temporal operators come back as one atom, so compare shown
    texts of formulas whose Boolean connectives all sit above a temporal operator)."""
    def canonical(f: Formula) -> bool:
        if isinstance(f, (Atom, BoolConst)):
            return True
        children = [f.operand] if hasattr(f, "operand") else [f.left, f.right]
        if isinstance(f, (Not, And, Or, Implies, Iff)) and not any(map(temporal, children)):
            return False
        return all(map(canonical, children))
    text = show(formula)
    if canonical(formula):
        assert shown(text) == text
    else:
        parse_property(f"P=? [{text}]")
