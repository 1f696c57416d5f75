"""Rules for the whole suite.

Under CI (``CI=true``; ``.ci/run`` sets it) a skipped test fails the run, unless its node id is
listed in ``tests/allowed_skips.txt`` with the reason. CI installs every system package the tests
use (``tools/system-packages.sh``), so a skip there is a test that silently stopped running: a
package missing from the list, a check that no longer finds its tool, a fixture that gave up.
Outside CI a skip is only reported, as pytest does (``-ra``).

A test skipped while being collected (``pytest.importorskip`` at the top of a module) counts too,
under its module's node id. An expected failure (``xfail``) is not a skip.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ALLOWED_SKIPS = Path(__file__).with_name("allowed_skips.txt")
"""One node id a line, then ``#`` and why it may be skipped on CI; ``#`` lines are comments."""


def under_ci() -> bool:
    return os.environ.get("CI") == "true"


def read_allowed_skips(path: Path = ALLOWED_SKIPS) -> dict[str, str]:
    """The allowed node ids and their reasons. A node id without ``[...]`` stands for all of
    its parametrizations. An entry without a reason is refused: the list is documentation."""
    allowed: dict[str, str] = {}
    if not path.exists():
        return allowed
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        entry, _, reason = line.partition("#")
        entry, reason = entry.strip(), reason.strip()
        if not entry:
            continue
        if not reason:
            raise pytest.UsageError(f"{path}:{number}: {entry} is allowed to be skipped without "
                                    f"a reason; add '# why' after it")
        allowed[entry] = reason
    return allowed


def is_allowed(nodeid: str, allowed: dict[str, str]) -> bool:
    return nodeid in allowed or nodeid.split("[", 1)[0] in allowed


def _reason(report) -> str:
    longrepr = report.longrepr
    if isinstance(longrepr, tuple) and len(longrepr) == 3:  # (path, line, "Skipped: why")
        return str(longrepr[2]).removeprefix("Skipped: ")
    return str(longrepr)


class SkipsUnderCi:
    """Collects the skips of a CI run and fails the run on any not allowed."""

    def __init__(self, allowed: dict[str, str]) -> None:
        self.allowed = allowed
        self.refused: dict[str, str] = {}  # node id -> skip reason

    def _note(self, report) -> None:
        if report.skipped and not hasattr(report, "wasxfail") and not is_allowed(
                report.nodeid, self.allowed):
            self.refused.setdefault(report.nodeid, _reason(report))

    def pytest_runtest_logreport(self, report) -> None:
        self._note(report)

    def pytest_collectreport(self, report) -> None:
        self._note(report)

    @pytest.hookimpl(trylast=True)
    def pytest_sessionfinish(self, session) -> None:
        if self.refused and session.exitstatus in (pytest.ExitCode.OK,
                                                   pytest.ExitCode.NO_TESTS_COLLECTED):
            session.exitstatus = pytest.ExitCode.TESTS_FAILED

    def pytest_terminal_summary(self, terminalreporter) -> None:
        if not self.refused:
            return
        terminalreporter.section("skipped under CI", sep="=", red=True, bold=True)
        for nodeid, reason in self.refused.items():
            terminalreporter.line(f"SKIPPED {nodeid} - {reason}")
        terminalreporter.line(
            f"{len(self.refused)} skipped under CI=true, which fails the run: make them "
            f"run, or list them in {ALLOWED_SKIPS.relative_to(ALLOWED_SKIPS.parent.parent)} "
            f"with the reason.", red=True)


def pytest_configure(config) -> None:
    if under_ci():
        config.pluginmanager.register(SkipsUnderCi(read_allowed_skips()), "kickoff-skips-under-ci")
