"""Curves beyond the grip keep their path (issue 21), in the pymunk world with the firmware.

Before: 1 m/s with 4 rad/s in the robot frame (radius 0.25 m, 4.0 m/s^2 centripetal) ran at
0.79 m/s with the velocity 35 degrees behind the heading, and 2 m/s with 2 rad/s at 1.65 m/s,
13 degrees behind: the control law saturated with the PI loop out of authority, and the robot
slid outwards. Now the command is scaled as a whole (sim.control.grip_limit_command) until the
curve's steady wheel forces fit 80 % of the traction. Both curves need V Omega = 4 m/s^2, so both
get the same factor s = 0.9005 (tests/sim/test_control_law.py works it by hand): 0.90 m/s with
3.60 rad/s, and 1.80 m/s with 1.80 rad/s, on the commanded radius.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from framework.world.state import RobotCommand, Team
from sim.simulator import SimConfig, Simulator

SCALE = 0.9005


def _drive(controller: str, speed: float, omega: float, seconds: float = 2.0):
    """Drive the curve from rest, on a circle centred at the field's centre; return the last
    half second's (speed, angle of the velocity from the heading, Omega) per frame."""
    sim = Simulator(SimConfig(referee=None, controller=controller), seed=1)
    for team in (Team.BLUE, Team.YELLOW):
        for i in range(sim.n_per_team):
            sim.place_robot(team, i, -2.8 + 0.3 * i, 2.1 if team is Team.BLUE else -2.1)
    sim.place_robot(Team.BLUE, 0, 0.0, -speed / omega, heading_rad=0.0)
    command = RobotCommand(speed_mps=speed, direction_rad=0.0, omega_radps=omega)
    rows = []
    for _ in range(int(seconds * 60)):
        sim.command_robot(Team.BLUE, 0, command)
        sim.step()
        robot = sim.world().robot(Team.BLUE, 0)
        lag = math.atan2(robot.vy_mps, robot.vx_mps) - robot.heading_rad
        rows.append((math.hypot(robot.vx_mps, robot.vy_mps),
                     math.degrees((lag + math.pi) % math.tau - math.pi), robot.omega_radps))
    return np.array(rows[-30:])


@pytest.mark.parametrize("controller", ["firmware", "numpy"])
@pytest.mark.parametrize("speed, omega", [(1.0, 4.0), (2.0, 2.0)])
def test_a_curve_beyond_the_grip_keeps_its_direction_and_curvature(controller, speed, omega):
    rows = _drive(controller, speed, omega)
    achieved, lag, turn = rows[:, 0], rows[:, 1], rows[:, 2]
    assert np.max(np.abs(lag)) < 2.0, "the velocity must point where the robot heads"
    np.testing.assert_allclose(turn / achieved, omega / speed, rtol=0.02)  # the curvature
    np.testing.assert_allclose(achieved, SCALE * speed, rtol=0.02)        # slower, on the path
