"""A client that falls silent: its robot is commanded STOP within 100 ms, its session is kept
for the full timeout (issue 16, finding 3).

The end-to-end test runs the whole real-time stack on loopback: the simulator (vision out, radio
in), the real-time server and one client process, which is killed with SIGKILL while its robot
drives at 1 m/s. It measures, on the wall clock, the time from the kill to the first radio
packet that commands the robot STOP and to the simulated robot at rest.
"""

from __future__ import annotations

import asyncio
import math
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from framework.protocol import messages as msg
from framework.protocol.referee import LegacyRefereePacket
from framework.radio.packet import decode_packet
from framework.radio.transport import UdpSink
from framework.server.core import ServerConfig, ServerCore
from framework.server.endpoints import parse_udp_url
from framework.server.realtime import RealtimeServer
from framework.world.state import Team
from framework.world.timing import FRAME_PERIOD_S
from tests.paths import REPOSITORY

A = ("127.0.0.1", 40001)
FIXED_TEAM = Path(__file__).parents[1] / "client" / "teams" / "fixed"


def _slot(packets, number: int):
    blue = [data for team, data in packets if team is Team.BLUE]
    return decode_packet(blue[(number - 1) // 5]).command_for(number)


def test_a_silent_clients_robot_gets_stop_within_six_frames_and_keeps_its_session():
    core = ServerCore(ServerConfig(client_timeout_s=1.0), start_time=0.0)
    core.on_datagram(A, msg.Init(1, 3, Team.BLUE, "pc").encode(), 0.0)
    core.on_datagram(A, b"(com (1500 0 0 1 9 2))", 0.0)   # 1.5 m/s, kicker armed: then silence
    moving = []
    for cycle in range(1, 60):   # the 60 Hz radio cycles after the last com
        now = cycle * FRAME_PERIOD_S
        core.on_frame(now)
        command = _slot(core.radio_packets(now), 3)
        moving.append(command.speed_mps > 0 or command.kick_mode != 0)
    first_stop = moving.index(False) + 1
    assert first_stop <= 6                      # 6 frames = 100 ms after the last datagram
    assert not any(moving[first_stop - 1:])     # and it stays stopped
    assert core.sessions.owner(Team.BLUE, 3) is not None   # the session is kept ...
    assert core.counters["client.silent-stops"] == 1
    # ... so the client resumes as soon as it speaks again
    core.on_datagram(A, b"(com (1000 0 0))", 0.99)
    assert abs(_slot(core.radio_packets(0.99), 3).speed_mps - 1.0) < 0.02
    assert _slot(core.radio_packets(1.2), 3).speed_mps == 0.0   # silent again: STOP again
    assert core.counters["client.silent-stops"] == 2            # each silence counted once
    core.on_frame(2.0)                          # a second of silence ends the session
    assert core.sessions.owner(Team.BLUE, 3) is None


def test_a_new_session_has_a_grace_period_for_its_first_com():
    core = ServerCore(ServerConfig(client_timeout_s=1.0, first_com_grace_s=3.0), start_time=0.0)
    core.on_datagram(A, msg.Init(1, 2, Team.BLUE, "slow-start").encode(), 0.0)
    core.on_frame(2.5)            # 2.5 s without its first com: a slow start, not a dead client
    assert core.sessions.owner(Team.BLUE, 2) is not None
    assert _slot(core.radio_packets(2.5), 2).speed_mps == 0.0   # its robot waits meanwhile
    core.on_frame(3.1)
    assert core.sessions.owner(Team.BLUE, 2) is None
    # once it has answered, the ordinary timeout applies
    core.on_datagram(A, msg.Init(1, 2, Team.BLUE, "slow-start").encode(), 6.0)
    core.on_datagram(A, b"(com (100 0 0))", 6.0)
    core.on_frame(7.1)
    assert core.sessions.owner(Team.BLUE, 2) is None


class _RecordingSink(UdpSink):
    """The radio to the simulator, noting when each packet left (wall clock)."""

    def __init__(self, host: str, port: int) -> None:
        super().__init__(host, port)
        self.log: list[tuple[float, bytes]] = []

    def send(self, packet: bytes) -> None:
        self.log.append((time.monotonic(), bytes(packet)))
        super().send(packet)


def measure_kill_to_stop(number: int = 3, config: ServerConfig | None = None) -> dict:
    """Kill a client whose robot drives at 1 m/s; return the figures (seconds after the kill)."""
    from sim.realtime import RealtimeSimulator
    from sim.simulator import SimConfig, Simulator

    # The numpy reference of the control law: the same law as the C firmware, without its build.
    sim = Simulator(SimConfig(referee=None, controller="numpy"), seed=3)
    core = ServerCore(config or ServerConfig(), start_time=time.monotonic())
    refbox = parse_udp_url("udp://127.0.0.1:0")
    server = RealtimeServer(core, ("127.0.0.1", 0), vision=parse_udp_url("udp://127.0.0.1:0"),
                            referees=[(refbox, True)])
    assert server.vision_sock is not None
    vision_port = server.vision_sock.getsockname()[1]
    referee_port = server.referee_socks[0][0].getsockname()[1]
    runner = RealtimeSimulator(sim, parse_udp_url(f"udp://127.0.0.1:{vision_port}"),
                               parse_udp_url("udp://127.0.0.1:0"))
    sink = _RecordingSink("127.0.0.1", runner.radio_port)
    server.radio[Team.BLUE] = sink
    truth: list[tuple[float, float, float]] = []   # (wall time, speed m/s, |omega| rad/s)

    def on_frame(out) -> None:
        robot = sim.world().robot(Team.BLUE, number - 1)
        if robot is not None:
            truth.append((time.monotonic(), math.hypot(robot.vx_mps, robot.vy_mps),
                          abs(robot.omega_radps)))

    runner.on_frame = on_frame
    client = subprocess.Popen(
        [sys.executable, "-m", "framework.client", "--team", str(FIXED_TEAM), "--color", "blue",
         "--number", str(number), "--server", f"127.0.0.1:{server.client_port}", "--defend",
         "negative", "--protocol", "1"],
        cwd=REPOSITORY, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    figures: dict = {}

    async def scenario() -> None:
        tasks = [asyncio.create_task(server.run()), asyncio.create_task(runner.run())]
        kick_off = asyncio.get_running_loop().time()
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as refbox_out:
            deadline = kick_off + 60.0
            counter = 0
            while asyncio.get_running_loop().time() < deadline:   # connected, playing, moving
                counter += 1   # a new force start each time: one reaches the client
                refbox_out.sendto(LegacyRefereePacket("s", counter, 0, 0, 600).encode(),
                                  ("127.0.0.1", referee_port))
                await asyncio.sleep(0.1)
                if truth and truth[-1][1] > 0.8 and core.sessions.owner(Team.BLUE, number):
                    break
            else:
                raise AssertionError("the client's robot never reached 0.8 m/s")
        await asyncio.sleep(0.3)           # steady driving
        figures["speed_before"] = truth[-1][1]
        killed = time.monotonic()
        client.send_signal(signal.SIGKILL)
        figures["killed"] = killed
        figures["sessions_after"] = []
        while time.monotonic() < killed + 1.5:
            await asyncio.sleep(0.01)
            figures["sessions_after"].append(
                (time.monotonic() - killed, core.sessions.owner(Team.BLUE, number) is not None))
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)

    error: list[BaseException] = []

    def thread_main() -> None:
        try:
            asyncio.run(scenario())
        except BaseException as exc:  # reported in the test's thread
            error.append(exc)

    thread = threading.Thread(target=thread_main)
    try:
        thread.start()
        thread.join(timeout=120)
    finally:
        if client.poll() is None:
            client.kill()
        client.wait(timeout=10)
        server.close()
        runner.close()
    if error:
        raise error[0]
    killed = figures["killed"]
    stops = [t - killed for t, data in sink.log if t > killed
             and decode_packet(data).command_for(number).speed_mps == 0.0]
    moving_after = [t - killed for t, data in sink.log if t > killed
                    and decode_packet(data).command_for(number).speed_mps > 0.0]
    figures["first_stop_s"] = stops[0] if stops else None
    figures["last_motion_packet_s"] = moving_after[-1] if moving_after else None
    at_rest = [t - killed for t, speed, omega in truth
               if t > killed and speed < 0.02 and omega < 0.1]
    figures["at_rest_s"] = at_rest[0] if at_rest else None
    kept = [after for after, present in figures["sessions_after"] if present]
    figures["session_kept_s"] = kept[-1] if kept else 0.0
    return figures


def test_a_killed_clients_robot_is_stopped_within_100_ms_in_the_simulator():
    figures = measure_kill_to_stop()
    print(f"kill -> first STOP packet {figures['first_stop_s']:.3f} s, robot at rest "
          f"{figures['at_rest_s']:.3f} s, session kept {figures['session_kept_s']:.2f} s")
    assert figures["speed_before"] > 0.8
    # 100 ms after the last com at most; the bound allows a late 60 Hz cycle on a busy machine.
    # (Before this was fixed the STOP came with the session's end, 1.0 s after the kill.)
    assert figures["first_stop_s"] is not None and figures["first_stop_s"] <= 0.1 + 0.05
    assert figures["last_motion_packet_s"] is None or figures["last_motion_packet_s"] < 0.1 + 0.05
    assert figures["at_rest_s"] is not None and figures["at_rest_s"] < 0.6
    assert figures["session_kept_s"] >= 0.9    # kept for the timeout, for a late client


def test_the_gui_shows_stop_for_a_silent_clients_robot():
    from framework.gui.snapshot import server_frame_json

    core = ServerCore(ServerConfig(), start_time=0.0)
    core.on_datagram(A, msg.Init(1, 4, Team.BLUE, "pc").encode(), 0.0)
    core.on_datagram(A, b"(com (1500 0 0))", 0.0)

    def shown_speed(now: float) -> float:
        rows = server_frame_json(core, now)["commands"]
        return next(r for r in rows if r["team"] == "blue" and r["number"] == 4)["protocol"][0]

    assert shown_speed(0.05) == 1500.0
    assert shown_speed(0.1) == 0.0      # what the radio sends: STOP, the client is silent
