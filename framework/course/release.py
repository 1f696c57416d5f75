"""``kickoff release OUT``: the student release, without solutions, hidden tests or instructor
files."""

from __future__ import annotations

import shutil
from pathlib import Path

from framework.paths import REPOSITORY

INCLUDED = ("framework", "sim", "exercises", "docs", "README.md", "pyproject.toml", "Makefile",
            "setup.py", "firmware")
"""What students get: the framework (with the public checks), the simulator, the exercises,
the docs. Never ``solutions/``, ``instructor/`` (hidden checks) or ``tests/`` (the instructors'
test suite, which holds reference submissions)."""

EXCLUDED_NAMES = {"__pycache__", ".pytest_cache", ".hypothesis", "build"}


def write_release(out: Path, repo: Path = REPOSITORY) -> list[Path]:
    """Copy the student release into ``out`` (which must not exist or be empty)."""
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"{out} is not empty; give a new folder for the release")
    out.mkdir(parents=True, exist_ok=True)
    ignore = shutil.ignore_patterns(*EXCLUDED_NAMES, "*.pyc", "*.so", "*.o")
    written = []
    for name in INCLUDED:
        source = repo / name
        if source.is_dir():
            shutil.copytree(source, out / name, ignore=ignore, symlinks=False)
        elif source.is_file():
            shutil.copy2(source, out / name)
        else:
            continue
        written.append(out / name)
    return written
