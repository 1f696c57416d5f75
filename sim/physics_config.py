"""Configuration of the simulator's physics: the one place for every physical constant it uses.

Everything here is a frozen dataclass with SI units in the field names. Field geometry (walls,
goals, ball radius and mass) is *not* repeated here: it comes from
:mod:`framework.world.field`. Robot parameters are owned by the robot model
(``framework/world/robot.toml``): the defaults of :class:`RobotBodyConfig`, the wheels' traction
and the kicker's top speed are its ``odens2010`` robot's, and every one of them is an input
(:meth:`PhysicsConfig.from_robot_parameters` takes them from any robot type).

Where a number is not from the seed paper the docstring says where it comes from; values that are
our own assumptions are marked as such (see ``docs/physics.md`` for the discussion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from framework.world.robot import robot_by_name

GRAVITY_MPS2 = 9.80665
"""Standard gravity, used for the floor's normal forces (wheels and ball)."""


def tangential_wheels(
    front_angle_rad: float, rear_angle_rad: float, wheel_distance_m: float
) -> tuple[tuple[tuple[float, float], ...], tuple[tuple[float, float], ...]]:
    """Wheel contact points and drive directions of the seed's 4-wheel layout (Fig. 5, Eq. 2).

    The seed numbers the wheels rear-left (1), front-right (2), front-left (3), rear-right (4).
    Wheel axles are radial: the front axles make ``front_angle_rad`` (the seed's alpha) with
    the front direction +X_r, the rear axles ``rear_angle_rad`` (beta) with the rear direction
    -X_r. Each drive direction is the counter-clockwise tangent at its wheel, so that every
    wheel's moment arm is +L, as in the third column of Eq. (2).

    Args:
        front_angle_rad: alpha, angle of the front wheel axles from +X_r (rad).
        rear_angle_rad: beta, angle of the rear wheel axles from -X_r (rad).
        wheel_distance_m: L, distance from the robot centre to each wheel contact point (m).

    Returns:
        ``(positions, directions)``: four (x, y) contact points in the body frame (m) and four
        unit drive directions in the body frame.
    """
    ca, sa = math.cos(front_angle_rad), math.sin(front_angle_rad)
    cb, sb = math.cos(rear_angle_rad), math.sin(rear_angle_rad)
    unit_positions = ((-cb, sb), (ca, -sa), (ca, sa), (-cb, -sb))
    positions = tuple((wheel_distance_m * x, wheel_distance_m * y) for x, y in unit_positions)
    # Counter-clockwise tangent of a radial position (x, y) is (-y, x).
    directions = tuple((-y, x) for x, y in unit_positions)
    return positions, directions


_ROBOT = robot_by_name()
"""The default robot (``framework/world/robot.toml``), whose values are the defaults here."""

# Defaults for the wheel layout; the seed does not give alpha, beta, L. These are the robot
# model's values (framework/world/robot.toml: front wheels 33 deg and rear wheels 45 deg from the
# lateral axis, so alpha = 57 deg, beta = 45 deg; L = 80 mm).
_DEFAULT_POSITIONS, _DEFAULT_DIRECTIONS = tangential_wheels(
    _ROBOT.wheels.alpha_rad, _ROBOT.wheels.beta_rad, _ROBOT.wheels.distance_m)


def truncated_disc_moment(mass_kg: float, radius_m: float, front_distance_m: float) -> float:
    """Moment of inertia about the circle's centre of a uniform disc with a flat front.

    The shape is the disc of radius R with the circular segment beyond the chord at distance d
    from the centre cut off. With theta = acos(d/R), in closed form (polar coordinates):

    * segment area ``A_s = R^2 theta - d sqrt(R^2 - d^2)``;
    * segment polar moment about the centre ``J_s = R^4 theta / 2 - d^4 (tan theta +
      tan^3 theta / 3) / 2``;
    * ``I = m (pi R^4 / 2 - J_s) / (pi R^2 - A_s)``.

    Args:
        mass_kg: Total mass (kg).
        radius_m: Circle radius R (m).
        front_distance_m: Distance d from the centre to the flat front (m), 0 < d <= R.

    Returns:
        Moment of inertia about the vertical axis through the circle's centre (kg m^2).
    """
    r, d = radius_m, front_distance_m
    if not 0.0 < d <= r:
        raise ValueError(f"front distance {d} m must be in (0, radius {r} m]")
    theta = math.acos(d / r)
    tan_theta = math.tan(theta)
    segment_area = r * r * theta - d * math.sqrt(r * r - d * d)
    segment_polar = r**4 * theta / 2.0 - d**4 * (tan_theta + tan_theta**3 / 3.0) / 2.0
    area = math.pi * r * r - segment_area
    polar = math.pi * r**4 / 2.0 - segment_polar
    return mass_kg * polar / area


@dataclass(frozen=True)
class RobotBodyConfig:
    """The robot as a rigid body (seed Table 1), with its wheel layout as plug-in inputs.

    The defaults are the ``odens2010`` robot of ``framework/world/robot.toml`` (the values below
    quote it), except the moment of inertia.

    The body frame has its origin at the centre of the 175 mm circle, +x towards the flat front
    (the kicker), +y to the left. The centre of mass is taken at the circle's centre: the flat
    front moves the centroid of a uniform body only 2.6 mm back, less than the unknown real mass
    distribution, and the seed's control law (Eqs. 9-11) assumes it there too.

    Attributes:
        mass_kg: Robot mass (Table 1: 2.2 kg).
        radius_m: Radius of the round hull (Table 1: 175 mm wide).
        front_distance_m: Centre to the flat front (162.5 mm length = 87.5 + 75 mm).
        height_m: Robot height (Table 1: 146 mm); informational, the physics is planar.
        wheel_radius_m: Wheel radius (Table 1: 30.5 mm).
        wheel_positions_m: Four wheel contact points in the body frame (m), in the seed's wheel
            order (:func:`tangential_wheels` of the robot model's alpha, beta and L).
        wheel_directions: Four unit drive directions in the body frame; a positive wheel force
            pushes the body along its direction.
        dribbler_length_m: Length of the dribbler bar across the front (Table 1: 72 mm); the
            kicker and the dribbler act on a ball touching the front within this width.
        moment_kgm2: Moment of inertia about the centre (kg m^2); ``None`` means that of a
            uniform truncated disc (:func:`truncated_disc_moment`, 0.00821 kg m^2).
        hull_arc_vertices: Vertices of the polygon approximating the round part of the hull
            (32 gives 0.3 mm deviation from the circle).
    """

    mass_kg: float = _ROBOT.body.mass_kg
    radius_m: float = _ROBOT.body.radius_m
    front_distance_m: float = _ROBOT.body.front_offset_m
    height_m: float = _ROBOT.body.height_m
    wheel_radius_m: float = _ROBOT.wheels.radius_m
    wheel_positions_m: tuple[tuple[float, float], ...] = _DEFAULT_POSITIONS
    wheel_directions: tuple[tuple[float, float], ...] = _DEFAULT_DIRECTIONS
    dribbler_length_m: float = _ROBOT.dribbler.length_m
    moment_kgm2: float | None = None
    hull_arc_vertices: int = 32

    def __post_init__(self) -> None:
        # Accept numpy arrays (the robot model's kinematics) and store hashable tuples.
        positions = np.asarray(self.wheel_positions_m, dtype=float)
        directions = np.asarray(self.wheel_directions, dtype=float)
        if positions.shape != (4, 2) or directions.shape != (4, 2):
            raise ValueError("wheel_positions_m and wheel_directions must both be 4 x 2")
        norms = np.hypot(directions[:, 0], directions[:, 1])
        if np.any(np.abs(norms - 1.0) > 1e-9):
            raise ValueError(f"wheel directions must be unit vectors, got norms {norms}")
        if np.any(np.hypot(positions[:, 0], positions[:, 1]) > self.radius_m):
            raise ValueError("every wheel contact point must lie inside the hull")
        if not 0.0 < self.front_distance_m < self.radius_m:
            raise ValueError("front_distance_m must lie strictly between 0 and radius_m")
        if self.dribbler_length_m > 2.0 * self.front_half_width_m:
            raise ValueError("the dribbler cannot be wider than the flat front")
        object.__setattr__(self, "wheel_positions_m",
                           tuple(tuple(map(float, row)) for row in positions))
        object.__setattr__(self, "wheel_directions",
                           tuple(tuple(map(float, row)) for row in directions))

    @property
    def front_half_width_m(self) -> float:
        """Half the width of the flat front (half the chord): 45.1 mm for Table 1's robot."""
        return math.sqrt(self.radius_m**2 - self.front_distance_m**2)

    @property
    def moment(self) -> float:
        """Moment of inertia about the centre actually used (kg m^2)."""
        if self.moment_kgm2 is not None:
            return self.moment_kgm2
        return truncated_disc_moment(self.mass_kg, self.radius_m, self.front_distance_m)

    @property
    def wheel_matrix(self) -> np.ndarray:
        """The 4 x 3 matrix A of Eq. (1): wheel contact speeds v = A V, V = (Vx, Vy, Omega).

        Row j is ``(d_jx, d_jy, r_j x d_j)``: the drive direction and the moment arm of wheel j.
        By virtual work (Eq. 3) the body force and moment are ``F = A^T f``.
        """
        positions = np.asarray(self.wheel_positions_m)
        directions = np.asarray(self.wheel_directions)
        arms = positions[:, 0] * directions[:, 1] - positions[:, 1] * directions[:, 0]
        return np.column_stack([directions, arms])

    @classmethod
    def from_robot_parameters(cls, params: Any) -> RobotBodyConfig:
        """Build the body from the robot model's parameters.

        Args:
            params: A ``framework.world.robot.RobotParameters`` (read by attribute only, so
                this module does not depend on it).
        """
        wheels = params.wheels
        positions, directions = tangential_wheels(wheels.alpha_rad, wheels.beta_rad,
                                                  wheels.distance_m)
        return cls(mass_kg=params.body.mass_kg, radius_m=params.body.radius_m,
                   front_distance_m=params.body.front_offset_m, height_m=params.body.height_m,
                   wheel_radius_m=wheels.radius_m, wheel_positions_m=positions,
                   wheel_directions=directions, dribbler_length_m=params.dribbler.length_m,
                   moment_kgm2=params.body.moment_of_inertia_kgm2)

    def hull_vertices(self) -> list[tuple[float, float]]:
        """Polygon of the hull in the body frame: the circle's arc plus the flat front."""
        half_angle = math.acos(self.front_distance_m / self.radius_m)
        angles = np.linspace(half_angle, 2.0 * math.pi - half_angle, self.hull_arc_vertices)
        # The first and last vertices are the front corners, exactly on the chord.
        return [(self.radius_m * math.cos(a), self.radius_m * math.sin(a)) for a in angles]


@dataclass(frozen=True)
class BallConfig:
    """Ball-floor friction (two-phase sliding/rolling model). Radius and mass come from the field.

    A kicked ball starts sliding without spin; sliding friction ``mu_s m g`` both slows it and
    spins it up until its contact point stops slipping, then it rolls with a small rolling
    resistance. For a solid sphere (I = 2/5 m r^2) rolling starts at 5/7 of the kick speed.

    Attributes:
        sliding_deceleration_mps2: mu_s * g while sliding. 3.6 m/s^2 (mu_s = 0.37) is the
            TIGERs Mannheim default (Sumatra ``BallParameters.accSlide = -3600 mm/s^2``); other
            SSL teams report 3.0 (Tyr) on similar carpet.
        rolling_deceleration_mps2: Rolling resistance. 0.4 m/s^2 is the TIGERs default
            (``accRoll = -400 mm/s^2``); 0.26-0.5 are reported by other teams.
        inertia_factor: I / (m r^2) of the ball about a horizontal axis; 0.4 for a solid sphere
            (a golf ball is close to solid), which gives the 5/7 switch ratio. TIGERs fit 0.62
            on their carpet; we keep the physical model.
    """

    sliding_deceleration_mps2: float = 3.6
    rolling_deceleration_mps2: float = 0.4
    inertia_factor: float = 0.4

    @property
    def sliding_friction(self) -> float:
        """The sliding friction coefficient mu_s implied by the sliding deceleration."""
        return self.sliding_deceleration_mps2 / GRAVITY_MPS2


@dataclass(frozen=True)
class ContactConfig:
    """Restitution (e) and Coulomb friction (mu) of every contact pair.

    The seed gives only the flat front's coefficients (section 6.2). The other values are our
    assumptions (see docs/physics.md): SSL walls and robot covers are hard plastic or wood, the
    ball is a golf ball.

    Attributes:
        front_tangential_restitution: e1 of Eq. (15): a ball touching the flat front keeps this
            fraction of its tangential velocity relative to the robot.
        front_normal_restitution: e2 of Eq. (15): it leaves with this fraction of its normal
            approach speed.
        ball_hull_restitution / ball_hull_friction: ball against the round part of a robot.
        ball_wall_restitution / ball_wall_friction: ball against a field or goal wall.
        robot_wall_restitution / robot_wall_friction: robot against a wall.
        robot_robot_restitution / robot_robot_friction: robot against robot.
        front_friction: Coulomb friction of the front for a resting (dribbled) ball.
    """

    front_tangential_restitution: float = 0.65
    front_normal_restitution: float = 0.34
    ball_hull_restitution: float = 0.5
    ball_hull_friction: float = 0.2
    ball_wall_restitution: float = 0.6
    ball_wall_friction: float = 0.1
    robot_wall_restitution: float = 0.2
    robot_wall_friction: float = 0.3
    robot_robot_restitution: float = 0.1
    robot_robot_friction: float = 0.3
    front_friction: float = 0.3

    def shape_materials(self) -> dict[str, tuple[float, float]]:
        """Per-shape (elasticity, friction) whose pairwise products give the configured pairs.

        Chipmunk combines two shapes' coefficients by multiplying them. With three materials
        (wall, robot, ball) and three pairs handled by Chipmunk (ball-wall, robot-wall,
        robot-robot) the products can be solved exactly: robot = sqrt(robot-robot), wall =
        robot-wall / robot, ball = ball-wall / wall. Ball-robot contacts are set per contact
        in a callback and do not use these.
        """
        def solve(ball_wall: float, robot_wall: float, robot_robot: float) -> tuple[float, ...]:
            robot = math.sqrt(robot_robot)
            wall = robot_wall / robot
            return wall, robot, ball_wall / wall

        e_wall, e_robot, e_ball = solve(self.ball_wall_restitution, self.robot_wall_restitution,
                                        self.robot_robot_restitution)
        u_wall, u_robot, u_ball = solve(self.ball_wall_friction, self.robot_wall_friction,
                                        self.robot_robot_friction)
        return {"wall": (e_wall, u_wall), "robot": (e_robot, u_robot), "ball": (e_ball, u_ball)}


@dataclass(frozen=True)
class DriveConfig:
    """How wheel forces reach the floor.

    Attributes:
        wheel_floor_friction: mu between a wheel's rubber rollers and the carpet. Each wheel
            carries a quarter of the weight, so its drive force is limited to ``mu m g / 4``
            (3.78 N for 2.2 kg). 0.7 is the robot model's value (``traction_coefficient`` in
            robot.toml, a "conservative estimation" another SSL team uses); not measured. With
            the default wheel layout it allows 5.3 m/s^2 forwards and 4.3 m/s^2 sideways, above
            the seed's 2.627 m/s^2 (Table 4), so traction limits only hard manoeuvres.
        linear_damping_n_per_mps: Rolling resistance of the omni wheels' free rollers and hubs,
            lumped as a linear damping force ``-c v`` on the body. 0.22 N s/m equals a rolling
            resistance coefficient of 0.01 at 1 m/s (0.22 N for 2.2 kg). Rotation decays with
            the same time constant ``m / c`` (10 s). Drive-direction resistance of motors and
            gears belongs to the motor model, which sees the wheel speeds.
    """

    wheel_floor_friction: float = _ROBOT.wheels.traction_coefficient
    linear_damping_n_per_mps: float = 0.22

    def damping_time_constant_s(self, mass_kg: float) -> float:
        """Time constant ``m / c`` of the velocity decay of a free-rolling robot (s)."""
        if self.linear_damping_n_per_mps <= 0.0:
            return math.inf
        return mass_kg / self.linear_damping_n_per_mps


@dataclass(frozen=True)
class KickerConfig:
    """The solenoid kicker (Table 1: 3 solenoids, 240 V).

    Attributes:
        max_speed_mps: Top kick speed; requested speeds are clipped to it. 10 m/s is the seed's
            shoot velocity (Table 4).
        touch_tolerance_m: A ball whose surface is within this gap of the flat front (and
            within the dribbler's width) counts as touching the kicker.
    """

    max_speed_mps: float = _ROBOT.kicker.top_speed_mps
    touch_tolerance_m: float = 0.005


@dataclass(frozen=True)
class DribblerConfig:
    """The dribbler as a bounded spring-damper holding the ball at the front.

    While the dribbler runs and the ball is in the capture zone (touching the front within the
    dribbler's width, or up to ``capture_gap_m`` away from it), a force pulls the ball to the
    front centre: ``F = m_b (w^2 e + 2 z w de/dt)``, e being the ball's offset from the
    dribbler point (moving with the robot). The force is limited to the level's grip: when more
    would be needed the ball slips, pulled by the limit only, and is lost as soon as it leaves
    the capture zone (a hard tackle or a fast turn). The reaction acts on the robot. The seed
    gives no numbers (its DM command is on/off); these are assumptions.

    Attributes:
        max_force_n: Force limit for levels 0 (off), 1, 2, 3 (N). 0.6 N holds the ball in a
            turn of about 11 rad/s (centripetal m w^2 r at r = 96.5 mm) or at 13 m/s^2.
        natural_frequency_radps: w of the spring-damper.
        damping_ratio: z of the spring-damper (1: critically damped).
        capture_gap_m: How far in front of the front face the ball can be captured.
    """

    max_force_n: tuple[float, float, float, float] = (0.0, 0.2, 0.4, 0.6)
    natural_frequency_radps: float = 60.0
    damping_ratio: float = 1.0
    capture_gap_m: float = 0.010


@dataclass(frozen=True)
class PhysicsConfig:
    """Everything the physics world needs besides the field.

    Attributes:
        step_s: The fixed time step (2 ms: the firmware's control period, 500 Hz).
        solver_iterations: Chipmunk's iterations per step.
        collision_slop_m: Allowed overlap before Chipmunk corrects positions. Chipmunk's default
            (0.1) assumes pixels; with metres it must be small.
        wall_thickness_m: Thickness of the field's outer walls (thick: nothing tunnels).
        robot, ball, contacts, drive, kicker, dribbler: see their classes.
    """

    step_s: float = 0.002
    solver_iterations: int = 10
    collision_slop_m: float = 0.0005
    wall_thickness_m: float = 0.5
    robot: RobotBodyConfig = field(default_factory=RobotBodyConfig)
    ball: BallConfig = field(default_factory=BallConfig)
    contacts: ContactConfig = field(default_factory=ContactConfig)
    drive: DriveConfig = field(default_factory=DriveConfig)
    kicker: KickerConfig = field(default_factory=KickerConfig)
    dribbler: DribblerConfig = field(default_factory=DribblerConfig)

    @classmethod
    def from_robot_parameters(cls, params: Any, **changes: Any) -> PhysicsConfig:
        """The default physics with the robot model's body, traction and kicker top speed.

        Args:
            params: A ``framework.world.robot.RobotParameters``.
            **changes: Further fields of this class to replace.
        """
        base = cls()
        config = replace(
            base,
            robot=RobotBodyConfig.from_robot_parameters(params),
            drive=replace(base.drive, wheel_floor_friction=params.wheels.traction_coefficient),
            kicker=replace(base.kicker, max_speed_mps=params.kicker.top_speed_mps))
        return replace(config, **changes)
