"""Physical facts of the simulator, measured in the pymunk world against numbers found apart.

Each test here measures the world the simulator really runs (``PhysicsWorld`` built with
``PhysicsConfig.from_robot_parameters``, driven through ``ControlLaw`` and ``MotorModel`` exactly
as ``sim/simulator.py`` does) and compares it with a value written down in this file from its
source: the seed paper, the datasheet line of ``robot.toml``, a published team's ball model, or a
formula worked out by hand in the docstring. The constants are literals on purpose: if somebody
changes a default in the code, these tests notice. ``docs/physics.md`` has the table of facts,
values, tolerances and the tests that check them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware.motor import MotorModel
from framework.world.robot import robot_by_name
from sim.control import ControlLaw
from sim.physics import PhysicsWorld
from sim.physics_config import BallConfig, DriveConfig, PhysicsConfig

PARAMS = robot_by_name()
SIM_CONFIG = PhysicsConfig.from_robot_parameters(PARAMS)
DT = 0.002

# --- independent numbers, each with its source ---------------------------------------------
G = 9.80665                       # standard gravity
BALL_SLIDE = 3.6                  # m/s^2, TIGERs Mannheim Sumatra accSlide (docs/physics.md)
BALL_ROLL = 0.4                   # m/s^2, TIGERs Mannheim Sumatra accRoll
ROLL_SWITCH = 5.0 / 7.0           # solid sphere, I = 2/5 m r^2: rolling starts at 5/7 v0
KICK_TOP = 10.0                   # m/s, seed section 6.2 / Table 4 "shoot velocity 10 m/s"
M_ROBOT, M_BALL, R_BALL = 2.2, 0.046, 0.0215   # seed Table 1; SSL 2010 rules
V_BATT, R_OHM, I0, K_N_RPM, K_T = 14.8, 4.33, 0.046, 724.0, 0.0132  # robot.toml motor lines
GEAR, WHEEL_R, ETA, MU = 7.916, 0.0305, 0.9, 0.7                  # seed Table 1; assumptions
DAMPING = 0.22                    # N s/m, the omni wheels' rolling resistance (physics_config)
HEADROOM = 0.03                   # control.voltage_headroom
SIN_A, SIN_B = math.sin(math.radians(57.0)), math.sin(math.radians(45.0))
FORWARD = np.array([-SIN_B, SIN_A, -SIN_A, SIN_B])  # column Vx of Eq. 2 (wheels 1..4)
K_E = 60.0 / (2.0 * math.pi * K_N_RPM)              # V s/rad, back-EMF constant
TRACTION = MU * M_ROBOT * G / 4.0                    # N per wheel: 3.776


def hand_open_loop_top_speed(damping: float) -> float:
    """Forward speed with every wheel at full duty along Eq. 2's Vx column, worked by hand.

    Wheel j pushes ``f_j = k ((V - R I0)/R s_j - k_e w_j / R)`` with ``k = eta N K_t / r``,
    ``s_j = sign(a_j)`` and the motor speed ``w_j = N a_j Vx / r``. The body is in balance when
    ``sum a_j f_j = c Vx``, which is linear in Vx.
    """
    k = ETA * GEAR * K_T / WHEEL_R
    drive = k * (V_BATT - R_OHM * I0) / R_OHM * np.abs(FORWARD).sum()
    back_emf = k * K_E * GEAR / (WHEEL_R * R_OHM) * float(FORWARD @ FORWARD)
    return drive / (back_emf + damping)


def hand_traction_limited_force() -> float:
    """Forward force while the front wheels are at the traction limit (N), worked by hand.

    The law's wheel forces for a pure Fx are proportional to the Vx column (Eq. 12), so the
    front wheels (|a| = sin 57) reach the traction limit f_T first and the rear ones push
    f_T sin 45 / sin 57. The motor model loses its own Coulomb friction f_m = N K_t I0 / r on
    every wheel and the gear efficiency eta on all of it:
    ``Fx = eta (f_T sum a^2 / sin 57 - f_m sum |a|)``.
    """
    friction = GEAR * K_T * I0 / WHEEL_R
    return ETA * (TRACTION * float(FORWARD @ FORWARD) / SIN_A
                  - friction * float(np.abs(FORWARD).sum()))


# --- helpers ---------------------------------------------------------------------------------

def lone_world(config: PhysicsConfig = SIM_CONFIG, field: str = "division_b") -> PhysicsWorld:
    """Robot 0 of team 0 alone in play; the other robot and the ball parked in a corner."""
    world = PhysicsWorld(field, n_per_team=1, config=config)
    corner = np.array([world.field.half_length_m - 0.3, world.field.half_width_m - 0.1])
    world.place_robot(1, 0, *corner, 0.0)
    world.place_ball(corner[0], -corner[1])
    world.place_robot(0, 0, -2.0, -1.0, 0.0)
    return world


def drive(world: PhysicsWorld, speed: float, direction: float, seconds: float,
          wrap_x: float = 3.5) -> np.ndarray:
    """Run the simulator's loop (radio at 60 Hz, law and motors every 2 ms) on robot 0.

    Whenever the robot passes ``|x| > wrap_x`` it is put back at the other end with its velocity
    (the control law does not notice), so a run can be longer than the field.

    Returns:
        The robot's body-frame speed along the command after every step, shape (steps,).
    """
    law = ControlLaw(PARAMS, 2)
    motor = MotorModel.from_parameters(PARAMS)
    unit = np.array([math.cos(direction), math.sin(direction)])
    speeds = []
    for k in range(int(round(seconds / DT))):
        now = k * DT
        if k % 8 == 0:  # every 16 ms, about the radio period
            law.set_commands(np.array([speed, 0.0]), np.array([direction, 0.0]), np.zeros(2),
                             now)
        motor_omega = world.wheel_speeds() * GEAR
        world.step(motor.wheel_force(law.step(motor_omega, world.gyro(), now), motor_omega))
        state = world.state()
        x, y, heading = state.robot_pose[0]
        vx, vy, omega = state.robot_velocity[0]
        c, s = math.cos(heading), math.sin(heading)
        body = np.array([c * vx + s * vy, -s * vx + c * vy])
        speeds.append(float(body @ unit))
        if abs(x) > wrap_x:
            world.place_robot(0, 0, -math.copysign(wrap_x - 0.1, x), y, heading, vx, vy, omega)
    return np.array(speeds)


# --- the ball --------------------------------------------------------------------------------

def test_ball_slides_at_3_6_then_rolls_at_0_4_metres_per_second_squared():
    world = lone_world()
    world.place_ball(-3.0, 1.0, 3.0, 0.0)  # kicked: no spin, it slides
    speeds, rolling = [3.0], [False]
    for _ in range(5000):
        world.step(np.zeros((2, 4)))
        state = world.state()
        speeds.append(float(np.hypot(*state.ball_velocity)))
        rolling.append(bool(np.array_equal(state.ball_rolling_velocity, state.ball_velocity)))
        if speeds[-1] == 0.0:
            break
    speeds, rolling = np.array(speeds), np.array(rolling)
    decel = -np.diff(speeds) / DT
    switch = int(np.argmax(rolling))
    assert decel[:switch - 1] == pytest.approx(BALL_SLIDE, abs=1e-6)
    assert decel[switch + 1:-1] == pytest.approx(BALL_ROLL, abs=1e-6)
    assert speeds[switch] == pytest.approx(ROLL_SWITCH * 3.0, abs=BALL_SLIDE * DT)
    # mu_s = a_s / g: the friction coefficient the 3.6 m/s^2 stands for.
    assert world.config.ball.sliding_friction == pytest.approx(0.367, abs=1e-3)
    # Stops after t1 + v1 / a_r = 2 v0 / (7 a_s) + (5/7) v0 / a_r = 0.238 + 5.357 s.
    assert len(speeds) * DT == pytest.approx(2 * 3.0 / (7 * BALL_SLIDE)
                                             + ROLL_SWITCH * 3.0 / BALL_ROLL, abs=2 * DT)


def test_full_power_kick_gives_the_seeds_shoot_velocity_and_no_more():
    world = lone_world()
    heading = 0.4
    world.place_robot(0, 0, 0.0, 0.0, heading)
    reach = 0.075 + R_BALL  # flat front 75 mm ahead of the centre (162.5 - 87.5 mm)
    world.place_ball(reach * math.cos(heading), reach * math.sin(heading))
    world.arm_kick(0, 99.0)  # whatever is asked, the kicker tops out
    world.step(np.zeros((2, 4)))
    ball_speed = float(np.hypot(*world.state().ball_velocity))
    # The kick happens after the step's friction: the ball leaves at exactly the top speed.
    assert ball_speed == pytest.approx(KICK_TOP, abs=1e-9)
    assert world.touches[-1].kind == "kick"


# --- robots: acceleration and top speed from the motor model ------------------------------------

def test_open_loop_full_duty_top_speed_matches_the_motor_equations():
    world = lone_world()
    motor = MotorModel.from_parameters(PARAMS)
    duty = np.zeros((2, 4))
    duty[0] = np.sign(FORWARD)
    for _ in range(3000):  # 6 s; the time constant near top speed is about 0.35 s
        motor_omega = world.wheel_speeds() * GEAR
        world.step(motor.wheel_force(duty, motor_omega))
        x, y, heading = world.state().robot_pose[0]
        if abs(x) > 3.5:
            vx, vy, omega = world.state().robot_velocity[0]
            world.place_robot(0, 0, -3.4, y, heading, vx, vy, omega)
    top = hand_open_loop_top_speed(DAMPING)
    assert top == pytest.approx(5.280, abs=1e-3)
    assert world.state().robot_velocity[0, 0] == pytest.approx(top, rel=1e-3)
    # Without the floor's damping the same formula gives the rigid-body plant's 5.478 m/s.
    assert hand_open_loop_top_speed(0.0) == pytest.approx(5.478, abs=1e-3)


def test_closed_loop_acceleration_is_the_traction_limit_through_the_gear():
    world = lone_world()
    speeds = drive(world, 10.0, 0.0, 1.0)
    accel = np.diff(speeds) / DT
    force = hand_traction_limited_force()
    assert force == pytest.approx(9.313, abs=1e-3)
    window = (speeds[:-1] > 0.2) & (speeds[:-1] < 3.0)
    expected = (force - DAMPING * speeds[:-1][window]) / M_ROBOT  # 4.23 m/s^2 less c v / m
    np.testing.assert_allclose(accel[window], expected, rtol=5e-3)
    # From rest to 3 m/s takes (m / c) ln(F / (F - 3 c)) = 0.735 s.
    t3 = (np.argmax(speeds >= 3.0) + 1) * DT
    assert t3 == pytest.approx(M_ROBOT / DAMPING * math.log(force / (force - 3 * DAMPING)),
                               rel=0.01)


@pytest.mark.parametrize("speed", [0.5, 2.0, 4.5])
def test_commands_within_the_motors_reach_are_reached_exactly(speed):
    speeds = drive(lone_world(), speed, 0.0, 3.0)
    assert speeds[-1] == pytest.approx(speed, rel=1e-4)


def test_at_the_command_limit_the_robot_settles_just_below_it():
    """The law cuts 10 m/s to where the front wheels keep a 3 % voltage reserve:
    ``((1 - 0.03) V - R I0) k_n r / N / sin 57 = 4.931 m/s``. The floor's damping and the gear
    efficiency, which the law does not model, use up that reserve: measured 4.866 m/s (98.7 %),
    below the open-loop 5.280 m/s. ``docs/control.md`` discusses this shortfall."""
    limit = ((1 - HEADROOM) * V_BATT - R_OHM * I0) / K_E * WHEEL_R / GEAR / SIN_A
    assert limit == pytest.approx(4.931, abs=1e-3)
    speeds = drive(lone_world(), 10.0, 0.0, 5.0)
    assert 0.98 * limit < speeds[-1] < limit
    assert abs(speeds[-1] - speeds[-250]) < 1e-3  # settled: less than 1 mm/s in the last 0.5 s


# --- tunnelling at the relative speeds a match produces ---------------------------------------

def test_ten_mps_ball_meets_a_robot_at_top_speed_and_never_passes_through():
    """Ball 10 m/s against a robot coming at 5 m/s: 30 mm relative travel per step. The ball's
    centre may end a step up to 30 - 21.5 = 8.5 mm inside the hull (the next step pushes it
    out); it must never get deeper. A central hit on the round back (offset under 40 mm: the
    incidence is under 22 degrees) must send it back the way it came; on the flat front a steep
    glance may legitimately carry on sideways (e1 = 0.65 keeps most of the tangential speed)."""
    rng = np.random.default_rng(2027)
    world = lone_world(field="ssl2010")
    world.place_robot(1, 0, 2.5, 1.8, 0.0)
    deepest, central = 0.0, 0
    for shot in range(600):
        towards = rng.uniform(-math.pi, math.pi)
        on_back = shot % 2 == 0
        # The ball comes from +unit; a robot facing -unit shows it its round back.
        heading = (towards + math.pi + rng.uniform(-0.8, 0.8) if on_back
                   else rng.uniform(-math.pi, math.pi))
        unit = np.array([math.cos(towards), math.sin(towards)])
        side = np.array([-unit[1], unit[0]])
        offset = rng.uniform(-0.07, 0.07)
        world.place_robot(0, 0, 0.0, 0.0, heading, *(5.0 * unit))
        world.place_ball(*(0.35 * unit + offset * side), *(-10.0 * unit))
        for _ in range(30):
            world.step(np.zeros((2, 4)))
            state = world.state()
            rx, ry, rh = state.robot_pose[0]
            dx, dy = state.ball_position - (rx, ry)
            ahead = math.cos(rh) * dx + math.sin(rh) * dy
            deepest = max(deepest, min(0.0875 - math.hypot(dx, dy), 0.075 - ahead))
        relative = state.ball_velocity - state.robot_velocity[0, :2]
        if on_back and abs(offset) < 0.04:
            central += 1
            assert relative @ unit > 0.0, "a central hit did not bounce back"
    assert 0.0 < deepest <= 15.0 * DT - R_BALL + 1e-6
    assert central > 150


def test_fifteen_mps_ball_never_crosses_the_middle_of_a_goal_wall():
    """A robot at top speed (about 5 m/s) kicking at 10 m/s makes a 15 m/s ball: 30 mm a step.
    The 20 mm goal walls hold as long as the centre never reaches their middle
    (21.5 + 10 = 31.5 mm of overlap); the overlap can be at most one step's travel."""
    rng = np.random.default_rng(15)
    world = PhysicsWorld("ssl2010", n_per_team=0, config=SIM_CONFIG)
    field = world.field
    g, d, t, line = (field.goal_width_m / 2, field.goal_depth_m, field.goal_wall_thickness_m,
                     field.half_length_m)
    walls = []
    for sign in (1.0, -1.0):
        for x0, y0, x1, y1 in ((line, g, line + d + t, g + t), (line, -g - t, line + d + t, -g),
                               (line + d, -g - t, line + d + t, g + t)):
            xa, xb = sorted((sign * x0, sign * x1))
            walls.append((xa, y0, xb, y1))

    def overlap(x: float, y: float) -> float:
        worst = -math.inf
        for x0, y0, x1, y1 in walls:
            ox, oy = max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1)
            out = math.hypot(ox, oy) or -min(x - x0, x1 - x, y - y0, y1 - y)
            worst = max(worst, R_BALL - out)
        return worst

    deepest = -math.inf
    for shot in range(400):
        sign = 1.0 if shot % 2 else -1.0
        start = np.array([sign * rng.uniform(line - 0.6, line - 0.1), rng.uniform(-0.4, 0.4)])
        target = (np.array([sign * (line + d), rng.uniform(-g, g)]) if shot % 3 == 0 else
                  np.array([sign * rng.uniform(line + 0.02, line + d), rng.choice([-g, g])]))
        aim = math.atan2(*(target - start)[::-1])
        world.place_ball(*start, 15.0 * math.cos(aim), 15.0 * math.sin(aim))
        for _ in range(40):
            world.step(np.zeros((0, 4)))
            deepest = max(deepest, overlap(*world.state().ball_position))
    assert 0.0 < deepest <= 15.0 * DT + 1e-6
    assert deepest < R_BALL + t / 2


def test_robots_at_top_speed_never_pass_a_wall_or_a_goal_wall():
    rng = np.random.default_rng(99)
    world = PhysicsWorld("ssl2010", n_per_team=1, config=SIM_CONFIG)
    field = world.field
    outer_x = field.half_length_m + field.boundary_width_m
    outer_y = field.half_width_m + field.boundary_width_m
    g, d, t, line = (field.goal_width_m / 2, field.goal_depth_m, field.goal_wall_thickness_m,
                     field.half_length_m)
    hull = np.array(world.config.robot.hull_vertices())
    world.place_robot(1, 0, 0.0, 0.0, 0.0)
    world.place_ball(0.5, 0.5)
    deepest = -math.inf
    for trial in range(240):
        heading = rng.uniform(-math.pi, math.pi)
        if trial % 2:  # at a touch line or a goal line
            start = np.array([rng.uniform(-2.5, 2.5), rng.choice([-1.0, 1.0]) * (outer_y - 0.3)])
            if trial % 4 == 1:
                start = np.array([rng.choice([-1.0, 1.0]) * (outer_x - 0.3),
                                  rng.uniform(-1.5, 1.5)])
            target = start * np.array([1.4, 1.4])
        else:  # at a goal, from in front or from beside it
            sign = rng.choice([-1.0, 1.0])
            start = np.array([sign * (line - 0.35), rng.uniform(-0.6, 0.6)])
            target = np.array([sign * (line + d), rng.uniform(-g - 0.1, g + 0.1)])
        aim = math.atan2(*(target - start)[::-1]) + rng.uniform(-0.3, 0.3)
        world.place_robot(0, 0, *start, heading, 5.0 * math.cos(aim), 5.0 * math.sin(aim),
                          rng.uniform(-5.0, 5.0))
        for _ in range(60):
            world.step(np.zeros((2, 4)))
            x, y, h = world.state().robot_pose[0]
            c, s = math.cos(h), math.sin(h)
            points = hull @ np.array([[c, s], [-s, c]]) + (x, y)
            deepest = max(deepest, float(np.max(np.abs(points[:, 0]) - outer_x)),
                          float(np.max(np.abs(points[:, 1]) - outer_y)))
            for sign in (1.0, -1.0):
                for x0, y0, x1, y1 in ((line, g, line + d + t, g + t),
                                       (line, -g - t, line + d + t, -g),
                                       (line + d, -g - t, line + d + t, g + t)):
                    xa, xb = sorted((sign * x0, sign * x1))
                    inside = ((points[:, 0] > xa) & (points[:, 0] < xb)
                              & (points[:, 1] > y0) & (points[:, 1] < y1))
                    if inside.any():
                        depth = np.min(np.stack([points[inside, 0] - xa, xb - points[inside, 0],
                                                 points[inside, 1] - y0, y1 - points[inside, 1]]),
                                       axis=0)
                        deepest = max(deepest, float(depth.max()))
    # 5 m/s is 10 mm a step; Chipmunk resolves the overlap the next step.
    assert 0.0 < deepest <= 5.0 * DT + 1e-6  # and they did reach the walls


# --- collisions: restitution, momentum, energy --------------------------------------------------

UNDAMPED = PhysicsConfig.from_robot_parameters(
    PARAMS, ball=BallConfig(0.0, 0.0), drive=DriveConfig(wheel_floor_friction=0.7,
                                                         linear_damping_n_per_mps=0.0))


@pytest.mark.parametrize("speed", [2.0, 8.0])
def test_ball_on_the_round_hull_bounces_with_restitution_0_5_and_conserves_momentum(speed):
    world = lone_world(UNDAMPED, "ssl2010")
    world.place_robot(0, 0, 0.0, 0.0, 0.0)
    world.place_ball(-0.3, 0.0, speed, 0.0)  # at the robot's round back, through its centre
    for _ in range(100):
        world.step(np.zeros((2, 4)))
    state = world.state()
    # Point masses, head-on, e = 0.5 (by hand from momentum and the restitution law).
    ball = (M_BALL - 0.5 * M_ROBOT) * speed / (M_BALL + M_ROBOT)
    robot = M_BALL * 1.5 * speed / (M_BALL + M_ROBOT)
    assert state.ball_velocity[0] == pytest.approx(ball, abs=1e-9)
    assert state.robot_velocity[0, 0] == pytest.approx(robot, abs=1e-9)


def test_robot_robot_collisions_conserve_momentum_and_angular_momentum():
    """Linear momentum exactly; angular momentum about the origin up to the overlap correction.

    Chipmunk pushes overlapping bodies apart by moving them, not through their velocities; a
    shift of delta along the contact normal changes ``r x m v`` by up to ``m |v| delta``. The
    bound 0.05 kg m^2/s is a shift of 4.5 mm at 5 m/s (measured at most 0.021). It is too loose
    to see a wrong spin of one robot (I = 0.0087 kg m^2: 5 rad/s is 0.044); that is what
    test_a_robot_hitting_a_wall_square_on_bounces_straight_back is about."""
    rng = np.random.default_rng(8)
    world = PhysicsWorld("ssl2010", n_per_team=1, config=UNDAMPED)
    world.place_ball(-2.5, -1.8)
    moment = UNDAMPED.robot.moment
    hits = 0
    for _ in range(100):
        direction = rng.uniform(-math.pi, math.pi)
        unit = np.array([math.cos(direction), math.sin(direction)])
        side = np.array([-unit[1], unit[0]])
        world.place_robot(0, 0, *(-0.15 * unit), rng.uniform(-math.pi, math.pi),
                          *(rng.uniform(1.0, 5.0) * unit), rng.uniform(-5.0, 5.0))
        world.place_robot(1, 0, *(0.15 * unit + rng.uniform(-0.1, 0.1) * side),
                          rng.uniform(-math.pi, math.pi), *(-rng.uniform(0.0, 5.0) * unit),
                          rng.uniform(-5.0, 5.0))

        def momenta():
            s = world.state()
            linear = M_ROBOT * s.robot_velocity[:, :2].sum(axis=0)
            angular = sum(M_ROBOT * (p[0] * v[1] - p[1] * v[0]) + moment * v[2]
                          for p, v in zip(s.robot_pose, s.robot_velocity))
            return linear, angular, s.robot_velocity.copy()

        linear, angular, before = momenta()
        for _ in range(60):
            world.step(np.zeros((2, 4)))
        linear_after, angular_after, after = momenta()
        hits += not np.allclose(after, before)
        np.testing.assert_allclose(linear_after, linear, atol=1e-9)
        assert angular_after == pytest.approx(angular, abs=0.05)
    assert hits > 80


def test_robot_wall_and_ball_hull_collisions_do_not_create_energy():
    rng = np.random.default_rng(31)
    world = PhysicsWorld("ssl2010", n_per_team=1, config=UNDAMPED)
    world.place_robot(1, 0, 2.5, -1.8, 0.0)
    moment = UNDAMPED.robot.moment
    outer_y = world.field.half_width_m + world.field.boundary_width_m

    def energy() -> float:
        s = world.state()
        return float(0.5 * M_ROBOT * np.sum(s.robot_velocity[0, :2] ** 2)
                     + 0.5 * moment * s.robot_velocity[0, 2] ** 2
                     + 0.5 * M_BALL * np.sum(s.ball_velocity ** 2))

    lost = 0
    for _ in range(100):
        aim = rng.uniform(0.3, math.pi - 0.3)
        world.place_robot(0, 0, rng.uniform(-1.0, 1.0), outer_y - 0.3,
                          rng.uniform(-math.pi, math.pi), *(rng.uniform(1.0, 5.0)
                                                            * np.array([math.cos(aim),
                                                                        math.sin(aim)])),
                          rng.uniform(-6.0, 6.0))
        x, y = world.state().robot_pose[0, :2]
        come = rng.uniform(-math.pi, math.pi)
        world.place_ball(x + 0.3 * math.cos(come), min(y + 0.3 * math.sin(come), outer_y - 0.05),
                         -8.0 * math.cos(come), -8.0 * math.sin(come))
        before = energy()
        for _ in range(150):
            world.step(np.zeros((2, 4)))
            assert energy() <= before * (1 + 1e-12)
        lost += energy() < 0.9 * before
    assert lost > 90  # the robots really hit the wall


@pytest.mark.parametrize("heading", [-math.pi / 2, -math.pi / 2 + 0.01, -math.pi / 2 + 0.3,
                                     -math.pi / 2 - 0.7])
def test_a_robot_hitting_a_wall_with_its_round_part_bounces_straight_back(heading):
    """A circle on a flat wall: the normal passes through the centre, so no spin and no sideways
    speed at any heading, and the normal speed comes back times e = 0.2 (robot-wall)."""
    world = lone_world(UNDAMPED, "ssl2010")
    outer_y = world.field.half_width_m + world.field.boundary_width_m
    world.place_robot(0, 0, 0.0, outer_y - 0.2, heading, 0.0, 2.0, 0.0)  # back or side first
    for _ in range(100):
        world.step(np.zeros((2, 4)))
    vx, vy, omega = world.state().robot_velocity[0]
    assert vy == pytest.approx(-0.2 * 2.0, rel=1e-6)
    assert abs(omega) < 1e-6 and abs(vx) < 1e-6


def test_a_flat_front_square_on_a_wall_keeps_the_small_known_spin():
    """docs/physics.md, known deviations: front first at 2 m/s, Chipmunk's two contact points
    90 mm apart leave 0.08 rad/s of spin and a restitution of 0.201 instead of 0.2."""
    world = lone_world(UNDAMPED, "ssl2010")
    outer_y = world.field.half_width_m + world.field.boundary_width_m
    world.place_robot(0, 0, 0.0, outer_y - 0.2, math.pi / 2, 0.0, 2.0, 0.0)  # front first
    for _ in range(100):
        world.step(np.zeros((2, 4)))
    vx, vy, omega = world.state().robot_velocity[0]
    assert -vy / 2.0 == pytest.approx(0.201, abs=0.0005)
    assert abs(omega) == pytest.approx(0.08, abs=0.005)
    assert abs(vx) < 0.01


def test_a_robot_hitting_a_wall_with_its_round_part_never_spins_at_any_heading():
    """40 random headings whose contact is on the arc. The polygon hull alone gave a median of
    1.0 rad/s and up to 2.3 rad/s of spin here; a circle gives none."""
    rng = np.random.default_rng(1)
    for heading in rng.uniform(-math.pi / 2 - 2.0, -math.pi / 2 + 2.0, 40):
        world = lone_world(UNDAMPED, "ssl2010")
        outer_y = world.field.half_width_m + world.field.boundary_width_m
        world.place_robot(0, 0, 0.0, outer_y - 0.2, heading, 0.0, 2.0, 0.0)
        for _ in range(100):
            world.step(np.zeros((2, 4)))
        vx, vy, omega = world.state().robot_velocity[0]
        assert abs(omega) < 1e-6 and abs(vx) < 1e-6, heading
        assert vy == pytest.approx(-0.4, rel=1e-6), heading


@pytest.mark.parametrize("beyond_rad", [0.005, 0.02, 0.3])
def test_robots_meeting_arc_to_arc_beside_a_front_corner_do_not_spin(beyond_rad):
    """The line of centres just outside robot a's front angle: both touch with their arcs, the
    normal is the line of centres, so neither turns (two discs meeting head on)."""
    angle = math.acos(0.075 / 0.0875) + beyond_rad
    unit = np.array([math.cos(angle), math.sin(angle)])
    world = PhysicsWorld("ssl2010", n_per_team=1, config=UNDAMPED)
    world.place_ball(-2.5, -1.8)
    world.place_robot(0, 0, 0.0, 0.0, 0.0)
    world.place_robot(1, 0, *(0.19 * unit), 0.0, *(-2.0 * unit))
    for _ in range(60):
        world.step(np.zeros((2, 4)))
    velocity = world.state().robot_velocity
    np.testing.assert_allclose(velocity[:, 2], 0.0, atol=1e-9)
    # Equal masses, e = 0.1 along the line of centres: (1 + e) / 2 and (1 - e) / 2 of -2 m/s.
    np.testing.assert_allclose(velocity[0, :2], -1.1 * unit, atol=1e-6)
    np.testing.assert_allclose(velocity[1, :2], -0.9 * unit, atol=1e-6)


@pytest.mark.parametrize("case, headings, speeds, expected", [
    # Back to back at 2 m/s each: equal masses, e = 0.1, so each leaves at 0.1 * 2 m/s.
    ("back to back", (math.pi, 0.0), (2.0, -2.0), (-0.2, 0.2)),
    # A front into the back of a robot at rest: v1 = (1 - e) / 2 v, v2 = (1 + e) / 2 v.
    ("front into back", (0.0, 0.0), (2.0, 0.0), (0.9, 1.1)),
    ("side into side", (math.pi / 2, -math.pi / 2), (1.5, -1.5), (-0.15, 0.15)),
])
def test_two_robots_meeting_on_their_round_parts_collide_like_discs(case, headings, speeds,
                                                                     expected):
    """Head-on along the line of centres: momentum and e = 0.1 give the speeds, and no spin."""
    world = PhysicsWorld("ssl2010", n_per_team=1, config=UNDAMPED)
    world.place_ball(-2.5, -1.8)
    world.place_robot(0, 0, -0.3, 0.0, headings[0], speeds[0], 0.0, 0.0)
    world.place_robot(1, 0, 0.3, 0.0, headings[1], speeds[1], 0.0, 0.0)
    for _ in range(150):
        world.step(np.zeros((2, 4)))
    velocity = world.state().robot_velocity
    np.testing.assert_allclose(velocity[:, 0], expected, atol=1e-6, err_msg=case)
    np.testing.assert_allclose(velocity[:, 1:], 0.0, atol=1e-6, err_msg=case)
