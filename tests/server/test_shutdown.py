"""``kickoff server`` ends alike on SIGTERM and SIGINT: its counters logged, and its last radio
packets command every robot STOP with the kicker disarmed (issue 16, finding 7).

The server runs as a real process with its blue radio on a pseudo-terminal (pyserial does the
work, as with a modem); a client on loopback keeps its robot driving with the kicker armed until
the signal.
"""

from __future__ import annotations

import os
import re
import select
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

from framework.protocol import messages as msg
from framework.radio.framer import PacketFramer
from framework.world.state import Team
from tests.paths import REPOSITORY


def _start_server(radio_device: str) -> tuple[subprocess.Popen, int]:
    process = subprocess.Popen(
        [sys.executable, "-m", "framework.cli", "server", "--vision", "none", "--referee",
         "none", "--bind", "127.0.0.1", "--port", "0", "--radio-blue", f"serial:{radio_device}"],
        cwd=REPOSITORY, stderr=subprocess.PIPE, text=True)
    assert process.stderr is not None
    deadline = time.monotonic() + 60
    lines = []
    while time.monotonic() < deadline:
        line = process.stderr.readline()
        lines.append(line)
        found = re.search(r"serving clients on udp://127\.0\.0\.1:(\d+)", line)
        if found:
            return process, int(found.group(1))
        if not line and process.poll() is not None:
            break
    process.kill()
    raise AssertionError("the server did not start:\n" + "".join(lines))


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_ends_the_server_with_its_counters_and_stop_packets(signum):
    master, slave = os.openpty()
    device = os.ttyname(slave)
    os.set_blocking(master, False)
    received = bytearray()
    reading = threading.Event()
    reading.set()

    def read_modem() -> None:   # the modem: reads everything the server writes
        while reading.is_set():
            ready, _, _ = select.select([master], [], [], 0.02)
            if ready:
                try:
                    received.extend(os.read(master, 4096))
                except OSError:
                    return

    reader = threading.Thread(target=read_modem, daemon=True)
    reader.start()
    process, port = _start_server(device)
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        client.sendto(msg.Init(1, 2, Team.BLUE, "driver").encode(), ("127.0.0.1", port))
        # Drive at 1.5 m/s with the kicker armed (KM 1, KP 9) until the signal.
        deadline = time.monotonic() + 30
        framer = PacketFramer()
        moving = 0
        seen = 0
        while moving < 10 and time.monotonic() < deadline:
            client.sendto(b"(com (1500 0 0 1 9 0))", ("127.0.0.1", port))
            time.sleep(0.01)
            packets = framer.feed(bytes(received[seen:]))
            seen = len(received)
            moving += sum(1 for p in packets if p.command_for(2).speed_mps > 1.4)
        assert moving >= 10, "the client's command never reached the radio"
        process.send_signal(signum)
        _, stderr = process.communicate(timeout=30)
    finally:
        client.close()
        if process.poll() is None:
            process.kill()
            process.wait()
        time.sleep(0.1)
        reading.clear()
        reader.join(timeout=5)
        os.close(master)
        os.close(slave)
    assert process.returncode == 0, stderr
    name = signal.Signals(signum).name
    assert re.search(rf"stopped after \d+ cycles \(\d+ missed; {name}\); counters: \{{.*"
                     rf"'client\.com': \d+", stderr), stderr
    sent = int(re.search(r"'radio\.blue\.sent': (\d+)", stderr).group(1))
    packets = PacketFramer().feed(bytes(received))
    assert sent == len(packets)             # what the log says went out, the modem received
    last = packets[-3:]
    assert len(last) == 3
    for packet in last:                     # the robots' last word: STOP, kicker disarmed
        assert packet.team is Team.BLUE
        for number in range(1, 6):
            command = packet.command_for(number)
            assert command.speed_mps == 0.0 and command.omega_radps == 0.0
            assert command.kick_mode == 0 and command.dribble_mode == 0
    assert any(p.command_for(2).kick_mode == 1 for p in packets[:-3])
