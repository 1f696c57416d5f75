"""The simulator and the server in lockstep: the whole stack on a virtual clock.

:class:`LockstepMatch` joins a :class:`sim.simulator.Simulator` and a
:class:`framework.server.lockstep.LockstepServer` (the unchanged server core) frame by frame:
the simulator's vision and referee packets go into the server, the server serves its clients
(real processes on loopback) and waits for their ``com``, and the radio packets it sends come
back to the simulated robots at the start of the next frame, 16.7 ms later, as they would over
the air. Grading and tournaments run matches this way; it is deterministic for a seed as long as
every client answers within the server's budget.
"""

from __future__ import annotations

import time
from typing import Callable

from framework.server.lockstep import LockstepServer
from framework.world.state import Team
from sim.simulator import FrameOutput, Simulator


class LockstepMatch:
    """One frame of the whole stack per :meth:`step`.

    Args:
        sim: the simulator (it owns the seed).
        server: the lockstep server the clients are connected to.
    """

    def __init__(self, sim: Simulator, server: LockstepServer) -> None:
        self.sim = sim
        self.server = server
        self._radio: list[tuple[Team, bytes]] = []
        self.simulator_wall_s = 0.0
        """Wall time spent in the simulator's frames so far (the rest of a step is the server's
        and its clients'); ``kickoff bench sim`` reports the split."""

    def warm_up(self, frames: int = 30, budget_s: float = 10.0) -> FrameOutput:
        """Let the clients start up before the match clock runs: the first frame, served again.

        The simulator produces its first frame (the robots have no command yet) and the server
        serves those same packets ``frames`` times, waiting up to ``budget_s`` for every answer,
        so that a client's start-up (imports, first calls) cannot make it miss the budget of a
        real frame, which would make the match depend on the machine's speed. The clients'
        answers to the warm-up are dropped. Returns the first frame's output.
        """
        out = self.sim.step()
        saved = self.server.budget_s
        self.server.budget_s = budget_s
        try:
            for _ in range(frames):
                self.server.step(list(out.vision), [(packet, False) for packet in out.referee])
        finally:
            self.server.budget_s = saved
        self._radio = []
        return out

    def step(self, while_waiting: Callable[[FrameOutput], None] | None = None) -> FrameOutput:
        """Simulate one frame, serve it to the clients, collect their radio packets.

        Args:
            while_waiting: called with the frame's output while the clients decide (see
                :meth:`LockstepServer.step`); it may read the simulator but not change it.
        """
        started = time.perf_counter()
        out = self.sim.step(self._radio)
        self.simulator_wall_s += time.perf_counter() - started
        radio = self.server.step(list(out.vision), [(packet, False) for packet in out.referee],
                                 None if while_waiting is None else lambda: while_waiting(out))
        self._radio = [(packet.team, packet.data) for packet in radio]
        return out

    def run(self, frames: int) -> FrameOutput | None:
        """Run ``frames`` frames; returns the last frame's output (None if ``frames`` is 0)."""
        out = None
        for _ in range(frames):
            out = self.step()
        return out
