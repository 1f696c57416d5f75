"""``kickoff bench client``: what one frame of a client costs, on synthetic worlds.

For every robot of one team, the same stream of ``see`` datagrams (the scripted scene of
:mod:`framework.server.synthetic`, a referee sequence stop -> kick-off -> normal start so that
every game state is visited) is decoded, decided by a :class:`RobotBrain` and answered with an
encoded ``com``; each frame is timed with ``time.perf_counter``. Reported: the median and the
99th percentile per frame, in milliseconds, over all robots.
"""

from __future__ import annotations

import math
import statistics
import time

from framework.client.engine import RobotBrain
from framework.client.team import TeamSpec
from framework.protocol import messages as msg
from framework.server.synthetic import SyntheticScene
from framework.world.field import field_by_name
from framework.world.state import Team

FRAME_S = 1.0 / 60.0


def synthetic_datagrams(frames: int, field=None) -> list[tuple[float, bytes]]:
    """(time, datagram) for ``frames`` frames: sees in version 2 form, and referee hears."""
    field = field or field_by_name()
    scene = SyntheticScene(field)
    out = []
    previous = None
    referee = {0: "S", 60: "K", 180: " "}
    for index in range(frames):
        t = index * FRAME_S
        if index in referee:
            hear = msg.Hear(round(t, 3), msg.REFEREE_ID, msg.RefereeBox(ord(referee[index])))
            out.append((t, hear.encode()))
        (bx, by), robots = scene.truth(t)
        velocity = (0.0, 0.0) if previous is None else ((bx - previous[0]) / FRAME_S,
                                                        (by - previous[1]) / FRAME_S)
        previous = (bx, by)
        # rounded as the server rounds its see, so the datagrams are as long as the real ones
        mm, deg = msg.SEE_MM_DECIMALS, msg.SEE_DEGREE_DECIMALS
        ball = (round(bx * 1000, mm), round(by * 1000, mm), round(velocity[0] * 1000, mm),
                round(velocity[1] * 1000, mm))
        seen = [(team.letter, robot_id + 1, round(x * 1000, mm), round(y * 1000, mm),
                 round(math.degrees(heading), deg), 0.0, 0.0, 0.0)
                for team, robot_id, x, y, heading in robots]
        out.append((t, msg.encode_see(round(t, 3), ball, seen)))
    return out


def bench_client(spec: TeamSpec, frames: int = 3000, color: Team = Team.BLUE) -> dict:
    """Time the team's clients; returns the figures and printable lines."""
    field = field_by_name()
    stream = synthetic_datagrams(frames, field)
    durations = []
    for number in range(1, field.robots_per_team + 1):
        brain = RobotBrain(spec, color, number, field)
        for _, data in stream:
            started = time.perf_counter()
            message = msg.decode_server(data)
            if isinstance(message, msg.See):
                com, says = brain.on_see(message)
                com.encode()
                for say in says:
                    say.encode()
                durations.append(time.perf_counter() - started)
            else:
                brain.on_hear(message)
    durations.sort()
    median = statistics.median(durations)
    p99 = durations[min(len(durations) - 1, int(0.99 * len(durations)))]
    lines = [f"client decision cost, team {spec.name} ({spec.path.name}), {color.value} "
             f"robots 1-{field.robots_per_team}, {frames} frames each "
             f"(decode see + four layers + encode com):",
             f"  median {median * 1e3:.3f} ms, p99 {p99 * 1e3:.3f} ms, max "
             f"{durations[-1] * 1e3:.3f} ms per frame; the frame period is "
             f"{FRAME_S * 1e3:.1f} ms"]
    return {"team": spec.name, "frames": len(durations), "median_ms": median * 1e3,
            "p99_ms": p99 * 1e3, "max_ms": durations[-1] * 1e3, "lines": lines}
