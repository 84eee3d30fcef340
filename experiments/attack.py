"""A standing attack on the command line (issue 17): a few hundred hostile runs, each counted.

    nice -n 19 python -m experiments.attack [--seed S] [--jobs J] [--only KIND] [--output NAME]

Generates the cases of :func:`cases` (output paths, stale outputs, signals, concurrent runs,
limit values, unbounded inputs, numbers, text and encodings, random mutations of the bundled
models, and the slow corners of the issue; signals while the installed command starts up, and
runs SIGKILLed while writing, then run again), runs each in a fresh ``python -m almostsure`` in
a folder of its own with a wall-clock cap (a *hang* past it) and an address-space cap, and
classifies the result: an answer (0/1), a clean error (2, one line ``almostsure: error:``), a
limit stop (3, one line ``almostsure: stopped:``), a signal stop (130/143), an internal error
(4) or a *traceback* (``Traceback`` on stderr, or killed by a signal).  Every case folder holds
copies of the inputs and the complete outputs of an earlier run; after the run the inputs must
be unchanged (SHA-256), no temporary may be left, and the outputs must be the earlier set
(failures, signals), none of the named ones (limit stops) or one consistent new set (answers):
anything else is a *damaged* folder.  A run with ``--timeout T`` must end within T + 2 s past
the start-up (the median wall time of a trivial run), one with ``--max-memory M`` within
1.1 M of peak resident memory.  Writes ``results/NAME.md`` (default ``attack``), keeping the
hand-written section "Issue 17 checklist" of the file it replaces.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import resource
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
YES = ROOT / "models" / "pps" / "learn_then_exploit.txt"
NO = ROOT / "models" / "pps" / "world_redrawn.txt"
SHUTTLE = ROOT / "models" / "prism" / "shuttle.prism"
HOA = 'HOA: v1\nStates: 1\nStart: 0\nAP: 1 "delivery"\nAcceptance: 1 Inf(0)\n--BODY--\n' \
      'State: 0\n[t] 0 {0}\n--END--\n'
PROPS = 'Pmax=? [ F "delivery" ]\n'
SIX_PAIRS = " & ".join(f'(G F "a{i}" | F G "b{i}")' for i in range(6))
DRN = ("@type: POMDP\n@model\nstate 0 {0} init\n\taction a\n\t\t0 : 0.5\n\t\t1 : 0.5\n"
       "state 1 {1} goal\n\taction a\n\t\t1 : 1\n")
CASSANDRA = ("discount: 0.9\nvalues: reward\nstates: 2\nactions: 1\nobservations: 2\n"
             "start: 1 0\nT: 0 : 0 : 1 1.0\nT: 0 : 1 : 1 1.0\nO: 0 : 0 : 0 1.0\n"
             "O: 0 : 1 : 1 1.0\n")
OUTPUTS = {"--controller": "c.json", "--dot": "c.dot", "--shield": "s.json"}
WALL_CAP_S = 60
ADDRESS_CAP_MB = 4000
TIME_SLACK_S = 2.0
MEMORY_SLACK = 1.10


@dataclass
class Run:
    """One hostile run: ``argv`` after ``almostsure`` ({in} and {out} are the case's
    folders), what goes on standard input, into the FIFO ``in/fifo`` or to the process as a
    signal, and the statuses it may end with (None: any clean one)."""

    argv: list[str]
    named: tuple[str, ...] = ()           # output files (in out/) the command line names
    stdin: bytes | None = None
    env: dict[str, str] = field(default_factory=dict)
    fifo: bytes | None = None             # written to in/fifo once the run opens it,
    fifo_repeat: int = 1                  # this many times
    signal_after: tuple[float, int] | None = None
    expect: frozenset[int] | None = None
    stdout_to: str | None = None          # a file instead of a pipe (e.g. /dev/full)
    partner: list[str] | None = None      # a concurrent run on the same outputs
    files: dict[str, bytes] = field(default_factory=dict)   # extra inputs, in in/
    installed: bool = False               # the installed ``almostsure`` command (its entry point)
    killed_first: str | None = None       # first the same run SIGKILLed at this call (KILL_AT)


@dataclass(frozen=True)
class Case:
    kind: str
    name: str
    run: Run


@dataclass
class Result:
    case: Case
    outcome: str
    status: int | None
    wall_s: float
    peak_mb: float
    problems: list[str]
    stderr: str
    argv: list[str]
    note: str = ""


# ---- the cases --------------------------------------------------------------------------------


def outputs(folder: str = "{out}", names: dict[str, str] = OUTPUTS) -> list[str]:
    return [part for option, name in names.items() for part in (option, f"{folder}/{name}")]


def cases(seed: int) -> list[Case]:
    rng = random.Random(seed)
    found: list[Case] = []
    for make in (output_cases, stale_cases, signal_cases, startup_signal_cases, killed_cases,
                 concurrent_cases, limit_value_cases, unbounded_cases, number_cases, text_cases,
                 mutation_cases, slow_cases):
        found += make(rng)
    return found


def output_cases(rng: random.Random) -> list[Case]:
    found = []
    bad = {"a folder": "{out}", "a missing folder": "{out}/no/c.json",
           "a read-only folder": "{in}/ro/c.json", "a read-only file": "{in}/ro.json",
           "a FIFO": "{in}/fifo", "a socket": "{in}/sock", "-": "-"}
    inputs = {"pps": (["check", "{in}/model.txt"], {
                  "the model": "{in}/model.txt", "a symlink to the model": "{in}/model-link.txt",
                  "a hard link to the model": "{in}/model-hard.txt"}),
              "props": (["check", "{in}/shuttle.prism", "--props", "{in}/goal.props"], {
                  "the model": "{in}/shuttle.prism", "the props file": "{in}/goal.props"}),
              "hoa": (["check", "{in}/shuttle.prism", "--hoa", "{in}/goal.hoa"], {
                  "the model": "{in}/shuttle.prism", "the HOA file": "{in}/goal.hoa"})}
    for option in OUTPUTS:
        for base, (model, own) in inputs.items():
            for what, path in {**own, **bad}.items():
                found.append(Case("outputs", f"{option} is {what} ({base})", Run(
                    [*model, option, path, "--quiet"], expect=frozenset({2}))))
        found.append(Case("outputs", f"{option} is a symlink to a new file", Run(
            ["check", "{in}/model.txt", option, "{out}/link", "--quiet"],
            expect=frozenset({0}))))
    found.append(Case("outputs", "two outputs are one file", Run(
        ["check", "{in}/model.txt", "--controller", "{out}/x", "--dot", "{out}/x", "--quiet"],
        expect=frozenset({2}))))
    return found


def stale_cases(rng: random.Random) -> list[Case]:
    every = tuple(OUTPUTS.values())
    return [
        Case("stale", "NO answer", Run(["check", "{in}/no.txt", *outputs(), "--quiet"], every,
                                       expect=frozenset({1}))),
        Case("stale", "--max-states stop", Run(["check", "{in}/model.txt", "--max-states", "10",
                                                *outputs(), "--quiet"], every,
                                               expect=frozenset({3}))),
        Case("stale", "--timeout stop", Run(["check", "{in}/blind.txt", "--timeout", "1",
                                             *outputs(), "--quiet"], every,
                                            expect=frozenset({3}))),
        Case("stale", "--max-memory stop", Run(["check", "{in}/blind.txt", "--max-memory",
                                                "150", *outputs(), "--quiet"], every,
                                               expect=frozenset({3}))),
        Case("stale", "bad input", Run(["check", "{in}/bad.txt", *outputs(), "--quiet"], every,
                                       expect=frozenset({2}))),
        Case("stale", "YES again", Run(["check", "{in}/model.txt", *outputs(), "--quiet"], every,
                                       expect=frozenset({0}))),
    ]


def signal_cases(rng: random.Random) -> list[Case]:
    found = []
    for signum, status in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
        for _ in range(6):
            delay = round(rng.uniform(0.0, 3.0), 2)
            found.append(Case("signals", f"{signal.Signals(signum).name} {delay} s into the run",
                              Run(["check", "{in}/fifo", *outputs(), "--quiet"],
                                  tuple(OUTPUTS.values()), fifo=BLIND.encode(),
                                  signal_after=(delay, signum),
                                  expect=frozenset({status}))))
    return found


def startup_signal_cases(rng: random.Random) -> list[Case]:
    """Ctrl-C and SIGTERM to the installed command from 0.1 s on: while it imports the
    engines (about a second) or once it runs."""
    found = []
    for signum, status in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
        for _ in range(5):
            delay = round(rng.uniform(0.1, 1.5), 2)
            found.append(Case("start-up signals", f"{signal.Signals(signum).name} {delay} s "
                              "after the start", Run(
                                  ["check", "{in}/blind.txt", *outputs(), "--quiet"],
                                  tuple(OUTPUTS.values()), signal_after=(delay, signum),
                                  installed=True, expect=frozenset({status}))))
    return found


KILL_AT = {"the first temporary's fsync": ("fsync", 1),
           "the second temporary's fsync": ("fsync", 2), "the first rename": ("replace", 1)}
KILLED = """
import os, signal, sys
import almostsure.cli as cli
call, count = sys.argv.pop(1), int(sys.argv.pop(1))
real, calls = getattr(os, call), []
def killing(*args):
    calls.append(args)
    if len(calls) == count:
        os.kill(os.getpid(), signal.SIGKILL)
    return real(*args)
setattr(os, call, killing)
sys.exit(cli.main(sys.argv[1:]))
"""


def killed_cases(rng: random.Random) -> list[Case]:
    """A run SIGKILLed while it writes its outputs (which no program can clean up after),
    then the same run again: the second must remove the first's temporaries and leave one
    complete set."""
    found = []
    for where in KILL_AT:
        for model, status in (("model.txt", 0), ("no.txt", 1), ("other.txt", 0)):
            if model == "no.txt" and where == "the second temporary's fsync":
                continue                  # a NO answer writes one output, the shield
            found.append(Case("killed", f"SIGKILL at {where}, {model} run again", Run(
                ["check", f"{{in}}/{model}", *outputs(), "--quiet"], tuple(OUTPUTS.values()),
                killed_first=where, expect=frozenset({status}))))
    return found


def concurrent_cases(rng: random.Random) -> list[Case]:
    found = []
    for i in range(10):
        names = dict(list(OUTPUTS.items())[:2 + i % 2])
        found.append(Case("concurrent", f"two runs, {len(names)} outputs, round {i}", Run(
            ["check", "{in}/model.txt", *outputs(names=names), "--quiet"],
            tuple(names.values()), expect=frozenset({0}),
            partner=["check", "{in}/other.txt", *outputs(names=names), "--quiet"])))
    return found


def limit_value_cases(rng: random.Random) -> list[Case]:
    bad = {"--timeout": ["-1", "0", "nan", "inf", "-inf", "1e300", "1e10", "", " 5", "5s", "٣",
                         "²", "0x10", "1_0"],
           "--max-memory": ["0", "-5", "1.5", "²", "9" * 30, "1e3"],
           "--max-nodes": ["-1", "0"], "--max-states": ["0", "9" * 5000, "-2"]}
    found = [Case("limit values", f"check {option} {value[:12]!r}", Run(
        ["check", "{in}/model.txt", option, value], expect=frozenset({2})))
        for option, values in bad.items() for value in values]
    for command, option, value in (("simulate", "--runs", "0"), ("simulate", "--runs", "-1"),
                                   ("simulate", "--steps", "0"), ("simulate", "--steps", "1e3"),
                                   ("simulate", "--timeout", "nan"),
                                   ("verify", "--timeout", "-1"), ("verify", "--max-memory", "0"),
                                   ("simulate", "--max-memory", "²")):
        found.append(Case("limit values", f"{command} {option} {value!r}", Run(
            [command, "{in}/model.txt", "{in}/c.json", option, value], expect=frozenset({2}))))
    return found


def unbounded_cases(rng: random.Random) -> list[Case]:
    three, two = frozenset({3}), frozenset({2})
    return [
        Case("unbounded", "/dev/zero", Run(["check", "/dev/zero", "--quiet"], expect=two)),
        Case("unbounded", "/dev/zero --max-memory 100", Run(
            ["check", "/dev/zero", "--max-memory", "100", "--quiet"], expect=three)),
        Case("unbounded", "/dev/zero --timeout 1", Run(
            ["check", "/dev/zero", "--timeout", "1", "--quiet"], expect=frozenset({2, 3}))),
        Case("unbounded", "/dev/urandom", Run(["check", "/dev/urandom", "--quiet"], expect=two)),
        Case("unbounded", "--props /dev/zero", Run(
            ["check", "{in}/shuttle.prism", "--props", "/dev/zero", "--max-memory", "120",
             "--quiet"], expect=three)),
        Case("unbounded", "--hoa /dev/urandom", Run(
            ["check", "{in}/shuttle.prism", "--hoa", "/dev/urandom", "--quiet"], expect=two)),
        Case("unbounded", "verify CONTROLLER=/dev/zero", Run(
            ["verify", "{in}/model.txt", "/dev/zero", "--max-memory", "100"], expect=three)),
        Case("unbounded", "FIFO without a writer --timeout 1", Run(
            ["check", "{in}/fifo", "--timeout", "1", "--quiet"], expect=three)),
        Case("unbounded", "--props FIFO without a writer --timeout 1", Run(
            ["check", "{in}/shuttle.prism", "--props", "{in}/fifo", "--timeout", "1",
             "--quiet"], expect=three)),
        Case("unbounded", "verify FIFO --timeout 1", Run(
            ["verify", "{in}/fifo", "{in}/c.json", "--timeout", "1"], expect=three)),
        Case("unbounded", "simulate FIFO --timeout 1", Run(
            ["simulate", "{in}/fifo", "{in}/c.json", "--timeout", "1"], expect=three)),
        Case("unbounded", "endless FIFO --timeout 2", Run(
            ["check", "{in}/fifo", "--timeout", "2", "--quiet"], fifo=b"x" * 2**20,
            fifo_repeat=2048, expect=frozenset({2, 3}))),
        Case("unbounded", "endless FIFO --max-memory 100", Run(
            ["check", "{in}/fifo", "--max-memory", "100", "--quiet"], fifo=b"x" * 2**20,
            fifo_repeat=2048, expect=frozenset({2, 3}))),
        Case("unbounded", "simulate --steps 10^9 --timeout 3", Run(
            ["simulate", "{in}/model.txt", "{in}/c.json", "--steps", "1000000000", "--timeout",
             "3"], expect=three, stdout_to=os.devnull)),
        Case("unbounded", "simulate --runs 10^9 --steps 50 --timeout 3 --max-memory 200", Run(
            ["simulate", "{in}/model.txt", "{in}/c.json", "--steps", "50", "--runs",
             "1000000000", "--timeout", "3", "--max-memory", "200"], expect=three)),
        Case("unbounded", "translate 6 Rabin-like conjuncts --timeout 3", Run(
            ["translate", SIX_PAIRS, "--stats", "--timeout", "3"], expect=three)),
        Case("unbounded", "translate 6 Rabin-like conjuncts --max-memory 150", Run(
            ["translate", SIX_PAIRS, "--stats", "--max-memory", "150"], expect=three)),
        Case("unbounded", "translate 6 Rabin-like conjuncts --max-states 50", Run(
            ["translate", SIX_PAIRS, "--stats", "--max-states", "50"], expect=three)),
        Case("unbounded", "blind model --timeout 2", Run(
            ["check", "{in}/blind.txt", "--timeout", "2", "--quiet"], expect=three)),
        Case("unbounded", "blind model --max-memory 200", Run(
            ["check", "{in}/blind.txt", "--max-memory", "200", "--quiet"], expect=three)),
    ]


def _prism(const: str = "1", guard: str = "true") -> str:
    return ("pomdp\nobservables o endobservables\nconst int N = " + const + ";\nmodule m\n"
            "  o : bool init false;\n  [a] " + guard + " -> (o'=true);\nendmodule\n")


def number_cases(rng: random.Random) -> list[Case]:
    found = []
    numbers = {f"{n} digits": "9" * n for n in (11, 20, 4300, 4301, 5000, 100_000)}
    numbers.update({"superscript two": "²", "Arabic-Indic three": "٣", "fullwidth one": "１",
                    "leading zeros": "0" * 5000 + "1"})
    goal = ["--prop", 'Pmax=? [ F o ]']
    for label, digits in numbers.items():
        places = {
            "PRISM constant": (["check", "{in}/n.prism", *goal], {"n.prism": _prism(digits)}),
            "PRISM guard": (["check", "{in}/n.prism", *goal],
                            {"n.prism": _prism(guard=f"N<{digits}")}),
            "--const": (["check", "{in}/c.prism", *goal, "--const", f"N={digits}"],
                        {"c.prism": _prism().replace("N = 1", "N")}),
            "props file": (["check", "{in}/shuttle.prism", "--props", "{in}/n.props"],
                           {"n.props": f"Pmax=? [ F s={digits} ]\n"}),
            "--prop": (["check", "{in}/shuttle.prism", "--prop", f"Pmax=? [ F s={digits} ]"], {}),
            "--ltl": (["check", "{in}/shuttle.prism", "--ltl", f"F s={digits}"], {}),
            "--parity": (["check", "{in}/shuttle.prism", "--parity", digits], {}),
            "--property": (["check", "{in}/shuttle.prism", "--props", "{in}/goal.props",
                            "--property", digits], {}),
            "HOA States": (["check", "{in}/shuttle.prism", "--hoa", "{in}/n.hoa"],
                           {"n.hoa": HOA.replace("States: 1", f"States: {digits}")}),
            "HOA acc-name": (["check", "{in}/shuttle.prism", "--hoa", "{in}/n.hoa"],
                             {"n.hoa": HOA.replace("Acceptance:", f"acc-name: parity min even "
                                                   f"{digits}\nAcceptance:")}),
            "HOA edge target": (["check", "{in}/shuttle.prism", "--hoa", "{in}/n.hoa"],
                                {"n.hoa": HOA.replace("[t] 0", f"[t] {digits}")}),
            "DRN target": (["check", "{in}/n.drn", "--prop", 'Pmax=? [ F "goal" ]'],
                           {"n.drn": DRN.replace("1 : 0.5", f"{digits} : 0.5")}),
            "DRN @nr_states": (["check", "{in}/n.drn", "--prop", 'Pmax=? [ F "goal" ]'],
                               {"n.drn": DRN.replace("@model", f"@nr_states\n{digits}\n@model")}),
            "PPS priority": (["check", "{in}/n.txt"],
                             {"n.txt": YES.read_text(encoding="utf-8").replace(";3;", f";{digits};",
                                                                                1)}),
            "Cassandra states": (["check", "{in}/n.pomdp", "--target", "1"],
                                 {"n.pomdp": CASSANDRA.replace("states: 2", f"states: {digits}")}),
            "controller node id": (["verify", "{in}/model.txt", "{in}/n.json"],
                                   {"n.json": CONTROLLER.replace('"initial": [0]',
                                                                 f'"initial": [{digits}]')}),
        }
        for place, (argv, files) in places.items():
            found.append(Case("numbers", f"{label} in {place}", Run(
                [*argv, "--quiet"] if argv[0] == "check" else argv,
                files={k: v.encode() for k, v in files.items()})))
    for depth in range(1, 6):
        expr = "2"
        for _ in range(depth):
            expr = f"pow({expr},64)"
        found.append(Case("numbers", f"pow nested {depth} deep", Run(
            ["check", "{in}/n.prism", *goal, "--quiet"], files={"n.prism": _prism(expr).encode()})))
    return found


def text_cases(rng: random.Random) -> list[Case]:
    found = []
    cr = {"cr.txt": (YES, ["check", "{in}/cr.txt"]),
          "cr.prism": (SHUTTLE, ["check", "{in}/cr.prism", "--props", "{in}/goal.props"])}
    for name, (source, argv) in cr.items():
        for ending in ("\r", "\r\n"):
            text = source.read_bytes().replace(b"\n", ending.encode())
            found.append(Case("text", f"{source.name} with {ending!r} line endings", Run(
                [*argv, "--quiet"], files={name: text}, expect=frozenset({0}))))
    for what, (argv, data) in {
        "model": (["check", "-", "--quiet"], YES.read_bytes()),
        "props": (["check", "{in}/shuttle.prism", "--props", "-", "--quiet"], PROPS.encode()),
        "HOA": (["check", "{in}/shuttle.prism", "--hoa", "-", "--quiet"], HOA.encode()),
        "controller": (["verify", "{in}/model.txt", "-"], CONTROLLER.encode()),
    }.items():
        found.append(Case("text", f"standard input as the {what}", Run(argv, stdin=data)))
    found += [
        Case("text", "standard input twice", Run(["check", "-", "--props", "-"], stdin=b"",
                                                 expect=frozenset({2}))),
        Case("text", "full standard output", Run(["check", "{in}/model.txt", "--quiet"],
                                                 stdout_to="/dev/full", expect=frozenset({2}))),
        Case("text", "ASCII-only terminal, non-ASCII path", Run(
            ["check", "{in}/modèle-absent.txt"], env={"PYTHONIOENCODING": "ascii"},
            expect=frozenset({2}))),
        Case("text", "ASCII-only terminal, non-ASCII model name", Run(
            ["check", "{in}/accent.txt", "--quiet"], env={"PYTHONIOENCODING": "ascii"},
            files={"accent.txt": YES.read_bytes().replace(b"learn", "léarn".encode())},
            expect=frozenset({0}))),
        Case("text", "non-UTF-8 model file name", Run(
            ["check", "{in}/m\udce9.txt", "--quiet", "--controller", "{out}/c\udcff.json"],
            files={"m\udce9.txt": YES.read_bytes()}, expect=frozenset({0}))),
        Case("text", "non-UTF-8 missing file name", Run(["check", "{in}/\udce9t\udce9.txt"],
                                                        expect=frozenset({2}))),
        Case("text", "NUL bytes in the model", Run(["check", "{in}/nul.txt"],
                                                   files={"nul.txt": b"\x00" * 5000},
                                                   expect=frozenset({2}))),
    ]
    return found


def mutation_cases(rng: random.Random) -> list[Case]:
    """Random edits of the bundled inputs: huge numbers, NULs, deep nesting, CRs, bytes."""
    sources = {"m.txt": (YES.read_bytes(), ["check", "{in}/m.txt", "--quiet"]),
               "m.prism": (SHUTTLE.read_bytes(), ["check", "{in}/m.prism", "--props",
                                                  "{in}/goal.props", "--quiet"]),
               "m.props": (PROPS.encode(), ["check", "{in}/shuttle.prism", "--props",
                                            "{in}/m.props", "--quiet"]),
               "m.hoa": (HOA.encode(), ["check", "{in}/shuttle.prism", "--hoa", "{in}/m.hoa",
                                        "--quiet"]),
               "m.drn": (DRN.encode(), ["check", "{in}/m.drn", "--prop", 'Pmax=? [ F "goal" ]',
                                        "--quiet"]),
               "m.pomdp": (CASSANDRA.encode(), ["check", "{in}/m.pomdp", "--target", "1",
                                                "--quiet"]),
               "m.json": (CONTROLLER.encode(), ["verify", "{in}/model.txt", "{in}/m.json"])}
    pieces = [b"9" * 5000, b"\x00", b"(" * 3000, b"\r", b"\xff\xfe", "²".encode(), b"-" * 100,
              b"1e999", b"nan", b"[" * 3000, b"\n" * 1000, b'"', b"//", b"/*"]
    found = []
    for name, (text, argv) in sources.items():
        for i in range(12):
            data = bytearray(text)
            for _ in range(rng.randint(1, 4)):
                at = rng.randrange(len(data) + 1)
                if rng.random() < 0.7:
                    data[at:at] = rng.choice(pieces)
                else:
                    del data[at:at + rng.randint(1, 40)]
            if i == 0:
                data = data[:rng.randrange(len(data) + 1)]
            found.append(Case("mutations", f"{name} #{i}", Run(
                [*argv, "--timeout", "20", "--max-memory", "1500"],
                files={name: bytes(data)})))
    return found


def slow_cases(rng: random.Random) -> list[Case]:
    """The issue's slow corners, under --timeout 20 --max-memory 1500, and the 16-bit ranges
    under tighter limits for both engines: a counter to 65535 in one observation (supports
    of every size) and the same counter observable (65536 observations)."""
    limits = ["--timeout", "20", "--max-memory", "1500", "--quiet"]
    wide = _prism(guard="true").replace("o : bool init false;",
                                        "o : bool init false;\n  x : [0..65535] init 0;")
    counter = ("pomdp\nobservables o endobservables\nmodule m\n  o : bool init false;\n"
               "  x : [0..65535] init 0;\n  [a] x<65535 -> 0.5:(x'=x+1) + 0.5:(x'=x);\n"
               "  [a] x=65535 -> (o'=true);\nendmodule\n")
    observed = counter.replace("observables o", "observables o, x")
    pairs = " | ".join(f"(Fin({2 * i}) & Inf({2 * i + 1}))" for i in range(10))
    rabin = (f'HOA: v1\nStates: 1\nStart: 0\nAP: 1 "delivery"\nacc-name: Rabin 10\n'
             f"Acceptance: 20 {pairs}\n--BODY--\nState: 0\n[0] 0 {{"
             + " ".join(map(str, range(1, 20, 2))) + "}\n[!0] 0 {"
             + " ".join(map(str, range(0, 20, 2))) + "}\n--END--\n")
    found = [
        Case("slow corners", "16-bit range never used, explicit", Run(
            ["check", "{in}/w.prism", "--prop", "Pmax=? [ F o ]", *limits],
            files={"w.prism": wide.encode()})),
        Case("slow corners", "16-bit range never used, symbolic", Run(
            ["check", "{in}/w.prism", "--prop", "Pmax=? [ F o ]", "--engine", "symbolic",
             *limits], files={"w.prism": wide.encode()})),
        Case("slow corners", "HOA with 10 Rabin pairs on two edges", Run(
            ["check", "{in}/shuttle.prism", "--hoa", "{in}/r.hoa", *limits],
            files={"r.hoa": rabin.encode()}, expect=frozenset({1}))),
        Case("slow corners", "Cassandra header with a huge count", Run(
            ["check", "{in}/h.pomdp", "--target", "1", *limits], files={"h.pomdp": (
                b"discount: 0.9\nvalues: reward\nstates: 999999\nactions: 999\n"
                b"observations: 999\n")})),
        Case("slow corners", "10^5 nested parentheses in a properties file", Run(
            ["check", "{in}/shuttle.prism", "--props", "{in}/p.props", *limits],
            files={"p.props": b"Pmax=? [ F " + b"(" * 10**5 + b'"delivery"' + b")" * 10**5
                   + b" ]\n"})),
    ]
    for name, text in (("16-bit counter", counter), ("16-bit counter observed", observed)):
        for engine in ("explicit", "symbolic"):
            for limit in (["--timeout", "5"], ["--max-memory", "300", "--timeout", "40"],
                          limits[:4]):
                found.append(Case("slow corners", f"{name}, {engine}, {' '.join(limit)}", Run(
                    ["check", "{in}/x.prism", "--prop", "Pmax=? [ F o ]", "--engine", engine,
                     *limit, "--quiet"], files={"x.prism": text.encode()},
                    expect=frozenset({0, 3}))))
    return found


BLIND = ""
CONTROLLER = ""


# ---- running a case -------------------------------------------------------------------------


def prepare(folder: Path, run: Run, template: Path) -> tuple[Path, Path]:
    """in/ with the inputs, out/ with an earlier run's complete outputs."""
    inputs, out = folder / "in", folder / "out"
    shutil.copytree(template / "in", inputs, symlinks=True)
    shutil.copytree(template / "out", out)
    (inputs / "ro").mkdir()
    (inputs / "ro.json").write_text("{}\n", encoding="utf-8")
    os.link(inputs / "model.txt", inputs / "model-hard.txt")
    (inputs / "model-link.txt").symlink_to(inputs / "model.txt")
    (out / "link").symlink_to(out / "linked.json")
    os.mkfifo(inputs / "fifo")
    for name, data in run.files.items():
        (inputs / name).write_bytes(data)
    (inputs / "ro").chmod(0o555)
    (inputs / "ro.json").chmod(0o444)
    return inputs, out


def checksums(folder: Path) -> dict[str, str]:
    found = {}
    for path in sorted(folder.rglob("*")):
        if path.is_file() and not path.is_symlink():
            found[str(path.relative_to(folder))] = hashlib.sha256(path.read_bytes()).hexdigest()
    return found


def execute(case: Case, template: Path, work: Path) -> Result:
    folder = Path(tempfile.mkdtemp(dir=work))
    run = case.run
    inputs, out = prepare(folder, run, template)
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(inputs / "sock"))
    before_in, before_out = checksums(inputs), checksums(out)
    argv = [part.replace("{in}", str(inputs)).replace("{out}", str(out)) for part in run.argv]
    env = dict(os.environ, PYTHONHASHSEED="0", **run.env)
    command = [sys.executable, "-m", "almostsure"]
    killed = None
    if run.killed_first is not None:
        call, count = KILL_AT[run.killed_first]
        done = subprocess.run([sys.executable, "-c", KILLED, call, str(count), *argv], cwd=ROOT,
                              env=env, capture_output=True, timeout=WALL_CAP_S)
        killed = (done.returncode, len(list(out.glob(".*.tmp"))))
    if run.installed:
        command = [str(Path(sys.executable).parent / "almostsure")]
    stdout = open(run.stdout_to, "wb") if run.stdout_to else subprocess.PIPE
    began = time.perf_counter()
    procs = [subprocess.Popen([*command, *argv], cwd=ROOT, env=env, stdout=stdout,
                              stderr=subprocess.PIPE, stdin=subprocess.PIPE if run.stdin
                              is not None else subprocess.DEVNULL)]
    if run.partner:
        procs.append(subprocess.Popen(
            [*command, *[p.replace("{in}", str(inputs)).replace("{out}", str(out))
                         for p in run.partner]], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE))
    for proc in procs:
        _cap(proc.pid)
    feeder = _feed(inputs / "fifo", run, procs[0]) if run.fifo is not None else None
    if run.fifo is None and run.signal_after is not None:
        feeder = threading.Thread(target=_signal, args=(procs[0], *run.signal_after),
                                  daemon=True)
        feeder.start()
    if run.stdin is not None:
        threading.Thread(target=_write_stdin, args=(procs[0], run.stdin), daemon=True).start()
    reader = _Drain(procs[0].stdout) if stdout is subprocess.PIPE else None
    errors = [_Drain(proc.stderr) for proc in procs]
    statuses, peak_mb, hung = [], 0.0, False
    for proc in procs:
        status, peak, timed_out = _wait(proc, began)
        statuses.append(status)
        peak_mb = max(peak_mb, peak)
        hung = hung or timed_out
    wall = time.perf_counter() - began
    if feeder is not None:
        feeder.join(5)
    if reader is not None:
        reader.join()
    if run.stdout_to:
        stdout.close()
    stderr = errors[0].join()
    partner_err = errors[1].join() if len(errors) > 1 else ""
    sock.close()
    status = statuses[0]
    outcome = classify(status, stderr + partner_err, hung)
    problems = _damage(run, statuses, inputs, out, before_in, before_out, folder)
    if run.expect is not None and not hung and not set(statuses) <= run.expect:
        problems.append(f"status {statuses}, expected {sorted(run.expect)}")
    if killed is not None and killed[0] != -signal.SIGKILL:
        problems.append(f"the run to kill ended with status {killed[0]}")
    (inputs / "ro").chmod(0o755)
    shutil.rmtree(folder, ignore_errors=True)
    note = "" if killed is None else f"temporaries left by the kill: {killed[1]}"
    return Result(case, outcome, status, wall, peak_mb, problems, stderr, argv, note)


def _cap(pid: int) -> None:
    size = ADDRESS_CAP_MB * 2**20
    try:
        resource.prlimit(pid, resource.RLIMIT_AS, (size, size))
    except ProcessLookupError:
        pass


def _feed(fifo: Path, run: Run, proc: subprocess.Popen) -> threading.Thread:
    """Write ``run.fifo`` into the FIFO (opening it waits for the run to open it), then send
    the signal ``run.signal_after`` seconds later."""

    def feed() -> None:
        try:
            fd = os.open(fifo, os.O_WRONLY)
        except OSError:
            return
        try:
            with os.fdopen(fd, "wb") as writer:
                for _ in range(run.fifo_repeat):
                    if proc.returncode is not None:
                        break
                    writer.write(run.fifo)
        except (BrokenPipeError, OSError):
            pass
        if run.signal_after is not None:
            delay, signum = run.signal_after
            time.sleep(delay)
            if proc.poll() is None:
                proc.send_signal(signum)

    thread = threading.Thread(target=feed, daemon=True)
    thread.start()
    return thread


def _signal(proc: subprocess.Popen, delay: float, signum: int) -> None:
    time.sleep(delay)
    if proc.poll() is None:
        proc.send_signal(signum)


def _write_stdin(proc: subprocess.Popen, data: bytes) -> None:
    try:
        proc.stdin.write(data)
        proc.stdin.close()
    except (BrokenPipeError, OSError):
        pass


class _Drain(threading.Thread):
    """Reads a pipe to its end (so the child never blocks on a full pipe); keeps the first MB."""

    def __init__(self, pipe) -> None:
        super().__init__(daemon=True)
        self.pipe, self.kept = pipe, bytearray()
        self.start()

    def run(self) -> None:
        while chunk := self.pipe.read(65536):
            if len(self.kept) < 2**20:
                self.kept += chunk

    def join(self, timeout: float | None = None) -> str:
        super().join(timeout)
        return self.kept.decode("utf-8", errors="replace")


def _wait(proc: subprocess.Popen, began: float) -> tuple[int | None, float, bool]:
    """Status, peak resident MB and whether the wall-clock cap killed it."""
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            proc.returncode = os.waitstatus_to_exitcode(status)
            return proc.returncode, usage.ru_maxrss / 1024, False
        if time.perf_counter() - began > WALL_CAP_S:
            proc.kill()
            _, status, usage = os.wait4(proc.pid, 0)
            proc.returncode = os.waitstatus_to_exitcode(status)
            return None, usage.ru_maxrss / 1024, True
        time.sleep(0.02)


def classify(status: int | None, stderr: str, hung: bool) -> str:
    lines = stderr.splitlines()
    if hung:
        return "hang"
    if "Traceback" in stderr or status is None or status < 0:
        return "traceback"
    if status == 4:
        return "internal error"
    if status in (0, 1):
        return "answer"
    prefix = {2: "almostsure", 3: "almostsure: stopped: ", 130: "almostsure: stopped: ",
              143: "almostsure: stopped: "}.get(status)
    clean = prefix is not None and len(lines) >= 1 and lines[-1].startswith(prefix)
    name = {2: "clean error", 3: "limit stop", 130: "signal stop", 143: "signal stop"}
    return name.get(status, f"status {status}") if clean else f"unclean {status}"


def _damage(run: Run, statuses: list[int | None], inputs: Path, out: Path,
            before_in: dict[str, str], before_out: dict[str, str], folder: Path) -> list[str]:
    problems = []
    after_in = checksums(inputs)
    if after_in != before_in:
        changed = sorted(k for k in set(before_in) | set(after_in)
                         if before_in.get(k) != after_in.get(k))
        problems.append(f"inputs changed: {changed}")
    temporaries = [str(p) for p in folder.rglob(".*.tmp")]
    if temporaries:
        problems.append(f"temporaries left: {temporaries}")
    after = checksums(out)
    status = statuses[0]
    if status in (0, 1) and not run.partner:
        for name in run.named:
            if name in after and after[name] == before_out.get(name):
                problems.append(f"{name} is the earlier run's")
    elif status == 3:
        left = [name for name in run.named if name in after]
        if left:
            problems.append(f"outputs left at a limit stop: {left}")
    elif not run.partner and after != before_out:
        problems.append("the earlier outputs changed")
    if run.partner and sorted(set(run.named) & set(after)) != sorted(
            name for name in run.named if name != "s.json" or _model(out) != "other"):
        problems.append(f"an incomplete set: {sorted(after)}")
    if "c.json" in after and "c.dot" in after and _model(out) is not None and \
            f'digraph "controller: {_model(out)}"' not in (out / "c.dot").read_text(
                encoding="utf-8", errors="replace"):
        problems.append("c.json and c.dot are from different runs")
    return problems


def _model(out: Path) -> str | None:
    """The model named by out/c.json (None if it is not a controller)."""
    try:
        return json.loads((out / "c.json").read_text(encoding="utf-8")).get("model")
    except (OSError, ValueError, AttributeError):
        return None


def limits_missed(result: Result, startup_s: float) -> list[str]:
    """A limit stop later than the limit plus the start-up plus 2 s, or above 110 % of the
    memory limit."""
    argv, wall, peak_mb, problems = result.argv, result.wall_s, result.peak_mb, []
    if result.outcome != "limit stop":
        return problems
    if "--timeout" in argv:
        limit = float(argv[argv.index("--timeout") + 1])
        if wall > limit + startup_s + TIME_SLACK_S:
            problems.append(f"time limit {limit:g} s missed: {wall:.1f} s")
    if "--max-memory" in argv:
        limit = int(argv[argv.index("--max-memory") + 1])
        if peak_mb > limit * MEMORY_SLACK:
            problems.append(f"memory limit {limit} MB missed: {peak_mb:.0f} MB")
    return problems


# ---- the whole run --------------------------------------------------------------------------


def make_template(work: Path) -> Path:
    """The inputs every case copies, and the complete outputs of a YES run."""
    global BLIND, CONTROLLER
    from tests.test_cli_outputs import blind_model
    BLIND = blind_model(30)
    template = work / "template"
    inputs, out = template / "in", template / "out"
    inputs.mkdir(parents=True)
    out.mkdir()
    shutil.copy(YES, inputs / "model.txt")
    shutil.copy(NO, inputs / "no.txt")
    shutil.copy(SHUTTLE, inputs / "shuttle.prism")
    (inputs / "blind.txt").write_text(BLIND, encoding="utf-8")
    (inputs / "other.txt").write_text(
        "NAME: [other] #\nOBSERVATIONS: [o] #\nSTATES: [{s;2;o;T}] #\nACTIONS: [a] #\n"
        "TRANSITIONS: [s,a,{s}] #\n", encoding="utf-8")
    (inputs / "bad.txt").write_text("NAME: [x] #\nFOO: [] #\n", encoding="utf-8")
    (inputs / "goal.props").write_text(PROPS, encoding="utf-8")
    (inputs / "goal.hoa").write_text(HOA, encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "almostsure", "check", str(YES), "--quiet",
                           "--controller", str(inputs / "c.json")], cwd=ROOT, capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    CONTROLLER = (inputs / "c.json").read_text(encoding="utf-8")
    for name in [*OUTPUTS.values(), "linked.json"]:     # an earlier run's files
        (out / name).write_text(f"an earlier run's {name}\n", encoding="utf-8")
    return template


def startup_seconds(results: list[Result]) -> float:
    """The start-up under this run's load: the median wall time of the runs refused by the
    option parser (interpreter start-up and imports, nothing else)."""
    times = [r.wall_s for r in results if r.case.kind == "limit values"
             and r.outcome == "clean error"] or [r.wall_s for r in results]
    return statistics.median(times)


def run_all(selected: list[Case], jobs: int, template: Path, work: Path) -> Iterator[Result]:
    with ThreadPoolExecutor(jobs) as pool:
        futures = [pool.submit(execute, case, template, work) for case in selected]
        for i, future in enumerate(futures, 1):
            result = future.result()
            if result.problems or result.outcome in ("traceback", "hang", "internal error"):
                print(f"[{i}/{len(futures)}] {result.case.kind}: {result.case.name}: "
                      f"{result.outcome} {result.problems}", file=sys.stderr)
            yield result


def report(results: list[Result], seconds: float, startup_s: float, seed: int) -> str:
    outcomes = ["answer", "clean error", "limit stop", "signal stop", "internal error",
                "traceback", "hang"]
    kinds = list(dict.fromkeys(r.case.kind for r in results))
    lines = [f"# Attack run (issue 17): {len(results)} hostile cases", "",
             f"`python -m experiments.attack --seed {seed}`: {seconds:.0f} s on "
             f"{os.cpu_count()} cores (load average {os.getloadavg()[0]:.1f} at the end); "
             f"start-up and imports took {startup_s:.2f} s (median wall time of the runs the "
             "option parser refuses). "
             f"Caps per run: {WALL_CAP_S} s wall clock (a *hang* past it), {ADDRESS_CAP_MB} MB "
             "of address space. *problems*: damaged or mixed files, changed inputs, "
             "temporaries left, an unexpected exit status, or a limit missed (time: more than "
             f"{TIME_SLACK_S:g} s past the limit plus the start-up; memory: more than "
             f"{MEMORY_SLACK:.0%} of it).", "",
             "| class | cases | " + " | ".join(outcomes) + " | problems |",
             "|---|---:|" + "---:|" * (len(outcomes) + 1)]
    for kind in kinds + ["total"]:
        rows = results if kind == "total" else [r for r in results if r.case.kind == kind]
        cells = [sum(1 for r in rows if r.outcome == o) for o in outcomes]
        other = len(rows) - sum(cells)
        problems = sum(1 for r in rows if r.problems)
        lines.append(f"| {kind} | {len(rows)} | " + " | ".join(map(str, cells))
                     + f" | {problems} |" + (f" ({other} other)" if other else ""))
    lines += ["", "## Limits", "", "| case | status | wall s | peak MB | note |",
              "|---|---:|---:|---:|---|"]
    for r in results:
        if r.case.kind in ("unbounded", "slow corners", "stale", "killed"):
            note = r.note or (_last_line(r.stderr)[:90] if r.status == 3 else "")
            lines.append(f"| {r.case.kind}: {r.case.name} | {r.status} | {r.wall_s:.1f} | "
                         f"{r.peak_mb:.0f} | {note.replace('|', '/')} |")
    bad = [r for r in results if r.problems or r.outcome in ("traceback", "hang",
                                                              "internal error")]
    lines += ["", "## Cases with a problem", ""]
    lines += [f"- {r.case.kind}: {r.case.name}: {r.outcome} (status {r.status}); "
              f"{'; '.join(r.problems) or '-'}; stderr: `{_last_line(r.stderr)}`" for r in bad]
    if not bad:
        lines.append("None.")
    return "\n".join(lines) + "\n"


def _last_line(text: str) -> str:
    lines = [line for line in text.splitlines() if line.strip()]
    return (lines[-1][:200] if lines else "").replace("`", "'")


KEPT_SECTION = "## Issue 17 checklist"


def kept_sections(path: Path) -> str:
    """The hand-written part of an earlier results file (from :data:`KEPT_SECTION` on), which
    a new run keeps after its tables."""
    try:
        earlier = path.read_text(encoding="utf-8")
    except OSError:
        return ""
    at = earlier.find("\n" + KEPT_SECTION)
    return earlier[at:] if at >= 0 else ""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=17)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", help="run only the cases of this class")
    parser.add_argument("--output", default="attack", help="results/NAME.md")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="attack-") as tmp:
        work = Path(tmp)
        template = make_template(work)
        selected = [c for c in cases(args.seed) if args.only in (None, c.kind)]
        began = time.perf_counter()
        results = list(run_all(selected, args.jobs, template, work))
        startup_s = startup_seconds(results)
        for result in results:
            result.problems += limits_missed(result, startup_s)
        text = report(results, time.perf_counter() - began, startup_s, args.seed)
    target = HERE / "results" / f"{args.output}.md"
    text += kept_sections(target)
    target.write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
