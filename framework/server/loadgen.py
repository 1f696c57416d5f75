"""Load for the real-time benchmark: 60 Hz two-camera vision and N version-1 clients.

Run as a separate process (``python -m framework.server.loadgen ...``) so that the server under
test has a core of its own. Every client answers each ``see`` with a ``com``, as a seed client
does. At the end one JSON line reports what the clients received.
"""

from __future__ import annotations

import argparse
import json
import selectors
import socket
import time

from framework.server.synthetic import SyntheticScene
from framework.world.state import Team
from framework.world.timing import FRAME_RATE_HZ


def run(server_port: int, vision_port: int, clients: int, duration_s: float) -> dict:
    selector = selectors.DefaultSelector()
    server = ("127.0.0.1", server_port)
    socks = []
    for index in range(clients):
        team = Team.BLUE if index < 5 else Team.YELLOW
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("127.0.0.1", 0))
        sock.setblocking(False)
        sock.sendto(f"(init (version 1) (number {index % 5 + 1}) ({team.value}) (global2) "
                    f"(Myname load-{index})".encode() + b")", server)
        selector.register(sock, selectors.EVENT_READ, index)
        socks.append(sock)
    vision = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    scene = SyntheticScene(seed=1)
    received = [0] * clients
    gaps_max = [0.0] * clients
    last: list[float | None] = [None] * clients
    start = time.monotonic()
    frame = 0
    next_frame = start
    while True:
        now = time.monotonic()
        if now - start >= duration_s:
            break
        if now >= next_frame:
            for packet in scene.packets(now):
                vision.sendto(packet, ("127.0.0.1", vision_port))
            frame += 1
            next_frame = start + frame / FRAME_RATE_HZ
        for key, _ in selector.select(max(0.0, next_frame - time.monotonic())):
            index = key.data
            sock = socks[index]
            while True:
                try:
                    data = sock.recv(65535)
                except BlockingIOError:
                    break
                if data.startswith(b"(see"):
                    received[index] += 1
                    stamp = time.monotonic()
                    previous = last[index]
                    if previous is not None:
                        gaps_max[index] = max(gaps_max[index], stamp - previous)
                    last[index] = stamp
                    sock.sendto(b"(com (500 0 0 0 0 0))", server)
    for sock in socks:
        sock.sendto(b"(bye)", server)
        sock.close()
    vision.close()
    elapsed = time.monotonic() - start
    return {"frames_sent": frame, "see_received": received, "elapsed_s": elapsed,
            "max_gap_s": max(gaps_max)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--server-port", type=int, required=True)
    parser.add_argument("--vision-port", type=int, required=True)
    parser.add_argument("--clients", type=int, default=10)
    parser.add_argument("--duration", type=float, required=True)
    args = parser.parse_args()
    print(json.dumps(run(args.server_port, args.vision_port, args.clients, args.duration)))


if __name__ == "__main__":
    main()
