"""team.toml's [game] and [role_table]: the team's own game layer and role conditions are what
the client runs; a wrong entry is refused with the line and the fix; a team without them gets
the framework's simple stand-ins; a faulty function never stops the client."""

from pathlib import Path

import pytest

from framework.client.engine import RobotBrain
from framework.client.game import GameState, simple_game_state
from framework.client.role_table import SIMPLE_CONDITIONS
from framework.client.team import TeamError, resolve_team
from framework.protocol import messages as msg
from framework.world.state import Team
from solutions import game_layer, role_assignment

ROLES = "".join(f'{s} = ".roles:R"\n' for s in ("GK", "AT1", "AT2", "BG", "PC", "PW1", "PW2",
                                                  "GD"))
LOGIC = '''
CALLS = []

def next_state(state, char):
    CALLS.append((state, char))
    return "in_play" if char == " " else "out_of_play"

def broken(state, char):
    raise RuntimeError("not written yet")

def area(ball_x_m, field_length_m, area_ends):
    return 5

NOT_A_FUNCTION = 3
'''


def write_team(folder: Path, sections: str) -> Path:
    folder.mkdir()
    (folder / "__init__.py").write_text("")
    (folder / "roles.py").write_text("from framework.student import Command, Role\n"
                                     "class R(Role):\n    def tick(self, world):\n"
                                     "        return Command.stop()\n")
    (folder / "logic.py").write_text(LOGIC)
    (folder / "team.toml").write_text(f'name = "t"\ngoalkeeper = 1\n[roles]\n{ROLES}{sections}')
    return folder


def test_the_reference_team_names_the_exercises_functions():
    team = resolve_team("solutions")
    assert team.next_state is game_layer.next_state
    assert team.role_functions.rank is role_assignment.rank
    assert team.role_functions.ball_area is role_assignment.ball_area
    assert team.role_functions.distance_class is role_assignment.distance_class
    assert team.role_functions.relation is role_assignment.relation


def test_the_baseline_has_its_own_game_layer_and_no_conditions():
    team = resolve_team("baseline")
    assert team.next_state.__module__ == "baseline.game"
    assert team.next_state.__name__ not in ("next_state", "run")
    assert team.role_functions == SIMPLE_CONDITIONS


def test_a_team_without_the_sections_gets_the_simple_stand_ins(tmp_path):
    team = resolve_team(write_team(tmp_path / "plain", ""))
    assert team.next_state is simple_game_state and team.role_functions == SIMPLE_CONDITIONS


def test_a_partial_role_table_section_keeps_the_stand_ins_for_the_rest(tmp_path):
    team = resolve_team(write_team(tmp_path / "part", '[role_table]\nball_area = ".logic:area"\n'))
    assert team.role_functions.ball_area(0.0, 6.0, ()) == 5
    assert team.role_functions.rank is SIMPLE_CONDITIONS.rank


@pytest.mark.parametrize("sections, line, message", [
    ('[game]\nnext_state = ".logic:nxt_state"\n', 13, r"has no 'nxt_state'.*Did you mean "
                                                        r"'next_state'"),
    ('[game]\nnext_state = ".nowhere:next_state"\n', 13, "nowhere"),
    ('[game]\nnext_state = "logic next_state"\n', 13, "must be written 'module:attribute'"),
    ('[game]\nnext_state = ".logic:NOT_A_FUNCTION"\n', 13, "is not a function"),
    ('[game]\nnextstate = ".logic:next_state"\n', 13, "Did you mean 'next_state'"),
    ('[role_table]\nranks = ".logic:area"\n', 13, "Did you mean 'rank'"),
])
def test_a_wrong_entry_names_the_line_and_the_fix(tmp_path, sections, line, message):
    folder = write_team(tmp_path / f"bad{abs(hash(sections)) % 10**6}", sections)
    with pytest.raises(TeamError, match=message) as caught:
        resolve_team(folder)
    text = str(caught.value)
    assert f"team.toml:{line}:" in text
    assert "is not one of" in text or ("write next_state = " in text
                                       and "(state: str, char: str) -> str" in text)


def hear(char: str, time_s: float) -> msg.Hear:
    return msg.Hear(time_s, msg.REFEREE_ID, msg.RefereeBox(ord(char)))


def test_the_client_runs_the_teams_next_state(tmp_path):
    team = resolve_team(write_team(tmp_path / "runs", '[game]\nnext_state = ".logic:next_state"\n'))
    brain = RobotBrain(team, Team.BLUE, 2, tick_budget_s=None)
    brain.on_hear(hear("K", 1.0))
    assert brain.game.info.state is GameState.OUT_OF_PLAY
    brain.on_hear(hear(" ", 2.0))
    assert brain.game.info.state is GameState.IN_PLAY
    calls = __import__(team.package + ".logic", fromlist=["CALLS"]).CALLS
    assert calls == [("halt", "K"), ("out_of_play", " ")]


def test_a_raising_next_state_is_counted_logged_once_and_the_state_kept(tmp_path, caplog):
    team = resolve_team(write_team(tmp_path / "raises", '[game]\nnext_state = ".logic:broken"\n'))
    brain = RobotBrain(team, Team.BLUE, 2, tick_budget_s=None)
    for i, char in enumerate("S K s"):
        brain.on_hear(hear(char, float(i)))
    assert brain.game.info.state is GameState.HALT and brain.game.info.last_command == "s"
    assert brain.stats["game.faults"] == 5
    warnings = [r for r in caplog.records if "next_state" in r.getMessage()]
    assert len(warnings) == 1 and "RuntimeError: not written yet" in warnings[0].getMessage()
    assert "Fix next_state" in warnings[0].getMessage()
