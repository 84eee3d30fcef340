"""Issue 17: never destroy a user's file, never crash with a traceback, always stop at a limit.

Output paths are checked before any analysis (exit 2, one pinned line); outputs are put in
place together or not at all; a NO answer or a limit stop removes an earlier run's outputs;
a failing, interrupted or concurrent run leaves the complete previous set or the complete new
one, and never changes an input (checksums before and after).  Exit statuses: 4 for an
internal error (traceback saved to a file, and printed with ``--debug``), 130 / 143 for
Ctrl-C / SIGTERM; the temporaries a SIGKILL leaves are removed by the next run.  Limit values are
validated; reads are bounded; ``-`` is standard input.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import almostsure.cli as cli
import almostsure.frontend.limits as limits
import almostsure.frontend.textfile as textfile
from almostsure.cli import main
from almostsure.frontend.exits import Terminated
from almostsure.frontend.limits import LimitReached, Limits
from almostsure.frontend.outputs import OutputSet
from tests.test_bad_inputs import GENERATED_TEXT
from tests.test_cli_outputs import blind_model

ROOT = Path(__file__).resolve().parents[1]
YES = ROOT / "models" / "pps" / "learn_then_exploit.txt"
NO = ROOT / "models" / "pps" / "world_redrawn.txt"
SHUTTLE = ROOT / "models" / "prism" / "shuttle.prism"
GOAL = 'Pmax=? [ F "goal" ]'
OTHER_YES = ("NAME: [other] #\nOBSERVATIONS: [o] #\nSTATES: [{s;2;o;T}] #\nACTIONS: [a] #\n"
             "TRANSITIONS: [s,a,{s}] #\n")


def run(*args: str, **options) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "almostsure", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=120, **options)


def checksums(*folders: Path) -> dict[str, str]:
    """Every file under ``folders`` (hidden temporaries included) with its SHA-256."""
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest()
            for folder in folders for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def previous(tmp_path: Path) -> Path:
    """A folder with the complete outputs of an earlier run on YES."""
    out = tmp_path / "out"
    out.mkdir()
    assert main(["check", str(YES), "--quiet", *outputs(out)]) == 0
    return out


def outputs(out: Path) -> list[str]:
    return ["--controller", str(out / "c.json"), "--dot", str(out / "c.dot"),
            "--shield", str(out / "s.json")]


# ---- bad output paths: refused before any analysis ---------------------------------------------

def _bad_paths(tmp: Path) -> dict[str, tuple[list[str], str]]:
    """name -> (extra arguments, the message after 'almostsure: error: ')."""
    ro_folder = tmp / "ro"
    ro_folder.mkdir()
    ro_folder.chmod(0o555)
    ro_file = tmp / "ro.json"
    ro_file.write_text("{}\n", encoding="utf-8")
    ro_file.chmod(0o444)
    fifo = tmp / "fifo"
    os.mkfifo(fifo)
    link = tmp / "model-link.txt"
    link.symlink_to(tmp / "model.txt")
    hard = tmp / "model-hard.txt"
    os.link(tmp / "model.txt", hard)
    model, props = tmp / "model.txt", tmp / "goal.props"
    return {
        "model": (["--controller", str(model)],
                  f"--controller: '{model}' is the model file, expected a different file"),
        "model by dot": (["--dot", str(model)],
                         f"--dot: '{model}' is the model file, expected a different file"),
        "model by shield": (["--shield", str(model)],
                            f"--shield: '{model}' is the model file, expected a different file"),
        "model through a symlink": (
            ["--controller", str(link)],
            f"--controller: '{link}' is the model file, expected a different file"),
        "model through a hard link": (
            ["--controller", str(hard)],
            f"--controller: '{hard}' is the model file, expected a different file"),
        "props": (["--controller", str(props)],
                  f"--controller: '{props}' is the --props file, expected a different file"),
        "two outputs": (["--controller", str(tmp / "x"), "--dot", str(tmp / "x")],
                        f"--dot: '{tmp / 'x'}' is also the --controller output, expected a "
                        "different file"),
        "folder": (["--controller", str(tmp)],
                   f"--controller: '{tmp}' is a folder, expected a file name"),
        "missing folder": (["--dot", str(tmp / "no" / "c.dot")],
                           f"--dot: folder '{tmp / 'no'}' of '{tmp / 'no' / 'c.dot'}' does not "
                           "exist, expected an existing folder"),
        "read-only folder": (["--controller", str(ro_folder / "c.json")],
                             f"--controller: folder '{ro_folder}' of '{ro_folder / 'c.json'}' "
                             "is not writable, expected a folder where files may be created"),
        "read-only file": (["--controller", str(ro_file)],
                           f"--controller: '{ro_file}' is read-only, expected a file that may "
                           "be replaced"),
        "device": (["--controller", "/dev/null"],
                   "--controller: '/dev/null' is a character device, expected a regular file"),
        "fifo": (["--dot", str(fifo)], f"--dot: '{fifo}' is a FIFO, expected a regular file"),
        "standard output": (["--shield", "-"],
                            "--shield: standard output ('-') is not supported, expected a file "
                            "name"),
    }


BAD_PATHS = ["model", "model by dot", "model by shield", "model through a symlink",
             "model through a hard link", "props", "two outputs", "folder", "missing folder",
             "read-only folder", "read-only file", "device", "fifo", "standard output"]


@pytest.mark.parametrize("name", BAD_PATHS)
def test_bad_output_path_is_refused_before_the_analysis(
        name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The model would take minutes: the refusal comes first, and nothing changes."""
    (tmp_path / "model.txt").write_text(blind_model(30), encoding="utf-8")
    cases = _bad_paths(tmp_path)
    assert sorted(cases) == sorted(BAD_PATHS)
    extra, message = cases[name]
    props = ["--props", str(tmp_path / "goal.props")] if name == "props" else []
    if props:
        (tmp_path / "goal.props").write_text(GOAL + "\n", encoding="utf-8")
        model = ["check", str(SHUTTLE)]
        message = message.replace("model.txt", "goal.props")
    else:
        model = ["check", str(tmp_path / "model.txt")]
    before = checksums(tmp_path)
    began = time.perf_counter()
    status = main([*model, *props, *extra, "--quiet"])
    assert time.perf_counter() - began < 2
    assert (status, capsys.readouterr()) == (2, ("", f"almostsure: error: {message}\n"))
    assert checksums(tmp_path) == before


def test_a_socket_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.sock"
    with socket.socket(socket.AF_UNIX) as server:
        server.bind(str(path))
        assert main(["check", str(YES), "--controller", str(path), "--quiet"]) == 2
    assert capsys.readouterr().err == (f"almostsure: error: --controller: '{path}' is a socket, "
                                       "expected a regular file\n")


def test_standard_input_for_two_inputs_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "-", "--props", "-"]) == 2
    assert capsys.readouterr().err == (
        "almostsure: error: -: standard input ('-') is named for the model file and the "
        "--props file, expected it for one input at most\n")


# ---- what is written -----------------------------------------------------------------------


def test_a_symlink_is_followed_never_replaced(tmp_path: Path) -> None:
    real, link = tmp_path / "real.json", tmp_path / "link.json"
    real.write_text("old\n", encoding="utf-8")
    link.symlink_to(real)
    assert main(["check", str(YES), "--controller", str(link), "--quiet"]) == 0
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert json.loads(real.read_text(encoding="utf-8"))["format"] == "almostsure-controller/1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_outputs_honour_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        assert main(["check", str(YES), "--quiet", *outputs(tmp_path)]) == 0
    finally:
        os.umask(old)
    assert {p.name: p.stat().st_mode & 0o777 for p in tmp_path.iterdir()} == {
        "c.json": 0o640, "c.dot": 0o640, "s.json": 0o640}


def test_a_no_answer_removes_the_earlier_controller(previous: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """NO has a shield (the winning region) but no controller: the stale one goes."""
    assert main(["check", str(NO), "--quiet", *outputs(previous)]) == 1
    assert sorted(p.name for p in previous.iterdir()) == ["s.json"]
    assert json.loads((previous / "s.json").read_text(encoding="utf-8"))["model"] != \
        "learn the world once, then exploit"


def test_a_limit_stop_removes_every_earlier_output(previous: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(YES), "--quiet", "--max-states", "10", *outputs(previous)]) == 3
    assert list(previous.iterdir()) == []
    assert capsys.readouterr().err.startswith("almostsure: stopped: limit of 10 states")


def test_bad_input_leaves_the_earlier_outputs(previous: Path, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text("NAME: [x] #\nFOO: [] #\n", encoding="utf-8")
    before = checksums(previous, tmp_path)
    assert main(["check", str(bad), "--quiet", *outputs(previous)]) == 2
    assert checksums(previous, tmp_path) == before


def test_a_write_failure_replaces_nothing(previous: Path, monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """The disk fills up while the second temporary is written: the earlier set stays."""
    before = checksums(previous)
    calls = []

    def full_disk(fd: int) -> None:
        calls.append(fd)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full_disk)
    assert main(["check", str(YES), "--quiet", *outputs(previous)]) == 2
    assert capsys.readouterr().err == (f"almostsure: error: --dot: cannot write "
                                       f"'{previous / 'c.dot'}': No space left on device\n")
    assert checksums(previous) == before


def test_sigterm_while_writing_leaves_no_temporary(previous: Path,
                                                   monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    before = checksums(previous)

    def terminated(fd: int) -> None:
        raise Terminated

    monkeypatch.setattr(os, "fsync", terminated)
    assert main(["check", str(YES), "--quiet", *outputs(previous)]) == 143
    assert capsys.readouterr().err == "almostsure: stopped: terminated (SIGTERM)\n"
    assert checksums(previous) == before


def test_the_commit_waits_for_the_folder_lock(tmp_path: Path) -> None:
    """Another run holding the folder's lock delays our renames until it is done."""
    target = tmp_path / "c.json"
    outputs_ = OutputSet({"--controller": str(target)}, {})
    holder = os.open(tmp_path, os.O_RDONLY)
    fcntl.flock(holder, fcntl.LOCK_EX)
    writer = threading.Thread(target=outputs_.commit, args=({"--controller": "new\n"},))
    writer.start()
    time.sleep(0.3)
    assert not target.exists()
    fcntl.flock(holder, fcntl.LOCK_UN)
    os.close(holder)
    writer.join(5)
    assert target.read_text(encoding="utf-8") == "new\n"


def _hidden(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


KILLED_WHILE_RENAMING = """
import os, signal, sys
import almostsure.cli as cli
import almostsure.frontend.limits as limits
os.replace = lambda *paths: os.kill(os.getpid(), signal.SIGKILL)
cli.main(sys.argv[1:])
"""


def test_a_killed_runs_temporaries_are_removed_by_the_next_run(previous: Path,
                                                                 tmp_path: Path) -> None:
    """SIGKILL cannot be caught: killed at its first rename, a run leaves its hidden
    temporaries (controller and DOT: this model's answer has no shield) next to the complete
    previous outputs; the next run that writes there removes them."""
    other = tmp_path / "other.txt"
    other.write_text(OTHER_YES, encoding="utf-8")
    before = checksums(previous)
    killed = subprocess.run([sys.executable, "-c", KILLED_WHILE_RENAMING, "check", str(other),
                             "--quiet", *outputs(previous)], cwd=ROOT, capture_output=True,
                            text=True, timeout=60)
    assert killed.returncode == -signal.SIGKILL
    left = _hidden(previous)
    assert [name.split(".almostsure-")[0] for name in left] == [".c.dot", ".c.json"]
    assert all(name.endswith(".tmp") for name in left)
    assert {k: v for k, v in checksums(previous).items() if "/." not in k} == before
    assert main(["check", str(other), "--quiet", *outputs(previous)]) == 0
    assert sorted(p.name for p in previous.iterdir()) == ["c.dot", "c.json"]
    assert json.loads((previous / "c.json").read_text(encoding="utf-8"))["model"] == "other"


HOLDING_A_TEMPORARY = """
import sys, time
from almostsure.frontend.outputs import OutputSet
outputs = OutputSet({"--controller": sys.argv[1]}, {})
print(outputs._staged("--controller", "in progress\\n")[0], flush=True)
time.sleep(120)
"""


def test_a_live_runs_temporary_is_kept(tmp_path: Path) -> None:
    """A run still writing holds the lock on its temporary: another run's clean-up keeps it;
    once that run is killed, the next clean-up removes it.  Files that only look like
    temporaries (other names, a symlink) are never touched."""
    target = tmp_path / "c.json"
    decoys = [tmp_path / ".c.json.tmp", tmp_path / "c.json.almostsure-x.tmp"]
    for decoy in decoys:
        decoy.write_text("mine\n", encoding="utf-8")
    (tmp_path / ".c.json.almostsure-link.tmp").symlink_to(decoys[0])
    holder = subprocess.Popen([sys.executable, "-c", HOLDING_A_TEMPORARY, str(target)],
                              cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        temporary = Path(holder.stdout.readline().strip())
        assert temporary.parent == tmp_path and temporary.read_text() == "in progress\n"
        assert main(["check", str(YES), "--quiet", "--controller", str(target)]) == 0
        assert temporary.exists()
    finally:
        holder.kill()
        holder.wait(30)
    assert main(["check", str(YES), "--quiet", "--controller", str(target)]) == 0
    assert not temporary.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        ".c.json.almostsure-link.tmp", ".c.json.tmp", "c.json", "c.json.almostsure-x.tmp"]
    assert all(decoy.read_text(encoding="utf-8") == "mine\n" for decoy in decoys)


# ---- real processes: signals and concurrency ------------------------------------------------


@pytest.mark.parametrize("signum, status, line", [
    (signal.SIGINT, 130, "almostsure: stopped: interrupted\n"),
    (signal.SIGTERM, 143, "almostsure: stopped: terminated (SIGTERM)\n"),
])
def test_a_signal_gives_one_line_and_keeps_the_previous_outputs(
        signum: int, status: int, line: str, previous: Path, tmp_path: Path) -> None:
    model = tmp_path / "blind.txt"           # a FIFO: the run is past its start-up once
    os.mkfifo(model)                         # it reads the model
    before = checksums(previous, tmp_path)
    process = subprocess.Popen([sys.executable, "-m", "almostsure", "check", str(model),
                                "--quiet", *outputs(previous)], cwd=ROOT, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    with open(model, "w", encoding="utf-8") as writer:
        writer.write(blind_model(30))        # a run of minutes
    time.sleep(1)
    process.send_signal(signum)
    out, err = process.communicate(timeout=30)
    assert (process.returncode, out, err) == (status, "", line)
    assert checksums(previous, tmp_path) == before


COMMAND = Path(sys.executable).parent / "almostsure"


@pytest.mark.skipif(not COMMAND.exists(), reason="the almostsure command is not installed")
@pytest.mark.parametrize("delay", [0.3, 0.6, 1.0])
@pytest.mark.parametrize("signum, status, line", [
    (signal.SIGINT, 130, "almostsure: stopped: interrupted\n"),
    (signal.SIGTERM, 143, "almostsure: stopped: terminated (SIGTERM)\n"),
])
def test_a_signal_during_the_start_up_is_the_same_one_line(
        delay: float, signum: int, status: int, line: str, tmp_path: Path) -> None:
    """The installed command, signalled while it imports the engines (about a second) or
    just after: the line and status of a signal during the analysis, never a traceback."""
    model = tmp_path / "blind.txt"
    model.write_text(blind_model(30), encoding="utf-8")      # a run of minutes
    process = subprocess.Popen([COMMAND, "check", str(model), "--quiet"], text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(delay)
    process.send_signal(signum)
    out, err = process.communicate(timeout=30)
    assert (process.returncode, out, err) == (status, "", line)


def test_concurrent_runs_end_with_one_complete_set(tmp_path: Path) -> None:
    """Two runs write the same outputs at once, twice: the folder always holds one
    run's controller and the same run's DOT, and nothing else."""
    other = tmp_path / "other.txt"
    other.write_text(OTHER_YES, encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    names = {str(YES): "learn the world once, then exploit", str(other): "other"}
    inputs = {name: hashlib.sha256(Path(name).read_bytes()).hexdigest() for name in names}
    for _ in range(2):
        runs = [subprocess.Popen([sys.executable, "-m", "almostsure", "check", model,
                                  "--quiet", "--controller", str(out / "c.json"), "--dot",
                                  str(out / "c.dot")], cwd=ROOT, stdout=subprocess.DEVNULL)
                for model in names]
        assert [r.wait(60) for r in runs] == [0, 0]
        assert sorted(p.name for p in out.iterdir()) == ["c.dot", "c.json"]
        model = json.loads((out / "c.json").read_text(encoding="utf-8"))["model"]
        assert model in names.values()
        assert (out / "c.dot").read_text(encoding="utf-8").startswith(
            f'digraph "controller: {model}" {{')
    assert {name: hashlib.sha256(Path(name).read_bytes()).hexdigest() for name in names} == \
        inputs


# ---- exit statuses ----------------------------------------------------------------------------


def test_an_internal_error_is_one_line_and_a_saved_traceback(
        monkeypatch: pytest.MonkeyPatch, previous: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    def broken(*args: object, **options: object) -> None:
        raise RuntimeError("boom")

    monkeypatch.setattr(cli, "solve", broken)
    before = checksums(previous)
    assert main(["check", str(YES), "--quiet", *outputs(previous)]) == 4
    err = capsys.readouterr().err
    head, saved = err.split("; traceback saved to ")
    assert head == "almostsure: internal error: RuntimeError: boom"
    trace = Path(saved.rstrip("\n"))
    assert "Traceback (most recent call last)" in trace.read_text(encoding="utf-8")
    trace.unlink()
    assert checksums(previous) == before


def test_debug_prints_the_traceback_and_the_report_names_the_command(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """``--debug`` (every subcommand): the one line, then the traceback on stderr; the saved
    report starts with the command line, the working folder and the versions."""
    def broken(*args: object, **options: object) -> None:
        raise RuntimeError("boom")

    monkeypatch.setattr(cli, "solve", broken)
    monkeypatch.setattr(sys, "argv", ["almostsure", "check", str(YES), "--debug"])
    assert main(["check", str(YES), "--quiet", "--debug"]) == 4
    first, *trace = capsys.readouterr().err.splitlines()
    head, saved = first.split("; traceback saved to ")
    assert head == "almostsure: internal error: RuntimeError: boom"
    assert trace[0] == "Traceback (most recent call last):"
    assert trace[-1] == "RuntimeError: boom"
    report = Path(saved).read_text(encoding="utf-8").splitlines()
    Path(saved).unlink()
    assert report[:2] == [f"command: almostsure check {YES} --debug",
                          f"working folder: {os.getcwd()}"]
    assert report[2].startswith("almostsure 0.1.0, Python 3.")
    assert report[4:] == trace
    for command in (["verify", str(YES), str(YES)], ["simulate", str(YES), str(YES)],
                    ["translate", "F a"]):
        assert cli._parser().parse_args([*command, "--debug"]).debug


def test_out_of_memory_is_a_limit(monkeypatch: pytest.MonkeyPatch,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    def exhausted(*args: object, **options: object) -> None:
        raise MemoryError

    monkeypatch.setattr(cli, "solve", exhausted)
    assert main(["check", str(YES), "--quiet"]) == 3
    assert capsys.readouterr().err == "almostsure: stopped: out of memory\n"


def test_a_full_standard_output_is_one_line() -> None:
    with open("/dev/full", "w", encoding="utf-8") as full:
        done = subprocess.run([sys.executable, "-m", "almostsure", "check", str(YES),
                               "--quiet"], stdout=full, stderr=subprocess.PIPE, text=True,
                              cwd=ROOT, timeout=60)
    assert (done.returncode, done.stderr) == (
        2, "almostsure: error: cannot write the standard output: No space left on device\n")


# ---- limit values -----------------------------------------------------------------------------

SECONDS = "expected a positive number of seconds, at most 1000000000"
INTEGER = "expected a positive integer"


@pytest.mark.parametrize("command, option, value, expected", [
    ("check", "--timeout", "-1", SECONDS), ("check", "--timeout", "0", SECONDS),
    ("check", "--timeout", "nan", SECONDS), ("check", "--timeout", "inf", SECONDS),
    ("check", "--timeout", "1e300", SECONDS), ("check", "--timeout", "٣", SECONDS),
    ("check", "--max-memory", "0", INTEGER), ("check", "--max-memory", "-5", INTEGER),
    ("check", "--max-memory", "²", INTEGER), ("check", "--max-nodes", "-1", INTEGER),
    ("check", "--max-states", "9" * 5000, INTEGER), ("verify", "--timeout", "-1", SECONDS),
    ("verify", "--max-memory", "0", INTEGER), ("simulate", "--runs", "0", INTEGER),
    ("simulate", "--steps", "-3", INTEGER), ("simulate", "--timeout", "nan", SECONDS),
])
def test_limit_values_are_validated(command: str, option: str, value: str, expected: str,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    files = [str(YES)] + ([str(YES)] if command != "check" else [])
    with pytest.raises(SystemExit) as stop:
        main([command, *files, option, value])
    shown = value if len(value) <= 40 else value[:37] + "..."
    assert stop.value.code == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"almostsure {command}: error: argument {option}: {expected}, found '{shown}'")


def test_verify_and_simulate_stop_at_the_timeout(tmp_path: Path) -> None:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)                          # no writer: opening it waits for ever
    for command in ("verify", "simulate"):
        began = time.perf_counter()
        done = run(command, str(fifo), str(YES), "--timeout", "1")
        assert time.perf_counter() - began < 20     # start-up included, on a busy machine
        assert (done.returncode, done.stderr) == (
            3, "almostsure: stopped: time limit of 1 s reached\n")


def test_simulate_streams_a_long_trace(previous: Path) -> None:
    """A billion steps: the trace is printed as it runs (bounded memory) until the timeout."""
    done = run("simulate", str(YES), str(previous / "c.json"), "--steps", "1000000000",
               "--timeout", "2", "--max-memory", "200")
    assert done.returncode == 3
    assert done.stderr == "almostsure: stopped: time limit of 2 s reached\n"
    assert len(done.stdout.splitlines()) > 1000


SIX_PAIRS = " & ".join(f'(G F "a{i}" | F G "b{i}")' for i in range(6))


@pytest.mark.parametrize("limit, line", [
    (["--max-states", "50"], "limit of 50 states (--max-states) reached by the LTL translation "
                             "(51 states of the monitors' product)"),
    (["--timeout", "1"], "time limit of 1 s reached"),
])
def test_translate_stops_at_a_limit(limit: list[str], line: str,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    """Six Rabin-like conjuncts take our translator minutes: translate has the limits too."""
    began = time.perf_counter()
    assert main(["translate", SIX_PAIRS, "--stats", *limit]) == 3
    assert time.perf_counter() - began < 3
    assert capsys.readouterr() == ("", f"almostsure: stopped: {line}\n")


# ---- unbounded and unusual inputs -------------------------------------------------------------


def test_an_endless_file_stops_at_the_size_limit(monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(textfile, "MAX_INPUT_BYTES", 2**21)
    assert main(["check", "/dev/zero", "--quiet"]) == 2
    assert capsys.readouterr().err == ("almostsure: error: /dev/zero: the file is larger than "
                                       "2 MB, expected a smaller input file\n")


def test_an_endless_file_stops_at_the_memory_limit() -> None:
    began = time.perf_counter()
    done = run("check", "/dev/zero", "--max-memory", "80", "--quiet")
    assert time.perf_counter() - began < 30     # start-up included, on a busy machine
    assert (done.returncode, done.stderr) == (
        3, "almostsure: stopped: memory limit of 80 MB reached during parse; statistics so "
           "far: none\n")


def test_a_read_checks_the_memory_limit_between_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without waiting for the watchdog (here: never scheduled), the read stops at the first
    chunk past the limit."""
    monkeypatch.setattr(limits, "POLL_SECONDS", 3600)
    monkeypatch.setattr(limits, "resident_mb", lambda: 1000.0)
    with pytest.raises(LimitReached) as stop, Limits(None, 100):
        textfile.read_text("/dev/zero")
    assert str(stop.value) == "memory limit of 100 MB reached"
    assert textfile.BETWEEN_CHUNKS == []


def test_a_fifo_properties_file_stops_at_the_timeout(tmp_path: Path) -> None:
    """The properties file is read before the first property's run: under the limits too
    (it waited for ever)."""
    fifo = tmp_path / "fifo.props"
    os.mkfifo(fifo)
    began = time.perf_counter()
    done = run("check", str(SHUTTLE), "--props", str(fifo), "--timeout", "1", "--quiet")
    assert time.perf_counter() - began < 20     # start-up included, on a busy machine
    assert (done.returncode, done.stderr) == (3, "almostsure: stopped: time limit of 1 s reached\n")


def test_random_bytes_are_an_encoding_error_at_once(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "/dev/urandom", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("almostsure: error: /dev/urandom:") and err.endswith(
        "expected a UTF-8 text file\n")


def test_a_fifo_model_stops_at_the_timeout(tmp_path: Path) -> None:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    began = time.perf_counter()
    done = run("check", str(fifo), "--timeout", "1", "--quiet")
    assert time.perf_counter() - began < 20     # start-up included, on a busy machine
    assert (done.returncode, done.stderr) == (
        3, "almostsure: stopped: time limit of 1 s reached during parse; statistics so far: "
           "none\n")


def test_standard_input_is_a_model() -> None:
    done = run("check", "-", "--quiet", input=YES.read_text(encoding="utf-8"))
    assert done.returncode == 0
    assert done.stdout.splitlines()[0] == "model:      learn the world once, then exploit (-)"


def test_standard_input_is_a_properties_file_an_automaton_or_a_controller(
        previous: Path) -> None:
    done = run("check", str(SHUTTLE), "--props", "-", "--quiet",
               input='Pmax=? [ F "delivery" ]\n')
    assert done.returncode == 0 and "verdict:    YES" in done.stdout
    done = run("check", str(SHUTTLE), "--hoa", "-", "--quiet", input=(
        'HOA: v1\nStates: 1\nStart: 0\nAP: 1 "delivery"\nAcceptance: 1 Inf(0)\n--BODY--\n'
        "State: 0\n[0] 0 {0}\n[!0] 0\n--END--\n"))
    assert done.returncode == 0 and "verdict:    YES" in done.stdout
    done = run("verify", str(YES), "-", input=(previous / "c.json").read_text(encoding="utf-8"))
    assert done.returncode == 0 and done.stdout.startswith("controller accepted")


def test_cr_line_endings_are_read(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = tmp_path / "shuttle.prism"
    model.write_bytes(SHUTTLE.read_bytes().replace(b"\r\n", b"\n").replace(b"\n", b"\r"))
    assert main(["check", str(model), "--prop", 'Pmax=? [ F "delivery" ]', "--json"]) == \
        main(["check", str(SHUTTLE), "--prop", 'Pmax=? [ F "delivery" ]', "--json"])


def test_non_utf8_file_names_and_an_ascii_terminal(tmp_path: Path) -> None:
    folder = os.fsencode(tmp_path)
    model = folder + b"/mod\xe9le.txt"
    with open(model, "wb") as out:
        out.write(YES.read_bytes())
    done = subprocess.run([sys.executable, "-m", "almostsure", "check", model, "--quiet",
                           "--controller", folder + b"/c\xff.json"], capture_output=True,
                          cwd=ROOT, timeout=60, env={**os.environ, "PYTHONIOENCODING": "ascii"})
    assert done.returncode == 0 and done.stderr == b""
    assert b"(" + folder + b"/mod\\udce9le.txt)" in done.stdout
    assert os.path.exists(folder + b"/c\xff.json")
    missing = subprocess.run([sys.executable, "-m", "almostsure", "check",
                              folder + b"/\xe9t\xc3\xa9.txt"], capture_output=True, cwd=ROOT,
                             timeout=60, env={**os.environ, "PYTHONIOENCODING": "ascii"})
    assert (missing.returncode, missing.stderr) == (
        2, b"almostsure: error: " + folder + b"/\\udce9t\\xe9.txt: cannot read file: No such "
           b"file or directory\n")


# ---- numbers on the command line --------------------------------------------------------------

BIG = "9" * 5000
CONST_MODEL = ("pomdp\nobservables o endobservables\nconst int N;\nmodule m\n  o : bool init "
               "false;\n  [a] true -> (o'=N>0);\nendmodule\n")


@pytest.mark.parametrize("extra, message", [
    (["--prop", f"Pmax=? [ F s={BIG} ]"], "<--prop>:1:14: integer literal '" + "9" * 37
     + "...' is too large, expected at most 2147483647"),
    (["--parity", BIG], "--parity:1:1: integer literal '" + "9" * 37 + "...' is too large, "
     "expected at most 2147483647"),
    (["--parity", "s=1 ? 2 : 1²"], "--parity:1:12: expected '!=', '&', '*', '+', '-', '->', "
     "'/', '<', '<->', '<=', '<=>', '=', '=>', '>', '>=', '?', 'M', 'R', 'U', 'W', 'xor', '|' "
     "or end of input, found '²'"),
    (["--props", str(ROOT / "models" / "prism" / "unknown_grid.props"), "--property", "²"],
     f"{ROOT / 'models' / 'prism' / 'unknown_grid.props'}: no property \"²\"; the file has 1 "
     "property: 1 \"reach_avoid\": Pmax=? [ !\"trap\" U \"goal\" ]"),
])
def test_huge_and_unicode_numbers_in_options(extra: list[str], message: str,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(SHUTTLE), *extra, "--quiet"]) == 2
    assert capsys.readouterr().err == f"almostsure: error: {message}\n"


@pytest.mark.parametrize("value, message", [
    (BIG, "value '" + "9" * 37 + "...' given for constant 'N' is too large, expected at most "
     "4096 bits"),
    ("1" + "0" * 2000, "value '1" + "0" * 36 + "...' given for constant 'N' is too large, "
     "expected at most 4096 bits"),
    ("²", "value '²' given for constant 'N' is not an int"),
])
def test_huge_and_unicode_constants(value: str, message: str, tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    model = tmp_path / "c.prism"
    model.write_text(CONST_MODEL, encoding="utf-8")
    assert main(["check", str(model), "--prop", "Pmax=? [ F o ]", "--const", f"N={value}",
                 "--quiet"]) == 2
    assert capsys.readouterr().err == f"almostsure: error: {model}:3:1: {message}\n"


def test_leading_zeros_are_not_digits_too_many(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    """5000 zeros and a one is 1 (Python's digit limit counts the zeros)."""
    one = "0" * 5000 + "1"
    props = str(ROOT / "models" / "prism" / "unknown_grid.props")
    assert main(["check", str(SHUTTLE), "--props", props, "--property", one]) == \
        main(["check", str(SHUTTLE), "--props", props, "--property", "1"]) == 2
    first, again = capsys.readouterr().err.splitlines()
    assert first == again
    model = tmp_path / "c.prism"
    model.write_text(CONST_MODEL, encoding="utf-8")
    assert main(["check", str(model), "--prop", "Pmax=? [ F o ]", "--const", f"N={one}",
                 "--quiet"]) == 0
    drn = tmp_path / "z.drn"
    drn.write_text(f"@type: POMDP\n@nr_states\n{'0' * 5000}2\n@model\nstate 0 {{0}} init\n"
                   "\taction a\n\t\t0 : 0.5\n\t\t1 : 0.5\nstate 1 {1} goal\n\taction a\n"
                   "\t\t1 : 1\n", encoding="utf-8")
    assert main(["check", str(drn), "--prop", 'Pmax=? [ F "goal" ]', "--quiet"]) == 0


def test_the_files_of_the_standard_streams_are_refused(tmp_path: Path) -> None:
    """``--controller /dev/stdout`` with standard output redirected to a file, and an output
    that is the file standard input comes from, would replace those files."""
    report = tmp_path / "report.txt"
    with open(report, "w", encoding="utf-8") as out:
        done = subprocess.run([sys.executable, "-m", "almostsure", "check", str(YES),
                               "--controller", "/dev/stdout"], stdout=out,
                              stderr=subprocess.PIPE, text=True, cwd=ROOT, timeout=60)
    assert (done.returncode, done.stderr, report.read_text(encoding="utf-8")) == (
        2, "almostsure: error: --controller: '/dev/stdout' is the standard output, expected a "
           "different file\n", "")
    model = tmp_path / "m.txt"
    model.write_bytes(YES.read_bytes())
    with open(model, "rb") as source:
        done = subprocess.run([sys.executable, "-m", "almostsure", "check", "-", "--dot",
                               str(model)], stdin=source, capture_output=True, text=True,
                              cwd=ROOT, timeout=60)
    assert (done.returncode, done.stderr) == (
        2, f"almostsure: error: --dot: '{model}' is the standard input, expected a different "
           "file\n")
    assert model.read_bytes() == YES.read_bytes()


# ---- the slow corners -----------------------------------------------------------------

RABIN_10 = ('HOA: v1\nStates: 1\nStart: 0\nAP: 1 "delivery"\nacc-name: Rabin 10\n'
            "Acceptance: 20 " + " | ".join(f"(Fin({2 * i}) & Inf({2 * i + 1}))" for i in range(10))
            + "\n--BODY--\nState: 0\n[0] 0 {" + " ".join(map(str, range(1, 20, 2)))
            + "}\n[!0] 0 {" + " ".join(map(str, range(0, 20, 2))) + "}\n--END--\n")


def test_a_hoa_automaton_with_10_rabin_pairs_is_answered_at_once(tmp_path: Path) -> None:
    """About 380 bytes; its Zielonka tree over 20 colours has 10! leaves (over 30 s and
    690 MB before the colours on the same edges were merged)."""
    hoa = tmp_path / "rabin.hoa"
    hoa.write_text(RABIN_10, encoding="utf-8")
    began = time.perf_counter()
    done = run("check", str(SHUTTLE), "--hoa", str(hoa), "--json", "--timeout", "20")
    assert time.perf_counter() - began < 10     # start-up included, on a busy machine
    assert (done.returncode, done.stderr) == (1, "")
    assert json.loads(done.stdout)["verdict"] is False   # "delivery" cannot hold for ever


@pytest.mark.parametrize("model, engine, limit, line", [
    ("prism_16bit_observable.prism", "symbolic", ["--timeout", "2"],
     "time limit of 2 s reached during parse; statistics so far: none"),
    ("prism_16bit_counter.prism", "explicit", ["--max-memory", "300"],
     "memory limit of 300 MB reached during product; statistics so far: states 65537, "
     "reduced_states 65538"),
])
def test_a_16_bit_range_stops_at_the_limit(model: str, engine: str, limit: list[str],
                                           line: str, tmp_path: Path) -> None:
    """A 16-bit variable: the explicit engine lists 65536 supports of growing size, the BDD
    engine orders 65536 observations by their first BFS layer (a scan per observation); the
    limits stop both, in phases that take minutes here (the pinned phases hold on a machine
    many times faster).  experiments/attack.py runs more of these, with peak memory."""
    path = tmp_path / model
    path.write_text(GENERATED_TEXT[model], encoding="utf-8")
    began = time.perf_counter()
    done = run("check", str(path), "--prop", GOAL, "--engine", engine, "--quiet", *limit)
    assert time.perf_counter() - began < 15     # start-up included, on a busy machine
    assert (done.returncode, done.stdout, done.stderr) == (3, "", f"almostsure: stopped: {line}\n")
