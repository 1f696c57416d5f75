"""The C firmware for every simulated robot, stepped in one call: :class:`FirmwareFleet`.

The simulator uses this class in place of :class:`sim.control.ControlLaw` (same methods, duck
typing): the robots are then driven by the very C code that is built for the robot's Cortex-M4F
(``firmware/src``), compiled for this computer by cffi when the package is installed.

Time: the firmware counts control periods (2 ms "ticks"). A control step at ``now_s`` runs at
tick ``round(now_s / dt)``; a command that arrives at ``now_s`` is stamped with the first tick at
or after it, ``ceil(now_s / dt)``, because that is the first control step that can act on it.
Then "no valid command for 100 ms" (``ticks since the command >= 50``) is exactly ControlLaw's
``last_command_s <= now_s - timeout`` for steps on the 2 ms grid.

Example::

    fleet = FirmwareFleet(robot_by_name(), n_robots=10)
    fleet.set_commands(speed, direction, omega, now)      # or fleet.receive_packet(k, packet, now)
    duty = fleet.step(motor_omega, gyro, now)             # (10, 4) duty ratios
    force = fleet.step_forces(motor_omega, gyro, now, out=force)  # and the motors' forces
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from firmware.config import config_values, duty_table, table_as_float32
from firmware.motor import MotorModel
from framework.world.robot import RobotParameters, robot_by_name
from framework.world.state import RobotCommand, Team

try:
    from firmware._kfw import ffi, lib
except ImportError as _error:  # pragma: no cover - exercised only on a broken install
    raise ImportError(
        "the C firmware binding firmware._kfw is not built. It is compiled when the package is "
        "installed: run 'make .venv/.installed' (or 'pip install -e .') in the repository, or "
        "'python firmware/build_ffi.py' to build it in place.") from _error

MAX_ROBOT_NUMBER = 6
"""Highest robot number a radio packet carries (docs/radio.md: page 1 holds robot 6)."""

RX_RESULTS = ("accepted", "bad length", "bad sync byte", "bad header", "other team",
              "other page", "slot rejected")
"""What :meth:`FirmwareFleet.receive_result` names (``kfw_rx_result`` in ``kickoff_fw.h``)."""

# Commands beyond this (m/s or rad/s) are clipped before they become floats: the firmware scales
# them down to what the motors can do anyway, and 1e300 must not turn into float infinity.
_COMMAND_CLIP = 1.0e6
_TICK_EPS = 1e-6


def _float64(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of ``shape``; a clear error otherwise."""
    array = value
    if not (type(array) is np.ndarray and array.dtype == np.float64
            and array.flags.c_contiguous):
        array = np.ascontiguousarray(value, dtype=np.float64)
    if array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, not {array.shape}")
    return array


class FirmwareFleet:
    """The C firmware of ``n_robots`` robots of one type.

    Args:
        params: the robot type (``robot.toml``); the default robot if None. The firmware is
            configured from it at run time (geometry, gains, the g^-1 table of Eq. 14), so any
            robot type works, not only the one compiled into ``kfw_default_config.c``.
        n_robots: number of robots.
        teams: each robot's team, for :meth:`receive_packet` (all blue if None).
        numbers: each robot's number 1..6 (RoboNum), its slot in the team's packet; if None,
            robot k gets number ``k % 6 + 1``.

    Raises:
        ValueError: on a bad ``n_robots``, ``teams`` or ``numbers``, or parameters the firmware
            refuses (``kfw_law_init``).
    """

    def __init__(self, params: RobotParameters | None = None, n_robots: int = 1,
                 teams: Sequence[Team] | None = None,
                 numbers: Sequence[int] | None = None) -> None:
        if isinstance(n_robots, bool) or not isinstance(n_robots, int) or n_robots < 1:
            raise ValueError(f"n_robots must be an integer of at least 1, not {n_robots!r}")
        self.params = params or robot_by_name()
        self.n_robots = n_robots
        teams = [Team.BLUE] * n_robots if teams is None else list(teams)
        numbers = [k % MAX_ROBOT_NUMBER + 1 for k in range(n_robots)] if numbers is None \
            else list(numbers)
        if len(teams) != n_robots or len(numbers) != n_robots:
            raise ValueError(f"teams and numbers need one entry per robot ({n_robots}), got "
                             f"{len(teams)} and {len(numbers)}")
        for k, (team, number) in enumerate(zip(teams, numbers)):
            if not isinstance(team, Team):
                raise ValueError(f"teams[{k}] must be a Team (Team.BLUE or Team.YELLOW), "
                                 f"not {team!r}")
            if isinstance(number, bool) or not isinstance(number, (int, np.integer)) \
                    or not 1 <= number <= MAX_ROBOT_NUMBER:
                raise ValueError(f"numbers[{k}] must be a robot number 1..{MAX_ROBOT_NUMBER}, "
                                 f"not {number!r}")
        self.teams = tuple(teams)
        self.numbers = tuple(int(n) for n in numbers)

        control = self.params.control
        self.dt_s = control.control_period_s
        self._ticks_per_s = 1.0 / self.dt_s
        self.table = duty_table(self.params)
        self._table_buffer = ffi.new("float[]", table_as_float32(self.table).ravel().tolist())
        config = ffi.new("kfw_config *")
        for name, value in config_values(self.params).items():
            setattr(config, name, list(value) if isinstance(value, tuple) else value)
        config.table_current_max_a = self.table.current_max_a
        config.table_speed_max_radps = self.table.speed_max_radps
        config.table_current_points = self.table.current_points
        config.table_speed_points = self.table.speed_points
        config.table_duty = self._table_buffer
        self._law = ffi.new("kfw_law *")
        if lib.kfw_law_init(self._law, config) != 0:
            raise ValueError(f"robot {self.params.name!r}: the firmware refuses these parameters "
                             "(kfw_law_init); check robot.toml")
        self.max_contact_speed_mps = float(self._law.max_contact_speed_mps)

        self.motor = MotorModel.from_parameters(self.params)
        self._motor = ffi.new("kfw_plant_motor *")
        for name in ("battery_voltage_v", "inductance_h", "torque_constant_nm_per_a",
                     "back_emf_constant_v_s", "no_load_current_a", "pwm_period_s",
                     "reduction_ratio", "gear_efficiency", "wheel_radius_m",
                     "traction_force_n"):
            setattr(self._motor, name, getattr(self.motor, name))
        self._motor.resistance_ohm = self.motor.resistance_ohm
        self._motor.diode = 1 if self.motor.freewheel == "diode" else 0

        self._robots = ffi.new("kfw_robot[]", n_robots)
        for k in range(n_robots):
            lib.kfw_robot_init(self._robots + k, 1 if self.teams[k] is Team.YELLOW else 0,
                               self.numbers[k])
        self._omega_shape = (n_robots, 4)
        self._gyro_shape = (n_robots,)
        # Buffers seen last time and their cffi pointers: a caller that reuses its arrays pays
        # no conversion at all.
        self._cached: dict[str, tuple[np.ndarray, object]] = {}
        self._last_rx = 0

    # --- time ------------------------------------------------------------------------------

    def step_tick(self, now_s: float) -> int:
        """The control period a step at ``now_s`` runs in: ``round(now_s / dt)`` (mod 2^32)."""
        return math.floor(now_s * self._ticks_per_s + 0.5) & 0xFFFFFFFF

    def command_tick(self, now_s: float) -> int:
        """The first control period at or after ``now_s``: ``ceil(now_s / dt)`` (mod 2^32)."""
        return math.ceil(now_s * self._ticks_per_s - _TICK_EPS) & 0xFFFFFFFF

    # --- commands ----------------------------------------------------------------------------

    def _index(self, robots: object) -> np.ndarray:
        if robots is None:
            return np.arange(self.n_robots)
        index = np.asarray(robots)
        if index.dtype == bool:
            if index.shape != (self.n_robots,):
                raise ValueError(f"a robot mask needs {self.n_robots} entries, not {index.shape}")
            return np.flatnonzero(index)
        index = index.reshape(-1)
        if index.size and (not np.issubdtype(index.dtype, np.integer)
                           or index.min() < -self.n_robots or index.max() >= self.n_robots):
            raise IndexError(f"robot indices must be integers in 0..{self.n_robots - 1}, "
                             f"got {index.tolist()}")
        return index % self.n_robots

    def set_commands(self, speed_mps: np.ndarray | float, direction_rad: np.ndarray | float,
                     omega_radps: np.ndarray | float, now_s: float,
                     robots: np.ndarray | None = None) -> np.ndarray:
        """Take new velocity commands in the robot frame (like ``ControlLaw.set_commands``).

        A command is valid when all three numbers are finite and the speed is not negative;
        invalid ones are ignored (the robot keeps its command, its fail-safe clock runs on).

        Args:
            speed_mps: commanded speeds, m/s, one per selected robot (or one for all).
            direction_rad: direction of motion from the robot's front, counter-clockwise.
            omega_radps: commanded angular velocities, rad/s.
            now_s: arrival time, on the clock :meth:`step` is given.
            robots: indices or a boolean mask of the robots; all if None.

        Returns:
            Boolean array, True where the command was accepted.
        """
        index = self._index(robots)
        speed, direction, omega = np.broadcast_arrays(
            np.asarray(speed_mps, dtype=float), np.asarray(direction_rad, dtype=float),
            np.asarray(omega_radps, dtype=float), index)[:3]
        valid = (np.isfinite(speed) & np.isfinite(direction) & np.isfinite(omega)
                 & (speed >= 0.0))
        tick = self.command_tick(now_s)
        accepted = np.flatnonzero(valid)
        speed = np.minimum(speed[accepted], _COMMAND_CLIP)
        omega = np.clip(omega[accepted], -_COMMAND_CLIP, _COMMAND_CLIP)
        # Directions are taken modulo 2 pi in double precision, so that a float32 angle of
        # a large number of turns still points the right way.
        direction = np.remainder(direction[accepted], math.tau)
        index = index[accepted]
        for k in range(accepted.size):
            lib.kfw_set_command(self._law, self._robots + int(index[k]), float(speed[k]),
                                float(direction[k]), float(omega[k]), tick)
        return valid

    def set_robot_command(self, robot: int, command: RobotCommand, now_s: float) -> bool:
        """Take one robot's :class:`~framework.world.state.RobotCommand`: motion, and the
        kicker fields when the motion part is valid (as the radio task does)."""
        accepted = self.set_commands(command.speed_mps, command.direction_rad,
                                     command.omega_radps, now_s, robots=np.array([robot]))
        if accepted[0]:
            self.set_kick(robot, command.kick_mode, command.kick_power)
        return bool(accepted[0])

    def receive_packet(self, robot: int, packet: bytes, now_s: float) -> bool:
        """The firmware's radio task for robot ``robot``: decode a received radio packet.

        The C code checks the 32-byte packet of ``docs/radio.md`` (sync byte, header check),
        ignores it unless it is for this robot's team and page, takes this robot's slot (its
        number), corrects a single-bit error, and rejects an uncorrectable slot.

        Args:
            robot: index of the robot (0..n_robots-1), not its number.
            packet: the received bytes.
            now_s: arrival time.

        Returns:
            True if a valid command was taken; :meth:`receive_result` says why not otherwise.
        """
        if not 0 <= robot < self.n_robots:
            raise IndexError(f"robot index must be in 0..{self.n_robots - 1}, not {robot}")
        data = bytes(packet)
        result = lib.kfw_radio_receive(self._law, self._robots + robot, data, len(data),
                                       self.command_tick(now_s))
        self._last_rx = int(result)
        return result == 0

    def receive_packets(self, robots: Sequence[int], packet: bytes, now_s: float) -> int:
        """:meth:`receive_packet` of the same packet for several robots (one team's modem).

        Returns:
            How many of them took a valid command; :meth:`receive_result` tells about the last.
        """
        data = bytes(packet)
        size = len(data)
        tick = self.command_tick(now_s)
        law, fleet, receive, last = self._law, self._robots, lib.kfw_radio_receive, self.n_robots
        taken = 0
        result = self._last_rx
        for robot in robots:
            if not 0 <= robot < last:
                raise IndexError(f"robot index must be in 0..{last - 1}, not {robot}")
            result = int(receive(law, fleet + robot, data, size, tick))
            taken += result == 0
        self._last_rx = result
        return taken

    def receive_result(self) -> str:
        """Why the last :meth:`receive_packet` took or did not take a command
        (:data:`RX_RESULTS`)."""
        return RX_RESULTS[self._last_rx]

    def reset(self, robots: np.ndarray | None = None) -> None:
        """Forget commands and integrators (all robots, or the selected ones): fail-safe again."""
        for k in self._index(robots):
            lib.kfw_robot_reset(self._robots + int(k))

    # --- the 2 ms step -----------------------------------------------------------------------

    def _pointer(self, key: str, array: np.ndarray) -> object:
        cached = self._cached.get(key)
        if cached is not None and cached[0] is array:
            return cached[1]
        pointer = ffi.from_buffer("double[]", array)
        self._cached[key] = (array, pointer)
        return pointer

    def step(self, motor_omega: np.ndarray, gyro_radps: np.ndarray, now_s: float) -> np.ndarray:
        """One control period for every robot, in one C call (Eqs. 4-14, the fail-safe).

        Args:
            motor_omega: motor shaft speeds, rad/s, shape (n, 4), wheels in Eq. 2's order.
            gyro_radps: yaw rates, rad/s, shape (n,).
            now_s: the current time.

        Returns:
            A new (n, 4) array of duty ratios in [-1, 1].
        """
        omega = _float64("motor_omega", motor_omega, self._omega_shape)
        gyro = _float64("gyro_radps", gyro_radps, self._gyro_shape)
        duty = np.empty(self._omega_shape)
        lib.kfw_sim_fleet_step(self._law, self._robots, self.n_robots,
                               self._pointer("omega", omega), self._pointer("gyro", gyro),
                               self.step_tick(now_s), ffi.from_buffer("double[]", duty))
        return duty

    def step_forces(self, motor_omega: np.ndarray, gyro_radps: np.ndarray, now_s: float,
                    out: np.ndarray | None = None) -> np.ndarray:
        """The control step fused with the simulator's motor model, in one C call.

        Equal to ``MotorModel.wheel_force(self.step(motor_omega, gyro, now_s), motor_omega)``
        (``firmware/motor.py``: current with back-EMF, torque less friction, gear efficiency,
        traction limit), computed in ``firmware/sim/kfw_sim.c`` (the plant, not the firmware).

        Args:
            motor_omega: motor shaft speeds, rad/s, shape (n, 4).
            gyro_radps: yaw rates, rad/s, shape (n,).
            now_s: the current time.
            out: a C-contiguous float64 (n, 4) array to write the forces (N) into; a new one if
                None. Passing the same array every step avoids all allocation.

        Returns:
            ``out`` (or the new array) with each wheel's contact force, N.
        """
        omega = _float64("motor_omega", motor_omega, self._omega_shape)
        gyro = _float64("gyro_radps", gyro_radps, self._gyro_shape)
        if out is None:
            out = np.empty(self._omega_shape)
        elif not (type(out) is np.ndarray and out.dtype == np.float64
                  and out.flags.c_contiguous and out.shape == self._omega_shape
                  and out.flags.writeable):
            raise ValueError(f"out must be a writable C-contiguous float64 array of shape "
                             f"{self._omega_shape}")
        lib.kfw_sim_fleet_step_forces(self._law, self._robots, self.n_robots, self._motor,
                                      self._pointer("omega", omega),
                                      self._pointer("gyro", gyro), self.step_tick(now_s),
                                      self._pointer("out", out))
        return out

    def bind_bodies(self, records: np.ndarray, forces: np.ndarray, wheel_matrix: np.ndarray,
                    wheel_radius_m: float, reduction_ratio: float,
                    traction_limit_n: float) -> Callable[[float], None]:
        """The whole robot loop of a simulator step, bound to the simulator's arrays.

        Returns ``drive(now_s)``, which in ONE C call (``kfw_sim_fleet_step_bodies``) reads
        every robot's rigid-body state from ``records`` and writes the force and torque on it
        into ``forces``: each wheel's no-slip speed from the body velocity (Eq. 1 divided by
        the wheel radius, times the reduction) and the gyro, the control step (as :meth:`step`),
        the motor model (as :meth:`step_forces`), the traction limit, the wheel forces summed on
        the body (F = A^T f, Eq. 3) and turned into the world frame. It equals
        ``sim.physics.PhysicsWorld.step(step_forces(wheel_speeds() * reduction, gyro(), now))``
        up to rounding; :meth:`sim.physics.PhysicsWorld.step_driven` calls it.

        Args:
            records: float64 C-contiguous, at least ``n_robots`` rows of (angle, x, y, vx, vy,
                omega), world frame (``PhysicsWorld.driven_arrays``); read on every call.
            forces: float64 C-contiguous and writable, at least ``n_robots`` rows of (fx, fy,
                torque); rows ``0..n_robots-1`` are written on every call.
            wheel_matrix: (4, 3) rows (d_x, d_y, moment arm) of the robot's wheels.
            wheel_radius_m, reduction_ratio: the wheel and gearbox, as the simulator uses them.
            traction_limit_n: the largest force a wheel transmits to the floor.

        Raises:
            ValueError: on arrays of the wrong type, shape or layout.
        """
        for name, array, columns in (("records", records, 6), ("forces", forces, 3)):
            if not (type(array) is np.ndarray and array.dtype == np.float64
                    and array.flags.c_contiguous and array.ndim == 2
                    and array.shape[1] == columns and array.shape[0] >= self.n_robots):
                raise ValueError(f"{name} must be a C-contiguous float64 array with at least "
                                 f"{self.n_robots} rows of {columns}")
        if not forces.flags.writeable:
            raise ValueError("forces must be writable")
        matrix = np.asarray(wheel_matrix, dtype=float)
        if matrix.shape != (4, 3):
            raise ValueError(f"wheel_matrix must have shape (4, 3), not {matrix.shape}")
        body = ffi.new("kfw_sim_body *")
        body.wheel_matrix = matrix.tolist()
        body.wheel_radius_m = float(wheel_radius_m)
        body.reduction_ratio = float(reduction_ratio)
        body.traction_limit_n = float(traction_limit_n)
        records_in = ffi.from_buffer("double[]", records)
        forces_out = ffi.from_buffer("double[]", forces, require_writable=True)
        step = lib.kfw_sim_fleet_step_bodies
        law, robots, count, motor = self._law, self._robots, self.n_robots, self._motor
        ticks_per_s = self._ticks_per_s

        def drive(now_s: float) -> None:
            # step_tick(now_s), inlined: this runs 500 times per simulated second.
            step(law, robots, count, motor, body, records_in,
                 math.floor(now_s * ticks_per_s + 0.5) & 0xFFFFFFFF, forces_out)

        # The C pointers borrow these (a function attribute: type: ignore).
        drive.keep_alive = (body, records, forces)  # type: ignore[attr-defined]
        return drive

    # --- the kicker ---------------------------------------------------------------------------

    def set_kick(self, robot: int, kick_mode: int, kick_power: int) -> None:
        """Take a command's kicker fields for robot ``robot`` (``kfw_set_kick``); the radio task
        does this itself for every slot it takes."""
        if not 0 <= robot < self.n_robots:
            raise IndexError(f"robot index must be in 0..{self.n_robots - 1}, not {robot}")
        lib.kfw_set_kick(self._law, self._robots + robot, int(kick_mode) & 0xFF,
                         int(kick_power) & 0xFF)

    def kick_step(self, ball_sensed: np.ndarray) -> np.ndarray:
        """The kicker task of every robot for one control period, after :meth:`step`
        (``kfw_kicker_step``): ball sensors in, the ball speed of each kick out (0: none)."""
        sensed = np.ascontiguousarray(ball_sensed, dtype=np.uint8)
        if sensed.shape != (self.n_robots,):
            raise ValueError(f"ball_sensed needs shape ({self.n_robots},), not {sensed.shape}")
        speed = np.zeros(self.n_robots)
        lib.kfw_sim_fleet_kick(self._law, self._robots, self.n_robots,
                               ffi.from_buffer("uint8_t[]", sensed),
                               ffi.from_buffer("double[]", speed))
        return speed

    def fill_kickers(self) -> None:
        """Charge every robot's capacitor fully (robots switched on before the match)."""
        for k in range(self.n_robots):
            lib.kfw_kicker_fill(self._law, self._robots + k)

    @property
    def kickers_charged(self) -> np.ndarray:
        """True where the kicker's capacitor is full, shape (n,)."""
        return np.array([bool(lib.kfw_kicker_charged(self._law, self._robots + k))
                         for k in range(self.n_robots)])

    @property
    def kick_energy_uj(self) -> np.ndarray:
        """Each kicker's stored energy in microjoules, shape (n,)."""
        return np.array([int(self._robots[k].kick_energy_uj) for k in range(self.n_robots)])

    @property
    def kick_armed(self) -> np.ndarray:
        """True where a kick is requested, shape (n,)."""
        return np.array([self._robots[k].kick_mode == 1 for k in range(self.n_robots)])

    # --- inspection (tests, plots) -----------------------------------------------------------

    @property
    def commands(self) -> np.ndarray:
        """Each robot's commanded (Vx, Vy, Omega) after the speed limit, shape (n, 3)."""
        return np.array([list(self._robots[k].command) for k in range(self.n_robots)])

    @property
    def integrals(self) -> np.ndarray:
        """Each robot's integrator state ``dt * sum(Vc - V)``, shape (n, 3)."""
        return np.array([list(self._robots[k].integral) for k in range(self.n_robots)])

    @property
    def failsafe(self) -> np.ndarray:
        """True for robots whose last control step was in fail-safe, shape (n,)."""
        return np.array([bool(self._robots[k].failsafe) for k in range(self.n_robots)])

    @property
    def matrix(self) -> np.ndarray:
        """The firmware's A of Eq. 2 (float32 values), shape (4, 3)."""
        return np.array([list(row) for row in self._law.matrix])
