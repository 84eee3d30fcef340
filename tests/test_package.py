"""The distribution installs one import name, ``almostsure``, and nothing else.

A wheel is built from the repository and installed alone into a fresh virtual environment:
``import almostsure`` and the console command work there, ``import frontend`` does not, and
folders named like the repository's (``symbolic``, ``frontend``) in the working directory do
not shadow the installed package.
"""

from __future__ import annotations

import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

import almostsure

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "models" / "pps" / "learn_then_exploit.txt"


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(ROOT), "-w",
                    str(out)], check=True, capture_output=True)
    (built,) = out.glob("almostsure-*.whl")
    return built


@pytest.fixture(scope="module")
def fresh_python(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    home = tmp_path_factory.mktemp("venv")
    venv.EnvBuilder(with_pip=False).create(home)
    python = home / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q",
                    "--only-binary=dd", str(wheel)], check=True, capture_output=True)
    return python


def test_wheel_holds_one_package(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    assert {name.split("/")[0] for name in names} == {
        "almostsure", f"almostsure-{almostsure.__version__}.dist-info"}
    for folder in ("frontend", "symbolic", "explicit"):
        assert f"almostsure/{folder}/__init__.py" in names


def test_fresh_environment(fresh_python: Path, tmp_path: Path) -> None:
    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([str(fresh_python), *args], cwd=tmp_path, capture_output=True,
                              text=True, timeout=120)

    assert run("-c", "import almostsure.symbolic.solver, almostsure.explicit.solver").returncode == 0
    missing = run("-c", "import frontend")
    assert missing.returncode == 1
    assert "ModuleNotFoundError: No module named 'frontend'" in missing.stderr
    version = run("-m", "almostsure", "--version")
    assert version.stdout == f"almostsure {almostsure.__version__}\n"
    command = subprocess.run([str(fresh_python.parent / "almostsure"), "check", str(EXAMPLE)],
                             capture_output=True, text=True, timeout=120)
    assert command.returncode == 0, command.stderr
    assert "verdict:    YES" in command.stdout


def test_local_folders_do_not_shadow_the_package(tmp_path: Path) -> None:
    for name in ("symbolic", "frontend", "explicit"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "__init__.py").write_text("raise ImportError('the wrong package')\n")
    done = subprocess.run([sys.executable, "-m", "almostsure", "check", str(EXAMPLE)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "verdict:    YES" in done.stdout
    api = subprocess.run([sys.executable, "-c", "import almostsure; "
                          f"print(almostsure.check({str(EXAMPLE)!r}).verdict)"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert api.stdout == "True\n", api.stderr


def test_startup_benchmark_writes_its_table(tmp_path: Path) -> None:
    out = tmp_path / "startup.md"
    done = subprocess.run([sys.executable, "-m", "experiments.startup", "--runs", "1", "--out",
                           str(out)], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode in (0, 1), done.stderr
    rows = [line.split(" | ")[0] for line in out.read_text().splitlines() if line.startswith("| `")]
    assert rows == ["| `almostsure --help`", "| `almostsure check --help`",
                    "| `import almostsure`", "| `almostsure check EXAMPLE`"]
