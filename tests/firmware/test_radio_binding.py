"""The firmware's radio task (C) against the Python codec framework.radio, packet by packet.

The C decoder is also checked on every record of framework/radio/radio_vectors.txt by the C unit
test (``make -C firmware test``); here random packets with random bit errors go through both.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware.binding import FirmwareFleet
from framework.protocol.errors import RadioDecodeError
from framework.radio import decode_packet, encode_packet, quantize
from framework.world.robot import robot_by_name
from framework.world.state import RobotCommand, Team
from sim.control import ControlLaw

PARAMS = robot_by_name()


def _fleet():
    teams = [Team.BLUE] * 5 + [Team.YELLOW] * 5
    numbers = [1, 2, 3, 4, 5] * 2
    return FirmwareFleet(PARAMS, 10, teams=teams, numbers=numbers), teams, numbers


def _random_command(rng):
    return RobotCommand(speed_mps=float(rng.uniform(0.0, 4.0)),
                        direction_rad=float(rng.uniform(-math.pi, math.pi)),
                        omega_radps=float(rng.uniform(-10.0, 10.0)),
                        kick_mode=int(rng.integers(0, 2)), kick_power=int(rng.integers(0, 16)),
                        dribble_mode=int(rng.integers(0, 4)))


def test_worked_example_of_docs_radio_md():
    """Yellow, sequence 3, robot 1: 1.008 m/s to the left, -1.0 rad/s (section 8)."""
    fleet, _, _ = _fleet()
    packet = bytes.fromhex("D5BBE2D53F40F66A") + bytes(24)
    assert fleet.receive_packet(5, packet, 0.0)  # index 5 = yellow robot 1
    np.testing.assert_allclose(fleet.commands[5], [0.0, 1.008, -1.0], atol=1e-6)
    assert not fleet.receive_packet(0, packet, 0.0)  # blue robot 1
    assert fleet.receive_result() == "other team"
    assert fleet.receive_packet(6, packet, 0.0)  # yellow robot 2: STOP is a valid command
    assert fleet.commands[6].tolist() == [0.0, 0.0, 0.0]


def test_commands_are_what_the_codec_quantised():
    rng = np.random.default_rng(21)
    fleet, teams, numbers = _fleet()
    reference = ControlLaw(PARAMS, 10)
    for cycle in range(20):
        for team in (Team.BLUE, Team.YELLOW):
            commands = [_random_command(rng) for _ in range(5)]
            packet = encode_packet(team, cycle, commands)
            now = cycle / 60.0
            for k in range(10):
                taken = fleet.receive_packet(k, packet, now)
                assert taken == (teams[k] is team)
                if taken:
                    reference.set_robot_command(k, quantize(commands[numbers[k] - 1]), now)
        np.testing.assert_allclose(fleet.commands, reference.state.command, atol=2e-5)


def test_bit_errors_are_judged_like_the_python_decoder():
    """Random packets through a noisy channel: the C robot takes a command exactly when the
    Python decoder finds a usable slot for it, and then the same command."""
    rng = np.random.default_rng(22)
    fleet, teams, numbers = _fleet()
    outcomes = set()
    for cycle in range(400):
        team = Team.YELLOW if rng.random() < 0.5 else Team.BLUE
        packet = bytearray(encode_packet(team, cycle, [_random_command(rng) for _ in range(5)]))
        flips = rng.random(len(packet) * 8) < 0.01
        for bit in np.flatnonzero(flips):
            packet[bit // 8] ^= 1 << (bit % 8)
        try:
            decoded = decode_packet(bytes(packet))
        except RadioDecodeError:
            decoded = None
        for k in range(10):
            before = fleet.commands[k].copy()
            taken = fleet.receive_packet(k, bytes(packet), cycle / 60.0)
            outcomes.add(fleet.receive_result())
            if decoded is None or decoded.team is not teams[k]:
                assert not taken
                np.testing.assert_array_equal(fleet.commands[k], before)
                continue
            command = decoded.command_for(numbers[k])
            assert taken == (command is not None)
            if command is not None:
                single = ControlLaw(PARAMS, 1)
                single.set_robot_command(0, command, 0.0)
                np.testing.assert_allclose(fleet.commands[k], single.state.command[0],
                                           atol=2e-5)
    # The channel produced every kind of outcome.
    assert {"accepted", "other team", "slot rejected"} <= outcomes
    assert outcomes & {"bad header", "bad sync byte"}


@pytest.mark.parametrize("data, why", [
    (b"\xd5\x0f" + bytes(29), "bad length"),
    (b"\xd4\x0f" + bytes(30), "bad sync byte"),
    (b"\xd5\x1f" + bytes(30), "bad header"),
])
def test_bad_packets_are_refused(data, why):
    fleet, _, _ = _fleet()
    assert not fleet.receive_packet(0, data, 0.0)
    assert fleet.receive_result() == why
    assert fleet.failsafe.all()


def test_robot_six_listens_to_page_one():
    fleet = FirmwareFleet(PARAMS, 2, teams=[Team.BLUE, Team.BLUE], numbers=[6, 1])
    page1 = encode_packet(Team.BLUE, 0, [RobotCommand(speed_mps=1.0)], page=1)
    assert fleet.receive_packet(0, page1, 0.0)
    assert not fleet.receive_packet(1, page1, 0.0)
    assert fleet.receive_result() == "other page"
    assert fleet.commands[0, 0] == pytest.approx(1.008, abs=1e-6)


def test_packet_commands_start_the_failsafe_clock():
    """A command received at t = 1/60 s keeps the robot going until 100 ms later."""
    fleet, _, _ = _fleet()
    packet = encode_packet(Team.BLUE, 1, [RobotCommand(speed_mps=1.0)])
    assert fleet.receive_packet(0, packet, 1.0 / 60.0)
    zeros_w, zeros_g = np.zeros((10, 4)), np.zeros(10)
    fleet.step(zeros_w, zeros_g, 0.116)  # 0.1167 + ... not yet 100 ms: tick 58 < 9 + 50
    assert not fleet.failsafe[0]
    fleet.step(zeros_w, zeros_g, 0.118)  # tick 59 = ceil(8.33) + 50
    assert fleet.failsafe[0]


def test_one_packet_for_a_whole_team_equals_robot_by_robot():
    """receive_packets (the simulator's per-team call) takes exactly what receive_packet takes."""
    rng = np.random.default_rng(8)
    one_by_one, teams, _ = _fleet()
    together, _, _ = _fleet()
    for cycle in range(10):
        packet = encode_packet(Team.YELLOW, cycle, [_random_command(rng) for _ in range(5)])
        taken = sum(one_by_one.receive_packet(k, packet, cycle / 60.0) for k in range(10))
        assert together.receive_packets(range(10), packet, cycle / 60.0) == taken == 5
        np.testing.assert_array_equal(together.commands, one_by_one.commands)
    assert together.receive_result() == one_by_one.receive_result() == "accepted"
    with pytest.raises(IndexError, match="robot index must be in 0..9"):
        together.receive_packets([3, 10], packet, 0.0)
