"""The linters hold: ``ruff check .`` and ``mypy`` (configured in pyproject.toml) find nothing.

``make test`` runs ``make lint`` first (ruff, mypy, lint-imports); these tests hold the same under
``pytest`` alone. Each linter is also shown a file with a known fault, so a configuration that
checks nothing (a wrong path, an exclude too wide) fails here too.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.paths import REPOSITORY

BIN = Path(sys.executable).parent
"""The virtual environment's scripts, next to its Python."""


def run(tool: str, *args: str, cwd: Path = REPOSITORY) -> subprocess.CompletedProcess[str]:
    executable = BIN / tool
    if not executable.exists():
        pytest.fail(f"{executable} is missing: `make` installs the dev extra of pyproject.toml")
    return subprocess.run([str(executable), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=600)


def test_ruff_finds_nothing():
    result = run("ruff", "check", ".")
    assert result.returncode == 0, result.stdout + result.stderr


def test_mypy_finds_nothing():
    # The cache (.mypy_cache, git-ignored) makes a second run take seconds.
    result = run("mypy")
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.startswith("Success"), result.stdout


def test_ruff_reports_an_unused_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import os\n")
    result = run("ruff", "check", "--no-cache", "--config", str(REPOSITORY / "pyproject.toml"),
                 str(bad), cwd=tmp_path)
    assert result.returncode == 1 and "F401" in result.stdout, result.stdout + result.stderr


def test_mypy_is_strict_on_what_students_import(tmp_path):
    # framework.student's modules are checked with the strict flags: a function without
    # annotations there is an error; the same function elsewhere is not.
    source = "def f(x):\n    return x\n"
    (tmp_path / "loose.py").write_text(source)
    strict = tmp_path / "framework"
    strict.mkdir()
    (strict / "__init__.py").write_text("")
    (strict / "student.py").write_text(source)
    result = run("mypy", "--config-file", str(REPOSITORY / "pyproject.toml"),
                 "--cache-dir", str(tmp_path / "cache"), "loose.py", "framework/student.py",
                 cwd=tmp_path)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "framework/student.py:1: error: Function is missing a type annotation" in result.stdout
    assert "loose.py" not in result.stdout, result.stdout
