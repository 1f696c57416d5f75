"""Robot parameters: the one source of truth for every physical and control constant of a robot.

The numbers live in ``robot.toml`` next to this module, one table per robot type (the default is
``odens2010``, the seed paper's robot); every value there carries a comment saying where it comes
from. This module turns a table into a frozen :class:`RobotParameters`, grouped the way the TOML
file is: body, wheels, motor, electronics, sensors, control, kicker and dribbler.

Frames and signs: the robot frame has +Xr towards the flat front, +Yr to the robot's left and angles
counter-clockwise positive, as in :mod:`framework.world.state`. The geometry angles follow the
seed's Fig. 5 definitions (``alpha`` from +Xr to the front wheel axes, ``beta`` from -Xr to the rear
wheel axes); ``docs/control.md`` has the picture.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from framework.world.field import builtin_table
from framework.world.timing import FRAME_PERIOD_S

_ROBOT_FILE = Path(__file__).with_name("robot.toml")

_RPM_TO_RADPS = math.tau / 60.0
FREEWHEEL_MODES: tuple[str, ...] = ("synchronous", "diode")
"""The H-bridge off-phase models :mod:`firmware.motor` knows (see ``robot.toml``)."""


@dataclass(frozen=True)
class BodyParameters:
    """Rigid body of the robot (seed Table 1). Lengths in m, mass in kg, inertia in kg m^2."""

    mass_kg: float
    diameter_m: float
    length_m: float
    height_m: float
    moment_of_inertia_kgm2: float

    @property
    def radius_m(self) -> float:
        """Radius of the round part of the body."""
        return self.diameter_m / 2.0

    @property
    def front_offset_m(self) -> float:
        """Distance from the centre to the flat front (length minus radius): 0.075 m by default."""
        return self.length_m - self.radius_m


@dataclass(frozen=True)
class WheelParameters:
    """Wheel layout and drive train.

    Attributes:
        count: number of wheels; the control law (Eq. 2) needs exactly 4.
        radius_m: wheel radius r (Eqs. 4, 13).
        reduction_ratio: gear reduction N from motor shaft to wheel (Eqs. 4, 13).
        alpha_deg: angle of the front wheel axes from the front direction +Xr (seed Fig. 5).
        beta_deg: angle of the rear wheel axes from the rear direction -Xr (seed Fig. 5).
        distance_m: L, the distance from the centre to each wheel's contact point.
        gear_efficiency: fraction of motor torque that reaches the wheel.
        traction_coefficient: wheel-floor friction coefficient; caps each wheel's force at
            ``traction_coefficient * mass * g / count``.
    """

    count: int
    radius_m: float
    reduction_ratio: float
    alpha_deg: float
    beta_deg: float
    distance_m: float
    gear_efficiency: float
    traction_coefficient: float

    @property
    def alpha_rad(self) -> float:
        """``alpha_deg`` in radians."""
        return math.radians(self.alpha_deg)

    @property
    def beta_rad(self) -> float:
        """``beta_deg`` in radians."""
        return math.radians(self.beta_deg)


@dataclass(frozen=True)
class MotorParameters:
    """Datasheet values of the drive motor at its nominal voltage (datasheet units in the names).

    Attributes:
        model: the motor's name and order number.
        nominal_voltage_v: the voltage the datasheet's values refer to.
        no_load_speed_rpm: shaft speed with no load at the nominal voltage.
        no_load_current_a: current with no load (friction), I0.
        nominal_speed_rpm: speed at the maximum continuous torque.
        stall_torque_nm: torque with the shaft held at the nominal voltage.
        stall_current_a: current with the shaft held at the nominal voltage.
        terminal_resistance_ohm: R.
        terminal_inductance_h: L of the winding.
        torque_constant_nm_per_a: K_t (Eq. 13).
        speed_constant_rpm_per_v: k_n, no-load speed per volt of an ideal motor.
        rotor_inertia_kgm2: rotor moment of inertia.
    """

    model: str
    nominal_voltage_v: float
    no_load_speed_rpm: float
    no_load_current_a: float
    nominal_speed_rpm: float
    stall_torque_nm: float
    stall_current_a: float
    terminal_resistance_ohm: float
    terminal_inductance_h: float
    torque_constant_nm_per_a: float
    speed_constant_rpm_per_v: float
    rotor_inertia_kgm2: float

    @property
    def speed_constant_radps_per_v(self) -> float:
        """The speed constant in (rad/s)/V."""
        return self.speed_constant_rpm_per_v * _RPM_TO_RADPS

    @property
    def back_emf_constant_v_s(self) -> float:
        """k_e in V/(rad/s): the inverse of the speed constant."""
        return 1.0 / self.speed_constant_radps_per_v

    @property
    def electrical_time_constant_s(self) -> float:
        """L / R of the winding."""
        return self.terminal_inductance_h / self.terminal_resistance_ohm


@dataclass(frozen=True)
class ElectronicsParameters:
    """Motor supply and H-bridge. ``freewheel`` is one of :data:`FREEWHEEL_MODES`."""

    battery_voltage_v: float
    pwm_frequency_hz: float
    freewheel: str


@dataclass(frozen=True)
class SensorParameters:
    """On-board sensors: the yaw-rate gyro's measuring range in rad/s."""

    gyro_range_radps: float


@dataclass(frozen=True)
class ControlParameters:
    """Timing, gains and limits of the firmware control law (:mod:`sim.control`).

    Gains: ``kp_*`` in 1/s and ``ki_*`` in 1/s^2 for Eqs. 6-8. ``wheel_friction_n`` is the
    Coulomb friction force of one wheel from which the gammas of Eqs. 9-11 are computed
    (:func:`sim.control.friction_compensation`), its sign smoothed over ``friction_epsilon_mps``
    of contact speed. ``voltage_headroom`` is the fraction of the battery voltage kept in reserve
    at top speed; ``curve_traction_fraction`` the fraction of each wheel's traction force the
    steady force of a commanded curve may use (:func:`sim.control.grip_limit_command`). The
    ``table_*`` keys set the grid of the g^-1 table of Eq. 14.
    """

    control_period_s: float
    failsafe_timeout_s: float
    kp_x_per_s: float
    ki_x_per_s2: float
    kp_y_per_s: float
    ki_y_per_s2: float
    kp_theta_per_s: float
    ki_theta_per_s2: float
    integrator_limit_mps2: float
    integrator_limit_radps2: float
    wheel_friction_n: float
    friction_epsilon_mps: float
    voltage_headroom: float
    curve_traction_fraction: float
    table_current_max_a: float
    table_current_points: int
    table_speed_max_radps: float
    table_speed_points: int

    @property
    def radio_period_s(self) -> float:
        """Period of the communication task: one radio packet a frame (16.7 ms, seed section 3.2;
        the frame rate is :data:`framework.world.timing.FRAME_PERIOD_S`)."""
        return FRAME_PERIOD_S


@dataclass(frozen=True)
class KickerParameters:
    """Solenoid kicker: a capacitor charged to ``solenoid_voltage_v`` by a constant-power charger.

    ``top_speed_mps`` is the ball speed of a full-power kick from a full capacitor; a kick of
    power ``k`` (of ``power_levels``) draws ``(k / power_levels)^2`` of the full energy, so the
    ball leaves at ``k / power_levels`` of the top speed (:mod:`firmware.kicker`).
    """

    top_speed_mps: float
    power_levels: int
    solenoids: int
    solenoid_voltage_v: float
    capacitance_f: float
    charge_time_s: float

    @property
    def full_energy_j(self) -> float:
        """Energy of the charged capacitor, E = C U^2 / 2 (63.36 J for 2200 uF at 240 V)."""
        return 0.5 * self.capacitance_f * self.solenoid_voltage_v ** 2

    @property
    def charge_power_w(self) -> float:
        """The charger's constant power, full energy over the charge time of an empty bank."""
        return self.full_energy_j / self.charge_time_s


@dataclass(frozen=True)
class DribblerParameters:
    """Dribbler bar: radius and length (m), bar speed (rad/s) for each dribble mode 0-3."""

    radius_m: float
    length_m: float
    mode_speeds_radps: tuple[float, ...]


@dataclass(frozen=True)
class RobotParameters:
    """Everything physical about one robot type, loaded from ``robot.toml``."""

    name: str
    description: str
    body: BodyParameters
    wheels: WheelParameters
    motor: MotorParameters
    electronics: ElectronicsParameters
    sensors: SensorParameters
    control: ControlParameters
    kicker: KickerParameters
    dribbler: DribblerParameters

    @property
    def wheel_traction_force_n(self) -> float:
        """Largest force one wheel can push with before it slips (even weight on the wheels)."""
        weight = self.body.mass_kg * 9.80665
        return self.wheels.traction_coefficient * weight / self.wheels.count

    @classmethod
    def from_table(cls, name: str, table: dict[str, Any]) -> RobotParameters:
        """Build the parameters from one TOML table; a missing or unknown key is a clear error."""
        where = f"robot table [{name}]"
        _check_keys(where, table, {"description", *_GROUPS})
        values: dict[str, Any] = {"name": name, "description": str(table["description"])}
        for group, group_cls in _GROUPS.items():
            sub = table[group]
            if not isinstance(sub, dict):
                raise ValueError(f"{where}: [{name}.{group}] must be a table")
            values[group] = _build_group(f"[{name}.{group}]", group_cls, sub)
        params = cls(**values)
        _validate(params)
        return params


_GROUPS: dict[str, type] = {
    "body": BodyParameters,
    "wheels": WheelParameters,
    "motor": MotorParameters,
    "electronics": ElectronicsParameters,
    "sensors": SensorParameters,
    "control": ControlParameters,
    "kicker": KickerParameters,
    "dribbler": DribblerParameters,
}

_INTEGER_KEYS = {"count", "table_current_points", "table_speed_points", "power_levels",
                 "solenoids"}
_STRING_KEYS = {"model", "freewheel"}


def _check_keys(where: str, table: dict[str, Any], names: set[str]) -> None:
    missing = sorted(names - table.keys())
    unknown = sorted(table.keys() - names)
    if missing or unknown:
        raise ValueError(
            f"{where}: missing keys {missing}, unknown keys {unknown}; "
            f"every key of framework/world/robot.toml must be given")


def _build_group(where: str, group_cls: type, table: dict[str, Any]) -> Any:
    names = {f.name for f in dataclasses.fields(group_cls)}
    _check_keys(where, table, names)
    values: dict[str, Any] = {}
    for key in names:
        raw = table[key]
        if key in _STRING_KEYS:
            if not isinstance(raw, str):
                raise ValueError(f"{where}: {key} must be a string, not {raw!r}")
            values[key] = raw
        elif key in _INTEGER_KEYS:
            if isinstance(raw, bool) or not isinstance(raw, int):
                raise ValueError(f"{where}: {key} must be an integer, not {raw!r}")
            values[key] = raw
        elif key == "mode_speeds_radps":
            if not isinstance(raw, list) or not all(_is_number(v) for v in raw):
                raise ValueError(f"{where}: {key} must be a list of numbers, not {raw!r}")
            values[key] = tuple(float(v) for v in raw)
        else:
            if not _is_number(raw):
                raise ValueError(f"{where}: {key} must be a number, not {raw!r}")
            values[key] = float(raw)
    return group_cls(**values)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _validate(params: RobotParameters) -> None:
    """Reject values the models cannot work with, naming the key."""
    where = f"robot table [{params.name}]"
    positive = {
        "body.mass_kg": params.body.mass_kg,
        "body.diameter_m": params.body.diameter_m,
        "body.moment_of_inertia_kgm2": params.body.moment_of_inertia_kgm2,
        "wheels.radius_m": params.wheels.radius_m,
        "wheels.reduction_ratio": params.wheels.reduction_ratio,
        "wheels.distance_m": params.wheels.distance_m,
        "motor.terminal_resistance_ohm": params.motor.terminal_resistance_ohm,
        "motor.terminal_inductance_h": params.motor.terminal_inductance_h,
        "motor.torque_constant_nm_per_a": params.motor.torque_constant_nm_per_a,
        "motor.speed_constant_rpm_per_v": params.motor.speed_constant_rpm_per_v,
        "motor.rotor_inertia_kgm2": params.motor.rotor_inertia_kgm2,
        "electronics.battery_voltage_v": params.electronics.battery_voltage_v,
        "electronics.pwm_frequency_hz": params.electronics.pwm_frequency_hz,
        "sensors.gyro_range_radps": params.sensors.gyro_range_radps,
        "control.control_period_s": params.control.control_period_s,
        "control.failsafe_timeout_s": params.control.failsafe_timeout_s,
        "control.table_current_max_a": params.control.table_current_max_a,
        "control.table_speed_max_radps": params.control.table_speed_max_radps,
        "kicker.top_speed_mps": params.kicker.top_speed_mps,
    }
    for key, value in positive.items():
        if value <= 0.0:
            raise ValueError(f"{where}: {key} must be positive, not {value}")
    if params.wheels.count != 4:
        raise ValueError(f"{where}: wheels.count must be 4 (Eq. 2 has four rows), "
                         f"not {params.wheels.count}")
    for key in ("alpha_deg", "beta_deg"):
        angle = getattr(params.wheels, key)
        if not 0.0 < angle < 90.0:
            raise ValueError(f"{where}: wheels.{key} must lie strictly between 0 and 90, "
                             f"not {angle}")
    for key in ("gear_efficiency", "traction_coefficient"):
        value = getattr(params.wheels, key)
        if not 0.0 < value <= (1.0 if key == "gear_efficiency" else 2.0):
            raise ValueError(f"{where}: wheels.{key} out of range: {value}")
    if params.electronics.freewheel not in FREEWHEEL_MODES:
        hint = difflib.get_close_matches(params.electronics.freewheel, FREEWHEEL_MODES, n=1)
        suggestion = f" Did you mean {hint[0]!r}?" if hint else ""
        raise ValueError(f"{where}: electronics.freewheel must be one of {FREEWHEEL_MODES}, "
                         f"not {params.electronics.freewheel!r}.{suggestion}")
    control = params.control
    for key in ("kp_x_per_s", "ki_x_per_s2", "kp_y_per_s", "ki_y_per_s2", "kp_theta_per_s",
                "ki_theta_per_s2", "integrator_limit_mps2", "integrator_limit_radps2",
                "wheel_friction_n"):
        if getattr(control, key) < 0.0:
            raise ValueError(f"{where}: control.{key} must not be negative")
    if control.friction_epsilon_mps <= 0.0:
        raise ValueError(f"{where}: control.friction_epsilon_mps must be positive")
    if not 0.0 <= control.voltage_headroom < 0.5:
        raise ValueError(f"{where}: control.voltage_headroom must lie in [0, 0.5)")
    if not 0.0 < control.curve_traction_fraction <= 1.0:
        raise ValueError(f"{where}: control.curve_traction_fraction must lie in (0, 1]")
    kicker = params.kicker
    for key in ("top_speed_mps", "solenoid_voltage_v", "capacitance_f", "charge_time_s"):
        if not getattr(kicker, key) > 0.0:
            raise ValueError(f"{where}: kicker.{key} must be positive")
    if kicker.power_levels < 1:
        raise ValueError(f"{where}: kicker.power_levels must be at least 1")
    for key in ("table_current_points", "table_speed_points"):
        if getattr(control, key) < 3:
            raise ValueError(f"{where}: control.{key} must be at least 3")
    if len(params.dribbler.mode_speeds_radps) != 4:
        raise ValueError(f"{where}: dribbler.mode_speeds_radps needs one speed per dribble "
                         f"mode 0-3")


@cache
def _builtin_tables() -> dict[str, dict[str, Any]]:
    with _ROBOT_FILE.open("rb") as handle:
        return tomllib.load(handle)


ROBOT_NAMES: tuple[str, ...] = tuple(_builtin_tables())


@cache
def robot_by_name(name: str = "odens2010") -> RobotParameters:
    """Return a built-in robot type's parameters (``odens2010``, the default)."""
    return RobotParameters.from_table(name, builtin_table(_builtin_tables(), name, "robot"))


def load_robot(path: Path, name: str) -> RobotParameters:
    """Load robot type ``name`` from a user's TOML file laid out like ``robot.toml``."""
    with Path(path).open("rb") as handle:
        tables = tomllib.load(handle)
    if name not in tables:
        raise KeyError(f"{path}: no table [{name}]; tables present: {', '.join(tables)}")
    return RobotParameters.from_table(name, tables[name])
