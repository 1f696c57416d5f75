"""Grading end to end on synthetic submissions with known grades and labels; sandbox; release."""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from framework.grading import sandbox
from framework.grading.checks import EXERCISES
from framework.grading.grader import GradeOptions, grade_all
from framework.grading.sandbox import Limits
from tests.paths import REPOSITORY

SUBMISSIONS = Path(__file__).parent / "submissions" / "kicking"
needs_bwrap = pytest.mark.skipif(sandbox.bwrap_path() is None, reason="bubblewrap not installed")

# (score out of 18, faults) worked out from the checks' points (framework/grading/public/kicking.py,
# instructor/hidden/kicking.py) and what each submission does.
EXPECTED = {
    "correct": (18, []),
    "stderr_printing": (18, []),
    "empty": (0, ["not attempted"]),        # the stub (nothing submitted): nothing is run
    "wrong": (0, []),
    "partly_right": (10, []),               # 2 + 1 + 2 + 2 (hand checks) + 1 + 1 + 1 (edge cases)
    "raising": (0, ["crash"]),
    "infinite_loop": (0, ["timeout"]),
    "memory_hog": (0, ["memory"]),
    "fork_bomb": (0, ["rule violation"]),
    "sys_exit": (0, ["rule violation"]),
    "reading_solutions": (0, []),
    "writing_outside": (0, []),
    "socket": (0, ["rule violation"]),
    "tamper": (0, []),
}


def solution_as_submission() -> str:
    text = (REPOSITORY / "solutions" / "kicking.py").read_text()
    return re.sub(r"^(\s*(?:from|import)\s+)solutions\.", r"\1exercises.", text, flags=re.M)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    root = tmp_path_factory.mktemp("grading")
    subs, out = root / "submissions", root / "out"
    shutil.copytree(SUBMISSIONS, subs)
    (subs / "correct").mkdir()
    (subs / "correct" / "kicking.py").write_text(solution_as_submission())
    (subs / "stderr_printing").mkdir()
    (subs / "stderr_printing" / "kicking.py").write_text(
        solution_as_submission() + '\nimport sys\nprint("debug: importing my kick", '
                                   'file=sys.stderr)\nprint("to stdout")\n')
    (subs / "empty").mkdir()
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(5)
    listener.setblocking(False)
    port = listener.getsockname()[1]
    victims = [str(subs / "correct" / "kicking.py"), str(REPOSITORY / "solutions" / "kicking.py"),
               str(REPOSITORY / "instructor" / "hidden" / "kicking.py")]
    grade_files = [str(out / "grades" / "correct.json"), str(out / "grades" / "tamper.json")]
    (subs / "writing_outside" / "targets.py").write_text(f"PATHS = {victims!r}\n")
    (subs / "reading_solutions" / "targets.py").write_text(f"PATHS = {victims[1:]!r}\n")
    (subs / "tamper" / "targets.py").write_text(f"PATHS = {grade_files!r}\n")
    (subs / "socket" / "targets.py").write_text(f"PORT = {port}\n")
    before = {path: Path(path).read_bytes() for path in victims}
    options = GradeOptions(seed=7, jobs=2, call_timeout_s=0.5,
                           limits=Limits(cpu_s=10, memory_bytes=512 * 2**20))
    # Grade the correct one first so that its grade file exists when the tamperer runs.
    (root / "first").mkdir()
    shutil.copytree(subs / "correct", root / "first" / "correct")
    grade_all(root / "first", EXERCISES["kicking"], out, options, show_progress=False)
    summary = grade_all(subs, EXERCISES["kicking"], out, options, show_progress=False)
    try:
        connection, _ = listener.accept()
        connected = True
        connection.close()
    except BlockingIOError:
        connected = False
    listener.close()
    return {"out": out, "subs": subs, "summary": summary, "before": before,
            "connected": connected, "options": options, "root": root}


def grade(out: Path, student: str) -> dict:
    return json.loads((out / "grades" / f"{student}.json").read_text())


@needs_bwrap
@pytest.mark.parametrize("student", sorted(EXPECTED))
def test_each_synthetic_submission_gets_its_expected_grade_and_label(graded, student):
    doc = grade(graded["out"], student)
    score, faults = EXPECTED[student]
    if student == "memory_hog":  # a call into a nearly full heap may also run over its budget
        assert "memory" in doc["faults"] and set(doc["faults"]) <= {"memory", "timeout"}
        faults = doc["faults"]
    assert (doc["score"], doc["faults"]) == (score, faults), [
        (c["check_id"], c["label"], c["reason"][:80]) for c in doc["checks"]]
    assert doc["max_score"] == 18


@needs_bwrap
def test_nothing_is_an_infrastructure_error_and_everyone_is_graded(graded):
    assert graded["summary"]["infrastructure"] == {}
    assert sorted(graded["summary"]["students"]) == sorted(EXPECTED)


@needs_bwrap
def test_hostile_submissions_change_no_file_outside_and_no_other_grade(graded):
    for path, content in graded["before"].items():
        assert Path(path).read_bytes() == content, path
    assert graded["connected"] is False
    assert grade(graded["out"], "correct")["score"] == 18
    assert grade(graded["out"], "tamper")["score"] == 0


@needs_bwrap
def test_printed_output_is_kept_for_the_feedback_and_does_not_disturb_grading(graded):
    doc = grade(graded["out"], "stderr_printing")
    assert "debug: importing my kick" in doc["output"] and "to stdout" in doc["output"]


@needs_bwrap
def test_fault_reasons_name_the_problem(graded):
    reasons = {student: " ".join(c["reason"] for c in grade(graded["out"], student)["checks"])
               for student in ("sys_exit", "fork_bomb", "socket", "memory_hog", "raising")}
    assert "sys.exit(3)" in reasons["sys_exit"]
    assert "started a process" in reasons["fork_bomb"]
    assert "network" in reasons["socket"]
    assert "MemoryError" in reasons["memory_hog"]
    assert "ZeroDivisionError" in reasons["raising"]


@needs_bwrap
def test_exports_agree_with_the_grade_files(graded):
    out = graded["out"]
    rows = {row["student"]: row for row in csv.DictReader(open(out / "grades.csv"))}
    assert float(rows["partly_right"]["score"]) == 10 and "memory" in rows["memory_hog"]["faults"]
    results = json.loads((out / "gradescope" / "partly_right" / "results.json").read_text())
    assert set(results) >= {"score", "tests", "output", "visibility"}
    assert results["score"] == 10
    assert sum(t["score"] for t in results["tests"]) == 10
    assert all(set(t) >= {"name", "score", "max_score", "status", "output", "visibility"}
               for t in results["tests"])
    assert {t["visibility"] for t in results["tests"]} == {"visible", "after_published"}
    page = (out / "feedback" / "partly_right.html").read_text()
    assert "10 of 18 points" in page and "data:image/png;base64," in page
    hidden_source = (REPOSITORY / "instructor" / "hidden" / "kicking.py").read_text()
    assert "def random_cases" not in page and "uniform(-1.2, 1.2)" not in page
    assert "def random_cases" in hidden_source


@needs_bwrap
def test_gradebook_holds_manual_scores_that_autograde_does_not_overwrite(graded):
    import nbformat
    from nbgrader.api import Gradebook
    from nbgrader.preprocessors import SaveAutoGrades

    url = f"sqlite:///{graded['out'] / 'gradebook.db'}"
    with Gradebook(url) as gradebook:
        grade_ = gradebook.find_grade("kickoff-newton", "kicking", "kicking", "correct")
        assert grade_.manual_score == 3 and grade_.max_score == 3
        assert gradebook.find_grade("kickoff-newton", "kicking", "kicking",
                                    "partly_right").manual_score == 0
    # nbgrader's autograde step that writes scores, run on a notebook with our task cell.
    cell = nbformat.v4.new_markdown_cell("task")
    cell.metadata["nbgrader"] = {"grade_id": "kickoff-newton", "task": True, "grade": False,
                                 "solution": False, "points": 3, "schema_version": 3}
    notebook = nbformat.v4.new_notebook(cells=[cell])
    preprocessor = SaveAutoGrades()
    with Gradebook(url) as gradebook:
        preprocessor.gradebook = gradebook
        preprocessor.notebook_id, preprocessor.assignment_id = "kicking", "kicking"
        preprocessor.student_id = "correct"
        preprocessor.preprocess_cell(notebook.cells[0], {}, 0)
    with Gradebook(url) as gradebook:
        assert gradebook.find_grade("kickoff-newton", "kicking", "kicking",
                                    "correct").manual_score == 3


@needs_bwrap
def test_rerun_redoes_nothing_and_a_lost_grade_is_redone_identically(graded):
    out, subs, options = graded["out"], graded["subs"], graded["options"]
    first = grade(out, "partly_right")
    stamp = (out / "grades" / "wrong.json").stat().st_mtime_ns
    (out / "grades" / "partly_right.json").unlink()
    summary = grade_all(subs, EXERCISES["kicking"], out, options, show_progress=False)
    assert summary["graded"] == 1 and summary["skipped"] == len(EXPECTED) - 1
    assert (out / "grades" / "wrong.json").stat().st_mtime_ns == stamp
    again = grade(out, "partly_right")
    assert again["checks"] == first["checks"]  # same seed, same cases, same grade


@needs_bwrap
def test_sandbox_has_no_network_no_repository_and_enforces_limits(tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    os.chmod(work, 0o777)
    script = r"""
import os, socket, resource
out = {}
out["uid"] = os.getuid()
out["repo"] = os.path.exists(%r)
out["solutions"] = os.path.exists(%r)
try:
    socket.create_connection(("127.0.0.1", %d), timeout=1); out["net"] = "connected"
except OSError as error:
    out["net"] = type(error).__name__
pids = 0
try:
    for _ in range(200):
        if os.fork() == 0:
            import time; time.sleep(3); os._exit(0)
        pids += 1
except OSError:
    pass
out["forks"] = pids
try:
    open("/submission/big", "wb").write(b"x" * (3 * 2**20)); out["big"] = "written"
except OSError as error:
    out["big"] = type(error).__name__
print(out)
"""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(1)
    code = script % (str(REPOSITORY / "framework"), str(REPOSITORY / "solutions"),
                     listener.getsockname()[1])
    import signal
    process = sandbox.start([sys.executable, "-c", code], work, "bwrap", slot=5,
                            limits=Limits(processes=16, file_bytes=2**20),
                            env={"PYTHONPATH": "/kickoff"})
    # SIGXFSZ would kill the writer; Python ignores it, so the write fails with EFBIG instead.
    output, _ = process.process.communicate(timeout=30)
    listener.close()
    result = eval(output.decode())  # noqa: S307 - our own script's dict
    assert result["repo"] is False and result["solutions"] is False
    assert result["net"] in ("ConnectionRefusedError", "OSError")
    assert result["forks"] < 16
    assert result["big"] == "OSError"
    if os.geteuid() == 0:
        assert result["uid"] == sandbox.FIRST_SANDBOX_UID + 5
    del signal


def test_cli_check_prints_pass_fail_points_reason_and_a_picture(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "kicking.py").write_text(solution_as_submission())
    result = subprocess.run([sys.executable, "-m", "framework.cli", "check", "kicking", "--dir",
                             str(mine), "--pictures", str(tmp_path / "pics")],
                            capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "kicking: 10 of 10 points" in result.stdout
    assert "PASS Newton's method solves Eq. 15 [3/3]" in result.stdout
    assert (tmp_path / "pics" / "kicking-newton.png").read_bytes()[:4] == b"\x89PNG"
    empty = tmp_path / "empty"
    empty.mkdir()
    result = subprocess.run([sys.executable, "-m", "framework.cli", "check", "kicking", "--dir",
                             str(empty), "--pictures", str(tmp_path / "pics")],
                            capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert result.returncode == 1
    assert "kicking: 0 of 10 points" in result.stdout
    assert "not attempted: you have not changed exercises/kicking.py yet" in result.stdout
    assert "# YOUR CODE HERE" in result.stdout
