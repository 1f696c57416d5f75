# Your exercise: write your code where it says YOUR CODE HERE; the rest is given.
"""The value of danger and the placement of defenders (seed paper, section 6.3, Eqs. 17-20,
Table 4, Fig. 19), and the goalkeeper's position.

How dangerous is each point of our goal mouth? Divide the mouth into eight equal parts: the nine
dividing points g_0 .. g_8 (i = 0 at the post with the lower y). A *shoot line* joins a shooter to
a point g_i:

* direct shot: the ball -> g_i (the ball owner shoots at once);
* indirect shot: opponent n -> g_i, for every opponent but the ball owner (n receives a pass and
  shoots).

Our goalkeeper can stop a line if, in the time before the ball reaches it, it can move onto the
line. In time t it covers a disc of radius ``r = a t^2 / 2`` around its position (x, y)::

    t_D  = |goalkeeper - ball| / v_bmax - t_delay,                r_D  = a t_D^2 / 2    (Eq. 17)
    t_In = |ball - opp_n| / v_bpass + |opp_n - goalkeeper| / v_bmax - t_delay,
                                                                  r_In = a t_In^2 / 2   (Eq. 18)

(a negative time means the goalkeeper cannot react: r = 0). We add the goalkeeper's body,
``goalkeeper_block_radius_m``, to the reach. A line that meets the disc is covered: danger 0.
Otherwise the danger grows as the shooter comes closer to g_i::

    alpha_i   = p / |ball  - g_i|                                                       (Eq. 19)
    beta_i,n  = q / |opp_n - g_i|                                                       (Eq. 20)

Placement (Fig. 19): select seven values gamma_k -- the maximum and the minimum of alpha_i and,
for every opponent n, the median over i of beta_i,n (2 + 5 with five opponents and the ball owner
not among them; 2 + 4 when one opponent owns the ball). Keep the m highest (m = number of
defenders from the role layer). The place for gamma_k is where its shoot line crosses our defense
(penalty) area's line pushed out by 90 mm. The highest value gets the defender nearest to its
place, the next the nearest of the others, and so on.

Numbers: ``paper_parameters.toml`` table ``[danger]``. Frame: global, metres; ``our_goal_positive``
says which goal is ours.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from framework.student import FieldGeometry, field_by_name
from exercises.inputs import as_point, require_point, require_points
from exercises.paper_parameters import DangerParameters, danger_parameters

Point = tuple[float, float]

DIRECT = "direct"
INDIRECT = "indirect"


@dataclass(frozen=True)
class ShootLine:
    """One shoot line with its value of danger.

    Attributes:
        kind: ``"direct"`` (ball -> g_i, Eq. 19) or ``"indirect"`` (opponent n -> g_i, Eq. 20).
        shooter: the line's far end (x, y) in m: the ball, or opponent n.
        goal_index: i, 0..8.
        goal_point: g_i (x, y) in m.
        opponent_index: n (index into the opponents given) for an indirect line, else None.
        reach_m: the goalkeeper's reach used: r_D (Eq. 17) or r_In (Eq. 18) plus its body.
        covered: True when the line meets the goalkeeper's reach (then ``value`` is 0).
        value: alpha_i or beta_i,n (dimensionless; 0 when covered).
    """

    kind: str
    shooter: Point
    goal_index: int
    goal_point: Point
    opponent_index: int | None
    reach_m: float
    covered: bool
    value: float


@dataclass(frozen=True)
class DefenderPlacement:
    """One defender's place (Fig. 19).

    Attributes:
        defender_index: index into the defenders given to :func:`place_defenders`.
        position: where it should stand, (x, y) in m, global frame.
        line: the selected shoot line (gamma_k) it blocks.
    """

    defender_index: int
    position: Point
    line: ShootLine


def goal_dividing_points(field: FieldGeometry | None = None, our_goal_positive: bool = False,
                         count: int = 9) -> tuple[Point, ...]:
    """The dividing points g_0 .. g_8 of our goal mouth: eight equal parts, both posts included.

    Args:
        field: the field; the 2010 field by default.
        our_goal_positive: True if our goal is on the +x side.
        count: number of points (the paper: 9).

    Returns:
        ``count`` points (x, y) in m on our goal line, from y = -goal_width/2 to +goal_width/2.
    """
    f = field or field_by_name()
    if count < 2:
        raise ValueError(f"goal_dividing_points needs count >= 2, got {count}")
    x = f.half_length_m if our_goal_positive else -f.half_length_m
    half = f.goal_width_m / 2.0
    return tuple((x, -half + 2.0 * half * i / (count - 1)) for i in range(count))


def direct_reach(goalkeeper: Point, ball: Point, params: DangerParameters | None = None) -> float:
    """r_D of Eq. 17: how far (m) the goalkeeper moves before a direct shot reaches it.

    Args:
        goalkeeper: our goalkeeper's position (x, y) in m.
        ball: the ball's position (x_b, y_b) in m.
        params: Table 4 values; the paper's by default.

    Returns:
        ``a t_D^2 / 2`` with ``t_D = |goalkeeper - ball| / v_bmax - t_delay``; 0 when t_D <= 0.
    """
    p = params or danger_parameters()
    # YOUR CODE HERE
    return 0.0


def indirect_reach(goalkeeper: Point, ball: Point, opponent: Point,
                   params: DangerParameters | None = None) -> float:
    """r_In of Eq. 18: how far (m) the goalkeeper moves before a pass to opponent n and its shot.

    Args:
        goalkeeper: our goalkeeper's position (x, y) in m.
        ball: the ball's position (x_b, y_b) in m.
        opponent: opponent n's position (x_n, y_n) in m.
        params: Table 4 values; the paper's by default.

    Returns:
        ``a t_In^2 / 2`` with ``t_In = |ball - opp_n| / v_bpass + |opp_n - goalkeeper| / v_bmax
        - t_delay``; 0 when t_In <= 0.
    """
    p = params or danger_parameters()
    # YOUR CODE HERE
    return 0.0


def segment_meets_disc(start: Point, end: Point, centre: Point, radius_m: float) -> bool:
    """True if the segment start-end comes within ``radius_m`` of ``centre`` (points in m)."""
    dx, dy = end[0] - start[0], end[1] - start[1]
    length_sq = dx * dx + dy * dy
    if length_sq == 0.0:
        return math.dist(start, centre) <= radius_m
    t = ((centre[0] - start[0]) * dx + (centre[1] - start[1]) * dy) / length_sq
    t = min(max(t, 0.0), 1.0)
    return math.dist((start[0] + t * dx, start[1] + t * dy), centre) <= radius_m


def direct_lines(ball: Point, goalkeeper: Point | None, field: FieldGeometry | None = None,
                 our_goal_positive: bool = False,
                 params: DangerParameters | None = None) -> tuple[ShootLine, ...]:
    """The nine direct shoot lines ball -> g_i with alpha_i (Eqs. 17 and 19).

    Args:
        ball: the ball (x_b, y_b) in m.
        goalkeeper: our goalkeeper (x, y) in m, or None if we have none (nothing is covered).
        field: the field; the 2010 field by default.
        our_goal_positive: True if our goal is on the +x side.
        params: Table 4 values and p; the paper's by default.

    Returns:
        One line per dividing point, in order of i.
    """
    p = params or danger_parameters()
    points = goal_dividing_points(field, our_goal_positive, p.goal_points)
    reach = 0.0 if goalkeeper is None else direct_reach(goalkeeper, ball, p) + \
        p.goalkeeper_block_radius_m
    lines = []
    for i, goal_point in enumerate(points):
        # YOUR CODE HERE
        covered = False
        value = 0.0
        lines.append(ShootLine(DIRECT, as_point(ball), i, goal_point, None, reach, covered, value))
    return tuple(lines)


def indirect_lines(ball: Point, goalkeeper: Point | None, opponents: Sequence[Point],
                   owner_index: int | None, field: FieldGeometry | None = None,
                   our_goal_positive: bool = False,
                   params: DangerParameters | None = None) -> dict[int, tuple[ShootLine, ...]]:
    """The indirect shoot lines opponent n -> g_i with beta_i,n (Eqs. 18 and 20).

    Args:
        ball: the ball (x_b, y_b) in m.
        goalkeeper: our goalkeeper (x, y) in m, or None.
        opponents: the opponents' positions (x_n, y_n) in m.
        owner_index: index into ``opponents`` of the ball owner (left out), or None if no opponent
            owns the ball.
        field: the field; the 2010 field by default.
        our_goal_positive: True if our goal is on the +x side.
        params: Table 4 values and q; the paper's by default.

    Returns:
        For every opponent n except the owner, its nine lines in order of i.
    """
    p = params or danger_parameters()
    points = goal_dividing_points(field, our_goal_positive, p.goal_points)
    result: dict[int, tuple[ShootLine, ...]] = {}
    for n, opponent in enumerate(opponents):
        if n == owner_index:
            continue
        reach = 0.0 if goalkeeper is None else indirect_reach(goalkeeper, ball, opponent, p) + \
            p.goalkeeper_block_radius_m
        lines = []
        for i, goal_point in enumerate(points):
            # YOUR CODE HERE
            covered = False
            value = 0.0
            lines.append(ShootLine(INDIRECT, as_point(opponent), i, goal_point, n, reach, covered,
                                   value))
        result[n] = tuple(lines)
    return result


def select_values(direct: Sequence[ShootLine],
                  indirect: Mapping[int, Sequence[ShootLine]]) -> tuple[ShootLine, ...]:
    """The selected values gamma_k of the paper: max and min of alpha_i, median beta_i,n per n.

    The minimum of alpha is taken over the lines the goalkeeper does not cover (a covered line,
    value 0, needs no defender; our reading of the paper), or over all nine if all are covered.
    The median of beta_i,n is over all nine values, covered ones (0) included. Ties go to the
    lower i; the median of nine values is the fifth smallest. When the maximum and the minimum of
    alpha are the same line, it is listed once.

    Args:
        direct: the direct lines (:func:`direct_lines`).
        indirect: the indirect lines per opponent (:func:`indirect_lines`).

    Returns:
        The selected lines, in the order max alpha, min alpha, then the medians by n.
    """
    # YOUR CODE HERE
    return tuple(direct[:1])


def _ray_exit_disc(origin: Point, direction: Point, centre: Point, radius: float) -> float | None:
    ox, oy = origin[0] - centre[0], origin[1] - centre[1]
    b = ox * direction[0] + oy * direction[1]
    c = ox * ox + oy * oy - radius * radius
    disc = b * b - c
    if disc < 0.0:
        return None
    far = -b + math.sqrt(disc)
    return far if far >= 0.0 else None


def _ray_exit_box(origin: Point, direction: Point, low: Point, high: Point) -> float | None:
    enter, leave = 0.0, math.inf
    for axis in range(2):
        if abs(direction[axis]) < 1e-12:
            if not low[axis] <= origin[axis] <= high[axis]:
                return None
            continue
        t1 = (low[axis] - origin[axis]) / direction[axis]
        t2 = (high[axis] - origin[axis]) / direction[axis]
        enter, leave = max(enter, min(t1, t2)), min(leave, max(t1, t2))
    return leave if enter <= leave else None


def defense_line_point(line: ShootLine, field: FieldGeometry | None = None,
                       our_goal_positive: bool = False,
                       params: DangerParameters | None = None) -> Point:
    """Where a shoot line crosses our defense area's line pushed out by 90 mm (Fig. 19).

    The 2010 defense area is two quarter circles (radius R) around the ends of a straight segment
    on the goal line; pushed out by d = 90 mm it becomes the same shape with radius R + d. The
    modern rectangle grows by d on its three open sides. The point is found by walking from
    g_i towards the shooter until the grown area is left.

    Args:
        line: the shoot line.
        field: the field; the 2010 field by default.
        our_goal_positive: True if our goal is on the +x side.
        params: the offset (``defense_line_offset_m``); the paper's 90 mm by default.

    Returns:
        The point (x, y) in m, global frame. If the shooter stands on or behind our goal line,
        the point straight in front of g_i on the grown line.
    """
    f = field or field_by_name()
    p = params or danger_parameters()
    inward = -1.0 if our_goal_positive else 1.0  # +depth points into the field
    goal_x = f.half_length_m if our_goal_positive else -f.half_length_m
    # local frame: (depth in front of the goal line, y)
    origin = (0.0, line.goal_point[1])
    shooter = ((line.shooter[0] - goal_x) * inward, line.shooter[1])
    dx, dy = shooter[0] - origin[0], shooter[1] - origin[1]
    length = math.hypot(dx, dy)
    if shooter[0] <= 1e-9 or length < 1e-9:
        direction = (1.0, 0.0)
    else:
        direction = (dx / length, dy / length)
    offset = p.defense_line_offset_m
    if f.rectangular_defense:
        half = f.defense_area_width_m / 2.0 + offset
        exits = [_ray_exit_box(origin, direction, (0.0, -half),
                               (f.defense_area_depth_m + offset, half))]
    else:
        radius = f.defense_radius_m + offset
        half = f.defense_stretch_m / 2.0
        exits = [_ray_exit_box(origin, direction, (0.0, -half), (radius, half)),
                 _ray_exit_disc(origin, direction, (0.0, -half), radius),
                 _ray_exit_disc(origin, direction, (0.0, half), radius)]
    distance = max(e for e in exits if e is not None)
    depth, y = origin[0] + distance * direction[0], origin[1] + distance * direction[1]
    return (goal_x + inward * depth, y)


def place_defenders(ball: Point, goalkeeper: Point | None, opponents: Sequence[Point],
                    defenders: Sequence[Point], owner_index: int | None = None,
                    field: FieldGeometry | None = None, our_goal_positive: bool = False,
                    params: DangerParameters | None = None) -> tuple[DefenderPlacement, ...]:
    """Place m defenders by the value of danger (section 6.3, Fig. 19).

    m is ``len(defenders)`` (the number of defenders the role layer chose), at most the number of
    selected values.

    Args:
        ball: the ball (x, y) in m, global frame.
        goalkeeper: our goalkeeper (x, y) in m, or None.
        opponents: the opponents (x, y) in m.
        defenders: the current positions (x, y) in m of our m defenders (goalkeeper excluded).
        owner_index: index into ``opponents`` of the ball owner, or None.
        field: the field; the 2010 field by default.
        our_goal_positive: True if our goal is on the +x side.
        params: Table 4 values, p and q; the paper's by default.

    Returns:
        One placement per defender that got a place, highest danger first.
    """
    p = params or danger_parameters()
    ball = require_point("ball", ball)
    goalkeeper = None if goalkeeper is None else require_point("goalkeeper", goalkeeper)
    opponents = require_points("opponents", opponents)
    defenders = require_points("defenders", defenders)
    if owner_index is not None and not 0 <= owner_index < len(opponents):
        raise ValueError(f"owner_index {owner_index} is not an index into the {len(opponents)} "
                         f"opponents; use None when no opponent owns the ball")
    direct = direct_lines(ball, goalkeeper, field, our_goal_positive, p)
    indirect = indirect_lines(ball, goalkeeper, opponents, owner_index, field,
                              our_goal_positive, p)
    selected = select_values(direct, indirect)
    # YOUR CODE HERE
    return ()


def owner_of_ball(ball: Point, opponents: Sequence[Point],
                  max_distance_m: float = 0.15) -> int | None:
    """Index of the opponent owning the ball: the nearest within ``max_distance_m`` (m), or None."""
    if not opponents:
        return None
    nearest = min(range(len(opponents)), key=lambda n: math.dist(opponents[n], ball))
    return nearest if math.dist(opponents[nearest], ball) <= max_distance_m else None


def goalkeeper_position(ball: Point, field: FieldGeometry | None = None,
                        our_goal_positive: bool = False,
                        params: DangerParameters | None = None) -> tuple[Point, float]:
    """Where our goalkeeper stands: on the bisector of the angle the goal mouth makes at the ball.

    The paper improved its goalkeeper but does not say how; this is our rule. The bisector from
    the ball meets the goal line at the point D dividing the mouth in the ratio of the ball's
    distances to the posts (angle-bisector theorem), so the open goal on both sides of the
    goalkeeper looks equally wide from the ball. The goalkeeper stands where the ball-D line
    crosses the line ``goalkeeper_line_depth_m`` in front of the goal, kept between the posts.

    Args:
        ball: the ball (x, y) in m, global frame.
        field: the field; the 2010 field by default.
        our_goal_positive: True if our goal is on the +x side.
        params: ``goalkeeper_line_depth_m``; the default table by default.

    Returns:
        ``((x, y), heading_rad)``: the position in m and the heading facing the ball, global frame.
    """
    f = field or field_by_name()
    p = params or danger_parameters()
    inward = -1.0 if our_goal_positive else 1.0
    goal_x = f.half_length_m if our_goal_positive else -f.half_length_m
    half = f.goal_width_m / 2.0
    depth = p.goalkeeper_line_depth_m
    # YOUR CODE HERE
    position = (goal_x + inward * depth, 0.0)
    heading = math.atan2(ball[1] - position[1], ball[0] - position[0])
    return position, heading
