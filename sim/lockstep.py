"""The simulator and the server in lockstep: the whole stack on a virtual clock.

:class:`LockstepMatch` joins a :class:`sim.simulator.Simulator` and a
:class:`framework.server.lockstep.LockstepServer` (the unchanged server core) frame by frame:
the simulator's vision and referee packets go into the server, the server serves its clients
(real processes on loopback) and waits for their ``com``, and the radio packets it sends come
back to the simulated robots at the start of the next frame, 16.7 ms later, as they would over
the air. That is the plain schedule (the default of this class, and what ``kickoff bench sim``
measures); it is deterministic for a seed as long as every client answers within the server's
budget.

Pipelined (``pipelined=True``; what ``kickoff match``, grading and tournaments play), the
simulator computes the next frame while the clients decide on this one, so a two-core machine
works on both at once. The price is one frame of radio latency: the commands answered to the
``see`` of frame n reach the robots at the start of frame n + 2 instead of n + 1 (33 ms after
the see rather than 17; a real field's loop, camera to robot, takes longer still). The schedule
is fixed, so a pipelined match is as deterministic as a plain one; it is a different match from
the plain one with the same seed, though, since the robots act later. Its last frame is served
by :meth:`LockstepMatch.finish`.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from framework.server.lockstep import LockstepServer
from framework.world.state import Team
from sim.simulator import FrameOutput, Simulator


class LockstepMatch:
    """One frame of the whole stack per :meth:`step`.

    Args:
        sim: the simulator (it owns the seed).
        server: the lockstep server the clients are connected to.
        pipelined: simulate the next frame while the clients decide (see the module doc).
    """

    def __init__(self, sim: Simulator, server: LockstepServer, pipelined: bool = False) -> None:
        self.sim = sim
        self.server = server
        self.pipelined = pipelined
        self._radio: list[tuple[Team, bytes]] = []
        self._ahead: FrameOutput | None = None  # pipelined: the frame simulated, not yet served
        self.simulator_wall_s = 0.0
        """Wall time spent in the simulator's frames so far; in a plain match the rest of a step
        is the server's and its clients' (``kickoff bench sim`` reports the split), in a
        pipelined one the simulator's frames overlap the clients' time."""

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
        # One frame served again: on the server's clock it arrives at one time too, or its
        # capture time would fall behind the clock by a frame per repeat, and the server's
        # vision-time check (framework/server/vision_clock.py) would take the camera's clock
        # for one that jumped.
        arrived = self.server.time
        try:
            for _ in range(frames):
                self.server.time = arrived
                self.server.step(list(out.vision), [(packet, False) for packet in out.referee])
        finally:
            self.server.budget_s = saved
        self._radio = []
        self._ahead = None
        return out

    def step(self, while_waiting: Callable[[FrameOutput], None] | None = None) -> FrameOutput:
        """Simulate one frame, serve it to the clients, collect their radio packets.

        Pipelined, the frame served is the one simulated during the previous step, and the
        next one is simulated while the clients decide; the simulator is then one frame ahead
        of the returned output when this returns.

        Args:
            while_waiting: called with the frame's output while the clients decide (see
                :meth:`LockstepServer.step`); it may read the simulator but not change it.
                Pipelined, it runs before the simulator moves on, so it reads the frame it is
                given.
        """
        out = self._simulate() if not self.pipelined or self._ahead is None else self._ahead
        self._ahead = None  # taken: served now, whatever happens below
        self._play(out, while_waiting, simulate_ahead=self.pipelined)
        return out

    def finish(self, while_waiting: Callable[[FrameOutput], None] | None = None
               ) -> FrameOutput | None:
        """Serve the frame a pipelined match has simulated ahead, without simulating further.

        A pipelined match's runner stops on the referee's state of the frame simulated ahead
        (the match is over in it), so that frame still has to reach the clients, the
        statistics and the result; afterwards the simulator and the served frames agree again.
        Returns that frame, or None when nothing is ahead (a plain match, or finished already).
        """
        out, self._ahead = self._ahead, None
        if out is not None:
            self._play(out, while_waiting, simulate_ahead=False)
        return out

    def _play(self, out: FrameOutput, while_waiting: Callable[[FrameOutput], None] | None,
              simulate_ahead: bool) -> None:
        """Serve ``out``, run ``while_waiting`` (and simulate the next frame) while the clients
        decide, and collect their radio packets, even after an error: the server must never
        be left mid-frame."""
        self.server.serve(list(out.vision), [(packet, False) for packet in out.referee])
        try:
            if while_waiting is not None:
                while_waiting(out)
            if simulate_ahead:
                self._ahead = self._simulate()  # with the commands answered one frame ago
        finally:
            self._radio = [(packet.team, packet.data) for packet in self.server.collect()]

    def _simulate(self) -> FrameOutput:
        started = time.perf_counter()
        out = self.sim.step(self._radio)
        self.simulator_wall_s += time.perf_counter() - started
        return out

    def run(self, frames: int) -> FrameOutput | None:
        """Run ``frames`` frames; returns the last frame's output (None if ``frames`` is 0)."""
        out = None
        for _ in range(frames):
            out = self.step()
        return out
