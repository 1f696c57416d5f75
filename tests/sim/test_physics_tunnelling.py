"""Nothing tunnels: a 10 m/s ball (the seed's shoot speed) never passes a wall, a goal or a robot.

At 10 m/s the ball moves 20 mm per 2 ms step, less than its 21.5 mm radius, so whenever it
reaches a wall its centre is still outside it and the contact pushes it back the right way. The
tests check the consequence: over thousands of seeded random shots, the ball's centre is never
more than one step's travel (20 mm) deep inside any wall (passing the 20 mm goal walls would need
31.5 mm) and never inside a robot. The wall boxes are rebuilt here from the field dimensions,
independently of the implementation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from framework.world.field import FieldGeometry
from sim.physics import PhysicsWorld

SPEED = 10.0
STEP_TRAVEL = SPEED * 0.002


def wall_boxes(field: FieldGeometry) -> list[tuple[float, float, float, float]]:
    """Every solid region as (x0, y0, x1, y1): outer walls (far beyond) and goal walls."""
    outer_x = field.half_length_m + field.boundary_width_m
    outer_y = field.half_width_m + field.boundary_width_m
    far = 10.0
    boxes = [(-far, -far, far, -outer_y), (-far, outer_y, far, far),
             (-far, -far, -outer_x, far), (outer_x, -far, far, far)]
    g, d, t, line = (field.goal_width_m / 2.0, field.goal_depth_m, field.goal_wall_thickness_m,
                     field.half_length_m)
    for sign in (1.0, -1.0):
        for x0, y0, x1, y1 in ((line, g, line + d + t, g + t), (line, -g - t, line + d + t, -g),
                               (line + d, -g - t, line + d + t, g + t)):
            xa, xb = sorted((sign * x0, sign * x1))
            boxes.append((xa, y0, xb, y1))
    return boxes


def depth_inside(boxes: list, x: float, y: float, radius: float) -> float:
    """How deep the ball (centre x, y) reaches into the deepest wall (m); <= 0 if clear."""
    deepest = -math.inf
    for x0, y0, x1, y1 in boxes:
        # Distance from the centre to the box (negative inside), minus the radius gives overlap.
        dx = max(x0 - x, 0.0, x - x1)
        dy = max(y0 - y, 0.0, y - y1)
        outside = math.hypot(dx, dy)
        if outside == 0.0:
            outside = -min(x - x0, x1 - x, y - y0, y1 - y)
        deepest = max(deepest, radius - outside)
    return deepest


def shoot(world: PhysicsWorld, boxes: list, start: np.ndarray, direction: float,
          steps: int) -> float:
    """Shoot the ball; return the deepest wall penetration seen."""
    world.place_ball(*start, SPEED * math.cos(direction), SPEED * math.sin(direction))
    radius = world.field.ball_radius_m
    deepest = -math.inf
    forces = np.zeros((world.n_robots, 4))
    for _ in range(steps):
        world.step(forces)
        x, y = world.state().ball_position
        deepest = max(deepest, depth_inside(boxes, x, y, radius))
    return deepest


def random_start(rng: np.random.Generator, world: PhysicsWorld, boxes: list) -> np.ndarray:
    field = world.field
    radius = field.ball_radius_m
    outer_x = field.half_length_m + field.boundary_width_m
    outer_y = field.half_width_m + field.boundary_width_m
    while True:
        point = rng.uniform([-outer_x, -outer_y], [outer_x, outer_y])
        near_wall = min(outer_x - abs(point[0]), outer_y - abs(point[1])) < 0.4
        near_goal = abs(abs(point[0]) - field.half_length_m) < 0.4 and abs(point[1]) < 0.8
        if (near_wall or near_goal) and depth_inside(boxes, *point, radius + 0.001) < 0.0:
            return point


def test_ten_mps_ball_never_passes_the_field_walls_or_goal_walls() -> None:
    rng = np.random.default_rng(20260101)
    for field_name in ("ssl2010", "division_b"):
        world = PhysicsWorld(field_name, n_per_team=0)
        boxes = wall_boxes(world.field)
        worst = -math.inf
        for _ in range(1500):
            start = random_start(rng, world, boxes)
            worst = max(worst, shoot(world, boxes, start, rng.uniform(0.0, math.tau), 30))
        assert worst <= STEP_TRAVEL + 1e-6, f"{field_name}: {worst * 1000:.2f} mm into a wall"


def test_ten_mps_ball_never_passes_a_goal_back_wall_or_side_wall() -> None:
    rng = np.random.default_rng(7)
    world = PhysicsWorld("ssl2010", n_per_team=0)
    field = world.field
    boxes = wall_boxes(field)
    g, d, line = field.goal_width_m / 2.0, field.goal_depth_m, field.half_length_m
    worst = -math.inf
    for shot in range(1500):
        sign = 1.0 if shot % 2 else -1.0
        if shot % 3:
            # From the field into the goal, aimed at the back wall or the inside of a side wall.
            start = np.array([sign * rng.uniform(line - 0.6, line - 0.05), rng.uniform(-0.5, 0.5)])
            target = np.array([sign * (line + d), rng.uniform(-g, g)]) if shot % 3 == 1 else \
                np.array([sign * rng.uniform(line, line + d), rng.choice([-g, g])])
        else:
            # From the boundary beside the goal, at the outside of a side wall.
            side = rng.choice([-1.0, 1.0])
            start = np.array([sign * rng.uniform(line + 0.03, line + 0.22),
                              side * rng.uniform(g + 0.08, g + 0.3)])
            target = np.array([sign * rng.uniform(line, line + d + 0.02),
                               side * (g + field.goal_wall_thickness_m)])
        offset = target - start
        worst = max(worst, shoot(world, boxes, start, math.atan2(offset[1], offset[0]), 40))
    assert worst <= STEP_TRAVEL + 1e-6, f"{worst * 1000:.2f} mm into a goal wall"


def inside_robot(world: PhysicsWorld, robot_pose: np.ndarray, x: float, y: float) -> bool:
    """True if the point is inside the robot's hull (circle cut by the flat front)."""
    config = world.config.robot
    dx, dy = x - robot_pose[0], y - robot_pose[1]
    c, s = math.cos(robot_pose[2]), math.sin(robot_pose[2])
    local_x = c * dx + s * dy
    return math.hypot(dx, dy) < config.radius_m and local_x < config.front_distance_m


def test_ten_mps_ball_never_passes_through_a_robot() -> None:
    rng = np.random.default_rng(42)
    world = PhysicsWorld("ssl2010", n_per_team=1)
    world.place_robot(1, 0, 2.0, 1.5, 0.0)
    forces = np.zeros((2, 4))
    hits = 0
    for shot in range(2000):
        heading = rng.uniform(-math.pi, math.pi)
        # A third of the shots meet a robot that moves at up to 1 m/s itself.
        speed = rng.uniform(0.0, 1.0) if shot % 3 == 0 else 0.0
        move = rng.uniform(-math.pi, math.pi)
        world.place_robot(0, 0, 0.0, 0.0, heading, speed * math.cos(move),
                          speed * math.sin(move), 0.0)
        aim = rng.uniform(-0.07, 0.07, 2)
        approach = rng.uniform(-math.pi, math.pi)
        start = aim + 0.35 * np.array([math.cos(approach), math.sin(approach)])
        world.place_ball(*start, -SPEED * math.cos(approach), -SPEED * math.sin(approach))
        touched = False
        for _ in range(45):
            world.step(forces)
            state = world.state()
            x, y = state.ball_position
            assert not inside_robot(world, state.robot_pose[0], x, y), f"shot {shot} tunnelled"
            touched = touched or any(e.robot_index == 0 for e in world.touches)
        hits += touched
    assert hits > 1900  # the shots really met the robot


@pytest.mark.parametrize("dribbler", [0, 3])
@pytest.mark.parametrize("where", ["touch_line", "touch_line_askew", "goal_corner"])
def test_ball_pinned_between_a_robot_and_a_wall_stays_in(where: str, dribbler: int) -> None:
    world = PhysicsWorld("ssl2010", n_per_team=1)
    field = world.field
    boxes = wall_boxes(field)
    radius = field.ball_radius_m
    if where.startswith("touch_line"):
        ball = np.array([0.0, field.half_width_m + field.boundary_width_m - radius - 0.001])
        heading = math.pi / 2 + (0.5 if where.endswith("askew") else 0.0)
    else:  # the back corner of the +x goal, pushed into diagonally
        inner = field.half_length_m + field.goal_depth_m
        ball = np.array([inner - radius - 0.001, field.goal_width_m / 2 - radius - 0.001])
        heading = math.pi / 4
    behind = ball - 0.2 * np.array([math.cos(heading), math.sin(heading)])
    world.place_robot(0, 0, *behind, heading)
    world.place_ball(*ball)
    world.set_dribbler(0, dribbler)
    # Full traction forwards: every wheel pushes with the sign of its forward component.
    directions = np.array(world.config.robot.wheel_directions)
    forces = np.zeros((2, 4))
    forces[0] = 100.0 * np.sign(directions[:, 0])
    deepest = -math.inf
    for _ in range(1500):
        world.step(forces)
        state = world.state()
        deepest = max(deepest, depth_inside(boxes, *state.ball_position, radius))
        assert not inside_robot(world, state.robot_pose[0], *state.ball_position)
    assert deepest < 0.005
