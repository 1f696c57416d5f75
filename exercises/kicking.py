# Your exercise: write your code where it says YOUR CODE HERE; the rest is given.
"""The reflective kick (seed paper, section 6.2, Fig. 17, Eq. 15).

A ball rolls towards our robot. Instead of stopping it first, the robot kicks it on the move: the
ball leaves with what is left of its own velocity after the bounce plus the kick. Which way the
robot must face for the ball to leave towards a target is Eq. 15, solved for theta by Newton's
method.

Angles (all in radians, counter-clockwise positive), as in Fig. 17::

     target *                  * front of the robot (its kicker), direction n
             \\                /
              \\   phi        /   theta       both angles are measured
               \\            /                counter-clockwise from r
                \\          /
                 \\        /
                  \\      /
                    [R] ------------------------> r
                              <----------- o    the incoming ball, speed v

* ``r``: the reference direction, opposite to the incoming ball's velocity (it points from the
  robot to where the ball comes from). Both angles are measured from ``r``.
* ``phi``: the direction the ball must leave in (towards the target), measured from ``r``.
  ``phi = 0`` sends the ball straight back; ``phi = pi/2`` turns it by a right angle.
* ``theta``: the direction of the robot's front (its kicker), measured from ``r``.

Bounce model (behind Eq. 15): split the incoming velocity into a part along the front direction
and a part along the front face. The front part ``v cos(theta)`` bounces back scaled by the normal
restitution ``e2`` and the kicker adds ``a`` on top; the face part ``v sin(theta)`` is kept scaled
by the tangential restitution ``e1``. The outgoing direction is then ``theta`` plus the angle
whose tangent is ``e1 v sin(theta) / (e2 v cos(theta) + a)``; it equals ``phi`` exactly when::

    tan(phi - theta) = e1 v sin(theta) / (e2 v cos(theta) + a)          (Eq. 15)

For ``|theta| < pi/2`` the denominator is positive, so Eq. 15 is the same as
``g(theta) = theta + atan2(e1 v sin(theta), e2 v cos(theta) + a) - phi = 0``. ``g`` has no poles
and ``g'(theta) >= 1``, so Newton's method on ``g`` converges quickly; we use that form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from framework.student import field_by_name, robot_by_name, wrap_angle
from exercises.inputs import require_point
from exercises.paper_parameters import ReflectiveKickParameters, reflective_kick_parameters

Point = tuple[float, float]
Vector = tuple[float, float]


@dataclass(frozen=True)
class ReflectiveKickSolution:
    """Result of solving Eq. 15.

    Attributes:
        theta_rad: the robot's front direction measured from the reference direction r (see the
            module docstring). When ``converged`` is False this is the fallback (see ``reason``).
        converged: True if ``theta_rad`` satisfies Eq. 15 within the tolerance.
        iterations: Newton steps taken.
        residual_rad: ``g(theta)``, the angle (rad) by which the ball would miss ``phi``.
        reason: empty when converged, otherwise why not, in words.
    """

    theta_rad: float
    converged: bool
    iterations: int
    residual_rad: float
    reason: str = ""


@dataclass(frozen=True)
class ReflectiveKickPose:
    """Where the robot must be, and which way it must face, to kick a moving ball to a target.

    Attributes:
        position: the robot's centre (x, y) in m, global frame.
        heading_rad: the robot's heading (front direction) in rad, global frame.
        solution: the Eq. 15 solution this pose comes from.
    """

    position: Point
    heading_rad: float
    solution: ReflectiveKickSolution


def eq15_residual(theta_rad: float, phi_rad: float, speed_mps: float,
                  params: ReflectiveKickParameters | None = None) -> float:
    """Angle form of Eq. 15: ``g(theta) = theta + atan2(e1 v sin theta, e2 v cos theta + a) - phi``.

    Args:
        theta_rad: the robot's front direction from the reference direction r, in rad.
        phi_rad: the wanted outgoing direction from r, in rad.
        speed_mps: v, the incoming ball speed in m/s (>= 0).
        params: e1, e2 and a; the paper's values by default.

    Returns:
        The angle in rad between the direction the ball would leave in and ``phi``; 0 solves
        Eq. 15.
    """
    p = params or reflective_kick_parameters()
    # YOUR CODE HERE
    return 0.0


def eq15_residual_derivative(theta_rad: float, speed_mps: float,
                             params: ReflectiveKickParameters | None = None) -> float:
    """``g'(theta)``, the derivative of :func:`eq15_residual` with respect to theta (Eq. 15).

    With ``N = e1 v sin theta`` and ``D = e2 v cos theta + a``:
    ``g' = 1 + e1 v (e2 v + a cos theta) / (N^2 + D^2)``, at least 1 for ``|theta| <= pi/2``.

    Args:
        theta_rad: the robot's front direction from r, in rad.
        speed_mps: the incoming ball speed v in m/s.
        params: e1, e2 and a; the paper's values by default.

    Returns:
        The derivative (dimensionless).
    """
    p = params or reflective_kick_parameters()
    # YOUR CODE HERE
    return 1.0


def solve_reflective_kick(phi_rad: float, speed_mps: float,
                          params: ReflectiveKickParameters | None = None,
                          initial_theta_rad: float | None = None) -> ReflectiveKickSolution:
    """Solve Eq. 15 for the robot's front direction theta by Newton's method (section 6.2).

    Newton's step is ``theta <- theta - g(theta) / g'(theta)`` on the angle form ``g`` of Eq. 15
    (:func:`eq15_residual`). Safeguards:

    * a step that leaves the physical range ``|theta| <= max_abs_theta_rad`` is cut back to the
      range's edge (``g`` is increasing, so the root, if any, lies inside);
    * a derivative below 1e-12 (impossible for this model, but checked) stops the iteration;
    * no root in the range (the target is too far round: ``g`` has one sign on the whole range),
      or no convergence in ``max_iterations`` steps, gives ``converged=False`` with the reason, and
      ``theta_rad`` is the fallback: the edge of the range nearest to a solution.

    Args:
        phi_rad: the wanted outgoing direction from the reference direction r, in rad
            (wrapped into (-pi, pi] by ``framework.student.wrap_angle``).
        speed_mps: v, the incoming ball speed in m/s; must be >= 0.
        params: e1, e2, a and the iteration limits; the paper's values by default.
        initial_theta_rad: Newton's starting point; default ``phi / 2`` (the mirror direction,
            exact for a perfectly elastic bounce with no kick).

    Returns:
        The solution; check ``converged`` before kicking.

    Raises:
        ValueError: ``speed_mps`` is negative or not finite, or ``phi_rad`` is not finite.
    """
    if not math.isfinite(speed_mps) or speed_mps < 0.0:
        raise ValueError(f"speed_mps must be a finite speed >= 0 m/s, got {speed_mps!r}")
    if not math.isfinite(phi_rad):
        raise ValueError(f"phi_rad must be a finite angle in rad, got {phi_rad!r}")
    p = params or reflective_kick_parameters()
    phi = wrap_angle(phi_rad)
    limit = p.max_abs_theta_rad
    low = eq15_residual(-limit, phi, speed_mps, p)
    high = eq15_residual(limit, phi, speed_mps, p)
    if low > 0.0 or high < 0.0:
        edge = -limit if low > 0.0 else limit
        return ReflectiveKickSolution(
            edge, False, 0, eq15_residual(edge, phi, speed_mps, p),
            f"no solution with |theta| <= {limit:.3f} rad: the target is too far round "
            f"(phi = {phi:.3f} rad at v = {speed_mps:.2f} m/s); theta is the nearest edge")
    theta = phi / 2.0 if initial_theta_rad is None else initial_theta_rad
    theta = min(max(theta, -limit), limit)
    # YOUR CODE HERE
    return ReflectiveKickSolution(theta, False, p.max_iterations,
                                  eq15_residual(theta, phi, speed_mps, p),
                                  f"Newton did not converge in {p.max_iterations} steps")


def reflect_ball(ball_velocity: Vector, heading_rad: float,
                 params: ReflectiveKickParameters | None = None) -> Vector | None:
    """Outgoing ball velocity after a reflective kick: the bounce model behind Eq. 15.

    The incoming velocity is split along the robot's front ``n = (cos h, sin h)`` and its face
    ``t = (-sin h, cos h)``: ``out = (-e2 (u.n) + a) n + e1 (u.t) t``. This is the forward model;
    Eq. 15 is its inverse (:func:`solve_reflective_kick`).

    Args:
        ball_velocity: the incoming ball velocity (vx, vy) in m/s, global frame.
        heading_rad: the robot's heading in rad, global frame.
        params: e1, e2 and a; the paper's values by default.

    Returns:
        The outgoing velocity (vx, vy) in m/s, global frame, or None when the ball does not move
        into the front face (``u.n >= 0``: it is still or moving away from the kicker; a still ball
        gets the plain kick, see :func:`plain_kick`).
    """
    p = params or reflective_kick_parameters()
    nx, ny = math.cos(heading_rad), math.sin(heading_rad)
    tx, ty = -ny, nx
    # YOUR CODE HERE
    return None


def plain_kick(heading_rad: float, params: ReflectiveKickParameters | None = None) -> Vector:
    """Velocity (m/s, global frame) of a ball at rest kicked with speed ``a`` along the heading."""
    p = params or reflective_kick_parameters()
    return (p.kick_speed_mps * math.cos(heading_rad), p.kick_speed_mps * math.sin(heading_rad))


def reflective_kick_pose(contact: Point, ball_velocity: Vector, target: Point,
                         params: ReflectiveKickParameters | None = None,
                         kicker_offset_m: float | None = None) -> ReflectiveKickPose:
    """Pose for kicking a moving ball towards ``target`` without stopping it (section 6.2).

    ``contact`` is where the ball will meet the kicker (a point on the ball's predicted path,
    Fig. 17). The reference direction r points against the ball's velocity; phi is the target's
    direction from r; Eq. 15 gives theta; the heading is ``angle(r) + theta``; the robot's centre
    stands ``kicker_offset_m`` behind the ball's centre along the heading.

    Args:
        contact: the ball's centre (x, y) at the moment of the kick, in m, global frame.
        ball_velocity: the incoming ball velocity (vx, vy) in m/s, global frame.
        target: the point (x, y) in m, global frame, the ball must be sent towards.
        params: e1, e2, a; the paper's values by default.
        kicker_offset_m: distance from the robot's centre to the ball's centre when the ball
            touches the front face; by default the robot's front offset (75 mm,
            ``framework/world/robot.toml``) plus the ball radius (21.5 mm, ``fields.toml``).

    Returns:
        The pose. For a (nearly) still ball, v < 1 mm/s, r is taken from the target, so theta = phi
        = 0 and the robot simply faces the target.

    Raises:
        ValueError: ``target`` coincides with ``contact``.
    """
    contact = require_point("contact", contact)
    ball_velocity = require_point("ball_velocity", ball_velocity)
    target = require_point("target", target)
    if kicker_offset_m is None:
        kicker_offset_m = robot_by_name().body.front_offset_m + field_by_name().ball_radius_m
    to_target = (target[0] - contact[0], target[1] - contact[1])
    if math.hypot(*to_target) < 1e-9:
        raise ValueError(f"target {target} is the contact point itself; give a target elsewhere")
    out_angle = math.atan2(to_target[1], to_target[0])
    speed = math.hypot(*ball_velocity)
    if speed < 1e-3:
        reference = out_angle
        speed = 0.0
    else:
        reference = math.atan2(-ball_velocity[1], -ball_velocity[0])
    solution = solve_reflective_kick(wrap_angle(out_angle - reference), speed, params)
    heading = wrap_angle(reference + solution.theta_rad)
    position = (contact[0] - kicker_offset_m * math.cos(heading),
                contact[1] - kicker_offset_m * math.sin(heading))
    return ReflectiveKickPose(position, heading, solution)
