"""A client comes back (issue 16, finding 4): one paused longer than the server's timeout sends
``init`` again and gets its robot back, and ``kickoff team`` restarts a killed client.

Both run against the real-time server in a background thread on loopback (timer-driven ``see``:
no vision), with real client processes.
"""

from __future__ import annotations

import asyncio
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from framework.server.core import ServerConfig, ServerCore
from framework.server.realtime import RealtimeServer
from framework.world.state import Team
from tests.paths import REPOSITORY

FIXED_TEAM = Path(__file__).with_name("teams") / "fixed"


class Server:
    """The real-time server on 127.0.0.1, running until :meth:`stop`."""

    def __init__(self, **config) -> None:
        self.core = ServerCore(ServerConfig(client_timeout_s=1.0, **config),
                               start_time=time.monotonic())
        self.server = RealtimeServer(self.core, ("127.0.0.1", 0))
        self.port = self.server.client_port
        self.thread = threading.Thread(target=lambda: asyncio.run(self.server.run()),
                                       daemon=True)

    def __enter__(self) -> Server:
        self.thread.start()
        return self

    def stop(self) -> None:
        self.server.stop()
        self.thread.join(timeout=10)
        self.server.close()

    def __exit__(self, *exc) -> None:
        self.stop()

    def playing(self, number: int):
        """The session of blue ``number`` if its client has sent a ``com`` in it, else None."""
        session = self.core.sessions.owner(Team.BLUE, number)
        return session if session is not None and session.commands_received > 0 else None

    def wait_until(self, condition, timeout_s: float, what: str):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            value = condition()
            if value:
                return value
            time.sleep(0.02)
        events = "\n".join(e.describe() for e in self.core.sessions.events)
        raise AssertionError(f"{what} within {timeout_s} s; connection log:\n{events}")


def test_a_client_paused_longer_than_the_timeout_gets_its_robot_back():
    with Server() as server:
        client = subprocess.Popen(
            [sys.executable, "-m", "framework.client", "--team", str(FIXED_TEAM), "--color",
             "blue", "--number", "2", "--server", f"127.0.0.1:{server.port}", "--defend",
             "negative"], cwd=REPOSITORY, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
            text=True)
        try:
            first = server.wait_until(lambda: server.playing(2), 60, "the client never played")
            client.send_signal(signal.SIGSTOP)
            time.sleep(1.5)               # longer than the server's 1.0 s timeout
            assert server.core.sessions.owner(Team.BLUE, 2) is None   # dropped
            client.send_signal(signal.SIGCONT)
            resumed = time.monotonic()
            again = server.wait_until(lambda: server.playing(2), 10,
                                      "the paused client did not get its robot back")
            print(f"SIGCONT -> robot played again {time.monotonic() - resumed:.2f} s")
            assert again.session_id != first.session_id
            assert again.address == first.address      # the same program, init again
            time.sleep(0.5)
            assert server.playing(2) is again          # and it plays on
        finally:
            if client.poll() is None:
                client.send_signal(signal.SIGCONT)
                client.terminate()
            _, stderr = client.communicate(timeout=20)
    assert "sending init again" in stderr
    assert '"reinit": 1' in stderr or "'reinit': 1" in stderr


def _children(pid: int) -> dict[int, int]:
    """The client processes of ``kickoff team`` (pid ``pid``): robot number -> pid."""
    found = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        for child in (task / "children").read_text().split():
            argv = Path(f"/proc/{child}/cmdline").read_bytes().split(b"\0")
            if b"--number" in argv:
                found[int(argv[argv.index(b"--number") + 1])] = int(child)
    return found


def test_kickoff_team_restarts_a_killed_client_and_counts_it():
    with Server() as server:
        team = subprocess.Popen(
            [sys.executable, "-m", "framework.cli", "team", "--team", str(FIXED_TEAM),
             "--color", "blue", "--robots", "2", "--server", f"127.0.0.1:{server.port}",
             "--defend", "negative"], cwd=REPOSITORY, stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE, text=True)
        try:
            server.wait_until(lambda: server.playing(1) and server.playing(2), 90,
                              "the team never played")
            before = server.playing(2)
            victim = _children(team.pid)[2]
            os.kill(victim, signal.SIGKILL)
            killed = time.monotonic()
            # Its session ends after the server's 1 s timeout (the restarted client, on a new
            # port, is refused until then); then the new client takes robot 2.
            again = server.wait_until(
                lambda: (s := server.playing(2)) is not None and s.address != before.address
                and s, 60, "robot 2 was not played again")
            print(f"kill -> robot played by the restarted client {time.monotonic() - killed:.2f} s")
            assert server.playing(1) is not None        # the other robot was left alone
            assert _children(team.pid)[2] != victim
            assert again.session_id != before.session_id
            team.send_signal(signal.SIGTERM)
            _, stderr = team.communicate(timeout=30)
        finally:
            if team.poll() is None:
                team.kill()
                team.wait()
    assert team.returncode == 0, stderr
    assert "robot blue 2's client exited with code -9" in stderr
    assert "restarting it in 0.5 s (restart 1)" in stderr
    assert "1 restart(s); per robot: 1: exit 0, restarted 0, 2: exit 0, restarted 1" in stderr


def test_kickoff_team_hands_its_team_key_to_every_client(tmp_path):
    key = tmp_path / "blue.key"
    key.write_text("s3cret-blue-key\n", encoding="utf-8")
    with Server(team_keys={Team.BLUE: "s3cret-blue-key"}) as server:
        team = subprocess.Popen(
            [sys.executable, "-m", "framework.cli", "team", "--team", str(FIXED_TEAM),
             "--color", "blue", "--robots", "2", "--server", f"127.0.0.1:{server.port}",
             "--defend", "negative", "--team-key", str(key)], cwd=REPOSITORY,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            server.wait_until(lambda: server.playing(1) and server.playing(2), 90,
                              "the keyed team never played")
            team.send_signal(signal.SIGTERM)
            _, stderr = team.communicate(timeout=30)
        finally:
            if team.poll() is None:
                team.kill()
                team.wait()
    assert team.returncode == 0, stderr
    assert server.core.counters["client.rejected.bad-key"] == 0
