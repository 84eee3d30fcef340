"""End-to-end (subprocess) tests of what users do with an answer: controller files, DOT,
shields, verify, simulate, why-not explanations and resource limits."""

from __future__ import annotations

import json
import random
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from almostsure.explicit.check import check_controller
from almostsure.frontend.controller_json import controller_from_json
from almostsure.frontend.ir import Controller
from almostsure.frontend.pps import read_pps

ROOT = Path(__file__).resolve().parents[1]
YES_MODEL = ROOT / "models" / "pps" / "learn_then_exploit.txt"
NO_MODEL = ROOT / "models" / "pps" / "world_redrawn.txt"


def run(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "almostsure", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=timeout)


def blind_model(n: int, seed: int = 1) -> str:
    """A PPS model with one observation: belief supports and guesses explode."""
    rng = random.Random(seed)
    states = ",".join(f"{{s{i};{1 if i % 3 == 0 else 2};o;{'T' if i == 0 else 'F'}}}"
                      for i in range(n))
    lines = [f"NAME: [blind {n}] #", "OBSERVATIONS: [o] #", f"STATES: [{states}] #",
             "ACTIONS: [a,b] #"]
    for i in range(n):
        for a in "ab":
            succ = ";".join(f"s{j}" for j in sorted(rng.sample(range(n), 2)))
            lines.append(f"TRANSITIONS: [s{i},{a},{{{succ}}}] #")
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def outputs(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("outputs")
    paths = {name: folder / name for name in ("c.json", "c.dot", "shield.json")}
    done = run("check", str(YES_MODEL), "--quiet", "--controller", str(paths["c.json"]),
               "--dot", str(paths["c.dot"]), "--shield", str(paths["shield.json"]))
    assert done.returncode == 0, done.stderr
    return paths


def test_controller_json_schema(outputs) -> None:
    data = json.loads(outputs["c.json"].read_text(encoding="utf-8"))
    assert set(data) == {"format", "model", "initial", "nodes", "updates"}
    assert data["format"] == "almostsure-controller/1"
    assert [node["id"] for node in data["nodes"]] == list(range(len(data["nodes"])))
    for node in data["nodes"]:
        assert set(node) == {"id", "label", "actions"} and node["actions"]
        assert re.fullmatch(r"Y=\{.*\} R=\{.*\}( \(and \d+ equivalent nodes\))?", node["label"])
    for update in data["updates"]:
        assert set(update) == {"node", "action", "observation", "next"} and update["next"]
    assert check_controller(read_pps(YES_MODEL), controller_from_json(data)).ok


def test_dot_parses_back_to_the_controller(outputs) -> None:
    controller = controller_from_json(json.loads(outputs["c.json"].read_text(encoding="utf-8")))
    dot = outputs["c.dot"].read_text(encoding="utf-8")
    nodes = re.findall(r"^  n(\d+) \[label=", dot, re.M)
    assert sorted(map(int, nodes)) == list(range(controller.num_nodes))
    edges: dict[tuple[int, int], set[str]] = {}
    for m, n, label in re.findall(r'^  n(\d+) -> n(\d+) \[label="([^"]*)"\];', dot, re.M):
        for line in label.split("\\n"):        # "action: z1, z2", or "action: *" for all
            action, _, observations = line.partition(": ")
            every = {z for (k, a, z) in controller.update if k == int(m) and a == action}
            for z in (every if observations == "*" else observations.split(", ")):
                edges.setdefault((int(m), int(n)), set()).add(f"{action}/{z}")
    expected: dict[tuple[int, int], set[str]] = {}
    for (m, a, z), nxt in controller.update.items():
        for n in nxt:
            expected.setdefault((m, n), set()).add(f"{a}/{z}")
    assert edges == expected
    assert re.findall(r"^  start -> n(\d+);", dot, re.M) == ["0"]


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' is not installed "
                    "(.ci/run installs it)")
def test_graphviz_renders_the_dot(outputs, tmp_path) -> None:
    png = tmp_path / "c.png"
    done = subprocess.run(["dot", "-Tpng", str(outputs["c.dot"]), "-o", str(png)],
                          capture_output=True, text=True)
    assert done.returncode == 0 and done.stderr == ""
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_shield_is_the_winning_region(outputs) -> None:
    shield = json.loads(outputs["shield.json"].read_text(encoding="utf-8"))
    assert shield["format"] == "almostsure-shield/1"
    controller = controller_from_json(json.loads(outputs["c.json"].read_text(encoding="utf-8")))
    played = dict(zip((label.split(" (and ")[0] for label in controller.labels),
                      controller.actions))
    entries = {f"Y={{{', '.join(e['support'])}}} R={{{', '.join(e['guess'])}}}": e
               for e in shield["entries"]}
    assert set(played) <= set(entries)           # the controller lives in the winning region
    for label, actions in played.items():        # and plays one of the allowed actions
        assert len(actions) == 1 and actions <= set(entries[label]["actions"])
    # The whole shield, played permissively, is itself a winning controller.
    labels = sorted(entries)
    index = {label: i for i, label in enumerate(labels)}
    update = {}
    for i, label in enumerate(labels):
        for step in entries[label]["next_guesses"]:
            support = _next_support(shield, entries[label], step)
            update[(i, step["action"], step["observation"])] = frozenset(
                index[f"Y={{{', '.join(support)}}} R={{{', '.join(g)}}}"]
                for g in step["guesses"])
    initial = frozenset({index["Y={s0} R={}"]})
    whole = Controller(tuple(labels), initial,
                       tuple(frozenset(entries[label]["actions"]) for label in labels), update)
    assert check_controller(read_pps(YES_MODEL), whole).ok


def _next_support(shield: dict, entry: dict, step: dict) -> list[str]:
    """The support after (action, observation): the one that all listed guesses lie in."""
    candidates = [e["support"] for e in shield["entries"]
                  if all(set(g) <= set(e["support"]) for g in step["guesses"])
                  and e["support"] != entry["support"]
                  and any(g == e["guess"] for g in step["guesses"])]
    model = read_pps(YES_MODEL)
    names = {name: s for s, name in enumerate(model.states)}
    z = step["observation"]
    for support in candidates:
        base = {name.split("@")[0] for name in support}
        if all(model.observations[model.observation[names[b]]] == z for b in base):
            return support
    raise AssertionError(f"no support for {step}")


def _hand_written(world_r_action: str) -> dict:
    """Play a once to learn the world, then a for ever in world L, ``world_r_action`` in R."""
    nodes = [("start", "a"), ("learn", "a"), ("world L", "a"), ("world R", world_r_action)]
    updates = [(0, "a", "zo", 1), (1, "a", "zg", 2), (1, "a", "zb", 3), (2, "a", "zo", 2),
               (2, "a", "zg", 2)]
    updates += [(3, world_r_action, z, 3) for z in ("zo", "zg", "zb")]
    return {"format": "almostsure-controller/1", "model": "hand", "initial": [0],
            "nodes": [{"id": i, "label": label, "actions": [a]}
                      for i, (label, a) in enumerate(nodes)],
            "updates": [{"node": m, "action": a, "observation": z, "next": [n]}
                        for m, a, z, n in updates]}


def test_verify_accepts_ours_and_rejects_a_mutated_controller(outputs, tmp_path) -> None:
    done = run("verify", str(YES_MODEL), str(outputs["c.json"]))
    assert done.returncode == 0
    assert done.stdout.startswith("controller accepted: 8 reachable configurations")
    hand = tmp_path / "hand.json"
    hand.write_text(json.dumps(_hand_written("b")), encoding="utf-8")
    done = run("verify", str(YES_MODEL), str(hand))
    assert (done.returncode, done.stdout.splitlines()[0]) == (0, (
        "controller accepted: 8 reachable configurations, 2 bottom SCCs, all with even "
        "minimum priority"))
    mutated = tmp_path / "mutated.json"
    mutated.write_text(json.dumps(_hand_written("a")), encoding="utf-8")
    done = run("verify", str(YES_MODEL), str(mutated))
    assert done.returncode == 1
    assert done.stdout.splitlines()[0] == (
        "controller rejected: a reachable bottom SCC has odd minimum priority 1 "
        "(size 2, entered at (bR, 3))")
    assert "(R, 3)" in done.stdout


def test_simulate_is_reproducible_with_a_seed(outputs) -> None:
    first = run("simulate", str(YES_MODEL), str(outputs["c.json"]), "--steps", "12",
                "--seed", "7")
    again = run("simulate", str(YES_MODEL), str(outputs["c.json"]), "--steps", "12",
                "--seed", "7")
    assert first.returncode == 0 and first.stdout == again.stdout
    rows = first.stdout.splitlines()
    assert rows[0] == "time | state | observation | node | action | support size | priority"
    assert rows[1] == "0 | s0 | zi | 0 | a | 1 | 3" or rows[1] == "0 | s0 | zi | 0 | b | 1 | 3"
    assert len(rows) == 14
    many = run("simulate", str(YES_MODEL), str(outputs["c.json"]), "--steps", "40",
               "--runs", "50", "--seed", "1")
    assert many.stdout == ("50 of 50 runs had an even minimum priority over the second half "
                           "(1.000)\n")


def test_why_not_on_a_known_no_example() -> None:
    done = run("check", str(NO_MODEL), "--quiet")
    assert done.returncode == 1
    assert ("why not:    the initial belief {s0} is losing; no belief reachable by enabled "
            "actions holds a state from which every continuation misses the parity objective "
            "of the file, so the loss comes from chance and from what the controller cannot "
            "observe" in done.stdout.splitlines())


def test_timeout_is_honoured(tmp_path) -> None:
    model = tmp_path / "blind.txt"
    model.write_text(blind_model(30), encoding="utf-8")
    start = time.perf_counter()
    done = run("check", str(model), "--timeout", "1", "--quiet")
    # the run alone would take minutes; the margin covers Python's start-up on a loaded machine
    assert time.perf_counter() - start < 8
    assert done.returncode == 3
    assert re.fullmatch(r"almostsure: stopped: time limit of 1 s reached during \w+; "
                        r"statistics so far: states 30, .*\n", done.stderr)


def test_memory_limit_stops_cleanly(tmp_path) -> None:
    model = tmp_path / "blind.txt"
    model.write_text(blind_model(30), encoding="utf-8")
    done = run("check", str(model), "--max-memory", "300", "--quiet", timeout=120)
    assert done.returncode == 3
    assert re.fullmatch(r"almostsure: stopped: memory limit of 300 MB reached during \w+; "
                        r"statistics so far: .*\n", done.stderr)
