"""framework/world/robot.py: the seed's robot (DESIGN.md "Physical parameters", seed Table 1).

robot 2.2 kg, 175 mm diameter (so an 87.5 mm radius), 162.5 mm long with a flat front (so the
front is 162.5 - 87.5 = 75 mm ahead of the centre), 146 mm high; four wheels of radius 30.5 mm
with reduction ratio 7.916; control task every 2 ms, radio task every 16.7 ms; shoot velocity
10 m/s; dribbler radius 10 mm, length 72 mm. tests/sim/test_robot_parameters.py checks the rest
of robot.toml (motor, gains, error messages).
"""

from __future__ import annotations

import pytest

from framework.world.robot import robot_by_name
from framework.world.timing import FRAME_PERIOD_S

ROBOT = robot_by_name()


def test_the_body_of_the_seeds_robot():
    body = ROBOT.body
    assert body.mass_kg == 2.2
    assert body.diameter_m == 0.175
    assert body.radius_m == 0.0875
    assert body.length_m == 0.1625
    assert body.front_offset_m == pytest.approx(0.075, abs=1e-12)
    assert body.height_m == 0.146


def test_the_wheels_and_the_drive():
    wheels = ROBOT.wheels
    assert (wheels.count, wheels.radius_m, wheels.reduction_ratio) == (4, 0.0305, 7.916)


def test_the_control_and_radio_periods():
    assert ROBOT.control.control_period_s == 0.002
    # The radio task runs once a frame: 16.7 ms, the one frame period of framework.world.timing.
    assert ROBOT.control.radio_period_s == FRAME_PERIOD_S
    assert ROBOT.control.radio_period_s == pytest.approx(0.0167, abs=5e-5)


def test_the_kicker_and_the_dribbler():
    kicker = ROBOT.kicker
    assert kicker.top_speed_mps == 10.0
    # docs/protocol.md: KP, kick power, 0-15, ball speed KP/15 of the kicker's top speed.
    assert kicker.power_levels == 15
    assert (ROBOT.dribbler.radius_m, ROBOT.dribbler.length_m) == (0.010, 0.072)
