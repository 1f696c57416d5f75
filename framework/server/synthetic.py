"""A scripted vision scene for demos and benchmarks (until the simulator is running).

Robots drive on circles, the ball rolls on a Lissajous curve, and two "cameras" each see their
half of the field plus an overlap band, exactly as two SSL-Vision cameras would report them. The
packets are real ``SSL_WrapperPacket`` protobuf bytes.
"""

from __future__ import annotations

import math

import numpy as np

from framework.protocol.vision import encode_detection
from framework.world.detections import BallDetection, CameraFrame, RobotDetection, camera_covers
from framework.world.field import FieldGeometry, field_by_name
from framework.world.state import Team


class SyntheticScene:
    """Two cameras' worth of detections of a scripted scene.

    Args:
        field: the field (sets the number of robots per team).
        overlap_m: width of the band around x = 0 that both cameras see.
        noise_m: standard deviation of the Gaussian noise on positions.
        seed: seed of the noise generator.
    """

    def __init__(self, field: FieldGeometry | None = None, overlap_m: float = 0.3,
                 noise_m: float = 0.002, seed: int = 0) -> None:
        self.field = field or field_by_name()
        self.overlap_m = overlap_m
        self.noise_m = noise_m
        self.rng = np.random.default_rng(seed)
        self.frame_number = 0

    def truth(self, t: float) -> tuple[tuple[float, float], list[tuple[Team, int, float, float,
                                                                          float]]]:
        """Ball (x, y) and robots (team, id, x, y, heading) at time ``t`` seconds."""
        half_l, half_w = self.field.half_length_m, self.field.half_width_m
        ball = (0.8 * half_l * math.sin(0.31 * t), 0.7 * half_w * math.sin(0.53 * t + 0.4))
        robots = []
        count = self.field.robots_per_team
        for team_index, team in enumerate(Team):
            side = -1.0 if team is Team.BLUE else 1.0
            for robot_id in range(count):
                phase = 2 * math.pi * robot_id / count + team_index
                cx = side * half_l * (0.15 + 0.6 * (robot_id + 0.5) / count)
                cy = half_w * 0.5 * math.cos(phase)
                angle = 0.4 * t + phase
                x, y = cx + 0.3 * math.cos(angle), cy + 0.3 * math.sin(angle)
                heading = math.remainder(angle + math.pi / 2, math.tau)
                robots.append((team, robot_id, x, y, heading))
        return ball, robots

    def packets(self, t: float) -> list[bytes]:
        """The two cameras' wrapper packets for capture time ``t``."""
        ball, robots = self.truth(t)
        noise = self.rng.normal(0.0, self.noise_m, size=(len(robots) + 1, 2))
        packets = []
        for camera_id in (0, 1):
            def visible(x: float, camera_id: int = camera_id) -> bool:
                return camera_covers(camera_id, x, self.overlap_m)

            balls = tuple(BallDetection(ball[0] + noise[0, 0], ball[1] + noise[0, 1], 0.9)
                          for _ in (0,) if visible(ball[0]))
            seen = tuple(RobotDetection(team, robot_id, x + noise[i + 1, 0], y + noise[i + 1, 1],
                                        heading, 0.95)
                         for i, (team, robot_id, x, y, heading) in enumerate(robots)
                         if visible(x))
            frame = CameraFrame(camera_id, self.frame_number, t, t + 0.004, balls, seen)
            packets.append(encode_detection(frame))
        self.frame_number += 1
        return packets
