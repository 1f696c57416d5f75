# Your exercise: write your code where it says YOUR CODE HERE; the rest is given.
"""Move to a point while avoiding obstacles: the path planner of the seed paper (section 6.1,
"Path planning and collision avoidance", Fig. 16), and turning to a point.

The method, step by step (the letters are Fig. 16's panels):

(a) Grow every obstacle (another robot, a circle of radius 87.5 mm) by our own radius and a safety
    margin: now our robot is a point and a path is a polyline that must stay outside the grown
    circles (:func:`inflate_obstacles`). Each obstacle is also represented by its AABB (axis
    aligned bounding box); obstacles whose boxes overlap are followed as one box
    (:func:`obstacle_groups`), so a box's corners and edges are always free.
(b) Step A (:func:`first_obstacle`): can we go straight to the target? If not, find the first
    obstacle the straight line meets.
(c) Step B (:func:`go_around`): follow that obstacle's AABB, corner by corner, until the target is
    no longer behind it -- once each way round (counter-clockwise and clockwise).
(d) Steps A and B are called alternately from each corner until the target is reached; every way
    of choosing "left or right" at each obstacle gives one path (:func:`find_paths`).
(e) The visibility test (:func:`segment_is_clear`, :func:`visibility_shortcut`): a waypoint that
    the previous kept waypoint can already see past is dropped.
(f) Of all the paths found, the shortest is chosen (:func:`plan_path`).

Everything is in the global frame, in metres. The search is bounded (``max_depth`` detours per
path, ``max_expansions`` step-A calls per plan; ``paper_parameters.toml`` ``[planning]``). When no
path is found :func:`plan_path` falls back to driving straight towards the target up to just
before the first obstacle, with ``status == "no_path"``: the robot gets closer without touching
anything and plans again next frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from framework.student import FieldGeometry
from exercises.inputs import require_point, require_points
from exercises.paper_parameters import PlanningParameters, planning_parameters

Point = tuple[float, float]

DIRECT = "direct"            # the straight line was free
DETOUR = "detour"            # a path around obstacles was found
TARGET_MOVED = "target_moved"  # the target was inside an obstacle or off the field, and was moved
NO_PATH = "no_path"          # nothing found within the search bounds: fallback, see plan_path

_EPS = 1e-9


@dataclass(frozen=True)
class Obstacle:
    """A grown obstacle: a circle our robot's centre (a point) must stay out of.

    Attributes:
        centre: (x, y) in m, global frame.
        radius_m: the grown radius in m (obstacle radius + our radius + margin).
    """

    centre: Point
    radius_m: float


@dataclass(frozen=True)
class Box:
    """An axis-aligned bounding box (AABB) of one or more obstacles, in m, global frame.

    Attributes:
        low: the corner with the smallest x and y.
        high: the corner with the largest x and y.
        members: indices of the obstacles it holds.
    """

    low: Point
    high: Point
    members: tuple[int, ...]

    def corners(self) -> tuple[Point, Point, Point, Point]:
        """The four corners counter-clockwise, starting at ``low``."""
        (x0, y0), (x1, y1) = self.low, self.high
        return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


@dataclass(frozen=True)
class PlannedPath:
    """The result of :func:`plan_path`.

    Attributes:
        waypoints: the polyline from the start (first) to the target (last), (x, y) in m.
        length_m: its length in m.
        status: ``"direct"``, ``"detour"``, ``"target_moved"`` or ``"no_path"`` (see the module
            docstring).
        candidates: how many paths the search found (after the visibility test).
    """

    waypoints: tuple[Point, ...]
    length_m: float
    status: str
    candidates: int

    @property
    def next_waypoint(self) -> Point:
        """Where to drive now: the first waypoint after the start (the start if there is none)."""
        return self.waypoints[1] if len(self.waypoints) > 1 else self.waypoints[0]


def path_length(points: Sequence[Point]) -> float:
    """Length in m of the polyline through ``points``."""
    return sum(math.dist(a, b) for a, b in zip(points, points[1:]))


def inflate_obstacles(centres: Sequence[Point], params: PlanningParameters | None = None,
                      radii_m: Sequence[float] | None = None) -> tuple[Obstacle, ...]:
    """Grow obstacles so that our robot is a point (Fig. 16a).

    Args:
        centres: the obstacles' centres (x, y) in m, global frame (other robots, maybe the ball).
        params: our radius, the margin and the default obstacle radius.
        radii_m: each obstacle's own radius in m; ``params.obstacle_radius_m`` (a robot) for all
            when not given.

    Returns:
        One grown obstacle per centre: radius = own radius + our radius + margin.

    Raises:
        ValueError: ``radii_m`` has a different length from ``centres``, or a radius is negative.
    """
    p = params or planning_parameters()
    centres = require_points("obstacle centres", centres)
    if radii_m is None:
        radii_m = [p.obstacle_radius_m] * len(centres)
    if len(radii_m) != len(centres):
        raise ValueError(f"inflate_obstacles: {len(centres)} centres but {len(radii_m)} radii")
    if any(r < 0 for r in radii_m):
        raise ValueError(f"inflate_obstacles: radii must be >= 0 m, got {list(radii_m)}")
    grow = p.own_radius_m + p.safety_margin_m
    return tuple(Obstacle(c, r + grow) for c, r in zip(centres, radii_m))


def segment_entry(start: Point, end: Point, obstacle: Obstacle) -> float | None:
    """Where the segment start-end first enters the obstacle's circle (the visibility test).

    Args:
        start: (x, y) in m.
        end: (x, y) in m.
        obstacle: the grown obstacle.

    Returns:
        The fraction t in [0, 1] along the segment at which it enters the circle's interior (0 if
        ``start`` is inside), or None if the segment stays outside (touching counts as outside).
    """
    # YOUR CODE HERE
    return None


def segment_is_clear(start: Point, end: Point, obstacles: Sequence[Obstacle],
                     escaping: Sequence[Obstacle] = ()) -> bool:
    """The visibility test: True if the segment start-end enters no grown obstacle (Fig. 16e).

    Args:
        start: (x, y) in m.
        end: (x, y) in m.
        obstacles: the grown obstacles.
        escaping: obstacles that contain ``start`` (our robot is already too close): for them the
            segment only has to lead away from the centre, so the robot can get out.

    Returns:
        True if the segment is free.
    """
    for obstacle in obstacles:
        if obstacle in escaping:
            away = ((end[0] - start[0]) * (start[0] - obstacle.centre[0])
                    + (end[1] - start[1]) * (start[1] - obstacle.centre[1]))
            if away < 0.0:
                return False
        elif segment_entry(start, end, obstacle) is not None:
            return False
    return True


def first_obstacle(start: Point, end: Point, obstacles: Sequence[Obstacle],
                   escaping: Sequence[Obstacle] = ()) -> int | None:
    """Step A (Fig. 16b): the first obstacle met on the straight line from ``start`` to ``end``.

    Args:
        start: (x, y) in m.
        end: (x, y) in m.
        obstacles: the grown obstacles.
        escaping: obstacles containing ``start`` that are left by moving away (see
            :func:`segment_is_clear`).

    The paper's step A also names "the point facing the obstacle" where the line meets it
    (``start + t (end - start)`` with t from :func:`segment_entry`). Our step B starts from
    ``start`` itself, so that point is not a waypoint: the visibility test would drop it anyway.

    Returns:
        The index of the obstacle entered first, or None if the line is free.
    """
    # YOUR CODE HERE
    return None


def obstacle_groups(obstacles: Sequence[Obstacle], clearance_m: float) -> tuple[Box, ...]:
    """The AABBs that step B follows: each obstacle's box grown by ``clearance_m``, merged.

    Boxes that overlap are merged into their common AABB, repeatedly, until no two boxes
    overlap. Then every corner and every edge of a box lies outside every grown obstacle.

    Args:
        obstacles: the grown obstacles.
        clearance_m: how far a box sticks out beyond its circles (m), so a path along an edge
            does not graze a circle.

    Returns:
        Disjoint boxes covering all obstacles.
    """
    boxes = [Box((o.centre[0] - o.radius_m - clearance_m, o.centre[1] - o.radius_m - clearance_m),
                 (o.centre[0] + o.radius_m + clearance_m, o.centre[1] + o.radius_m + clearance_m),
                 (k,)) for k, o in enumerate(obstacles)]
    merged = True
    while merged:
        merged = False
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                a, b = boxes[i], boxes[j]
                if (a.low[0] <= b.high[0] and b.low[0] <= a.high[0]
                        and a.low[1] <= b.high[1] and b.low[1] <= a.high[1]):
                    boxes[i] = Box((min(a.low[0], b.low[0]), min(a.low[1], b.low[1])),
                                   (max(a.high[0], b.high[0]), max(a.high[1], b.high[1])),
                                   a.members + b.members)
                    del boxes[j]
                    merged = True
                    break
            if merged:
                break
    return tuple(boxes)


def go_around(box: Box, start: Point, target: Point, obstacles: Sequence[Obstacle],
              turn: int) -> tuple[Point, ...] | None:
    """Step B (Fig. 16c): follow the box's edges from ``start`` until ``target`` is in view.

    The walk starts at the corner ending the box edge that faces ``start`` (the edge whose
    outward side ``start`` is on, nearest to the line to the target) and goes corner by corner
    counter-clockwise (``turn=+1``) or clockwise (``turn=-1``). It stops at the first corner from
    which the line to ``target`` enters none of the box's own obstacles.

    Args:
        box: the AABB to follow.
        start: where we are (x, y) in m, outside the box or on its boundary.
        target: where we want to go (x, y) in m.
        obstacles: all grown obstacles (the box's ``members`` index into them).
        turn: +1 for counter-clockwise, -1 for clockwise.

    Returns:
        The corners to visit, in order, or None if going all the way round never frees the view.
    """
    corners = box.corners()
    members = [obstacles[k] for k in box.members]
    # YOUR CODE HERE
    return None


class _Search:
    """The bounded depth-first search behind :func:`find_paths` (steps A and B alternately)."""

    def __init__(self, obstacles: Sequence[Obstacle], boxes: Sequence[Box],
                 escaping: Sequence[Obstacle], start: Point, area: tuple[Point, Point] | None,
                 params: PlanningParameters, beam: int = 4) -> None:
        self.obstacles = obstacles
        self.boxes = boxes
        self.escaping = escaping
        self.start = start
        self.area = area
        self.params = params
        self.beam = beam
        self.expansions = 0
        self.box_of = {k: box for box in boxes for k in box.members}

    def clear(self, a: Point, b: Point) -> bool:
        return segment_is_clear(a, b, self.obstacles, self.escaping if a == self.start else ())

    def inside_area(self, point: Point) -> bool:
        if self.area is None:
            return True
        (x0, y0), (x1, y1) = self.area
        return x0 <= point[0] <= x1 and y0 <= point[1] <= y1

    def shortest(self, routes: list[list[Point]], origin: Point) -> list[list[Point]]:
        routes.sort(key=lambda route: path_length([origin, *route]))
        return routes[:self.beam]

    def reach(self, origin: Point, target: Point, depth: int) -> list[list[Point]]:
        """Routes (waypoints after ``origin``, ending at ``target``) by alternating A and B."""
        if self.expansions >= self.params.max_expansions:
            return []
        self.expansions += 1
        blocker = first_obstacle(origin, target, self.obstacles,
                                 self.escaping if origin == self.start else ())
        if blocker is None:
            return [[target]]
        if depth == 0:
            return []
        box = self.box_of[blocker]
        routes: list[list[Point]] = []
        for turn in (+1, -1):
            corners = go_around(box, origin, target, self.obstacles, turn)
            if corners is None or not all(self.inside_area(c) for c in corners):
                continue
            partial: list[list[Point]] = [[]]
            for corner in corners:
                grown = []
                for route in partial:
                    here = route[-1] if route else origin
                    for leg in self.reach(here, corner, depth - 1):
                        grown.append(route + leg)
                partial = self.shortest(grown, origin)
            for route in partial:
                for rest in self.reach(route[-1], target, depth - 1):
                    routes.append(route + rest)
        return self.shortest(routes, origin)


def visibility_shortcut(path: Sequence[Point], obstacles: Sequence[Obstacle],
                        escaping: Sequence[Obstacle] = ()) -> tuple[Point, ...]:
    """The visibility test applied to a path (Fig. 16e): drop every waypoint that can be skipped.

    From each kept waypoint, jump to the farthest later waypoint that is in plain view
    (:func:`segment_is_clear`); the start and the end are always kept.

    Args:
        path: waypoints (x, y) in m, start first.
        obstacles: the grown obstacles.
        escaping: obstacles containing the start (see :func:`segment_is_clear`).

    Returns:
        The shortened path; never longer than ``path``.
    """
    # YOUR CODE HERE
    return tuple(path)


def _allowed_area(field: FieldGeometry | None,
                  params: PlanningParameters) -> tuple[Point, Point] | None:
    if field is None:
        return None
    half_x = field.half_length_m + field.boundary_width_m - params.own_radius_m
    half_y = field.half_width_m + field.boundary_width_m - params.own_radius_m
    return ((-half_x, -half_y), (half_x, half_y))


def _free_target(target: Point, obstacles: Sequence[Obstacle], area: tuple[Point, Point] | None,
                 clearance_m: float) -> Point | None:
    """Move a target that lies off the area or inside an obstacle to the nearest free point."""
    point = target
    for _ in range(8):
        moved = False
        if area is not None:
            clamped = (min(max(point[0], area[0][0]), area[1][0]),
                       min(max(point[1], area[0][1]), area[1][1]))
            moved = clamped != point
            point = clamped
        for obstacle in obstacles:
            dx, dy = point[0] - obstacle.centre[0], point[1] - obstacle.centre[1]
            distance = math.hypot(dx, dy)
            if distance < obstacle.radius_m:
                if distance < _EPS:
                    dx, dy, distance = 1.0, 0.0, 1.0  # on the centre: leave along +x
                scale = (obstacle.radius_m + clearance_m) / distance
                point = (obstacle.centre[0] + dx * scale, obstacle.centre[1] + dy * scale)
                moved = True
        if not moved:
            return point
    return None


def find_paths(start: Point, target: Point, obstacles: Sequence[Obstacle],
               field: FieldGeometry | None = None,
               params: PlanningParameters | None = None) -> tuple[tuple[Point, ...], ...]:
    """All the paths the planner finds from ``start`` to ``target`` (Fig. 16d, e, g, h).

    Every path has been through the visibility test; duplicates are removed. ``target`` is used
    as given (see :func:`plan_path` for moving a target that is inside an obstacle).

    Args:
        start: our robot's position (x, y) in m, global frame.
        target: where to go (x, y) in m, global frame.
        obstacles: grown obstacles (:func:`inflate_obstacles`).
        field: if given, every waypoint stays inside the field plus its boundary strip, less our
            radius; None for no limit.
        params: the search bounds; the defaults of ``paper_parameters.toml``.

    Returns:
        The paths, each a tuple of waypoints from ``start`` to ``target``; empty if none found.
    """
    p = params or planning_parameters()
    start = require_point("start", start)
    target = require_point("target", target)
    escaping = tuple(o for o in obstacles if math.dist(start, o.centre) < o.radius_m)
    boxes = obstacle_groups(obstacles, p.corner_clearance_m)
    search = _Search(obstacles, boxes, escaping, start, _allowed_area(field, p), p)
    found: list[tuple[Point, ...]] = []
    # Iterative deepening: paths with few detours first, so the step-A budget is not spent deep
    # down one side before the other side is tried. Once a path is found, one more level is
    # searched for alternatives (a path with one detour more can be shorter), then we stop.
    last_depth = p.max_depth
    for depth in range(p.max_depth + 1):
        if depth > last_depth:
            break
        for route in search.reach(start, target, depth):
            path = visibility_shortcut([start, *route], obstacles, escaping)
            if path not in found:
                found.append(path)
        if found and last_depth == p.max_depth:
            last_depth = depth if depth == 0 else depth + 1
    return tuple(found)


def plan_path(start: Point, target: Point, obstacles: Sequence[Obstacle],
              field: FieldGeometry | None = None,
              params: PlanningParameters | None = None) -> PlannedPath:
    """Plan a path to ``target`` around the grown obstacles: the shortest one found (Fig. 16f).

    If ``target`` lies inside a grown obstacle, or outside the field (plus boundary, less our
    radius), it is first moved to the nearest free point (status ``"target_moved"``). If our robot
    is already inside a grown obstacle it may leave it by moving away from its centre.

    Fallback: if no path is found within the bounds (boxed in, or the moved target is still not
    free), the path is the straight line towards the target, cut just before the first obstacle
    it meets (status ``"no_path"``); possibly just ``(start,)``.

    Args:
        start: our robot's position (x, y) in m, global frame.
        target: where to go (x, y) in m, global frame.
        obstacles: grown obstacles (:func:`inflate_obstacles`).
        field: keep inside this field plus its boundary strip; None for no limit.
        params: the search bounds; the defaults of ``paper_parameters.toml``.

    Returns:
        The planned path.
    """
    p = params or planning_parameters()
    start = require_point("start", start)
    target = require_point("target", target)
    area = _allowed_area(field, p)
    free = _free_target(target, obstacles, area, p.corner_clearance_m)
    if free is not None:
        paths = find_paths(start, free, obstacles, field, p)
        if paths:
            best = min(paths, key=path_length)
            if free != target:
                status = TARGET_MOVED
            else:
                status = DIRECT if len(best) == 2 else DETOUR
            return PlannedPath(best, path_length(best), status, len(paths))
    goal = free if free is not None else target
    escaping = tuple(o for o in obstacles if math.dist(start, o.centre) < o.radius_m)
    t_stop = 1.0
    for obstacle in obstacles:
        if obstacle in escaping:
            if not segment_is_clear(start, goal, [obstacle], escaping):
                t_stop = 0.0
            continue
        t = segment_entry(start, goal, obstacle)
        if t is not None:
            t_stop = min(t_stop, t)
    length = math.dist(start, goal)
    if length < _EPS:
        return PlannedPath((start,), 0.0, NO_PATH, 0)
    t_stop = max(0.0, t_stop - p.corner_clearance_m / length)
    if t_stop <= 0.0:
        return PlannedPath((start,), 0.0, NO_PATH, 0)
    stop = (start[0] + t_stop * (goal[0] - start[0]), start[1] + t_stop * (goal[1] - start[1]))
    return PlannedPath((start, stop), math.dist(start, stop), NO_PATH, 0)


@dataclass(frozen=True)
class MotionCommand:
    """A velocity to follow a path and a turn rate; global frame.

    Attributes:
        velocity_mps: (vx, vy) in m/s.
        angular_velocity_radps: counter-clockwise turn rate in rad/s.
    """

    velocity_mps: tuple[float, float]
    angular_velocity_radps: float


def heading_to(position: Point, point: Point) -> float:
    """Heading (rad, global frame) that faces ``point`` from ``position``: "turn to the ball"."""
    return math.atan2(point[1] - position[1], point[0] - position[0])


def turn_rate(heading_rad: float, wanted_rad: float, gain_per_s: float = 4.0,
              max_radps: float = 6.0) -> float:
    """Proportional turn rate (rad/s) from ``heading_rad`` towards ``wanted_rad``, the short way.

    Args:
        heading_rad: the robot's heading now, rad, global frame.
        wanted_rad: the heading to reach, rad, global frame.
        gain_per_s: rad/s of turn rate per rad of error.
        max_radps: the largest turn rate returned, rad/s.
    """
    error = (wanted_rad - heading_rad + math.pi) % (2.0 * math.pi) - math.pi
    return max(-max_radps, min(max_radps, gain_per_s * error))


def follow_path(path: PlannedPath, heading_rad: float, face: Point, max_speed_mps: float = 2.0,
                max_deceleration_mps2: float = 2.5) -> MotionCommand:
    """Velocity towards the path's next waypoint, slowing down so the robot can stop at the end.

    The speed is ``min(max_speed, sqrt(2 d_max L))`` with L the remaining path length: the
    largest speed from which a constant deceleration d_max stops the robot at the target.

    Args:
        path: the planned path; its first waypoint is the robot's position.
        heading_rad: the robot's heading now, rad, global frame.
        face: the point to turn towards while driving (e.g. the ball), (x, y) in m.
        max_speed_mps: the speed limit in m/s.
        max_deceleration_mps2: braking used for the approach, m/s^2.

    Returns:
        The command, in the global frame.
    """
    here = path.waypoints[0]
    towards = path.next_waypoint
    distance = math.dist(here, towards)
    turn = turn_rate(heading_rad, heading_to(here, face))
    if distance < 1e-6:
        return MotionCommand((0.0, 0.0), turn)
    speed = min(max_speed_mps, math.sqrt(2.0 * max_deceleration_mps2 * path.length_m))
    return MotionCommand(((towards[0] - here[0]) / distance * speed,
                          (towards[1] - here[1]) / distance * speed), turn)
