"""Robots as rigid bodies: Newton's second law, traction, sensors, walls and collisions."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from framework.world.robot import robot_by_name
from sim.physics import PhysicsWorld
from sim.physics_config import (
    BallConfig,
    DriveConfig,
    PhysicsConfig,
    RobotBodyConfig,
    truncated_disc_moment,
)

UNDAMPED = PhysicsConfig(ball=BallConfig(0.0, 0.0),
                         drive=DriveConfig(linear_damping_n_per_mps=0.0))


def wheel_matrix_by_hand(config: RobotBodyConfig) -> np.ndarray:
    """Rows (d_x, d_y, r x d) from the wheel positions and directions (Eqs. 1-3)."""
    rows = []
    for (px, py), (dx, dy) in zip(config.wheel_positions_m, config.wheel_directions):
        rows.append([dx, dy, px * dy - py * dx])
    return np.array(rows)


def wheel_forces_for(config: RobotBodyConfig, body_force: np.ndarray) -> np.ndarray:
    """Norm-minimising wheel forces for a body-frame (Fx, Fy, N): Eq. (12)."""
    a = wheel_matrix_by_hand(config)
    return a @ np.linalg.inv(a.T @ a) @ body_force


def lone_robot(config: PhysicsConfig = UNDAMPED, heading: float = 0.0) -> PhysicsWorld:
    world = PhysicsWorld("ssl2010", n_per_team=1, config=config)
    world.place_robot(0, 0, 0.0, 0.0, heading)
    world.place_robot(1, 0, 2.5, 1.8, 0.0)
    world.place_ball(-2.5, -1.8)
    return world


def test_seed_wheel_matrix_rows_one_to_three_match_eq2() -> None:
    config = RobotBodyConfig()
    alpha, beta, length = math.radians(57.0), math.radians(45.0), 0.080
    eq2_rows_1_to_3 = np.array([[-math.sin(beta), -math.cos(beta), length],
                                [math.sin(alpha), math.cos(alpha), length],
                                [-math.sin(alpha), math.cos(alpha), length]])
    assert np.allclose(config.wheel_matrix[:3], eq2_rows_1_to_3)
    assert np.allclose(config.wheel_matrix, wheel_matrix_by_hand(config))


def test_the_default_body_is_the_robot_models_but_for_the_moment_of_inertia() -> None:
    # The defaults come from framework/world/robot.toml (seed Table 1: 2.2 kg, 175 mm wide,
    # 162.5 mm long, 146 mm high, 30.5 mm wheels, 72 mm dribbler); only the moment of inertia
    # defaults to the uniform truncated disc's instead of robot.toml's 0.0087 kg m^2.
    config = RobotBodyConfig()
    assert (config.mass_kg, config.radius_m, config.height_m) == (2.2, 0.0875, 0.146)
    assert config.front_distance_m == pytest.approx(0.1625 - 0.0875, abs=1e-12)
    assert (config.wheel_radius_m, config.dribbler_length_m) == (0.0305, 0.072)
    model = PhysicsConfig.from_robot_parameters(robot_by_name())
    assert replace(model.robot, moment_kgm2=None) == config
    assert (model.drive, model.kicker) == (PhysicsConfig().drive, PhysicsConfig().kicker)


def test_moment_of_inertia_is_that_of_the_truncated_disc() -> None:
    config = RobotBodyConfig()
    # Independent check: integrate r^2 over a fine grid of the shape.
    h = 0.0002
    xs = np.arange(-config.radius_m, config.radius_m, h) + h / 2
    x, y = np.meshgrid(xs, xs)
    inside = (x**2 + y**2 <= config.radius_m**2) & (x <= config.front_distance_m)
    area = inside.sum() * h * h
    polar = ((x**2 + y**2) * inside).sum() * h * h
    assert config.moment == pytest.approx(config.mass_kg * polar / area, rel=2e-3)
    assert config.moment == pytest.approx(0.00821, abs=1e-5)
    # A full disc is the limit d = R.
    assert truncated_disc_moment(2.0, 0.1, 0.1) == pytest.approx(0.5 * 2.0 * 0.1**2)


def test_constant_wheel_forces_give_acceleration_f_over_m() -> None:
    heading = 0.6
    world = lone_robot(heading=heading)
    body_force = np.array([3.0, -1.5, 0.0])
    forces = np.zeros((2, 4))
    forces[0] = wheel_forces_for(world.config.robot, body_force)
    steps = 200
    for _ in range(steps):
        world.step(forces)
    velocity = world.state().robot_velocity[0]
    c, s = math.cos(heading), math.sin(heading)
    world_force = np.array([c * body_force[0] - s * body_force[1],
                            s * body_force[0] + c * body_force[1]])
    acceleration = velocity[:2] / (steps * 0.002)
    assert np.allclose(acceleration, world_force / 2.2, atol=1e-9)
    assert abs(velocity[2]) < 1e-9
    # Position: x = sum of v_k dt with v_k = a k dt (velocity integrated first, then position).
    expected_travel = world_force / 2.2 * 0.002**2 * steps * (steps - 1) / 2
    assert np.allclose(world.state().robot_pose[0, :2], expected_travel, atol=1e-9)


def test_constant_moment_gives_angular_acceleration_n_over_i() -> None:
    world = lone_robot()
    forces = np.zeros((2, 4))
    forces[0] = wheel_forces_for(world.config.robot, np.array([0.0, 0.0, 0.05]))
    for _ in range(100):
        world.step(forces)
    omega = world.state().robot_velocity[0, 2]
    assert omega / 0.2 == pytest.approx(0.05 / world.config.robot.moment, rel=1e-9)
    assert np.allclose(world.state().robot_velocity[0, :2], 0.0, atol=1e-12)


def test_traction_caps_each_wheel_at_mu_m_g_over_four() -> None:
    world = lone_robot()
    directions = np.array(world.config.robot.wheel_directions)
    forces = np.zeros((2, 4))
    forces[0] = 50.0 * np.sign(directions[:, 0])  # far beyond traction, all pushing forwards
    for _ in range(100):
        world.step(forces)
    per_wheel = 0.7 * 2.2 * 9.80665 / 4.0
    expected = per_wheel * np.abs(directions[:, 0]).sum() / 2.2  # about 5.3 m/s^2
    assert world.state().robot_velocity[0, 0] / 0.2 == pytest.approx(expected, rel=1e-9)


def test_wheel_damping_decays_a_coasting_robot_with_time_constant_m_over_c() -> None:
    world = lone_robot(PhysicsConfig())
    world.place_robot(0, 0, 0.0, 0.0, 0.0, vx=1.0, omega=2.0)
    for _ in range(500):
        world.step(np.zeros((2, 4)))
    tau = 2.2 / 0.22
    velocity = world.state().robot_velocity[0]
    assert velocity[0] == pytest.approx(math.exp(-1.0 / tau), rel=1e-9)
    assert velocity[2] == pytest.approx(2.0 * math.exp(-1.0 / tau), rel=1e-9)


def test_wheel_speeds_are_contact_point_velocities_along_the_drive_over_the_radius() -> None:
    world = lone_robot(heading=1.1)
    vx, vy, omega = 0.8, -0.4, 2.5
    world.place_robot(0, 0, 0.0, 0.0, 1.1, vx, vy, omega)
    config = world.config.robot
    c, s = math.cos(1.1), math.sin(1.1)
    expected = []
    for (px, py), (dx, dy) in zip(config.wheel_positions_m, config.wheel_directions):
        # World velocity of the contact point, then into the body frame, along the drive.
        wx, wy = c * px - s * py, s * px + c * py
        point = np.array([vx - omega * wy, vy + omega * wx])
        body = np.array([c * point[0] + s * point[1], -s * point[0] + c * point[1]])
        expected.append(body @ np.array([dx, dy]) / config.wheel_radius_m)
    assert np.allclose(world.wheel_speeds()[0], expected, atol=1e-12)
    assert world.gyro()[0] == pytest.approx(omega)
    assert world.wheel_speeds().shape == (2, 4) and world.gyro().shape == (2,)


def kinetic_energy(world: PhysicsWorld) -> float:
    state = world.state()
    mass, moment = world.config.robot.mass_kg, world.config.robot.moment
    return float(0.5 * mass * np.sum(state.robot_velocity[:, :2] ** 2)
                 + 0.5 * moment * np.sum(state.robot_velocity[:, 2] ** 2)
                 + 0.5 * world.field.ball_mass_kg * np.sum(state.ball_velocity**2))


def test_robot_robot_collisions_do_not_create_energy() -> None:
    rng = np.random.default_rng(11)
    world = PhysicsWorld("ssl2010", n_per_team=1, config=UNDAMPED)
    world.place_ball(-2.5, -1.8)
    forces = np.zeros((2, 4))
    collided = 0
    for _ in range(200):
        distance = 0.3
        direction = rng.uniform(-math.pi, math.pi)
        offset = 0.5 * distance * np.array([math.cos(direction), math.sin(direction)])
        aim = rng.normal(0.0, 0.05, 2)
        speeds = rng.uniform(0.5, 3.0, 2)
        world.place_robot(0, 0, *(-offset), rng.uniform(-math.pi, math.pi),
                          *(speeds[0] * (offset + aim) / np.hypot(*(offset + aim))),
                          rng.uniform(-8.0, 8.0))
        world.place_robot(1, 0, *offset, rng.uniform(-math.pi, math.pi),
                          *(-speeds[1] * offset / np.hypot(*offset)), rng.uniform(-8.0, 8.0))
        before = kinetic_energy(world)
        for _ in range(100):
            world.step(forces)
            assert kinetic_energy(world) <= before + 1e-9
        collided += kinetic_energy(world) < before - 1e-6
    assert collided > 150


def test_ball_wall_collisions_do_not_create_energy() -> None:
    rng = np.random.default_rng(12)
    world = PhysicsWorld("ssl2010", n_per_team=0, config=UNDAMPED)
    outer_y = world.field.half_width_m + world.field.boundary_width_m
    for _ in range(300):
        angle = rng.uniform(0.15, math.pi - 0.15)
        speed = rng.uniform(1.0 / math.sin(angle), 10.0)  # at least 1 m/s towards the wall
        world.place_ball(rng.uniform(-1.0, 1.0), outer_y - 0.2, speed * math.cos(angle),
                         speed * math.sin(angle))
        before = 0.5 * 0.046 * speed**2
        rebound = None
        for _ in range(200):
            world.step(np.zeros((0, 4)))
            velocity = world.state().ball_velocity
            assert 0.5 * 0.046 * np.sum(velocity**2) <= before * (1 + 1e-12)
            if rebound is None and velocity[1] < 0.0:
                rebound = velocity
        # The normal part comes back with the configured restitution 0.6.
        assert -rebound[1] == pytest.approx(0.6 * speed * math.sin(angle), rel=1e-6)


def robot_clear_of_walls(world: PhysicsWorld, pose: np.ndarray, tolerance: float) -> bool:
    """True if the robot's hull reaches no deeper than ``tolerance`` into any wall."""
    field, config = world.field, world.config.robot
    hull = np.array(config.hull_vertices())
    c, s = math.cos(pose[2]), math.sin(pose[2])
    points = hull @ np.array([[c, s], [-s, c]]) + pose[:2]
    outer_x = field.half_length_m + field.boundary_width_m + tolerance
    outer_y = field.half_width_m + field.boundary_width_m + tolerance
    if np.any(np.abs(points[:, 0]) > outer_x) or np.any(np.abs(points[:, 1]) > outer_y):
        return False
    g, d, t = field.goal_width_m / 2, field.goal_depth_m, field.goal_wall_thickness_m
    line = field.half_length_m
    for sign in (1.0, -1.0):
        for x0, y0, x1, y1 in ((line, g, line + d + t, g + t), (line, -g - t, line + d + t, -g),
                               (line + d, -g - t, line + d + t, g + t)):
            xa, xb = sorted((sign * x0, sign * x1))
            inside = ((points[:, 0] > xa + tolerance) & (points[:, 0] < xb - tolerance)
                      & (points[:, 1] > y0 + tolerance) & (points[:, 1] < y1 - tolerance))
            if np.any(inside):
                return False
    return True


@pytest.mark.parametrize("field_name", ["ssl2010", "division_b"])
def test_robots_driven_at_the_walls_at_full_force_never_leave_the_field(field_name: str) -> None:
    rng = np.random.default_rng(5)
    world = PhysicsWorld(field_name, config=replace(PhysicsConfig(),
                                                    drive=DriveConfig(wheel_floor_friction=1.0)))
    field = world.field
    directions = np.array(world.config.robot.wheel_directions)
    n = world.n_robots
    # Start every robot near a wall or a goal, facing it, and push forwards at full traction
    # (some also turning): for 3 s they grind into walls, corners, goals and each other.
    for index in range(n):
        team, robot_id = divmod(index, world.n_per_team)
        if index % 3 == 0:  # at a goal
            x = (field.half_length_m - 0.3) * (1 if index % 2 else -1)
            y = rng.uniform(-0.5, 0.5)
        else:
            x = rng.uniform(-field.half_length_m, field.half_length_m)
            y = (field.half_width_m - 0.2) * (1 if index % 2 else -1)
        heading = math.atan2(0.0, x) if index % 3 == 0 else math.atan2(y, 0.0)
        world.place_robot(team, robot_id, x, y, heading + rng.uniform(-0.6, 0.6))
    forces = np.zeros((n, 4))
    forces[:] = 100.0 * np.sign(directions[:, 0])
    forces[::4] += 30.0  # the same sign on every wheel: a strong turn as well
    for _ in range(1500):
        world.step(forces)
        for pose in world.state().robot_pose:
            assert robot_clear_of_walls(world, pose, tolerance=0.005)
