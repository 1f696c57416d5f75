# Your exercise: write your code where it says YOUR CODE HERE; the rest is given.
"""The value of safety of a ball course (seed paper, section 6.3, Fig. 18, Eq. 16).

A course is a line segment from P (where the ball is kicked) to Q (where it should arrive). For
every obstacle n (an opponent robot, or a post of the opponent's goal) drop the perpendicular onto
the course; its foot is H_n::

                    O_n  obstacle
                     |
                 B_n |            B_n = |O_n H_n|, the perpendicular's length
                     |            A_n = |P H_n|, from the start to the foot
    P ---------------H_n---------------------- Q
       <---- A_n ---->

``B_n / A_n`` is the tangent of the angle at P between the course and the obstacle: small when the
obstacle is close to the line and far along it, where it has time to step in. The value of safety
is the worst obstacle's ratio::

    alpha = min_n B_n / A_n                                               (Eq. 16)

Only obstacles whose foot falls on the segment (0 <= A_n <= |PQ|) are counted: an obstacle behind
the kicker or beyond the end point cannot cut the course (the paper drops the perpendicular "in
this segment"). With no such obstacle the course is perfectly safe: ``alpha = inf``. A reflective
kick course P -> R -> Q is valued as the sum of its two segments' values (Fig. 18).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from framework.student import FieldGeometry, field_by_name
from exercises.inputs import as_point, require_point, require_points

Point = tuple[float, float]

MIN_DISTANCE_M = 1e-3
"""A_n below this (1 mm) is taken as 1 mm, so an obstacle beside P gives a large, finite ratio."""


@dataclass(frozen=True)
class CourseChoice:
    """The best of several candidate courses.

    Attributes:
        index: position of the chosen candidate in the list given.
        target: the chosen end point (x, y), m, global frame.
        safety: its value of safety (Eq. 16; the sum of both segments for a reflective course).
    """

    index: int
    target: Point
    safety: float


def perpendicular_foot(start: Point, end: Point, obstacle: Point) -> tuple[float, float]:
    """A_n and B_n of Fig. 18 for one obstacle.

    Args:
        start: P, the course's start (x, y) in m, global frame.
        end: Q, the course's end (x, y) in m.
        obstacle: O_n (x, y) in m.

    Returns:
        ``(a_n, b_n)`` in m: the signed distance from P to the foot H_n along PQ (negative when the
        foot is behind P), and the perpendicular's length (>= 0).

    Raises:
        ValueError: P and Q coincide, so the course has no direction.
    """
    dx, dy = end[0] - start[0], end[1] - start[1]
    length = math.hypot(dx, dy)
    if length < 1e-9:
        raise ValueError(f"course from {start} to {end} has zero length; give two distinct points")
    # YOUR CODE HERE
    return (0.0, 0.0)


def value_of_safety(start: Point, end: Point, obstacles: Sequence[Point]) -> float:
    """Value of safety of the straight course P -> Q (Eq. 16): ``alpha = min_n B_n / A_n``.

    Args:
        start: P (x, y) in m, global frame.
        end: Q (x, y) in m, global frame.
        obstacles: positions (x, y) in m of the opponent robots and the opponent goal posts.

    Returns:
        alpha (dimensionless, >= 0). ``inf`` when no obstacle's foot falls on the segment.

    Raises:
        ValueError: P and Q coincide.
    """
    start, end = require_point("start", start), require_point("end", end)
    obstacles = require_points("obstacles", obstacles)
    length = math.dist(start, end)
    if length < 1e-9:
        raise ValueError(f"course from {start} to {end} has zero length; give two distinct points")
    # YOUR CODE HERE
    return 0.0


def reflective_course_safety(start: Point, kick_point: Point, end: Point,
                             obstacles: Sequence[Point]) -> float:
    """Value of safety of a reflective-kick course P -> R -> Q (Fig. 18).

    Args:
        start: P, where the pass starts, (x, y) in m.
        kick_point: R, where our robot kicks the ball on (section 6.2), (x, y) in m.
        end: Q, where the ball should end, (x, y) in m.
        obstacles: opponent robots and goal posts, (x, y) in m.

    Returns:
        ``value_of_safety(P, R) + value_of_safety(R, Q)`` (Eq. 16 applied to each segment).
    """
    # YOUR CODE HERE
    return 0.0


def best_course(start: Point, targets: Sequence[Point], obstacles: Sequence[Point]) -> CourseChoice:
    """Choose the end point whose course from ``start`` has the highest value of safety (Eq. 16).

    Used to pick a pass receiver (targets = our robots) or a shot point (targets = points of the
    opponent's goal mouth, :func:`goal_mouth_targets`). Ties go to the earlier target.

    Args:
        start: where the ball is, (x, y) in m, global frame.
        targets: candidate end points (x, y) in m; at least one.
        obstacles: opponent robots and goal posts, (x, y) in m.

    Returns:
        The choice.

    Raises:
        ValueError: ``targets`` is empty.
    """
    if not targets:
        raise ValueError("best_course needs at least one target; pass your receivers or goal "
                         "points")
    # YOUR CODE HERE
    return CourseChoice(0, as_point(targets[0]), 0.0)


def best_reflective_course(start: Point, kick_points: Sequence[Point], end: Point,
                           obstacles: Sequence[Point]) -> CourseChoice:
    """Choose the teammate R for a reflective kick P -> R -> Q with the highest summed safety.

    Args:
        start: P, where the ball is, (x, y) in m, global frame.
        kick_points: candidate kick points R (teammates), (x, y) in m; at least one.
        end: Q, where the ball should end (e.g. a point of the opponent's goal), (x, y) in m.
        obstacles: opponent robots and goal posts, (x, y) in m.

    Returns:
        The choice; ``target`` is the chosen kick point, ``safety`` the value of
        :func:`reflective_course_safety`. Ties go to the earlier kick point.

    Raises:
        ValueError: ``kick_points`` is empty.
    """
    if not kick_points:
        raise ValueError("best_reflective_course needs at least one kick point (a teammate)")
    values = [reflective_course_safety(start, r, end, obstacles) for r in kick_points]
    best = max(range(len(values)), key=lambda k: (values[k], -k))
    return CourseChoice(best, as_point(kick_points[best]), values[best])


def goal_posts(field: FieldGeometry | None = None,
               positive_side: bool = True) -> tuple[Point, Point]:
    """The two posts of a goal, (x, y) in m: obstacles of Eq. 16 for a shot at that goal.

    Args:
        field: the field; the 2010 field by default.
        positive_side: True for the goal on the +x side, False for the one on the -x side.
    """
    f = field or field_by_name()
    x = f.half_length_m if positive_side else -f.half_length_m
    half = f.goal_width_m / 2.0
    return ((x, -half), (x, half))


def goal_mouth_targets(field: FieldGeometry | None = None, positive_side: bool = True,
                       count: int = 9, post_margin_m: float = 0.05) -> tuple[Point, ...]:
    """``count`` evenly spaced aiming points on a goal line, ``post_margin_m`` inside the posts.

    Args:
        field: the field; the 2010 field by default.
        positive_side: True for the goal on the +x side.
        count: number of points (>= 2).
        post_margin_m: keep the points this far (m) from each post so a shot does not hit it.

    Raises:
        ValueError: fewer than two points, or a margin wider than half the goal.
    """
    f = field or field_by_name()
    half = f.goal_width_m / 2.0 - post_margin_m
    if count < 2 or half <= 0.0:
        raise ValueError(f"goal_mouth_targets: need count >= 2 and post_margin_m < half the goal "
                         f"width ({f.goal_width_m / 2} m); got count={count}, "
                         f"post_margin_m={post_margin_m}")
    x = f.half_length_m if positive_side else -f.half_length_m
    return tuple((x, -half + 2.0 * half * k / (count - 1)) for k in range(count))
