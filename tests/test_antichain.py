"""The antichain layout (symbolic/antichain.py) and its certificates (symbolic/certificate.py).

* Agreement: on random reachability, reach-avoid, safety and Buchi cases of
  tests/differential.py, the verdict of the explicit engine, and the status (winning or not)
  of every reachable belief support; every certificate accepted, and the listed controller
  accepted by the product-chain checker.
* The unknown-start grid on the command line: the certificate file, ``verify`` on it, and
  deliberately broken certificates rejected with the condition that fails.
"""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from tests.differential import random_case
from almostsure.explicit.check import check_controller
from almostsure.frontend.priorities import normalise
from almostsure.explicit.solver import fast_path, solve
from almostsure.cli import main
from almostsure.symbolic.antichain import solve_antichain, winning_support
from almostsure.symbolic.certificate import check_certificate
from almostsure.symbolic.certificate_data import from_plain, to_plain
from almostsure.symbolic.cobuchi import normalised
from almostsure.symbolic.compile import compile_explicit
from almostsure.symbolic.solver import can_reach, solve_symbolic

ROOT = Path(__file__).resolve().parents[1]
GRID = ROOT / "models" / "prism" / "unknown_grid4.prism"
GRID_PROPS = ROOT / "models" / "prism" / "unknown_grid.props"
RANDOM_CASES = 400
"""Random cases drawn (about half of them have a reachability or Buchi objective)."""


def _fast_cases() -> list:
    cases = []
    for index in range(RANDOM_CASES):
        g = random_case(13, index).pomdp
        kind = fast_path(g, normalise(g.priority))
        if kind is not None:
            cases.append((index, g, kind))
    return cases


FAST_CASES = _fast_cases()


def _support_bdd(m, g, mask: int):
    u = m.enc.bdd.false
    for s in range(g.num_states):
        if mask >> s & 1:
            u |= m.enc.eq("s", s)
    return u


def test_enough_random_cases() -> None:
    assert len(FAST_CASES) >= RANDOM_CASES // 3
    assert {kind for *_, kind in FAST_CASES} == {"reach", "buchi"}


@pytest.mark.parametrize("index", range(len(FAST_CASES)))
def test_random_case_agrees_with_the_explicit_engine(index: int) -> None:
    number, g, kind = FAST_CASES[index]
    explicit = solve(g, method=kind)
    symbolic = solve_symbolic(g, layout="antichain")
    assert (symbolic.verdict, symbolic.method) == (explicit.verdict, explicit.method), number
    if symbolic.verdict:
        assert check_certificate(symbolic.model, symbolic.certificate).ok
        assert check_controller(g, symbolic.controller).ok
    m = normalised(compile_explicit(g))
    cert = solve_antichain(m, m.priority[0], can_reach(m, m.priority[0]),
                           kind == "buchi").certificate
    for o, key in enumerate(explicit.product.keys):
        c = g.observation[(key.support & -key.support).bit_length() - 1]
        assert winning_support(cert, c, _support_bdd(m, g, key.support)) is \
            explicit.region.inside[o], (number, key)


def _run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(list(argv))
    return status, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def grid_certificate(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cert") / "grid4.json"
    status, out, err = _run("check", str(GRID), "--props", str(GRID_PROPS), "--engine",
                            "symbolic", "--layout", "antichain", "--certificate", str(path),
                            "--json", "--quiet")
    assert status == 0, err
    result = json.loads(out)
    assert (result["verdict"], result["method"], result["layout"]) == (True, "reach", "antichain")
    assert result["controller_checked"] is True
    assert result["antichain"]["antichain_elements"] == 4
    return path


def test_verify_accepts_the_certificate(grid_certificate: Path) -> None:
    status, out, _ = _run("verify", str(GRID), "--props", str(GRID_PROPS), str(grid_certificate))
    assert status == 0
    assert out.startswith("ACCEPTED: certificate accepted (4 winning supports, ")


def _grid_model():
    from almostsure.cli import _parser
    from almostsure.loading_symbolic import load_symbolic
    args = _parser().parse_args(["check", str(GRID), "--props", str(GRID_PROPS)])
    return normalised(load_symbolic(args).pomdp)


def _broken(grid_certificate: Path, edit) -> str:
    m = _grid_model()
    cert = from_plain(m, json.loads(grid_certificate.read_text(encoding="utf-8")))
    result = check_certificate(m, edit(m, cert))
    assert not result.ok
    return result.message


def test_a_block_with_a_wrong_parent_is_rejected(grid_certificate: Path) -> None:
    def edit(m, cert):
        blocks = list(cert.blocks)
        j = next(j for j, b in enumerate(blocks) if b.rank >= 1 and any(
            k.rank == 0 and k.cls != blocks[b.parent].cls for k in blocks))
        wrong = next(k for k, b in enumerate(blocks)
                     if b.rank == 0 and b.cls != blocks[blocks[j].parent].cls)
        blocks[j] = replace(blocks[j], parent=wrong)
        return replace(cert, blocks=tuple(blocks))
    message = _broken(grid_certificate, edit)
    assert message.startswith("condition 5: ") and "parent block" in message, message


def test_a_parent_of_equal_rank_is_rejected(grid_certificate: Path) -> None:
    def edit(m, cert):
        blocks = list(cert.blocks)
        j = next(j for j, b in enumerate(blocks) if b.rank >= 1)
        blocks[j] = replace(blocks[j], parent=j)
        return replace(cert, blocks=tuple(blocks))
    message = _broken(grid_certificate, edit)
    assert message.startswith("condition 5: block ") and "has a parent of rank" in message


def _losing_state_case():
    """A random YES case with a class c and a state of C_c in no element of Z*[c]."""
    for number, g, kind in FAST_CASES:
        solution = solve_symbolic(g, layout="antichain")
        if not solution.verdict:
            continue
        m, cert = solution.model, solution.certificate
        for c, family in enumerate(cert.region):
            outside = m.observation[c]
            for u in family:
                outside &= ~u
            if family and outside != m.enc.bdd.false:
                return number, m, cert, c, outside
    raise AssertionError("no case with a losing state beside a winning support")


def test_an_antichain_element_too_large_is_rejected() -> None:
    number, m, cert, c, outside = _losing_state_case()
    region = list(cert.region)
    region[c] = (region[c][0] | outside,) + region[c][1:]
    result = check_certificate(m, replace(cert, region=tuple(region)))
    assert not result.ok, number
    assert result.message.startswith(("condition 3: a winning support of observation ",
                                      "condition 6: a winning support of observation ")), \
        result.message


def test_a_missing_cover_is_rejected(grid_certificate: Path) -> None:
    m = _grid_model()
    cert = from_plain(m, json.loads(grid_certificate.read_text(encoding="utf-8")))
    false = m.enc.bdd.false
    messages = []
    for j, block in enumerate(cert.blocks):         # each block that is nobody's parent
        if not any(b.parent == j for b in cert.blocks):
            emptied = cert.blocks[:j] + (replace(block, p=false),) + cert.blocks[j + 1:]
            result = check_certificate(m, replace(cert, blocks=emptied))
            messages += [] if result.ok else [result.message]
    assert messages
    assert all(message.startswith("condition 6: a winning support of observation ")
               for message in messages), messages


def test_an_allowed_action_that_leaves_the_region_is_rejected(grid_certificate: Path) -> None:
    def edit(m, cert):
        c = next(c for c, family in enumerate(cert.region) if family)
        allowed = dict(cert.allowed)
        for a in range(m.num_actions):
            allowed[(c, a)] = cert.region[c]
        return replace(cert, allowed=allowed)
    assert _broken(grid_certificate, edit).startswith("condition 2: action ")


def test_a_certificate_round_trips_through_plain_data(grid_certificate: Path) -> None:
    m = _grid_model()
    data = json.loads(grid_certificate.read_text(encoding="utf-8"))
    assert to_plain(m, from_plain(m, data), data["model"]) == data


def test_verify_rejects_a_tampered_file(grid_certificate: Path, tmp_path: Path) -> None:
    data = json.loads(grid_certificate.read_text(encoding="utf-8"))
    data["blocks"] = [b for b in data["blocks"] if b["rank"] != 1]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data), encoding="utf-8")
    status, out, _ = _run("verify", str(GRID), "--props", str(GRID_PROPS), str(bad))
    assert status == 1
    assert out.startswith("REJECTED: condition 5: block ")


def test_verify_refuses_a_file_that_is_not_a_certificate_of_the_model(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "almostsure-certificate/1", "objective": "reach",
                               "winning": [{"observation": "nowhere", "supports": []}],
                               "allowed": [], "blocks": []}), encoding="utf-8")
    status, _, err = _run("verify", str(GRID), "--props", str(GRID_PROPS), str(bad))
    assert status == 2
    assert err == (f"almostsure: error: {bad}: not a certificate of this model: winning[0]: "
                   "unknown observation 'nowhere'\n")


@pytest.mark.parametrize("n", [16, 32])
def test_unknown_grid_is_decided_without_listing_supports(n: int, tmp_path: Path) -> None:
    path = tmp_path / "grid.prism"
    path.write_text(subprocess.run(
        [sys.executable, str(ROOT / "models" / "generators" / "unknown_grid.py"), str(n)],
        capture_output=True, text=True, check=True).stdout, encoding="utf-8")
    status, out, err = _run("check", str(path), "--props", str(GRID_PROPS), "--engine",
                            "symbolic", "--layout", "antichain", "--json", "--quiet")
    assert status == 0, err
    result = json.loads(out)
    assert (result["verdict"], result["controller_checked"], result["supports"]) == \
        (True, True, None)
    assert result["antichain"]["antichain_elements"] == 4
