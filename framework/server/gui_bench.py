"""``kickoff bench gui``: what the web GUI costs the server's 60 Hz loop.

The real-time server runs with a realistic load in one event loop: ten client sessions (real UDP
sockets that receive every ``see``), and synthetic two-camera vision fed to the core 60 times a
second, so the Kalman filter and the ``see`` encoder do their real work. Four scenarios of the
same length:

1. no GUI at all;
2. the GUI serving, no browser connected;
3. the GUI with ``--browsers`` WebSocket clients that read everything (in a separate process,
   so that their own work is not charged to the server);
4. the GUI with one stalled client: it completes the WebSocket handshake, then never reads.

For each: the loop's timer lateness (mean, 99th percentile, maximum), missed 60 Hz cycles, the
GUI tick's own cost, and how many frames each browser got or skipped.
"""

from __future__ import annotations

import asyncio
import base64
import json
import os
import socket
import statistics
import subprocess
import sys
import time

from framework.gui.server import GuiServer, ServerFeed
from framework.protocol import messages as msg
from framework.server.core import ServerConfig, ServerCore
from framework.server.realtime import RealtimeServer
from framework.server.synthetic import SyntheticScene
from framework.world.state import Team
from framework.world.timing import FRAME_RATE_HZ


def _percentile(samples: list[float], fraction: float) -> float:
    if not samples:
        return 0.0
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, int(fraction * len(ordered)))]


def _stalled_websocket(port: int) -> socket.socket:
    """A TCP connection that upgrades to a WebSocket and then never reads a byte."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.connect(("127.0.0.1", port))
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall((f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                  f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                  f"Sec-WebSocket-Version: 13\r\n\r\n").encode())
    return sock


async def _scenario(name: str, seconds: float, gui_on: bool, readers: int,
                    stalled: bool) -> dict:
    core = ServerCore(ServerConfig(client_timeout_s=1e9), start_time=time.monotonic())
    server = RealtimeServer(core, ("127.0.0.1", 0))
    sinks = []
    for number in range(1, 6):
        for team in Team:
            sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sink.bind(("127.0.0.1", 0))
            sinks.append(sink)
            core.on_datagram(sink.getsockname(), msg.Init(2, number, team, f"load-{number}")
                             .encode(), time.monotonic())
    scene = SyntheticScene(core.config.field)
    gui = None
    reader = None
    stall = None
    port = 0  # the GUI's (readers and a stalled browser need the GUI on)
    if gui_on:
        gui = GuiServer(ServerFeed(core, stats=server.stats, clock=server.clock))
        port = await gui.start("127.0.0.1", 0)
    if readers:
        reader = subprocess.Popen([sys.executable, "-m", "framework.server.gui_bench", "reader",
                                   str(port), str(readers)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    if stalled:
        stall = _stalled_websocket(port)
    deadline = time.monotonic() + 60.0
    while gui is not None and len(gui.browsers) < readers + (1 if stalled else 0):
        if time.monotonic() > deadline:
            if reader is not None:
                reader.kill()
            raise RuntimeError("the bench's WebSocket clients did not connect within 60 s")
        await asyncio.sleep(0.05)

    async def vision() -> None:
        start = time.monotonic()
        frame = 0
        while True:
            frame += 1
            await asyncio.sleep(max(0.0, start + frame / FRAME_RATE_HZ - time.monotonic()))
            for packet in scene.packets(frame / FRAME_RATE_HZ):
                core.on_vision(packet, time.monotonic())

    feeder = asyncio.create_task(vision())
    started_cpu = time.process_time()
    stats = await server.run(seconds)
    cpu = time.process_time() - started_cpu
    feeder.cancel()
    browsers = []
    if gui is not None:
        browsers = [{"sent": b.sent, "skipped": b.skipped,
                     "connected_s": round(time.monotonic() - b.connected_at, 2)}
                    for b in gui.browsers] + [dict(b, dropped=True) for b in gui.departed]
        ticks = list(gui.tick_cost_s)
        connected_at_end = len(gui.browsers)
        await gui.stop()
    else:
        ticks, connected_at_end = [], 0
    received = None
    if reader is not None:
        out, _ = reader.communicate(timeout=60)  # closes its stdin: it stops reading
        received = json.loads(out.strip().splitlines()[-1])
    if stall is not None:
        stall.close()
    server.close()
    for sink in sinks:
        sink.close()
    lateness = stats.lateness_s
    return {
        "scenario": name, "seconds": seconds, "cycles": stats.cycles,
        "missed_cycles": stats.missed_cycles,
        "lateness_mean_ms": round(1000 * statistics.fmean(lateness), 3) if lateness else 0.0,
        "lateness_p99_ms": round(1000 * _percentile(lateness, 0.99), 3),
        "lateness_max_ms": round(1000 * max(lateness, default=0.0), 3),
        "server_cpu_percent": round(100 * cpu / seconds, 1),
        "gui_ticks": len(ticks),
        "gui_tick_mean_ms": round(1000 * statistics.fmean(ticks), 3) if ticks else 0.0,
        "gui_tick_max_ms": round(1000 * max(ticks, default=0.0), 3),
        "browsers_at_end": connected_at_end, "browsers": browsers,
        "frames_received_per_reader": received,
    }


def run_gui_bench(args) -> int:
    """Run the four scenarios and print a table (and JSON with ``--json``)."""
    scenarios = [("no GUI", False, 0, False), ("GUI, 0 browsers", True, 0, False),
                 (f"GUI, {args.browsers} browsers reading", True, args.browsers, False),
                 ("GUI, 1 stalled browser", True, 0, True)]
    results = []
    print(f"server loop at 60 Hz with 10 sessions and synthetic vision, {args.seconds:g} s per "
          f"scenario", flush=True)
    header = (f"{'scenario':28}{'cycles':>8}{'missed':>8}{'late mean':>11}{'p99':>9}"
              f"{'max':>9}{'cpu %':>7}{'tick ms':>9}{'tick max':>9}")
    print(header)
    for name, gui_on, readers, stalled in scenarios:
        result = asyncio.run(_scenario(name, args.seconds, gui_on, readers, stalled))
        results.append(result)
        print(f"{name:28}{result['cycles']:8d}{result['missed_cycles']:8d}"
              f"{result['lateness_mean_ms']:9.3f}ms{result['lateness_p99_ms']:7.3f}ms"
              f"{result['lateness_max_ms']:7.3f}ms{result['server_cpu_percent']:7.1f}"
              f"{result['gui_tick_mean_ms']:9.3f}{result['gui_tick_max_ms']:9.3f}", flush=True)
        if result["frames_received_per_reader"] is not None:
            print(f"{'':28}frames each reader got: {result['frames_received_per_reader']}")
        if stalled:
            for browser in result["browsers"]:
                state = (f"dropped after {browser['connected_s']:g} s (no answer to the "
                         f"heartbeat)" if browser.get("dropped") else "still connected")
                print(f"{'':28}stalled browser: {browser['sent']} frames handed to the socket, "
                      f"{browser['skipped']} skipped, {state}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(results, handle, indent=2)
    return 0


async def _read(port: int, count: int) -> list[int]:
    import aiohttp

    frames = [0] * count

    async def one(index: int, session) -> None:
        async with session.ws_connect(f"http://127.0.0.1:{port}/ws") as ws:
            async for message in ws:
                if message.type is aiohttp.WSMsgType.TEXT and '"type":"frame"' in message.data[:20]:
                    frames[index] += 1

    async with aiohttp.ClientSession() as session:
        tasks = [asyncio.create_task(one(i, session)) for i in range(count)]
        # Read until the bench closes our standard input (the end of its scenario).
        await asyncio.get_running_loop().run_in_executor(None, sys.stdin.read)
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
    return frames


if __name__ == "__main__" and len(sys.argv) == 4 and sys.argv[1] == "reader":
    print(json.dumps(asyncio.run(_read(int(sys.argv[2]), int(sys.argv[3])))))
