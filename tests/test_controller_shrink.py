"""Post-processing of witness controllers (explicit/controller_shrink.py): goal-directed
weights, deterministic controllers, minimisation, and what the command line makes of them
(the output controller, its JSON fields, the text form, DOT, exit status 5)."""

from __future__ import annotations

import json
import random
import subprocess
import sys
from pathlib import Path

import pytest

from almostsure.explicit.check import check_controller
from almostsure.explicit.controller_shrink import (PROGRESS_SHARE, minimise, node_supports, progress,
                                        shrink, weighted)
from almostsure.explicit.simulate import simulate
import almostsure.explicit.controller_shrink as controller_shrink
from almostsure.cli import main
from almostsure.frontend.controller_dot import controller_to_dot
from almostsure.frontend.controller_json import controller_from_json, controller_text, read_controller
from almostsure.frontend.controller_text import show_controller
from almostsure.frontend.exits import EXIT_UNCHECKED, EXIT_WINNING
from almostsure.frontend.ir import Controller
from almostsure.frontend.limits import LimitReached
from almostsure.frontend.pps import read_pps

ROOT = Path(__file__).resolve().parents[1]
YES_MODEL = ROOT / "models" / "pps" / "learn_then_exploit.txt"
GRID = ROOT / "models" / "prism" / "unknown_grid4.prism"
GRID_PROPS = ROOT / "models" / "prism" / "unknown_grid.props"


def _extracted(path: Path = YES_MODEL):
    from almostsure.explicit.solver import solve
    g = read_pps(path)
    return g, solve(g).controller


def test_shrink_learn_then_exploit() -> None:
    g, c = _extracted()
    shrunk = shrink(g, c, check_controller)
    assert (shrunk.kind, shrunk.sizes, shrunk.deterministic_accepted, shrunk.checks) == (
        "deterministic", {"uniform": 16, "weighted": 16, "deterministic": 8, "minimised": 6,
                          "randomised_nodes": 0}, True, 2)
    out = shrunk.controller
    assert [sorted(a) for a in out.actions] == [["a"], ["a"], ["a"], ["a"], ["a"], ["b"]]
    assert all(len(nxt) == 1 for nxt in out.update.values()) and out.initial == {0}
    assert shrunk.check.message == ("controller accepted: 8 reachable configurations, 2 bottom "
                                    "SCCs, all with even minimum priority")
    assert out.labels[3] == "Y={bR} R={} (and 1 equivalent nodes)"


def test_node_supports_are_the_reachable_configurations() -> None:
    g, c = _extracted()
    y = node_supports(g, c)
    assert sum(mask.bit_count() for mask in y) == 17    # the checker's 17 configurations
    assert y[0] == 1 << g.initial


def test_weights_favour_progress_and_keep_every_action() -> None:
    g, c = _extracted()
    prog = progress(g, c)
    heavy = weighted(c, prog)
    assert heavy.actions == c.actions and heavy.update == c.update
    both = [m for m in range(c.num_nodes) if len(c.actions[m]) == 2]
    assert both and all(heavy.weights[m][prog.action[m]] == PROGRESS_SHARE for m in both)
    assert all(abs(sum(heavy.weights[m].values()) - 1) < 1e-12 for m in range(c.num_nodes))
    assert check_controller(g, heavy).ok


def test_fallback_to_the_weighted_controller_when_the_deterministic_one_is_rejected() -> None:
    g, c = _extracted()

    def picky(model, controller):
        """The real checker, except that it rejects every deterministic controller."""
        result = check_controller(model, controller)
        if all(len(a) == 1 for a in controller.actions):
            return type(result)(False, "rejected for the test", 0, 0)
        return result

    shrunk = shrink(g, c, picky)
    assert (shrunk.kind, shrunk.deterministic_accepted, shrunk.sizes) == (
        "randomised", False, {"uniform": 16, "weighted": 16, "deterministic": 8,
                              "minimised": 14, "randomised_nodes": 12})
    assert shrunk.check.ok and shrunk.controller.weights is not None
    data = json.loads(controller_text(shrunk.controller, "m"))
    assert data["format"] == "almostsure-controller/2"
    assert {n["id"]: n["weights"] for n in data["nodes"]}[0] == {"a": 0.9, "b": 0.1}


def test_repair_randomises_only_where_the_deterministic_controller_loses(capsys) -> None:
    """Hallway 2, liveness: the deterministic controller has a bad bottom SCC; randomising
    the nodes of its bad bottom SCCs (step 3b) gives a controller accepted with 20 randomised
    nodes, and
    both engines give the same one."""
    hallway = ROOT / "models" / "prism" / "hallway2.prism"
    props = ROOT / "models" / "prism" / "hallway.props"
    found = []
    for engine in ("explicit", "symbolic"):
        assert main(["check", str(hallway), "--props", str(props), "--property", "liveness",
                     "--json", "--engine", engine]) == EXIT_WINNING
        result = json.loads(capsys.readouterr().out)
        found.append((result["controller_kind"], result["controller_sizes"],
                      result["controller_checked"]))
    assert main(["check", str(hallway), "--props", str(props), "--property", "liveness"]) == 0
    [line] = [x for x in capsys.readouterr().out.splitlines() if x.startswith("controller:")]
    assert line.startswith("controller: 73 nodes, randomised at 20 nodes (146 extracted, "
                           "deterministic one of 27 rejected, 73 minimised); controller "
                           "accepted: ")
    assert found == [("randomised", {"uniform": 146, "weighted": 146, "deterministic": 27,
                                     "minimised": 73, "randomised_nodes": 20}, True)] * 2


def test_minimise_merges_equal_nodes_and_splits_by_successors() -> None:
    """Nodes 1 and 2 play b and move to node 3 after zo alike: merged; node 3 plays b too but
    has an update after zg only, node 0 plays a: kept apart.  (With node 3 moving to itself
    after zo, all three would be one node: they behave the same.)"""
    g = read_pps(YES_MODEL)
    c = Controller(("start", "x", "y", "z"), frozenset({0}),
                   (frozenset("a"), frozenset("b"), frozenset("b"), frozenset("b")),
                   {(0, "a", "zo"): frozenset({1, 2}), (1, "b", "zo"): frozenset({3}),
                    (2, "b", "zo"): frozenset({3}), (3, "b", "zg"): frozenset({3})})
    small = minimise(g, c)
    assert small.num_nodes == 3
    assert small.labels == ("start", "x (and 1 equivalent nodes)", "z")
    assert dict(small.update) == {(0, "a", "zo"): {1}, (1, "b", "zo"): {2},
                                  (2, "b", "zg"): {2}}
    same = Controller(c.labels, c.initial, c.actions,
                      dict(c.update, **{}) | {(3, "b", "zo"): frozenset({3})})
    del same.update[(3, "b", "zg")]
    assert minimise(g, same).labels == ("start", "x (and 2 equivalent nodes)")


def test_engines_agree_on_the_output_controller(capsys) -> None:
    """Explicit engine, BDD engine (sets layout) and the antichain layout's listed
    controller go through the same post-processing and give the same controller."""
    outputs = []
    for engine in (["--engine", "explicit"], ["--engine", "symbolic"],
                   ["--engine", "symbolic", "--layout", "antichain"]):
        assert main(["check", str(GRID), "--props", str(GRID_PROPS), "--property", "1",
                     "--json", *engine]) == EXIT_WINNING
        result = json.loads(capsys.readouterr().out)
        outputs.append({k: result[k] for k in ("controller_nodes", "controller_kind",
                                              "controller_output_nodes", "controller_sizes",
                                              "controller_checked", "check_stopped")})
    assert outputs == [{"controller_nodes": 107, "controller_kind": "deterministic",
                        "controller_output_nodes": 10, "controller_checked": True,
                        "controller_sizes": {"uniform": 107, "weighted": 107,
                                             "deterministic": 11, "minimised": 10,
                                             "randomised_nodes": 0},
                        "check_stopped": None}] * 3


def test_raw_controller_is_the_extracted_one(tmp_path: Path, capsys) -> None:
    out = tmp_path / "c.json"
    assert main(["check", str(YES_MODEL), "--json", "--raw-controller",
                 "--controller", str(out)]) == EXIT_WINNING
    result = json.loads(capsys.readouterr().out)
    assert (result["controller_kind"], result["controller_output_nodes"],
            result["controller_sizes"]) == ("uniform", 16, None)
    assert read_controller(out).num_nodes == 16


def test_weighted_file_round_trip_and_simulation() -> None:
    g, c = _extracted()
    heavy = weighted(c, progress(g, c))
    back = controller_from_json(json.loads(controller_text(heavy, "m")))
    assert back.weights == heavy.weights and back.actions == heavy.actions
    trace = list(simulate(g, back, 30, random.Random(3)))
    assert len(trace) == 31
    old = json.loads(controller_text(c, "m"))            # version 1 is still read
    assert old["format"] == "almostsure-controller/1"
    assert controller_from_json(old).weights is None


def test_bad_weights_are_one_line_errors() -> None:
    data = {"format": "almostsure-controller/2", "initial": [0], "updates": [],
            "nodes": [{"id": 0, "actions": ["a", "b"], "weights": {"a": 1, "b": 0}}]}
    with pytest.raises(Exception) as err:
        controller_from_json(data, "c.json")
    assert str(err.value) == ("c.json: nodes[0].weights must give a positive number for each "
                              "action of the node")


def test_show_controller(tmp_path: Path, capsys) -> None:
    out = tmp_path / "c.json"
    assert main(["check", str(YES_MODEL), "--quiet", "--controller", str(out)]) == EXIT_WINNING
    capsys.readouterr()
    assert main(["show-controller", str(out)]) == EXIT_WINNING
    assert capsys.readouterr().out == """\
controller of "learn the world once, then exploit": 6 nodes, initial node 0
node 0  (Y={s0} R={})
  plays a
  a: zo -> 1
node 1  (Y={L, R} R={})
  plays a
  a: zb -> 3; zg -> 2
node 2  (Y={gL@2, gL} R={gL@2})
  plays a
  a: zo -> 4
node 3  (Y={bR} R={} (and 1 equivalent nodes))
  plays a
  a: zo -> 5
node 4  (Y={L, L@2} R={L@2})
  plays a
  a: zg -> 2
node 5  (Y={R} R={} (and 1 equivalent nodes))
  plays b
  b: zg -> 3
"""
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "x"}', encoding="utf-8")
    assert main(["show-controller", str(bad)]) == 2
    assert capsys.readouterr().err == (
        f'almostsure: error: {bad}: not a controller: expected an object with "format": '
        '"almostsure-controller/2" (or "almostsure-controller/1")\n')


def test_text_and_dot_abbreviate_long_observations() -> None:
    g, c = _extracted()
    heavy = weighted(c, progress(g, c))
    text = show_controller(heavy, "m")
    assert "  plays a 0.9, b 0.1" in text
    long = Controller(("n",), frozenset({0}), (frozenset({"go"}),),
                      {(0, "go", "x=1, y=2"): frozenset({0}), (0, "go", "x=2, y=2"):
                       frozenset({0})})
    assert show_controller(long, "grid") == (
        'controller of "grid": 1 node, initial node 0\n'
        'observations:\n  every observation: y=2\n  o1 = "x=1"\n  o2 = "x=2"\n'
        "node 0  (n)\n  plays go\n  go: o1, o2 -> 0\n")
    dot = controller_to_dot(long, "grid")
    assert '  n0 -> n0 [label="go: *"];' in dot
    assert ('  legend [shape=note, label="every observation: y=2\\no1 = \\"x=1\\"\\no2 = '
            '\\"x=2\\""];') in dot
    flags = Controller(("n",), frozenset({0}), (frozenset({"go"}),),
                       {(0, "go", f"door={d}, lamp={l}, x=1"): frozenset({0})
                        for d in ("false", "true") for l in ("false", "true")})
    assert show_controller(flags, "f").splitlines()[1:7] == [
        "observations:", "  every observation: x=1; of door, lamp: the true ones",
        '  o1 = "none true"', '  o2 = "lamp"', '  o3 = "door"', '  o4 = "door, lamp"']
    chain = Controller(tuple(map(str, range(8))), frozenset({0}), (frozenset({"go"}),) * 8,
                       {(m, "go", "z"): frozenset({(m + 1) % 8}) for m in range(8)})
    assert "rankdir=TB" in controller_to_dot(chain, "c")      # deep: top to bottom
    assert "rankdir=LR" in controller_to_dot(long, "grid")
    assert 'size="13,8"' in dot


def test_limit_during_the_check_keeps_the_verdict(tmp_path: Path, capsys,
                                                  monkeypatch) -> None:
    """--max-memory reached in the check: YES, found but unchecked, exit status 5, the
    extracted controller written (in-process: the limit is raised where the watchdog would
    raise it)."""
    def out_of_memory(*args, **kwargs):
        raise LimitReached("memory limit of 500 MB reached")

    monkeypatch.setattr(controller_shrink, "shrink", out_of_memory)
    out = tmp_path / "c.json"
    status = main(["check", str(YES_MODEL), "--json", "--controller", str(out),
                   "--max-memory", "500"])
    assert status == EXIT_UNCHECKED == 5
    result = json.loads(capsys.readouterr().out)
    assert {k: result[k] for k in ("verdict", "controller_checked", "check_stopped",
                                   "controller_kind", "controller_output_nodes")} == {
        "verdict": True, "controller_checked": None,
        "check_stopped": "memory limit of 500 MB reached", "controller_kind": "uniform",
        "controller_output_nodes": 16}
    assert read_controller(out).num_nodes == 16
    assert main(["check", str(YES_MODEL), "--max-memory", "500"]) == 5
    line = [x for x in capsys.readouterr().out.splitlines() if x.startswith("controller:")]
    assert line == ["controller: 16 nodes, extracted, unchecked; not checked: memory limit "
                    "of 500 MB reached during the check"]


def test_state_limit_during_the_check_is_exit_status_5(tmp_path: Path) -> None:
    """The BDD engine solves without listing states; the check builds the model state by
    state and stops at --max-states: the verdict stands (a subprocess, as users run it)."""
    out = tmp_path / "c.json"
    done = subprocess.run([sys.executable, "-m", "almostsure", "check", str(GRID),
                           "--props", str(GRID_PROPS), "--property", "1", "--engine",
                           "symbolic", "--max-states", "10", "--json", "--controller",
                           str(out)], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 5, done.stderr
    result = json.loads(done.stdout)
    assert (result["verdict"], result["controller_checked"], result["check_stopped"]) == (
        True, None, "limit of 10 states (--max-states) reached by the model's reachable "
                    "states (11 found, 2 expanded)")
    assert read_controller(out).num_nodes == 107


def test_checker_reports_the_nodes_of_every_bad_bottom_scc() -> None:
    """The deterministic candidate of Hallway 2 liveness loses; ``bad_nodes`` covers the
    reported bad SCC (and the other bad ones: what step 3b randomises)."""
    from almostsure.cli import _parser
    from almostsure.loading import load_model
    from almostsure.explicit.controller_shrink import deterministic
    from almostsure.explicit.solver import solve
    args = _parser().parse_args(["check", str(ROOT / "models" / "prism" / "hallway2.prism"),
                                 "--props", str(ROOT / "models" / "prism" / "hallway.props"),
                                 "--property", "liveness"])
    g = load_model(args).pomdp
    c = solve(g).controller
    det = deterministic(g, c, progress(g, c))
    result = check_controller(g, det)
    assert not result.ok and det.num_nodes == 27
    assert {node for _, node in result.bad_scc} <= result.bad_nodes
    assert len(result.bad_nodes) == 20


def test_controllers_experiment_on_one_row(tmp_path: Path) -> None:
    """experiments/controllers.py end to end on Hallway liveness (20 seeded runs)."""
    done = subprocess.run([sys.executable, "experiments/controllers.py", "--groups", "table1",
                           "--only", "Hallway liveness", "--runs", "20", "--out",
                           str(tmp_path)], capture_output=True, text=True, cwd=ROOT,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    import csv
    [row] = list(csv.DictReader((tmp_path / "controllers.csv").open(encoding="utf-8")))
    assert {k: row[k] for k in ("instance", "objective", "uniform", "deterministic",
                                "minimised", "randomised_nodes", "kind", "reach_uniform",
                                "steps_uniform", "reach_output", "steps_output")} == {
        "instance": "T1 Hallway liveness", "objective": "reach", "uniform": "106",
        "deterministic": "24", "minimised": "24", "randomised_nodes": "0",
        "kind": "deterministic", "reach_uniform": "0.45", "steps_uniform": "82.56",
        "reach_output": "1.0", "steps_output": "12.05"}
    assert "| T1 Hallway liveness | 106 | 24 | 24 | 0 | deterministic |" in \
        (tmp_path / "controllers.md").read_text(encoding="utf-8")
