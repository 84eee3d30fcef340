"""The command line: verdicts, exit status, the --json object, controller files, errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from almostsure.explicit.check import check_controller
from almostsure.cli import EXIT_ERROR, EXIT_NOT_WINNING, EXIT_WINNING, main
from almostsure.frontend.controller_json import read_controller
from almostsure.frontend.pps import read_pps

MODELS = Path(__file__).resolve().parents[1] / "models" / "pps"
YES_MODEL = MODELS / "learn_then_exploit.txt"
NO_MODEL = MODELS / "world_redrawn.txt"


def test_yes_text_report_and_controller_file(tmp_path: Path, capsys) -> None:
    out = tmp_path / "c.json"
    assert main(["check", str(YES_MODEL), "--controller", str(out)]) == EXIT_WINNING
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"model:      learn the world once, then exploit ({YES_MODEL})"
    assert lines[1] == "verdict:    YES: a finite-memory controller wins almost surely"
    assert lines[2] == ("why:        a finite-memory controller satisfies the parity objective "
                        "of the file with probability 1")
    assert lines[3] == ("method:     reduction to coBuchi and belief-observation product "
                        "(ALGORITHM.md 3-7)")
    assert lines[4] == ("sizes:      7 states, 14 choices, 4 observations, 15 after the "
                        "reduction, 12 belief supports (largest 2), 27 product states")
    assert lines[5] == (f"controller: 6 nodes, deterministic (16 extracted, 8 deterministic, "
                        f"6 minimised), written to {out}; controller accepted: "
                        "8 reachable configurations, 2 bottom SCCs, all with even minimum "
                        "priority")
    controller = read_controller(out)
    assert controller.num_nodes == 6
    assert all(len(acts) == 1 for acts in controller.actions)
    assert check_controller(read_pps(YES_MODEL), controller).ok


def test_json_object(capsys) -> None:
    assert main(["check", str(YES_MODEL), "--json"]) == EXIT_WINNING
    result = json.loads(capsys.readouterr().out)
    assert {k: result[k] for k in ("verdict", "states", "reduced_states", "supports",
                                   "max_support", "product_states", "controller_checked",
                                   "engine", "method", "controller_nodes")} == {
        "verdict": True, "states": 7, "reduced_states": 15, "supports": 12, "max_support": 2,
        "product_states": 27, "controller_checked": True, "engine": "explicit",
        "method": "general", "controller_nodes": 16}
    assert result["time_s"] >= 0 and "fixpoints" in result["times_s"]


def test_no_answer_and_no_check(tmp_path: Path, capsys) -> None:
    out = tmp_path / "c.json"
    assert main(["check", str(NO_MODEL), "--json", "--controller", str(out)]) == EXIT_NOT_WINNING
    result = json.loads(capsys.readouterr().out)
    assert (result["verdict"], result["controller_checked"]) == (False, None)
    assert not out.exists()
    assert main(["check", str(YES_MODEL), "--json", "--no-check"]) == EXIT_WINNING
    assert json.loads(capsys.readouterr().out)["controller_checked"] is None


def test_bad_input_is_one_line_with_location(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text("NAME: [x] #\nSTATES: [{s;1;o;T}] #\n", encoding="utf-8")
    assert main(["check", str(bad)]) == EXIT_ERROR
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith(f"almostsure: error: {bad}:2:")
    assert len(captured.err.splitlines()) == 1
    assert main(["check", str(tmp_path / "missing.txt")]) == EXIT_ERROR
    assert "cannot read file" in capsys.readouterr().err


def test_fast_path_that_does_not_apply_is_an_error(capsys) -> None:
    assert main(["check", str(YES_MODEL), "--method", "reach"]) == EXIT_ERROR
    assert capsys.readouterr().err == ("almostsure: error: reach fast path does not apply to "
                                       "priorities [1, 2, 3]\n")


def test_usage_errors_exit_2(capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["check", str(YES_MODEL), "--method", "fast"])
    assert exit_info.value.code == EXIT_ERROR
