"""The nbgrader notebooks of the mathematical exercises, through nbgrader itself.

One nbgrader course folder, one assignment ``math`` with every notebook: ``nbgrader
generate_assignment`` makes the student versions from solutions/notebooks/ (no solution may
survive), and ``nbgrader autograde`` grades a correct and an untouched submission. The points
expected in the gradebook are worked from the cells' ``points`` in build.py: kicking 2 + 3,
safety 3, danger 2 + 2, planning 2 + 1 + 2 + 2 + 2 + 2 + 2, roles 2 + 2 + 1 + 2 (32 autograded),
and the task cells for the ``.py`` parts 4 + 2 + 2 + 4 + 2 (14).
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from tests.paths import REPOSITORY

NOTEBOOKS = REPOSITORY / "solutions" / "notebooks"
NAMES = ("kicking", "safety", "danger", "planning", "roles")
GRADED = {  # grade cell -> points, per notebook (read off build.py by hand)
    "kicking": {"residual_tests": 2, "newton_tests": 3},
    "safety": {"alpha_tests": 3},
    "danger": {"reach_tests": 2, "values_tests": 2},
    "planning": {"entry_tests": 2, "step_a_tests": 1, "step_b_tests": 2, "search_tests": 2,
                 "visibility_tests": 2, "plan_tests": 2, "crossing_tests": 2},
    "roles": {"area_distance_tests": 2, "relation_rank_tests": 2, "lookup_tests": 1,
              "choose_tests": 2},
}
TASKS = {"kicking": 4.0, "safety": 2.0, "danger": 2.0, "planning": 4.0, "roles": 2.0}
PICTURES = {"kicking": 2, "safety": 1, "danger": 2, "planning": 1, "roles": 1}
nbgrader = pytest.importorskip("nbgrader")


def run_nbgrader(root: Path, *args: str) -> subprocess.CompletedProcess:
    scripts = str(Path(sys.executable).parent)
    env = dict(os.environ, PATH=scripts + os.pathsep + os.environ.get("PATH", ""))
    result = subprocess.run([sys.executable, "-m", "nbgrader", *args,
                             f"--CourseDirectory.root={root}"], cwd=root, env=env,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-4000:]
    return result


def cells(path: Path) -> list[dict]:
    return json.loads(path.read_text(encoding="utf-8"))["cells"]


def source(cell: dict) -> str:
    return "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    root = tmp_path_factory.mktemp("course")
    (root / "source" / "math").mkdir(parents=True)
    for name in NAMES:
        shutil.copy(NOTEBOOKS / f"{name}.ipynb", root / "source" / "math")
    run_nbgrader(root, "generate_assignment", "math", "--force")
    for student, folder in (("good", root / "source" / "math"), ("untouched",
                                                                 root / "release" / "math")):
        target = root / "submitted" / student / "math"
        target.mkdir(parents=True)
        for name in NAMES:
            shutil.copy(folder / f"{name}.ipynb", target)
    run_nbgrader(root, "autograde", "math", "--create", "--force")
    return root


def test_the_committed_notebooks_are_what_build_py_writes():
    spec = importlib.util.spec_from_file_location("kickoff_notebook_build", NOTEBOOKS / "build.py")
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    assert tuple(build.NOTEBOOKS) == NAMES
    assert sorted(p.stem for p in NOTEBOOKS.glob("*.ipynb")) == sorted(NAMES)
    for name, built in build.NOTEBOOKS.items():
        stored = [source(c) for c in cells(NOTEBOOKS / f"{name}.ipynb")]
        assert stored == [c.source for c in built], name


def test_student_versions_hold_no_solution(course):
    for name in NAMES:
        text = (course / "release" / "math" / f"{name}.ipynb").read_text()
        released = "\n".join(source(c) for c in json.loads(text)["cells"])
        assert "BEGIN SOLUTION" not in text and "END SOLUTION" not in text, name
        solution_cells = [c for c in json.loads(text)["cells"]
                          if c["metadata"].get("nbgrader", {}).get("solution")]
        assert solution_cells and all("raise NotImplementedError()" in source(c)
                                      for c in solution_cells), name
        # every line written between the markers is gone (short lines like `return best` may
        # also occur in given code, so only lines the given code does not contain are looked
        # for)
        given, hidden = [], []
        for cell in cells(NOTEBOOKS / f"{name}.ipynb"):
            inside = False
            for line in source(cell).splitlines():
                if "### BEGIN SOLUTION" in line or "### END SOLUTION" in line:
                    inside = "BEGIN" in line
                    continue
                (hidden if inside else given).append(line.strip())
        secret = [line for line in hidden if len(line) > 12 and line not in given]
        assert len(secret) >= 3, name  # the check below must have something to look for
        leaked = [line for line in secret if line in released]
        assert leaked == [], (name, leaked)
    kicking = (course / "release" / "math" / "kicking.ipynb").read_text()
    assert "atan2(E1 * v" not in kicking            # the solution's own line is gone
    assert "-0.0560109" in kicking                  # the hand-worked test stays
    planning = (course / "release" / "math" / "planning.ipynb").read_text()
    assert "2.0492423" in planning and "def box_corners" in planning   # tests and given code


def test_autograde_gives_full_marks_to_the_reference_and_none_to_the_untouched(course):
    from nbgrader.api import Gradebook

    warnings.filterwarnings("ignore", module="nbgrader")
    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gradebook:
        for name, graded in GRADED.items():
            for grade_id, points in graded.items():
                good = gradebook.find_grade(grade_id, name, "math", "good")
                untouched = gradebook.find_grade(grade_id, name, "math", "untouched")
                assert (good.auto_score, good.max_score) == (points, points), (name, grade_id)
                assert untouched.auto_score == 0.0, (name, grade_id)
        good = gradebook.find_submission("math", "good")
        untouched = gradebook.find_submission("math", "untouched")
        assert (good.score, untouched.score) == (32.0, 0.0)
        assert good.max_score == 32.0 + 14.0
        tasks = {notebook.name: [cell.max_score for cell in notebook.task_cells]
                 for notebook in gradebook.find_assignment("math").notebooks}
        assert tasks == {name: [points] for name, points in TASKS.items()}


def test_pictures_are_drawn_from_the_students_functions(course):
    """The reference's pictures show up in the notebook (PNG output and file); the untouched
    version's picture cells fail, because they call the functions the student has not written."""
    for name, count in PICTURES.items():
        for student, expected in (("good", count), ("untouched", 0)):
            folder = course / "autograded" / student / "math"
            images = [c for c in cells(folder / f"{name}.ipynb") if c["cell_type"] == "code"
                      and any("image/png" in o.get("data", {}) for o in c.get("outputs", []))]
            assert len(images) == expected, (name, student)
        shown = re.findall(r"show\(figure, '([a-z0-9_]+\.png)'\)",
                           (NOTEBOOKS / f"{name}.ipynb").read_text())
        assert len(shown) == count, name
        for png in shown:
            data = (course / "autograded" / "good" / "math" / png).read_bytes()
            assert data.startswith(b"\x89PNG") and len(data) > 5000, (name, png)
