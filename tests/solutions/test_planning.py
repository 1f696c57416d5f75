"""Path planner of Fig. 16 against geometry computed independently of solutions.planning."""

import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from framework.world.field import field_by_name
from solutions.paper_parameters import planning_parameters
from solutions.planning import (
    DETOUR,
    DIRECT,
    NO_PATH,
    TARGET_MOVED,
    find_paths,
    first_obstacle,
    follow_path,
    heading_to,
    inflate_obstacles,
    obstacle_groups,
    plan_path,
    turn_rate,
    visibility_shortcut,
)

R = 0.0875 + 0.0875 + 0.02   # grown radius: robot + our robot + margin = 0.195 m
BOX = 0.2                    # half size of the AABB step B follows: 0.195 + 0.005 clearance


def distance_point_segment(p, a, b):
    """Exact distance from p to segment ab (independent of the code under test)."""
    ax, ay = b[0] - a[0], b[1] - a[1]
    length_sq = ax * ax + ay * ay
    if length_sq == 0:
        return math.dist(p, a)
    t = max(0.0, min(1.0, ((p[0] - a[0]) * ax + (p[1] - a[1]) * ay) / length_sq))
    return math.dist(p, (a[0] + t * ax, a[1] + t * ay))


def sampled_min_distance(p, a, b, step=0.002):
    """The same by sampling the segment every 2 mm (a second, cruder method)."""
    n = max(1, int(math.dist(a, b) / step))
    return min(math.dist(p, (a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n))
               for k in range(n + 1))


def assert_clear(waypoints, centres, radius=R):
    for a, b in zip(waypoints, waypoints[1:]):
        for c in centres:
            assert distance_point_segment(c, a, b) >= radius - 1e-9, (a, b, c)
            assert sampled_min_distance(c, a, b) >= radius - 1e-9, (a, b, c)


def length(points):
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(points, points[1:]))


def test_inflation_makes_our_robot_a_point():
    (obstacle,) = inflate_obstacles([(1.0, 2.0)])
    assert obstacle.radius_m == pytest.approx(R)
    assert planning_parameters().inflated_radius_m == pytest.approx(R)
    ball = inflate_obstacles([(0.0, 0.0)], radii_m=[0.0215])[0]
    assert ball.radius_m == pytest.approx(0.0215 + 0.0875 + 0.02)
    with pytest.raises(ValueError, match="radii"):
        inflate_obstacles([(0.0, 0.0)], radii_m=[0.1, 0.2])


def test_free_straight_line_is_the_path():
    obstacles = inflate_obstacles([(0.0, 1.0), (0.5, -0.8)])
    path = plan_path((-1.0, 0.0), (1.0, 0.0), obstacles)
    assert path.status == DIRECT
    assert path.waypoints == ((-1.0, 0.0), (1.0, 0.0))
    assert path.length_m == pytest.approx(2.0)


def test_blocked_straight_line_gives_the_aabb_detour():
    # One robot at the origin, start (-1, 0), target (1, 0). Step A meets it; step B follows its
    # AABB (half size 0.195 + 0.005 = 0.2) by the corners (-0.2, -0.2), (0.2, -0.2) or, the other
    # way, (-0.2, 0.2), (0.2, 0.2). The visibility test keeps both corners (the start cannot see
    # the second corner past the circle). Length: 2 * sqrt(0.8^2 + 0.2^2) + 0.4 = 2.049242 m.
    obstacles = inflate_obstacles([(0.0, 0.0)])
    paths = find_paths((-1.0, 0.0), (1.0, 0.0), obstacles)
    expected = {((-1.0, 0.0), (-BOX, -BOX), (BOX, -BOX), (1.0, 0.0)),
                ((-1.0, 0.0), (-BOX, BOX), (BOX, BOX), (1.0, 0.0))}
    assert {tuple((round(x, 9), round(y, 9)) for x, y in p) for p in paths} == expected
    best = plan_path((-1.0, 0.0), (1.0, 0.0), obstacles)
    assert best.status == DETOUR
    assert best.length_m == pytest.approx(2 * math.sqrt(0.8 ** 2 + 0.2 ** 2) + 0.4)
    assert best.length_m == pytest.approx(2.049242, abs=1e-6)
    assert_clear(best.waypoints, [(0.0, 0.0)])


def test_the_shorter_side_wins():
    # Robot at (0, 0.1) blocks the line y = 0: going below is shorter than going above.
    # below: corners (-0.2, -0.1), (0.2, -0.1): 2 * sqrt(0.8^2 + 0.1^2) + 0.4 = 2.012461
    # above: corners (-0.2, 0.3), (0.2, 0.3): 2 * sqrt(0.8^2 + 0.3^2) + 0.4 = 2.108776
    path = plan_path((-1.0, 0.0), (1.0, 0.0), inflate_obstacles([(0.0, 0.1)]))
    assert path.length_m == pytest.approx(2 * math.sqrt(0.64 + 0.01) + 0.4)
    assert all(y <= 0.0 for _, y in path.waypoints)


def test_result_is_the_shortest_of_all_found_paths():
    centres = [(0.0, 0.0), (0.3, 0.3), (0.5, -0.4), (1.0, 0.1), (-0.5, 0.5)]
    obstacles = inflate_obstacles(centres)
    paths = find_paths((-1.0, 0.0), (2.0, 0.0), obstacles)
    assert len(paths) >= 2
    best = plan_path((-1.0, 0.0), (2.0, 0.0), obstacles)
    assert best.length_m == pytest.approx(min(length(p) for p in paths))
    assert best.waypoints in paths
    for p in paths:
        assert p[0] == (-1.0, 0.0) and p[-1] == (2.0, 0.0)
        assert_clear(p, centres)


def test_a_wall_of_robots_is_gone_round_as_one_box():
    # three robots side by side at x = 0: their boxes overlap and merge into one AABB
    # x in [-0.2, 0.2], y in [-0.5, 0.5] (0.3 + 0.2). The path rounds its corners.
    centres = [(0.0, -0.3), (0.0, 0.0), (0.0, 0.3)]
    obstacles = inflate_obstacles(centres)
    (box,) = obstacle_groups(obstacles, 0.005)
    assert box.low == pytest.approx((-BOX, -0.3 - BOX))
    assert box.high == pytest.approx((BOX, 0.3 + BOX))
    path = plan_path((-1.0, 0.0), (1.0, 0.0), obstacles)
    assert_clear(path.waypoints, centres)
    # by hand: (-1,0) -> (-0.2, 0.5) -> (0.2, 0.5) -> (1, 0): 2 * sqrt(0.8^2 + 0.5^2) + 0.4
    assert path.length_m == pytest.approx(2 * math.sqrt(0.64 + 0.25) + 0.4)


def test_visibility_test_drops_needless_waypoints():
    obstacles = inflate_obstacles([(0.0, 1.0)])
    zigzag = [(-1.0, 0.0), (-0.5, -0.3), (0.0, 0.0), (0.5, -0.3), (1.0, 0.0)]
    assert visibility_shortcut(zigzag, obstacles) == ((-1.0, 0.0), (1.0, 0.0))


def test_step_a_finds_the_first_obstacle_on_the_line():
    obstacles = inflate_obstacles([(1.5, 0.0), (0.5, 0.05), (0.0, 2.0)])
    assert first_obstacle((0.0, 0.0), (3.0, 0.0), obstacles) == 1
    assert first_obstacle((0.0, 0.0), (0.0, -3.0), obstacles) is None


def test_target_inside_an_obstacle_is_moved_out():
    path = plan_path((-1.0, 0.0), (0.05, 0.0), inflate_obstacles([(0.1, 0.0)]))
    assert path.status == TARGET_MOVED
    end = path.waypoints[-1]
    assert math.dist(end, (0.1, 0.0)) == pytest.approx(R + 0.005)
    assert_clear(path.waypoints, [(0.1, 0.0)])


def test_starting_too_close_lets_the_robot_move_away():
    # we are 0.15 m from an opponent (inside its grown radius 0.195): the path must lead away
    path = plan_path((0.15, 0.0), (1.0, 0.0), inflate_obstacles([(0.0, 0.0)]))
    assert path.status == DIRECT
    path = plan_path((0.15, 0.0), (-1.0, 0.0), inflate_obstacles([(0.0, 0.0)]))
    assert path.status == DETOUR
    first_leg = (path.waypoints[1][0] - 0.15, path.waypoints[1][1])
    assert first_leg[0] * 0.15 >= 0.0   # it does not head for the obstacle's centre
    assert_clear(path.waypoints[1:], [(0.0, 0.0)])


def test_boxed_in_falls_back_to_stopping_short():
    # eight robots in a ring of radius 0.35 around the start: no gap is wide enough
    ring = [(0.35 * math.cos(k * math.pi / 4), 0.35 * math.sin(k * math.pi / 4)) for k in range(8)]
    path = plan_path((0.0, 0.0), (2.0, 0.0), inflate_obstacles(ring))
    assert path.status == NO_PATH
    # fallback: straight towards the target, stopping 5 mm before the first grown obstacle
    # (robot at (0.35, 0): its circle starts at x = 0.35 - 0.195 = 0.155)
    assert path.waypoints[-1] == pytest.approx((0.15, 0.0))
    assert_clear(path.waypoints, ring)


def test_field_boundary_is_respected():
    field = field_by_name("ssl2010")
    # limit: half width 2.025 + boundary 0.25 - our radius 0.0875 = 2.1875. A robot on the touch
    # line at y = 2.0: going above it needs corners at y = 2.2 > 2.1875, so the path goes below.
    path = plan_path((-1.0, 2.0), (1.0, 2.0), inflate_obstacles([(0.0, 2.0)]), field)
    assert path.status == DETOUR
    assert all(abs(y) <= 2.1875 + 1e-12 for _, y in path.waypoints)
    assert all(y < 2.0 for _, y in path.waypoints[1:-1])
    # a target off the field is pulled back in
    off = plan_path((0.0, 0.0), (5.0, 0.0), (), field)
    assert off.status == TARGET_MOVED
    assert off.waypoints[-1] == pytest.approx((3.025 + 0.25 - 0.0875, 0.0))


point = st.tuples(st.floats(-2.0, 2.0), st.floats(-1.5, 1.5))


@settings(max_examples=150, deadline=None)
@given(st.lists(point, min_size=0, max_size=8), point, point)
def test_paths_never_cross_a_grown_obstacle(centres, start, target):
    assume(all(math.dist(start, c) > R + 0.01 and math.dist(target, c) > R + 0.01
               for c in centres))
    obstacles = inflate_obstacles(centres)
    paths = find_paths(start, target, obstacles)
    for p in paths:
        assert p[0] == start and p[-1] == target
        assert_clear(p, centres)
    best = plan_path(start, target, obstacles)
    assert_clear(best.waypoints, centres)
    straight_free = all(distance_point_segment(c, start, target) >= R for c in centres)
    if straight_free:
        assert best.status == DIRECT and best.waypoints == (start, target)
    elif best.status != NO_PATH:
        assert best.status == DETOUR
        assert best.length_m == pytest.approx(min(length(p) for p in paths))
        assert best.length_m > math.dist(start, target)


def test_random_scenes_mostly_find_a_path():
    # not a bound on quality, a check that the fallback is not the common case
    import numpy as np
    rng = np.random.default_rng(7)
    found = total = 0
    for _ in range(100):
        centres = [tuple(rng.uniform((-2, -1.5), (2, 1.5))) for _ in range(8)]
        start, target = (-2.5, 0.0), (2.5, 0.0)
        if any(math.dist(p, c) <= R + 0.01 for c in centres for p in (start, target)):
            continue
        total += 1
        found += plan_path(start, target, inflate_obstacles(centres)).status != NO_PATH
    assert found >= 0.95 * total


def test_turning_and_following():
    assert heading_to((0.0, 0.0), (0.0, 2.0)) == pytest.approx(math.pi / 2)
    assert turn_rate(0.0, 0.5) == pytest.approx(2.0)           # 4 rad/s per rad * 0.5 rad
    assert turn_rate(3.0, -3.0) == pytest.approx(4.0 * (2 * math.pi - 6.0))  # the short way
    assert turn_rate(0.0, 3.0) == 6.0                           # capped
    path = plan_path((0.0, 0.0), (0.1, 0.0), ())
    command = follow_path(path, 0.0, (1.0, 0.0))
    # braking: sqrt(2 * 2.5 m/s^2 * 0.1 m) = 0.707107 m/s, below the 2 m/s limit
    assert command.velocity_mps == pytest.approx((math.sqrt(0.5), 0.0))
    assert command.angular_velocity_radps == pytest.approx(0.0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-3.3, 3.3), st.floats(-2.3, 2.3)), min_size=1, max_size=10),
       st.tuples(st.floats(-3.0, 3.0), st.floats(-2.0, 2.0)),
       st.tuples(st.floats(-3.0, 3.0), st.floats(-2.0, 2.0)))
def test_paths_stay_inside_the_field(centres, start, target):
    field = field_by_name("ssl2010")
    limit_x, limit_y = 3.025 + 0.25 - 0.0875, 2.025 + 0.25 - 0.0875
    assume(all(math.dist(start, c) > R + 0.01 for c in centres))
    path = plan_path(start, target, inflate_obstacles(centres), field)
    for x, y in path.waypoints:
        assert abs(x) <= limit_x + 1e-9 and abs(y) <= limit_y + 1e-9
    assert_clear(path.waypoints, centres)


def test_bad_points_are_named():
    with pytest.raises(ValueError, match="target must be finite"):
        plan_path((0.0, 0.0), (float("inf"), 0.0), ())
    with pytest.raises(ValueError, match=r"obstacle centres\[0\]"):
        inflate_obstacles([("a", 1.0)])


def test_search_budget_is_respected_and_falls_back():
    import dataclasses
    tiny = dataclasses.replace(planning_parameters(), max_expansions=1)
    path = plan_path((-1.0, 0.0), (1.0, 0.0), inflate_obstacles([(0.0, 0.0)]), params=tiny)
    # one step-A call only finds the blocked line: fallback stops 5 mm before the circle,
    # which starts at x = -0.195
    assert path.status == NO_PATH
    assert path.waypoints[-1] == pytest.approx((-0.2, 0.0))
