"""The simulated kicker recharges (issue 21): one full-power kick, then 2 s of charging.

Before, an armed kick fired on every touch: a robot at the goal mouth driving forward with a
full-power kick armed fired 23 kicks in 2 s, the ball bouncing between kicker and goal wall at
up to 12.8 m/s. With the capacitor of robot.toml (63.36 J, refilled at 31.68 W: 2.0 s) it fires
once in those 2 s, at the 10 m/s of the seed's shoot velocity.
"""

from __future__ import annotations

import math

import pytest

from framework.world.state import RobotCommand, Team
from sim.simulator import SimConfig, Simulator

FULL_POWER = RobotCommand(speed_mps=0.5, direction_rad=0.0, omega_radps=0.0, kick_mode=1,
                          kick_power=15)


def _at_the_goal_mouth(controller: str) -> Simulator:
    sim = Simulator(SimConfig(referee=None, controller=controller), seed=3)
    x0 = sim.field.half_length_m - 0.15
    sim.place_robot(Team.BLUE, 0, x0, 0.0, heading_rad=0.0)
    front = sim.physics.config.robot.front_distance_m
    sim.place_ball(x0 + front + 0.0215 + 0.002, 0.0)
    return sim


@pytest.mark.parametrize("controller", ["firmware", "numpy"])
def test_a_robot_at_the_goal_mouth_kicks_once_in_two_seconds(controller):
    sim = _at_the_goal_mouth(controller)
    kicks, fastest = [], 0.0
    for _ in range(120):
        sim.command_robot(Team.BLUE, 0, FULL_POWER)
        out = sim.step()
        kicks += [out.frame for kick in out.kicks if kick == (Team.BLUE, 0)]
        ball = sim.world().ball
        fastest = max(fastest, math.hypot(ball.vx_mps, ball.vy_mps))
    assert kicks == [0]
    assert sim.stats.kicks == 1
    assert fastest <= 10.0 + 0.5  # the kick's 10 m/s plus the robot's own 0.5 m/s at most


def test_the_kick_is_reported_in_the_frame_the_ball_leaves_and_the_charge_is_visible():
    sim = _at_the_goal_mouth("firmware")
    assert sim.kicker_charged(Team.BLUE, 0)  # robots start the match charged
    sim.command_robot(Team.BLUE, 0, FULL_POWER)
    out = sim.step()
    ball = sim.world().ball
    assert out.kicks == ((Team.BLUE, 0),) and math.hypot(ball.vx_mps, ball.vy_mps) > 9.0
    assert not sim.kicker_charged(Team.BLUE, 0)
    frames = 0
    while not sim.kicker_charged(Team.BLUE, 0):
        sim.command_robot(Team.BLUE, 0, RobotCommand())
        sim.step()
        frames += 1
    # Charged again 2.0 s after the kick (to the frame: 120 frames of 16.7 ms).
    assert frames / 60.0 == pytest.approx(2.0, abs=1.5 / 60.0)


def test_the_referee_sees_the_kick_in_its_frame():
    """The kick is among the touches the automatic referee gets with the frame of the kick."""
    from sim.referee import AutoReferee

    sim = _at_the_goal_mouth("firmware")
    views = []
    sim.referee = AutoReferee(sim.field)
    step = sim.referee.step

    def spy(view):
        views.append(view)
        return step(view)

    sim.referee.step = spy  # type: ignore[method-assign]
    sim.command_robot(Team.BLUE, 0, FULL_POWER)
    out = sim.step()
    assert out.kicks == ((Team.BLUE, 0),)
    assert (Team.BLUE, 0) in views[-1].touches
