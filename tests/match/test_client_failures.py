"""A match whose clients fail: it stops at once and says why; role faults are counted per robot.

Issue 14: a team that does not load, or a client that exits, used to make the match wait the
whole connect timeout (60 s) and then blame "did not connect"; a role that raises was only in
the clients' logs.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from framework.match.cli import summary
from framework.match.runner import ClientsFailed, MatchConfig, play_match
from tests.match.test_runner import simple_clients

SYMBOLS = ("AT1", "AT2", "BG", "GD", "GK", "PC", "PW1", "PW2")


def make_team(folder: Path, roles_py: str, target: str) -> Path:
    folder.mkdir()
    (folder / "__init__.py").write_text("")
    (folder / "roles.py").write_text(roles_py)
    (folder / "team.toml").write_text(
        'name = "test team"\n[roles]\n' + "".join(f'{s} = "{target}"\n' for s in SYMBOLS))
    return folder


def test_a_team_whose_roles_do_not_exist_stops_kickoff_match_at_once(tmp_path):
    team = make_team(tmp_path / "bad_team", "", ".roles:Nope")
    started = time.monotonic()
    run = subprocess.run([sys.executable, "-m", "framework.cli", "match", "--blue", str(team),
                          "--yellow", "baseline", "--duration", "4", "--out",
                          str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    wall = time.monotonic() - started
    assert run.returncode != 0
    assert wall < 20, f"took {wall:.1f} s: the match waited for the connect timeout (60 s)"
    message = run.stderr
    for number in range(1, 6):
        assert f"blue-{number}" in message, message
    assert "exit status 2" in message
    assert f"{team / 'team.toml'}" in message
    assert '[roles] AT1, AT2, BG, GD, GK, PC, PW1, PW2 = ".roles:Nope"' in message
    assert "has no 'Nope'" in message and "fix:" in message
    # one client process per team (kickoff match's default): the team's log
    assert str(tmp_path / "out" / "clients" / "blue.log") in message
    assert "did not connect" not in message


def exits_at_once(team, color, number, port, seed):
    if (color.value, number) == ("blue", 2):
        return [sys.executable, "-c",
                "import sys; print('boom: the client cannot start'); sys.exit(3)"]
    return simple_clients(team, color, number, port, seed)


@pytest.mark.parametrize("with_folder", [True, False])
def test_a_client_that_exits_at_once_stops_the_match_at_once(tmp_path, with_folder):
    config = MatchConfig(blue="simple", yellow="simple", duration_s=2.0,
                         connect_timeout_s=60.0, client_command=exits_at_once)
    started = time.monotonic()
    with pytest.raises(ClientsFailed) as caught:
        play_match(config, tmp_path if with_folder else None)
    assert time.monotonic() - started < 20
    message = str(caught.value)
    assert "blue-2 (exit status 3)" in message and "boom: the client cannot start" in message
    assert set(caught.value.failures) == {"blue-2"}
    failure = caught.value.failures["blue-2"]
    assert failure["exit"] == 3
    if with_folder:
        assert failure["log"] == str(tmp_path / "clients" / "blue-2.log")
        assert failure["log"] in message
    else:  # the output is captured all the same
        assert failure["log"] is None


GIVES_UP = """
import socket, sys
port, color, number = int(sys.argv[1]), sys.argv[2], int(sys.argv[3])
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
sock.settimeout(5.0)
init = f"(init (version 1) (number {number}) ({color}) (global2) (Myname q{number}))"
sock.sendto(init.encode(), ("127.0.0.1", port))
sees = 0
while True:
    data = sock.recv(65535)
    if data.startswith(b"(see"):
        sees += 1
        if sees == 40:
            print("kickoff client: gave up after 40 frames", flush=True)
            sys.exit(4)
        sock.sendto(b"(com (0 0 0))", ("127.0.0.1", port))
"""


def test_a_client_that_exits_during_the_match_is_named_in_the_result(tmp_path):
    script = tmp_path / "gives_up.py"
    script.write_text(GIVES_UP)

    def command(team, color, number, port, seed):
        if (color.value, number) == ("yellow", 3):
            return [sys.executable, str(script), str(port), color.value, str(number)]
        return simple_clients(team, color, number, port, seed)

    config = MatchConfig(blue="simple", yellow="simple", duration_s=2.0, client_command=command)
    result = play_match(config, tmp_path / "out")   # the match goes on without it
    doc = json.loads((tmp_path / "out" / "result.json").read_text())
    assert doc["clients"]["yellow-3"] == 4
    assert set(doc["client_errors"]) == {"yellow-3"}
    assert "gave up after 40 frames" in doc["client_errors"]["yellow-3"]["error"]
    text = summary(result)
    assert "yellow-3's client exited during the match (exit status 4)" in text
    assert "gave up after 40 frames" in text


RAISING_ROLE = '''
from framework.student import Command, Role


class RaisingRole(Role):
    def tick(self, world):
        if self.number == 2:
            raise ValueError("this role is broken")
        return Command()
'''


def test_role_errors_are_counted_per_robot_in_the_result_and_the_summary(tmp_path):
    team = make_team(tmp_path / "raising_team", RAISING_ROLE, ".roles:RaisingRole")
    config = MatchConfig(blue=str(team), yellow=str(team), duration_s=1.0)
    result = play_match(config, tmp_path / "out")
    doc = json.loads((tmp_path / "out" / "result.json").read_text())
    assert set(doc["faults"]) == {f"{c}-{n}" for c in ("blue", "yellow") for n in range(1, 6)}
    for color in ("blue", "yellow"):
        assert doc["faults"][f"{color}-2"]["role.errors"] > 0, doc["faults"]
        assert doc["faults"][f"{color}-1"] == {}
    assert result.faults == doc["faults"]
    assert doc["client_errors"] == {}
    text = summary(result)
    assert "role faults of blue-2: " in text and "role faults of yellow-2: " in text
    assert "role faults of blue-1" not in text
    # where to read which role raised what: its client's log (the team's, one process a team)
    log = tmp_path / "out" / "clients" / "blue.log"
    assert "role faults of blue-2: role.errors" in text
    assert f"(which code, and its error: {log})" in text
    assert "robot blue 2" in log.read_text()
    assert "RaisingRole.tick raised ValueError: this role is broken" in log.read_text()


def test_a_match_without_role_faults_says_so(tmp_path):
    team = make_team(tmp_path / "quiet_team", RAISING_ROLE.replace("== 2", "== 99"),
                     ".roles:RaisingRole")
    result = play_match(MatchConfig(blue=str(team), yellow=str(team), duration_s=0.5), None)
    assert result.faults and not any(result.faults.values())
    assert "no role errors (10 clients reported)" in summary(result)


def test_a_realtime_match_stops_at_once_too(tmp_path):
    import threading

    config = MatchConfig(blue="simple", yellow="simple", duration_s=2.0, realtime=True,
                         connect_timeout_s=60.0, client_command=exits_at_once)
    box: dict = {}

    def play() -> None:   # in a thread: another test's event loop may be running in this one
        try:
            play_match(config, tmp_path)
        except ClientsFailed as error:
            box["error"] = error

    started = time.monotonic()
    thread = threading.Thread(target=play)
    thread.start()
    thread.join(timeout=60)
    assert time.monotonic() - started < 20
    assert "blue-2 (exit status 3)" in str(box["error"])


def test_the_summary_shows_what_each_teams_game_layer_and_roles_did(tmp_path):
    # A team with no [game] and no [role_table] gets the framework's stand-ins: the game layer
    # never visits "pre_set_play" or "set_play" (framework.client.game.simple_game_state); the
    # goalkeeper (robot 1) plays GK in every frame and the four field players never do. Every
    # frame a robot is seen counts once in each part.
    team = make_team(tmp_path / "plain_team", RAISING_ROLE.replace("== 2", "== 99"),
                     ".roles:RaisingRole")
    result = play_match(MatchConfig(blue=str(team), yellow="baseline", duration_s=1.0), None)
    plain = result.play["blue"]
    assert set(plain["states"]) <= {"halt", "out_of_play", "in_play"}
    roles = plain["roles"]
    assert sum(plain["states"].values()) == sum(roles.values()) == 5 * roles["GK"]
    assert result.to_json()["play"] == result.play
    lines = summary(result).splitlines()
    assert f"{team} (blue) roles: " in "\n".join(lines) and "GK 20%" in "\n".join(lines)
    states = next(line for line in lines if line.startswith(f"{team} (blue) game states: "))
    assert "set play" not in states


def test_a_clients_play_counters_are_taken_only_as_whole_counts():
    from framework.match.runner import _add_play
    team: dict = {"states": {}, "roles": {}}
    _add_play(team, {"state.in_play": 5, "played.AT1": 3, "played.": 9, "state.halt": -1,
                     "played.BG": True, "state.out_of_play": 2.5, "frames": 8, "role.errors": 1})
    _add_play(team, {"state.in_play": 1})
    _add_play(team, ["not", "a", "dict"])
    assert team == {"states": {"in_play": 6}, "roles": {"AT1": 3}}
