"""tests/conftest.py: under CI=true a skip fails the run unless tests/allowed_skips.txt lists it.

Each case runs a small suite with pytester, with a copy of the real conftest beside it."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import ALLOWED_SKIPS, read_allowed_skips
from tests.paths import REPOSITORY

pytest_plugins = ["pytester"]

CONFTEST = Path(__file__).with_name("conftest.py").read_text()
SUITE = """
import pytest

def test_runs():
    pass

def test_skipped():
    pytest.skip("no widget here")

@pytest.fixture
def widget():
    pytest.skip("no widget for the fixture")

def test_skipped_in_setup(widget):
    pass

@pytest.mark.parametrize("n", [1, 2])
def test_skipped_twice(n):
    pytest.skip("not today")

@pytest.mark.xfail(reason="known")
def test_expected_to_fail():
    assert False
"""
ALL_SKIPS = ["test_suite.py::test_skipped", "test_suite.py::test_skipped_in_setup",
             "test_suite.py::test_skipped_twice"]


@pytest.fixture
def suite(pytester):
    pytester.makeconftest(CONFTEST)
    pytester.makepyfile(test_suite=SUITE)
    return pytester


def allow(pytester, *lines: str) -> None:
    (pytester.path / "allowed_skips.txt").write_text("# comment\n\n" + "\n".join(lines) + "\n")


def test_without_ci_a_skip_is_only_reported(suite, monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    result = suite.runpytest("-ra")
    result.assert_outcomes(passed=1, skipped=4, xfailed=1)
    assert result.ret == pytest.ExitCode.OK
    assert "skipped under CI" not in result.stdout.str()


def test_ci_other_than_true_is_not_ci(suite, monkeypatch):
    monkeypatch.setenv("CI", "1")
    assert suite.runpytest().ret == pytest.ExitCode.OK


def test_under_ci_a_skip_fails_the_run_and_is_named_with_its_reason(suite, monkeypatch):
    monkeypatch.setenv("CI", "true")
    result = suite.runpytest()
    result.assert_outcomes(passed=1, skipped=4, xfailed=1)  # every test's own outcome stays
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines([
        "*skipped under CI*",
        "SKIPPED test_suite.py::test_skipped - no widget here",
        "SKIPPED test_suite.py::test_skipped_in_setup - no widget for the fixture",
        "SKIPPED test_suite.py::test_skipped_twice[[]1[]] - not today",
        "SKIPPED test_suite.py::test_skipped_twice[[]2[]] - not today",
        "4 skipped under CI=true, which fails the run*",
    ])
    assert "test_expected_to_fail" not in result.stdout.str().split("skipped under CI")[1]


def test_under_ci_allowed_skips_pass(suite, monkeypatch):
    monkeypatch.setenv("CI", "true")
    allow(suite, *(f"{nodeid}  # why: a reason" for nodeid in ALL_SKIPS))
    result = suite.runpytest()
    result.assert_outcomes(passed=1, skipped=4, xfailed=1)
    assert result.ret == pytest.ExitCode.OK
    assert "skipped under CI" not in result.stdout.str()


def test_under_ci_one_parameter_can_be_allowed_alone(suite, monkeypatch):
    monkeypatch.setenv("CI", "true")
    allow(suite, "test_suite.py::test_skipped  # a reason", "test_suite.py::test_skipped_in_setup"
          "  # a reason", "test_suite.py::test_skipped_twice[1]  # a reason")
    result = suite.runpytest()
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["SKIPPED test_suite.py::test_skipped_twice[[]2[]] - not today",
                                 "1 skipped under CI=true*"])


def test_under_ci_a_skipped_module_fails_the_run(pytester, monkeypatch):
    monkeypatch.setenv("CI", "true")
    pytester.makeconftest(CONFTEST)
    pytester.makepyfile(test_missing="import pytest\npytest.importorskip('no_such_module_here')\n"
                                     "def test_never(): pass\n")
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["SKIPPED test_missing.py - *no_such_module_here*"])


def test_a_failing_run_stays_failed_and_still_names_its_skips(pytester, monkeypatch):
    monkeypatch.setenv("CI", "true")
    pytester.makeconftest(CONFTEST)
    pytester.makepyfile("import pytest\ndef test_fails(): assert False\n"
                        "def test_skips(): pytest.skip('why')\n")
    result = pytester.runpytest()
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["SKIPPED test_*.py::test_skips - why"])


def test_an_allowed_skip_without_a_reason_is_refused(suite, monkeypatch):
    monkeypatch.setenv("CI", "true")
    allow(suite, "test_suite.py::test_skipped")
    result = suite.runpytest()
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(["*allowed_skips.txt:3: test_suite.py::test_skipped is allowed to "
                                 "be skipped without a reason*"])


def test_the_real_list_names_existing_tests_each_with_a_reason():
    allowed = read_allowed_skips(ALLOWED_SKIPS)
    assert allowed  # the two documented ones at least; none may be without a reason
    for nodeid in allowed:
        path, _, name = nodeid.partition("::")
        source = REPOSITORY / path
        assert source.is_file(), f"{ALLOWED_SKIPS.name}: {path} does not exist"
        assert f"def {name.split('[')[0]}(" in source.read_text(), (
            f"{ALLOWED_SKIPS.name}: {nodeid} names no test")
