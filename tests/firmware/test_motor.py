"""The DC motor model, g and g^-1 of Eq. 14, the duty table, its lookup and its text form."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from firmware.motor import (
    TABLE_FORMAT,
    DutyTable,
    MotorModel,
    build_duty_table,
    current,
    default_model,
    duty_for_current,
    format_table,
    lookup_duty,
    main,
    parse_table,
    read_table,
    table_for_robot,
)
from framework.world.robot import robot_by_name

PARAMS = robot_by_name()
MODEL = MotorModel.from_parameters(PARAMS)
DIODE = dataclasses.replace(MODEL, freewheel="diode")
RPM = 2 * math.pi / 60
RNG = np.random.default_rng(2010)


def test_stall_current_and_no_load_speed_are_the_datasheets_at_its_voltage():
    motor = PARAMS.motor
    volts = motor.nominal_voltage_v
    # Stall: the shaft held, full duty, no back-EMF: i = V / R.
    assert MODEL.stall_current(volts) == pytest.approx(motor.stall_current_a, rel=5e-3)
    assert float(MODEL.current(1.0, 0.0)) == pytest.approx(
        PARAMS.electronics.battery_voltage_v / motor.terminal_resistance_ohm)
    assert MODEL.stall_torque(volts) == pytest.approx(motor.stall_torque_nm, rel=5e-3)
    # An ideal motor turning at V * k_speed generates V: no current flows at full duty.
    ideal = volts * motor.speed_constant_rpm_per_v * RPM
    assert float(dataclasses.replace(MODEL, battery_voltage_v=volts).current(1.0, ideal)) == (
        pytest.approx(0.0, abs=1e-12))
    # With its own friction (I0) as the only load it runs at the datasheet's no-load speed.
    assert MODEL.no_load_speed(volts) / RPM == pytest.approx(motor.no_load_speed_rpm, rel=5e-3)


def test_unloaded_motor_spins_up_to_the_no_load_speed_at_the_battery_voltage():
    """Integrate J dw/dt = K_t g(1, w) - friction and compare with (V - R I0) k_speed."""
    motor = PARAMS.motor
    omega, dt = 0.0, 1e-4
    for _ in range(20000):  # 2 s; the mechanical time constant J R / K_t^2 is 11 ms
        torque = float(MODEL.motor_torque(MODEL.current(1.0, omega), omega))
        omega += dt * torque / motor.rotor_inertia_kgm2
    volts = PARAMS.electronics.battery_voltage_v
    expected = (volts - motor.terminal_resistance_ohm * motor.no_load_current_a) * (
        motor.speed_constant_rpm_per_v * RPM)
    assert omega == pytest.approx(expected, rel=1e-6)
    assert omega / RPM == pytest.approx(10571, rel=1e-3)  # rpm at 14.8 V


def test_synchronous_current_is_the_average_voltage_over_the_resistance():
    duty = RNG.uniform(-1, 1, 1000)
    omega = RNG.uniform(-1300, 1300, 1000)
    expected = (duty * 14.8 - omega * PARAMS.motor.back_emf_constant_v_s) / 4.33
    np.testing.assert_allclose(MODEL.current(duty, omega), expected, rtol=1e-12)
    # The bridge cannot do more than full duty.
    assert float(MODEL.current(1.7, 100.0)) == float(MODEL.current(1.0, 100.0))
    assert MODEL.current(np.zeros((3, 4)), np.zeros(4)).shape == (3, 4)


def test_module_functions_use_the_default_robot():
    assert default_model() == MODEL
    assert float(current(0.5, 200.0)) == float(MODEL.current(0.5, 200.0))
    assert float(duty_for_current(0.3, 200.0)) == float(MODEL.duty_for_current(0.3, 200.0))


@pytest.mark.parametrize("model", [MODEL, DIODE], ids=["synchronous", "diode"])
def test_exact_inverse_undoes_g(model):
    duty = RNG.uniform(-1, 1, 2000)
    omega = RNG.uniform(-1000, 1000, 2000)
    amps = model.current(duty, omega)
    # Round trip in current: exact wherever g is continuous.
    recovered = model.current(model.duty_for_current(amps, omega), omega)
    np.testing.assert_allclose(recovered, amps, atol=1e-9)
    if model.freewheel == "synchronous":
        np.testing.assert_allclose(model.duty_for_current(amps, omega), duty, atol=1e-12)


def test_unreachable_currents_saturate_the_duty():
    low, high = MODEL.current_limits(300.0)
    assert float(MODEL.duty_for_current(high + 1.0, 300.0)) == 1.0
    assert float(MODEL.duty_for_current(low - 1.0, 300.0)) == -1.0
    assert float(high) == pytest.approx(float(MODEL.current(1.0, 300.0)))
    assert float(low) == pytest.approx(float(MODEL.current(-1.0, 300.0)))


def test_table_lookup_inverts_g_within_interpolation_error():
    table = table_for_robot(PARAMS)
    duty = RNG.uniform(-1, 1, 20000)
    omega = RNG.uniform(-1300, 1300, 20000)
    amps = MODEL.current(duty, omega)
    inside = np.abs(amps) <= table.current_max_a
    error = np.abs(lookup_duty(table, amps, omega) - duty)[inside]
    # g^-1 is affine between the saturation edges, so bilinear interpolation is exact in every
    # cell whose four corners are unsaturated; cells cut by p = +-1 err by a fraction of a cell.
    assert error.max() < 0.02
    cell_current = 2 * table.current_max_a / (table.current_points - 1)
    cell_speed = 2 * table.speed_max_radps / (table.speed_points - 1)
    margin = (4.33 * cell_current + PARAMS.motor.back_emf_constant_v_s * cell_speed) / 14.8
    interior = (np.abs(duty) < 1 - margin)[inside]
    assert error[interior].max() < 1e-12


def test_table_lookup_is_bilinear_interpolation():
    table = build_duty_table(DIODE, 3.0, 31, 1200.0, 25)
    reference = RegularGridInterpolator((table.speeds, table.currents), table.duty)
    amps = RNG.uniform(-3.0, 3.0, 5000)
    omega = RNG.uniform(-1200.0, 1200.0, 5000)
    np.testing.assert_allclose(lookup_duty(table, amps, omega),
                               reference(np.column_stack([omega, amps])), atol=1e-12)
    # Grid points come back exactly, and the grid's edges clamp what lies outside.
    assert float(lookup_duty(table, table.currents[7], table.speeds[3])) == pytest.approx(
        table.duty[3, 7], abs=1e-14)
    assert float(lookup_duty(table, 99.0, -5000.0)) == table.duty[0, -1]
    assert lookup_duty(table, np.zeros((2, 4)), np.zeros((2, 4))).shape == (2, 4)


def test_table_values_are_saturated_duty_ratios():
    table = table_for_robot(PARAMS)
    assert table.duty.shape == (PARAMS.control.table_speed_points,
                                PARAMS.control.table_current_points)
    assert table.duty.min() == -1.0 and table.duty.max() == 1.0
    assert not table.duty.flags.writeable
    # Monotone: more current needs more duty; a faster motor needs more duty for the same current.
    assert np.all(np.diff(table.duty, axis=1) >= 0)
    assert np.all(np.diff(table.duty, axis=0) >= 0)


def test_text_form_round_trips_exactly(tmp_path):
    table = table_for_robot(PARAMS)
    text = format_table(table)
    assert f"format {TABLE_FORMAT}" in text.splitlines()
    again = parse_table(text)
    np.testing.assert_array_equal(again.duty, table.duty)
    assert (again.current_max_a, again.speed_max_radps) == (3.5, 1300.0)
    assert again.description == table.description
    path = tmp_path / "duty_table.txt"
    assert main(["--table", str(path)]) == 0
    np.testing.assert_array_equal(read_table(path).duty, table.duty)


def test_text_form_data_rows_read_as_plain_numbers():
    """What a C reader sees: after ``data``, speed_points lines of current_points numbers."""
    lines = format_table(table_for_robot(PARAMS)).splitlines()
    rows = lines[lines.index("data") + 1:]
    assert len(rows) == 53
    assert all(len(row.split(" ")) == 57 for row in rows)
    assert float(rows[26].split(" ")[28]) == pytest.approx(0.0, abs=1e-12)  # i = 0, w = 0


@pytest.mark.parametrize("text, message", [
    ("format something-else 1\n", "not a duty table"),
    (f"format {TABLE_FORMAT}\ncurrent_max_a 1.0\ndata\n", "header incomplete"),
    (f"format {TABLE_FORMAT}\ncurrent_max_a 1\ncurrent_points 2\nspeed_max_radps 1\n"
     "speed_points 2\ndata\n0 0\n", "must be 2 rows of 2"),
    (f"format {TABLE_FORMAT}\ncurrent_max_a 1\ncurrent_points 2\nspeed_max_radps 1\n"
     "speed_points 1\ndata\n0 zero\n", "bad number"),
])
def test_malformed_table_text_is_rejected(text, message):
    with pytest.raises(ValueError, match=message):
        parse_table(text)


def test_command_line_summary_and_errors(capsys):
    assert main([]) == 0
    assert "stall current 3.418 A" in capsys.readouterr().out
    assert main(["--robot", "nosuch"]) == 2
    assert "unknown robot" in capsys.readouterr().err


def test_table_needs_two_points_per_axis():
    with pytest.raises(ValueError, match="at least 2"):
        build_duty_table(MODEL, 1.0, 1, 100.0, 5)


# --- the diode freewheel model -------------------------------------------------------------------

def test_diode_model_agrees_with_the_synchronous_one_where_current_never_stops():
    omega = RNG.uniform(-1300, 1300, 5000)
    np.testing.assert_allclose(DIODE.current(np.ones(5000), omega),
                               MODEL.current(np.ones(5000), omega), rtol=1e-12)
    np.testing.assert_allclose(DIODE.current(-np.ones(5000), omega),
                               MODEL.current(-np.ones(5000), omega), rtol=1e-12)
    # Driving against the motion (plugging) conducts all period long: the same average.
    duty = RNG.uniform(0.01, 1, 5000)
    backwards = -RNG.uniform(1, 1000, 5000)
    np.testing.assert_allclose(DIODE.current(duty, backwards), MODEL.current(duty, backwards),
                               rtol=1e-12)


def test_diode_current_cannot_brake_with_forward_duty():
    duty = np.linspace(0.001, 1, 400)[:, np.newaxis]
    omega = np.linspace(0, 1100, 50)[np.newaxis, :]  # back-EMF below the battery voltage
    amps = DIODE.current(duty, omega)
    assert np.all(amps >= 0)
    assert np.all(amps >= MODEL.current(duty, omega) - 1e-12)
    assert np.all(np.diff(amps, axis=0) >= -1e-12)  # non-decreasing in the duty ratio


def test_diode_model_is_odd_and_continuous_at_the_conduction_boundary():
    duty = RNG.uniform(-1, 1, 3000)
    omega = RNG.uniform(-1300, 1300, 3000)
    np.testing.assert_allclose(DIODE.current(-duty, -omega), -DIODE.current(duty, omega),
                               atol=1e-12)
    # Along p at fixed speed, g has no jumps except at p = 0.
    fine = np.linspace(0.0005, 1, 20000)
    for speed in (100.0, 500.0, 1000.0):
        steps = np.abs(np.diff(DIODE.current(fine, speed)))
        assert steps.max() < 1e-3


def test_diode_model_tends_to_clipped_synchronous_at_high_pwm_frequency():
    fast = dataclasses.replace(DIODE, pwm_period_s=1e-9)
    duty = RNG.uniform(0.01, 1, 3000)
    omega = RNG.uniform(0, 1100, 3000)
    np.testing.assert_allclose(fast.current(duty, omega),
                               np.maximum(MODEL.current(duty, omega), 0.0), atol=1e-4)


def test_diode_model_table_inverts_g_in_current():
    table = build_duty_table(DIODE, 3.5, 141, 1300.0, 105)
    duty = RNG.uniform(-1, 1, 5000)
    omega = RNG.uniform(-1100, 1100, 5000)
    amps = DIODE.current(duty, omega)
    achieved = DIODE.current(lookup_duty(table, amps, omega), omega)
    # Near the jump at p = 0 (and where a cell straddles it) the table cannot do better than the
    # jump; elsewhere it is close.
    clear = (np.abs(duty) > 0.1) & (np.abs(amps) <= table.current_max_a)
    error = np.abs(achieved - amps)[clear]
    assert np.median(error) < 1e-3
    assert np.percentile(error, 95) < 0.05


# --- mechanics ------------------------------------------------------------------------------------

def test_wheel_force_through_gear_and_radius_and_traction():
    omega = 200.0
    amps = float(MODEL.current(0.3, omega))
    expected = 0.9 * 7.916 * (0.0132 * amps - 0.0132 * 0.046) / 0.0305
    assert float(MODEL.wheel_force(0.3, omega)) == pytest.approx(expected)
    assert float(MODEL.wheel_force(1.0, 0.0)) == pytest.approx(PARAMS.wheel_traction_force_n)
    assert float(MODEL.wheel_force(-1.0, 0.0)) == pytest.approx(-PARAMS.wheel_traction_force_n)
    # Friction opposes motion and fades out at standstill.
    assert float(MODEL.motor_torque(0.0, 100.0)) == pytest.approx(-0.0132 * 0.046)
    assert float(MODEL.motor_torque(0.0, 0.0)) == 0.0


def test_wheel_speed_conversions_are_eq4():
    assert float(MODEL.wheel_speed_from_motor_omega(7.916)) == pytest.approx(0.0305)
    assert float(MODEL.motor_omega_from_wheel_speed(
        MODEL.wheel_speed_from_motor_omega(123.0))) == pytest.approx(123.0)


def test_duty_table_grid_properties():
    table = DutyTable(2.0, 100.0, np.zeros((5, 9)))
    np.testing.assert_allclose(table.currents, np.linspace(-2, 2, 9))
    np.testing.assert_allclose(table.speeds, np.linspace(-100, 100, 5))
