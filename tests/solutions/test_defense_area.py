"""The reference team keeps its field players out of our defense area, in the simulator.

Scripted situations where, before the fix, a field player ended up in our defense area while
the goalkeeper was in it (the referee's "more than one defender": a penalty kick). Each plays
the whole client of every robot of ours (:class:`framework.client.engine.RobotBrain`: world
model, game layer, role layer, the reference roles) against the simulator (no referee, the
simulator's ground truth as the robots' ``see``), frame by frame at 60 Hz, with the command of
one frame reaching the robots at the next, as in a match. Opponents, where there are any, are
scripted: they drive at the ball at 1.5 m/s through whatever is in the way, as the baseline's
chasers do.

The judgement uses the 2010 field's geometry (``framework/world/fields.toml``, also in
DESIGN.md): goal line at x = -3.025 m (we defend -x), defense area = the points within 0.50 m
of the stretch from (-3.025, -0.175) to (-3.025, +0.175) on the goal line. A field player's
centre must never come within that distance (the referee judges the centre).

What the old code did in these situations (commit da4dd51, the same scripts): the closest
field player came 0.147, 0.211, 0.277 and 0.096 m *inside* the area; the new code keeps them
0.12 to 0.33 m outside (measured when these tests were written).
"""

from __future__ import annotations

import math

import pytest

from framework.client.engine import RobotBrain
from framework.client.team import resolve_team
from framework.protocol import messages as msg
from framework.world.state import RobotCommand, Team
from sim.simulator import SimConfig, Simulator

GOAL_LINE_X = -3.025
AREA_RADIUS_M = 0.50
HALF_STRETCH_M = 0.175
FRAME_S = 1.0 / 60.0


def distance_to_our_area(x: float, y: float) -> float:
    """Distance (m) of (x, y) from our (-x) defense area, negative inside (by hand, from the
    geometry above: distance to the stretch on the goal line minus the radius)."""
    nearest_y = max(-HALF_STRETCH_M, min(HALF_STRETCH_M, y))
    return math.hypot(x - GOAL_LINE_X, y - nearest_y) - AREA_RADIUS_M


def _see(world, time_s: float) -> msg.See:
    """A version-2 ``see`` of the simulator's ground truth (mm, degrees)."""
    ball = None if world.ball is None else (world.ball.x_m * 1e3, world.ball.y_m * 1e3,
                                            world.ball.vx_mps * 1e3, world.ball.vy_mps * 1e3)
    robots = [(r.team.letter, r.robot_id + 1, r.x_m * 1e3, r.y_m * 1e3,
               math.degrees(r.heading_rad), r.vx_mps * 1e3, r.vy_mps * 1e3,
               math.degrees(r.omega_radps)) for r in world.robots]
    return msg.decode_server(msg.encode_see(round(time_s, 4), ball, robots))


def _towards(robot, target: tuple[float, float], speed_mps: float) -> RobotCommand:
    """An opponent's command: drive at ``speed_mps`` towards ``target`` (global frame)."""
    direction = math.atan2(target[1] - robot.y_m, target[0] - robot.x_m) - robot.heading_rad
    return RobotCommand(speed_mps, direction, 0.0)


def closest_field_player(ours: dict, theirs: dict, ball: tuple, ball_velocity: tuple,
                         seconds: float = 2.5) -> float:
    """Play the situation; return the smallest distance (m) any field player of ours came to
    our defense area (negative: it was inside).

    ``ours``: RoboNum -> (x, y, heading) of the reference team (blue, defending -x; RoboNum 1,
    the goalkeeper, must be among them); ``theirs``: RoboNum -> (x, y, heading) of scripted
    chasers. Robots not listed wait behind the far goal line.
    """
    spec = resolve_team("solutions")
    per_team = 4
    closest = math.inf
    with Simulator(SimConfig(referee=None, robots_per_team=per_team), seed=1) as sim:
        field = sim.field
        for team, placed in ((Team.BLUE, ours), (Team.YELLOW, theirs)):
            for index in range(per_team):
                x, y, heading = placed.get(index + 1, (
                    field.half_length_m + 0.12, -1.5 + 0.3 * index + 0.15 * (team is Team.BLUE),
                    0.0))
                sim.place_robot(team, index, x, y, heading_rad=heading)
        sim.place_ball(*ball, *ball_velocity)
        brains = {n: RobotBrain(spec, Team.BLUE, n, field, defend_positive=False,
                                tick_budget_s=None) for n in ours}
        force_start = msg.Hear(0.0, msg.REFEREE_ID, msg.RefereeBox(ord("s")))
        for brain in brains.values():
            brain.on_hear(force_start)
        for frame in range(round(seconds / FRAME_S)):
            world = sim.world()
            for robot in world.robots:
                if robot.team is Team.BLUE and robot.robot_id + 1 != spec.goalkeeper and \
                        robot.robot_id + 1 in ours:
                    closest = min(closest, distance_to_our_area(robot.x_m, robot.y_m))
            see = _see(world, frame * FRAME_S)
            commands = {}
            for number, brain in brains.items():
                com, says = brain.on_see(see)
                commands[number] = RobotCommand(com.vel_mmps / 1e3, math.radians(com.dir_deg),
                                                math.radians(com.omega_degps), com.kick_mode,
                                                com.kick_power, com.dribble_mode)
                for say in says:   # what the server would relay to the teammates
                    heard = msg.Hear(frame * FRAME_S, number, say.message)
                    for other, mate in brains.items():
                        if other != number:
                            mate.on_hear(heard)
            for number in theirs:
                chaser = world.robot(Team.YELLOW, number - 1)
                target = (world.ball.x_m - 0.05, world.ball.y_m)
                sim.command_robot(Team.YELLOW, number - 1, _towards(chaser, target, 1.5))
            for number, command in commands.items():
                sim.command_robot(Team.BLUE, number - 1, command)
            sim.advance()
    return closest


KEEPER = (-2.9, 0.0, 0.0)

SITUATIONS = {
    # a ball rolls at our area, our two field players chase it from the field (the old code:
    # the ball getter came 0.147 m inside, sliding in as it turned to get behind the ball)
    "ball rolling at the area, two players chasing it": (
        {1: KEEPER, 2: (-1.9, 0.35, math.pi), 3: (-1.7, -0.5, math.pi)},
        {}, (-2.1, 0.03), (-0.6, 0.0)),
    # a ball crosses in front of our area; the ball getter runs to get behind it (old: 0.211 m)
    "ball crossing in front of the area": (
        {1: KEEPER, 2: (-2.07, 0.07, 2.46), 3: (-1.06, -0.17, -1.62), 4: (-2.2, -1.26, 1.75)},
        {}, (-2.43, -0.76), (-0.4, 0.72)),
    # a ball lies next to our area, a chaser of theirs comes for it (old: 0.277 m inside)
    "ball next to the area, a chaser comes": (
        {1: KEEPER, 2: (-2.2, -0.86, 2.66), 3: (-2.2, -0.99, 2.45), 4: (-1.83, 0.35, 2.04)},
        {1: (-1.43, -0.39, math.pi)}, (-2.5, 0.29), (-0.21, -0.06)),
    # the same on the other wing, our players coming back from the field (old: 0.096 m)
    "ball by the area's corner, our players coming back": (
        {1: KEEPER, 2: (-1.52, -0.06, 1.48), 3: (-1.44, 0.23, 2.04), 4: (-2.2, 0.41, 1.61)},
        {1: (-1.75, 1.29, math.pi)}, (-2.39, 0.81), (-0.18, -0.12)),
}


def test_the_hand_worked_geometry():
    assert distance_to_our_area(-2.525, 0.0) == pytest.approx(0.0)       # front of the arc
    assert distance_to_our_area(GOAL_LINE_X, 0.675) == pytest.approx(0.0)  # end on the line
    assert distance_to_our_area(-2.9, 0.0) < 0.0                           # the goalkeeper
    assert distance_to_our_area(-2.2, 0.0) == pytest.approx(0.325)


@pytest.mark.parametrize("name", SITUATIONS)
def test_field_players_stay_out_of_our_defense_area(name):
    ours, theirs, ball, velocity = SITUATIONS[name]
    closest = closest_field_player(ours, theirs, ball, velocity)
    assert closest > 0.0, f"{name}: a field player came {-closest:.3f} m into our defense area"
