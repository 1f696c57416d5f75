"""The C firmware (through the cffi binding) against the numpy reference model sim.control.

Both get the same random sensor and command states, single steps and multi-step sequences, and
must agree within float32 tolerance: the C code computes in single precision, numpy in double.

Tolerance: |duty difference| <= 2e-4 (0.02 % of full scale, 3 mV of the 14.8 V battery); the
largest difference measured over these vectors is about 2e-5. Commands after the speed limit
agree within 1e-5 m/s, integrators within 1e-6.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from firmware.binding import FirmwareFleet
from firmware.motor import MotorModel
from framework.world.robot import robot_by_name
from framework.world.state import RobotCommand
from sim.control import ControlLaw

PARAMS = robot_by_name()
DUTY_TOLERANCE = 2e-4
MOTOR_PER_CONTACT = 7.916 / 0.0305  # N / r


def _random_commands(rng, n):
    return (rng.uniform(0.0, 5.0, n), rng.uniform(-math.pi, math.pi, n),
            rng.uniform(-8.0, 8.0, n))


def _sensors_near(rng, law, command):
    """Wheel speeds and gyro of a robot moving roughly as commanded, with noise."""
    n = command.shape[0]
    velocity = command * rng.uniform(0.0, 1.2, (n, 1)) + rng.normal(0.0, 0.2, (n, 3))
    omega = (velocity @ law.matrix.T) * MOTOR_PER_CONTACT + rng.normal(0.0, 20.0, (n, 4))
    return omega, np.clip(velocity[:, 2], -5.236, 5.236)


def test_limited_commands_agree():
    rng = np.random.default_rng(11)
    n = 500
    fleet, law = FirmwareFleet(PARAMS, n), ControlLaw(PARAMS, n)
    commands = _random_commands(rng, n)
    np.testing.assert_array_equal(fleet.set_commands(*commands, 0.0),
                                  law.set_commands(*commands, 0.0))
    np.testing.assert_allclose(fleet.commands, law.state.command, atol=1e-5)
    # Some were beyond the motors' reach, so the limit was exercised.
    assert np.any(np.abs(law.state.command[:, 0]) < np.abs(commands[0] * np.cos(commands[1])) - 0.1)


def test_invalid_commands_are_refused_alike():
    fleet, law = FirmwareFleet(PARAMS, 5), ControlLaw(PARAMS, 5)
    speed = np.array([1.0, -0.5, np.nan, 1.0, 1e300])
    direction = np.array([0.0, 0.0, 0.0, np.inf, 0.3])
    omega = np.array([0.0, 0.0, 0.0, 0.0, -1e300])
    np.testing.assert_array_equal(fleet.set_commands(speed, direction, omega, 0.0),
                                  [True, False, False, False, True])
    law.set_commands(speed, direction, omega, 0.0)
    np.testing.assert_allclose(fleet.commands, law.state.command, atol=1e-5)


def test_single_steps_from_random_states_agree():
    """Fresh integrators, random commands and sensors: saturated and unsaturated robots."""
    rng = np.random.default_rng(12)
    n = 1000
    fleet, law = FirmwareFleet(PARAMS, n), ControlLaw(PARAMS, n)
    commands = _random_commands(rng, n)
    fleet.set_commands(*commands, 0.0)
    law.set_commands(*commands, 0.0)
    omega, gyro = _sensors_near(rng, law, law.state.command)
    wild = slice(0, n // 2)  # half of them with wheel speeds unrelated to the command
    omega[wild] = rng.uniform(-1300.0, 1300.0, (n // 2, 4))
    gyro[wild] = rng.uniform(-5.236, 5.236, n // 2)
    detailed = law.step_detailed(omega, gyro, 0.002)
    duty = fleet.step(omega, gyro, 0.002)
    np.testing.assert_allclose(duty, detailed.duty, atol=DUTY_TOLERANCE)
    np.testing.assert_allclose(fleet.integrals, law.state.integral, atol=1e-6)
    # The vectors cover every branch of the saturation logic.
    assert np.any(detailed.linear_scale == 1.0) and np.any(detailed.linear_scale < 1.0)
    assert np.any(detailed.rotation_scale < 1.0) and np.any(detailed.feedforward_scale < 1.0)


def test_multi_step_sequences_agree():
    """60 steps of noisy sensor data around the commands; integrators carry over."""
    rng = np.random.default_rng(13)
    n = 400
    fleet, law = FirmwareFleet(PARAMS, n), ControlLaw(PARAMS, n)
    commands = _random_commands(rng, n)
    fleet.set_commands(*commands, 0.0)
    law.set_commands(*commands, 0.0)
    worst = 0.0
    for k in range(1, 61):
        omega, gyro = _sensors_near(rng, law, law.state.command)
        duty_c = fleet.step(omega, gyro, k * 0.002)
        duty_numpy = law.step(omega, gyro, k * 0.002)
        worst = max(worst, float(np.max(np.abs(duty_c - duty_numpy))))
        np.testing.assert_allclose(fleet.integrals, law.state.integral, atol=1e-6)
    assert worst <= DUTY_TOLERANCE
    assert np.any(np.abs(law.state.integral) > 1e-4)  # the integrators did work


def test_failsafe_timing_agrees_with_off_grid_radio_times():
    """Commands at 60 Hz radio times (not on the 2 ms grid), then silence: both stop at the same
    control step, 100 ms after the last command."""
    rng = np.random.default_rng(14)
    n = 3
    fleet, law = FirmwareFleet(PARAMS, n), ControlLaw(PARAMS, n)
    dt, radio = 0.002, 1.0 / 60.0
    next_radio = 0.0
    stopped_c, stopped_numpy = None, None
    for k in range(200):
        now = k * dt
        if now >= next_radio - 1e-12 and now < 0.2:
            commands = _random_commands(rng, n)
            fleet.set_commands(*commands, next_radio)
            law.set_commands(*commands, next_radio)
            last = next_radio
            next_radio += radio
        omega, gyro = _sensors_near(rng, law, law.state.command)
        detailed = law.step_detailed(omega, gyro, now)
        duty = fleet.step(omega, gyro, now)
        np.testing.assert_array_equal(fleet.failsafe, detailed.failsafe)
        np.testing.assert_allclose(duty, detailed.duty, atol=DUTY_TOLERANCE)
        if stopped_c is None and fleet.failsafe.all():
            stopped_c = now
        if stopped_numpy is None and detailed.failsafe.all():
            stopped_numpy = now
    assert stopped_c == stopped_numpy
    # The first step on the 2 ms grid at or after the last command + 100 ms.
    assert stopped_c == pytest.approx(math.ceil((last + 0.1) / dt - 1e-9) * dt)


def test_reset_clears_like_the_reference():
    fleet, law = FirmwareFleet(PARAMS, 2), ControlLaw(PARAMS, 2)
    for controller in (fleet, law):
        controller.set_commands(1.0, 0.0, 0.0, 0.0)
        controller.step(np.full((2, 4), 10.0), np.zeros(2), 0.002)
        controller.reset(np.array([1]))
    assert fleet.commands[1].tolist() == [0.0, 0.0, 0.0]
    assert fleet.commands[0, 0] == pytest.approx(1.0, abs=1e-6)
    omega = np.full((2, 4), 50.0)
    np.testing.assert_allclose(fleet.step(omega, np.zeros(2), 0.004),
                               law.step(omega, np.zeros(2), 0.004), atol=DUTY_TOLERANCE)


def test_set_robot_command_takes_the_motion_fields():
    fleet, law = FirmwareFleet(PARAMS, 3), ControlLaw(PARAMS, 3)
    command = RobotCommand(speed_mps=1.5, direction_rad=2.0, omega_radps=-1.0, kick_mode=1)
    assert fleet.set_robot_command(2, command, 0.0) and law.set_robot_command(2, command, 0.0)
    np.testing.assert_allclose(fleet.commands, law.state.command, atol=1e-6)
    assert not fleet.set_robot_command(0, RobotCommand(speed_mps=-1.0), 0.0)


def test_other_robot_types_are_configured_at_run_time():
    """A robot with other gains and a diode bridge (a different duty table) agrees as well."""
    params = dataclasses.replace(
        PARAMS,
        electronics=dataclasses.replace(PARAMS.electronics, freewheel="diode"),
        control=dataclasses.replace(PARAMS.control, kp_x_per_s=30.0, ki_theta_per_s2=100.0))
    rng = np.random.default_rng(15)
    n = 300
    fleet, law = FirmwareFleet(params, n), ControlLaw(params, n)
    commands = _random_commands(rng, n)
    fleet.set_commands(*commands, 0.0)
    law.set_commands(*commands, 0.0)
    for k in range(1, 20):
        omega, gyro = _sensors_near(rng, law, law.state.command)
        np.testing.assert_allclose(fleet.step(omega, gyro, k * 0.002),
                                   law.step(omega, gyro, k * 0.002), atol=DUTY_TOLERANCE)


@pytest.mark.parametrize("freewheel", ["synchronous", "diode"])
def test_step_forces_is_the_motor_model_of_the_step(freewheel):
    params = dataclasses.replace(PARAMS, electronics=dataclasses.replace(
        PARAMS.electronics, freewheel=freewheel))
    rng = np.random.default_rng(16)
    n = 200
    first, second = FirmwareFleet(params, n), FirmwareFleet(params, n)
    commands = _random_commands(rng, n)
    first.set_commands(*commands, 0.0)
    second.set_commands(*commands, 0.0)
    motor = MotorModel.from_parameters(params)
    out = np.empty((n, 4))
    for k in range(1, 10):
        omega = rng.uniform(-1500.0, 1500.0, (n, 4))
        omega[:5] = rng.uniform(-0.6, 0.6, (5, 4))  # the friction's linear zone near rest
        gyro = rng.uniform(-5.0, 5.0, n)
        expected = motor.wheel_force(first.step(omega, gyro, k * 0.002), omega)
        result = second.step_forces(omega, gyro, k * 0.002, out=out)
        assert result is out
        # Both see the same float32 duty; the plant is double precision in both.
        np.testing.assert_allclose(out, expected, rtol=1e-9, atol=1e-9)
    traction = params.wheel_traction_force_n
    assert np.any(np.isclose(np.abs(out), traction, rtol=1e-12))  # the traction clip was exercised
    assert np.all(np.abs(out) <= traction + 1e-12)


def test_step_forces_allocates_when_no_buffer_is_given():
    fleet = FirmwareFleet(PARAMS, 2)
    fleet.set_commands(1.0, 0.0, 0.0, 0.0)
    forces = fleet.step_forces(np.zeros((2, 4)), np.zeros(2), 0.002)
    assert forces.shape == (2, 4)
    # From rest a 1 m/s step pushes forward: the front-right wheel (row 2 of A) drives forward.
    assert forces[0, 1] > 0.0 and forces[0, 2] < 0.0


def test_bad_inputs_are_named():
    fleet = FirmwareFleet(PARAMS, 2)
    with pytest.raises(ValueError, match=r"motor_omega must have shape \(2, 4\)"):
        fleet.step(np.zeros((3, 4)), np.zeros(2), 0.0)
    with pytest.raises(ValueError, match=r"gyro_radps must have shape \(2,\)"):
        fleet.step(np.zeros((2, 4)), np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="out must be a writable C-contiguous float64"):
        fleet.step_forces(np.zeros((2, 4)), np.zeros(2), 0.0, out=np.zeros((2, 4), np.float32))
    with pytest.raises(ValueError, match="n_robots must be an integer of at least 1"):
        FirmwareFleet(PARAMS, 0)
    with pytest.raises(ValueError, match=r"numbers\[1\] must be a robot number 1..6"):
        FirmwareFleet(PARAMS, 2, numbers=[1, 7])
    with pytest.raises(IndexError, match="robot indices must be integers in 0..1"):
        fleet.reset(np.array([2]))
    # Non-contiguous or integer input is converted, not refused.
    omega = np.zeros((2, 8))[:, ::2]
    assert fleet.step(omega, np.zeros(2, dtype=int), 0.0).shape == (2, 4)


def test_bind_bodies_is_sensing_step_forces_and_eq_3_in_the_world_frame():
    """The fused robot loop the simulator runs (one C call) against the same chain in numpy:
    wheel speeds from the body velocity (Eq. 1 / r, times the reduction), step_forces, the
    traction clip, F = A^T f (Eq. 3) and the rotation from the body into the world frame."""
    from sim.physics_config import PhysicsConfig

    robot = PhysicsConfig().robot
    matrix, radius, reduction = robot.wheel_matrix, robot.wheel_radius_m, 7.916
    traction = 3.0  # below the motor model's own limit (3.54 N), so this clip acts too
    rng = np.random.default_rng(33)
    n = 50
    fused, reference = FirmwareFleet(PARAMS, n), FirmwareFleet(PARAMS, n)
    commands = _random_commands(rng, n)
    fused.set_commands(*commands, 0.0)
    reference.set_commands(*commands, 0.0)
    records = np.zeros((n + 2, 6))  # two extra rows (the ball, the walls) are not touched
    forces = np.full((n + 2, 3), 7.0)
    drive = fused.bind_bodies(records, forces, matrix, radius, reduction, traction)
    for k in range(1, 8):
        records[:n] = np.column_stack([
            rng.uniform(-20.0, 20.0, n),  # accumulated heading, several turns
            rng.uniform(-3.0, 3.0, (n, 2)), rng.uniform(-3.0, 3.0, (n, 2)),
            rng.uniform(-6.0, 6.0, n)])
        heading, vx, vy, omega = records[:n, 0], records[:n, 3], records[:n, 4], records[:n, 5]
        c, s = np.cos(heading), np.sin(heading)
        body = np.column_stack([vx * c + vy * s, vy * c - vx * s, omega])
        wheel = np.clip(reference.step_forces(body @ matrix.T / radius * reduction, omega,
                                              k * 0.002), -traction, traction)
        f = wheel @ matrix
        expected = np.column_stack([f[:, 0] * c - f[:, 1] * s, f[:, 0] * s + f[:, 1] * c, f[:, 2]])
        drive(k * 0.002)
        np.testing.assert_allclose(forces[:n], expected, rtol=1e-9, atol=1e-9)
    assert np.all(forces[n:] == 7.0)
    assert np.any(np.abs(wheel) == traction)  # the clip was exercised
    with pytest.raises(ValueError, match="records must be a C-contiguous float64 array"):
        fused.bind_bodies(np.zeros((n, 5)), forces, matrix, radius, reduction, traction)
    with pytest.raises(ValueError, match="forces must be writable"):
        forces.flags.writeable = False
        fused.bind_bodies(records, forces, matrix, radius, reduction, traction)
