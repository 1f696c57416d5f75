"""Public checks of the move-to exercise (Fig. 16, section 6.1): two hand-worked plans and three
scenarios in the simulator, where your ``plan_path`` drives a robot (see
:mod:`framework.grading.scenarios`).
"""

from __future__ import annotations

import math

from framework.grading.checks import Check, Verdict, close
from framework.grading.scenarios import MoveToScenario, grown_obstacles, read_path, scenario_check


def straight_line_when_free(ctx) -> Verdict:
    # Nothing in the way: the path is the straight line itself, 2 m long.
    path = ctx.call("plan_path", (-1.0, 0.0), (1.0, 0.0), ())
    waypoints = read_path(path)
    status = getattr(path, "status", None)
    if (len(waypoints) == 2 and close(math.dist(waypoints[0], (-1.0, 0.0)), 0.0, 1e-9)
            and close(math.dist(waypoints[1], (1.0, 0.0)), 0.0, 1e-9) and status == "direct"):
        return Verdict(True, "a free straight line is returned as it is, status 'direct'")
    return Verdict(False, f"with no obstacle, plan_path((-1, 0), (1, 0), ()) should return the "
                          f"waypoints ((-1, 0), (1, 0)) with status 'direct'; got {waypoints} "
                          f"with status {status!r}")


def detour_around_one_robot(ctx) -> Verdict:
    # One robot at the centre spot, grown to 0.195 m; its AABB, 5 mm bigger, has corners at
    # (+-0.2, +-0.2). From (-1, 0) to (1, 0) the shortest detour passes two corners:
    # 2 * hypot(0.8, 0.2) + 0.4 = 2.0492 m (by hand), above or below.
    path = ctx.call("plan_path", (-1.0, 0.0), (1.0, 0.0), grown_obstacles(((0.0, 0.0),)))
    waypoints = read_path(path)
    length = sum(math.dist(a, b) for a, b in zip(waypoints, waypoints[1:]))
    want = 2 * math.hypot(0.8, 0.2) + 0.4
    if close(length, want, 1e-3) and getattr(path, "status", None) == "detour":
        return Verdict(True, f"the detour is {length:.4f} m long, as worked by hand")
    return Verdict(False, f"around one robot at (0, 0) the shortest detour is "
                          f"2*hypot(0.8, 0.2) + 0.4 = {want:.4f} m with status 'detour'; your path "
                          f"{waypoints} is {length:.4f} m long, status "
                          f"{getattr(path, 'status', None)!r}")


SCENARIOS = (
    MoveToScenario("no obstacle: drive to (1, 0.5)", (-1.5, 0.0), (1.0, 0.5), (), 4.0),
    MoveToScenario("one robot in the way", (-1.5, 0.0), (1.5, 0.0), ((0.0, 0.0),), 5.0),
    MoveToScenario("a wall of three robots", (-1.5, 0.1), (1.5, 0.0),
                   ((0.0, -0.3), (0.0, 0.0), (0.0, 0.3)), 6.0, heading_rad=math.pi / 2),
)

CHECKS = (
    Check("direct", "plan_path: a free straight line", 1, straight_line_when_free),
    Check("detour", "plan_path: the detour around one robot (by hand)", 2,
          detour_around_one_robot),
    Check("scenario_free", f"scenario: {SCENARIOS[0].title}", 1, scenario_check(SCENARIOS[0])),
    Check("scenario_one", f"scenario: {SCENARIOS[1].title}", 2, scenario_check(SCENARIOS[1])),
    Check("scenario_wall", f"scenario: {SCENARIOS[2].title}", 2, scenario_check(SCENARIOS[2])),
)
