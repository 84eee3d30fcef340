"""Our reading of temporal formulas equals Storm's parser's (stormpy), formula by formula."""

from __future__ import annotations

from pathlib import Path

import pytest

from almostsure.frontend.props import parse_property, show

stormpy = pytest.importorskip("stormpy")

FORMULAS = [
    'G "a" & F "b"',
    'F "a" U "b"',
    'X "a" | G "b"',
    'G F "a" & G F "b"',
    '(G F "a") & (G F "b")',
    'F "a" & "b" U "c"',
    '"a" U "b" & F "c"',
    'F G "a" | "b"',
    '("a" U "b") U "c"',
    'X X "a" & "b"',
]

MODEL = """pomdp
observables s endobservables
module m
  s : [0..3] init 0;
  [go] true -> (s'=mod(s+1, 4));
endmodule
label "a" = s=0;
label "b" = s=1;
label "c" = s=2;
"""


@pytest.fixture(scope="module")
def program(tmp_path_factory):
    path = Path(tmp_path_factory.mktemp("storm")) / "m.prism"
    path.write_text(MODEL, encoding="utf-8")
    return stormpy.parse_prism_program(str(path))


@pytest.mark.parametrize("formula", FORMULAS)
def test_precedence_matches_storm(program, formula: str) -> None:
    """Storm prints what it read with parentheses around every binary operator; reading that
    text back must give the tree we read from the original."""
    storm = str(stormpy.parse_properties(f"P=? [ {formula} ]", program)[0].get_raw_formula())
    assert show(parse_property(storm).path) == show(parse_property(f"P=? [ {formula} ]").path)
