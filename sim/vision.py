"""The simulator's SSL-Vision: two cameras, each reporting its half of the field plus an overlap.

From the true positions of the ball and the robots, :class:`VisionEmitter` produces what two
SSL-Vision cameras would send: one ``SSL_WrapperPacket`` per camera per frame, with independent
Gaussian noise per camera (so an object in the overlap is reported twice, slightly apart, as on a
real field), detections missed with a configured probability, false ball detections at a
configured rate, and the geometry packet every so often. Every random draw comes from the
generator handed in, so a match seed fixes the vision noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from framework.protocol.vision import encode_detection, encode_geometry
from framework.world.detections import BallDetection, CameraFrame, RobotDetection, camera_covers
from framework.world.field import FieldGeometry
from framework.world.state import Team
from framework.world.units import wrap_angle

CAMERAS = (0, 1)


@dataclass(frozen=True)
class VisionConfig:
    """How the simulated cameras see. Lengths in metres, angles in radians, times in seconds.

    Attributes:
        overlap_m: width of the band around the halfway line both cameras see.
        position_sigma_m: standard deviation of the position noise, per axis and camera. SSL-Vision
            on a calibrated field jitters by 1-3 mm; 2 mm is the default.
        orientation_sigma_rad: standard deviation of the robot orientation noise (about 0.6 deg).
        ball_miss_probability: chance that a camera misses the ball in a frame.
        robot_miss_probability: chance that a camera misses a robot in a frame.
        false_ball_rate: expected number of false ball detections per camera frame (Poisson),
            placed uniformly on that camera's part of the field.
        processing_delay_s: t_sent - t_capture, the vision computer's processing time.
        geometry_every: send a geometry packet every this many frames (SSL-Vision sends it
            regularly so that late starters learn the field); 0 never.
    """

    overlap_m: float = 0.4
    position_sigma_m: float = 0.002
    orientation_sigma_rad: float = 0.01
    ball_miss_probability: float = 0.0
    robot_miss_probability: float = 0.0
    false_ball_rate: float = 0.0
    processing_delay_s: float = 0.004
    geometry_every: int = 60

    def __post_init__(self) -> None:
        for name in ("ball_miss_probability", "robot_miss_probability"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"VisionConfig.{name} must be between 0 and 1")
        for name in ("overlap_m", "position_sigma_m", "orientation_sigma_rad", "false_ball_rate",
                     "processing_delay_s"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0.0):
                raise ValueError(f"VisionConfig.{name} must be a finite number >= 0")


class VisionEmitter:
    """Turns true positions into two cameras' detection frames.

    Args:
        field: the field (for false detections and the geometry packet).
        config: noise and timing.
        rng: the generator every random draw comes from (derive it from the match seed).
    """

    def __init__(self, field: FieldGeometry, config: VisionConfig, rng: np.random.Generator):
        self.field = field
        self.config = config
        self.rng = rng
        self.frame_number = 0
        self._geometry = encode_geometry(field)

    def frames(self, t_capture_s: float, ball: tuple[float, float] | None,
               robots: list[tuple[Team, int, float, float, float]]) -> list[CameraFrame]:
        """One frame per camera for the scene at ``t_capture_s``.

        Args:
            t_capture_s: capture time on the vision clock.
            ball: true (x, y) of the ball, or None if it is off the table.
            robots: true (team, pattern id, x, y, heading) of every robot.
        """
        config = self.config
        rng = self.rng
        n = len(robots)
        # The same draws every frame whatever the scene (one miss test and one noise triple per
        # camera and object, the ball last), in two numpy calls: the random stream never
        # depends on where the objects are, and no per-object call into the generator is made.
        miss = rng.random((len(CAMERAS), n + 1))
        noise = rng.normal(0.0, 1.0, (len(CAMERAS), n + 1, 3))
        noise[:, :, :2] *= config.position_sigma_m
        noise[:, :, 2] *= config.orientation_sigma_rad
        overlap = config.overlap_m
        frames = []
        for camera_id in CAMERAS:
            camera_miss = miss[camera_id].tolist()
            camera_noise = noise[camera_id].tolist()
            balls = []
            if ball is not None and camera_covers(camera_id, ball[0], overlap) \
                    and camera_miss[n] >= config.ball_miss_probability:
                dx, dy, _ = camera_noise[n]
                balls.append(BallDetection(ball[0] + dx, ball[1] + dy, 0.9))
            for _ in range(rng.poisson(config.false_ball_rate) if config.false_ball_rate else 0):
                balls.append(self._false_ball(camera_id))
            seen = []
            robot_miss = config.robot_miss_probability
            for k, (team, robot_id, x, y, heading) in enumerate(robots):
                if not camera_covers(camera_id, x, overlap) or camera_miss[k] < robot_miss:
                    continue
                dx, dy, dtheta = camera_noise[k]
                seen.append(RobotDetection(team, robot_id, x + dx, y + dy,
                                           wrap_angle(heading + dtheta), 0.95))
            frames.append(CameraFrame(camera_id, self.frame_number, t_capture_s,
                                      t_capture_s + config.processing_delay_s, tuple(balls),
                                      tuple(seen)))
        self.frame_number += 1
        return frames

    def _false_ball(self, camera_id: int) -> BallDetection:
        half_l, half_w = self.field.half_length_m, self.field.half_width_m
        low, high = (-half_l, self.config.overlap_m / 2) if camera_id == 0 else \
            (-self.config.overlap_m / 2, half_l)
        return BallDetection(float(self.rng.uniform(low, high)),
                             float(self.rng.uniform(-half_w, half_w)), 0.3)

    def packets(self, t_capture_s: float, ball, robots) -> list[bytes]:
        """The wrapper packets to send for this frame: detections, and geometry now and then."""
        frames = self.frames(t_capture_s, ball, robots)
        out = [encode_detection(frame) for frame in frames]
        every = self.config.geometry_every
        if every and (self.frame_number - 1) % every == 0:
            out.append(self._geometry)
        return out
