"""``kickoff demo`` (until the simulator lands): the real-time server serving real clients.

Everything runs on loopback in one process, but over real UDP sockets: a scripted two-camera
vision stream (:mod:`framework.server.synthetic`), a legacy referee box, four clients speaking the
protocol of docs/protocol.md (three in version 1, one in version 2), and one radio receiver per
team decoding the 32-byte packets the server sends. Along the way a client goes silent (the
server reports "communication lost"), one says bye and comes back, and a teammate's pass is
relayed. The summary at the end shows what every party sent and received.
"""

from __future__ import annotations

import asyncio
import math
import socket
import time
from dataclasses import dataclass, field

from framework.protocol import messages as msg
from framework.protocol.referee import LegacyRefereePacket
from framework.radio.packet import DecodedPacket
from framework.radio.transport import UdpRadioReceiver, UdpSink
from framework.server.core import ServerConfig, ServerCore
from framework.server.endpoints import parse_udp_url
from framework.server.realtime import RealtimeServer
from framework.server.synthetic import SyntheticScene
from framework.world.state import Team
from framework.world.timing import FRAME_PERIOD_S


@dataclass
class DemoClient:
    """A tiny client: answers every ``see`` by driving its robot towards the ball."""

    team: Team
    number: int
    version: int = 1
    silent_after_s: float | None = None
    stop_at_s: float = math.inf
    sock: socket.socket = field(init=False)
    sees: int = 0
    hears: list = field(default_factory=list)
    replies: list = field(default_factory=list)
    last_command: msg.Com | None = None

    def __post_init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)

    @property
    def name(self) -> str:
        return f"demo-{self.team.value}-{self.number}"

    def send(self, message: msg.Message, server: tuple[str, int]) -> None:
        self.sock.sendto(message.encode(), server)

    def connect(self, server: tuple[str, int]) -> None:
        self.send(msg.Init(self.version, self.number, self.team, self.name), server)

    def on_readable(self, server: tuple[str, int], elapsed: float) -> None:
        while True:
            try:
                data, _ = self.sock.recvfrom(65535)
            except BlockingIOError:
                return
            message = msg.decode_server(data)
            if isinstance(message, msg.See):
                self.sees += 1
                silent = self.silent_after_s is not None and elapsed >= self.silent_after_s
                if not silent and elapsed < self.stop_at_s:
                    self.last_command = self.decide(message)
                    self.send(self.last_command, server)
            elif isinstance(message, msg.Hear):
                self.hears.append(message)
            else:
                self.replies.append(message)

    def decide(self, see: msg.See) -> msg.Com:
        """Drive towards the ball at 1 m/s, turning slowly: the direction is in the robot frame."""
        me = next((r for r in see.robots if r.team is self.team and r.number == self.number),
                  None)
        if me is None or see.ball is None:
            return msg.Com(0.0, 0.0, 0.0)
        bearing = math.degrees(math.atan2(see.ball.y_mm - me.y_mm, see.ball.x_mm - me.x_mm))
        relative = math.remainder(bearing - me.dir_deg, 360.0)
        return msg.Com(1000.0, round(relative, 1), 30.0)


async def run_demo(duration_s: float = 6.0, out=print) -> dict:
    """Play the scripted demo for ``duration_s`` seconds; returns the summary figures."""
    config = ServerConfig(client_timeout_s=1.0)
    core = ServerCore(config, start_time=time.monotonic())
    receivers = {team: UdpRadioReceiver("127.0.0.1", 0) for team in Team}
    radio = {team: UdpSink(*receivers[team].address) for team in Team}
    server = RealtimeServer(core, ("127.0.0.1", 0), vision=parse_udp_url("udp://127.0.0.1:0"),
                            referees=[(parse_udp_url("udp://127.0.0.1:0"), True)], radio=radio)
    address = ("127.0.0.1", server.client_port)
    assert server.vision_sock is not None  # a vision URL was given
    vision_port = server.vision_sock.getsockname()[1]
    referee_port = server.referee_socks[0][0].getsockname()[1]
    out(f"server: clients on udp://127.0.0.1:{server.client_port}, vision on "
        f"udp://127.0.0.1:{vision_port}, legacy referee on udp://127.0.0.1:{referee_port}")

    clients = [DemoClient(Team.BLUE, 1), DemoClient(Team.BLUE, 2),
               DemoClient(Team.YELLOW, 1, silent_after_s=2.0), DemoClient(Team.YELLOW, 2, 2)]
    loop = asyncio.get_running_loop()
    start = time.monotonic()
    for client in clients:
        # They answer until the server stops: a client silent for 5 frames would have its robot
        # commanded STOP, and the table below would not show what its last com asked for.
        def readable(c: DemoClient = client) -> None:
            c.on_readable(address, time.monotonic() - start)

        loop.add_reader(client.sock, readable)
        client.connect(address)

    out_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    scene = SyntheticScene(config.field)
    script = [
        (0.5, lambda: out_sock.sendto(LegacyRefereePacket("S", 1, 0, 0, 600).encode(),
                                      ("127.0.0.1", referee_port))),
        (1.0, lambda: out_sock.sendto(LegacyRefereePacket(" ", 2, 0, 0, 599).encode(),
                                      ("127.0.0.1", referee_port))),
        (1.5, lambda: clients[0].send(msg.Say(msg.Pass(2, 3.0, (1000.0, -500.0),
                                                       (2500.0, 0.0), 1)), address)),
        (3.5, lambda: clients[1].send(msg.Bye(), address)),
        (4.0, lambda: clients[1].connect(address)),
    ]

    decoded: dict[Team, list[DecodedPacket]] = {team: [] for team in Team}

    def drain_radio() -> None:
        # Read often: a kernel socket buffer holds only a few hundred datagrams.
        for team in Team:
            decoded[team].extend(receivers[team].receive(limit=1000))

    async def vision() -> None:
        frame = 0
        while time.monotonic() - start < duration_s:
            frame += 1
            t = time.monotonic()
            for packet in scene.packets(t):
                out_sock.sendto(packet, ("127.0.0.1", vision_port))
            while script and t - start >= script[0][0]:
                script.pop(0)[1]()
            drain_radio()
            await asyncio.sleep(max(0.0, start + frame * FRAME_PERIOD_S - time.monotonic()))

    stats, _ = await asyncio.gather(server.run(duration_s), vision())
    for client in clients:
        loop.remove_reader(client.sock)
        client.on_readable(address, duration_s)  # read what is left, without answering

    drain_radio()
    out("")
    out("connection log:")
    for event in core.sessions.events:
        out(f"  {event.time_s:7.3f} s  {event.describe()}")
    out("")
    out(f"{'client':22} {'see':>5} {'hear':>5}  last com sent        radio now says")
    for client in clients:
        packets = decoded[client.team]
        radio_cmd = packets[-1].command_for(client.number) if packets else None
        sent = str(client.last_command) if client.last_command else "-"
        heard = "-"
        if radio_cmd is not None:
            heard = (f"{radio_cmd.speed_mps * 1000:.0f} mm/s "
                     f"{math.degrees(radio_cmd.direction_rad):.0f}°")
        out(f"  {client.name:20} {client.sees:5d} {len(client.hears):5d}  {sent:20} {heard}")
    latency = sorted(stats.latency_s)
    median_ms = latency[len(latency) // 2] * 1000 if latency else float("nan")
    out("")
    out(f"frames: {stats.frames_from_vision} from vision, {stats.frames_from_timer} from the "
        f"timer; missed 60 Hz cycles: {stats.missed_cycles}; median vision-to-see latency "
        f"{median_ms:.3f} ms")
    out("counters: " + ", ".join(f"{k}={v}" for k, v in sorted(core.counters.items())))
    server.close()
    out_sock.close()
    for client in clients:
        client.sock.close()
    for receiver in receivers.values():
        receiver.close()
    return {"stats": stats, "clients": clients, "counters": dict(core.counters),
            "events": list(core.sessions.events), "radio": decoded}
