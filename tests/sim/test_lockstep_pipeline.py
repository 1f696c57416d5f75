"""The pipelined lockstep schedule: the simulator computes the next frame while the clients decide.

What must hold: a command answered to the n-th ``see`` reaches the robots exactly one frame later
than in the plain schedule (and no later), the match stays deterministic, the runner's
``while_waiting`` still reads the frame it is given, and the server refuses a frame served twice
or collected without being served.
"""

from __future__ import annotations

import socket
import threading

import pytest

from framework.radio.packet import decode_packet
from framework.server.core import ServerConfig, ServerCore
from framework.server.lockstep import LockstepServer
from framework.world.state import Team
from sim.lockstep import LockstepMatch
from sim.simulator import SimConfig, Simulator

SPEED_LSB_MMPS = 16  # the radio's speed code: 16 mm/s (docs/radio.md)


class _CountingClient(threading.Thread):
    """Blue robot 3 on a real socket; answers its k-th ``see`` with speed code k (k * 16 mm/s),
    so the speed in a radio packet tells which ``see`` it answers."""

    def __init__(self, port: int) -> None:
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(5.0)
        self.server = ("127.0.0.1", port)
        self.sees = 0

    def run(self) -> None:
        self.sock.sendto(b"(init (version 1) (number 3) (blue) (global2) (Myname counter))",
                         self.server)
        while True:
            try:
                data = self.sock.recv(65535)
            except OSError:  # timed out after the test, or closed
                return
            if data.startswith(b"(see"):
                self.sees += 1
                self.sock.sendto(f"(com ({self.sees * SPEED_LSB_MMPS} 0 0))".encode(),
                                 self.server)


def _play(pipelined: bool, frames: int, seed: int = 5, while_waiting=None):
    """Play ``frames`` frames with one counting client; returns (sim, speed codes per sim step).

    ``codes[m]`` is the speed code robot 3's slot carried into the simulator's m-th frame
    (0-based), or None when that frame received no blue packet.
    """
    sim = Simulator(SimConfig(referee=None), seed=seed)
    codes = []
    plain_step = sim.step

    def step(radio=()):
        blue = [packet for team, packet in radio if team is Team.BLUE]
        codes.append(decode_packet(blue[0]).slots[2].fields.speed if blue else None)
        return plain_step(radio)

    sim.step = step
    core = ServerCore(ServerConfig(field=sim.field), start_time=0.0)
    with LockstepServer(core, budget_s=5.0) as server:
        client = _CountingClient(server.port)
        client.start()
        assert server.wait_for_clients(1, timeout_s=5.0)
        match = LockstepMatch(sim, server, pipelined=pipelined)
        for _ in range(frames):
            match.step(while_waiting)
        client.sock.close()
    assert server.stats.late == 0
    return sim, codes


def test_plain_lockstep_delivers_the_answer_to_see_k_into_the_next_frame():
    _, codes = _play(pipelined=False, frames=6)
    # frame 0 is simulated before any see; the answer to see k (served after frame k - 1) is
    # in the packet of frame k
    assert codes == [None, 1, 2, 3, 4, 5]


def test_pipelined_lockstep_delivers_it_exactly_one_frame_later():
    _, codes = _play(pipelined=True, frames=6)
    # frames 0 and 1 are simulated before the first answer is collected; the simulator is one
    # frame ahead at the end (7 frames simulated for 6 served)
    assert codes == [None, None, 1, 2, 3, 4, 5]


def test_a_pipelined_match_is_the_same_for_the_same_seed_and_not_the_plain_one():
    prints = [_play(pipelined=True, frames=40)[0].fingerprint() for _ in range(2)]
    plain = _play(pipelined=False, frames=41)[0].fingerprint()  # as many frames simulated
    assert prints[0] == prints[1]
    assert plain != prints[0]  # the robot started one frame later


def test_while_waiting_reads_the_frame_it_is_given_before_the_simulator_moves_on():
    seen = []
    sim_box = []

    def check(out):
        seen.append((out.frame, sim_box[0].frame))

    sim = Simulator(SimConfig(referee=None), seed=1)
    sim_box.append(sim)
    core = ServerCore(ServerConfig(field=sim.field), start_time=0.0)
    with LockstepServer(core, budget_s=5.0) as server:
        match = LockstepMatch(sim, server, pipelined=True)
        for _ in range(3):
            match.step(check)
        assert sim.frame == 4  # one frame ahead of the three served
    # sim.frame counts the frames emitted, so it is out.frame + 1 when nothing moved on yet
    assert seen == [(0, 1), (1, 2), (2, 3)]


def test_the_server_refuses_a_frame_served_twice_or_collected_unserved():
    core = ServerCore(ServerConfig(), start_time=0.0)
    with LockstepServer(core, budget_s=0.1) as server:
        with pytest.raises(RuntimeError, match="collect\\(\\) without serve\\(\\)"):
            server.collect()
        server.serve()
        with pytest.raises(RuntimeError, match="serve\\(\\) twice"):
            server.serve()
        radio = server.collect()
        assert [packet.team for packet in radio] == [Team.BLUE, Team.YELLOW]  # all STOP
        assert server.stats.steps == 1


def test_an_error_while_the_clients_decide_does_not_leave_the_server_mid_frame():
    sim = Simulator(SimConfig(referee=None), seed=1)
    core = ServerCore(ServerConfig(field=sim.field), start_time=0.0)
    served = []

    def record(out):
        served.append(out.frame)
        if len(served) == 3:
            raise ZeroDivisionError("statistics")

    with LockstepServer(core, budget_s=0.1) as server:
        match = LockstepMatch(sim, server, pipelined=True)
        match.step(record)
        match.step(record)
        with pytest.raises(ZeroDivisionError):
            match.step(record)
        match.step(record)  # serves the next frame normally: the broken one was collected
        match.step(record)
        assert server.stats.steps == 5
    assert served == [0, 1, 2, 3, 4]  # no frame served twice, none skipped


def test_finish_serves_the_frame_simulated_ahead_and_only_that():
    served = []
    sim = Simulator(SimConfig(referee=None), seed=2)
    core = ServerCore(ServerConfig(field=sim.field), start_time=0.0)
    with LockstepServer(core, budget_s=0.1) as server:
        match = LockstepMatch(sim, server, pipelined=True)
        for _ in range(3):
            match.step(lambda out: served.append(out.frame))
        last = match.finish(lambda out: served.append(out.frame))
        assert last is not None and last.frame == 3
        assert match.finish() is None  # nothing ahead any more
        assert server.stats.steps == 4
    assert served == [0, 1, 2, 3]
    assert sim.frame == 4  # the simulator and the served frames agree again
    plain = LockstepMatch(Simulator(SimConfig(referee=None), seed=2), server)
    assert plain.finish() is None


def test_the_warm_up_serves_its_frame_at_one_server_time_so_no_camera_seems_to_jump():
    # The warm-up serves the first frame 30 times. Were the server's clock to run on meanwhile,
    # the frame's capture time would fall 30 frames (0.5 s) behind it: more than the vision-time
    # check's 0.25 s, so the camera's frames would be dropped as jumped and its clock followed
    # to an offset of -0.4 s, with a warning in every match.
    sim = Simulator(SimConfig(referee=None), seed=3)
    core = ServerCore(ServerConfig(field=sim.field), start_time=0.0)
    with LockstepServer(core, budget_s=5.0) as server:
        client = _CountingClient(server.port)
        client.start()
        assert server.wait_for_clients(1, timeout_s=5.0)
        match = LockstepMatch(sim, server, pipelined=True)
        match.warm_up()
        for _ in range(20):
            match.step()
        client.sock.close()
    jumped = {k: v for k, v in core.counters.items() if k.startswith("vision.re")}
    assert jumped == {}
    assert core.vision_clocks.cameras() == {("vision", 0): 0.0, ("vision", 1): 0.0}
    # 30 warm-up frames at the first frame's time, then one period per frame
    assert server.time == pytest.approx(21 / 60)
