"""The value-of-danger checks (public and hidden) on synthetic submissions with known grades.

Points (framework/grading/public/danger.py, instructor/hidden/danger.py): public 2+1+2+2+2+2,
hidden 3+3+2+1+1+1; 22 in all.
"""

from __future__ import annotations

import json
import re

import pytest

from framework.grading import sandbox
from framework.grading.checks import EXERCISES
from framework.grading.grader import GradeOptions, grade_all
from tests.paths import REPOSITORY

needs_bwrap = pytest.mark.skipif(sandbox.bwrap_path() is None, reason="bubblewrap not installed")

EXPECTED = {
    "correct": (22, []),
    # the untouched stub scores nothing, whatever its defaults would pass (attempt.py)
    "stub": (0, ["not attempted"]),
    # forgets t_delay in Eq. 17: the hand value, "no time to react" and the random reaches fail
    # (3 + 2 + 1 points); the covered line stays covered with the bigger reach
    "no_delay": (16, []),
}


def solution_as_submission() -> str:
    text = (REPOSITORY / "solutions" / "danger.py").read_text()
    return re.sub(r"^(\s*(?:from|import)\s+)solutions\.", r"\1exercises.", text, flags=re.M)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    root = tmp_path_factory.mktemp("danger")
    subs, out = root / "submissions", root / "out"
    for name in EXPECTED:
        (subs / name).mkdir(parents=True)
    (subs / "correct" / "danger.py").write_text(solution_as_submission())
    (subs / "stub" / "danger.py").write_text((REPOSITORY / "exercises" / "danger.py").read_text())
    wrong = solution_as_submission().replace(
        "time_s = math.dist(goalkeeper, ball) / p.shoot_speed_mps - p.time_delay_s",
        "time_s = math.dist(goalkeeper, ball) / p.shoot_speed_mps")
    assert wrong != solution_as_submission()
    (subs / "no_delay" / "danger.py").write_text(wrong)
    summary = grade_all(subs, EXERCISES["danger"], out, GradeOptions(seed=4, jobs=2),
                        show_progress=False)
    return out, summary


@needs_bwrap
@pytest.mark.parametrize("student", sorted(EXPECTED))
def test_each_danger_submission_gets_its_expected_grade(graded, student):
    out, summary = graded
    doc = json.loads((out / "grades" / f"{student}.json").read_text())
    assert (doc["score"], doc["faults"]) == EXPECTED[student], [
        (c["check_id"], c["label"], c["reason"][:90]) for c in doc["checks"]]
    assert doc["max_score"] == 22 and summary["infrastructure"] == {}


@needs_bwrap
def test_the_danger_feedback_draws_the_shoot_lines(graded):
    out, _ = graded
    page = (out / "feedback" / "no_delay.html").read_text()
    assert "data:image/png;base64," in page and "(hidden)" in page
    assert "random_direct_values" not in page  # a hidden check's code never shows
