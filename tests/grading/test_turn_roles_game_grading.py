"""The turn, roles and game exercises (public and hidden checks) on synthetic submissions: the
reference solution gets full marks, the generated stub few points, and a typical mistake loses
the checks it should.

Points: turn public 1+2+2+2+1, hidden 4+1+1+1 (15: the wrap is given); roles public
2+1+1+2+2+2+2, hidden 4+2+1+1 (20); game public 1+1+1+1+2+1+1+2+1, hidden 4+3+1 (19).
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

FILES = {"turn": "turning.py", "roles": "role_assignment.py", "game": "game_layer.py"}
MAX = {"turn": 15, "roles": 20, "game": 19}
# (exercise, student) -> (score, faults). The untouched stubs score nothing, labelled "not
# attempted" (framework/grading/attempt.py), whatever their defaults would pass.
EXPECTED = {
    ("turn", "correct"): 15, ("turn", "stub"): (0, ["not attempted"]),
    # no wrap: the short way, the random situations and a heading beyond 2 pi fail
    ("turn", "no_wrap"): 15 - 2 - 4 - 1,
    ("roles", "correct"): 20, ("roles", "stub"): (0, ["not attempted"]),
    # the goalkeeper ranked with the field players: that check and the random situations fail
    ("roles", "gk_ranked"): 20 - 2 - 4 - 2,
    ("game", "correct"): 19, ("game", "stub"): (0, ["not attempted"]),
    # normal start always plays on: the normal start, the sequence, every pair and the random
    # sequences fail
    ("game", "start_plays_on"): 19 - 2 - 2 - 4 - 3,
}
MISTAKES = {
    ("turn", "no_wrap"): ("error = wrap_angle(psi - robot_heading_rad)",
                          "error = psi - robot_heading_rad"),
    ("roles", "gk_ranked"): ("field_players = [(n, d) for n, d in distances if n != goalkeeper]",
                             "field_players = distances"),
    ("game", "start_plays_on"): ('return "set_play" if state in ("pre_set_play", "set_play") '
                                 'else "in_play"', 'return "in_play"'),
}


def solution_as_submission(name: str) -> str:
    text = (REPOSITORY / "solutions" / name).read_text()
    return re.sub(r"^(\s*(?:from|import)\s+)solutions\.", r"\1exercises.", text, flags=re.M)


@pytest.fixture(scope="module", params=sorted(FILES))
def graded(request, tmp_path_factory):
    exercise = request.param
    file = FILES[exercise]
    root = tmp_path_factory.mktemp(exercise)
    subs, out = root / "submissions", root / "out"
    texts = {"correct": solution_as_submission(file),
             "stub": (REPOSITORY / "exercises" / file).read_text()}
    for (ex, student), (old, new) in MISTAKES.items():
        if ex == exercise:
            assert old in texts["correct"], old
            texts[student] = texts["correct"].replace(old, new)
    for student, text in texts.items():
        (subs / student).mkdir(parents=True)
        (subs / student / file).write_text(text)
    summary = grade_all(subs, EXERCISES[exercise], out, GradeOptions(seed=7, jobs=2),
                        show_progress=False)
    return exercise, out, summary


@needs_bwrap
def test_each_submission_gets_its_expected_grade(graded):
    exercise, out, summary = graded
    assert summary["infrastructure"] == {}
    for (ex, student), score in EXPECTED.items():
        if ex != exercise:
            continue
        doc = json.loads((out / "grades" / f"{student}.json").read_text())
        assert doc["max_score"] == MAX[exercise]
        want = score if isinstance(score, tuple) else (score, [])
        assert (doc["score"], doc["faults"]) == want, (student, [
            (c["check_id"], c["label"], c["reason"][:100]) for c in doc["checks"]
            if c["label"] != "pass"])


def test_the_student_modules_do_not_import_the_reference_layers():
    for file in FILES.values():
        for folder in ("solutions", "exercises"):
            text = (REPOSITORY / folder / file).read_text()
            assert "framework.client" not in text and "import framework" not in text, file
