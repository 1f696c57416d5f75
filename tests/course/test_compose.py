"""``kickoff compose``: the best module of each exercise, its provenance, and the checks.

The grade files are written here in the grader's format (``kickoff grade`` itself is tested in
tests/grading/); the students' files are the reference's, so the composed team must load, pass
the public checks and play.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from framework.course import compose, league_bench
from framework.grading import sandbox
from tests.paths import REPOSITORY


def grade(folder: Path, student: str, exercise: str, score: float, max_score: float,
          hidden: float) -> None:
    checks = [{"check_id": "public", "points": score - hidden, "hidden": False, "label": "pass"},
              {"check_id": "hidden", "points": hidden, "hidden": True, "label": "pass"}]
    (folder / "grades").mkdir(parents=True, exist_ok=True)
    (folder / "grades" / f"{student}.json").write_text(json.dumps(
        {"format": 2, "student": student, "exercise": exercise, "seed": 0, "score": score,
         "max_score": max_score, "checks": checks, "seconds": 1.0}))


@pytest.fixture
def klass(tmp_path):
    """Grades of three exercises and the students' folders (the reference's files)."""
    files = league_bench.reference_files()
    subs = tmp_path / "subs"
    for student, names in {"alice": ["kicking.py"], "bob": ["kicking.py"],
                           "carol": ["kicking.py"], "dave": ["turning.py"],
                           "erin": ["turning.py"],
                           "frank": ["roles.py", "skills.py", "kicking.py", "__init__.py"]}.items():
        (subs / student).mkdir(parents=True)
        for name in names:
            text = files[name] + (f"# {student}'s copy\n" if name != "__init__.py" else "")
            (subs / student / name).write_text(text)
    grade(tmp_path / "g-kicking", "alice", "kicking", 18, 18, 8)
    grade(tmp_path / "g-kicking", "bob", "kicking", 18, 18, 9)     # ties alice; more hidden
    grade(tmp_path / "g-kicking", "carol", "kicking", 18, 18, 9)   # ties bob; b < c
    grade(tmp_path / "g-turn", "dave", "turn", 10, 10, 5)
    grade(tmp_path / "g-turn", "erin", "turn", 6, 10, 2)
    grade(tmp_path / "g-team", "frank", "team", 4, 6, 0)
    return tmp_path, [(tmp_path / f"g-{x}", subs) for x in ("kicking", "turn", "team")]


def test_the_best_grade_wins_ties_by_hidden_points_then_name(klass):
    tmp_path, grades = klass
    team = compose.compose(grades, tmp_path / "team")
    choices = team["choices"]
    assert choices["kicking"]["student"] == "bob"
    assert choices["turn"]["student"] == "dave"
    # the team exercise brings its roles and the other files it changed, not another
    # exercise's module (kicking.py is bob's) and not the package's __init__
    assert choices["team"]["student"] == "frank"
    assert sorted(choices["team"]["files"]) == ["roles.py", "skills.py"]
    assert choices["safety"]["student"] is None   # nobody graded: the stub
    out = tmp_path / "team"
    assert "# bob's copy" in (out / "kicking.py").read_text()
    assert "# frank's copy" in (out / "roles.py").read_text()
    manifest = tomllib.loads((out / "team.toml").read_text())
    entry = manifest["provenance"]["kicking.py"]
    assert (entry["student"], entry["exercise"], entry["grade"], entry["hidden_points"]) == (
        "bob", "kicking", 18, 9)
    assert entry["sha256"] == hashlib.sha256((out / "kicking.py").read_bytes()).hexdigest()
    assert manifest["roles"]["GK"]   # the manifest of exercises/ is kept
    # the composed team loads as a client would load it
    loaded = subprocess.run(
        [sys.executable, "-c", "import sys\nfrom framework.client.team import resolve_team\n"
         "from framework.client.cli import check_team\n"
         "print(check_team(resolve_team(sys.argv[1])))", str(out)],
        capture_output=True, text=True, cwd=REPOSITORY, timeout=60)
    assert loaded.stdout.strip() == "None", loaded.stderr


def test_pins_and_exclusions_and_their_errors(klass):
    tmp_path, grades = klass
    team = compose.compose(grades, tmp_path / "team", pins={"kicking": "carol"},
                           exclude={"dave"})
    assert team["choices"]["kicking"]["student"] == "carol"
    assert team["choices"]["kicking"]["note"] == "pinned"
    assert team["choices"]["turn"]["student"] == "erin"
    with pytest.raises(compose.ComposeError, match="no grade of 'zed' for kicking; graded: "
                                                   "alice, bob, carol"):
        compose.compose(grades, tmp_path / "team", pins={"kicking": "zed"})
    with pytest.raises(compose.ComposeError, match="write it as EXERCISE=STUDENT"):
        compose.parse_pins(["kicking"])
    with pytest.raises(compose.ComposeError, match="no exercise 'kick'"):
        compose.parse_pins(["kick=bob"])
    (tmp_path / "mine").mkdir()
    with pytest.raises(compose.ComposeError, match="not written by kickoff compose"):
        compose.compose(grades, tmp_path / "mine")
    with pytest.raises(compose.ComposeError, match="is not a folder"):
        compose.parse_grades([str(tmp_path / "nowhere")], tmp_path)


@pytest.mark.skipif(sandbox.bwrap_path() is None, reason="bubblewrap not installed")
def test_the_composed_team_is_checked_and_plays_the_reference(klass):
    tmp_path, grades = klass
    team = compose.compose(grades, tmp_path / "team")
    report = compose.check(tmp_path / "team", team, matches=1, duration_s=4.0, robots=2,
                           exercises=("kicking", "turn"), progress=lambda text: None)
    assert report["load_error"] is None
    assert report["public"]["kicking"]["score"] == report["public"]["kicking"]["max_score"]
    assert report["public"]["turn"]["failed"] == []
    assert report["ok"]
    assert report["against_reference"]["played"] == 1
    match = report["matches"][0]
    assert match["blue"] == "composed" and match["yellow"] == "@reference"
    check = tmp_path / "team-check"
    assert (check / match["log"]).stat().st_size > 1000
    assert "Against the reference: 1 matches" in (check / "compose-report.md").read_text()
