"""``kickoff match --view``: watch a match in the GUI while it is played.

:class:`MatchView` is a frame observer for :func:`framework.match.runner.play_match`. The GUI
runs in a background thread (:class:`framework.gui.server.GuiThread`); after a frame the match
loop builds a snapshot at most :data:`framework.gui.server.DEFAULT_RATE_HZ` times a second of wall
time and hands it over, so the match pays a few hundred microseconds per GUI frame and nothing
for the browsers. The view is read-only: manual control would change a graded match.

A lockstep match runs many times faster than real time; ``speed`` paces it (1.0: simulated
seconds take wall seconds, so the match can be watched) without changing its result, because
lockstep waits for the clients whatever the pace.
"""

from __future__ import annotations

import time

from framework.gui.server import DEFAULT_RATE_HZ, GuiServer, GuiThread, PublishedFeed
from framework.gui.snapshot import field_json, log_json, server_frame_json


class MatchView:
    """Publishes a match's frames to a GUI.

    Args:
        field: the match's field geometry.
        host, port: where the GUI listens (port 0: the OS chooses).
        speed: lockstep pacing; 0 runs as fast as the CPU allows.
        realtime: the match runs on the wall clock (then no pacing is needed).
        rate_hz: snapshots a second handed to the GUI, at most.
    """

    def __init__(self, field, host: str = "127.0.0.1", port: int = 0, speed: float = 1.0,
                 realtime: bool = False, rate_hz: float = DEFAULT_RATE_HZ) -> None:
        if speed < 0:
            raise ValueError(f"view speed must be >= 0 (0: unpaced), got {speed!r}")
        self.feed = PublishedFeed(field_json(field), source="match")
        self.thread = GuiThread(GuiServer(self.feed, rate_hz=rate_hz), host, port)
        self.speed = speed
        self.realtime = realtime
        self._period = 1.0 / rate_hz
        self._last: float | None = None   # the wall time of the last snapshot; None: none yet
        self._started: float | None = None
        self._log_key: object = None

    def start(self) -> str:
        """Start the GUI; returns its URL."""
        return self.thread.start()

    def stop(self) -> None:
        self.thread.stop()

    def __call__(self, sim, core, out) -> None:
        wall = time.monotonic()
        if self._started is None:
            self._started = wall - sim.time_s / self.speed if self.speed else wall
        if not self.realtime and self.speed:
            ahead = self._started + sim.time_s / self.speed - wall
            if ahead > 0:
                time.sleep(ahead)
                wall = time.monotonic()
        # Not -1.0 or 0.0 for "never": the monotonic clock may start near 0 (the machine's uptime).
        if self._last is not None and wall - self._last < self._period:
            return
        self._last = wall
        now = wall if self.realtime else core.start_time + sim.time_s
        frame = server_frame_json(core, now, world=sim.world(), source="match")
        frame["time"] = round(sim.time_s, 3)
        events = core.sessions.events
        key = (len(events), events[-1] if events else None)
        message = None
        if key != self._log_key:
            self._log_key = key
            message = log_json(events)
        self.feed.publish(frame, key, message)
