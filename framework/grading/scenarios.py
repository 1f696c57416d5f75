"""Move-to scenarios: the student's planner drives a simulated robot, the grader watches.

The trusted grader runs the simulator (:class:`sim.simulator.Simulator`, free play: no
referee) and holds the scenario: where our robot starts, where it must go, where the obstacle
robots stand. Every frame (60 Hz) it asks the student's ``plan_path(start, target, obstacles)``
once, over the sandbox's pipe, with a per-tick compute budget (:data:`TICK_BUDGET_S` of CPU
time; a call still running after :data:`TICK_HARD_LIMIT_S` of wall time is killed), and a small
trusted follower drives the robot towards the first waypoint of the answer (the same rule as
``follow_path`` in the exercise: full speed, slowing as ``sqrt(2 d L)`` near the end).

A tick whose call runs over the budget, crashes, or returns something that is not a path is a
*fault*: the robot gets the stop command for that tick (the late answer is thrown away) and the
scenario goes on. A call killed at the hard limit (or a process that died) means the process is
gone: the robot stands still for the
rest of that scenario, and the next scenario starts a new process (the session restarts it, up
to its restart limit). After 60 faulty ticks in a row the grader stops asking too (the robot
stands still and nothing else moves, so the answer could only be the same). Faults are counted
and named in the verdict.

The judgement uses the simulator's ground truth only: *reached* means the robot's centre came
within ``tolerance_m`` of the target within ``time_limit_s``; *touched* means its centre came
closer than two robot radii (plus 2 mm) to an obstacle robot's centre at any frame before that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from framework.grading.checks import Drawing, Verdict
from framework.grading.runner import StudentFault
from framework.world.robot import robot_by_name
from framework.world.state import RobotCommand, Team
from framework.world.timing import FRAME_RATE_HZ

Point = tuple[float, float]

TICK_BUDGET_S = 0.05
"""CPU-time budget of one ``plan_path`` call in a scenario, s, as measured in the sandboxed
process (CPU time, not wall time, so a loaded grading machine does not change the grade). The
reference planner takes about 0.3 ms per call; the budget is 150 times that."""

TICK_HARD_LIMIT_S = 1.0
"""Wall-clock limit of one call: a call still running then is killed (an endless loop)."""

MAX_SPEED_MPS = 2.0
BRAKING_MPS2 = 2.5
SAFETY_MARGIN_M = 0.02  # paper_parameters.toml [planning] safety_margin_m
TOUCH_SLACK_M = 0.002
MAX_WAYPOINTS = 1000
GIVE_UP_TICKS = FRAME_RATE_HZ
"""After this many faulty ticks in a row (1 s) the grader stops asking: the robot stands still
and the obstacles never move, so the same code would only fail again."""


@dataclass(frozen=True)
class Obstacle:
    """A grown obstacle, sent to the student's planner as their own ``planning.Obstacle``.

    Attributes:
        centre: (x, y) in m, global frame.
        radius_m: obstacle radius + our radius + the safety margin, m.
    """

    centre: Point
    radius_m: float


@dataclass(frozen=True)
class MoveToScenario:
    """One situation: drive from ``start`` to ``target`` around standing robots.

    Attributes:
        title: what the situation is, for the feedback.
        start: our robot's start (x, y), m, global frame.
        target: where it must go (x, y), m.
        obstacles: centres of the obstacle robots (x, y), m; at most 9.
        time_limit_s: simulated time allowed to reach the target, s.
        heading_rad: our robot's start heading, rad.
        tolerance_m: how close counts as reached, m.
    """

    title: str
    start: Point
    target: Point
    obstacles: tuple[Point, ...]
    time_limit_s: float
    heading_rad: float = 0.0
    tolerance_m: float = 0.05


@dataclass
class ScenarioRun:
    """What happened in one scenario (ground truth, from the simulator)."""

    scenario: MoveToScenario
    trajectory: list[Point] = field(default_factory=list)
    reached_s: float | None = None
    touched: tuple[float, int] | None = None   # (time s, obstacle index)
    closest_m: float = math.inf
    first_path: tuple[Point, ...] = ()
    fault_ticks: int = 0
    first_fault: tuple[int, str, str] | None = None   # (tick, label, reason)
    stood_still_from: int | None = None               # tick after which no call was made

    @property
    def passed(self) -> bool:
        return self.reached_s is not None and self.touched is None


def robot_radius_m() -> float:
    """A robot's radius, m (``framework/world/robot.toml``: 175 mm diameter)."""
    return robot_by_name("odens2010").body.radius_m


def grown_obstacles(centres: tuple[Point, ...]) -> tuple[Obstacle, ...]:
    """The obstacles as the planner gets them: each robot grown by our radius and the margin."""
    radius = robot_radius_m()
    return tuple(Obstacle((float(x), float(y)), 2 * radius + SAFETY_MARGIN_M)
                 for x, y in centres)


def read_path(answer) -> tuple[Point, ...]:
    """The waypoints of the student's ``PlannedPath``, or an ``illegal output`` fault."""
    waypoints = getattr(answer, "waypoints", None)
    if not isinstance(waypoints, (tuple, list)) or len(waypoints) > MAX_WAYPOINTS:
        raise StudentFault("illegal output", f"plan_path must return a PlannedPath whose "
                                             f"waypoints are (x, y) pairs; got {answer!r:.200}")
    points = []
    for point in waypoints:
        if (not isinstance(point, (tuple, list)) or len(point) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) for v in point)):
            raise StudentFault("illegal output", f"a waypoint must be a pair of finite numbers "
                                                 f"(x, y) in m; got {point!r:.100}")
        points.append((float(point[0]), float(point[1])))
    return tuple(points)


def follow(position: Point, heading_rad: float, waypoints: tuple[Point, ...]) -> RobotCommand:
    """The trusted follower: drive towards the first waypoint more than 1 cm away.

    The speed is ``min(2 m/s, sqrt(2 * 2.5 m/s^2 * L))`` with L the remaining path length, so
    the robot can stop at the path's end (the exercise's ``follow_path``). No turning.
    """
    ahead = [p for p in waypoints if math.dist(p, position) > 0.01]
    if not ahead:
        return RobotCommand()
    start = next(i for i, p in enumerate(waypoints) if math.dist(p, position) > 0.01)
    rest = waypoints[start:]
    remaining = math.dist(position, rest[0]) + sum(math.dist(a, b) for a, b in zip(rest, rest[1:]))
    speed = min(MAX_SPEED_MPS, math.sqrt(2.0 * BRAKING_MPS2 * remaining))
    towards = math.atan2(rest[0][1] - position[1], rest[0][0] - position[0])
    return RobotCommand(speed_mps=speed, direction_rad=towards - heading_rad)


def _slots(count: int, per_team: int) -> list[tuple[Team, int]]:
    """Where obstacle robots come from: yellow 0.., then blue 1.. (blue 0 is the student's)."""
    slots = [(Team.YELLOW, i) for i in range(per_team)] + \
        [(Team.BLUE, i) for i in range(1, per_team)]
    return slots[:count]


def run_move_to(ctx, scenario: MoveToScenario, budget_s: float = TICK_BUDGET_S) -> ScenarioRun:
    """Play ``scenario`` with the student's ``plan_path`` (see the module docstring).

    Raises:
        InfrastructureError: the sandbox failed (not the student's fault).
    """
    from sim.simulator import SimConfig, Simulator

    if len(scenario.obstacles) > 9:
        raise ValueError("a move-to scenario has at most 9 obstacle robots")
    per_team = max(1, math.ceil((len(scenario.obstacles) + 1) / 2))
    seed = int(ctx.rng.integers(0, 2**31))
    run = ScenarioRun(scenario)
    obstacles = grown_obstacles(scenario.obstacles)
    touch_m = 2 * robot_radius_m() + TOUCH_SLACK_M
    with Simulator(SimConfig(referee=None, robots_per_team=per_team), seed=seed) as sim:
        field_ = sim.field
        sim.place_ball(-field_.half_length_m - 0.15, -field_.half_width_m - 0.15)  # out of play
        sim.place_robot(Team.BLUE, 0, *scenario.start, heading_rad=scenario.heading_rad)
        slots = _slots(len(scenario.obstacles), per_team)
        for (team, number), (x, y) in zip(slots, scenario.obstacles):
            sim.place_robot(team, number, x, y)
        parked = [(Team.YELLOW, i) for i in range(per_team)] + \
            [(Team.BLUE, i) for i in range(1, per_team)]
        for index, (team, number) in enumerate(s for s in parked if s not in slots):
            # unused robots wait in the boundary strip behind a goal line, far from play
            sim.place_robot(team, number, field_.half_length_m + 0.12, -1.5 + 0.3 * index)
        ticks = round(scenario.time_limit_s * FRAME_RATE_HZ)
        calling = True
        faults_in_a_row = 0
        for tick in range(ticks + 1):
            robot = sim.world().robot(Team.BLUE, 0)
            assert robot is not None  # placed above; the simulator never removes a robot
            here = (robot.x_m, robot.y_m)
            run.trajectory.append(here)
            for index, centre in enumerate(scenario.obstacles):
                if run.touched is None and math.dist(here, centre) < touch_m:
                    run.touched = (tick / FRAME_RATE_HZ, index)
            distance = math.dist(here, scenario.target)
            run.closest_m = min(run.closest_m, distance)
            if distance <= scenario.tolerance_m:
                run.reached_s = tick / FRAME_RATE_HZ
                break
            if run.touched is not None or tick == ticks:
                break
            command = RobotCommand()
            if calling:
                try:
                    answer = ctx.session.call("plan_path", here, scenario.target, obstacles,
                                              timeout_s=TICK_HARD_LIMIT_S,
                                              remember_timeout=False)
                    if ctx.session.last_cpu_s > budget_s:
                        raise StudentFault("timeout", f"plan_path used "
                                                      f"{ctx.session.last_cpu_s * 1000:.0f} ms of "
                                                      f"CPU time; the budget per tick is "
                                                      f"{budget_s * 1000:g} ms")
                    waypoints = read_path(answer)
                    if not run.first_path:
                        run.first_path = waypoints
                    command = follow(here, robot.heading_rad, waypoints)
                    faults_in_a_row = 0
                except StudentFault as fault:
                    run.fault_ticks += 1
                    faults_in_a_row += 1
                    if run.first_fault is None:
                        run.first_fault = (tick, fault.label, fault.reason)
                    if ctx.session._process is None or faults_in_a_row >= GIVE_UP_TICKS:
                        calling = False   # over budget or dead (the process is gone), or hopeless
                        run.stood_still_from = tick
            else:
                run.fault_ticks += 1
                if math.hypot(robot.vx_mps, robot.vy_mps) < 1e-3 and abs(robot.omega_radps) < 1e-2:
                    # standing still and nothing else moves: the rest of the scenario is the same
                    run.fault_ticks += ticks - tick - 1
                    break
            sim.command_robot(Team.BLUE, 0, command)
            sim.advance()
    return run


def scenario_drawing(run: ScenarioRun, with_replay: bool) -> Drawing:
    """The picture: obstacle robots, the first planned path, the trajectory, start and target."""
    scenario = run.scenario
    radius = robot_radius_m()
    circles = tuple((c, radius, "obstacle robot", "tab:gray") for c in scenario.obstacles)
    circles += ((scenario.target, scenario.tolerance_m, "target (5 cm)", "tab:green"),)
    paths = []
    if run.first_path:
        paths.append((run.first_path, "your first planned path", "tab:orange"))
    paths.append((tuple(run.trajectory), "where the robot went", "tab:blue"))
    points = [(scenario.start, "start", "black")]
    if run.touched is not None:
        points.append((run.trajectory[-1], "touched an obstacle here", "tab:red"))
    replay = tuple(run.trajectory[::FRAME_RATE_HZ // 15]) if with_replay else ()
    return Drawing(scenario.title, points=tuple(points), paths=tuple(paths), circles=circles,
                   replay=replay)


def judge(run: ScenarioRun) -> Verdict:
    """The verdict of one scenario: passed, the reason in words, the picture (and replay)."""
    scenario = run.scenario
    limit = scenario.time_limit_s
    if run.passed:
        reason = (f"reached the target (within {scenario.tolerance_m * 100:g} cm) after "
                  f"{run.reached_s:.2f} s of {limit:g} s without touching an obstacle")
    elif run.touched is not None:
        when, index = run.touched
        x, y = scenario.obstacles[index]
        reason = (f"touched the obstacle robot at ({x:.2f}, {y:.2f}) after {when:.2f} s; "
                  f"a path must keep the robot's centre "
                  f"{2 * robot_radius_m() + SAFETY_MARGIN_M:.3f} m from an obstacle's centre "
                  f"(the grown radius)")
    else:
        reason = (f"did not reach the target within {limit:g} s: the robot came no closer than "
                  f"{run.closest_m:.2f} m (it must come within {scenario.tolerance_m * 100:g} cm)")
    label = None
    if run.first_fault is not None:
        tick, fault_label, fault_reason = run.first_fault
        reason += (f"\n{run.fault_ticks} tick(s) the robot stood still because of your code: "
                   f"first at tick {tick} ({tick / FRAME_RATE_HZ:.2f} s), {fault_label}: "
                   f"{fault_reason}")
        if run.stood_still_from is not None:
            reason += (f"\nFrom tick {run.stood_still_from} on plan_path was not asked again in "
                       f"this scenario (after a call still running after "
                       f"{TICK_HARD_LIMIT_S:g} s, a crash of the process, or "
                       f"{GIVE_UP_TICKS} faulty ticks in a row)")
        label = fault_label
    return Verdict(run.passed, reason, scenario_drawing(run, with_replay=not run.passed),
                   label=None if run.passed else label)


def scenario_check(scenario: MoveToScenario):
    """A check function that plays one fixed scenario."""
    def check(ctx) -> Verdict:
        return judge(run_move_to(ctx, scenario))
    return check


def random_scenario(rng: np.random.Generator, obstacles: int, title: str) -> MoveToScenario:
    """A seeded random situation: start on the left, target on the right, robots between.

    Obstacle robots stand at least 0.45 m from the start and the target and 0.2 m apart, inside
    |x| < 1.2 m, |y| < 1.5 m; the time limit is 3 s plus 1 s per metre of straight distance
    (the follower drives at 2 m/s).
    """
    start = (float(rng.uniform(-2.6, -1.6)), float(rng.uniform(-1.4, 1.4)))
    target = (float(rng.uniform(1.6, 2.6)), float(rng.uniform(-1.4, 1.4)))
    centres: list[Point] = []
    while len(centres) < obstacles:
        candidate = (float(rng.uniform(-1.2, 1.2)), float(rng.uniform(-1.5, 1.5)))
        if (math.dist(candidate, start) > 0.45 and math.dist(candidate, target) > 0.45
                and all(math.dist(candidate, c) > 0.2 for c in centres)):
            centres.append(candidate)
    # one robot right on the straight line, so the direct path is always blocked
    middle = ((start[0] + target[0]) / 2.0, (start[1] + target[1]) / 2.0)
    if all(math.dist(middle, c) > 0.2 for c in centres):
        centres[0] = middle
    limit = 3.0 + math.dist(start, target)
    return MoveToScenario(title, start, target, tuple(centres), round(limit, 1),
                          heading_rad=float(rng.uniform(-math.pi, math.pi)))
