"""The C firmware's configuration (``kfw_config`` in ``kickoff_fw.h``) from robot parameters.

One mapping, used twice: :mod:`firmware.generate` writes it as C source for the robot's built-in
configuration, and :mod:`firmware.binding` fills the struct at run time for any robot type, so the
simulator's firmware always runs with the parameters it is given.
"""

from __future__ import annotations

import math

import numpy as np

from firmware.motor import DutyTable, table_for_robot
from framework.world.robot import RobotParameters

# Order and names of the scalar fields of kfw_config (kickoff_fw.h), without the table.
SCALAR_FIELDS: tuple[str, ...] = (
    "alpha_rad", "beta_rad", "distance_m", "wheel_radius_m", "reduction_ratio",
    "mass_kg", "inertia_kgm2",
    "torque_constant_nm_per_a", "back_emf_constant_v_s", "resistance_ohm", "battery_voltage_v",
    "no_load_current_a", "traction_force_n", "gyro_range_radps",
)
ARRAY_FIELDS: tuple[str, ...] = ("kp_per_s", "ki_per_s2", "integrator_limit")
TAIL_FIELDS: tuple[str, ...] = ("wheel_friction_n", "friction_epsilon_mps", "voltage_headroom",
                                "curve_traction_fraction", "control_period_s")
# The kicker's fields at the end of kfw_config, after the table (float, uint32, uint32, uint8).
KICKER_FIELDS: tuple[str, ...] = ("kick_top_speed_mps", "kick_full_energy_uj",
                                  "kick_charge_uj_per_tick", "kick_power_levels")


def kicker_values(params: RobotParameters) -> dict[str, float | int]:
    """The kicker's numbers of ``kfw_config``: energies in whole microjoules, so that the C
    firmware and :mod:`firmware.kicker` count the same charge exactly (63.36 J = 63360000 uJ,
    31.68 W x 2 ms = 63360 uJ a control period, 1000 periods from empty to full)."""
    kicker = params.kicker
    return {
        "kick_top_speed_mps": kicker.top_speed_mps,
        "kick_full_energy_uj": round(kicker.full_energy_j * 1e6),
        "kick_charge_uj_per_tick": round(kicker.charge_power_w
                                         * params.control.control_period_s * 1e6),
        "kick_power_levels": kicker.power_levels,
    }


def failsafe_ticks(params: RobotParameters) -> int:
    """The fail-safe timeout in whole control periods (100 ms / 2 ms = 50).

    ``ControlLaw`` stops a robot when ``last_command_s <= now_s - timeout``; with both times on the
    tick grid that is ``ticks since the command >= timeout / dt``, i.e. ``ceil(timeout / dt)``.
    The small tolerance keeps 0.1 / 0.002 = 50.000000000000001 at 50.
    """
    control = params.control
    return max(1, math.ceil(control.failsafe_timeout_s / control.control_period_s - 1e-9))


def config_values(params: RobotParameters) -> dict[str, float | int | tuple[float, ...]]:
    """The numbers of ``kfw_config`` for robot ``params`` (SI units), without the duty table."""
    wheels, body, motor, control = params.wheels, params.body, params.motor, params.control
    return {
        "alpha_rad": wheels.alpha_rad,
        "beta_rad": wheels.beta_rad,
        "distance_m": wheels.distance_m,
        "wheel_radius_m": wheels.radius_m,
        "reduction_ratio": wheels.reduction_ratio,
        "mass_kg": body.mass_kg,
        "inertia_kgm2": body.moment_of_inertia_kgm2,
        "torque_constant_nm_per_a": motor.torque_constant_nm_per_a,
        "back_emf_constant_v_s": motor.back_emf_constant_v_s,
        "resistance_ohm": motor.terminal_resistance_ohm,
        "battery_voltage_v": params.electronics.battery_voltage_v,
        "no_load_current_a": motor.no_load_current_a,
        "traction_force_n": params.wheel_traction_force_n,
        "gyro_range_radps": params.sensors.gyro_range_radps,
        "kp_per_s": (control.kp_x_per_s, control.kp_y_per_s, control.kp_theta_per_s),
        "ki_per_s2": (control.ki_x_per_s2, control.ki_y_per_s2, control.ki_theta_per_s2),
        "integrator_limit": (control.integrator_limit_mps2, control.integrator_limit_mps2,
                             control.integrator_limit_radps2),
        "wheel_friction_n": control.wheel_friction_n,
        "friction_epsilon_mps": control.friction_epsilon_mps,
        "voltage_headroom": control.voltage_headroom,
        "curve_traction_fraction": control.curve_traction_fraction,
        "control_period_s": control.control_period_s,
        "failsafe_ticks": failsafe_ticks(params),
        **kicker_values(params),
    }


def duty_table(params: RobotParameters) -> DutyTable:
    """The g^-1 table (Eq. 14) the firmware of ``params`` embeds
    (:func:`firmware.motor.table_for_robot`)."""
    return table_for_robot(params)


def table_as_float32(table: DutyTable) -> np.ndarray:
    """The table's duty ratios as a C-contiguous float32 array, row-major (rows = speeds)."""
    return np.ascontiguousarray(table.duty, dtype=np.float32)
