"""The command line on every input format and objective kind (in process)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from almostsure.frontend.automata.hoa import parse_hoa
from almostsure.frontend.automata.parity import are_equivalent
from almostsure.frontend.automata.zielonka import to_parity
from almostsure.cli import EXIT_ERROR, EXIT_NOT_WINNING, EXIT_WINNING, main
from almostsure.frontend.ltl.translate import translate
from almostsure.frontend.props import parse_ltl

CORRIDOR = """pomdp
// A robot on a corridor 0..N; the exit is at one end, drawn at the start and hidden.
const int N;
observables x, started endobservables
module robot
  started : bool init false;
  side : [0..1] init 0;
  x : [0..N] init 1;
  [go] !started -> 0.5:(started'=true)&(side'=0) + 0.5:(started'=true)&(side'=1);
  [left] started & x>0 -> 0.9:(x'=x-1) + 0.1:true;
  [right] started & x<N -> 0.9:(x'=x+1) + 0.1:true;
  [stay] started & (x=0 | x=N) -> true;
endmodule
label "exit" = (side=0 & x=0) | (side=1 & x=N);
label "wall" = x=0 | x=N;
"""


@pytest.fixture()
def corridor(tmp_path: Path) -> Path:
    path = tmp_path / "corridor.prism"
    path.write_text(CORRIDOR, encoding="utf-8")
    return path


def check(capsys, *args: str) -> tuple[int, dict]:
    code = main(["check", *args, "--json"])
    out = capsys.readouterr().out
    return code, (json.loads(out) if out else {})


def test_prism_reach_with_constants(corridor: Path, capsys) -> None:
    code, result = check(capsys, str(corridor), "--const", "N=3", "--prop",
                         'Pmax=? [ F "exit" ]')
    assert code == EXIT_WINNING
    assert {k: result[k] for k in ("verdict", "objective", "states", "choices",
                                   "observations", "sink", "parity_states",
                                   "controller_checked")} == {
        "verdict": True, "objective": "reach", "states": 9, "choices": 17,
        "observations": 5, "sink": True, "parity_states": 10, "controller_checked": True}


def test_prism_missing_constant(corridor: Path, capsys) -> None:
    assert main(["check", str(corridor), "--prop", 'P>=1 [ F "exit" ]']) == EXIT_ERROR
    assert "undefined constant 'N' (give it with --const N=...)" in capsys.readouterr().err


def test_prism_needs_an_objective(corridor: Path, capsys) -> None:
    assert main(["check", str(corridor), "--const", "N=3"]) == EXIT_ERROR
    assert capsys.readouterr().err == (
        f"almostsure: error: {corridor}: a PRISM model needs a property: --prop 'Pmax=? "
        f"[F \"goal\"]' or --props FILE.props [--property NAME_OR_INDEX]\n")


def test_props_file_selection(corridor: Path, tmp_path: Path, capsys) -> None:
    props = tmp_path / "c.props"
    props.write_text('"reach": Pmax=? [ F "exit" ];\n"stay_off_walls": P>=1 [ G !"wall" ];\n',
                     encoding="utf-8")
    assert check(capsys, str(corridor), "--const", "N=2", "--props", str(props),
                 "--property", "reach")[1]["verdict"] is True
    # With N=2 every move from x=1 may hit a wall.
    code, result = check(capsys, str(corridor), "--const", "N=2", "--props", str(props),
                         "--property", "2")
    assert (code, result["objective"]) == (EXIT_NOT_WINNING, "safety")
    # Without --property: both, in one table (tests/test_props_batch.py has the details).
    assert main(["check", str(corridor), "--const", "N=3", "--props", str(props)]) == \
        EXIT_WINNING
    assert [line.split()[1] for line in capsys.readouterr().out.splitlines()] == [
        "name", "reach", "stay_off_walls"]


def test_ltl_objectives_on_prism(corridor: Path, capsys) -> None:
    # Reach the exit, then keep visiting walls: both ends are walls, so yes.
    code, result = check(capsys, str(corridor), "--const", "N=3", "--ltl",
                         '(F "exit") & (G F "wall")')
    assert (code, result["objective"]) == (EXIT_WINNING, "ltl")
    assert result["model_states"] == 9 and result["controller_checked"] is True
    # Visiting the middle infinitely often while never touching a wall: impossible from x=1?
    code, _ = check(capsys, str(corridor), "--const", "N=3", "--ltl", '(G !"wall") & (F "exit")')
    assert code == EXIT_NOT_WINNING
    # The same as a property inside P.
    code, result = check(capsys, str(corridor), "--const", "N=3", "--prop",
                         'P>=1 [ (F "exit") & (G F "wall") ]')
    assert (code, result["objective"]) == (EXIT_WINNING, "ltl")


def test_ltl_backends_agree(corridor: Path, capsys) -> None:
    pytest.importorskip("spot")
    for formula in ['(F "exit") & (G F "wall")', '(G !"wall") & (F "exit")',
                    'F G ("wall" | x=2)']:
        ours = check(capsys, str(corridor), "--const", "N=3", "--ltl", formula)[1]["verdict"]
        spot = check(capsys, str(corridor), "--const", "N=3", "--ltl", formula,
                     "--ltl-backend", "spot")[1]["verdict"]
        assert ours is spot, formula


INITIAL_T = """pomdp
observables s endobservables
module m
  s : [0..1] init 0;
  [a] true -> (s'=1);
endmodule
label "t" = s=0;
"""


@pytest.mark.parametrize("formula, verdict", [('F "t"', True), ('"t"', True),
                                              ('X "t"', False), ('G F "t"', False),
                                              ('F G !"t"', True)])
def test_automaton_reads_the_initial_state_first(tmp_path: Path, capsys, formula: str,
                                                 verdict: bool) -> None:
    path = tmp_path / "init.prism"
    path.write_text(INITIAL_T, encoding="utf-8")
    code, result = check(capsys, str(path), "--ltl", formula)
    assert result["verdict"] is verdict, formula


def test_parity_expression(corridor: Path, capsys) -> None:
    # Priority 2 at the exit, 3 elsewhere: the exit must be visited infinitely often.
    code, result = check(capsys, str(corridor), "--const", "N=3", "--parity",
                         '((side=0 & x=0) | (side=1 & x=N)) ? 2 : 3')
    assert (code, result["objective"]) == (EXIT_WINNING, "parity")
    assert main(["check", str(corridor), "--const", "N=3", "--parity", "x=1"]) == EXIT_ERROR
    assert "a priority must be an integer expression, but (x = 1) is bool" in \
        capsys.readouterr().err


def test_hoa_objective(corridor: Path, tmp_path: Path, capsys) -> None:
    hoa = tmp_path / "gf_exit.hoa"
    hoa.write_text('HOA: v1\nStates: 1\nStart: 0\nAP: 1 "exit"\nacc-name: Buchi\n'
                   'Acceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0] 0 {0}\n[!0] 0\n--END--\n',
                   encoding="utf-8")
    code, result = check(capsys, str(corridor), "--const", "N=3", "--hoa", str(hoa))
    ltl = check(capsys, str(corridor), "--const", "N=3", "--ltl", 'G F "exit"')[1]
    assert result["verdict"] is ltl["verdict"]
    bad = tmp_path / "bad.hoa"
    bad.write_text(hoa.read_text().replace('"exit"', '"door"'), encoding="utf-8")
    assert main(["check", str(corridor), "--const", "N=3", "--hoa", str(bad)]) == EXIT_ERROR
    assert "atomic proposition 'door' of the automaton is not a label of the model" in \
        capsys.readouterr().err


def test_cassandra_with_targets(external_models: Path, capsys) -> None:
    cheese = external_models / "cassandra-pomdp-solve" / "cheese.95.POMDP"
    code, result = check(capsys, str(cheese), "--target", "10")
    assert (code, result["objective"], result["states"]) == (EXIT_WINNING, "reach", 12)
    assert main(["check", str(cheese)]) == EXIT_ERROR
    assert "a Cassandra model needs an objective" in capsys.readouterr().err
    assert main(["check", str(cheese), "--target", "99"]) == EXIT_ERROR
    assert "--target: unknown state '99'" in capsys.readouterr().err


def test_cassandra_with_ltl_over_state_names(external_models: Path, capsys) -> None:
    folder = external_models / "cassandra-pomdp-solve"
    code, result = check(capsys, str(folder / "cheese.95.POMDP"), "--ltl", 'G F "10"')
    assert (code, result["objective"], result["controller_checked"]) == (EXIT_WINNING, "ltl",
                                                                         True)
    code, result = check(capsys, str(folder / "tiger.95.POMDP"), "--ltl",
                         '(F "tiger-left") & (F "tiger-right")')
    assert (code, result["model_states"]) == (EXIT_WINNING, 5)


def test_options_that_do_not_fit_the_format(capsys) -> None:
    pps = Path(__file__).resolve().parents[1] / "models" / "pps" / "learn_then_exploit.txt"
    assert main(["check", str(pps), "--ltl", 'F "a"']) == EXIT_ERROR
    assert capsys.readouterr().err == (
        f"almostsure: error: {pps}: --ltl applies only to PRISM-language, DRN and Cassandra "
        "models (a PPS file carries its own priorities)\n")
    corridor = pps.parent.parent / "prism" / "x.prism"
    assert main(["check", str(corridor), "--target", "s1"]) == EXIT_ERROR
    assert capsys.readouterr().err == (
        f"almostsure: error: {corridor}: --target applies only to Cassandra models\n")


def test_translate_prints_hoa_that_reads_back(capsys) -> None:
    assert main(["translate", '!"c" U "a"']) == EXIT_WINNING
    text = capsys.readouterr().out
    ours = to_parity(parse_hoa(text))
    assert 'AP: 2 "c" "a"' in text.splitlines()  # the labels "c" and "a" are propositions c, a
    assert are_equivalent(ours, translate(parse_ltl("!c U a")))
    assert main(["translate", 'G "a" & F "b"', "--stats"]) == EXIT_WINNING
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == 'formula:    (G ("a" & (F "b")))'
    assert lines[1] == 'atoms:      "a", "b"'
