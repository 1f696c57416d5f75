"""Frozen world-state dataclasses in the global field frame, SI units.

These are what the tracker produces and the server serialises into ``see`` messages. The
student-facing view (``our_robots``/``their_robots``) is built on top of them by the client.
Frame: SSL-Vision's global frame (origin at the centre spot, metres, angles in radians,
counter-clockwise positive, 0 along +x).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


class Team(enum.Enum):
    """A team colour. ``value`` is the word used by the client protocol's ``init``."""

    BLUE = "blue"
    YELLOW = "yellow"

    @property
    def letter(self) -> str:
        """The one-letter code used inside ``see`` messages: ``b`` or ``y``."""
        return self.value[0]

    @property
    def other(self) -> Team:
        """The opposing team."""
        return Team.YELLOW if self is Team.BLUE else Team.BLUE


@dataclass(frozen=True)
class BallState:
    """Estimated ball state: position (m) and velocity (m/s) in the global frame."""

    x_m: float
    y_m: float
    vx_mps: float = 0.0
    vy_mps: float = 0.0


@dataclass(frozen=True)
class RobotState:
    """Estimated robot state in the global frame.

    ``robot_id`` is the SSL-Vision pattern id (0-15). ``heading_rad`` is the direction the robot's
    front faces; ``omega_radps`` its angular velocity (counter-clockwise positive).
    """

    team: Team
    robot_id: int
    x_m: float
    y_m: float
    heading_rad: float
    vx_mps: float = 0.0
    vy_mps: float = 0.0
    omega_radps: float = 0.0


@dataclass(frozen=True)
class WorldState:
    """Everything the tracker knows at ``time_s``: the ball (None when lost) and the robots."""

    time_s: float
    ball: BallState | None
    robots: tuple[RobotState, ...]

    def robot(self, team: Team, robot_id: int) -> RobotState | None:
        """The robot with this colour and id, or None if it is not seen."""
        for robot in self.robots:
            if robot.team is team and robot.robot_id == robot_id:
                return robot
        return None


@dataclass(frozen=True)
class RobotCommand:
    """One robot's command in SI units, in the robot's own frame.

    Attributes:
        speed_mps: magnitude of the commanded linear velocity, >= 0.
        direction_rad: direction of motion relative to the robot's front (+Xr), counter-clockwise
            positive; 0 means straight ahead, pi/2 means to the robot's left.
        omega_radps: commanded angular velocity, counter-clockwise positive.
        kick_mode: 0 = kicker off, 1 = kick when the ball reaches the kicker (2 and 3 reserved).
        kick_power: 0-15, the fraction kick_power/15 of the kicker's top ball speed.
        dribble_mode: 0 = dribbler off, 1-3 = increasing dribbler speed.
    """

    speed_mps: float = 0.0
    direction_rad: float = 0.0
    omega_radps: float = 0.0
    kick_mode: int = 0
    kick_power: int = 0
    dribble_mode: int = 0


STOP = RobotCommand()
"""The command that stops a robot: no motion, kicker and dribbler off."""
