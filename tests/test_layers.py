"""The layers of docs/architecture.md, held: the import-linter contracts of pyproject.toml, and
no import cycle between any two modules (imports inside functions count)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import grimp

from tests.paths import REPOSITORY

PACKAGES = ("framework", "sim", "firmware", "solutions", "baseline", "exercises")


def cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for imported in sorted(graph.find_modules_directly_imported_by(module)):
            if imported not in index:
                visit(imported)
                low[module] = min(low[module], low[imported])
            elif imported in on_stack:
                low[module] = min(low[module], index[imported])
        if low[module] == index[module]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == module:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    return found


def build_graph() -> grimp.ImportGraph:
    if str(REPOSITORY) not in sys.path:
        sys.path.insert(0, str(REPOSITORY))
    return grimp.build_graph(*PACKAGES, include_external_packages=False, cache_dir=None)


def test_no_module_imports_itself_through_others():
    assert cycles(build_graph()) == []


def test_the_cycle_finder_finds_a_cycle(tmp_path, monkeypatch):
    """The check above can fail: two modules of a throwaway package that import each other."""
    package = tmp_path / "loop_pkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "a.py").write_text("def f():\n    from loop_pkg import b\n")
    (package / "b.py").write_text("from loop_pkg import a\n")
    (package / "c.py").write_text("from loop_pkg import a\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    graph = grimp.build_graph("loop_pkg", cache_dir=None)
    assert cycles(graph) == [["loop_pkg.a", "loop_pkg.b"]]


def test_the_import_contracts_of_pyproject_toml_are_kept():
    run = subprocess.run([str(Path(sys.executable).with_name("lint-imports")), "--no-cache"],
                         cwd=REPOSITORY, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert "0 broken" in run.stdout


def test_a_broken_layer_is_reported(tmp_path):
    """The contracts can fail: the same linter on a copy of the configuration with one layer
    turned upside down (the world above the protocol, which imports it)."""
    config = (REPOSITORY / "pyproject.toml").read_text()
    assert '    "framework.protocol",\n    "framework.world",\n' in config
    swapped = config.replace('    "framework.protocol",\n    "framework.world",\n',
                             '    "framework.world",\n    "framework.protocol",\n')
    (tmp_path / "pyproject.toml").write_text(swapped)
    run = subprocess.run([str(Path(sys.executable).with_name("lint-imports")), "--no-cache",
                          "--config", str(tmp_path / "pyproject.toml")],
                         cwd=REPOSITORY, capture_output=True, text=True, timeout=300)
    assert run.returncode == 1, run.stdout[-3000:]
    assert "framework.protocol" in run.stdout and "BROKEN" in run.stdout
