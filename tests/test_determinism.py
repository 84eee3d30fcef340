"""Determinism: two runs with different string-hash seeds give the same answer, byte for byte.

Each case runs ``almostsure check`` as a subprocess with ``PYTHONHASHSEED=1`` and
``PYTHONHASHSEED=987654``, with ``--json``, ``--controller``, ``--dot`` and ``--shield``.  The
JSON objects must agree once the timing and memory keys are removed, and the written files
must be identical.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SEEDS = ("1", "987654")
VOLATILE = ("time_s", "times_s", "peak_rss_mb")
OUTPUTS = {"--controller": "controller.json", "--dot": "controller.dot",
           "--shield": "shield.json"}

CASES = {
    "pps": ["models/pps/learn_then_exploit.txt"],
    "pps_general": ["models/pps/learn_then_exploit.txt", "--method", "general"],
    "prism_ltl_property": ["models/prism/mazeA.prism", "--props", "models/prism/maze.props",
                           "--property", "sequencing"],
    "prism_ltl_formula": ["models/prism/shuttle.prism", "--ltl",
                          '(G F "delivery") & (F G !"bump")'],
}


def run_with_seed(args: list[str], seed: str, out: Path) -> tuple[dict, dict[str, bytes]]:
    """The JSON result (volatile keys removed) and the output files of one run."""
    out.mkdir()
    files = [part for option, name in OUTPUTS.items() for part in (option, str(out / name))]
    env = dict(os.environ, PYTHONHASHSEED=seed)
    done = subprocess.run([sys.executable, "-m", "almostsure", "check", *args, "--json",
                           *files], capture_output=True, text=True, cwd=ROOT, env=env,
                          timeout=120)
    assert done.returncode in (0, 1), done.stderr
    result = json.loads(done.stdout)
    for key in VOLATILE:
        del result[key]
    return result, {path.name: path.read_bytes() for path in sorted(out.iterdir())}


def assert_same_under_both_seeds(args: list[str], tmp_path: Path) -> None:
    (first, first_files), (second, second_files) = (
        run_with_seed(args, seed, tmp_path / f"seed{seed}") for seed in SEEDS)
    assert first == second
    assert first_files == second_files
    assert sorted(first_files) == sorted(OUTPUTS.values()) or not first["verdict"]


@pytest.mark.parametrize("name", sorted(CASES))
def test_same_output_under_two_hash_seeds(name: str, tmp_path: Path) -> None:
    assert_same_under_both_seeds(CASES[name], tmp_path)


def test_cassandra_same_output_under_two_hash_seeds(external_models: Path,
                                                    tmp_path: Path) -> None:
    model = external_models / "cassandra-pomdp-solve" / "tiger.95.POMDP"
    assert_same_under_both_seeds([str(model), "--target", "tiger-left"], tmp_path)
