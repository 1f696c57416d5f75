"""``kickoff client`` checks its team before it connects: every [roles] and [tasks] target of
team.toml is imported, and a wrong one is named with its key, what is wrong and the fix."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from framework.client.cli import STATS_PREFIX, check_team, stats_line
from framework.client.engine import RobotBrain
from framework.client.team import resolve_team
from framework.world.state import Team

SYMBOLS = ("AT1", "AT2", "BG", "GD", "GK", "PC", "PW1", "PW2")
ROLES = """
from framework.student import Command, Role


class GoodRole(Role):
    def tick(self, world):
        return Command()


not_a_role = 3
"""


def team(tmp_path: Path, roles: dict[str, str], tasks: dict[str, str] | None = None,
         files: dict[str, str] | None = None) -> Path:
    # a name of its own: a team's package (and its modules) are imported under its folder name
    folder = tmp_path / f"team_{tmp_path.name}"
    folder.mkdir()
    (folder / "__init__.py").write_text("")
    (folder / "roles.py").write_text(ROLES)
    for file, text in (files or {}).items():
        (folder / file).write_text(text)
    manifest = "[roles]\n" + "".join(f'{s} = "{roles.get(s, ".roles:GoodRole")}"\n'
                                     for s in SYMBOLS)
    if tasks:
        manifest += "[tasks]\n" + "".join(f'{k} = "{v}"\n' for k, v in tasks.items())
    (folder / "team.toml").write_text(manifest)
    return folder


def test_a_team_that_loads_passes_the_check(tmp_path):
    assert check_team(resolve_team(team(tmp_path, {}))) is None


def test_a_missing_class_names_the_line_the_file_and_a_suggestion(tmp_path):
    folder = team(tmp_path, {"GK": ".roles:GodRole", "AT1": ".roles:GodRole"})
    message = check_team(resolve_team(folder))
    assert message is not None
    assert str(folder / "team.toml") in message
    assert '[roles] AT1, GK = ".roles:GodRole"' in message
    assert "has no 'GodRole'. Did you mean 'GoodRole'?" in message
    assert f"fix: define GodRole in {folder / 'roles.py'}" in message


def test_each_kind_of_problem_is_explained(tmp_path):
    folder = team(tmp_path, {"AT2": ".rolez:GoodRole", "BG": "nowhere_at_all.roles:X",
                             "GD": ".broken:X", "PC": ".roles:not_a_role"},
                  tasks={"go": ".roles:nothing"},
                  files={"broken.py": "import no_such_module_q\n"})
    message = check_team(resolve_team(folder))
    assert message is not None
    assert "module 'rolez' not found: the leading dot means a module inside the team" in message
    assert f"create {folder / 'rolez.py'}" in message
    # a module outside the team: not a spelling matter (a release has no solutions/, say)
    assert "'nowhere_at_all.roles' is neither an installed package nor a module" in message
    assert "check the spelling" not in message
    assert "raised ModuleNotFoundError: No module named 'no_such_module_q'" in message
    assert f"fix the error in {folder / 'broken.py'}" in message
    assert "not a class derived from framework.student.Role" in message
    assert '[tasks] go = ".roles:nothing"' in message


def test_a_syntax_error_in_a_module_the_roles_import_names_that_file_and_line(tmp_path):
    # roles.py imports helper.py, whose line 2 does not parse: the fix names helper.py:2, not
    # roles.py (the module team.toml names) nor roles.py's import line.
    folder = team(tmp_path, {"GK": ".roles_with_helper:GoodRole"},
                  files={"helper.py": "x = 1\ny = [1, 2]]\n",
                         "roles_with_helper.py": "from . import helper\n" + ROLES})
    message = check_team(resolve_team(folder))
    assert message is not None
    assert f"fix the syntax error in {folder / 'helper.py'} at line 2" in message
    assert f"python -m py_compile {folder / 'helper.py'}" in message
    assert "fix the error in" not in message


def test_kickoff_client_exits_with_status_2_before_connecting(tmp_path):
    folder = team(tmp_path, {"GK": ".roles:Nope"})
    started = time.monotonic()
    # no server listens there: a client that got as far as connecting would wait 5 s
    run = subprocess.run([sys.executable, "-m", "framework.client", "--team", str(folder),
                          "--color", "blue", "--number", "1", "--server", "127.0.0.1:9",
                          "--timeout", "30"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2, run.stderr
    assert time.monotonic() - started < 20
    assert run.stderr.startswith("kickoff client: the team ")
    assert '[roles] GK = ".roles:Nope"' in run.stderr
    assert STATS_PREFIX not in run.stdout   # it never played


def test_the_stats_line_has_the_fault_counters(tmp_path):
    brain = RobotBrain(resolve_team(team(tmp_path, {})), Team.YELLOW, 4)
    brain.stats.update({"frames": 100, "role.errors": 3, "role.changes": 2,
                        "stopped.broken-role": 5, "role.over-budget": 0})
    line = stats_line(brain, "stopped")
    assert line.startswith(STATS_PREFIX) and "\n" not in line
    doc = json.loads(line[len(STATS_PREFIX):])
    assert doc["robot"] == "yellow-4" and doc["reason"] == "stopped"
    assert doc["faults"] == {"role.errors": 3, "stopped.broken-role": 5}
    assert doc["stats"]["frames"] == 100


def test_borrowing_solutions_where_there_is_none_says_what_is_true(tmp_path, monkeypatch):
    """docs/first-role.md's team borrows ``solutions.roles``; a course release has no
    solutions/, and "check the spelling" was the wrong advice there."""
    folder = team(tmp_path, {"GK": "solutions.roles:GoalkeeperRole"})
    for name in ("solutions", "solutions.roles"):
        monkeypatch.setitem(sys.modules, name, None)   # as if there were no solutions/
    message = check_team(resolve_team(folder))
    assert message is not None
    assert '[roles] GK = "solutions.roles:GoalkeeperRole"' in message
    assert "module 'solutions" in message and "not found" in message
    assert "neither an installed package nor a module on the Python path" in message
    assert "leading dot" in message and "check the spelling" not in message


def test_a_goalkeeper_the_field_has_no_robot_for_stops_the_client(tmp_path):
    """goalkeeper = 9 on the 2010 field (robots 1-5) used to play with nobody in goal."""
    import subprocess

    folder = team(tmp_path, {})
    manifest = folder / "team.toml"
    manifest.write_text("goalkeeper = 9\n" + manifest.read_text())
    done = subprocess.run([sys.executable, "-m", "framework.client", "--team", str(folder),
                           "--color", "blue", "--number", "1", "--server", "127.0.0.1:9",
                           "--duration", "0.1"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "goalkeeper = 9" in done.stderr and "robots 1-5" in done.stderr
