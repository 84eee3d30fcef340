"""The experiment machinery: ``experiments/runner.py`` (jobs, limits, executors),
``experiments/table1.py`` end to end on two small rows, ``experiments/scaling.py`` on the
smallest size of two families, ``experiments/antichain_external.py`` on one row, and
``experiments/fuzz.py`` on the runner's executors.  About a minute in all (the subprocesses are
Python interpreters that import the tool)."""

from __future__ import annotations

import argparse
import csv
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from experiments import fuzz
from experiments import runner
from experiments import scaling
from experiments import table1
from tests.test_case_studies import DIRECT, MODELS, OBJECTIVES, SHUTTLE_PARITY, SHUTTLES
from tests.test_models_scaling import ROCK_PARITY, ROCKSAMPLE

ROOT = Path(__file__).resolve().parents[1]

PPS = ROOT / "models" / "pps"
WINS, LOSES = PPS / "learn_then_exploit.txt", PPS / "world_redrawn.txt"


def _symbolic_expected(record: dict[str, str]) -> None:
    """A symbolic or antichain cell: the verdict, from the BDD engine (it reports its nodes,
    on the PPS inputs too); the antichain layout is n/a on the general pipeline (the
    shuttle's parity objective)."""
    if record["engine"] == "antichain" and record["case_study"] == "Space Shuttle":
        assert record["status"] == table1.NOT_APPLICABLE
        return
    assert (record["status"], record["verdict"]) == ("ok", "True")
    assert int(record["bdd_peak_nodes"]) > 0


def test_table1_end_to_end(tmp_path: Path, external_models: Path) -> None:
    command = [sys.executable, "-m", "experiments.table1", "--repeat", "1",
               "--jobs", "2", "--timeout", "30", "--rows", "Space Shuttle small",
               "--rows", "Hallway liveness", "--out", str(tmp_path)]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=180, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert "[12/12]" in proc.stderr
    records = list(csv.DictReader((tmp_path / "table1.csv").open(encoding="utf-8")))
    cells = [(r["case_study"], r["row"], r["input"], r["engine"]) for r in records]
    assert cells == [(case, row, source, engine)
                     for case, row in (("Space Shuttle", "small"), ("Hallway", "liveness"))
                     for source in ("pps", "prism")
                     for engine in ("explicit", "symbolic", "antichain")]
    for record in records:
        if record["engine"] == "explicit":
            assert (record["status"], record["verdict"], record["controller_checked"]) == \
                ("ok", "True", "True")
            assert float(record["time_s"]) > 0
        else:
            _symbolic_expected(record)
    for source in ("pps", "prism"):     # our PRISM models are the authors' files
        sizes = {r["reduced_states"] for r in records if r["row"] == "small"
                 and r["input"] == source and r["engine"] == "explicit"}
        assert sizes == {"23"}, source
    markdown = (tmp_path / "table1.md").read_text(encoding="utf-8")
    assert "| Space Shuttle | small | 0.07 |" in markdown
    assert "| Hallway | liveness | 0.73 |" in markdown
    assert "| prism | antichain | 1 of 1 | 0 | 0 |" in markdown     # n/a is not a failure
    assert "antichain/explicit prism" in markdown
    assert "DISAGREE" not in markdown
    assert (tmp_path / "table1_time_vs_size.png").read_bytes().startswith(b"\x89PNG")


def test_scaling_with_every_engine(tmp_path: Path) -> None:
    """The smallest grid and RockSample with the explicit engine and the antichain layout:
    no antichain run on RockSample (coBuchi), its certificate checked on the grid; the tables
    again from the CSV."""
    scaling.main(["--families", "grid,rocksample", "--first", "1", "--engines",
                  "explicit,antichain", "--timeout", "60", "--out", str(tmp_path)])
    rows = list(csv.DictReader((tmp_path / "scaling.csv").open(encoding="utf-8")))
    assert [(r["family"], r["size"], r["engine"], r["status"], r["verdict"]) for r in rows] == [
        ("grid", "N=8", "explicit", "ok", "True"), ("grid", "N=8", "antichain", "ok", "True"),
        ("rocksample", "RS[4,2] c=4", "explicit", "ok", "True")]
    antichain = rows[1]
    assert (antichain["layout"], antichain["controller_checked"], antichain["supports"]) == \
        ("antichain", "True", "")
    assert int(antichain["antichain_elements"]) > 0
    markdown = (tmp_path / "scaling.md").read_text(encoding="utf-8")
    assert "| explicit s | antichain s | explicit/antichain |" in markdown
    assert "No antichain runs on rocksample" in markdown
    assert (tmp_path / "scaling.png").read_bytes().startswith(b"\x89PNG")
    again = tmp_path / "again"
    scaling.main(["--from-csv", str(tmp_path / "scaling.csv"), "--timeout", "60",
                  "--out", str(again)])
    assert (again / "scaling.md").read_text(encoding="utf-8") == markdown


def test_scaling_obstacles_are_seeded_and_inside() -> None:
    cells = scaling.obstacle_cells(16)
    assert cells == scaling.obstacle_cells(16) != scaling.obstacle_cells(32)
    pairs = [tuple(map(int, c.split(","))) for c in cells.split()]
    assert len(set(pairs)) == scaling.OBSTACLES
    assert all(0 < v < 15 for pair in pairs for v in pair)
    with pytest.raises(SystemExit):
        scaling.main(["--engines", "explicit,storm"])     # Storm comes with --storm


def test_antichain_external_on_one_row(tmp_path: Path, external_models: Path) -> None:
    """One small row with the four engines and Storm's search; the tables again from the CSV."""
    pytest.importorskip("stormpy")
    from experiments import antichain_external  # noqa: PLC0415 (imports the Storm tests' rows)

    out = ["--out", str(tmp_path)]
    assert antichain_external.main(["--only", "prism-tests-pomdps/guess.prism", "--timeout",
                                    "60", "--storm-timeout", "60", *out]) == 0
    [row] = list(csv.DictReader((tmp_path / "antichain_external.csv").open(encoding="utf-8")))
    assert (row["pinned"], row["as_pinned"], row["storm_search"]) == ("False", "True", "False")
    assert [row[f"{e}_verdict"] for e in antichain_external.ENGINES] == ["False"] * 4
    assert row["symbolic_layout"].startswith("symbolic:") and row["auto_choice"]
    assert float(row["symbolic/explicit"]) > 0 and float(row["auto/explicit"]) > 0
    markdown = (tmp_path / "antichain_external.md").read_text(encoding="utf-8")
    assert "every finished verdict as pinned: True" in markdown
    again = tmp_path / "again"
    assert antichain_external.main(["--from-csv", str(tmp_path / "antichain_external.csv"),
                                    "--timeout", "60", "--storm-timeout", "60",
                                    "--out", str(again)]) == 0
    assert (again / "antichain_external.md").read_text(encoding="utf-8") == markdown


def test_rows_without_prism_model_say_so(tmp_path: Path) -> None:
    args = table1.parse_args(["--rows", "Space Shuttle medium", "--inputs", "prism",
                              "--engines", "explicit", "--out", str(tmp_path)])
    [row] = table1.load_rows(args.rows)
    records = table1.run_table([dict(row, prism_args="")], args)
    assert [r["status"] for r in records] == [table1.NO_MODEL]


def test_prism_arguments_are_those_of_the_case_study_tests() -> None:
    """Column prism_args of table1_rows.csv gives each row the model and objective that
    tests/test_case_studies.py ties to the row's PPS file."""
    expected = {}
    for prism, constants, parity, pps, *_ in DIRECT.values():
        const = ["--const", ",".join(f"{k}={v}" for k, v in constants.items())] if constants \
            else []
        expected[pps] = [f"models/prism/{prism}", *const, "--parity", parity]
    for prism, pps, *_ in SHUTTLES.values():
        expected[pps] = [f"models/prism/{prism}", "--parity", SHUTTLE_PARITY]
    for n, k, c in ROCKSAMPLE:
        expected[f"RockSample/RS{n}_{k}_{c}.txt"] = [f"models/prism/rocksample{n}_{k}_{c}.prism",
                                                    "--parity", ROCK_PARITY]
    for model, (props, pps) in MODELS.items():
        for k, objective in enumerate(OBJECTIVES, 1):
            expected[pps(k)] = [f"models/prism/{model}.prism", "--props",
                                f"models/prism/{props}", "--property", objective]
    rows = table1.load_rows()
    assert {r["file"]: shlex.split(r["prism_args"]) for r in rows if r["prism_args"]} == expected
    for row in rows:
        if row["prism_args"]:
            assert (ROOT / shlex.split(row["prism_args"])[0]).is_file()


def test_runner_statuses() -> None:
    """ok with the JSON object, medians over the repetitions; errors name the last line."""
    ok = runner.run_job(runner.Job("wins", WINS, engine="explicit"), repeat=2)
    assert (ok.status, ok.verdict, ok.runs) == ("ok", True, 2)
    assert ok.result is not None and ok.result["states"] == 7
    assert 0 < ok.solver_s <= ok.time_s < ok.wall_s
    missing = runner.run_job(runner.Job("missing", PPS / "no such file.txt"), repeat=3)
    assert missing.status.startswith("error: ") and missing.runs == 0
    assert missing.verdict is None


def test_pool_executor_runs_jobs_in_order() -> None:
    jobs = [runner.Job("wins", WINS), runner.Job("loses", LOSES, memory_mb=None)]
    executor = runner.make_executor(jobs=2)
    assert isinstance(executor, runner.PoolExecutor)
    try:
        outcomes = runner.run_jobs(jobs, 1, executor, progress=False)
    finally:
        executor.close()
    assert [(o.job, o.verdict) for o in outcomes] == [(jobs[0], True), (jobs[1], False)]


def test_dask_executor_on_a_local_cluster() -> None:
    """Two jobs on two in-process workers (worker processes take seconds longer to start;
    the jobs are subprocesses either way)."""
    distributed = pytest.importorskip("distributed")
    jobs = [runner.Job("wins", WINS), runner.Job("loses", LOSES)]
    with distributed.LocalCluster(n_workers=2, processes=False, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        executor = runner.make_executor(dask=cluster.scheduler_address)
        try:
            outcomes = runner.run_jobs(jobs, 1, executor, progress=False)
        finally:
            executor.close()
    assert [(o.job, o.status, o.verdict) for o in outcomes] == \
        [(jobs[0], "ok", True), (jobs[1], "ok", False)]


def _fuzz_arguments(**options: object) -> argparse.Namespace:
    values = dict(seed=3, budget=120.0, cases=6, jobs=1, dask=None, first=0, storm_every=0)
    return argparse.Namespace(**dict(values, **options))


def test_fuzzing_runs_on_the_runner_executors() -> None:
    """experiments/fuzz.py's cases in this process, on two forked workers and on a Dask
    cluster: the same cases, the same oracles, no disagreement."""
    distributed = pytest.importorskip("distributed")
    sequential, _ = fuzz.run(_fuzz_arguments())
    pool, _ = fuzz.run(_fuzz_arguments(jobs=2))
    with distributed.LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        dask, _ = fuzz.run(_fuzz_arguments(dask=cluster.scheduler_address))
    for tally in (sequential, pool, dask):
        assert (tally.cases, tally.disagreements, tally.timeouts) == (6, [], [])
        assert tally.runs == sequential.runs
    assert sequential.runs["explicit/auto"] == 6


def test_fuzzing_stops_at_its_budget() -> None:
    tally, elapsed = fuzz.run(_fuzz_arguments(cases=0, budget=1.0))
    assert tally.cases >= 1 and elapsed < 60
