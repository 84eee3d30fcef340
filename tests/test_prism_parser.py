"""Tests of the PRISM-language reader (frontend/prism_parser.py): real files, the syntax tree, and
exact error messages."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from almostsure.frontend.errors import InputError
from almostsure.frontend.prism_ast import (Assignment, Binary, Branch, Call, Command, Constant, Ite, Label,
                                LabelRef, Literal, Module, Name, Observable, ObservableVariable,
                                Pos, Program, RenamedModule, RewardItem, Rewards, Unary,
                                Variable)
from almostsure.frontend.prism_parser import parse_program, read_program

FOLDERS = ("prism-examples-pomdps", "prism-tests-pomdps", "storm-testfiles-pomdp",
           "gridstorm-cav21")

TINY = """pomdp
observables x endobservables
module m
  x : [0..2] init 0;
  [a] x<2 -> (x'=x+1);
endmodule
"""


def model_files(root: Path) -> list[Path]:
    """Every PRISM model file of the four folders."""
    files: list[Path] = []
    for folder in FOLDERS:
        files += [p for p in (root / folder).rglob("*") if p.suffix in (".prism", ".nm")]
    return sorted(files)


def error_of(text: str) -> str:
    """``str()`` of the InputError that parsing ``text`` as ``m.prism`` raises."""
    with pytest.raises(InputError) as info:
        parse_program(text, "m.prism")
    return str(info.value)


def expr_of(text: str):
    """The expression of ``label "e" = text;`` in a minimal model."""
    return parse_program(f'{TINY}label "e" = {text};\n').labels[0].expr


def n(name: str, line: int, column: int) -> Name:
    return Name(name, Pos(line, column))


# ---- real files ------------------------------------------------------------------------------


def test_every_file_parses_quickly(external_models: Path) -> None:
    files = model_files(external_models)
    assert len(files) == 45
    parse_program("dtmc")  # builds the parser (once per process), not timed
    slowest = 0.0
    for path in files:
        start = time.perf_counter()
        program = read_program(path)
        slowest = max(slowest, time.perf_counter() - start)
        assert program.model_type == "pomdp"
        assert program.file == str(path)
    assert slowest < 0.5


def test_avoid_contents(external_models: Path) -> None:
    p = read_program(external_models / "gridstorm-cav21" / "avoid.nm")
    assert [c.name for c in p.constants][:4] == ["RADIUS", "N", "ARADIUS", "ayPOS"]
    assert p.constants[0] == Constant("RADIUS", "int", None, Pos(8, 1))
    assert p.constants[-1].type == "double" and p.constants[-1].value == Literal(0.0, Pos(21, 25))
    assert [v.name for v in p.observable_variables] == ["start", "dx", "dy", "turn"]
    assert [o.name for o in p.observables] == ["amdone", "hascrash", "seedx", "seedy", "dir",
                                              "seedx2", "seedy2", "dir2", "seen"]
    assert [m.name for m in p.modules] == ["master", "drone", "agent", "agent2"]
    assert p.modules[3] == RenamedModule("agent2", "agent", (("ax", "ax2"), ("ay", "ay2"),
                                                             ("dir", "dir2"),
                                                             ("ayPOS", "ay2POS")), Pos(84, 1))
    assert [label.name for label in p.labels] == ["goal", "traps", "notbad"]


def test_rewards_with_and_without_names(external_models: Path) -> None:
    refuel = read_program(external_models / "storm-testfiles-pomdp" / "refuel.prism")
    assert [r.name for r in refuel.rewards] == ["steps", "refuels", "costs"]
    simple = read_program(external_models / "storm-testfiles-pomdp" / "simple.prism")
    (rewards,) = simple.rewards
    assert rewards.name is None
    assert [item.action for item in rewards.items] == ["alpha", "beta", None]


def test_crlf_file(external_models: Path) -> None:
    path = external_models / "prism-tests-pomdps" / "mdp_simple.prism"
    assert b"\r\n" in path.read_bytes()
    program = read_program(path)
    assert [v.name for v in program.modules[0].variables] == ["s", "t"]
    assert program.modules[0].commands[1].pos == Pos(13, 2)


def test_observables_after_the_module(external_models: Path) -> None:
    program = read_program(external_models / "prism-tests-pomdps" / "guess-multi.prism")
    assert program.observable_variables == (ObservableVariable("s", Pos(20, 13)),
                                            ObservableVariable("g", Pos(20, 16)))


# ---- the syntax tree -------------------------------------------------------------------------


def test_tiny_program() -> None:
    program = parse_program(TINY, "t.prism")
    x = Variable("x", "int", Literal(0, Pos(4, 8)), Literal(2, Pos(4, 11)),
                 Literal(0, Pos(4, 19)), Pos(4, 3))
    command = Command("a", Binary("<", n("x", 5, 7), Literal(2, Pos(5, 9)), Pos(5, 7)),
                      (Branch(None, (Assignment("x", Binary("+", n("x", 5, 18),
                                                               Literal(1, Pos(5, 20)),
                                                               Pos(5, 18)), Pos(5, 14)),),
                              Pos(5, 14)),), Pos(5, 3))
    assert program == Program(
        file="t.prism", model_type="pomdp", constants=(), formulas=(), labels=(), globals=(),
        modules=(Module("m", (x,), (command,), Pos(3, 1)),),
        observable_variables=(ObservableVariable("x", Pos(2, 13)),), observables=(),
        rewards=())


def test_declarations() -> None:
    text = TINY + """const N;
const int K = 2;
const double p;
const bool b = true;
formula f = x + 1;
label "goal" = x = 2;
observable "high" = x > 1;
global g : bool;
rewards "r" [a] true : 1; x > 0 : 2.5; [] true : 1e-3; endrewards
"""
    p = parse_program(text)
    assert [(c.name, c.type, c.value is None) for c in p.constants] == [
        ("N", None, True), ("K", "int", False), ("p", "double", True), ("b", "bool", False)]
    assert p.formulas[0].name == "f"
    assert p.labels == (Label("goal", Binary("=", n("x", 12, 16), Literal(2, Pos(12, 20)),
                                             Pos(12, 16)), Pos(12, 1)),)
    assert p.observables == (Observable("high", Binary(">", n("x", 13, 21),
                                                       Literal(1, Pos(13, 25)), Pos(13, 21)),
                                        Pos(13, 1)),)
    assert p.globals == (Variable("g", "bool", None, None, None, Pos(14, 8)),)
    assert p.rewards == (Rewards("r", (
        RewardItem("a", Literal(True, Pos(15, 17)), Literal(1, Pos(15, 24)), Pos(15, 13)),
        RewardItem(None, Binary(">", n("x", 15, 27), Literal(0, Pos(15, 31)), Pos(15, 27)),
                   Literal(2.5, Pos(15, 35)), Pos(15, 27)),
        RewardItem("", Literal(True, Pos(15, 43)), Literal(0.001, Pos(15, 50)), Pos(15, 40))),
        Pos(15, 1)),)


def test_reward_item_starting_with_a_label_reference_needs_a_name() -> None:
    # As in PRISM, a quoted name right after "rewards" names the structure.
    p = parse_program(TINY + 'rewards "r" "g" : 1; endrewards\n')
    assert p.rewards[0].name == "r"
    assert p.rewards[0].items[0].guard == LabelRef("g", Pos(7, 13))


def test_updates_and_probabilities() -> None:
    text = TINY.replace("(x'=x+1)", "0.5:(x'=x+1)&(x'=0) + 1-0.5:true") \
        .replace("&(x'=0)", "")
    branches = parse_program(text).modules[0].commands[0].branches
    assert [b.probability for b in branches] == [
        Literal(0.5, Pos(5, 14)),
        Binary("-", Literal(1, Pos(5, 29)), Literal(0.5, Pos(5, 31)), Pos(5, 29))]
    assert branches[1].assignments == ()


def test_unlabelled_command_and_true_update() -> None:
    command = parse_program(TINY.replace("[a] x<2 -> (x'=x+1)", "[] x=2 -> true")) \
        .modules[0].commands[0]
    assert command.action is None
    assert command.branches == (Branch(None, (), Pos(5, 13)),)


@pytest.mark.parametrize(("text", "expected"), [
    ("a | b & c", Binary("|", n("a", 7, 13), Binary("&", n("b", 7, 17), n("c", 7, 21),
                                                    Pos(7, 17)), Pos(7, 13))),
    ("!a = b", Unary("!", Binary("=", n("a", 7, 14), n("b", 7, 18), Pos(7, 14)), Pos(7, 13))),
    ("a => b => c", Binary("=>", n("a", 7, 13), Binary("=>", n("b", 7, 18), n("c", 7, 23),
                                                       Pos(7, 18)), Pos(7, 13))),
    ("a <=> b => c", Binary("=>", Binary("<=>", n("a", 7, 13), n("b", 7, 19), Pos(7, 13)),
                            n("c", 7, 24), Pos(7, 13))),
    ("a | b <=> c", Binary("<=>", Binary("|", n("a", 7, 13), n("b", 7, 17), Pos(7, 13)),
                           n("c", 7, 23), Pos(7, 13))),
    ("c ? a : d ? e : f", Ite(n("c", 7, 13), n("a", 7, 17),
                              Ite(n("d", 7, 21), n("e", 7, 25), n("f", 7, 29), Pos(7, 21)),
                              Pos(7, 13))),
    ("1-2-3", Binary("-", Binary("-", Literal(1, Pos(7, 13)), Literal(2, Pos(7, 15)),
                                 Pos(7, 13)), Literal(3, Pos(7, 17)), Pos(7, 13))),
    ("-x*y", Binary("*", Unary("-", n("x", 7, 14), Pos(7, 13)), n("y", 7, 16), Pos(7, 13))),
    ("x < y + 1 = b", Binary("=", Binary("<", n("x", 7, 13),
                                         Binary("+", n("y", 7, 17), Literal(1, Pos(7, 21)),
                                                Pos(7, 17)), Pos(7, 13)),
                             n("b", 7, 25), Pos(7, 13))),
    ("(a | b) & c", Binary("&", Binary("|", n("a", 7, 14), n("b", 7, 18), Pos(7, 13)),
                           n("c", 7, 23), Pos(7, 13))),
    ("min(x, 1e-3, .5)", Call("min", (n("x", 7, 17), Literal(0.001, Pos(7, 20)),
                                      Literal(0.5, Pos(7, 26))), Pos(7, 13))),
    ("floor(x/2)", Call("floor", (Binary("/", n("x", 7, 19), Literal(2, Pos(7, 21)),
                                         Pos(7, 19)),), Pos(7, 13))),
    ('"goal" & !false', Binary("&", LabelRef("goal", Pos(7, 13)),
                               Unary("!", Literal(False, Pos(7, 23)), Pos(7, 22)), Pos(7, 13))),
])
def test_precedence(text: str, expected) -> None:
    assert expr_of(text) == expected


def test_comments_and_line_endings() -> None:
    text = "// head\r\npomdp /* block\r\n comment */ observables x endobservables\r\n" \
           "module m x : bool; // trailing\r\n endmodule\r\n"
    program = parse_program(text)
    assert program.modules[0].variables[0].pos == Pos(4, 10)


def test_old_model_type_synonyms() -> None:
    assert parse_program(TINY.replace("pomdp", "nondeterministic")).model_type == "mdp"
    assert parse_program(TINY.replace("pomdp", "probabilistic")).model_type == "dtmc"


def test_renaming_min_and_max() -> None:
    text = TINY + "module m2 = m [x=y, min=max] endmodule\n"
    assert parse_program(text).modules[1].renaming == (("x", "y"), ("min", "max"))


def test_read_program_names_the_path(tmp_path: Path) -> None:
    path = tmp_path / "bad.prism"
    path.write_bytes(TINY.replace("x<2", "x<").encode())
    with pytest.raises(InputError) as info:
        read_program(path)
    assert str(info.value) == f"{path}:5:10: expected an expression, found '->'"


def test_read_program_byte_order_mark(tmp_path: Path) -> None:
    path = tmp_path / "bom.prism"
    path.write_bytes(b"\xef\xbb\xbf" + TINY.encode())
    assert read_program(path).model_type == "pomdp"


def test_read_program_undecodable_byte(tmp_path: Path) -> None:
    path = tmp_path / "bad.prism"
    path.write_bytes(TINY.encode() + "// é ".encode() + b"\xff")
    with pytest.raises(InputError) as info:
        read_program(path)
    assert str(info.value) == f"{path}:7:6: invalid UTF-8 byte 0xff, expected a UTF-8 text file"


def test_read_program_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read file"):
        read_program(tmp_path / "absent.prism")


# ---- errors: exact messages ------------------------------------------------------------------


@pytest.mark.parametrize(("old", "new", "expected"), [
    # syntax errors
    ("init 0;", "init 0", "5:3: expected ';' or an operator, found '['"),
    ("x<2", "x<", "5:10: expected an expression, found '->'"),
    ("(x'=x+1);", "(x'=x+1)", "6:1: expected '&' or ';', found 'endmodule'"),
    ("endmodule\n", "", "6:1: expected '[' or 'endmodule', found end of file"),
    ("x<2", "x<2 @", "5:11: unexpected character '@'"),
    ("(x'=x+1)", "(x '=x+1)", "5:17: unexpected character \"'\" (a prime belongs right after a "
     "variable name: x')"),
    ("(x'=x+1)", "0.5:(x'=x+1) + (x'=0)", "5:30: expected an expression, found 'x''"),
    ("module m", "module init", "3:8: expected an identifier, found 'init' (a reserved "
     "keyword)"),
    ("x : [", "clock : [", "4:3: clock variables (PTAs) are not supported"),
    ("(x'=x+1)", "(x'=x+1)&(x'=0)", "5:23: variable 'x' is assigned twice in one update (first "
     "at line 5, column 14)"),
    ("init 0;", "init 99999999999;", "4:19: integer literal '99999999999' is too large, "
     "expected at most 2147483647"),
    ("x+1", "x^", "5:20: expected an expression, found ')'"),
    ("x+1", "func(max,x,1)", "5:18: old-style function calls 'func(f, ...)' are not supported: "
     "write f(...)"),
    # unsupported constructs
    ("pomdp", "ctmc", "1:1: unsupported model type 'ctmc' (a continuous-time Markov chain), "
     "expected pomdp, mdp or dtmc"),
    ("pomdp", "stochastic", "1:1: unsupported model type 'stochastic' (a continuous-time "
     "Markov chain), expected pomdp, mdp or dtmc"),
    ("pomdp", "pta", "1:1: unsupported model type 'pta' (a probabilistic timed automaton), "
     "expected pomdp, mdp or dtmc"),
    ("pomdp", "popta", "1:1: unsupported model type 'popta' (a partially observable "
     "probabilistic timed automaton), expected pomdp, mdp or dtmc"),
    ("pomdp", "ma", "1:1: unsupported model type 'ma' (a Markov automaton (Storm)), expected "
     "pomdp, mdp or dtmc"),
    ("pomdp", "smg", "1:1: unsupported model type 'smg' (a stochastic game (PRISM-games)), "
     "expected pomdp, mdp or dtmc"),
    ("x : [0..2]", "x : clock", "4:7: clock variables (PTAs) are not supported"),
    ("x : [0..2] init 0;", "x : int;", "4:7: unbounded int variables are not supported, "
     "expected a range [low..high]"),
    ("  [a]", "  invariant x<2 endinvariant\n  [a]", "5:3: 'invariant ... endinvariant' (PTAs) "
     "is not supported"),
    ("  [a]", "  observables x endobservables\n  [a]", "5:3: 'observables' inside a module is "
     "not supported: declare observables at the top level of the file"),
    ("  [a]", '  observable "y" = x;\n  [a]', "5:3: 'observable' inside a module is not "
     "supported: declare observables at the top level of the file"),
])
def test_error_message(old: str, new: str, expected: str) -> None:
    assert TINY.count(old) == 1
    assert error_of(TINY.replace(old, new)) == f"m.prism:{expected}"


@pytest.mark.parametrize(("tail", "expected"), [
    ("init x=0 endinit\n", "7:1: 'init ... endinit' is not supported: give each variable its "
     "initial value with 'init' in its declaration"),
    ("init x=0", "7:1: 'init ... endinit' is not supported: give each variable its initial "
     "value with 'init' in its declaration"),
    ("system m endsystem\n", "7:1: 'system ... endsystem' is not supported: all modules are "
     "composed in parallel, synchronising on shared actions"),
    ("rate r = 1;\n", "7:1: 'rate' constants (CTMCs) are not supported: write 'const double'"),
    ("prob q = 0.5;\n", "7:1: 'prob' constants are not supported: write 'const double'"),
    ("const float c = 1;\n", "7:7: unsupported constant type 'float', expected int, double or "
     "bool (or no type, which means int)"),
    ("player p1 m endplayer\n", "7:1: 'player ... endplayer' (PRISM-games) is not supported"),
    ("label = x=2;\n", "7:7: expected a quoted name (\"...\") or an identifier, found '='"),
    ('label "my goal" = x=2;\n', "7:7: invalid quoted name '\"my goal\"', expected an "
     "identifier in double quotes"),
    ('label "init" = x=2;\n', "7:7: invalid quoted name '\"init\"', expected an identifier in "
     "double quotes"),
    ('label "goal = x=2;\n', "7:7: unterminated quoted name: '\"' without a closing '\"' on "
     "the same line"),
    ("/* open", "7:1: unterminated comment: '/*' without '*/'"),
    ('rewards "g" : 1; endrewards\n', "7:13: expected one of '[', 'endrewards', an "
     "expression, found ':'"),
    ("mdp\n", "7:1: second model type 'mdp' (the first is at line 1, column 1), expected "
     "exactly one"),
    ("label \"g\" = x=\n", "8:1: expected an expression, found end of file"),
])
def test_error_at_the_end(tail: str, expected: str) -> None:
    assert error_of(TINY + tail) == f"m.prism:{expected}"


def test_missing_model_type() -> None:
    assert error_of(TINY.replace("pomdp\n", "")) == (
        "m.prism:1:1: missing model type, expected 'pomdp', 'mdp' or 'dtmc' at the start of "
        "the file")


def test_empty_file() -> None:
    assert error_of("") == ("m.prism:1:1: missing model type, expected 'pomdp', 'mdp' or "
                            "'dtmc' at the start of the file")


def test_truncated_everywhere() -> None:
    for cut in range(len(TINY)):
        try:
            parse_program(TINY[:cut], "m.prism")
        except InputError as err:
            assert err.line is not None and err.column is not None


def test_power_operator_as_in_prism() -> None:
    """``^`` is PRISM's power: right-associative, tighter than ``*``, looser than unary minus."""
    program = parse_program("dtmc\nconst int k = -2^3^2*2;\n")
    expr = program.constants[0].value
    assert isinstance(expr, Binary) and expr.op == "*"
    power = expr.left
    assert power.func == "pow" and isinstance(power.args[0], Unary)
    assert power.args[1].func == "pow"
