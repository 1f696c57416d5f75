"""results.json against Gradescope's documented autograder output format.

The reference is Gradescope's own specification, "Autograder Specifications", section "Output
format", https://gradescope-autograders.readthedocs.io/en/latest/specs/ (its source is
docs/specs.md of github.com/gradescope/autograder_samples), and the leaderboard section of
https://gradescope-autograders.readthedocs.io/en/latest/leaderboards/. The documented example
results.json files are copied below (``DOCUMENTED``, ``DOCUMENTED_STATUS``); the validator
``problems`` is checked against them first, then our ``gradescope_results`` against the
validator. Facts taken from the specification:

* top-level keys: ``score`` ("optional, but required if not on each test case below. Overrides
  total of tests if specified"), ``execution_time`` ("seconds"), ``output``, ``output_format``,
  ``test_output_format``, ``test_name_format``, ``visibility``, ``stdout_visibility``,
  ``extra_data``, ``tests`` ("Optional, but required if no top-level score"), ``leaderboard``;
* per test: ``score``, ``max_score``, ``status``, ``name``, ``name_format``, ``number`` (a
  string, "1.1"), ``output``, ``output_format``, ``tags`` (strings), ``visibility``,
  ``extra_data``;
* visibility: ``hidden`` ("test case will never be shown to students"), ``after_due_date``,
  ``after_published`` ("shown only when the assignment is explicitly published from the 'Review
  Grades' page"), ``visible`` (the default); ``stdout_visibility`` takes the same values;
* status: "either 'passed' or 'failed'"; a test may omit score information and serve as an
  informational check with a status;
* formats: ``text`` (default for test outputs and names), ``simple_format`` (default for the
  top-level output), ``html``, ``md``, ``ansi``;
* leaderboard: a list of ``{"name", "value", "order"}``; "The default is 'desc' for
  descending", ``"asc"`` for quantities like execution time.
"""

from __future__ import annotations

import json
import numbers

import pytest

from framework.grading.exports import gradescope_results

SPEC = "https://gradescope-autograders.readthedocs.io/en/latest/specs/"

# The "Output format" example of SPEC, exactly, without its // comments.
DOCUMENTED = {
    "score": 44.0,
    "execution_time": 136,
    "output": "Text relevant to the entire submission",
    "output_format": "simple_format",
    "test_output_format": "text",
    "test_name_format": "text",
    "visibility": "after_due_date",
    "stdout_visibility": "visible",
    "extra_data": {},
    "tests": [
        {
            "score": 2.0,
            "max_score": 2.0,
            "status": "passed",
            "name": "Your name here",
            "name_format": "text",
            "number": "1.1",
            "output": "Giant multiline string that will be placed in a <pre> tag and collapsed "
                      "by default",
            "output_format": "text",
            "tags": ["tag1", "tag2", "tag3"],
            "visibility": "visible",
            "extra_data": {},
        },
    ],
    "leaderboard": [
        {"name": "Accuracy", "value": .926},
        {"name": "Time", "value": 15.1, "order": "asc"},
        {"name": "Stars", "value": "*****"},
    ],
}

# The example of SPEC's "Test case status": no top-level score, two informational tests.
DOCUMENTED_STATUS = {
    "tests": [
        {"name": "Compilation check", "status": "passed"},
        {"name": "Style check", "status": "failed"},
        {"name": "Test 3", "score": 5, "max_score": 10, "status": "passed"},
    ],
}

VISIBILITY = {"hidden", "after_due_date", "after_published", "visible"}
FORMATS = {"text", "html", "simple_format", "md", "ansi"}
TOP = {"score": numbers.Real, "execution_time": numbers.Real, "output": str,
       "output_format": str, "test_output_format": str, "test_name_format": str,
       "visibility": str, "stdout_visibility": str, "extra_data": dict, "tests": list,
       "leaderboard": list}
TEST = {"score": numbers.Real, "max_score": numbers.Real, "status": str, "name": str,
        "name_format": str, "number": str, "output": str, "output_format": str, "tags": list,
        "visibility": str, "extra_data": dict}


def problems(results: dict) -> list[str]:
    """Everything in ``results`` that the documented format does not allow."""
    found = []
    for key, value in results.items():
        if key not in TOP:
            found.append(f"unknown top-level key {key!r}")
        elif isinstance(value, bool) or not isinstance(value, TOP[key]):
            found.append(f"{key} has type {type(value).__name__}")
    if "score" not in results and ("tests" not in results or not all(
            "score" in t or "status" in t for t in results["tests"])):
        found.append("a score is needed at the top or on every test (or a status, for an "
                     "informational test)")
    for key in ("visibility", "stdout_visibility"):
        if key in results and results[key] not in VISIBILITY:
            found.append(f"{key} = {results[key]!r}")
    for key in ("output_format", "test_output_format", "test_name_format"):
        if key in results and results[key] not in FORMATS:
            found.append(f"{key} = {results[key]!r}")
    for index, test in enumerate(results.get("tests", [])):
        for key, value in test.items():
            if key not in TEST:
                found.append(f"tests[{index}]: unknown key {key!r}")
            elif isinstance(value, bool) or not isinstance(value, TEST[key]):
                found.append(f"tests[{index}].{key} has type {type(value).__name__}")
        if test.get("status", "passed") not in ("passed", "failed"):
            found.append(f"tests[{index}].status = {test['status']!r}")
        if test.get("visibility", "visible") not in VISIBILITY:
            found.append(f"tests[{index}].visibility = {test['visibility']!r}")
        for key in ("output_format", "name_format"):
            if test.get(key, "text") not in FORMATS:
                found.append(f"tests[{index}].{key} = {test[key]!r}")
        if not all(isinstance(tag, str) for tag in test.get("tags", [])):
            found.append(f"tests[{index}].tags must be strings")
    for index, entry in enumerate(results.get("leaderboard", [])):
        if not isinstance(entry, dict) or set(entry) - {"name", "value", "order"}:
            found.append(f"leaderboard[{index}] must be {{name, value, order}}")
            continue
        if not isinstance(entry.get("name"), str):
            found.append(f"leaderboard[{index}].name must be a string")
        value = entry.get("value")
        if isinstance(value, bool) or not isinstance(value, (numbers.Real, str)):
            found.append(f"leaderboard[{index}].value must be a number or a string")
        if entry.get("order", "desc") not in ("asc", "desc"):
            found.append(f"leaderboard[{index}].order = {entry['order']!r}")
    return found


DOC = {
    "format": 1, "student": "ada", "exercise": "kicking", "seed": 7, "score": 3.0,
    "max_score": 5.0, "faults": ["timeout"], "notes": ["planning.py is missing"], "seconds": 2.6,
    "checks": [
        {"check_id": "a", "title": "first", "points": 3.0, "max_points": 3.0, "label": "pass",
         "reason": "ok", "hidden": False},
        {"check_id": "b", "title": "second", "points": 0.0, "max_points": 2.0,
         "label": "timeout", "reason": "your code did not answer within 2 s", "hidden": True},
    ],
}


def test_the_validator_accepts_the_documented_examples_and_knows_exactly_their_keys():
    assert problems(DOCUMENTED) == []
    assert problems(DOCUMENTED_STATUS) == []
    assert set(TOP) == set(DOCUMENTED)                    # no key more, no key less
    assert set(TEST) == set(DOCUMENTED["tests"][0])


def test_we_write_every_documented_key_but_the_leaderboard():
    results = gradescope_results(DOC)
    assert set(results) == set(DOCUMENTED) - {"leaderboard"}   # a leaderboard is for contests
    for test in results["tests"]:
        assert set(test) == set(DOCUMENTED["tests"][0])


def test_hidden_checks_are_after_published_because_they_carry_points():
    # "hidden: test case will never be shown to students", and (an earlier version of SPEC)
    # "Test cases with visibility set to hidden ... should only be used for tests which don't
    # contribute points to the total". A hidden check carries points, so students see its title,
    # points and reason once the instructor publishes the grades ("after_published"); its code
    # and inputs are never in results.json. Everything else is "visible" (the default).
    results = gradescope_results(DOC)
    by_name = {test["name"]: test for test in results["tests"]}
    assert by_name["second (hidden)"]["visibility"] == "after_published"
    assert by_name["second (hidden)"]["max_score"] == 2.0
    assert by_name["first"]["visibility"] == "visible" and results["visibility"] == "visible"
    assert results["stdout_visibility"] == "hidden"   # the grader's log is for instructors only


def test_our_results_json_has_only_documented_fields_with_documented_types():
    results = json.loads(json.dumps(gradescope_results(DOC)))
    assert problems(results) == []
    assert results["score"] == 3.0 and results["execution_time"] == 3
    first, second = results["tests"]
    assert (first["status"], first["visibility"], first["max_score"]) == ("passed", "visible", 3.0)
    assert (second["status"], second["visibility"]) == ("failed", "after_published")
    assert second["output"].startswith("[timeout]") and second["tags"] == ["timeout"]
    assert "planning.py is missing" in results["output"]
    assert sum(t["score"] for t in results["tests"]) == results["score"]


@pytest.mark.parametrize("broken, complaint", [
    ({"visibility": "later"}, "visibility = 'later'"),
    ({"score": "3"}, "score has type str"),
    ({"points": 3}, "unknown top-level key 'points'"),
    ({"tests": [{"score": 1, "status": "ok"}]}, "tests[0].status = 'ok'"),
    ({"tests": [{"score": True}]}, "tests[0].score has type bool"),
    ({"score": None}, "score has type NoneType"),
    ({"tests": [{"score": 1, "number": 1}]}, "tests[0].number has type int"),
    ({"tests": [{"score": 1, "visibility": "private"}]}, "tests[0].visibility = 'private'"),
    ({"tests": [{"score": 1, "output_format": "latex"}]}, "tests[0].output_format = 'latex'"),
    ({"tests": [{"score": 1, "tags": ["ok", 2]}]}, "tests[0].tags must be strings"),
    ({"stdout_visibility": "always"}, "stdout_visibility = 'always'"),
    ({"leaderboard": [{"name": "Time", "value": 1.0, "order": "up"}]},
     "leaderboard[0].order = 'up'"),
    ({"leaderboard": [{"name": "Time", "value": [1]}]}, "leaderboard[0].value must be"),
    ({"leaderboard": [{"name": "Time", "value": 1, "rank": 2}]}, "leaderboard[0] must be"),
])
def test_the_validator_rejects_what_the_format_does_not_allow(broken, complaint):
    results = dict(gradescope_results(DOC), **broken)
    assert any(complaint in problem for problem in problems(results)), problems(results)


@pytest.mark.parametrize("results", [
    {"output": "no score anywhere"},
    {"tests": [{"name": "a test with neither a score nor a status"}]},
])
def test_the_validator_needs_a_score_somewhere(results):
    assert any("a score is needed" in problem for problem in problems(results))
