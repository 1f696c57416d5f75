"""DC motor and PWM drive model, and the g^-1(i, omega) duty-ratio table of the seed's Eq. 14.

The seed (section 3.2) drives each wheel's maxon RE-max 24 with PWM and says "the current i can be
represented as a function of the duty ratio p and the angular velocity omega, i = g(p, omega), based
on model of electrical circuit. The program has a numerical table of inverse of this function."
This module is that model, the table generator, and the table lookup the firmware performs.

Model (``docs/control.md``, "Motor model"):

* The H-bridge applies the battery voltage ``V`` with sign ``sign(p)`` for the fraction ``|p|`` of
  each PWM period and freewheels for the rest; ``p`` is the duty ratio in [-1, 1].
* The winding is a resistance R in series with the inductance L and the back-EMF ``k_e * omega``.
  The electrical time constant L/R (55 us) is far below the 2 ms control period, so the model gives
  the average current of the periodic steady state of one PWM period at constant speed.
* ``"synchronous"`` freewheeling shorts the motor through switches that conduct both ways, so the
  current may reverse during the off phase; the inductor's average voltage over a period is zero,
  hence exactly ``i = (p V - k_e omega) / R`` (average terminal voltage ``p V``), independent of L
  and of the PWM frequency.
* ``"diode"`` freewheeling (slow decay through a diode) cannot reverse the current in the off
  phase; at light load the current reaches zero before the period ends (discontinuous conduction)
  and ``g`` bends towards zero: ``i = (p V - k_e omega * delta) / R`` with ``delta`` the conducting
  fraction of the period. This is the kind of curve the seed's Fig. 7 shows, and why a table is
  used rather than a formula.
* Torque ``K_t i`` minus the Coulomb friction ``K_t I0`` (I0 = no-load current); through the gear
  (ratio N, efficiency eta) to the wheel, and at the contact point ``f = eta N tau / r``, limited by
  traction.

Every angular velocity here (``omega``) is the motor shaft's, in rad/s: the seed's Eq. 4
``v_j = r omega_j / N`` and Eq. 14 use the speed the encoder on the motor measures, the wheel
turning N times slower. Use :func:`motor_omega_from_wheel_speed` to convert.

Run ``python -m firmware.motor --table OUT`` to write the table in the language-neutral text form
that the C firmware embeds (format described in :func:`format_table`).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from functools import cache, cached_property
from pathlib import Path

import numpy as np

from framework.world.robot import RobotParameters, load_robot, robot_by_name

TABLE_FORMAT = "kickoff-duty-table 1"
"""First header value of a table file; bump the number when the layout changes."""

# Below this motor speed (rad/s) Coulomb friction fades linearly to zero, so a motor at rest with
# no current stays at rest instead of chattering (0.5 rad/s is 5 rpm, far below anything driven).
_FRICTION_SPEED_EPS_RADPS = 0.5
_BISECTION_STEPS = 60


@dataclass(frozen=True)
class MotorModel:
    """One wheel's drive: PWM bridge, DC motor, gear and wheel, with SI parameters.

    Build it with :meth:`from_parameters`. All methods take numpy arrays (or scalars) of any
    matching shape and work element-wise.

    Attributes:
        battery_voltage_v: V, the bridge's supply.
        resistance_ohm: R, terminal resistance.
        inductance_h: L, terminal inductance (used by the ``"diode"`` model only).
        torque_constant_nm_per_a: K_t.
        back_emf_constant_v_s: k_e, V per rad/s of the motor shaft.
        no_load_current_a: I0; the Coulomb friction torque is K_t * I0.
        pwm_period_s: one PWM period.
        freewheel: ``"synchronous"`` or ``"diode"``.
        reduction_ratio: N, motor turns per wheel turn.
        gear_efficiency: eta, fraction of motor torque reaching the wheel.
        wheel_radius_m: r.
        traction_force_n: largest contact force before the wheel slips.
        rotor_inertia_kgm2: the rotor's moment of inertia (for plants that model it).
    """

    battery_voltage_v: float
    resistance_ohm: float
    inductance_h: float
    torque_constant_nm_per_a: float
    back_emf_constant_v_s: float
    no_load_current_a: float
    pwm_period_s: float
    freewheel: str
    reduction_ratio: float
    gear_efficiency: float
    wheel_radius_m: float
    traction_force_n: float
    rotor_inertia_kgm2: float

    @classmethod
    def from_parameters(cls, params: RobotParameters) -> MotorModel:
        """The drive model of one wheel of the robot ``params`` describes."""
        motor = params.motor
        return cls(
            battery_voltage_v=params.electronics.battery_voltage_v,
            resistance_ohm=motor.terminal_resistance_ohm,
            inductance_h=motor.terminal_inductance_h,
            torque_constant_nm_per_a=motor.torque_constant_nm_per_a,
            back_emf_constant_v_s=motor.back_emf_constant_v_s,
            no_load_current_a=motor.no_load_current_a,
            pwm_period_s=1.0 / params.electronics.pwm_frequency_hz,
            freewheel=params.electronics.freewheel,
            reduction_ratio=params.wheels.reduction_ratio,
            gear_efficiency=params.wheels.gear_efficiency,
            wheel_radius_m=params.wheels.radius_m,
            traction_force_n=params.wheel_traction_force_n,
            rotor_inertia_kgm2=motor.rotor_inertia_kgm2,
        )

    # --- electrical: g(p, omega) and its inverse (Eq. 14) -------------------------------------

    def current(self, duty: np.ndarray | float, omega: np.ndarray | float) -> np.ndarray:
        """Average motor current i = g(p, omega) of the seed's Eq. 14.

        Args:
            duty: PWM duty ratio p; values outside [-1, 1] are clipped (the bridge cannot do more).
            omega: motor shaft angular velocity, rad/s.

        Returns:
            Average current over a PWM period in A, positive when it drives positive torque.
        """
        p = np.clip(np.asarray(duty, dtype=float), -1.0, 1.0)
        w = np.asarray(omega, dtype=float)
        if self.freewheel == "diode":
            return self._current_diode(p, w)
        return (p * self.battery_voltage_v - self.back_emf_constant_v_s * w) / self.resistance_ohm

    def _current_diode(self, p: np.ndarray, w: np.ndarray) -> np.ndarray:
        # Solve for the drive direction s = sign(p) and mirror back: g(-p, -w) = -g(p, w).
        volts, ohms = self.battery_voltage_v, self.resistance_ohm
        tau, period = self.inductance_h / ohms, self.pwm_period_s
        sign = np.where(p < 0.0, -1.0, 1.0)
        mag = np.abs(p)
        emf = sign * self.back_emf_constant_v_s * w  # back-EMF opposing the drive direction
        # Current at the end of the on phase when the period starts at zero current.
        peak = (volts - emf) / ohms * -np.expm1(-mag * period / tau)
        with np.errstate(divide="ignore", invalid="ignore"):
            # Off phase: the shorted winding decays towards -emf/R and stops at zero after t_zero.
            t_zero = tau * np.log1p(peak * ohms / emf)
        conducting = np.where(emf > 0.0, np.minimum(1.0, mag + t_zero / period), 1.0)
        conducting = np.where(np.isfinite(conducting), conducting, 1.0)
        amps = (mag * volts - emf * conducting) / ohms
        # Overdriven (back-EMF above the battery): the bridge's diodes return current to the supply
        # in both phases, so the full battery voltage is applied whatever the duty ratio.
        amps = np.where(emf >= volts, (volts - emf) / ohms, amps)
        # p == 0 opens every switch: current flows only if |emf| exceeds the battery.
        open_amps = -np.sign(emf) * np.maximum(np.abs(emf) - volts, 0.0) / ohms
        amps = np.where(mag == 0.0, open_amps, amps)
        return sign * amps

    def current_limits(self, omega: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """The currents at full reverse and full forward duty, g(-1, omega) and g(1, omega).

        At |p| = 1 the bridge never freewheels, so both freewheel models agree here.
        """
        w = np.asarray(omega, dtype=float)
        emf = self.back_emf_constant_v_s * w
        return ((-self.battery_voltage_v - emf) / self.resistance_ohm,
                (self.battery_voltage_v - emf) / self.resistance_ohm)

    def duty_for_current(self, current: np.ndarray | float,
                         omega: np.ndarray | float) -> np.ndarray:
        """Exact inverse p = g^-1(i, omega), saturated to [-1, 1] (Eq. 14 without the table).

        ``g`` is non-decreasing in p, so the inverse is well defined; a current ``g`` cannot reach
        maps to the duty ratio of the nearest reachable one on the saturated side. For the
        ``"diode"`` model, whose ``g`` jumps at p = 0 when the motor turns, currents inside the jump
        map to a duty ratio at the jump (close to 0).

        Args:
            current: wanted average motor current, A.
            omega: motor shaft angular velocity, rad/s.
        """
        i = np.asarray(current, dtype=float)
        w = np.asarray(omega, dtype=float)
        if self.freewheel != "diode":
            duty = ((self.resistance_ohm * i + self.back_emf_constant_v_s * w)
                    / self.battery_voltage_v)
            return np.clip(duty, -1.0, 1.0)
        i, w = np.broadcast_arrays(i, w)
        low = np.full(i.shape, -1.0)
        high = np.full(i.shape, 1.0)
        for _ in range(_BISECTION_STEPS):
            mid = 0.5 * (low + high)
            above = self.current(mid, w) >= i
            high = np.where(above, mid, high)
            low = np.where(above, low, mid)
        return 0.5 * (low + high)

    # --- mechanical ----------------------------------------------------------------------------

    def motor_torque(self, current: np.ndarray | float,
                     omega: np.ndarray | float) -> np.ndarray:
        """Shaft torque in N m: K_t i minus Coulomb friction K_t I0 against the motion."""
        w = np.asarray(omega, dtype=float)
        friction = self.torque_constant_nm_per_a * self.no_load_current_a
        against = np.clip(w / _FRICTION_SPEED_EPS_RADPS, -1.0, 1.0)
        return self.torque_constant_nm_per_a * np.asarray(current, dtype=float) - friction * against

    def wheel_force(self, duty: np.ndarray | float, omega: np.ndarray | float) -> np.ndarray:
        """Force at the wheel's contact point along its rolling direction, N.

        ``f = eta N tau / r`` with the torque of :meth:`motor_torque` at the current of
        :meth:`current`, clipped to the traction limit (the wheel slips beyond it). The gear
        efficiency is applied the same way whether the motor drives or brakes (a simplification).

        Args:
            duty: PWM duty ratio in [-1, 1].
            omega: motor shaft angular velocity, rad/s.
        """
        torque = self.motor_torque(self.current(duty, omega), omega)
        force = self.gear_efficiency * self.reduction_ratio * torque / self.wheel_radius_m
        return np.clip(force, -self.traction_force_n, self.traction_force_n)

    def no_load_speed(self, voltage: float | None = None) -> float:
        """Motor shaft speed in rad/s at full duty with only the motor's own friction as load."""
        volts = self.battery_voltage_v if voltage is None else voltage
        return (volts - self.resistance_ohm * self.no_load_current_a) / self.back_emf_constant_v_s

    def stall_current(self, voltage: float | None = None) -> float:
        """Current in A with the shaft held at full duty: V / R."""
        volts = self.battery_voltage_v if voltage is None else voltage
        return volts / self.resistance_ohm

    def stall_torque(self, voltage: float | None = None) -> float:
        """Torque in N m with the shaft held at full duty: K_t V / R."""
        return self.torque_constant_nm_per_a * self.stall_current(voltage)

    def wheel_speed_from_motor_omega(self, omega: np.ndarray | float) -> np.ndarray:
        """Contact-point speed v = r omega / N of the seed's Eq. 4, m/s."""
        return self.wheel_radius_m * np.asarray(omega, dtype=float) / self.reduction_ratio

    def motor_omega_from_wheel_speed(self, speed: np.ndarray | float) -> np.ndarray:
        """Motor shaft angular velocity omega = N v / r for a contact-point speed v, rad/s."""
        return self.reduction_ratio * np.asarray(speed, dtype=float) / self.wheel_radius_m


# --- the g^-1 table (Eq. 14) -------------------------------------------------------------------

@dataclass(frozen=True)
class DutyTable:
    """A uniform grid of p = g^-1(i, omega), the table the firmware looks up (Eq. 14).

    Row k holds motor speed ``omega_k = -speed_max + k * speed_step``, column j current
    ``i_j = -current_max + j * current_step``; both grids are symmetric and include their ends.

    Attributes:
        current_max_a: the grid spans [-current_max_a, current_max_a] in A.
        speed_max_radps: the grid spans [-speed_max_radps, speed_max_radps] of motor shaft speed.
        duty: array of shape (speed points, current points), values in [-1, 1], read-only.
        description: one line saying what the table was generated from.
    """

    current_max_a: float
    speed_max_radps: float
    duty: np.ndarray
    description: str = ""

    @property
    def current_points(self) -> int:
        """Number of grid columns (currents)."""
        return int(self.duty.shape[1])

    @property
    def speed_points(self) -> int:
        """Number of grid rows (motor speeds)."""
        return int(self.duty.shape[0])

    @property
    def currents(self) -> np.ndarray:
        """The grid's currents, A."""
        return np.linspace(-self.current_max_a, self.current_max_a, self.current_points)

    @property
    def speeds(self) -> np.ndarray:
        """The grid's motor speeds, rad/s."""
        return np.linspace(-self.speed_max_radps, self.speed_max_radps, self.speed_points)

    @cached_property
    def _current_scale(self) -> float:
        return (self.current_points - 1) / (2.0 * self.current_max_a)

    @cached_property
    def _speed_scale(self) -> float:
        return (self.speed_points - 1) / (2.0 * self.speed_max_radps)

    @cached_property
    def _cell_coefficients(self) -> np.ndarray:
        # Shape (4, cells), cells row-major over speed then current: p00, p01 - p00, p10 - p00
        # and p11 - p10 - p01 + p00, so a look-up is one gather of four numbers per point.
        p = self.duty
        p00, p01, p10, p11 = p[:-1, :-1], p[:-1, 1:], p[1:, :-1], p[1:, 1:]
        cells = np.stack([p00, p01 - p00, p10 - p00, p11 - p10 - p01 + p00])
        return np.ascontiguousarray(cells.reshape(4, -1))


def build_duty_table(model: MotorModel, current_max_a: float, current_points: int,
                     speed_max_radps: float, speed_points: int,
                     description: str = "") -> DutyTable:
    """Tabulate the exact g^-1 of ``model`` on a uniform grid, saturated to [-1, 1].

    Args:
        model: the drive whose g (Eq. 14) is inverted.
        current_max_a: the grid spans currents in [-current_max_a, current_max_a] A.
        current_points: number of currents (columns), at least 2.
        speed_max_radps: the grid spans motor speeds in [-speed_max_radps, speed_max_radps].
        speed_points: number of speeds (rows), at least 2.
        description: stored with the table and written into its file.
    """
    if current_points < 2 or speed_points < 2:
        raise ValueError("a duty table needs at least 2 points along each axis")
    currents = np.linspace(-current_max_a, current_max_a, current_points)
    speeds = np.linspace(-speed_max_radps, speed_max_radps, speed_points)
    duty = model.duty_for_current(currents[np.newaxis, :], speeds[:, np.newaxis])
    duty = np.ascontiguousarray(duty, dtype=float)
    duty.setflags(write=False)
    return DutyTable(float(current_max_a), float(speed_max_radps), duty, description)


def table_for_robot(params: RobotParameters) -> DutyTable:
    """The table the firmware of robot ``params`` embeds, on the grid ``robot.toml`` sets."""
    control = params.control
    return build_duty_table(
        MotorModel.from_parameters(params),
        control.table_current_max_a, control.table_current_points,
        control.table_speed_max_radps, control.table_speed_points,
        description=(f"robot {params.name}, {params.motor.model}, "
                     f"{params.electronics.battery_voltage_v:g} V, "
                     f"freewheel {params.electronics.freewheel}"))


def lookup_duty(table: DutyTable, current: np.ndarray | float,
                omega: np.ndarray | float) -> np.ndarray:
    """Bilinear interpolation in the g^-1 table: the firmware's Eq. 14, p_j = g^-1(i_j, omega_j).

    With ``x``, ``y`` the fractional grid positions of the current and the speed, the cell's
    corners ``p00`` (lower current, lower speed), ``p01`` (upper current), ``p10`` (upper speed)
    and ``p11`` give ``p = p00 + tx (p01 - p00) + ty (p10 - p00) + tx ty (p11 - p10 - p01 + p00)``
    with ``tx``, ``ty`` the fractions within the cell. Inputs outside the grid are clamped to its
    edge (the table is saturated there anyway).

    Args:
        table: the duty table.
        current: wanted motor current, A.
        omega: motor shaft angular velocity, rad/s.

    Returns:
        Duty ratios in [-1, 1], shaped like the broadcast of ``current`` and ``omega``.
    """
    n_current, n_speed = table.current_points, table.speed_points
    x = (np.asarray(current, dtype=float) + table.current_max_a) * table._current_scale
    y = (np.asarray(omega, dtype=float) + table.speed_max_radps) * table._speed_scale
    # Clamping just below the last grid line keeps the cell index inside the grid.
    x = np.minimum(np.maximum(x, 0.0), n_current - 1 - 1e-9)
    y = np.minimum(np.maximum(y, 0.0), n_speed - 1 - 1e-9)
    col = x.astype(np.intp)
    row = y.astype(np.intp)
    tx = x - col
    ty = y - row
    p00, d01, d10, d11 = table._cell_coefficients.take(row * (n_current - 1) + col, axis=1)
    return (p00 + tx * d01) + ty * (d10 + tx * d11)


def format_table(table: DutyTable) -> str:
    """The language-neutral text form of a duty table, for the C firmware's header generator.

    Layout (ASCII, one item per line, ``#`` lines are comments)::

        format kickoff-duty-table 1
        description <free text to the end of the line>
        current_max_a <float>
        current_points <int>
        speed_max_radps <float>
        speed_points <int>
        data
        <speed_points lines of current_points floats separated by single spaces>

    Data row k is motor speed ``-speed_max + k * 2 speed_max / (speed_points - 1)`` rad/s, column j
    current ``-current_max + j * 2 current_max / (current_points - 1)`` A. Floats are written in
    Python's shortest round-trip form, so parsing them as doubles gives the table exactly.
    """
    lines = [
        "# Duty-ratio table p = g^-1(i, omega) of the ODENS control law (seed Eq. 14).",
        "# Generated by `python -m firmware.motor --table`; do not edit, regenerate from "
        "robot.toml.",
        "# Rows: motor shaft speed (rad/s), ascending. Columns: motor current (A), ascending.",
        f"format {TABLE_FORMAT}",
        f"description {table.description}",
        f"current_max_a {table.current_max_a!r}",
        f"current_points {table.current_points}",
        f"speed_max_radps {table.speed_max_radps!r}",
        f"speed_points {table.speed_points}",
        "data",
    ]
    for row in table.duty:
        lines.append(" ".join(repr(float(value)) for value in row))
    return "\n".join(lines) + "\n"


def parse_table(text: str) -> DutyTable:
    """Read the text form written by :func:`format_table`; malformed text raises ValueError."""
    header: dict[str, str] = {}
    rows: list[list[float]] = []
    in_data = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if in_data:
            try:
                rows.append([float(item) for item in line.split(" ")])
            except ValueError as error:
                raise ValueError(f"line {number}: bad number in data row: {error}") from None
            continue
        if line == "data":
            in_data = True
            continue
        key, _, value = line.partition(" ")
        header[key] = value
    if header.get("format") != TABLE_FORMAT:
        raise ValueError(f"not a duty table: format is {header.get('format')!r}, "
                         f"expected {TABLE_FORMAT!r}")
    try:
        current_max = float(header["current_max_a"])
        current_points = int(header["current_points"])
        speed_max = float(header["speed_max_radps"])
        speed_points = int(header["speed_points"])
    except (KeyError, ValueError) as error:
        raise ValueError(f"duty table header incomplete or malformed: {error}") from None
    if len(rows) != speed_points or any(len(row) != current_points for row in rows):
        raise ValueError(f"duty table data must be {speed_points} rows of {current_points} "
                         f"values, got {len(rows)} rows")
    duty = np.array(rows, dtype=float)
    duty.setflags(write=False)
    return DutyTable(current_max, speed_max, duty, header.get("description", ""))


def write_table(table: DutyTable, path: Path) -> None:
    """Write ``table`` to ``path`` in the text form of :func:`format_table`."""
    Path(path).write_text(format_table(table), encoding="ascii")


def read_table(path: Path) -> DutyTable:
    """Read a table file written by :func:`write_table`."""
    return parse_table(Path(path).read_text(encoding="ascii"))


# --- module-level conveniences for the default robot -------------------------------------------

@cache
def default_model() -> MotorModel:
    """The drive model of the default robot (``odens2010`` in ``robot.toml``)."""
    return MotorModel.from_parameters(robot_by_name())


def current(duty: np.ndarray | float, omega: np.ndarray | float,
            model: MotorModel | None = None) -> np.ndarray:
    """i = g(p, omega) (Eq. 14) of ``model``, the default robot's drive if None."""
    return (model or default_model()).current(duty, omega)


def duty_for_current(current_a: np.ndarray | float, omega: np.ndarray | float,
                     model: MotorModel | None = None) -> np.ndarray:
    """Exact p = g^-1(i, omega), saturated to [-1, 1], of ``model`` (default robot if None)."""
    return (model or default_model()).duty_for_current(current_a, omega)


def motor_omega_from_wheel_speed(speed: np.ndarray | float,
                                 model: MotorModel | None = None) -> np.ndarray:
    """Motor shaft angular velocity (rad/s) for a contact-point speed (m/s): N v / r."""
    return (model or default_model()).motor_omega_from_wheel_speed(speed)


def _summary(params: RobotParameters) -> str:
    model = MotorModel.from_parameters(params)
    no_load = model.no_load_speed()
    lines = [
        f"robot {params.name}: {params.motor.model}",
        f"battery {model.battery_voltage_v:g} V, freewheel {model.freewheel}",
        f"stall current {model.stall_current():.3f} A, stall torque "
        f"{1000 * model.stall_torque():.1f} mNm",
        f"no-load speed {no_load:.1f} rad/s ({no_load * 60 / math.tau:.0f} rpm), wheel contact "
        f"speed {model.wheel_speed_from_motor_omega(no_load):.3f} m/s",
        f"traction limit {model.traction_force_n:.3f} N per wheel",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m firmware.motor [--table OUT] [--robot NAME] [--robot-file PATH]``."""
    parser = argparse.ArgumentParser(
        prog="python -m firmware.motor",
        description="Motor model summary; with --table, write the g^-1 duty table (Eq. 14).")
    parser.add_argument("--table", type=Path, metavar="OUT",
                        help="write the duty table in its text form to OUT ('-' for stdout)")
    parser.add_argument("--robot", default="odens2010", help="robot table name in the TOML file")
    parser.add_argument("--robot-file", type=Path, metavar="PATH",
                        help="a TOML file laid out like framework/world/robot.toml")
    args = parser.parse_args(argv)
    try:
        params = (load_robot(args.robot_file, args.robot) if args.robot_file
                  else robot_by_name(args.robot))
    except (KeyError, ValueError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    if args.table is None:
        print(_summary(params))
        return 0
    table = table_for_robot(params)
    if str(args.table) == "-":
        sys.stdout.write(format_table(table))
    else:
        write_table(table, args.table)
        print(f"wrote {table.speed_points} x {table.current_points} duty table to {args.table}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
