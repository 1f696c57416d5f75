"""Real client processes against the real lockstep server on 127.0.0.1.

Each test starts ``python -m framework.client`` (the program ``kickoff client`` runs), steps the
server frame by frame with the synthetic two-camera scene, and reads the robot's command back out
of the 32-byte radio packet the server builds, so the whole path is exercised: see -> world model
-> game layer -> role layer -> role -> com -> server -> radio codec.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from framework.protocol.referee import LegacyRefereePacket
from framework.radio.packet import decode_packet
from framework.server.core import ServerConfig, ServerCore
from framework.server.lockstep import LockstepServer
from framework.server.synthetic import SyntheticScene
from framework.world.state import Team
from tests.paths import REPOSITORY

TEAMS = Path(__file__).with_name("teams")


def start_client(team: str, number: int, port: int, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "framework.client", "--team", team, "--color", "blue",
         "--number", str(number), "--server", f"127.0.0.1:{port}", "--defend", "negative",
         "--timeout", "3", *extra],
        cwd=REPOSITORY, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def force_start(counter: int = 1) -> list[tuple[bytes, bool]]:
    return [(LegacyRefereePacket("s", counter, 0, 0, 600).encode(), True)]


def play(team: str, steps: int, *extra: str, number: int = 3):
    """Run one client for ``steps`` frames; returns (blue slot results, server, the process's
    stderr)."""
    core = ServerCore(ServerConfig(), start_time=0.0)
    scene = SyntheticScene(seed=1)
    slots = []
    headings = []
    with LockstepServer(core, budget_s=3.0) as server:
        process = start_client(team, number, server.port, *extra)
        try:
            assert server.wait_for_clients(1, timeout_s=20.0), process.stderr.read()
            for k in range(steps):
                referee = force_start() if k == 2 else []
                packets = server.step(vision=scene.packets(k / 60), referee=referee)
                blue = [data for radio_team, data in packets if radio_team is Team.BLUE]
                slots.append(decode_packet(blue[0]).slots[number - 1])
                robot = core.world.robot(Team.BLUE, number - 1)
                headings.append(None if robot is None else robot.heading_rad)
            late = server.stats.late
        finally:
            process.terminate()
            _, stderr = process.communicate(timeout=10)
    return slots, headings, late, process.returncode, stderr


def test_a_client_answers_every_see_and_the_radio_carries_its_command():
    slots, headings, late, code, stderr = play(str(TEAMS / "fixed"), 40)
    assert late == 0, stderr          # one com for every see: the lockstep never waited in vain
    assert code == 0, stderr          # SIGTERM is a clean stop
    # frames before the force start: the game layer is in Halt, the robot stands still
    assert slots[1].command.speed_mps == 0.0 and slots[1].command.omega_radps == 0.0
    moving = [(slot.command, heading) for slot, heading in zip(slots[8:], headings[8:])]
    for command, heading in moving:
        assert abs(command.speed_mps - 1.0) <= 0.016          # 16 mm/s per radio step
        assert abs(command.omega_radps - 2.0) <= 0.1
        assert command.kick_mode == 1 and command.kick_power == 9
        assert command.dribble_mode == 2
        # the role asked for +x of the field (we defend -x: no turn of the frame), so the
        # direction relative to the robot's front is -heading
        expected = math.remainder(-heading, math.tau)
        assert abs(math.remainder(command.direction_rad - expected, math.tau)) < 0.05


def test_defending_the_positive_end_turns_the_frame_around():
    # the same +x of our frame is -x of the real field: direction = pi - heading
    slots, headings, late, code, stderr = play(str(TEAMS / "fixed"), 30, "--defend",
                                               "positive")
    assert late == 0, stderr
    for slot, heading in zip(slots[8:], headings[8:]):
        expected = math.remainder(math.pi - heading, math.tau)
        assert abs(math.remainder(slot.command.direction_rad - expected, math.tau)) < 0.05


def test_a_crashing_role_leaves_the_robot_stopped_and_the_client_alive():
    slots, _, late, code, stderr = play(str(TEAMS / "flaky"), 40)
    assert late == 0, stderr
    assert code == 0, stderr
    speeds = [slot.command.speed_mps for slot in slots[8:]]
    assert any(abs(s - 1.0) <= 0.016 for s in speeds)         # the good frames got through
    assert sum(1 for s in speeds if s == 0.0) >= len(speeds) // 2   # crashes and garbage: stop
    assert "ZeroDivisionError" in stderr and "stands still" in stderr
    assert "not a Command" in stderr


@pytest.mark.parametrize("protocol", ["1", "2"])
def test_both_protocol_versions_play(protocol):
    slots, _, late, code, stderr = play(str(TEAMS / "fixed"), 20, "--protocol", protocol)
    assert late == 0 and code == 0, stderr
    assert abs(slots[-1].command.speed_mps - 1.0) <= 0.016


def test_a_client_stops_by_itself_when_the_server_goes_away():
    core = ServerCore(ServerConfig(), start_time=0.0)
    with LockstepServer(core) as server:
        process = start_client(str(TEAMS / "fixed"), 2, server.port, "--timeout", "0.5")
        assert server.wait_for_clients(1, timeout_s=20.0)
        server.step()
    # the server is closed: nothing more comes; the client gives up after its timeout
    _, stderr = process.communicate(timeout=20)
    assert process.returncode == 1
    assert "sent nothing for 0.5 s" in stderr


def test_a_malformed_datagram_is_counted_and_ignored():
    from framework.client.connection import ClientConnection
    from framework.client.engine import RobotBrain
    from framework.client.team import resolve_team
    brain = RobotBrain(resolve_team(TEAMS / "fixed"), Team.BLUE, 2)
    connection = ClientConnection(brain, ("127.0.0.1", 9))
    try:
        for garbage in (b"(see", b"\xff\xfe", b"(hello 1)", b"(see 1 (RS 1) ((b) 1))"):
            connection.handle(garbage)
        assert connection.counters["malformed"] == 4
        assert brain.stats["frames"] == 0
    finally:
        connection.close()
