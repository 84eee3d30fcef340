"""Layers import one way: every module's imports (at any depth of the file) obey the "May
import:" line of its folder's README, and symbolic/ has no import circle.

A README rule is a list of backticked names (up to the word "Never", which starts what is
forbidden); `name` allows that module and everything under it, `name` (in `file.py` only)
allows it in that file only; the standard library is always allowed.  The application folder ``almostsure/`` may import anything of the package.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = {"almostsure": "almostsure", "frontend": "almostsure.frontend",
            "explicit": "almostsure.explicit", "symbolic": "almostsure.symbolic"}
"""Repository folder -> the package it installs as (pyproject.toml's package-dir)."""

_RULE = re.compile(r"`([\w.]+)`(?: \(in `([\w.]+)` only\))?")


def rules(readme: Path) -> list[tuple[str, str | None]]:
    """(module, file or None) pairs of the README's "May import:" paragraph."""
    text = readme.read_text()
    start = text.index("May import:")
    paragraph = text[start:].split("\n\n", 1)[0].split("Never", 1)[0]
    return [(module, only or None) for module, only in _RULE.findall(paragraph)]


def module_name(folder: str, path: Path) -> str:
    parts = [p for p in path.relative_to(ROOT / folder).with_suffix("").parts
             if p != "__init__"]
    return ".".join([PACKAGES[folder], *parts])


def imported(name: str, path: Path) -> list[tuple[str, int]]:
    """The absolute names a module imports (relative imports resolved), with line numbers."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[:len(package) - node.level + 1] + ([base] if base else []))
            found += [(f"{base}.{alias.name}" if base else alias.name, node.lineno)
                      for alias in node.names]
    return found


def allowed(target: str, file: str, folder_rules: list[tuple[str, str | None]]) -> bool:
    top = target.split(".")[0]
    if top in sys.stdlib_module_names or top == "__future__":
        return True
    return any((target == module or target.startswith(module + "."))
               and (only is None or only == file) for module, only in folder_rules)


def violations(folder: str, paths: list[Path] | None = None,
               readme: Path | None = None) -> list[str]:
    """``file:line: imports X`` for every import of ``folder`` its README does not allow."""
    folder_rules = rules(readme or ROOT / folder / "README.md")
    found = []
    for path in paths or sorted((ROOT / folder).rglob("*.py")):
        for target, line in imported(module_name(folder, path), path):
            if not allowed(target, path.name, folder_rules):
                found.append(f"{path.relative_to(ROOT)}:{line}: imports {target}")
    return found


@pytest.mark.parametrize("folder", PACKAGES)
def test_imports_follow_the_readme(folder: str) -> None:
    assert violations(folder) == []


def test_a_forbidden_import_is_found(tmp_path: Path) -> None:
    """The check bites: a frontend module that imports an engine is reported."""
    module = ROOT / "frontend" / "_forbidden_probe.py"
    module.write_text('"""Probe."""\n\nfrom almostsure.symbolic import solver\n'
                      "from ..explicit.check import check_controller\nimport dd\n")
    try:
        assert violations("frontend", [module]) == [
            "frontend/_forbidden_probe.py:3: imports almostsure.symbolic.solver",
            "frontend/_forbidden_probe.py:4: imports almostsure.explicit.check.check_controller",
            "frontend/_forbidden_probe.py:5: imports dd"]
    finally:
        module.unlink()


def test_dd_only_in_the_backend(tmp_path: Path) -> None:
    """`dd` (in `backend.py` only) allows the backend and nothing else in symbolic/."""
    rule = rules(ROOT / "symbolic" / "README.md")
    assert ("dd", "backend.py") in rule
    assert allowed("dd.cudd", "backend.py", rule)
    assert not allowed("dd.cudd", "ops.py", rule)


def test_symbolic_has_no_import_circle() -> None:
    """The module graph of symbolic/ (imports at any depth, type-checking ones included)
    is acyclic."""
    modules = {module_name("symbolic", p): p for p in (ROOT / "symbolic").rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        deps = set()
        for target, _ in imported(name, path):
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target not in (name, "almostsure.symbolic"):
                deps.add(target)
        graph[name] = deps
    order: list[str] = []
    state: dict[str, str] = {}

    def visit(node: str, path: tuple[str, ...]) -> None:
        if state.get(node) == "done":
            return
        assert state.get(node) != "open", "import circle: " + " -> ".join(
            n.rpartition(".")[2] for n in path[path.index(node):] + (node,))
        state[node] = "open"
        for dep in sorted(graph[node]):
            visit(dep, path + (node,))
        state[node] = "done"
        order.append(node)

    for node in sorted(graph):
        visit(node, ())
    assert len(order) == len(graph)
