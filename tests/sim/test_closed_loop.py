"""The control law driving the rigid-body plant: step responses, top speed, saturation, fail-safe.

Reference numbers are derived here from the datasheet values and the geometry, not taken from the
code under test.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from framework.world.robot import robot_by_name
from sim.control import ControlLaw
from sim.control_figures import step_response_table
from sim.plant import RigidBodyPlant, closed_loop, constant_commands, step_metrics

PARAMS = robot_by_name()
SIN_A, COS_A = math.sin(math.radians(57)), math.cos(math.radians(57))
SIN_B, COS_B = math.sin(math.radians(45)), math.cos(math.radians(45))
FORWARD_COLUMN = np.array([-SIN_B, SIN_A, -SIN_A, SIN_B])  # A[:, 0]
# No-load contact speed at 14.8 V: (V - R I0) k_speed r / N.
NO_LOAD_CONTACT = (14.8 - 4.33 * 0.046) * (724 * 2 * math.pi / 60) * 0.0305 / 7.916


def _run(command, duration=1.0, params=PARAMS, n=1):
    law = ControlLaw(params, n)
    plant = RigidBodyPlant(params, n)
    return closed_loop(law, plant, constant_commands(n, *command), duration)


@pytest.mark.parametrize("command, axis, target, max_overshoot, max_settling", [
    ((1.0, 0.0, 0.0), 0, 1.0, 0.010, 0.26),          # measured 0.6 %, 248 ms
    ((1.0, math.pi / 2, 0.0), 1, 1.0, 0.010, 0.29),  # measured 0.5 %, 278 ms
    ((0.0, 0.0, 4.0), 2, 4.0, 0.025, 0.07),          # measured 1.8 %, 60 ms
])
def test_step_responses_settle(command, axis, target, max_overshoot, max_settling):
    run = _run(command)
    m = step_metrics(run.times_s, run.velocity[:, 0, axis], target)
    assert m.overshoot <= max_overshoot
    assert m.settling_time_s <= max_settling
    assert m.final == pytest.approx(target, rel=1e-3)
    # The other two axes stay quiet.
    others = [k for k in range(3) if k != axis]
    assert np.max(np.abs(run.velocity[:, 0, others])) < 0.02 * target


def test_forward_step_accelerates_at_the_traction_limit():
    """The most loaded (front) wheel pushes at mu m g / 4; the plant loses the gear efficiency."""
    traction = 0.7 * 2.2 * 9.80665 / 4
    column_norm = float(FORWARD_COLUMN @ FORWARD_COLUMN)  # 2 (sin^2 a + sin^2 b)
    gamma_x = PARAMS.control.wheel_friction_n * float(np.abs(FORWARD_COLUMN).sum())
    # Eq. 12 for a pure Fx gives f = Fx A[:,0] / |A[:,0]|^2; the front wheels carry sin(alpha).
    force_x = traction * column_norm / SIN_A - gamma_x
    rotors = 4.4e-7 * (7.916 / 0.0305) ** 2 * column_norm
    expected = 0.9 * force_x / (2.2 + rotors)  # 4.10 m/s^2
    run = _run((1.0, 0.0, 0.0), duration=0.3)
    accel = np.diff(run.velocity[:, 0, 0]) / 0.002
    assert np.max(accel) == pytest.approx(expected, rel=0.01)
    assert expected == pytest.approx(4.10, abs=0.01)


def test_full_duty_top_speed_is_the_no_load_speed_through_the_geometry():
    """Open loop, every wheel at full duty along A[:,0]: the wheels' forces balance at
    Vx = v0 sum|a| / sum a^2 with v0 the no-load contact speed (gear efficiency cancels)."""
    plant = RigidBodyPlant(PARAMS, 1)
    duty = np.sign(FORWARD_COLUMN)[np.newaxis]
    for _ in range(2000):  # 4 s, ten mechanical time constants
        plant.step(duty, 0.002)
    expected = NO_LOAD_CONTACT * np.abs(FORWARD_COLUMN).sum() / (FORWARD_COLUMN @ FORWARD_COLUMN)
    assert plant.state.velocity[0, 0] == pytest.approx(expected, rel=1e-4)
    assert expected == pytest.approx(5.478, abs=1e-3)
    np.testing.assert_allclose(plant.state.velocity[0, 1:], 0.0, atol=1e-9)


def test_closed_loop_top_speed_is_the_no_load_speed_less_the_headroom():
    run = _run((10.0, 0.0, 0.0), duration=3.0)
    final = run.velocity[-1, 0]
    # The command is cut to where the fastest (front) wheels turn at the no-load contact speed
    # less the 3 % voltage headroom (and the friction current).
    limit = (14.8 * 0.97 - 4.33 * 0.046) * (724 * 2 * math.pi / 60) * 0.0305 / 7.916
    assert final[0] == pytest.approx(limit / SIN_A, rel=1e-3)  # 4.93 m/s
    fastest = np.max(np.abs(ControlLaw(PARAMS).matrix @ final))
    assert 0.96 < fastest / NO_LOAD_CONTACT < 1.0
    assert np.max(np.abs(run.duty[-1, 0])) > 0.96


def test_saturated_command_keeps_its_direction():
    wanted = math.radians(30)
    run = _run((10.0, wanted, 0.0), duration=3.0)
    body = run.velocity[:, 0]
    moving = np.hypot(body[:, 0], body[:, 1]) > 0.1
    direction = np.arctan2(body[moving, 1], body[moving, 0])
    assert np.max(np.abs(direction - wanted)) < math.radians(0.5)
    world = run.world_velocity[:, 0]
    world_direction = np.arctan2(world[moving, 1], world[moving, 0])
    assert np.max(np.abs(world_direction - wanted)) < math.radians(1.0)
    assert abs(run.pose[-1, 0, 2]) < math.radians(1.0)  # it did not turn
    # As fast as the motors allow in that direction: the fastest wheel is at the limit.
    law = ControlLaw(PARAMS)
    assert np.max(np.abs(law.matrix @ body[-1])) == pytest.approx(law.max_contact_speed_mps,
                                                                   rel=2e-3)


def test_spinning_while_driving_tracks_in_the_robot_frame():
    run = _run((1.0, 0.0, 2.0), duration=1.5)
    np.testing.assert_allclose(run.velocity[-1, 0], [1.0, 0.0, 2.0], atol=5e-3)


def test_robot_stops_100_ms_after_the_commands_stop():
    def commands(t):
        return (np.ones(1), np.zeros(1), np.zeros(1)) if t < 0.5 else None

    law, plant = ControlLaw(PARAMS, 1), RigidBodyPlant(PARAMS, 1)
    run = closed_loop(law, plant, commands, 1.2)
    speed = run.velocity[:, 0, 0]
    last_packet = max(t for t in np.arange(0.0, 0.5, PARAMS.control.radio_period_s))
    still_driving = run.times_s <= last_packet + 0.098
    assert np.all(speed[still_driving & (run.times_s > 0.4)] > 0.99)
    assert speed[np.searchsorted(run.times_s, last_packet + 0.1 + 0.3)] < 0.01
    assert np.all(np.abs(run.velocity[-50:, 0]) < 1e-3)


def test_many_robots_follow_their_own_commands():
    rng = np.random.default_rng(4)
    n = 6
    speed, direction = rng.uniform(0.3, 2.0, n), rng.uniform(-math.pi, math.pi, n)
    # Holding a robot-frame velocity while turning takes a centripetal acceleration speed * omega;
    # keep it well inside what traction allows (about 4 m/s^2).
    omega = rng.uniform(-1.0, 1.0, n)
    law, plant = ControlLaw(PARAMS, n), RigidBodyPlant(PARAMS, n)
    run = closed_loop(law, plant, lambda _t: (speed, direction, omega), 1.5)
    expected = np.column_stack([speed * np.cos(direction), speed * np.sin(direction), omega])
    np.testing.assert_allclose(run.velocity[-1], expected, atol=5e-3)


def test_diode_freewheel_drive_also_settles():
    params = dataclasses.replace(PARAMS, electronics=dataclasses.replace(
        PARAMS.electronics, freewheel="diode"))
    run = _run((1.0, 0.0, 0.0), params=params)
    m = step_metrics(run.times_s, run.velocity[:, 0, 0], 1.0)
    assert m.overshoot < 0.01
    assert m.settling_time_s < 0.26


def test_same_inputs_same_trajectory():
    first = _run((1.5, 1.0, 1.0), duration=0.5)
    second = _run((1.5, 1.0, 1.0), duration=0.5)
    assert first.velocity.tobytes() == second.velocity.tobytes()
    assert first.duty.tobytes() == second.duty.tobytes()


def test_step_metrics_by_hand():
    times = np.arange(1, 11) * 0.1
    signal = np.array([0.2, 0.5, 0.95, 1.1, 1.03, 0.99, 1.0, 1.0, 1.0, 1.0])
    m = step_metrics(times, signal, 1.0)
    assert m.overshoot == pytest.approx(0.1)
    assert m.settling_time_s == pytest.approx(0.6)  # last outside the 2 % band: 1.03 at 0.5 s
    assert m.rise_time_s == pytest.approx(0.3)
    assert step_metrics(times, np.zeros(10), 1.0).settling_time_s == math.inf


def test_report_table_has_the_three_steps():
    table = step_response_table()
    assert table.count("\n") == 5
    for name in ("Vx", "Vy", "Omega"):
        assert f"step in {name}" in table
