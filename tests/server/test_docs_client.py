"""A version-1 client written only from docs/protocol.md, against the real-time server.

It uses nothing of Kickoff's client code: a raw UDP socket, the strings of the protocol page, and
a regular expression to read `see`. The radio bytes are read from a UDP sink and decoded with the
packet layout of docs/radio.md, written out here by hand.
"""

import asyncio
import math
import re
import socket
import threading
import time

import pytest

from framework.radio.transport import UdpRadioReceiver, UdpSink
from framework.server.core import ServerConfig, ServerCore
from framework.server.endpoints import parse_udp_url
from framework.server.realtime import RealtimeServer
from framework.server.synthetic import SyntheticScene
from framework.world.state import Team

SEE = re.compile(rb"\(see ([-+\d.e]+) \(RS 1\)(.*)\)$")


class ServerThread:
    """The real-time server and a synthetic vision sender, in a background thread."""

    def __init__(self, duration_s: float, client_timeout_s: float = 1.0):
        self.radio = UdpRadioReceiver("127.0.0.1", 0)
        core = ServerCore(ServerConfig(client_timeout_s=client_timeout_s),
                          start_time=time.monotonic())
        self.server = RealtimeServer(core, ("127.0.0.1", 0),
                                     vision=parse_udp_url("udp://127.0.0.1:0"),
                                     radio={Team.BLUE: UdpSink(*self.radio.address)})
        self.core = core
        self.address = ("127.0.0.1", self.server.client_port)
        self.vision_port = self.server.vision_sock.getsockname()[1]
        self.duration_s = duration_s
        self.thread = threading.Thread(target=lambda: asyncio.run(self._main()), daemon=True)

    async def _main(self):
        scene = SyntheticScene(seed=1)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

        async def vision():
            start = time.monotonic()
            frame = 0
            while time.monotonic() - start < self.duration_s:
                frame += 1
                for packet in scene.packets(time.monotonic()):
                    sock.sendto(packet, ("127.0.0.1", self.vision_port))
                await asyncio.sleep(max(0.0, start + frame / 60 - time.monotonic()))

        await asyncio.gather(self.server.run(self.duration_s), vision())
        sock.close()

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.thread.join(timeout=self.duration_s + 5)
        self.server.close()
        self.radio.close()


def decode_radio_slot_by_hand(packet: bytes, number: int):
    """docs/radio.md: 2-byte header, then 6-byte slots [ecc, ecc, speed, dir, omega, switches]."""
    slot = packet[2 + 6 * (number - 1): 2 + 6 * number]
    speed_mmps = slot[2] * 16
    direction_deg = slot[3] * 360 / 256
    omega_radps = (slot[4] - 256 if slot[4] > 127 else slot[4]) * 0.1
    switches = slot[5]
    return speed_mmps, direction_deg, omega_radps, switches >> 6, (switches >> 2) & 15, \
        switches & 3


def test_a_client_written_from_the_docs_is_served_at_60_hz():
    with ServerThread(duration_s=3.0) as server:
        client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        client.bind(("127.0.0.1", 0))
        client.settimeout(1.0)
        client.sendto(b"(init (version 1) (number 3) (blue) (global2) (Myname docs-client))",
                      server.address)
        reply, _ = client.recvfrom(4096)
        assert reply == b"(init 1 3 global2)"

        see_times = []
        packets = []
        robots_seen = set()
        started = time.monotonic()
        while time.monotonic() - started < 1.5:
            data, _ = client.recvfrom(65535)
            match = SEE.match(data)
            assert match, data
            see_times.append(time.monotonic())
            robots_seen.update(re.findall(rb"\(p ([by]) (\d)\)", match.group(2)))
            client.sendto(b"(com (1000 90 0 1 15 2))", server.address)
            packets.extend(server.radio.receive_datagrams())
        client.sendto(b"(bye)", server.address)
        client.close()

    # 60 Hz: about 90 see messages in 1.5 s (a loaded machine delays some and bunches others)
    assert 75 <= len(see_times) <= 105, len(see_times)
    gaps = sorted(b - a for a, b in zip(see_times, see_times[1:]))
    assert 0.015 <= gaps[len(gaps) // 2] <= 0.0185
    assert (b"b", b"3") in robots_seen and (b"y", b"5") in robots_seen

    commanded = [decode_radio_slot_by_hand(p, 3) for p in packets if p[2 + 12 + 2] != 0]
    assert commanded, "no radio packet carried the command"
    speed, direction, omega, km, kp, dm = commanded[-1]
    assert speed == 1008 and direction == pytest.approx(90.0) and omega == 0.0
    assert (km, kp, dm) == (1, 15, 2)
    # robots without a client are told to stop
    assert all(p[2 + 2: 2 + 6] == b"\x00\x00\x00\x00" for p in packets)


def test_a_silent_client_is_reported_lost_in_real_time():
    with ServerThread(duration_s=1.5, client_timeout_s=0.3) as server:
        client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        client.bind(("127.0.0.1", 0))
        client.settimeout(1.0)
        client.sendto(b"(init (version 1) (number 1) (yellow) (global2) (Myname quiet))",
                      server.address)
        assert client.recvfrom(4096)[0] == b"(init 1 1 global2)"
        # one com, then silence (a session without a first com has a grace period)
        client.sendto(b"(com (0 0 0))", server.address)
        time.sleep(0.8)
        kinds = [(e.kind, e.name) for e in server.core.sessions.events]
        client.close()
    assert kinds == [("connected", "quiet"), ("lost", "quiet")]
    lost = server.core.sessions.events[-1]
    assert 0.3 <= lost.time_s <= 0.5
    assert math.isfinite(lost.time_s)
