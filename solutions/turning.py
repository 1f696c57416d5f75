"""Turn to the ball (seed paper, section 6.1, task layer: "Turn to the ball").

The paper names "Turn to the ball" as a task of the task layer: given the world, the action is
decided uniquely, with no state of its own. Here it is a proportional controller on the heading
error, limited to the largest turn rate the robot is asked for::

    psi   = atan2(y_ball - y_robot, x_ball - x_robot)      bearing of the ball from the robot
    e     = wrap(psi - theta)                              in (-pi, pi]: the short way round
    omega = clamp(K * e, -omega_max, omega_max)            rad/s, counter-clockwise positive

with ``K = 4 /s`` and ``omega_max = 6 rad/s`` (the values ``solutions/skills.py`` uses). Within
``tolerance_rad`` of the bearing the robot is facing the ball and the command is 0 (no chatter
around the target). A ball at the robot's own centre (closer than 1 mm) has no bearing: 0.

``wrap`` is given: :func:`framework.student.wrap_angle`, which every role uses too. What you write
is the bearing, and the controller on the wrapped error.
"""

from __future__ import annotations

import math

from framework.student import wrap_angle

Point = tuple[float, float]

TURN_GAIN_PER_S = 4.0
"""K: turn rate per radian of heading error (1/s)."""

MAX_TURN_RADPS = 6.0
"""omega_max: the largest turn rate commanded (rad/s)."""

TOLERANCE_RAD = 0.0
"""Heading errors up to this are taken as facing the ball (rad)."""

MIN_BALL_DISTANCE_M = 1e-3
"""A ball closer than this (m) to the robot's centre has no bearing."""


__all__ = ["MAX_TURN_RADPS", "MIN_BALL_DISTANCE_M", "TOLERANCE_RAD", "TURN_GAIN_PER_S",
           "bearing", "face_ball", "wrap_angle"]
"""``wrap_angle`` is the framework's (given), re-exported for the callers of this module."""


def bearing(robot_xy: Point, ball_xy: Point) -> float | None:
    """psi: the direction (rad, in (-pi, pi]) from the robot's centre to the ball.

    Returns None when the ball is closer than :data:`MIN_BALL_DISTANCE_M` to the robot's centre.
    """
    # BEGIN SOLUTION
    dx, dy = ball_xy[0] - robot_xy[0], ball_xy[1] - robot_xy[1]
    if math.hypot(dx, dy) < MIN_BALL_DISTANCE_M:
        return None
    return math.atan2(dy, dx)
    # END SOLUTION


def face_ball(robot_xy: Point, robot_heading_rad: float, ball_xy: Point,
              gain_per_s: float = TURN_GAIN_PER_S, max_rate_radps: float = MAX_TURN_RADPS,
              tolerance_rad: float = TOLERANCE_RAD) -> float:
    """The turn rate omega (rad/s, counter-clockwise positive) that turns the robot to the ball.

    Args:
        robot_xy: the robot's centre (x, y), m, global frame.
        robot_heading_rad: theta, the direction its front points (rad, any value).
        ball_xy: the ball (x, y), m.
        gain_per_s: K (1/s), > 0.
        max_rate_radps: omega_max (rad/s), > 0.
        tolerance_rad: |e| up to this gives 0 (rad), >= 0.

    Returns:
        ``clamp(K * wrap(psi - theta), -omega_max, omega_max)``, or 0.0 when the ball has no
        bearing or ``|e| <= tolerance_rad``.

    Raises:
        ValueError: ``gain_per_s`` or ``max_rate_radps`` not positive, ``tolerance_rad``
            negative, or any input not finite.
    """
    values = (*robot_xy, robot_heading_rad, *ball_xy, gain_per_s, max_rate_radps, tolerance_rad)
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"face_ball: every input must be finite, got {values}")
    if gain_per_s <= 0 or max_rate_radps <= 0 or tolerance_rad < 0:
        raise ValueError(f"face_ball: need gain_per_s > 0, max_rate_radps > 0, "
                         f"tolerance_rad >= 0; got {gain_per_s}, {max_rate_radps}, "
                         f"{tolerance_rad}")
    # BEGIN SOLUTION
    psi = bearing(robot_xy, ball_xy)
    if psi is None:
        return 0.0
    error = wrap_angle(psi - robot_heading_rad)
    if abs(error) <= tolerance_rad:
        return 0.0
    return max(-max_rate_radps, min(max_rate_radps, gain_per_s * error))
    # END SOLUTION
