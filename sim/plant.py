"""A simple rigid-body plant for N omni-wheel robots, to test the control law without pymunk.

Each robot is a rigid body of mass M and inertia I on a plane, pushed by its four wheels' contact
forces (Eq. 3, ``F = A^T f``); wheel speeds follow the body velocity (Eqs. 1 and 4, no slip in
the kinematics), and each wheel's force comes from :class:`firmware.motor.MotorModel` (PWM duty ->
current with back-EMF -> torque minus friction -> gear -> force, capped by traction).

What the control law does not know and this plant does: the gear efficiency and the rotors'
inertia seen through the gear; the motors' Coulomb friction is in both (the law compensates it,
Eqs. 9-11). Newton-Euler in the body frame, with each rotor obeying ``J dw_j/dt = tau_j - (r/N)
f_j`` and ``w_j = (N/r) (A V)_j`` (the wheel turns with the contact point; the axle turns with
the body, which only loads the bearings)::

    (diag(M, M, I) + J (N/r)^2 A^T A) dV/dt = A^T f + (M Omega Vy, -M Omega Vx, 0)

where ``f`` are the drive forces ``eta N tau / r``. Without the rotors these are the seed's
Eqs. 9-11 without the gammas. The rotors add inertia to ``dV/dt`` only: the wheel constraint is
nonholonomic, so treating ``1/2 V^T M_eff V`` as a free body's energy (Kirchhoff's equations)
would invent a moment ``Vx Vy (M_yy - M_xx)`` that no wheel exerts.
Integration: explicit Euler with a few sub-steps per control period (the mechanical time
constants are hundreds of milliseconds, the sub-step a fraction of a millisecond).

:func:`closed_loop` runs a control law against the plant (radio commands every radio period, a
control step every control period) and :func:`step_metrics` measures a step response; the
firmware's C binding can be run through the same functions.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from firmware.motor import MotorModel
from framework.world.robot import RobotParameters, robot_by_name
from sim.control import kinematics_matrix


@dataclass
class PlantState:
    """Pose in the world frame and velocity in the body frame, arrays over robots.

    Attributes:
        pose: (x, y, heading) in m, m, rad, shape (n, 3).
        velocity: (Vx, Vy, Omega) in the robot frame, m/s, m/s, rad/s, shape (n, 3).
    """

    pose: np.ndarray
    velocity: np.ndarray


class RigidBodyPlant:
    """N robots on an open plane, driven by duty ratios.

    Args:
        params: the robot type (``robot.toml``).
        n_robots: number of robots.
        motor: the drive model; the one ``params`` describes if None.
        rotor_inertia: include the rotors' inertia seen through the gear.
        substeps: integration sub-steps per :meth:`step`.
    """

    def __init__(self, params: RobotParameters | None = None, n_robots: int = 1,
                 motor: MotorModel | None = None, rotor_inertia: bool = True,
                 substeps: int = 4) -> None:
        self.params = params or robot_by_name()
        self.n_robots = n_robots
        self.motor = motor or MotorModel.from_parameters(self.params)
        wheels, body = self.params.wheels, self.params.body
        self.matrix = kinematics_matrix(wheels.alpha_rad, wheels.beta_rad, wheels.distance_m)
        inertia = np.diag([body.mass_kg, body.mass_kg, body.moment_of_inertia_kgm2])
        if rotor_inertia:
            # Each rotor resists dw_j/dt = (N / r) (A dV/dt)_j with J, seen at the body as
            # J (N / r)^2 A^T A.
            reflected = self.motor.rotor_inertia_kgm2 * (wheels.reduction_ratio
                                                         / wheels.radius_m) ** 2
            inertia = inertia + reflected * self.matrix.T @ self.matrix
        self.mass_matrix = inertia
        self._inverse_mass = np.linalg.inv(inertia)
        self._motor_per_contact = wheels.reduction_ratio / wheels.radius_m
        self.substeps = substeps
        self.state = PlantState(np.zeros((n_robots, 3)), np.zeros((n_robots, 3)))

    def motor_omega(self) -> np.ndarray:
        """Motor shaft angular velocities (rad/s, shape (n, 4)): what the encoders read."""
        return (self.state.velocity @ self.matrix.T) * self._motor_per_contact

    def gyro(self) -> np.ndarray:
        """Yaw rates (rad/s, shape (n,)) as the gyro reads them (clipped to its range)."""
        limit = self.params.sensors.gyro_range_radps
        return np.clip(self.state.velocity[:, 2], -limit, limit)

    def world_velocity(self) -> np.ndarray:
        """Linear velocity in the world frame, (vx, vy) in m/s, shape (n, 2)."""
        heading = self.state.pose[:, 2]
        cos, sin = np.cos(heading), np.sin(heading)
        vx, vy = self.state.velocity[:, 0], self.state.velocity[:, 1]
        return np.stack([cos * vx - sin * vy, sin * vx + cos * vy], axis=-1)

    def step(self, duty: np.ndarray, dt_s: float) -> None:
        """Hold the duty ratios (shape (n, 4)) for ``dt_s`` seconds and advance every robot."""
        h = dt_s / self.substeps
        duty = np.asarray(duty, dtype=float)
        mass = self.params.body.mass_kg
        for _ in range(self.substeps):
            velocity = self.state.velocity
            force = self.motor.wheel_force(duty, self.motor_omega())
            rate = force @ self.matrix  # Eq. 3
            spin = velocity[:, 2]
            rate[:, 0] += mass * spin * velocity[:, 1]
            rate[:, 1] -= mass * spin * velocity[:, 0]
            self.state.velocity = velocity + h * (rate @ self._inverse_mass)
            self._advance_pose(h)

    def _advance_pose(self, h: float) -> None:
        pose = self.state.pose
        heading = pose[:, 2]
        cos, sin = np.cos(heading), np.sin(heading)
        vx, vy, spin = (self.state.velocity[:, 0], self.state.velocity[:, 1],
                        self.state.velocity[:, 2])
        pose[:, 0] += h * (cos * vx - sin * vy)
        pose[:, 1] += h * (sin * vx + cos * vy)
        pose[:, 2] += h * spin


# --- closed-loop runs and step-response figures ---------------------------------------------

CommandSource = Callable[[float], "tuple[np.ndarray, np.ndarray, np.ndarray] | None"]
"""``commands(t)`` gives (speed, direction, omega) arrays for all robots at radio time t, or None
when no packet arrives (the radio fell silent)."""


@dataclass(frozen=True)
class Trajectory:
    """A closed-loop run, sampled after every control period.

    Attributes:
        times_s: time at the end of each control period, shape (T,).
        velocity: body-frame (Vx, Vy, Omega), shape (T, n, 3).
        world_velocity: world-frame (vx, vy), shape (T, n, 2).
        pose: world-frame (x, y, heading), shape (T, n, 3).
        duty: the duty ratios applied during each period, shape (T, n, 4).
    """

    times_s: np.ndarray
    velocity: np.ndarray
    world_velocity: np.ndarray
    pose: np.ndarray
    duty: np.ndarray


class _Law(Protocol):
    def set_commands(self, speed_mps: np.ndarray, direction_rad: np.ndarray,
                     omega_radps: np.ndarray, now_s: float) -> np.ndarray: ...

    def step(self, motor_omega: np.ndarray, gyro_radps: np.ndarray,
             now_s: float) -> np.ndarray: ...


def closed_loop(law: _Law, plant: RigidBodyPlant, commands: CommandSource,
                duration_s: float, control_period_s: float | None = None,
                radio_period_s: float | None = None) -> Trajectory:
    """Run a control law (anything with ``set_commands`` and ``step``) against the plant.

    Every radio period the law gets ``commands(t)`` (unless it is None); every control period it
    reads the plant's encoders and gyro, and the plant holds its duty ratios for the period.

    Args:
        law: e.g. :class:`sim.control.ControlLaw`, or a binding of the C firmware.
        plant: the robots; they start from the plant's current state.
        commands: see :data:`CommandSource`.
        duration_s: how long to run.
        control_period_s: defaults to the robot's control period (2 ms).
        radio_period_s: defaults to the robot's radio period (1/60 s).
    """
    control = plant.params.control
    dt = control.control_period_s if control_period_s is None else control_period_s
    radio = control.radio_period_s if radio_period_s is None else radio_period_s
    steps = int(round(duration_s / dt))
    n = plant.n_robots
    velocity = np.empty((steps, n, 3))
    world = np.empty((steps, n, 2))
    pose = np.empty((steps, n, 3))
    duty_log = np.empty((steps, n, 4))
    next_radio = 0.0
    for k in range(steps):
        now = k * dt
        if now >= next_radio - 1e-12:
            next_radio += radio
            packet = commands(now)
            if packet is not None:
                law.set_commands(*packet, now)
        duty = law.step(plant.motor_omega(), plant.gyro(), now)
        plant.step(duty, dt)
        velocity[k] = plant.state.velocity
        world[k] = plant.world_velocity()
        pose[k] = plant.state.pose
        duty_log[k] = duty
    times = (np.arange(steps) + 1) * dt
    return Trajectory(times, velocity, world, pose, duty_log)


def constant_commands(n_robots: int, speed_mps: float, direction_rad: float,
                      omega_radps: float) -> CommandSource:
    """A :data:`CommandSource` that sends the same command to every robot, forever."""
    packet = (np.full(n_robots, float(speed_mps)), np.full(n_robots, float(direction_rad)),
              np.full(n_robots, float(omega_radps)))
    return lambda _t: packet


@dataclass(frozen=True)
class StepMetrics:
    """Figures of a step response from rest to ``target``.

    Attributes:
        overshoot: (peak - target) / target, 0 if the response never passes the target.
        settling_time_s: time after which the response stays within ``band`` of the target.
        rise_time_s: first time the response reaches 90 % of the target.
        final: the last sample.
    """

    overshoot: float
    settling_time_s: float
    rise_time_s: float
    final: float


def step_metrics(times_s: np.ndarray, signal: np.ndarray, target: float,
                 band: float = 0.02) -> StepMetrics:
    """Overshoot, settling time (within ``band`` of ``target``) and 90 % rise time of a step."""
    signal = np.asarray(signal, dtype=float)
    overshoot = max(0.0, (float(np.max(signal)) - target) / target)
    outside = np.flatnonzero(np.abs(signal - target) > band * abs(target))
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] + 1 < len(times_s):
        settling = float(times_s[outside[-1] + 1])
    else:
        settling = math.inf
    reached = np.flatnonzero(signal >= 0.9 * target)
    rise = float(times_s[reached[0]]) if reached.size else math.inf
    return StepMetrics(overshoot, settling, rise, float(signal[-1]))
