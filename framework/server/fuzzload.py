"""Load for ``kickoff bench server --fuzz N``: a legitimate player, a fuzzer, CPU burners.

Each part runs as a process of its own (``python -m framework.server.fuzzload ROLE ...``):

* ``player``: what a field has when all is well. Two-camera vision at 60 Hz to the server, the
  client of blue 1 (version 1) answering every ``see`` with a ``com`` from a fixed set of
  speeds, and the receiver of the server's radio packets. It prints its radio port, then, when
  it is sent SIGTERM, one JSON line: when each ``see`` and each blue radio packet arrived, and
  how many radio packets told blue 1 something its client never sent.
* ``fuzz``: N datagrams as fast as it can, from 32 sockets, at the clients' port (malformed and
  mutated messages, 4301-digit integers, ``init`` for every robot, ``com`` with the kicker
  armed), the vision port (garbage, spoofed frames from camera 7 and with capture times 10^6 s
  ahead, extra valid frames) and both referee ports. Prints one JSON line when done.
* ``burn``: one CPU kept busy until killed.
"""

from __future__ import annotations

import argparse
import json
import random
import selectors
import signal
import socket
import sys
import time

from framework.protocol import messages as msg
from framework.protocol.referee import LegacyRefereePacket
from framework.protocol.vision import encode_detection
from framework.radio.packet import decode_packet, encode_packet
from framework.server.synthetic import SyntheticScene
from framework.world.detections import BallDetection, CameraFrame, RobotDetection
from framework.world.state import STOP, RobotCommand, Team
from framework.world.timing import FRAME_RATE_HZ

PLAYER_SPEEDS_MMPS = (500, 700, 900, 1100, 1300)
"""The speeds blue 1's client sends, in turn; the fuzzer's ``com`` asks for 3000 mm/s."""


def _as_executed(speed_mmps: int) -> RobotCommand:
    """The command as the radio carries it (speeds are quantised on the way)."""
    command = RobotCommand(speed_mps=speed_mmps / 1000, direction_rad=0.0, omega_radps=0.0)
    return decode_packet(encode_packet(Team.BLUE, 0, [command])).command_for(1) or STOP


def player(server_port: int, vision_port: int) -> int:
    server = ("127.0.0.1", server_port)
    radio = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    radio.bind(("127.0.0.1", 0))
    radio.setblocking(False)
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    client.bind(("127.0.0.1", 0))
    client.setblocking(False)
    vision = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    print(radio.getsockname()[1], flush=True)
    allowed = {_as_executed(speed) for speed in PLAYER_SPEEDS_MMPS} | {
        decode_packet(encode_packet(Team.BLUE, 0, [STOP])).command_for(1)}
    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(True))
    selector = selectors.DefaultSelector()
    selector.register(client, selectors.EVENT_READ, "client")
    selector.register(radio, selectors.EVENT_READ, "radio")
    scene = SyntheticScene(seed=7)
    init = msg.Init(1, 1, Team.BLUE, "player").encode()
    see_at: list[float] = []
    radio_at: list[float] = []
    foreign: list[float] = []
    inits = replies = 0
    connected = False
    start = time.monotonic()
    frame = 0
    next_frame = next_init = start
    sent = 0
    while not stopping:
        now = time.monotonic()
        if now >= next_frame:
            for packet in scene.packets(now):
                vision.sendto(packet, ("127.0.0.1", vision_port))
            frame += 1
            next_frame = start + frame / FRAME_RATE_HZ
        if connected and see_at and now - see_at[-1] > 1.0:
            connected = False  # as the client runtime does: no see for a second, init again
        if not connected and now >= next_init:
            client.sendto(init, server)
            inits += 1
            next_init = now + 0.2
        wake = next_frame if connected else min(next_frame, next_init)
        for key, _ in selector.select(max(0.0, wake - time.monotonic())):
            sock = key.fileobj
            for _ in range(100):
                try:
                    data = sock.recv(65535)  # type: ignore[union-attr]
                except BlockingIOError:
                    break
                arrived = time.monotonic()
                if key.data == "radio":
                    decoded = decode_packet(data)
                    if decoded.team is Team.BLUE:
                        radio_at.append(arrived)
                        if decoded.command_for(1) not in allowed:
                            foreign.append(arrived)
                elif data.startswith(b"(see"):
                    see_at.append(arrived)
                    speed = PLAYER_SPEEDS_MMPS[sent % len(PLAYER_SPEEDS_MMPS)]
                    sent += 1
                    client.sendto(f"(com ({speed} 0 0 0 0 0))".encode(), server)
                elif data.startswith(b"(init"):
                    replies += 1
                    connected = True
    print(json.dumps({"see_at": see_at, "radio_at": radio_at, "foreign_at": foreign,
                      "inits": inits, "init_replies": replies, "coms": sent}), flush=True)
    return 0


def _client_pool(rng: random.Random) -> list[bytes]:
    valid = []
    for team in Team:
        for number in range(1, 6):
            valid.append(msg.Init(1, number, team, "fuzz").encode())
            valid.append(msg.Init(2, number, team, "fuzz").encode())
    valid += [b"(com (3000 0 0 1 15 3))", b"(bye)", b"(com (3000 45 90))",
              msg.Say(msg.Pass(1, 3.0, (0.0, 0.0), (1.0, 1.0), 1)).encode(),
              msg.Say(msg.Role(1, 0x010203)).encode(), b"(draw (line 0 0 1 1))",
              b"(init (version 1) (number " + b"9" * 4301 + b") (blue) (global2) (Myname f))",
              b"(com (100 0 0 " + b"1" * 4400 + b" 0 0))", b"(" * 40 + b")" * 40,
              b"(com (nan inf -inf))", b"\xff\xfe(init)"]
    return valid + [_mutate(rng, rng.choice(valid)) for _ in range(3000)]


def _vision_pool(rng: random.Random) -> list[bytes]:
    scene = SyntheticScene(seed=3)
    now = time.monotonic()
    valid = []
    for k in range(60):
        valid += scene.packets(now + k / 60)
    robots = (RobotDetection(Team.BLUE, 0, 1.0, 1.0, 0.0, 1.0),)
    for k in range(60):
        valid.append(encode_detection(CameraFrame(7, k, now + 1e6 + k / 60, now + 1e6, (), ())))
        valid.append(encode_detection(CameraFrame(0, k, now + 2.0, now + 2.0,
                                                  (BallDetection(0.0, 0.0, 1.0),), robots)))
    return valid + [_mutate(rng, rng.choice(valid)) for _ in range(1000)]


def _referee_pool(rng: random.Random) -> list[bytes]:
    valid = [LegacyRefereePacket(rng.choice("HSsfFkKpP "), rng.randrange(256), 0, 0, 300).encode()
             for _ in range(50)]
    return valid + [_mutate(rng, rng.choice(valid)) for _ in range(200)] + [
        rng.randbytes(rng.randrange(1, 80)) for _ in range(200)]


def _mutate(rng: random.Random, data: bytes) -> bytes:
    roll = rng.random()
    if roll < 0.4:
        index = rng.randrange(len(data))
        return data[:index] + bytes([rng.randrange(256)]) + data[index + 1:]
    if roll < 0.7:
        return data[:rng.randrange(len(data) + 1)]
    return rng.randbytes(rng.randrange(1, 100))


def fuzz(count: int, client_port: int, vision_port: int, referee_ports: list[int],
         seed: int, rate_hz: float = 0.0) -> int:
    """Send ``count`` datagrams, as fast as possible or at ``rate_hz`` a second."""
    rng = random.Random(seed)
    pools = [(_client_pool(rng), client_port), (_client_pool(rng), client_port),
             (_vision_pool(rng), vision_port)]
    pools += [(_referee_pool(rng), port) for port in referee_ports]
    plan = []
    for _ in range(20_000):
        pool, port = rng.choice(pools)
        plan.append((rng.choice(pool), ("127.0.0.1", port)))
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(32)]
    for sock in socks:
        sock.setblocking(False)
    started = time.monotonic()
    sent = failed = 0
    while sent < count:
        for sock in socks:
            at = sent % len(plan)
            for data, address in plan[at:at + min(64, count - sent)]:
                try:
                    sock.sendto(data, address)
                except OSError:  # a full socket buffer, or a port that went away
                    failed += 1
                sent += 1
            if sent >= count:
                break
            if rate_hz:
                ahead = started + sent / rate_hz - time.monotonic()
                if ahead > 0:
                    time.sleep(ahead)
    seconds = time.monotonic() - started
    print(json.dumps({"sent": sent, "failed": failed, "seconds": round(seconds, 2),
                      "started_at": started, "ended_at": started + seconds}), flush=True)
    return 0


def burn() -> int:
    while True:
        pass


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m framework.server.fuzzload")
    roles = parser.add_subparsers(dest="role", required=True)
    play = roles.add_parser("player")
    play.add_argument("--server-port", type=int, required=True)
    play.add_argument("--vision-port", type=int, required=True)
    flood = roles.add_parser("fuzz")
    flood.add_argument("--count", type=int, required=True)
    flood.add_argument("--client-port", type=int, required=True)
    flood.add_argument("--vision-port", type=int, required=True)
    flood.add_argument("--referee-port", type=int, action="append", default=[])
    flood.add_argument("--seed", type=int, default=0)
    flood.add_argument("--rate", type=float, default=0.0, help="datagrams a second (0: all)")
    roles.add_parser("burn")
    args = parser.parse_args(argv)
    if args.role == "player":
        return player(args.server_port, args.vision_port)
    if args.role == "fuzz":
        return fuzz(args.count, args.client_port, args.vision_port, args.referee_port, args.seed,
                    args.rate)
    return burn()


if __name__ == "__main__":
    sys.exit(main())
