"""The real-time server under floods (issue 16, findings 5 and 6): see is paced by the 60 Hz
clock, reading has a budget per cycle and a rate limit per address, and a client with a session
has a socket of its own that a flood on the port cannot fill."""

import asyncio
import socket
import subprocess
import sys
import threading
import time

from framework.protocol import messages as msg
from framework.radio.packet import decode_packet
from framework.radio.transport import UdpRadioReceiver, UdpSink
from framework.server.core import ServerConfig, ServerCore
from framework.server.endpoints import parse_udp_url
from framework.server.realtime import ReadLimits, RealtimeServer
from framework.server.synthetic import SyntheticScene
from framework.world.state import Team

FLOODER = r"""
import os, socket, sys, time
port, seconds = int(sys.argv[1]), float(sys.argv[2])
socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(20)]
junk = [b"(com (1 2", os.urandom(40), b"(init (version 1) (number 1) (blue) (global2) (Myname f))",
        b"(com (3000 0 0 1 15 3))"]
end = time.monotonic() + seconds
n = 0
while time.monotonic() < end:
    for s in socks:
        for data in junk:
            try:
                s.sendto(data, ("127.0.0.1", port))
            except OSError:
                pass
            n += 1
print(n)
"""


class Served:
    """A real-time server with two-camera vision at ``vision_rate`` frames a second, in a
    thread; ``client`` runs in a thread too and gets the server's address."""

    def __init__(self, seconds, vision_rate=60, limits=None):
        self.radio = UdpRadioReceiver("127.0.0.1", 0)
        self.core = ServerCore(ServerConfig(), start_time=time.monotonic())
        self.server = RealtimeServer(self.core, ("127.0.0.1", 0),
                                     vision=parse_udp_url("udp://127.0.0.1:0"),
                                     radio={Team.BLUE: UdpSink(*self.radio.address)},
                                     limits=limits)
        self.address = ("127.0.0.1", self.server.client_port)
        self.seconds = seconds
        self.vision_rate = vision_rate

    async def _main(self):
        scene = SyntheticScene(seed=1)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        vision = ("127.0.0.1", self.server.vision_sock.getsockname()[1])

        async def send_vision():
            start = time.monotonic()
            frame = 0
            while time.monotonic() - start < self.seconds:
                frame += 1
                for packet in scene.packets(time.monotonic()):
                    sock.sendto(packet, vision)
                await asyncio.sleep(max(0.0, start + frame / self.vision_rate - time.monotonic()))

        self.stats, _ = await asyncio.gather(self.server.run(self.seconds), send_vision())
        sock.close()

    def run(self, client):
        thread = threading.Thread(target=lambda: asyncio.run(self._main()), daemon=True)
        thread.start()
        result = client(self)
        thread.join(self.seconds + 10)
        self.server.close()
        return result


def _playing_client(served, seconds, speed=1000, bye=True):
    """Blue 1: answers every see with a com at ``speed`` mm/s for ``seconds``, then says bye
    (if ``bye``); returns the see arrival times."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.5)
    sock.sendto(msg.Init(1, 1, Team.BLUE, "legit").encode(), served.address)
    times = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            data, _ = sock.recvfrom(65535)
        except TimeoutError:
            continue
        if data.startswith(b"(see"):
            times.append(time.monotonic())
            sock.sendto(f"(com ({speed} 0 0))".encode(), served.address)
    if bye:
        sock.sendto(b"(bye)", served.address)
    sock.close()
    return times


def test_see_keeps_to_60_hz_when_vision_arrives_six_times_as_fast():
    served = Served(2.5, vision_rate=360)
    times = served.run(lambda s: _playing_client(s, 2.0))
    middle = [t for t in times if times[0] + 0.5 <= t <= times[0] + 1.5]
    # one see per 60 Hz cycle: 60 in a second; a loaded machine may lose some, never add
    # (before, each complete pair of camera frames sent one: 360 a second here)
    assert 20 <= len(middle) <= 62, len(middle)
    assert served.core.counters["vision.packets"] > 1200  # the vision did arrive 6x as fast


def test_an_address_over_the_rate_limit_is_dropped_unread_and_counted():
    def burst(served):
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        for _ in range(1000):
            sock.sendto(b"(com (1 2", served.address)
        time.sleep(0.5)
        sock.close()

    served = Served(1.0)
    served.run(burst)
    counters = served.core.counters
    limits = ReadLimits()
    # the burst allowance and 0.5 s of the rate get through, the rest is refused unread
    assert counters["client.rejected.rate-limit"] >= 1000 - limits.client_burst \
        - limits.client_rate_hz * 1.0
    assert counters["client.rejected.malformed"] <= limits.client_burst + limits.client_rate_hz
    assert counters["client.rejected.malformed"] + counters["client.rejected.rate-limit"] == 1000


def test_a_flood_on_the_port_cannot_crowd_out_a_client_that_has_a_robot():
    # The shared socket may be read for only one datagram a cycle (60 a second), so a flood of
    # tens of thousands a second keeps its kernel queue full and drops nearly all that arrives
    # there. The client with a session is read from its own socket.
    limits = ReadLimits(client_s=0.0)
    served = Served(4.0, limits=limits)

    def play(served):
        result = {}
        thread = threading.Thread(target=lambda: result.update(
            times=_playing_client(served, 3.5, bye=False)))
        thread.start()
        time.sleep(0.5)
        flood = subprocess.run([sys.executable, "-c", FLOODER, str(served.server.client_port),
                                "2.5"], capture_output=True, text=True, timeout=30)
        thread.join()
        result["flooded"] = int(flood.stdout)
        return result

    result = served.run(play)
    core = served.core
    assert result["flooded"] > 20_000
    assert core.counters["socket.budget-used"] > 100  # the shared socket was kept to its budget
    lost = [e for e in core.sessions.events if e.kind == "lost"]
    assert not lost
    # the client kept its robot to the end: the flood's inits were all refused
    assert [e.kind for e in core.sessions.events if e.name == "legit"] == ["connected"]
    assert core.sessions.owner(Team.BLUE, 1).name == "legit"
    assert core.counters["client.rejected.robot-taken"] > 10  # some of it was read, refused
    # every radio packet the server sent carried the client's command or STOP, never the
    # flood's 3000 mm/s with the kicker armed
    packets = served.radio.receive_datagrams()
    speeds = {round(decode_packet(p).command_for(1).speed_mps * 1000) for p in packets}
    assert speeds <= {0, 1008} and 1008 in speeds  # 16 mm/s steps: 1000 -> 1008
    # and its see kept coming: about 60 a second through the flood
    times = result["times"]
    flooded = [t for t in times if times[0] + 1.0 <= t <= times[0] + 2.5]
    assert len(flooded) >= 30, len(flooded)  # 90 when the machine is idle


def test_say_beyond_its_own_rate_is_dropped_unread():
    # every say is relayed to each teammate: one address may send 30 a second (10 at once)
    def says(served):
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        for _ in range(50):
            sock.sendto(b"(say (role 1 0x000001))", served.address)
        time.sleep(0.3)
        sock.close()

    served = Served(0.8)
    served.run(says)
    counters = served.core.counters
    limits = ReadLimits()
    passed = 50 - counters["client.rejected.say-rate"]
    assert limits.say_burst <= passed <= limits.say_burst + limits.say_rate_hz * 0.8
    assert counters["client.rejected.no-session"] == passed  # what passed reached the core
