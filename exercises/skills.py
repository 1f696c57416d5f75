# Given: this file works as it is; read it, use it, change it if you need to.
"""The reference team's tasks (paper section 6.1, "task layer"): pure functions
``task(world, number, params) -> Command`` that the roles of :mod:`exercises.roles` combine.

* :func:`go_to` -- move to a point while avoiding obstacles: the path planner of Fig. 16
  (:func:`exercises.planning.plan_path`) with the other robots, the defense areas and, when
  asked, the ball as obstacles; then "turn to" a heading.
* :func:`face_ball` -- turn to the ball.
* :func:`kick_ball` -- get behind a ball at rest (or slow) on the line through the aim point
  and kick it there, at a speed the referee accepts (:func:`safe_kick_power`).
* :func:`reflective_kick` -- kick a ball that rolls towards us on to a target without stopping
  it (section 6.2, Eq. 15, :func:`exercises.kicking.reflective_kick_pose`).
* :func:`best_shot` and :func:`best_pass` -- where to kick: the course with the highest value
  of safety (Eq. 16, :mod:`exercises.safety`).

Frame: ours, as always (we attack +x, ``framework.student``). The algorithm modules take plain
``(x, y)`` tuples "in the global frame"; our frame is as good a frame as any for them, so we hand
them our points, with our goal on the -x side (``our_goal_positive=False``) and theirs on the +x
side (``positive_side=True``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from framework.student import Command, NoParams, Vec2, World, angle_difference, robot_by_name
from exercises import turning
from exercises.kicking import reflective_kick_pose
from exercises.paper_parameters import planning_parameters, reflective_kick_parameters
from exercises.planning import NO_PATH, follow_path, inflate_obstacles, plan_path
from exercises.safety import CourseChoice, best_course, goal_mouth_targets, goal_posts

# --- tunables (one place) --------------------------------------------------------------------

PLAY_SPEED_MPS = 2.0
"""Top speed in play (the robot can do more; 2 m/s keeps it controllable)."""
STOP_SPEED_MPS = 1.2
"""Top speed while the ball is dead (the rules allow 1.5 m/s; a margin for overshoot)."""
BRAKING_MPS2 = 2.5
"""Deceleration planned for when arriving at a target (m/s^2, :func:`planning.follow_path`)."""
TURN_GAIN_PER_S = 4.0
"""Proportional gain of the heading controller (rad/s per rad)."""
MAX_TURN_RADPS = 6.0
"""Largest turn rate commanded (rad/s)."""
DEFENSE_CLEARANCE_M = 0.15
"""Field players keep their centre this far outside both defense areas (m). More than the
robot's radius: opponents push, and a field player pushed into our area while the goalkeeper is
there is a penalty kick (the referee judges the robot's centre)."""

AREA_BRAKING_MPS2 = 1.5
"""Deceleration planned for before the clearance line of a defense area (m/s^2): less than
``BRAKING_MPS2``, for the robot's lag and for the bumps that happen in the crowd there."""
ESCAPE_GAIN_PER_S = 10.0
"""Inside the clearance band a field player drives outwards at this many m/s per metre it is
inside (at the area's line: 1.5 m/s; :func:`brake_before_defense_areas`)."""
ESCAPE_MAX_MPS = 2.0
"""... at most this fast (m/s)."""
KEEPER_BALL_M = 0.3
"""A ball this close to our defense area (m) is the goalkeeper's (:func:`goalkeepers_ball`)."""
SCREEN_M = 0.45
"""... and the field player nearest to it waits this far from it (m; :func:`off_ball_spot`),
..."""
SCREEN_TURN_RAD = 0.8
"""... this far round (rad) from the line from our goal through the ball: out of the way of the
opponents who drive at the ball from the field and push whatever is in between into our area
(scripted chasers pushed 20 field players in in 120 situations when it waited on the line,
13 at 0.8 rad)."""
ROBOT_RADIUS_M = robot_by_name().body.radius_m
"""Our robots' radius (m): 87.5 mm, ``framework/world/robot.toml`` (paper Table 1)."""
NEAR_AREA_M = 1.0
"""Within this distance of a defense area a field player turns slowly when it moves fast (m;
:func:`limit_turn_near_defense_areas`) ..."""
TURN_ACCELERATION_MPS2 = 1.5
"""... so that its speed times its turn rate stays below this (m/s^2): the force that turns its
velocity with it is then a fifth of the wheels' grip."""
ESCAPE_SLACK_MPS = 0.1
"""A robot moving towards a defense area this much faster than it could still stop from before
the clearance line is told to go straight out (m/s)."""

KICKER_SPEED_MPS = robot_by_name().kicker.top_speed_mps
"""Ball speed of a full-power kick off a robot at rest (m/s): 10 m/s, ``robot.toml``."""
KICK_POWER_LEVELS = robot_by_name().kicker.power_levels
"""The largest ``kick_power`` (15, ``robot.toml``): full power, :data:`KICKER_SPEED_MPS`."""
MAX_BALL_SPEED_MPS = 9.0
"""The ball speed we allow ourselves: the referee calls a foul above 10 m/s (a margin)."""
NORMAL_RESTITUTION = reflective_kick_parameters().normal_restitution
"""e2 of Eq. 15: the part of the ball's closing speed the robot's front gives back."""

STAGING_M = 0.25
"""Before a kick the robot's centre waits this far behind the ball on the kick line (m)."""
CONTACT_M = 0.0965
"""Robot centre to ball centre when the ball touches the front: 75 mm + 21.5 mm (m)."""
APPROACH_SPEED_MPS = 1.5
"""Speed of the last few centimetres towards the ball in play, kicker armed (m/s)."""
GENTLE_APPROACH_SPEED_MPS = 0.8
"""... and in a set play, where a push before the kick would be the first touch (m/s)."""
ALIGNED_M = 0.035
"""The robot is on the kick line when its centre is within this distance of it (m)."""
ALIGNED_RAD = 0.15
"""... and facing along it within this angle (rad)."""


# --- movement: Fig. 16 --------------------------------------------------------------------------

@dataclass(frozen=True)
class GoTo:
    """Parameters of :func:`go_to`.

    Attributes:
        target: where to go (m).
        face_rad: heading to turn to (rad); None keeps the current heading.
        max_speed_mps: speed limit (m/s).
        avoid_ball_m: also keep this far (m, centre to centre) from the ball; 0 ignores it.
        kick: arm the kicker on the way; kick_power 0-15.
        field_player: keep out of both defense areas (every robot but the goalkeeper).
    """

    target: Vec2
    face_rad: float | None = None
    max_speed_mps: float = PLAY_SPEED_MPS
    avoid_ball_m: float = 0.0
    kick: bool = False
    kick_power: int = 0
    field_player: bool = True


def segment_meets_circle(start: Vec2, end: Vec2, centre: Vec2, radius_m: float) -> bool:
    """True if the segment from ``start`` to ``end`` passes closer than ``radius_m`` to
    ``centre`` (m)."""
    course = end - start
    length2 = course.dot(course)
    t = 0.0 if length2 < 1e-12 else max(0.0, min(1.0, (centre - start).dot(course) / length2))
    return (start + course * t).distance_to(centre) < radius_m


def around_circle(start: Vec2, target: Vec2, centre: Vec2, radius_m: float,
                  step_rad: float = 0.6) -> tuple[Vec2, Vec2] | None:
    """Two waypoints that walk round the circle (``centre``, ``radius_m``) towards ``target``,
    one each way round (the shorter way first), or None if the straight line does not cross
    the circle.

    The planner of Fig. 16 follows an obstacle's AABB, which is right for robots but far too
    wide for a big round keep-out zone (the 0.5 m circle round a dead ball, a defense area): a
    robot that stands inside the box but outside the circle would find no path. For those we
    orbit instead: from afar we head for the tangent point of a slightly larger circle (the
    shortest way round a circle runs along a tangent), and from close by a waypoint just
    outside the circle, ``step_rad`` further round.
    """
    if start.distance_to(centre) < 1e-9 or not segment_meets_circle(start, target, centre,
                                                                   radius_m):
        return None
    here = (start - centre).angle
    turn = angle_difference((target - centre).angle, here)
    short = math.copysign(1.0, turn if turn != 0.0 else 1.0)
    orbit = radius_m + 0.08
    distance = start.distance_to(centre)
    if distance > orbit:
        spread = math.acos(orbit / distance)       # angle at the centre to the tangent point
        return (centre + Vec2.polar(orbit, here + short * spread),
                centre + Vec2.polar(orbit, here - short * spread))
    return (centre + Vec2.polar(orbit, here + short * step_rad),
            centre + Vec2.polar(orbit, here - short * step_rad))


def out_of_circle(point: Vec2, centre: Vec2, radius_m: float) -> Vec2:
    """``point`` pushed radially out of the circle (``centre``, ``radius_m``)."""
    offset = point - centre
    if offset.length >= radius_m:
        return point
    if offset.length < 1e-9:
        offset = Vec2(-1.0, 0.0)
    return centre + offset.normalized() * radius_m


def defense_area_zones(world: World, clearance_m: float = DEFENSE_CLEARANCE_M
                       ) -> list[tuple[Vec2, float, float]]:
    """For each defense area: (goal centre, radius of a circle round the area, clearance).

    The 2010 area is two quarter circles of radius R round the ends of a straight stretch on
    the goal line, so a circle of radius R + stretch/2 round the goal centre holds it; a
    rectangular area (modern fields) is held by the circle through its far corners.
    """
    field = world.field
    if field.rectangular_defense:
        radius = math.hypot(field.defense_area_depth_m, field.defense_area_width_m / 2)
    else:
        radius = field.defense_radius_m + field.defense_stretch_m / 2
    return [(Vec2(sign * field.half_length_m, 0.0), radius, clearance_m) for sign in (-1.0, 1.0)]


def out_of_defense_areas(world: World, point: Vec2, clearance_m: float = DEFENSE_CLEARANCE_M
                         ) -> Vec2:
    """``point`` moved out of both defense areas, ``clearance_m`` beyond their line (m).

    A point behind a goal line, in line with the defense area, counts as inside: going there
    a field player would cross the area (and stand in the goal).
    """
    field = world.field
    reach = field.defense_radius_m + field.defense_stretch_m / 2 + clearance_m
    if abs(point.x) > field.half_length_m - clearance_m and abs(point.y) < reach:
        point = Vec2(math.copysign(field.half_length_m - clearance_m, point.x), point.y)
    for positive in (False, True):
        sign = 1.0 if positive else -1.0
        for _ in range(60):
            probe = point + Vec2(sign * clearance_m, 0.0)
            if not (field.in_defense_area(point.x, point.y, positive)
                    or field.in_defense_area(probe.x, probe.y, positive)):
                break
            # step away from the nearest end of the straight stretch (radially out of the arc)
            anchor_y = max(-field.defense_stretch_m / 2, min(field.defense_stretch_m / 2, point.y))
            anchor = Vec2(sign * field.half_length_m, anchor_y)
            away = (point - anchor).normalized()
            if away.length == 0.0 or away.x * sign > 0:
                away = Vec2(-sign, 0.0)
            point = point + away * 0.02
    return point


def enters_defense_area(world: World, start: Vec2, end: Vec2, positive: bool,
                        clearance_m: float = DEFENSE_CLEARANCE_M) -> bool:
    """True if the segment comes into a defense area (grown by ``clearance_m``); sampled
    every 5 cm."""
    field = world.field
    centre, radius, _ = defense_area_zones(world)[1 if positive else 0]
    if not segment_meets_circle(start, end, centre, radius + clearance_m):
        return False                    # the circle round the area is missed: so is the area
    steps = max(2, math.ceil(start.distance_to(end) / 0.05))
    sign = 1.0 if positive else -1.0
    for k in range(1, steps + 1):
        p = start + (end - start) * (k / steps)
        if field.in_defense_area(p.x, p.y, positive) or field.in_defense_area(
                p.x + sign * clearance_m, p.y, positive):
            return True
    return False


def robot_obstacles(world: World, number: int):
    """The grown obstacles of Fig. 16a for robot ``number``: every other robot."""
    params = planning_parameters()
    centres = [tuple(r.position) for r in world.our_robots if r.number != number]
    centres += [tuple(r.position) for r in world.their_robots]
    return inflate_obstacles(centres, params)


def turn_towards(world: World, number: int, face_rad: float | None) -> float:
    """Turn rate (rad/s) that turns robot ``number`` towards ``face_rad`` the short way.

    The turning exercise's controller (:func:`exercises.turning.face_ball`) does it, aimed at a
    point 1 m from the robot in the direction ``face_rad``: that point's bearing is
    ``face_rad``, so every turn of the team (``go_to`` and the roles too) is the exercise's.
    """
    me = world.our_robot(number)
    if me is None or face_rad is None:
        return 0.0
    x, y = me.position.x, me.position.y
    aim = (x + math.cos(face_rad), y + math.sin(face_rad))
    return turning.face_ball((x, y), me.heading_rad, aim, gain_per_s=TURN_GAIN_PER_S,
                             max_rate_radps=MAX_TURN_RADPS)


def go_to(world: World, number: int, params: GoTo) -> Command:
    """Move to ``params.target`` around the obstacles (paper section 6.3, Fig. 16).

    1. The target is moved out of the keep-out zones: both defense areas for a field player,
       the circle of ``params.avoid_ball_m`` round the ball.
    2. If the straight line crosses a zone, the robot first walks round it
       (:func:`around_circle`); the point it heads for is an intermediate target.
    3. The other robots are grown so that our robot is a point (:func:`robot_obstacles`); the
       planner (:func:`exercises.planning.plan_path`) alternates step A (straight to the target
       or the first obstacle met) and step B (round that obstacle's AABB), drops the waypoints
       the visibility test allows and returns the shortest path found.
    4. We drive towards the path's next waypoint, braking so as to stop at the end
       (:func:`exercises.planning.follow_path`), and turn to ``params.face_rad``.
    """
    me = world.our_robot(number)
    if me is None:
        return Command.stop()
    start, target = me.position, params.target
    ball = world.ball.position if world.ball is not None else None
    if params.field_player:
        target = out_of_defense_areas(world, target)
    if ball is not None and params.avoid_ball_m > 0.0:
        target = out_of_circle(target, ball, params.avoid_ball_m)
    heading_for = target
    zones = []
    if ball is not None and params.avoid_ball_m > 0.0 and start.distance_to(ball) >= \
            params.avoid_ball_m * 0.9:
        zones.append((ball, params.avoid_ball_m))
    if params.field_player:
        for (centre, radius, clearance), positive in zip(defense_area_zones(world),
                                                        (False, True)):
            if enters_defense_area(world, start, target, positive, clearance):
                zones.append((centre, radius + clearance))
    obstacles = robot_obstacles(world, number)
    path = None
    for centre, radius in zones:
        ways = around_circle(start, target, centre, radius)
        if ways is None:
            continue
        # Fig. 16f: of the two ways round, the one whose planned path is shorter (the arc
        # still to walk counts too); a way blocked by robots ("no_path") comes last.
        options = []
        for waypoint in ways:
            if params.field_player:
                waypoint = out_of_defense_areas(world, waypoint)
            plan = plan_path(tuple(start), tuple(waypoint), obstacles, world.field)
            rest = abs(angle_difference((target - centre).angle, (waypoint - centre).angle))
            options.append((plan.status == NO_PATH, plan.length_m + rest * radius, plan,
                            waypoint))
        _, _, path, heading_for = min(options, key=lambda o: (o[0], o[1]))
        break
    if path is None:
        path = plan_path(tuple(start), tuple(target), obstacles, world.field)
    if params.field_player:
        # A detour round robots may cut into a defense area (robots crowd its edge): then walk
        # round the area instead, even if that brushes a robot -- a second defender in our
        # area is a penalty kick.
        for (centre, radius, clearance), positive in zip(defense_area_zones(world),
                                                        (False, True)):
            waypoint = Vec2(*path.next_waypoint)
            if enters_defense_area(world, start, waypoint, positive, clearance):
                ways = around_circle(start, waypoint, centre, radius + clearance)
                if ways is not None:
                    heading_for = out_of_defense_areas(world, ways[0])
                    path = plan_path(tuple(start), tuple(heading_for), (), world.field)
    motion = follow_path(path, me.heading_rad, tuple(target), params.max_speed_mps,
                         BRAKING_MPS2)
    velocity = Vec2(*motion.velocity_mps)
    if heading_for is not target and velocity.length > 0.0:
        velocity = velocity * (params.max_speed_mps / velocity.length)  # no braking mid-way
    if velocity.length > params.max_speed_mps:
        velocity = velocity * (params.max_speed_mps / velocity.length)
    omega = turn_towards(world, number, params.face_rad)
    if params.field_player:
        velocity = brake_before_defense_areas(world, me, velocity)
        omega = limit_turn_near_defense_areas(world, me, omega, velocity)
    return Command(velocity, omega, kick=params.kick,
                   kick_power=params.kick_power if params.kick else 0)


def distance_to_defense_area(world: World, point: Vec2, positive: bool) -> tuple[float, Vec2]:
    """Distance (m) from ``point`` to a defense area (0 inside: the field's
    ``distance_to_defense_area``) and the unit vector from the point towards the area's core.

    The core of the 2010 area is the straight stretch on the goal line round whose ends its
    arcs are drawn (the area is the points in front of the goal line within R of it), so the
    vector points inwards inside the area too (its opposite is the way out); a rectangular
    area is its own core (the vector is zero inside it).
    """
    field = world.field
    sign = 1.0 if positive else -1.0
    goal_x = sign * field.half_length_m
    if field.rectangular_defense:
        half = field.defense_area_width_m / 2
        low, high = sorted((goal_x, goal_x - sign * field.defense_area_depth_m))
        nearest = Vec2(max(low, min(high, point.x)), max(-half, min(half, point.y)))
    else:
        half = field.defense_stretch_m / 2
        nearest = Vec2(goal_x, max(-half, min(half, point.y)))
    distance = field.distance_to_defense_area(point.x, point.y, positive)
    return distance, (nearest - point).normalized()


def brake_before_defense_areas(world: World, me, velocity: Vec2) -> Vec2:
    """``velocity`` made safe near the defense areas: a field player keeps its centre
    ``DEFENSE_CLEARANCE_M`` outside both, whatever its role asked for and whoever pushes it.

    For each area, with d the robot's distance to it and ``towards`` the unit vector to it:

    1. **brake**: the part of the velocity towards the area is cut to ``sqrt(2 b (d - c))``
       (c the clearance, b ``AREA_BRAKING_MPS2``), the speed from which the robot can stop on
       the clearance line;
    2. **back out**: inside the clearance band (d < c) the robot drives outwards at
       ``ESCAPE_GAIN_PER_S * (c - d)`` or more -- a robot that only stopped there would be
       pushed in by the first opponent that drives into it;
    3. **escape**: when the robot *moves* towards the area faster than step 1 allows (its
       velocity lags the command, a teammate or an opponent pushes it), it is told to brake
       harder; within ``2 c`` of the area, to go straight out with nothing sideways, so that
       all of the motors' force goes into braking. (A sideways command next to the area --
       walking round the area or the ball at full speed -- used the motors' force for the
       turn, and the robot slid in.) If a robot behind it drives it in
       (:func:`pushing_robot`), it slips off sideways along the area's edge instead: it cannot
       out-push a robot like itself.
    """
    for positive in (False, True):
        distance, towards = distance_to_defense_area(world, me.position, positive)
        if distance > 1.0 or towards.length == 0.0:
            continue
        allowed = math.sqrt(2.0 * AREA_BRAKING_MPS2 * max(0.0, distance - DEFENSE_CLEARANCE_M))
        wanted = velocity.dot(towards)
        if wanted > allowed:
            velocity = velocity - towards * (wanted - allowed)
        moving = me.velocity.dot(towards)
        overshoot = moving - allowed
        outwards = -velocity.dot(towards)
        escape = min(ESCAPE_MAX_MPS, ESCAPE_GAIN_PER_S * max(0.0, DEFENSE_CLEARANCE_M - distance)
                     + max(0.0, overshoot))
        if overshoot > ESCAPE_SLACK_MPS and distance < 2.0 * DEFENSE_CLEARANCE_M:
            pusher = pushing_robot(world, me, towards)
            if pusher is not None:
                # A robot behind us drives us in: we cannot out-push it (the same robot, the
                # same grip), but we can slip off it sideways, along the area's edge.
                across = Vec2(-towards.y, towards.x)
                side = (me.position - pusher).dot(across)
                if side == 0.0:
                    side = 1.0 if me.position.y * across.y >= 0 else -1.0
                velocity = (across * math.copysign(1.0, side) - towards * 0.5).normalized() * \
                    ESCAPE_MAX_MPS
            else:
                velocity = towards * -max(escape, outwards)    # straight out, nothing sideways
        elif distance < DEFENSE_CLEARANCE_M and outwards < escape:
            velocity = velocity - towards * (escape - outwards)  # back out of the band
        elif overshoot > ESCAPE_SLACK_MPS:
            velocity = velocity - towards * min(1.0, overshoot)  # brake harder than asked
    return velocity


def goalkeepers_ball(world: World) -> bool:
    """True if the ball lies in our defense area or within ``KEEPER_BALL_M`` of it: the
    goalkeeper's ball, which field players leave alone.

    To play it a field player would have to get between the ball and our goal -- into the
    clearance band, where the robots that crowd round such a ball (ours and theirs, chasing it)
    push each other into the area: in the four second-defender penalties we traced in matches
    against the baseline the ball was within 0.2 m of our defense area.
    """
    if world.ball is None:
        return False
    return distance_to_defense_area(world, world.ball.position, False)[0] <= KEEPER_BALL_M


def off_ball_spot(world: World, default: Vec2) -> Vec2:
    """Where a field player that may not play the ball waits: ``default``, except while the
    ball is the goalkeeper's (:func:`goalkeepers_ball`) -- then ``SCREEN_M`` from the ball, on
    the field side of it but ``SCREEN_TURN_RAD`` round from the line from our goal through it,
    on the side of ``default``: out of the crowd at the edge of our area and out of the way of
    the opponents who come for the ball."""
    if world.ball is None or not goalkeepers_ball(world):
        return default
    ball = world.ball.position
    away = (ball - world.our_goal).normalized()
    if away.length == 0.0:
        away = Vec2(1.0, 0.0)
    side = 1.0 if away.cross(default - ball) >= 0.0 else -1.0
    return ball + away.rotated(side * SCREEN_TURN_RAD) * SCREEN_M


def pushing_robot(world: World, me, towards: Vec2) -> Vec2 | None:
    """The position of a robot (either team) that touches ``me`` from the side away from a
    defense area (``towards`` points from ``me`` to the area) and drives towards the area, or
    None."""
    contact = 2.0 * ROBOT_RADIUS_M + 0.03
    for robot in (*world.our_robots, *world.their_robots):
        if robot is me:
            continue
        offset = robot.position - me.position
        if (offset.length < contact and offset.dot(towards) < 0.0
                and robot.velocity.dot(towards) > ESCAPE_SLACK_MPS):
            return robot.position
    return None


def limit_turn_near_defense_areas(world: World, me, omega_radps: float,
                                  velocity: Vec2 = Vec2()) -> float:
    """The turn rate ``omega_radps`` limited near a defense area: 0 while escaping one
    (:func:`escaping_defense_area`); within ``NEAR_AREA_M`` of one, at most
    ``TURN_ACCELERATION_MPS2 / v``, v the larger of the robot's speed and the commanded
    ``velocity``'s (a robot that spins at rest and then sets off is no better off).

    Why: the drive holds the velocity in the robot's own frame and serves the turn first: the
    force ``M v omega`` that keeps the velocity turning with the robot comes before any braking
    (firmware ``kfw_control_step``), and at 1.4 m/s and 5 rad/s it is all the wheels' grip
    (``mu M g`` = 15 N). Such a robot cannot brake nor stop turning: it carried its velocity
    round with it and slid sideways into our defense area at 0.8 m/s while commanded straight
    out.
    """
    if escaping_defense_area(world, me):
        return 0.0
    near = min(distance_to_defense_area(world, me.position, positive)[0]
               for positive in (False, True))
    if near < NEAR_AREA_M:
        limit = TURN_ACCELERATION_MPS2 / max(me.velocity.length, velocity.length, 0.1)
        return max(-limit, min(limit, omega_radps))
    return omega_radps


def escaping_defense_area(world: World, me) -> bool:
    """True when robot ``me`` moves towards a defense area within ``2 c`` of it faster than it
    could still stop before the clearance line (step 3 of :func:`brake_before_defense_areas`).

    Then it must not turn either (:func:`limit_turn_near_defense_areas`).
    """
    for positive in (False, True):
        distance, towards = distance_to_defense_area(world, me.position, positive)
        if distance >= 2.0 * DEFENSE_CLEARANCE_M or towards.length == 0.0:
            continue
        allowed = math.sqrt(2.0 * AREA_BRAKING_MPS2 * max(0.0, distance - DEFENSE_CLEARANCE_M))
        if me.velocity.dot(towards) - allowed > ESCAPE_SLACK_MPS:
            return True
    return False


def ball_position(world: World) -> Vec2:
    """Where the ball is, for code that runs only while it is seen (a role's play, our set
    play); a LookupError otherwise, as :meth:`Role.me` raises for the robot."""
    if world.ball is None:
        raise LookupError("the ball is not seen")
    return world.ball.position


def face_ball(world: World, number: int, params: NoParams = NoParams()) -> Command:
    """Turn on the spot to face the ball (the paper's "turn to the ball"): the turn rate is the
    turning exercise's (:func:`exercises.turning.face_ball`), with this module's gain and
    largest rate."""
    me = world.our_robot(number)
    if me is None or world.ball is None:
        return Command.stop()
    ball = world.ball.position
    return Command(omega_radps=turning.face_ball(
        (me.position.x, me.position.y), me.heading_rad, (ball.x, ball.y),
        gain_per_s=TURN_GAIN_PER_S, max_rate_radps=MAX_TURN_RADPS))


# --- kicking -------------------------------------------------------------------------------------

def safe_kick_power(wanted_power: int, closing_speed_mps: float) -> int:
    """The largest kick power <= ``wanted_power`` that keeps the ball below 9 m/s.

    The ball leaves a kicker at ``kick_power / 15 * 10 m/s`` *plus* what the collision gives it:
    the front meets the ball at the closing speed u (robot towards ball, along the robot's
    front) and sends it off at about ``(1 + e2) u`` (e2 of Eq. 15). The referee calls "ball too
    fast" above 10 m/s, so we solve ``power / 15 * 10 + (1 + e2) u <= 9`` for the power.

    Args:
        wanted_power: the power the caller would like, 0-15.
        closing_speed_mps: u, m/s (negative values count as 0).
    """
    headroom = MAX_BALL_SPEED_MPS - (1.0 + NORMAL_RESTITUTION) * max(0.0, closing_speed_mps)
    allowed = math.floor(headroom / KICKER_SPEED_MPS * KICK_POWER_LEVELS)
    return max(0, min(wanted_power, allowed, KICK_POWER_LEVELS))


def power_for_speed(speed_mps: float) -> int:
    """Kick power (1-15) whose kick off a robot at rest gives the ball about ``speed_mps``."""
    return max(1, min(KICK_POWER_LEVELS, round(speed_mps / KICKER_SPEED_MPS * KICK_POWER_LEVELS)))


@dataclass(frozen=True)
class Kick:
    """Parameters of :func:`kick_ball`.

    Attributes:
        aim: where the ball should go (m).
        kick_power: 0-15, the power wanted (lowered by :func:`safe_kick_power`).
        max_speed_mps: speed limit on the way to the ball (m/s).
        field_player: keep out of the defense areas (False for the goalkeeper).
        approach_speed_mps: speed of the last approach, kicker armed (m/s).
    """

    aim: Vec2
    kick_power: int = 11
    max_speed_mps: float = PLAY_SPEED_MPS
    field_player: bool = True
    approach_speed_mps: float = APPROACH_SPEED_MPS


def kick_line(world: World, aim: Vec2) -> tuple[Vec2, Vec2]:
    """The ball's position a moment ahead (m) and the unit vector from it to ``aim``."""
    if world.ball is None:
        raise LookupError("the ball is not seen")
    ball = world.ball.position + world.ball.velocity * 0.1
    shot = (aim - ball).normalized()
    if shot.length == 0.0:
        shot = Vec2(1.0, 0.0)
    return ball, shot


def is_lined_up(world: World, number: int, aim: Vec2, slack: float = 1.0) -> bool:
    """True when robot ``number`` stands behind the ball on the line to ``aim``, facing it,
    close enough to start the last approach (``slack`` > 1 widens the tolerances)."""
    me = world.our_robot(number)
    if me is None or world.ball is None:
        return False
    ball, shot = kick_line(world, aim)
    to_ball = ball - me.position
    along = to_ball.dot(shot)
    across = abs(to_ball.cross(shot))
    facing = abs(angle_difference(shot.angle, me.heading_rad))
    return (0.0 < along < STAGING_M + 0.1 * slack and across < ALIGNED_M * slack
            and facing < ALIGNED_RAD * slack)


def kick_ball(world: World, number: int, params: Kick) -> Command:
    """Get behind the ball on the line from ``params.aim`` through it, then kick it to the aim.

    Two phases, decided from the world alone: away from the line, go to the staging point
    ``STAGING_M`` behind the ball, with the ball as an obstacle so the robot does not push it
    (a touch before the kick would be the set play's first touch); on the line and facing the
    aim, drive through the ball slowly with the kicker armed. The power is lowered so the ball
    stays below the referee's 10 m/s (:func:`safe_kick_power`).
    """
    me = world.our_robot(number)
    if me is None or world.ball is None:
        return Command.stop()
    ball, shot = kick_line(world, params.aim)
    if is_lined_up(world, number, params.aim, slack=1.6):
        closing = me.velocity.dot(shot) - world.ball.velocity.dot(shot)
        power = safe_kick_power(params.kick_power, max(closing, params.approach_speed_mps))
        through = ball + shot * 0.05
        return go_to(world, number, GoTo(through, shot.angle, params.approach_speed_mps,
                                         kick=True, kick_power=power,
                                         field_player=params.field_player))
    staging = ball - shot * STAGING_M
    # Come round the ball at a distance, then straight in along the kick line.
    return go_to(world, number, GoTo(staging, shot.angle, params.max_speed_mps,
                                     avoid_ball_m=0.16, field_player=params.field_player))


@dataclass(frozen=True)
class ReflectiveKick:
    """Parameters of :func:`reflective_kick`.

    Attributes:
        target: where the ball should go after the kick (m).
        kick_power: 0-15; the kick speed ``a`` of Eq. 15 is ``kick_power / 15 * 10 m/s``.
        field_player: keep out of the defense areas.
    """

    target: Vec2
    kick_power: int = 6
    field_player: bool = True


def ball_coming_to(world: World, number: int, min_speed_mps: float = 0.8,
                   reach_m: float = 0.6) -> Vec2 | None:
    """Where a ball rolling towards robot ``number`` meets it (m), or None.

    The point is the foot of the perpendicular from the robot's kicker (its front, ``CONTACT_M``
    ahead of the centre) onto the ball's course, if the ball moves faster than
    ``min_speed_mps``, towards the robot, and passes within ``reach_m``. Measuring from the
    kicker makes the reflective kick settle: a robot standing on the pose of Eq. 15 has its
    kicker on the course, so the contact point, and with it the pose, stays where it is.
    """
    me = world.our_robot(number)
    if me is None or world.ball is None:
        return None
    velocity = world.ball.velocity
    speed = velocity.length
    if speed < min_speed_mps:
        return None
    course = velocity * (1.0 / speed)
    kicker = me.position + Vec2.polar(CONTACT_M, me.heading_rad)
    ahead = (kicker - world.ball.position).dot(course)
    if ahead <= 0.1:
        return None
    foot = world.ball.position + course * ahead
    if foot.distance_to(me.position) > reach_m:
        return None
    return foot


def reflective_kick(world: World, number: int, params: ReflectiveKick) -> Command:
    """Kick a ball that rolls towards us on to ``params.target`` without stopping it (section
    6.2, Fig. 17).

    The contact point is where the ball's course passes us (:func:`ball_coming_to`); Eq. 15,
    ``tan(phi - theta) = e1 v sin(theta) / (e2 v cos(theta) + a)``, solved for theta by Newton's
    method (:func:`exercises.kicking.reflective_kick_pose`), gives the heading; the robot's
    centre stands just behind the contact point along that heading with the kicker armed.
    When Newton finds no solution (the target is too far round) the robot just blocks the ball:
    it stands on the contact point facing the ball, kicker off.
    """
    me = world.our_robot(number)
    if me is None or world.ball is None:
        return Command.stop()
    contact = ball_coming_to(world, number)
    if contact is None:
        return face_ball(world, number)
    incoming = world.ball.velocity
    kick_speed = params.kick_power / KICK_POWER_LEVELS * KICKER_SPEED_MPS
    eq15 = replace(reflective_kick_parameters(), kick_speed_mps=kick_speed)
    pose = reflective_kick_pose(tuple(contact), tuple(incoming), tuple(params.target), eq15,
                                CONTACT_M)
    if not pose.solution.converged:
        block = contact - incoming.normalized() * CONTACT_M
        return go_to(world, number, GoTo(block, (-incoming).angle, PLAY_SPEED_MPS + 0.5,
                                         field_player=params.field_player))
    heading = Vec2.polar(1.0, pose.heading_rad)
    closing = me.velocity.dot(heading) - incoming.dot(heading)
    power = safe_kick_power(params.kick_power, closing)
    return go_to(world, number, GoTo(Vec2(*pose.position), pose.heading_rad,
                                     PLAY_SPEED_MPS + 0.5, kick=True, kick_power=power,
                                     field_player=params.field_player))


# --- where to kick: Eq. 16 -----------------------------------------------------------------------

def shot_obstacles(world: World) -> list[tuple[float, float]]:
    """The obstacles of Eq. 16 for a ball course: their robots and their goal's posts (m)."""
    return [tuple(r.position) for r in world.their_robots] + list(goal_posts(world.field, True))


def best_shot(world: World, start: Vec2 | None = None) -> CourseChoice:
    """The point of their goal mouth whose course from ``start`` (default: the ball) has the
    highest value of safety (Eq. 16, :func:`exercises.safety.best_course`)."""
    origin = start if start is not None else (world.ball.position if world.ball is not None
                                              else Vec2())
    targets = goal_mouth_targets(world.field, positive_side=True)
    return best_course(tuple(origin), targets, shot_obstacles(world))


def best_pass(world: World, number: int, min_advance_m: float = -0.3) -> tuple[int, float] | None:
    """The teammate to pass to: (RoboNum, value of safety of the pass, Eq. 16), or None.

    Candidates are our robots other than ``number`` and the goalkeeper (``world.roles`` says who
    announced "GK"), at least 0.5 m from the ball and no further back than ``min_advance_m``
    behind it.
    """
    if world.ball is None:
        return None
    ball = world.ball.position
    keepers = {n for n, symbol in world.roles if symbol == "GK"}
    candidates = [r for r in world.our_robots if r.number != number and r.number not in keepers
                  and r.position.distance_to(ball) > 0.5
                  and r.position.x - ball.x > min_advance_m]
    if not candidates:
        return None
    choice = best_course(tuple(ball), [tuple(r.position) for r in candidates],
                         [tuple(r.position) for r in world.their_robots])
    return candidates[choice.index].number, choice.safety


__all__ = ["GENTLE_APPROACH_SPEED_MPS", "GoTo", "Kick", "ReflectiveKick", "around_circle",
           "ball_coming_to", "best_pass", "best_shot", "brake_before_defense_areas",
           "defense_area_zones", "distance_to_defense_area", "enters_defense_area",
           "escaping_defense_area", "face_ball", "go_to", "goalkeepers_ball", "is_lined_up",
           "kick_ball", "kick_line", "limit_turn_near_defense_areas", "off_ball_spot",
           "out_of_circle", "out_of_defense_areas", "power_for_speed", "pushing_robot",
           "reflective_kick", "robot_obstacles", "safe_kick_power", "segment_meets_circle",
           "shot_obstacles", "turn_towards"]
