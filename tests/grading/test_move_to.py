"""Move-to scenarios in the simulator: synthetic planners with known grades, labels, pictures.

Expected grades are worked from the scenarios' geometry, not from the reference planner:
every scenario but the free one has a robot on the straight line from start to target
(``random_scenario`` puts one on the midpoint), so a straight-line planner touches it. The
fault cases of ``submissions/move_to/`` (a plan_path that raises, never returns, calls
``sys.exit``, or goes straight through robots) and the planners built here from the stub are
graded in one grade_all run.
Points: public direct 1, detour 2, scenario_free 1, scenario_one 2, scenario_wall 2; hidden
11 x 1 (framework/grading/public/move_to.py, instructor/hidden/move_to.py): 19 in all.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from framework.grading import sandbox
from framework.grading.checks import EXERCISES, Context
from framework.grading.grader import GradeOptions, grade_all
from framework.grading.runner import StudentSession
from framework.grading.sandbox import Limits
from framework.grading.scenarios import MoveToScenario, judge, random_scenario, run_move_to
from tests.paths import REPOSITORY

SUBMISSIONS = Path(__file__).parent / "submissions" / "move_to"
needs_bwrap = pytest.mark.skipif(sandbox.bwrap_path() is None, reason="bubblewrap not installed")

STRAIGHT = "PlannedPath((tuple(start), tuple(target)), 0.0, 'direct', 1)"
TAILS = {  # appended to the generated stub, replacing its plan_path
    "hanging_on_obstacles": f"    while obstacles:\n        pass\n    return {STRAIGHT}\n",
    "raising_on_obstacles": f"    if obstacles:\n        raise RuntimeError('no detour yet')\n"
                            f"    return {STRAIGHT}\n",
    "illegal": "    return 'go right'\n",
}
EXPECTED = {
    "correct": (19, []),
    "stub": (0, ["not attempted"]),   # untouched: nothing is run (attempt.py)
    "hanging_on_obstacles": (2, ["timeout"]),      # the same two; every other call loops
    "raising_on_obstacles": (2, ["crash"]),
    "illegal": (0, ["illegal output"]),
    # submissions/move_to/ (their docstrings say why)
    "raising": (0, ["crash"]),
    "infinite_loop": (0, ["timeout"]),
    "sys_exit": (0, ["rule violation"]),
    "wrong": (2, []),                 # straight through: direct + scenario_free, as the stub
}


def solution_as_submission() -> str:
    text = (REPOSITORY / "solutions" / "planning.py").read_text()
    return re.sub(r"^(\s*(?:from|import)\s+)solutions\.", r"\1exercises.", text, flags=re.M)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    root = tmp_path_factory.mktemp("move_to")
    subs, out = root / "submissions", root / "out"
    stub = (REPOSITORY / "exercises" / "planning.py").read_text()
    shutil.copytree(SUBMISSIONS, subs)
    for name in set(EXPECTED) - {p.name for p in SUBMISSIONS.iterdir()}:
        (subs / name).mkdir(parents=True)
    (subs / "correct" / "planning.py").write_text(solution_as_submission())
    (subs / "stub" / "planning.py").write_text(stub)
    for name, tail in TAILS.items():
        (subs / name / "planning.py").write_text(
            stub + "\n\ndef plan_path(start, target, obstacles, field=None, params=None):\n"
            + tail)
    options = GradeOptions(seed=11, jobs=2, call_timeout_s=0.5,
                           limits=Limits(cpu_s=20, memory_bytes=512 * 2**20))
    summary = grade_all(subs, EXERCISES["move_to"], out, options, show_progress=False)
    return {"out": out, "summary": summary, "subs": subs}


def grade(out: Path, student: str) -> dict:
    return json.loads((out / "grades" / f"{student}.json").read_text())


@needs_bwrap
@pytest.mark.parametrize("student", sorted(EXPECTED))
def test_each_planner_gets_its_expected_grade_and_label(graded, student):
    doc = grade(graded["out"], student)
    assert (doc["score"], doc["faults"]) == EXPECTED[student], [
        (c["check_id"], c["label"], c["reason"][:100]) for c in doc["checks"]]
    assert doc["max_score"] == 19
    assert graded["summary"]["infrastructure"] == {}


@needs_bwrap
def test_a_fault_in_a_tick_is_labelled_and_the_scenario_goes_on(graded):
    raising = {c["check_id"]: c for c in grade(graded["out"], "raising_on_obstacles")["checks"]}
    one = raising["scenario_one"]
    assert one["label"] == "crash" and "stood still" in one["reason"]
    assert "RuntimeError: no detour yet" in one["reason"]
    # the process survives an exception, so ticks go on failing: 60 in a row, then the grader
    # stops asking and the robot stands still for the remaining 5 s * 60 - 60 ticks
    assert "300 tick(s)" in one["reason"] and "From tick 59 on" in one["reason"]
    hanging = {c["check_id"]: c for c in grade(graded["out"], "hanging_on_obstacles")["checks"]}
    assert hanging["scenario_one"]["label"] == "timeout"
    assert "From tick 0 on" in hanging["scenario_one"]["reason"]
    assert hanging["scenario_free"]["label"] == "pass"  # no obstacle: it answers at once


@needs_bwrap
def test_the_feedback_shows_the_path_and_a_replay_of_a_failed_scenario(graded):
    page = (graded["out"] / "feedback" / "wrong.html").read_text()
    assert page.count("data:image/gif;base64,") == 1        # one replay: the first failure
    assert page.count("data:image/png;base64,") >= 3        # the public scenarios (hidden: none)
    import base64
    gif = base64.b64decode(re.search(r"data:image/gif;base64,([^\"]+)", page).group(1))
    assert gif[:6] == b"GIF89a"
    good = (graded["out"] / "feedback" / "correct.html").read_text()
    assert "data:image/gif" not in good                       # nothing failed, nothing replayed
    assert "hidden_random" not in good and "random_scenario" not in good


def test_random_situations_are_seeded_and_block_the_straight_line():
    a = random_scenario(np.random.default_rng(5), 4, "a")
    b = random_scenario(np.random.default_rng(5), 4, "b")
    assert (a.start, a.target, a.obstacles) == (b.start, b.target, b.obstacles)
    for seed in range(30):
        s = random_scenario(np.random.default_rng(seed), 3 + seed % 4, "s")
        middle = ((s.start[0] + s.target[0]) / 2, (s.start[1] + s.target[1]) / 2)
        # a point on the segment within a robot's diameter of an obstacle: the line is blocked
        assert min(np.hypot(x - middle[0], y - middle[1]) for x, y in s.obstacles) < 0.2
        assert all(np.hypot(x - s.start[0], y - s.start[1]) > 0.45 for x, y in s.obstacles)


def test_the_same_seed_plays_the_same_scenario(tmp_path):
    scenario = MoveToScenario("one robot", (-1.0, 0.0), (1.0, 0.0), ((0.0, 0.0),), 3.0)
    work = tmp_path / "sub"
    work.mkdir()
    (work / "planning.py").write_text(solution_as_submission())
    runs = []
    for attempt in range(2):
        session = StudentSession(work, "exercises.planning", ("planning.py",),
                                 tmp_path / f"scratch{attempt}", kind="plain")
        try:
            runs.append(run_move_to(Context(session, np.random.default_rng(3)), scenario))
        finally:
            session.close()
    assert runs[0].trajectory == runs[1].trajectory
    verdict = judge(runs[0])
    assert verdict.passed, verdict.reason
    # the robot went round: somewhere it was more than a grown radius (0.195 m) off the x axis
    assert max(abs(y) for _, y in runs[0].trajectory) > 0.19


def test_kickoff_check_move_to_prints_the_scenarios_and_saves_pictures(tmp_path):
    mine = tmp_path / "exercises"
    mine.mkdir()
    (mine / "planning.py").write_text(solution_as_submission())
    result = subprocess.run([sys.executable, "-m", "framework.cli", "check", "move_to",
                             "--dir", str(mine), "--pictures", str(tmp_path / "pics")],
                            capture_output=True, text=True, cwd=REPOSITORY, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "move_to: 8 of 8 points" in result.stdout
    assert "PASS scenario: a wall of three robots [2/2]" in result.stdout
    assert "hidden" not in result.stdout
    picture = tmp_path / "pics" / "move_to-scenario_wall.png"
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list((tmp_path / "pics").glob("*.gif"))  # nothing failed: no replay


def test_kickoff_check_saves_the_replay_of_a_failed_scenario(tmp_path):
    mine = tmp_path / "exercises"
    mine.mkdir()
    (mine / "planning.py").write_text((SUBMISSIONS / "wrong" / "planning.py").read_text())
    result = subprocess.run([sys.executable, "-m", "framework.cli", "check", "move_to",
                             "--dir", str(mine), "--pictures", str(tmp_path / "pics")],
                            capture_output=True, text=True, cwd=REPOSITORY, timeout=120)
    assert result.returncode == 1, result.stdout + result.stderr   # straight through: fails
    assert "FAIL scenario: one robot in the way [0/2]" in result.stdout
    assert "touched the obstacle robot at (0.00, 0.00)" in result.stdout
    replay = tmp_path / "pics" / "move_to-scenario_one.gif"
    assert replay.read_bytes()[:6] == b"GIF89a" and "replay: " in result.stdout


@needs_bwrap
def test_fault_reasons_name_the_problem_and_nothing_is_an_infrastructure_error(graded):
    assert graded["summary"]["infrastructure"] == {}
    assert sorted(graded["summary"]["students"]) == sorted(EXPECTED)
    reasons = {name: " ".join(c["reason"] for c in grade(graded["out"], name)["checks"])
               for name in ("raising", "infinite_loop", "sys_exit", "wrong")}
    assert "IndexError" in reasons["raising"]
    assert "did not answer within" in reasons["infinite_loop"]
    assert "sys.exit(3)" in reasons["sys_exit"]
    assert "touched the obstacle robot at (0.00, 0.00)" in reasons["wrong"]
