"""The real-time adapter: the server core on the wall clock, with real sockets, at 60 Hz.

Vision drives the frame, as in the seed (the S-V watcher signals the Kalman filter thread): when
every camera has delivered a new frame, the merged frame is filtered and ``see`` goes out at once,
so the server adds almost no latency. If a camera is late, the frame goes out half a period after
the first camera's packet; if vision stops altogether, a 60 Hz timer keeps sending the filter's
prediction (and the tracker reports objects lost after its coast time), so clients keep their
rhythm. The same timer sends the radio packets and measures how punctual the loop is.
"""

from __future__ import annotations

import asyncio
import gc
import logging
import socket
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from framework.radio.transport import NullSink, RadioSink
from framework.server.core import RadioOut, Send, ServerCore
from framework.server.endpoints import UdpUrl, open_receiver
from framework.world.state import Team
from framework.world.timing import FRAME_PERIOD_S

MAX_DATAGRAM_BYTES = 65535
STOP_PACKETS_AT_EXIT = 3
"""Cycles of all-STOP packets (kicker disarmed) the server sends when it stops: one could be
lost on the air; the robots' own fail-safe stops them 100 ms later anyway."""

log = logging.getLogger("kickoff.server")


@dataclass
class LoopStats:
    """Punctuality of the real-time loop.

    ``missed_cycles`` counts 60 Hz cycles whose timer fired more than one period late (the radio
    packet of that cycle was not sent on time). ``latency_s`` holds, per vision-driven frame, the
    time from the arrival of the completing vision datagram to the last ``see`` being handed to
    the kernel.
    """

    cycles: int = 0
    missed_cycles: int = 0
    frames_from_vision: int = 0
    frames_from_timer: int = 0
    lateness_s: list = field(default_factory=list)
    latency_s: list = field(default_factory=list)
    missed_at: list = field(default_factory=list)  # (clock time, lateness s) of each late cycle

    def keep_bounded(self, limit: int = 200_000) -> None:
        for samples in (self.lateness_s, self.latency_s):
            if len(samples) > limit:
                del samples[: limit // 2]


class RealtimeServer:
    """Runs a :class:`ServerCore` with sockets on an asyncio loop.

    Args:
        core: the server core; its ``start_time`` should be ``time.monotonic()`` at start.
        client_address: (host, port) to listen on for clients; port 0 lets the OS choose.
        vision: where SSL-Vision (or the simulator) sends, or None.
        referees: (url, is_legacy) pairs for the game controller and/or legacy referee box.
        radio: one sink per team; a team without a sink gets a :class:`NullSink`.
    """

    def __init__(self, core: ServerCore, client_address: tuple[str, int],
                 vision: UdpUrl | None = None,
                 referees: Sequence[tuple[UdpUrl, bool]] = (),
                 radio: Mapping[Team, RadioSink] | None = None,
                 period_s: float = FRAME_PERIOD_S, clock=time.monotonic) -> None:
        self.core = core
        self.period_s = period_s
        self.clock = clock
        self.stats = LoopStats()
        self.radio = {team: (radio or {}).get(team) or NullSink() for team in Team}
        host = client_address[0]
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self.client_sock = socket.socket(family, socket.SOCK_DGRAM)
        self.client_sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.client_sock.bind(client_address)
        self.client_sock.setblocking(False)
        self.client_port = self.client_sock.getsockname()[1]
        self.vision_sock = open_receiver(vision) if vision is not None else None
        self.referee_socks = [(open_receiver(url), legacy) for url, legacy in referees]
        self._last_frame_at = -1.0
        self._fallback: asyncio.TimerHandle | None = None
        self._stopped: asyncio.Event | None = None
        self.stop_reason: str | None = None
        """Why :meth:`run` ended early (``SIGTERM``, ``SIGINT``), or None."""
        self._stop_packets_sent = False

    # --- socket callbacks ----------------------------------------------------------------------

    def _send(self, outputs: list[Send]) -> None:
        sock = self.client_sock
        for address, data in outputs:
            try:
                sock.sendto(data, address)
            except OSError:
                self.core.counters["client.send-failed"] += 1

    def _read(self, sock: socket.socket):
        while True:
            try:
                yield sock.recvfrom(MAX_DATAGRAM_BYTES)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                self.core.counters["socket.receive-errors"] += 1
                return

    def _on_client_readable(self) -> None:
        for data, address in self._read(self.client_sock):
            self._send(self.core.on_datagram(address, data, self.clock()))

    def _on_referee_readable(self, sock: socket.socket, legacy: bool) -> None:
        for data, _address in self._read(sock):
            self._send(self.core.on_referee(data, self.clock(), legacy))

    def _on_vision_readable(self) -> None:
        assert self.vision_sock is not None  # read only when there is one
        for data, _address in self._read(self.vision_sock):
            arrived = self.clock()
            self.core.on_vision(data, arrived)
            if self.core.vision_frame_complete():
                self._emit_frame(arrived, from_vision=True)
            elif self._fallback is None:
                loop = asyncio.get_running_loop()
                self._fallback = loop.call_later(self.period_s / 2, self._on_fallback)

    def _on_fallback(self) -> None:
        self._fallback = None
        self._emit_frame(self.clock(), from_vision=True)

    def _emit_frame(self, arrived: float, from_vision: bool) -> None:
        if self._fallback is not None:
            self._fallback.cancel()
            self._fallback = None
        self._send(self.core.on_frame(self.clock()))
        done = self.clock()
        self._last_frame_at = done
        if from_vision:
            self.stats.frames_from_vision += 1
            self.stats.latency_s.append(done - arrived)
        else:
            self.stats.frames_from_timer += 1

    # --- the 60 Hz cycle -----------------------------------------------------------------------

    def _send_radio(self, packets: list[RadioOut]) -> None:
        for team, data in packets:
            try:
                self.radio[team].send(data)
            except OSError as error:
                self.core.counters["radio.send-failed"] += 1
                log.warning("radio for %s: %s", team.value, error)

    def send_stop_packets(self, cycles: int = STOP_PACKETS_AT_EXIT) -> None:
        """Command every robot STOP, kicker disarmed, for ``cycles`` radio cycles (blocking,
        one period apart): the last packets the robots get from a stopping server. Once."""
        if self._stop_packets_sent:
            return
        self._stop_packets_sent = True
        for cycle in range(cycles):
            if cycle:
                time.sleep(self.period_s)
            self._send_radio(self.core.stop_packets())

    def radio_counters(self) -> dict[str, int]:
        """Packets each team's radio sent and dropped (``radio.blue.sent``, ...)."""
        counters = {}
        for team, sink in self.radio.items():
            for name in ("sent", "dropped"):
                counters[f"radio.{team.value}.{name}"] = int(getattr(sink, name, 0))
        return counters

    def stop(self, reason: str = "stopped") -> None:
        """End :meth:`run` at the next 60 Hz cycle (safe from a signal handler on the loop)."""
        self.stop_reason = reason

    async def _cycle_loop(self, duration_s: float | None) -> None:
        start = self.clock()
        cycle = 0
        while duration_s is None or cycle * self.period_s < duration_s:
            if self.stop_reason is not None:
                return
            cycle += 1
            due = start + cycle * self.period_s
            delay = due - self.clock()
            if delay > 0:
                await asyncio.sleep(delay)
            now = self.clock()
            lateness = now - due
            self.stats.cycles += 1
            self.stats.lateness_s.append(lateness)
            if lateness > self.period_s:
                skipped = int(lateness / self.period_s)
                self.stats.missed_cycles += skipped
                if len(self.stats.missed_at) < 10_000:
                    self.stats.missed_at.append((now, lateness))
                cycle += skipped  # do not try to catch up with a burst
            self._send_radio(self.core.radio_packets(now))
            if now - self._last_frame_at > 1.5 * self.period_s:
                self._emit_frame(now, from_vision=False)
            if cycle % 600 == 0:
                self.stats.keep_bounded()

    async def run(self, duration_s: float | None = None) -> LoopStats:
        """Serve until ``duration_s`` elapses (or forever), then return the loop statistics."""
        loop = asyncio.get_running_loop()
        # Everything imported and built so far lives as long as the server: freezing it keeps
        # Python's full garbage collections (which walk every tracked object, tens of ms with
        # numpy, scipy and protobuf loaded) from stalling the 60 Hz loop.
        gc.collect()
        gc.freeze()
        loop.add_reader(self.client_sock, self._on_client_readable)
        if self.vision_sock is not None:
            loop.add_reader(self.vision_sock, self._on_vision_readable)
        for sock, legacy in self.referee_socks:
            loop.add_reader(sock, self._on_referee_readable, sock, legacy)
        try:
            await self._cycle_loop(duration_s)
        finally:
            for sock in self._all_sockets():
                loop.remove_reader(sock)
        return self.stats

    def _all_sockets(self) -> list[socket.socket]:
        socks = [self.client_sock]
        if self.vision_sock is not None:
            socks.append(self.vision_sock)
        socks.extend(sock for sock, _ in self.referee_socks)
        return socks

    def close(self) -> None:
        """Send the robots their last packets (STOP), then close every socket and radio."""
        self.send_stop_packets()
        for sock in self._all_sockets():
            sock.close()
        for sink in self.radio.values():
            sink.close()
