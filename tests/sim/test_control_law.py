"""ControlLaw: the fast step equals the equations chained one by one; commands; the fail-safe."""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware.motor import lookup_duty
from framework.world.robot import robot_by_name
from framework.world.state import RobotCommand
from sim.control import (
    ControlLaw,
    ControlState,
    body_force_demand,
    contact_speeds,
    estimate_body_velocity,
    feedforward_omega,
    friction_compensation,
    kinematics_matrix,
    motor_currents,
    pi_acceleration,
    saturation_scales,
    wheel_forces,
)

PARAMS = robot_by_name()


def reference_step(law: ControlLaw, state: ControlState, motor_omega: np.ndarray,
                   gyro: np.ndarray, now: float) -> dict[str, np.ndarray]:
    """The control step written out from the pure functions, equation by equation."""
    params = law.params
    wheels, body, control, motor = params.wheels, params.body, params.control, params.motor
    matrix = kinematics_matrix(wheels.alpha_rad, wheels.beta_rad, wheels.distance_m)  # Eq. 2
    v = contact_speeds(motor_omega, wheels.radius_m, wheels.reduction_ratio)  # Eq. 4
    velocity = estimate_body_velocity(matrix, v, gyro)  # Eq. 5
    command = state.command.copy()
    integral = state.integral.copy()
    failsafe = now - state.last_command_s >= control.failsafe_timeout_s
    command[failsafe] = 0.0
    integral[failsafe] = 0.0
    kp = np.array([control.kp_x_per_s, control.kp_y_per_s, control.kp_theta_per_s])
    ki = np.array([control.ki_x_per_s2, control.ki_y_per_s2, control.ki_theta_per_s2])
    limit = np.array([control.integrator_limit_mps2] * 2 + [control.integrator_limit_radps2])
    error = command - velocity
    new_integral = np.clip(integral + error * control.control_period_s, -limit / ki, limit / ki)
    accel = pi_acceleration(error, new_integral, kp, ki)  # Eqs. 6-8
    gamma = friction_compensation(matrix, command, control.wheel_friction_n,
                                  control.friction_epsilon_mps)
    mass, inertia = body.mass_kg, body.moment_of_inertia_kgm2
    # The rotating-frame terms of the commanded rotation are feedforward, the rest (an
    # uncommanded spin's) goes with the linear force (sim.control.saturation_scales).
    omega_ff = feedforward_omega(velocity[:, 2], command[:, 2])
    explained, rest = velocity.copy(), velocity.copy()
    explained[:, 2] = omega_ff
    rest[:, 2] = velocity[:, 2] - omega_ff
    force_ff = body_force_demand(np.zeros_like(accel), explained, mass, inertia, gamma)
    force_rot = np.zeros_like(accel)
    force_rot[:, 2] = inertia * accel[:, 2]
    linear_accel = accel.copy()
    linear_accel[:, 2] = 0.0
    force_lin = body_force_demand(linear_accel, rest, mass, inertia, np.zeros(3))
    total = body_force_demand(accel, velocity, mass, inertia, gamma)  # Eqs. 9-11
    np.testing.assert_allclose(force_ff + force_rot + force_lin, total, atol=1e-12)

    def amps(force):
        return motor_currents(wheel_forces(matrix, force), wheels.radius_m,  # Eqs. 12-13
                              wheels.reduction_ratio, motor.torque_constant_nm_per_a)

    low, high = law.motor.current_limits(motor_omega)
    traction = motor_currents(params.wheel_traction_force_n, wheels.radius_m,
                              wheels.reduction_ratio, motor.torque_constant_nm_per_a)
    low, high = np.maximum(low, -traction), np.minimum(high, traction)
    s_ff, s_rot, s_lin = saturation_scales(amps(force_ff), amps(force_rot), amps(force_lin),
                                           low, high)
    current = (amps(force_ff) * s_ff[:, None] + amps(force_rot) * s_rot[:, None]
               + amps(force_lin) * s_lin[:, None])
    current = np.clip(current, low, high)
    keep = np.stack([s_lin, s_lin, s_rot], axis=1) >= 1.0
    return {
        "duty": lookup_duty(law.table, current, motor_omega),  # Eq. 14
        "current": current, "velocity": velocity, "acceleration": accel,
        "integral": np.where(keep, new_integral, integral),
        "s_ff": s_ff, "s_rot": s_rot, "s_lin": s_lin,
    }


def _random_case(rng, n, spread):
    law = ControlLaw(PARAMS, n)
    law.set_commands(rng.uniform(0, 3, n), rng.uniform(-math.pi, math.pi, n),
                     rng.uniform(-4, 4, n), 0.0)
    law.state.integral[:] = rng.uniform(-0.005, 0.005, (n, 3))
    motor_omega = rng.uniform(-spread, spread, (n, 4))
    gyro = rng.uniform(-3, 3, n)
    return law, motor_omega, gyro


@pytest.mark.parametrize("spread", [0.0, 5.0, 50.0, 300.0, 900.0])
def test_fast_step_equals_the_equations_chained(spread):
    rng = np.random.default_rng(int(spread))
    for _ in range(20):
        law, motor_omega, gyro = _random_case(rng, 8, spread)
        before = law.state.copy()
        step = law.step_detailed(motor_omega, gyro, 0.01)
        expected = reference_step(law, before, motor_omega, gyro, 0.01)
        np.testing.assert_allclose(step.duty, expected["duty"], atol=1e-12)
        np.testing.assert_allclose(step.current, expected["current"], atol=1e-12)
        np.testing.assert_allclose(step.body_velocity, expected["velocity"], atol=1e-12)
        np.testing.assert_allclose(step.acceleration, expected["acceleration"], atol=1e-9)
        np.testing.assert_allclose(law.state.integral, expected["integral"], atol=1e-15)
        np.testing.assert_allclose(step.linear_scale, expected["s_lin"], atol=1e-12)
        np.testing.assert_allclose(step.rotation_scale, expected["s_rot"], atol=1e-12)
        np.testing.assert_allclose(step.feedforward_scale, expected["s_ff"], atol=1e-12)


def test_detailed_and_plain_step_agree():
    rng = np.random.default_rng(7)
    law, motor_omega, gyro = _random_case(rng, 6, 400.0)
    twin = ControlLaw(PARAMS, 6)
    twin.state = law.state.copy()
    np.testing.assert_array_equal(law.step(motor_omega, gyro, 0.02),
                                  twin.step_detailed(motor_omega, gyro, 0.02).duty)
    np.testing.assert_array_equal(law.state.integral, twin.state.integral)


def test_robots_in_one_batch_do_not_affect_each_other():
    rng = np.random.default_rng(11)
    batch, motor_omega, gyro = _random_case(rng, 5, 300.0)
    before = batch.state.copy()
    duty = batch.step(motor_omega, gyro, 0.01)
    for k in range(5):
        single = ControlLaw(PARAMS, 1)
        single.state = ControlState(before.command[k:k + 1].copy(),
                                    before.integral[k:k + 1].copy(),
                                    before.last_command_s[k:k + 1].copy())
        np.testing.assert_allclose(single.step(motor_omega[k:k + 1], gyro[k:k + 1], 0.01),
                                   duty[k:k + 1], atol=1e-12)
        np.testing.assert_allclose(single.state.integral, batch.state.integral[k:k + 1],
                                   atol=1e-15)


def test_output_is_a_duty_ratio_even_for_absurd_inputs():
    law = ControlLaw(PARAMS, 3)
    law.set_commands(np.array([4.0, 0.0, 1.0]), np.zeros(3), np.array([0.0, 5.0, -5.0]), 0.0)
    duty = law.step(np.array([[3000.0, -3000.0, 3000.0, -3000.0]] * 3),
                    np.array([20.0, -20.0, 0.0]), 0.0)
    assert duty.shape == (3, 4)
    assert np.all(np.abs(duty) <= 1.0)
    assert np.all(np.isfinite(duty))


def test_commands_beyond_the_motors_are_scaled_as_a_whole():
    law = ControlLaw(PARAMS, 2)
    # (0.5 rad/s: a wide curve, so that the grip limit below does not cut it further.)
    law.set_commands(np.array([10.0, 1.0]), np.array([math.radians(30), 0.0]),
                     np.array([0.5, 20.0]), 0.0)
    fast, spinning = law.state.command
    wanted = np.array([10 * math.cos(math.radians(30)), 10 * math.sin(math.radians(30)), 0.5])
    scale = fast / wanted
    np.testing.assert_allclose(scale, scale[0])  # one factor: direction and curvature kept
    assert np.max(np.abs(law.matrix @ fast)) == pytest.approx(law.max_contact_speed_mps)
    # Rotation beyond the gyro's range is cut to it, with the linear part in proportion.
    assert spinning[2] == pytest.approx(PARAMS.sensors.gyro_range_radps)
    assert spinning[0] == pytest.approx(PARAMS.sensors.gyro_range_radps / 20.0)


def test_a_curve_beyond_the_grip_is_scaled_as_a_whole():
    """1 m/s forwards with 4 rad/s needs M V Omega = 2.2 x 1 x 4 = 8.8 N sideways (issue 21).

    By hand: Eq. 12 gives every wheel |f| = 0.39944 F_y of a sideways force (the second row of
    (A^T A)^-1 A^T in docs/control.md), 3.5151 N here. The gammas (each wheel's 0.158 N with the
    sign of its commanded speed, through Eq. 3) come back through Eq. 12 as f_gamma, a few
    tenths of a newton per wheel. The limit is 0.8 x 3.776 N = 3.021 N per wheel, and the
    centripetal part grows with s^2, so s^2 = min_j (3.021 - f_gamma,j) / 3.5151.
    """
    law = ControlLaw(PARAMS, 1)
    law.set_commands(1.0, 0.0, 4.0, 0.0)
    got = law.state.command[0]
    limit = 0.8 * 0.7 * 2.2 * 9.80665 / 4
    pinv = np.linalg.pinv(law.matrix)
    signs = np.sign(law.matrix @ np.array([1.0, 0.0, 4.0]))
    f_gamma = np.abs(pinv.T @ (law.matrix.T @ (0.158 * signs)))
    f_c = np.abs(pinv.T @ np.array([0.0, 2.2 * 4.0, 0.0]))
    assert f_c == pytest.approx([3.5151] * 4, abs=1e-4)
    scale = math.sqrt(min((limit - f_gamma) / f_c))
    assert 0.85 < scale < 0.92
    np.testing.assert_allclose(got, [scale, 0.0, 4.0 * scale], rtol=1e-6)
    # Direction (straight ahead) and curvature (Omega / V = 4 per metre) are kept.
    assert got[1] == 0.0 and got[2] / got[0] == pytest.approx(4.0)
    # A curve within the grip is left alone: 1 m/s with 2 rad/s needs 4.4 N, 1.76 N a wheel.
    law.set_commands(1.0, 0.0, 2.0, 0.0)
    np.testing.assert_allclose(law.state.command[0], [1.0, 0.0, 2.0], rtol=1e-12)


def test_invalid_commands_are_ignored():
    law = ControlLaw(PARAMS, 4)
    law.set_commands(1.0, 0.0, 0.0, 0.0)
    accepted = law.set_commands(np.array([2.0, np.nan, -1.0, 2.0]),
                                np.array([0.0, 0.0, 0.0, np.inf]), np.zeros(4), 0.05)
    np.testing.assert_array_equal(accepted, [True, False, False, False])
    np.testing.assert_allclose(law.state.command[:, 0], [2.0, 1.0, 1.0, 1.0])
    np.testing.assert_array_equal(law.state.last_command_s, [0.05, 0.0, 0.0, 0.0])


def test_commands_for_some_robots_only():
    law = ControlLaw(PARAMS, 4)
    law.set_commands(np.array([1.0, 2.0]), 0.0, 0.0, 1.0, robots=np.array([3, 1]))
    np.testing.assert_allclose(law.state.command[:, 0], [0.0, 2.0, 0.0, 1.0])
    law.set_commands(0.5, math.pi / 2, 0.0, 2.0, robots=np.array([True, False, False, False]))
    np.testing.assert_allclose(law.state.command[0], [0.0, 0.5, 0.0], atol=1e-15)
    assert law.set_robot_command(2, RobotCommand(speed_mps=1.5, omega_radps=1.0), 3.0)
    np.testing.assert_allclose(law.state.command[2], [1.5, 0.0, 1.0])
    assert not law.set_robot_command(2, RobotCommand(speed_mps=math.nan), 4.0)


def test_failsafe_stops_after_100_ms_without_a_valid_command():
    law = ControlLaw(PARAMS, 2)
    still = np.zeros((2, 4))
    # Never commanded: stopped from the start.
    assert law.step_detailed(still, np.zeros(2), 0.0).failsafe.all()
    law.set_commands(1.0, 0.0, 0.5, 1.0)
    for now in np.arange(1.0, 1.098, 0.002):
        step = law.step_detailed(still, np.zeros(2), now)
        assert not step.failsafe.any()
    law.state.integral[:] = 0.01  # as if the robots had been driving a while
    # Robot 1 keeps getting commands; robot 0 falls silent at t = 1.0.
    law.set_commands(1.0, 0.0, 0.5, 1.05, robots=np.array([1]))
    step = law.step_detailed(still, np.zeros(2), 1.1)
    np.testing.assert_array_equal(step.failsafe, [True, False])
    np.testing.assert_array_equal(step.command[0], 0.0)
    np.testing.assert_array_equal(law.state.integral[0], 0.0)
    assert np.all(law.state.integral[1] != 0.0)
    assert step.command[1, 0] == 1.0
    # With the robot at rest and no command, nothing drives it (duty only holds it still).
    np.testing.assert_allclose(step.duty[0], 0.0, atol=1e-12)
    # A new valid command clears the fail-safe.
    law.set_commands(0.5, 0.0, 0.0, 1.2, robots=np.array([0]))
    np.testing.assert_array_equal(law.step_detailed(still, np.zeros(2), 1.2).failsafe,
                                  [False, True])  # robot 1's last command is 150 ms old


def test_reset_forgets_commands_and_integrators():
    law = ControlLaw(PARAMS, 3)
    law.set_commands(1.0, 0.0, 0.0, 0.0)
    law.step(np.zeros((3, 4)), np.zeros(3), 0.002)
    law.reset(np.array([1]))
    np.testing.assert_array_equal(law.state.command[1], 0.0)
    assert law.state.last_command_s[1] == -np.inf
    assert law.state.command[0, 0] == 1.0
    law.reset()
    assert np.all(law.state.last_command_s == -np.inf)


def test_state_copy_is_independent():
    state = ControlState.zeros(2)
    copy = state.copy()
    copy.command[0, 0] = 1.0
    assert state.command[0, 0] == 0.0


def test_needs_at_least_one_robot():
    with pytest.raises(ValueError, match="at least 1"):
        ControlLaw(PARAMS, 0)


def test_top_contact_speed_keeps_the_voltage_headroom():
    law = ControlLaw(PARAMS, 1)
    motor = PARAMS.motor
    volts = PARAMS.electronics.battery_voltage_v * (1 - PARAMS.control.voltage_headroom)
    expected = (volts - motor.terminal_resistance_ohm * motor.no_load_current_a) * (
        motor.speed_constant_rpm_per_v * 2 * math.pi / 60) * 0.0305 / 7.916
    assert law.max_contact_speed_mps == pytest.approx(expected)
    assert law.max_contact_speed_mps == pytest.approx(4.1355, abs=1e-4)
