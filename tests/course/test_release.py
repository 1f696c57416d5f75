"""The student release as a product: built into a temporary folder and used there as a student
would, with nothing but what it holds (its own Makefile, README, tests and docs)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from framework.course.release import student_text, write_release
from tests.paths import DOCS, REPOSITORY

TEXT_SUFFIXES = (".py", ".md", ".toml", ".txt", ".cfg", ".sh", ".c", ".h", ".html", ".js", ".css")
FORBIDDEN = re.compile(r"\bsolutions\b|\binstructor/|\bhidden/")
"""What the student's copy must never name: the reference team and the hidden checks."""


@pytest.fixture(scope="module")
def release(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("release") / "kickoff"
    write_release(out)
    return out


def text_files(top: Path) -> list[Path]:
    return [p for p in sorted(top.rglob("*")) if p.is_file()
            and (p.suffix in TEXT_SUFFIXES or p.name in ("Makefile", "README"))]


def mentions(top: Path) -> list[str]:
    """Every line of a text file under ``top`` that names the reference or the hidden checks."""
    found = []
    for path in text_files(top):
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if FORBIDDEN.search(line):
                found.append(f"{path.relative_to(top)}:{number}: {line.strip()[:100]}")
    return found


def test_the_release_holds_what_a_student_needs_and_nothing_of_the_course_team(release):
    top = {p.name for p in release.iterdir()}
    assert top == {"Makefile", "README.md", "baseline", "docs", "exercises", "firmware",
                   "framework", "kickoff.toml", "pyproject.toml", "setup.py", "sim", "tests",
                   "tools"}
    for gone in ("framework/course/exercises.py", "framework/course/release.py",
                 "framework/course/authoring.py", "docs/grading.md", "docs/reference-team.md",
                 "docs/architecture.md"):
        assert not (release / gone).exists(), gone
    for needed in ("docs/start.md", "docs/api.md", "docs/first-role.md", "tests/test_example.py",
                   "exercises/turning.py", "framework/grading/public/turn.py"):
        assert (release / needed).is_file(), needed
    assert "[tool.importlinter]" not in (release / "pyproject.toml").read_text()


def test_no_text_in_the_release_names_the_reference_team_or_the_hidden_checks(release):
    assert mentions(release) == []


def test_the_mention_finder_can_fail(tmp_path):
    (tmp_path / "a.md").write_text("ok\nsee solutions/kicking.py\n")
    (tmp_path / "b.py").write_text("# instructor/hidden/x.py\nsolutionsfoo = 1\n")
    assert mentions(tmp_path) == ["a.md:2: see solutions/kicking.py",
                                  "b.py:1: # instructor/hidden/x.py"]


CITED_PAGE = re.compile(r"\b(docs/[\w./-]+\.md)\b")


def test_every_page_the_release_cites_is_in_the_release(release):
    """A student follows a reference to docs/X.md and finds it (the course team's pages stay
    home, so nothing shipped may send a student to them)."""
    missing = []
    for path in text_files(release):
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            for page in CITED_PAGE.findall(line):
                if not (release / page).is_file():
                    missing.append(f"{path.relative_to(release)}:{number}: {page}")
    for page in (release / "docs").rglob("*.md"):
        for link in re.findall(r"\]\(([\w./-]+\.md)(?:#[\w-]*)?\)", page.read_text()):
            if not (page.parent / link).resolve().is_file():
                missing.append(f"{page.relative_to(release)}: link {link}")
    assert missing == []


CITED_TEST = re.compile(r"(?<![\w/])(tests/[\w./-]*\w)")


def test_every_test_file_a_shipped_page_cites_is_in_the_release(release):
    """A student reading "tests/x.py checks this" finds tests/x.py; the course team's own test
    suite stays home, so its files may be named only inside course-team regions."""
    missing = []
    for page in [release / "README.md", *sorted((release / "docs").rglob("*.md"))]:
        # an HTML comment is not shown to the reader (a note on what checks a table)
        text = re.sub(r"<!--.*?-->", lambda m: "\n" * m.group().count("\n"), page.read_text(),
                      flags=re.DOTALL)
        for number, line in enumerate(text.splitlines(), 1):
            for cited in CITED_TEST.findall(line):
                if not (release / cited).exists():
                    missing.append(f"{page.relative_to(release)}:{number}: {cited}")
    assert missing == []


def test_course_team_regions_are_cut_from_the_pages():
    page = "a\n<!-- course-team -->\nsecret\n<!-- /course-team -->\nb\n"
    assert student_text(page) == "a\nb\n"
    for path in DOCS.rglob("*.md"):
        text = path.read_text()
        assert text.count("<!-- course-team -->") == text.count("<!-- /course-team -->"), path


def test_the_release_readme_links_the_start_page_and_names_no_course_team_file(release):
    readme = (release / "README.md").read_text()
    assert "docs/start.md" in readme.split("\n## ")[0]
    for word in (".ci/run", "DESIGN.md"):
        assert word not in readme


def test_no_solution_region_and_no_hidden_check_leaks_into_the_release(release):
    files = text_files(release)
    text = "\n".join(p.read_text(errors="replace") for p in files)
    # Lines outside the solution regions are public, and so are the idioms the student tutorial
    # teaches (docs/first-role.md: "me = self.me(world)").
    outside = {line.strip() for line in (DOCS / "first-role.md").read_text().splitlines()}
    regions = []
    for solution in sorted((REPOSITORY / "solutions").glob("*.py")):
        inside, region = False, []
        regions.append((solution, region))
        for line in solution.read_text().splitlines():
            if "BEGIN SOLUTION" in line:
                inside = True
            elif "END SOLUTION" in line:
                inside = False
            elif inside:
                region.append(line.strip())
            else:
                outside.add(line.strip())
    # Two consecutive lines of a region, each in the release one after the other, are a leak; a
    # single line only when it is long enough not to be a common idiom ("if entry is None:" is
    # in the server's own code too).
    shipped_pairs = set()
    for path in files:
        lines = [line.strip() for line in path.read_text(errors="replace").splitlines()]
        lines = [line for line in lines if line]
        shipped_pairs.update(zip(lines, lines[1:]))
    for solution, region in regions:
        code = [line for line in region if line and not line.startswith("#")]
        for line in code:
            if len(line) > 30 and line not in outside:
                assert line not in text, f"{solution.name}: solution line leaked: {line}"
        for pair in zip(code, code[1:]):
            if all(len(line) > 12 and line not in outside for line in pair):
                assert pair not in shipped_pairs, f"{solution.name}: solution lines leaked: {pair}"
    for hidden in (REPOSITORY / "instructor" / "hidden").glob("*.py"):
        for line in hidden.read_text().splitlines():
            if line.strip().startswith("def "):
                assert line not in text, f"hidden check leaked: {line}"
    assert "# BEGIN SOLUTION" not in (release / "exercises" / "kicking.py").read_text()


FIRST_TEAM = {
    "__init__.py": "",
    "my_roles.py": '''from framework.student import Command, Role


class ChaseRole(Role):
    def tick(self, world):
        me = self.me(world)
        if world.ball is None:
            return Command.stop()
        to_ball = world.ball.position - me.position
        return Command(velocity=to_ball.normalized() * min(1.5, 2.0 * to_ball.length))
''',
    "team.toml": 'name = "My first team"\ngoalkeeper = 1\n\n[roles]\n' + "".join(
        f'{symbol} = ".my_roles:ChaseRole"\n'
        for symbol in ("GK", "AT1", "AT2", "BG", "PC", "PW1", "PW2", "GD")),
}


def test_a_student_installs_plays_tests_and_checks_with_the_release_alone(release, tmp_path):
    """The student's way in, from the README: make demo, make test, make check, and a match of
    a team written from docs/first-role.md. Installs the release into its own .venv with its
    own Makefile (pip reuses the wheels the checkout's install downloaded)."""
    env = {key: value for key, value in os.environ.items()
           if not key.startswith(("VIRTUAL_ENV", "PYTHONPATH"))}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if ".venv" not in p)
    python = f"{sys.base_prefix}/bin/python3"

    def make(*target: str, timeout: int = 1200) -> subprocess.CompletedProcess:
        return subprocess.run(["make", "-C", str(release), f"PYTHON={python}", *target],
                              capture_output=True, text=True, env=env, timeout=timeout)

    demo = make("demo", "DURATION=6")
    assert demo.returncode == 0, demo.stdout[-3000:] + demo.stderr[-3000:]
    assert "blue" in demo.stdout and "yellow" in demo.stdout
    result = json.loads((release / "match-out" / "result.json").read_text())
    assert result["blue"] == "exercises" and result["yellow"] == "baseline"
    tests = make("test")
    assert tests.returncode == 0, tests.stdout[-3000:] + tests.stderr[-3000:]
    assert "passed" in tests.stdout
    check = make("check")
    assert "Traceback" not in check.stdout + check.stderr, check.stdout[-3000:] + check.stderr
    for name in ("turn", "game", "roles", "move_to", "kicking", "safety", "danger", "team"):
        assert f"\n{name}: " in "\n" + check.stdout, (name, check.stdout[-3000:])
    team = tmp_path / "my_team"
    team.mkdir()
    for name, text in FIRST_TEAM.items():
        (team / name).write_text(text)
    kickoff = release / ".venv" / "bin" / "kickoff"
    match = subprocess.run([str(kickoff), "match", "--blue", str(team), "--duration", "6",
                            "--out", str(tmp_path / "match")], cwd=release, env=env,
                           capture_output=True, text=True, timeout=600)
    assert match.returncode == 0, match.stdout[-3000:] + match.stderr[-3000:]
    logs = "".join(p.read_text() for p in (tmp_path / "match" / "clients").glob("blue-*.log"))
    assert "Traceback" not in logs and "stands still" not in logs, logs[:2000]
