"""Issue 14, items 4 and 5: feedback never leaks a hidden check's inputs; the untouched stub and
re-exports of shipped code score 0; a correct solution still gets full marks.

One ``grade_all`` run per function exercise with the real grader and its bubblewrap sandbox:

* ``correct``: ``solutions/<file>`` as a submission -- full marks;
* ``stub``: the generated ``exercises/<file>`` untouched -- 0, every check ``not attempted``;
* ``printer``: the reference with every graded function wrapped to print ``LEAKMARK``, its name
  and its arguments (on standard output and standard error) -- full marks, and nothing printed
  during a hidden check, no hidden input and no hidden reason is in the feedback page,
  grades.csv or results.json;
* ``own_copy``: the reference as ``mine.py`` and the exercise file only ``from exercises.mine
  import *`` -- 0 (``not your code``);
* ``aliases``: the stub plus ``import exercises.mine as _m`` and ``name = _m.name`` for every
  graded name -- 0;
* ``framework``: the stub plus ``from framework... import name`` for each graded name the
  framework ships (``wrap_angle``, ``ball_area``, ``next_state``), where there is one -- 0.

Kicking has one more, ``raiser``: every call raises an exception whose message holds the
arguments (a crash reason that would carry the inputs). The team exercise's untouched stub is
graded too (no match is played: it is not attempted); its re-exports and full marks are matches
of 20 s and are left to tests/grading/test_team_grading.py.
"""

from __future__ import annotations

import csv
import html
import importlib
import json
import re
from pathlib import Path

import pytest

from framework.grading import sandbox
from framework.grading.checks import EXERCISES
from framework.grading.grader import GradeOptions, grade_all
from framework.grading.sandbox import Limits
from tests.paths import REPOSITORY

needs_bwrap = pytest.mark.skipif(sandbox.bwrap_path() is None, reason="bubblewrap not installed")

GRADED = {  # the functions the checks call (public and hidden), per exercise
    "kicking": ("eq15_residual", "eq15_residual_derivative", "reflect_ball",
                "solve_reflective_kick"),
    "safety": ("best_course", "perpendicular_foot", "reflective_course_safety",
               "value_of_safety"),
    "danger": ("direct_lines", "direct_reach", "indirect_lines", "indirect_reach",
               "place_defenders"),
    "turn": ("bearing", "face_ball"),
    "roles": ("ball_area", "choose_role", "distance_class", "lookup", "rank", "relation"),
    "game": ("next_state", "run"),
    "move_to": ("plan_path",),
}
SHIPPED = {  # graded names the framework itself implements (a re-export would be free points)
    "ball_area": "framework.client.role_table",
    "next_state": "framework.client.game",
}
SPY = '''

def _leak_spy(_name, _real):
    def spy(*args):
        import sys
        print("LEAKMARK", _name, repr(args))
        print("LEAKMARK", _name, repr(args), file=sys.stderr)
        return _real(*args)
    return spy


for _name in {names!r}:
    if callable(globals().get(_name)):
        globals()[_name] = _leak_spy(_name, globals()[_name])
'''
RAISER = '''

def _leak_raise(_name):
    def raiser(*args):
        raise ValueError(f"LEAKMARK {{_name}} {{args!r}}")
    return raiser


for _name in {names!r}:
    globals()[_name] = _leak_raise(_name)
'''
FLOAT_RE = re.compile(r"-?\d+\.\d{6,}(?:e-?\d+)?")


def as_submission(text: str) -> str:
    return re.sub(r"^(\s*(?:from|import)\s+)solutions\.", r"\1exercises.", text, flags=re.M)


def submissions(exercise: str, root: Path) -> dict[str, dict[str, str]]:
    file = EXERCISES[exercise].files[0]
    names = GRADED[exercise]
    correct = as_submission((REPOSITORY / "solutions" / file).read_text())
    stub = (REPOSITORY / "exercises" / file).read_text()
    subs = {
        "correct": {file: correct},
        "stub": {file: stub},
        "printer": {file: correct + SPY.format(names=names)},
        "own_copy": {"mine.py": correct, file: "from exercises.mine import *  # noqa\n"},
        "aliases": {"mine.py": correct, file: stub + "\nimport exercises.mine as _m\n" + "".join(
            f"{name} = _m.{name}\n" for name in names)},
    }
    shipped = [name for name in names if name in SHIPPED
               and hasattr(importlib.import_module(SHIPPED[name]), name)]
    if shipped:
        subs["framework"] = {file: stub + "".join(f"\nfrom {SHIPPED[name]} import {name}\n"
                                                   for name in shipped)}
    if exercise == "kicking":
        subs["raiser"] = {file: correct + RAISER.format(names=names)}
    for student, files in subs.items():
        (root / student).mkdir(parents=True)
        for name, text in files.items():
            (root / student / name).write_text(text)
    return subs


@pytest.fixture(scope="module", params=sorted(GRADED))
def graded(request, tmp_path_factory):
    exercise = request.param
    root = tmp_path_factory.mktemp(f"leaks-{exercise}")
    subs = submissions(exercise, root / "subs")
    options = GradeOptions(seed=5, jobs=2, call_timeout_s=1.0,
                           limits=Limits(cpu_s=30, memory_bytes=512 * 2**20))
    summary = grade_all(root / "subs", EXERCISES[exercise], root / "out", options,
                        show_progress=False)
    assert summary["infrastructure"] == {}
    return exercise, root / "out", subs


def grade(out: Path, student: str) -> dict:
    return json.loads((out / "grades" / f"{student}.json").read_text())


def student_files(out: Path, student: str) -> dict[str, str]:
    """Everything a student may be shown, as text (HTML unescaped)."""
    page = html.unescape((out / "feedback" / f"{student}.html").read_text())
    with open(out / "grades.csv", newline="") as stream:
        row = next(r for r in csv.reader(stream) if r and r[0] == student)
    return {"feedback": page, "grades.csv": ",".join(row),
            "results.json": (out / "gradescope" / student / "results.json").read_text()}


@needs_bwrap
def test_a_correct_solution_still_gets_full_marks(graded):
    _, out, _ = graded
    doc = grade(out, "correct")
    assert doc["score"] == doc["max_score"] and doc["faults"] == [], [
        (c["check_id"], c["label"], c["reason"][:80]) for c in doc["checks"]
        if c["label"] != "pass"]


@needs_bwrap
def test_the_untouched_stub_scores_0_and_is_labelled_not_attempted(graded):
    exercise, out, _ = graded
    doc = grade(out, "stub")
    assert doc["score"] == 0 and doc["faults"] == ["not attempted"]
    assert {c["label"] for c in doc["checks"]} == {"not attempted"}
    file = EXERCISES[exercise].files[0]
    page = html.unescape((out / "feedback" / "stub.html").read_text())
    assert f"you have not changed exercises/{file} yet" in page
    assert "# YOUR CODE HERE" in page


@needs_bwrap
def test_a_submission_that_re_exports_shipped_or_copied_code_scores_0(graded):
    _, out, subs = graded
    students = [s for s in ("own_copy", "aliases", "framework") if s in subs]
    for student in students:
        doc = grade(out, student)
        assert doc["score"] == 0, (student, [(c["check_id"], c["label"], c["reason"][:80])
                                             for c in doc["checks"] if c["points"]])
        assert set(doc["faults"]) <= {"not your code", "not attempted"}, (student, doc["faults"])
    own = grade(out, "own_copy")
    assert own["faults"] == ["not your code"]
    assert "is not defined in your" in own["checks"][0]["reason"]


@needs_bwrap
def test_nothing_of_a_hidden_check_reaches_the_student(graded):
    exercise, out, subs = graded
    for student in ("printer", "raiser"):
        if student not in subs:
            continue
        doc = grade(out, student)
        hidden = [c for c in doc["checks"] if c["hidden"]]
        assert hidden, "the test needs hidden checks"
        if student == "printer":
            assert doc["score"] == doc["max_score"]
            assert "LEAKMARK" in doc["output_hidden"]      # the instructor's file has it all
        public_lines = set(doc["output"].splitlines())
        hidden_lines = [line for line in doc["output_hidden"].splitlines()[1:]
                        if line.startswith("LEAKMARK") and line not in public_lines]
        secrets = set(hidden_lines)
        for line in hidden_lines:
            secrets.update(number for number in FLOAT_RE.findall(line)
                           if number not in doc["output"] and number not in "\n".join(
                               c["reason"] for c in doc["checks"] if not c["hidden"]))
        public = "\n".join([doc["output"]] + [c["reason"] for c in doc["checks"]
                                               if not c["hidden"]])
        for check in hidden:     # the instructor's reasons (may name inputs, or hold the
            reason = check["reason"]   # student's exception message with the arguments)
            secrets.update(line for line in reason.splitlines()
                           if len(line) > 12 and line not in public)
            secrets.update(number for number in FLOAT_RE.findall(reason)
                           if number not in public)
        shown = student_files(out, student)
        for what, text in shown.items():
            leaked = sorted(secret for secret in secrets if secret in text)
            assert not leaked, (exercise, student, what, leaked[:5])
        results = json.loads(shown["results.json"])
        if student == "printer":   # (the raiser's public crash reasons show its message)
            assert "LEAKMARK" not in shown["results.json"]
        for test in results["tests"]:
            if test["name"].endswith("(hidden)"):
                assert test["visibility"] == "after_published"
                assert "hidden check" in test["output"] or test["output"] == "[pass] passed."
        if student == "printer":  # the page shows just what was printed in the public checks
            assert shown["feedback"].count("LEAKMARK") == doc["output"].count("LEAKMARK") > 0
        assert "<img" not in shown["feedback"].split("(hidden)", 1)[-1].split("</table>")[0]


@needs_bwrap
def test_the_untouched_team_stub_plays_no_match_and_scores_0(tmp_path):
    subs = tmp_path / "subs"
    (subs / "empty").mkdir(parents=True)
    (subs / "stub").mkdir()
    for name in ("roles.py", "skills.py"):
        (subs / "stub" / name).write_text((REPOSITORY / "exercises" / name).read_text()
                                          + "\n# only a comment\n")
    summary = grade_all(subs, EXERCISES["team"], tmp_path / "out", GradeOptions(seed=1),
                        show_progress=False)
    assert summary["infrastructure"] == {}
    for student in ("empty", "stub"):
        doc = grade(tmp_path / "out", student)
        assert doc["score"] == 0 and doc["faults"] == ["not attempted"], doc["checks"]
        assert doc["seconds"] < 10     # no match was played


def test_the_stub_rule_ignores_formatting_imports_and_aliases_but_not_code(tmp_path):
    from framework.grading import attempt

    stub = (REPOSITORY / "exercises" / "kicking.py").read_text()
    (tmp_path / "kicking.py").write_text("# my notes\n\n" + stub.replace("# YOUR CODE HERE",
                                                                        "# TODO")
                                         + "\n\n\nfrom framework.world.units import wrap_angle\n"
                                         + "x = wrap_angle\n")
    assert attempt.not_attempted(tmp_path, ("kicking.py",))
    (tmp_path / "kicking.py").write_text(stub + "\n\ndef helper():\n    return 1\n")
    assert not attempt.not_attempted(tmp_path, ("kicking.py",))
    (tmp_path / "kicking.py").unlink()
    assert attempt.not_attempted(tmp_path, ("kicking.py",))      # missing: the stub is used


def test_in_a_release_the_stub_rule_reads_the_shipped_stubs_json(tmp_path, monkeypatch):
    """In a release exercises/ is the student's working copy; stubs.json is the stub."""
    from framework.grading import attempt

    stub = (REPOSITORY / "exercises" / "kicking.py").read_text()
    (tmp_path / "stubs.json").write_text(json.dumps({"kicking.py": stub}))
    monkeypatch.setattr(attempt, "STUBS_FILE", tmp_path / "stubs.json")
    edited = tmp_path / "edited"
    edited.mkdir()
    (edited / "kicking.py").write_text(stub.replace("# YOUR CODE HERE", "x = 1  # mine", 1))
    assert not attempt.not_attempted(edited, ("kicking.py",))
    assert attempt.not_attempted(edited, ("safety.py",))         # not in it: missing, the stub
    (edited / "kicking.py").write_text(stub)
    assert attempt.not_attempted(edited, ("kicking.py",))


def test_own_functions_are_the_defs_lambdas_and_their_aliases():
    from framework.grading.attempt import own_functions

    source = ("import numpy as np\n"
              "def f(x):\n    return x\n"
              "g = h = f\n"
              "k = lambda x: x\n"
              "import other\n"
              "m = other.m\n"
              "def n():\n    pass\n"
              "from exercises.mine import n\n"
              "def p():\n    pass\n"
              "from exercises.mine import *\n"
              "def q():\n    pass\n")
    assert own_functions(source) == {"q"}
    wrappers = ("from framework.world import units\n"
                "from framework.world.units import wrap_angle as _w\n"
                "def wrap_angle(a):\n    \"mine\"\n    return units.wrap_angle(a)\n"
                "def face_ball(a):\n    return _w(a)\n"    # a helper of another name: fine
                "def bearing(a):\n    return units.bearing(a) + 1\n")
    assert own_functions(wrappers) == {"face_ball", "bearing"}
    assert own_functions(source.rsplit("from exercises.mine import *", 1)[0]) == {
        "f", "g", "h", "k", "p"}
