"""The ODENS control law (seed section 3.2, Eqs. 1-14), vectorised over N robots.

This is the readable reference model: the executable specification the simulator runs and that the
C firmware must agree with. Every equation has a pure function below, named and numbered as in the
paper, and :class:`ControlLaw` chains them for arrays of shape ``(n_robots, ...)``, one call per
2 ms control period:

=========  =================================================  ===================================
Eq.        meaning                                            code
=========  =================================================  ===================================
1, 2       wheel contact speeds from the body velocity        :func:`kinematics_matrix`,
                                                              :func:`wheel_speeds`
3          body force and moment from the wheel forces        :func:`body_forces`
4          contact speed from the motor's angular velocity    :func:`contact_speeds`
5          body velocity estimate (least squares, gyro's Ω)   :func:`estimate_body_velocity`
6-8        PI feedback on the velocity error                  :func:`pi_acceleration`
9-11       equation of motion with friction compensation      :func:`body_force_demand`,
                                                              :func:`friction_compensation`
12         norm-minimising wheel forces                       :func:`wheel_forces`
13         motor currents                                     :func:`motor_currents`
14         duty ratios from the g^-1 table                    :func:`firmware.motor.lookup_duty`
=========  =================================================  ===================================

Conventions: robot frame with +Xr to the flat front, +Yr to the left, counter-clockwise positive;
``V = (Vx, Vy, Omega)`` in m/s, m/s, rad/s; wheel j's positive direction is the one a positive
``Omega`` turns it in, so the third column of A is ``L`` for every wheel. ``motor_omega`` is the
motor shaft's angular velocity in rad/s (the seed's omega_j of Eqs. 4 and 14: the encoder sits on
the motor, ``v_j = r omega_j / N``).

Beyond the paper (documented in ``docs/control.md``): commands beyond the motors' reach are scaled
down as a whole (direction and curvature kept); the force demand is scaled uniformly when a wheel
would need more current than the battery or the floor's traction allows; the integrators freeze
while that happens (anti-windup); and a robot with no valid command for ``failsafe_timeout_s`` is
commanded to stand still with its integrators cleared.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from firmware.motor import DutyTable, MotorModel, lookup_duty, table_for_robot
from framework.world.robot import RobotParameters, robot_by_name
from framework.world.state import RobotCommand

# --- the equations, one pure function each ----------------------------------------------------


def kinematics_matrix(alpha_rad: float, beta_rad: float, distance_m: float) -> np.ndarray:
    """The 4 x 3 matrix A of Eq. 2, mapping body velocity to wheel contact speeds (Eq. 1).

    Wheels: 1 rear left, 2 front right, 3 front left, 4 rear right; wheel j sits at polar angle
    ``pi - beta``, ``-alpha``, ``alpha``, ``pi + beta`` and its row is ``(-sin phi, cos phi, L)``,
    the counter-clockwise tangent there.

    Rows 1-3 are the seed's. Row 4 is ``(sin beta, -cos beta, L)``: the seed prints
    ``(sin beta, cos beta, L)``, which would break the robot's mirror symmetry about Xr (a sideways
    motion must turn both rear wheels the same way, as it does both front wheels); see
    ``docs/control.md``.

    Args:
        alpha_rad: angle of the front wheel axes from the front direction +Xr.
        beta_rad: angle of the rear wheel axes from the rear direction -Xr.
        distance_m: L, centre to wheel contact point.
    """
    sa, ca = math.sin(alpha_rad), math.cos(alpha_rad)
    sb, cb = math.sin(beta_rad), math.cos(beta_rad)
    length = distance_m
    return np.array([
        [-sb, -cb, length],
        [sa, ca, length],
        [-sa, ca, length],
        [sb, -cb, length],
    ])


def wheel_speeds(matrix: np.ndarray, body_velocity: np.ndarray) -> np.ndarray:
    """Eq. 1, v = A V: wheel contact speeds (m/s, shape (..., 4)) of body velocities (..., 3)."""
    return np.asarray(body_velocity, dtype=float) @ matrix.T


def body_forces(matrix: np.ndarray, wheel_force: np.ndarray) -> np.ndarray:
    """Eq. 3, F = A^T f: body force and moment (Fx, Fy, N) of contact forces f (..., 4), in N."""
    return np.asarray(wheel_force, dtype=float) @ matrix


def contact_speeds(motor_omega: np.ndarray, wheel_radius_m: float,
                   reduction_ratio: float) -> np.ndarray:
    """Eq. 4, v_j = r omega_j / N: contact speeds (m/s) from motor shaft speeds (rad/s)."""
    return np.asarray(motor_omega, dtype=float) * (wheel_radius_m / reduction_ratio)


def least_squares_matrix(matrix: np.ndarray) -> np.ndarray:
    """(A^T A)^-1 A^T, the 3 x 4 matrix of Eq. 5 (the pseudo-inverse of A)."""
    return np.linalg.solve(matrix.T @ matrix, matrix.T)


def estimate_body_velocity(matrix: np.ndarray, contact_speed: np.ndarray,
                           gyro_radps: np.ndarray | None = None) -> np.ndarray:
    """Eq. 5, V = (A^T A)^-1 A^T v, with Omega replaced by the gyro's reading when given.

    Args:
        matrix: A of Eq. 2.
        contact_speed: wheel contact speeds v, m/s, shape (..., 4).
        gyro_radps: measured yaw rate, rad/s, shape (...); the seed uses it instead of the
            estimate's Omega "to avoid error of estimation from wheel velocities".

    Returns:
        Body velocity estimates (Vx, Vy, Omega), shape (..., 3).
    """
    velocity = np.asarray(contact_speed, dtype=float) @ least_squares_matrix(matrix).T
    if gyro_radps is not None:
        velocity[..., 2] = gyro_radps
    return velocity


def pi_acceleration(error: np.ndarray, integral: np.ndarray, kp: np.ndarray,
                    ki: np.ndarray) -> np.ndarray:
    """Eqs. 6-8, a = kP (Vc - V) + kI dt sum(Vc - V), per axis (x, y, theta).

    Args:
        error: velocity errors Vc - V, shape (..., 3).
        integral: ``dt * sum(Vc - V)`` so far, shape (..., 3) (m and rad).
        kp: proportional gains (1/s), shape (3,).
        ki: integral gains (1/s^2), shape (3,).

    Returns:
        Wanted accelerations (ax, ay, alpha) in m/s^2, m/s^2, rad/s^2.
    """
    return kp * error + ki * integral


def body_force_demand(acceleration: np.ndarray, velocity: np.ndarray, mass_kg: float,
                      inertia_kgm2: float, gamma: np.ndarray) -> np.ndarray:
    """Eqs. 9-11, the force and moment that realise the accelerations in the rotating frame.

    ``Fx = M (ax - Vy Omega) + gamma_x``, ``Fy = M (ay + Vx Omega) + gamma_y``,
    ``N = I alpha + gamma_theta``.

    Args:
        acceleration: (ax, ay, alpha), shape (..., 3).
        velocity: body velocity (Vx, Vy, Omega) used for the rotating-frame terms, shape (..., 3).
        mass_kg: M.
        inertia_kgm2: I.
        gamma: friction compensation (gamma_x, gamma_y, gamma_theta), shape (..., 3) or (3,).

    Returns:
        (Fx, Fy, N) in N, N, N m.
    """
    acceleration = np.asarray(acceleration, dtype=float)
    velocity = np.asarray(velocity, dtype=float)
    force = np.empty(np.broadcast_shapes(acceleration.shape, velocity.shape))
    force[..., 0] = mass_kg * (acceleration[..., 0] - velocity[..., 1] * velocity[..., 2])
    force[..., 1] = mass_kg * (acceleration[..., 1] + velocity[..., 0] * velocity[..., 2])
    force[..., 2] = inertia_kgm2 * acceleration[..., 2]
    return force + gamma


def friction_compensation(matrix: np.ndarray, command_velocity: np.ndarray,
                          wheel_friction_n: float, epsilon_mps: float) -> np.ndarray:
    """The gamma terms (gamma_x, gamma_y, gamma_theta) of Eqs. 9-11, in N, N, N m.

    The seed does not say how gamma is found. Each wheel loses a Coulomb friction force
    ``wheel_friction_n`` against its rolling direction, so the body needs ``gamma = A^T f_c`` with
    ``f_c,j = wheel_friction_n * tanh((A Vc)_j / epsilon)``: the friction of every wheel, projected
    through Eq. 3, with the sign of the wheel speed the *command* asks for (zero for a robot told
    to stand still; a measured-speed sign would chatter at rest). Per wheel rather than per axis,
    so the compensation points where the friction does and cannot bend the path. Pure Vx motion
    gives ``gamma = (f_c sum|A[:,0]|, 0, 0)``, pure Vy ``(0, f_c sum|A[:,1]|, 0)``, and pure
    rotation ``(0, 2 f_c (cos alpha - cos beta), 4 f_c L)``: spinning, the unequal front and rear
    angles leave a sideways friction force.

    Args:
        matrix: A of Eq. 2.
        command_velocity: (Vxc, Vyc, Omega_c), shape (..., 3).
        wheel_friction_n: Coulomb friction force of one wheel at its contact point, N.
        epsilon_mps: contact speed over which the sign is smoothed, m/s.
    """
    wheel_speed = np.asarray(command_velocity, dtype=float) @ matrix.T
    return (wheel_friction_n * np.tanh(wheel_speed / epsilon_mps)) @ matrix


def feedforward_omega(gyro_radps: np.ndarray, command_omega_radps: np.ndarray) -> np.ndarray:
    """The part of the measured Omega that the command explains: the gyro's reading clipped to
    the interval between 0 and the commanded Omega.

    The rotating-frame terms of Eqs. 9-10 computed with it are feedforward; the rest, an
    uncommanded spin's (after a collision), is served after the angular acceleration
    (:func:`saturation_scales`). Tracking a command, ``Omega`` and ``Omega_c`` agree and this is
    the seed's Omega.
    """
    command = np.asarray(command_omega_radps, dtype=float)
    return np.minimum(np.maximum(np.asarray(gyro_radps, dtype=float), np.minimum(command, 0.0)),
                      np.maximum(command, 0.0))


def force_distribution_matrix(matrix: np.ndarray) -> np.ndarray:
    """A (A^T A)^-1, the 4 x 3 matrix of Eq. 12."""
    return least_squares_matrix(matrix).T


def wheel_forces(matrix: np.ndarray, body_force: np.ndarray) -> np.ndarray:
    """Eq. 12, f = A (A^T A)^-1 F: the smallest-norm contact forces with A^T f = F (N)."""
    return np.asarray(body_force, dtype=float) @ least_squares_matrix(matrix)


def motor_currents(wheel_force: np.ndarray, wheel_radius_m: float, reduction_ratio: float,
                   torque_constant_nm_per_a: float) -> np.ndarray:
    """Eq. 13, i_j = r f_j / (N K_t): the motor currents (A) that make the contact forces (N)."""
    return np.asarray(wheel_force, dtype=float) * (
        wheel_radius_m / (reduction_ratio * torque_constant_nm_per_a))


def command_velocity(speed_mps: np.ndarray | float, direction_rad: np.ndarray | float,
                     omega_radps: np.ndarray | float) -> np.ndarray:
    """(Vxc, Vyc, Omega_c) from the radio command's speed, direction from the front, and omega.

    Args:
        speed_mps: commanded linear speed, m/s.
        direction_rad: direction of motion from +Xr, counter-clockwise (``RobotCommand``).
        omega_radps: commanded angular velocity, rad/s.

    Returns:
        Array of shape (..., 3).
    """
    speed, direction, omega = np.broadcast_arrays(
        np.asarray(speed_mps, dtype=float), np.asarray(direction_rad, dtype=float),
        np.asarray(omega_radps, dtype=float))
    return np.stack([speed * np.cos(direction), speed * np.sin(direction), omega], axis=-1)


def limit_command(matrix: np.ndarray, velocity: np.ndarray, max_contact_speed_mps: float,
                  max_omega_radps: float = math.inf) -> np.ndarray:
    """Scale commanded velocities down as a whole so that every wheel can follow them.

    Each command ``(Vx, Vy, Omega)`` is multiplied by one factor ``s <= 1``, the largest with
    ``|(A s V)_j| <= max_contact_speed`` for every wheel and ``|s Omega| <= max_omega``. One factor
    for all three components keeps the direction of motion and the curvature of the path: an
    impossible command makes the robot slower, never makes it turn.

    Args:
        matrix: A of Eq. 2.
        velocity: commanded (Vx, Vy, Omega), shape (..., 3).
        max_contact_speed_mps: fastest contact speed a wheel can hold.
        max_omega_radps: fastest rotation allowed (the gyro's range: it cannot measure beyond).
    """
    velocity = np.asarray(velocity, dtype=float)
    peak = np.max(np.abs(velocity @ matrix.T), axis=-1)
    spin = np.abs(velocity[..., 2])
    scale = np.minimum(1.0, max_contact_speed_mps / np.maximum(peak, 1e-300))
    scale = np.minimum(scale, max_omega_radps / np.maximum(spin, 1e-300))
    return velocity * scale[..., np.newaxis]


def grip_limit_command(matrix: np.ndarray, velocity: np.ndarray, mass_kg: float,
                       wheel_friction_n: float, epsilon_mps: float,
                       force_limit_n: float) -> np.ndarray:
    """Scale commanded velocities down as a whole so that their curve fits the wheels' grip.

    Holding a velocity ``V`` in the rotating robot frame takes the steady force of Eqs. 9-11
    with zero acceleration: ``F = (-M Vy Omega, M Vx Omega, 0) + gamma(V)``, the centripetal force
    of the curve plus the friction compensation. Eq. 12 gives each wheel's share
    ``f = A (A^T A)^-1 F``. The rotating-frame part grows with ``s^2`` when ``(Vx, Vy, Omega)``
    are all scaled by ``s``, the friction part stays (its tanh is saturated), so the largest
    factor with ``|f_c,j| s^2 + |f_gamma,j| <= force_limit`` on every wheel j is::

        s = min(1, sqrt(min_j (force_limit - |f_gamma,j|) / |f_c,j|))

    One factor for the three components keeps the direction of travel and the curvature
    ``Omega / |V|``: a curve too tight for the floor is driven slower, on the same path, instead
    of sliding outwards (issue 21: without it 1 m/s with 4 rad/s ran at 0.79 m/s, 35 degrees
    behind the heading).

    Args:
        matrix: A of Eq. 2.
        velocity: commanded (Vx, Vy, Omega), shape (..., 3).
        mass_kg: M.
        wheel_friction_n: Coulomb friction force of one wheel (the gammas).
        epsilon_mps: contact speed over which the friction's sign is smoothed.
        force_limit_n: steady force one wheel may give (a fraction of its traction force).
    """
    velocity = np.asarray(velocity, dtype=float)
    distribution = force_distribution_matrix(matrix)
    centripetal = np.stack([-mass_kg * velocity[..., 1] * velocity[..., 2],
                            mass_kg * velocity[..., 0] * velocity[..., 2],
                            np.zeros(velocity.shape[:-1])], axis=-1)
    gamma = friction_compensation(matrix, velocity, wheel_friction_n, epsilon_mps)
    f_c = np.abs(centripetal @ distribution.T)
    f_gamma = np.abs(gamma @ distribution.T)
    room = np.maximum(force_limit_n - f_gamma, 0.0)
    ratio = np.where(f_c > 0.0, room / np.maximum(f_c, 1e-300), np.inf)
    scale = np.sqrt(np.minimum(1.0, np.min(ratio, axis=-1)))
    return velocity * scale[..., np.newaxis]


def saturation_scales(feedforward: np.ndarray, rotation: np.ndarray, linear: np.ndarray,
                      low: np.ndarray, high: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Factors that fit ``s_ff i_ff + s_rot i_rot + s_lin i_lin`` into each wheel's current range.

    Motor currents are linear in the body force (Eqs. 12-13), so scaling a force scales its
    currents. The parts are served in priority order, each getting the largest factor in [0, 1]
    that fits in what the parts before it left:

    1. the feedforward: the friction terms (the gammas of Eqs. 9-11) and the rotating-frame
       terms ``M (-Vy Omega_ff, Vx Omega_ff)`` of the rotation the command explains
       (``Omega_ff``: the gyro's Omega clipped to between 0 and the commanded Omega),
    2. the angular acceleration ``I alpha``: holding the heading comes before going fast, so a
       saturated robot does not start to turn, and a robot spun by a collision is stopped first,
    3. the linear force ``M (ax - Vy dOmega, ay + Vx dOmega)`` with ``dOmega = Omega - Omega_ff``
       (the rest of Eqs. 9-10), scaled as a whole, so it keeps its direction.

    Unsaturated, the three parts add up to Eqs. 9-11 exactly. The split of the rotating-frame
    terms matters after a collision: the gyro then reads 10-20 rad/s, ``M V Omega`` asks for
    more force than the wheels have, and served first as a whole it left nothing to stop the
    spin (issue 21).

    Each factor applies to all wheels of a robot. A wheel whose range does not contain zero
    (driven beyond its no-load speed) cannot be helped by scaling: its range is widened to
    include zero here, and the caller clips its current to the true range afterwards.

    Args:
        feedforward: currents of the feedforward (friction) force, shape (n, 4), A.
        rotation: currents of the angular-acceleration moment, shape (n, 4), A.
        linear: currents of the linear force, shape (n, 4), A.
        low: lowest reachable current per wheel, shape (n, 4).
        high: highest reachable current per wheel, shape (n, 4).

    Returns:
        ``(s_ff, s_rot, s_lin)``, each of shape (n,).
    """
    up = np.maximum(high, _ROOM_EPS)
    down = np.maximum(-low, _ROOM_EPS)
    s_ff = _fit_scale(feedforward, up, down)
    used = feedforward * s_ff[:, np.newaxis]
    s_rot = _fit_scale(rotation, np.maximum(up - used, _ROOM_EPS),
                       np.maximum(down + used, _ROOM_EPS))
    used = used + rotation * s_rot[:, np.newaxis]
    s_lin = _fit_scale(linear, np.maximum(up - used, _ROOM_EPS),
                       np.maximum(down + used, _ROOM_EPS))
    return s_ff, s_rot, s_lin


# Room (A) below which a wheel counts as exhausted; it keeps divisions finite and lets a wheel
# that is asked for no current at all fit whatever its room.
_ROOM_EPS = 1e-12


def _fit_scale(current: np.ndarray, up: np.ndarray, down: np.ndarray) -> np.ndarray:
    """Largest s in [0, 1] with -down <= s * current <= up on every wheel (up, down > 0)."""
    usage = np.abs(current) / np.where(current > 0.0, up, down)
    return 1.0 / np.maximum(np.maximum.reduce(usage, axis=-1), 1.0)


# --- the law for N robots ----------------------------------------------------------------------


@dataclass
class ControlState:
    """The mutable per-robot state of the control law (arrays over robots).

    Attributes:
        command: commanded (Vx, Vy, Omega) after :func:`limit_command`, shape (n, 3).
        integral: ``dt * sum(Vc - V)`` of Eqs. 6-8 per axis, shape (n, 3).
        last_command_s: time of the last valid command, -inf if none yet, shape (n,).
    """

    command: np.ndarray
    integral: np.ndarray
    last_command_s: np.ndarray

    @classmethod
    def zeros(cls, n_robots: int) -> ControlState:
        """A state with no command received yet (every robot in fail-safe)."""
        return cls(np.zeros((n_robots, 3)), np.zeros((n_robots, 3)),
                   np.full(n_robots, -np.inf))

    def copy(self) -> ControlState:
        """An independent copy (for snapshots in tests and replays)."""
        return ControlState(self.command.copy(), self.integral.copy(),
                            self.last_command_s.copy())


@dataclass(frozen=True)
class ControlStep:
    """Everything one control step computed, arrays over robots (tests, plots, firmware vectors).

    Attributes:
        duty: PWM duty ratios p_j in [-1, 1], shape (n, 4) (Eq. 14).
        body_velocity: estimate (Vx, Vy, Omega) with the gyro's Omega, shape (n, 3) (Eq. 5).
        command: the commanded velocity in effect (zero in fail-safe), shape (n, 3).
        acceleration: PI output (ax, ay, alpha), shape (n, 3) (Eqs. 6-8).
        body_force: the force (Fx, Fy, N) finally asked for, after scaling, shape (n, 3).
        wheel_force: contact forces f, shape (n, 4) (Eq. 12).
        current: motor currents i, shape (n, 4) (Eq. 13), within the reachable range.
        feedforward_scale: s_ff of :func:`saturation_scales`, shape (n,).
        rotation_scale: s_rot of :func:`saturation_scales`, shape (n,); below 1 means the
            angular acceleration was cut (and the theta integrator frozen).
        linear_scale: s_lin of :func:`saturation_scales`, shape (n,); below 1 means the linear
            acceleration was cut (and the x and y integrators frozen).
        failsafe: True where no valid command arrived within the timeout, shape (n,).
    """

    duty: np.ndarray
    body_velocity: np.ndarray
    command: np.ndarray
    acceleration: np.ndarray
    body_force: np.ndarray
    wheel_force: np.ndarray
    current: np.ndarray
    feedforward_scale: np.ndarray
    rotation_scale: np.ndarray
    linear_scale: np.ndarray
    failsafe: np.ndarray


class ControlLaw:
    """The seed's control law for ``n_robots`` robots of one type, stepped every control period.

    Typical use, per 2 ms tick::

        law = ControlLaw(robot_by_name(), n_robots=10)
        law.set_commands(speed, direction, omega, now)   # when radio commands arrive
        duty = law.step(motor_omega, gyro, now)          # every control period

    Args:
        params: the robot type (``robot.toml``).
        n_robots: number of robots stepped together.
        table: the g^-1 table to look duty ratios up in; the one ``robot.toml`` specifies if None.
    """

    def __init__(self, params: RobotParameters | None = None, n_robots: int = 1,
                 table: DutyTable | None = None) -> None:
        if n_robots < 1:
            raise ValueError(f"n_robots must be at least 1, not {n_robots}")
        self.params = params or robot_by_name()
        self.n_robots = n_robots
        self.motor = MotorModel.from_parameters(self.params)
        self.table = table or table_for_robot(self.params)
        wheels, control, body = self.params.wheels, self.params.control, self.params.body
        self.matrix = kinematics_matrix(wheels.alpha_rad, wheels.beta_rad, wheels.distance_m)
        # omega @ this = Eqs. 4 and 5 in one product.
        self._velocity_per_omega = least_squares_matrix(self.matrix).T * (
            wheels.radius_m / wheels.reduction_ratio)
        self.dt_s = control.control_period_s
        self._kp = np.array([control.kp_x_per_s, control.kp_y_per_s, control.kp_theta_per_s])
        self._ki = np.array([control.ki_x_per_s2, control.ki_y_per_s2, control.ki_theta_per_s2])
        limits = np.array([control.integrator_limit_mps2, control.integrator_limit_mps2,
                           control.integrator_limit_radps2])
        with np.errstate(divide="ignore"):
            self._integral_max = np.where(self._ki > 0.0, limits / self._ki, np.inf)
        # friction_compensation() folded: tanh(Vc @ in) @ out.
        self._friction_in = self.matrix.T / control.friction_epsilon_mps
        self._friction_out = control.wheel_friction_n * self.matrix
        # The rotating-frame terms of Eqs. 9-10: (-M Vy Omega, M Vx Omega, 0).
        self._swap_xy = np.array([1, 0, 2])
        self._coriolis = np.array([-body.mass_kg, body.mass_kg, 0.0])
        self._ones = np.ones(n_robots)
        self._keep = np.ones((n_robots, 3), dtype=bool)
        self._inertia_row = np.array([body.mass_kg, body.mass_kg, body.moment_of_inertia_kgm2])
        self._contact_per_motor = wheels.radius_m / wheels.reduction_ratio
        self._amps_per_newton = wheels.radius_m / (
            wheels.reduction_ratio * self.params.motor.torque_constant_nm_per_a)
        self._traction_amps = self._amps_per_newton * self.params.wheel_traction_force_n
        # F @ this gives the motor currents of Eqs. 12-13 in one product (shape (3, 4)).
        self._amps_per_force = force_distribution_matrix(self.matrix).T * self._amps_per_newton
        self._amps_per_moment = self._amps_per_force[2].copy()
        self._amps_per_linear = self._amps_per_force[:2].copy()
        model = self.motor
        self._volts_over_ohms = model.battery_voltage_v / model.resistance_ohm
        self._emf_over_ohms = model.back_emf_constant_v_s / model.resistance_ohm
        self.max_contact_speed_mps = self._contact_per_motor * (
            model.battery_voltage_v * (1.0 - control.voltage_headroom)
            - model.resistance_ohm * model.no_load_current_a) / model.back_emf_constant_v_s
        self.max_omega_radps = self.params.sensors.gyro_range_radps
        self.curve_force_limit_n = (control.curve_traction_fraction
                                    * self.params.wheel_traction_force_n)
        self.timeout_s = control.failsafe_timeout_s
        self.state = ControlState.zeros(n_robots)

    # --- commands ------------------------------------------------------------------------------

    def limit(self, velocity: np.ndarray) -> np.ndarray:
        """The command limits, in order: the motors' speed and the gyro's range
        (:func:`limit_command`), then the grip of the curve (:func:`grip_limit_command`)."""
        control = self.params.control
        limited = limit_command(self.matrix, velocity, self.max_contact_speed_mps,
                                self.max_omega_radps)
        return grip_limit_command(self.matrix, limited, self.params.body.mass_kg,
                                  control.wheel_friction_n, control.friction_epsilon_mps,
                                  self.curve_force_limit_n)

    def set_commands(self, speed_mps: np.ndarray | float, direction_rad: np.ndarray | float,
                     omega_radps: np.ndarray | float, now_s: float,
                     robots: np.ndarray | None = None) -> np.ndarray:
        """Take new velocity commands in the robot frame, as the radio task would.

        A command is valid when all three numbers are finite and the speed is not negative; an
        invalid one is ignored (the robot keeps its previous command and its fail-safe clock keeps
        running), just as the firmware drops a packet it cannot decode.

        Args:
            speed_mps: commanded speeds (m/s), one per selected robot (or a scalar for all).
            direction_rad: direction of motion from the robot's front, counter-clockwise.
            omega_radps: commanded angular velocities, rad/s.
            now_s: the time the commands arrive, on the clock ``step`` is given.
            robots: indices (or a boolean mask) of the robots the commands are for; all if None.

        Returns:
            Boolean array, True where the command was accepted.
        """
        index = np.arange(self.n_robots) if robots is None else np.asarray(robots)
        if index.dtype == bool:
            index = np.flatnonzero(index)
        speed, direction, omega = np.broadcast_arrays(
            np.asarray(speed_mps, dtype=float), np.asarray(direction_rad, dtype=float),
            np.asarray(omega_radps, dtype=float), index)[:3]
        valid = (np.isfinite(speed) & np.isfinite(direction) & np.isfinite(omega)
                 & (speed >= 0.0))
        accepted = index[valid]
        wanted = command_velocity(speed[valid], direction[valid], omega[valid])
        self.state.command[accepted] = self.limit(wanted)
        self.state.last_command_s[accepted] = now_s
        return valid

    def set_robot_command(self, robot: int, command: RobotCommand, now_s: float) -> bool:
        """Take one robot's :class:`~framework.world.state.RobotCommand` (motion fields only)."""
        accepted = self.set_commands(command.speed_mps, command.direction_rad,
                                     command.omega_radps, now_s, robots=np.array([robot]))
        return bool(accepted[0])

    def reset(self, robots: np.ndarray | None = None) -> None:
        """Forget commands and integrators (all robots, or the selected ones): fail-safe again."""
        index = slice(None) if robots is None else robots
        self.state.command[index] = 0.0
        self.state.integral[index] = 0.0
        self.state.last_command_s[index] = -np.inf

    # --- the 2 ms step ---------------------------------------------------------------------------

    def step(self, motor_omega: np.ndarray, gyro_radps: np.ndarray, now_s: float) -> np.ndarray:
        """One control period for every robot: sensors in, duty ratios out (Eqs. 4-14).

        Args:
            motor_omega: motor shaft angular velocities, rad/s, shape (n, 4), wheels in the
                order of :func:`kinematics_matrix`.
            gyro_radps: yaw rates from the gyros, rad/s, shape (n,).
            now_s: the current time, on the clock :meth:`set_commands` is given.

        Returns:
            Duty ratios in [-1, 1], shape (n, 4).
        """
        return self._step(motor_omega, gyro_radps, now_s, detailed=False)

    def step_detailed(self, motor_omega: np.ndarray, gyro_radps: np.ndarray,
                      now_s: float) -> ControlStep:
        """Like :meth:`step`, returning every intermediate quantity as a :class:`ControlStep`."""
        return self._step(motor_omega, gyro_radps, now_s, detailed=True)

    def _step(self, motor_omega: np.ndarray, gyro_radps: np.ndarray, now_s: float,
              detailed: bool):
        # Written for speed (one numpy call per line, matrices folded at construction); the pure
        # functions above are the readable form of each line and the tests check both agree.
        state = self.state
        omega = np.asarray(motor_omega, dtype=float)
        # Eqs. 4-5: the least-squares body velocity, with the gyro's Omega.
        velocity = omega @ self._velocity_per_omega
        velocity[:, 2] = gyro_radps

        failsafe = state.last_command_s <= now_s - self.timeout_s
        if np.count_nonzero(failsafe):
            # Stop: command zero and hold the integrators at zero, so that a stale integral
            # cannot push the robot while the command is gone or when commands resume.
            state.command[failsafe] = 0.0
            state.integral[failsafe] = 0.0
        command = state.command

        # Eqs. 6-8 with a clamped integrator.
        error = command - velocity
        integral = np.minimum(np.maximum(state.integral + error * self.dt_s,
                                         -self._integral_max), self._integral_max)
        acceleration = self._kp * error + self._ki * integral

        # Eqs. 9-11 in three parts (friction feedforward, angular acceleration, linear force
        # with the rotating-frame terms) so that saturation can shorten them in that order of
        # priority; then Eqs. 12-13 for each part (currents are linear in the force).
        # The rotating-frame terms of Eqs. 9-10 with the Omega the command explains (the gyro's
        # reading clipped to between 0 and the commanded Omega) are feedforward; the rest, an
        # uncommanded spin's, is served with the linear force, after the angular acceleration.
        omega_c = command[:, 2:3]
        omega_ff = np.minimum(np.maximum(velocity[:, 2:3], np.minimum(omega_c, 0.0)),
                              np.maximum(omega_c, 0.0))
        swapped = velocity[:, self._swap_xy] * self._coriolis
        feedforward = np.tanh(command @ self._friction_in) @ self._friction_out
        feedforward += swapped * omega_ff
        inertial = acceleration * self._inertia_row
        inertial += swapped * (velocity[:, 2:3] - omega_ff)
        amps_ff = feedforward @ self._amps_per_force
        amps_rot = inertial[:, 2:3] * self._amps_per_moment
        amps_lin = inertial[:, :2] @ self._amps_per_linear

        # What each motor can deliver at its speed (full duty either way), and what the floor
        # can take before the wheel slips.
        emf = omega * self._emf_over_ohms
        high = np.minimum(self._volts_over_ohms - emf, self._traction_amps)
        low = np.maximum(-self._volts_over_ohms - emf, -self._traction_amps)
        held = amps_ff + amps_rot
        current = held + amps_lin
        if not np.count_nonzero((current > high) | (current < low)):
            s_ff = s_rot = s_lin = self._ones
            state.integral = integral
        else:
            # Decided robot by robot, so that a robot's duty never depends on which other robots
            # share the batch (the C firmware steps each robot alone): a robot within its limits
            # keeps all three parts; one where only the linear part is too much (the common
            # case) has it shortened; one whose feedforward and rotation alone do not fit goes
            # through saturation_scales.
            over = ((current > high) | (current < low)).any(axis=1)
            s_ff = s_rot = self._ones
            s_lin = _fit_scale(amps_lin, np.maximum(high - held, _ROOM_EPS),
                               np.maximum(held - low, _ROOM_EPS))
            s_lin = np.where(over, s_lin, 1.0)
            full = over & ((held > high) | (held < low)).any(axis=1)
            if np.count_nonzero(full):
                full_ff, full_rot, full_lin = saturation_scales(amps_ff, amps_rot, amps_lin,
                                                                low, high)
                s_ff = np.where(full, full_ff, 1.0)
                s_rot = np.where(full, full_rot, 1.0)
                s_lin = np.where(full, full_lin, s_lin)
                held = amps_ff * s_ff[:, np.newaxis] + amps_rot * s_rot[:, np.newaxis]
            current = held + amps_lin * s_lin[:, np.newaxis]
            current = np.minimum(np.maximum(current, low), high)
            # Anti-windup: an axis integrates only where its part of the demand was met.
            keep = self._keep
            keep[:, 0] = s_lin >= 1.0
            keep[:, 1] = keep[:, 0]
            keep[:, 2] = s_rot >= 1.0
            state.integral = np.where(keep, integral, state.integral)

        # Eq. 14 by table look-up.
        duty = lookup_duty(self.table, current, omega)
        if not detailed:
            return duty
        scales = np.stack([s_lin, s_lin, s_rot], axis=1)
        return ControlStep(
            duty=duty, body_velocity=velocity, command=command.copy(),
            acceleration=acceleration,
            body_force=feedforward * s_ff[:, np.newaxis] + inertial * scales,
            wheel_force=current / self._amps_per_newton, current=current,
            feedforward_scale=np.array(s_ff), rotation_scale=np.array(s_rot),
            linear_scale=np.array(s_lin), failsafe=failsafe)
