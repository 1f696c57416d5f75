"""The reference roles and tasks in scripted worlds: a world built by hand, one tick, the
command checked against what we worked out by hand (geometry, the rules' numbers).

Frame: ours (we attack +x); the 2010 field: length 6.05 m (goals at x = -+3.025), goal width
0.70 m, defense area = quarter circles of radius 0.50 m round (goal line, +-0.175 m).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from framework.student import (
    Ball,
    Command,
    GameInfo,
    GameState,
    PassMessage,
    Robot,
    SetPlay,
    Team,
    Vec2,
    World,
    check_role,
    field_by_name,
)
from solutions import roles
from solutions.kicking import reflective_kick_parameters, reflective_kick_pose
from solutions.set_plays import KICKOFF_FORMATION
from solutions.skills import (
    GoTo,
    Kick,
    around_circle,
    go_to,
    goalkeepers_ball,
    kick_ball,
    off_ball_spot,
    out_of_defense_areas,
    safe_kick_power,
)

FIELD = field_by_name()
GOAL_X = -3.025
IN_PLAY = GameInfo(GameState.IN_PLAY)
ME = 3


def world(me: Vec2, ball: Vec2 | None, *, heading: float = 0.0, mates=(), theirs=(),
          game: GameInfo = IN_PLAY, ball_velocity: Vec2 = Vec2(), me_velocity: Vec2 = Vec2(),
          time_s: float = 1.0, roles_said=(), passes=()) -> World:
    """Robot ME at ``me``; ``mates`` as (number, position); ``theirs`` as positions."""
    ours = [Robot(ME, me, heading, me_velocity)]
    ours += [Robot(n, p, 0.0) for n, p in mates]
    return World(time_s, Team.BLUE, None if ball is None else Ball(ball, ball_velocity),
                 tuple(sorted(ours, key=lambda r: r.number)),
                 tuple(Robot(k + 1, p, math.pi) for k, p in enumerate(theirs)), FIELD, game,
                 tuple(passes), tuple(roles_said))


def role(cls, number: int = ME):
    return cls(number, np.random.default_rng(0))


def angle_of(v: Vec2) -> float:
    return math.atan2(v.y, v.x)


# --- the contract ------------------------------------------------------------------------------

@pytest.mark.parametrize("cls", [roles.AttackerRole, roles.SupportRole, roles.BallGetterRole,
                                 roles.PassCutterRole, roles.PassWaiterRole,
                                 roles.PassWaiter2Role, roles.GoalDefenderRole,
                                 roles.GoalkeeperRole])
def test_every_role_passes_the_checker(cls):
    number = 1 if cls is roles.GoalkeeperRole else 3
    check_role(cls, number=number, budget_s=None).raise_if_failed()


# --- movement (Fig. 16) --------------------------------------------------------------------------

def test_a_free_straight_line_is_driven_straight():
    command = go_to(world(Vec2(0.0, 0.0), None), ME, GoTo(Vec2(1.0, 0.5)))
    assert angle_of(command.velocity) == pytest.approx(math.atan2(0.5, 1.0), abs=1e-9)
    assert command.velocity.length == pytest.approx(2.0)  # far away: top speed


def test_a_robot_in_the_way_gives_the_detour_round_its_box():
    # Obstacle at (1, 0); grown radius = 87.5 + 87.5 + 20 mm = 0.195 m; AABB corners at
    # x = 1 - 0.195, y = +-0.195 (+ 5 mm corner clearance): we head for one of them.
    command = go_to(world(Vec2(0.0, 0.0), None, theirs=[Vec2(1.0, 0.0)]), ME, GoTo(Vec2(2.0, 0.0)))
    expected = math.atan2(0.200, 0.800)
    assert abs(angle_of(command.velocity)) == pytest.approx(expected, abs=0.02)


def test_a_target_in_our_defense_area_is_moved_out_for_a_field_player():
    spot = out_of_defense_areas(world(Vec2(), None), Vec2(GOAL_X + 0.2, 0.0))
    # straight in front of the goal: out along +x to the arc's front (0.5 m) + 0.15 m clearance
    assert spot.y == pytest.approx(0.0)
    assert 0.15 <= FIELD.distance_to_defense_area(spot.x, spot.y, False) <= 0.18


def test_a_field_player_rushing_at_our_defense_area_is_braked_in_time():
    # At (-2.2, 0) the area (front at x = -2.525) is 0.325 m away; to stop 0.15 m before it
    # at 1.5 m/s^2 the speed towards it may be sqrt(2 * 1.5 * 0.175) = 0.7246 m/s. The target
    # 0.15 m ahead asks for sqrt(2 * 2.5 * 0.15) = 0.866 m/s: cut to 0.7246. The robot moves at
    # 1.5 m/s already (0.775 too fast; it is 0.325 m > 2 x 0.15 m away, so no straight-out
    # escape yet): the command backs off by that, at most 1 m/s: -0.7246 + 0.7754 = +0.0508.
    w = world(Vec2(-2.2, 0.0), None, me_velocity=Vec2(-1.5, 0.0))
    command = go_to(w, ME, GoTo(Vec2(-2.35, 0.0)))
    assert command.velocity.x == pytest.approx(-math.sqrt(0.525) + (1.5 - math.sqrt(0.525)))
    assert command.velocity.y == pytest.approx(0.0, abs=1e-9)
    # far from the area nothing changes
    far = go_to(world(Vec2(0.0, 0.0), None, me_velocity=Vec2(-1.5, 0.0)), ME, GoTo(Vec2(-1.0, 0)))
    assert far.velocity.x == pytest.approx(-2.0)


def test_a_robot_sliding_at_our_area_is_sent_straight_out_and_stops_turning():
    # At (-2.28, 0): 0.245 m from the area (< 2 x 0.15 m), moving at it at 1.0 m/s while it
    # may move at sqrt(2 * 1.5 * 0.095) = 0.534 m/s; it asks to go sideways along the area
    # and turn. Told instead: straight out (+x) at 1.0 - 0.534 = 0.466 m/s, no turn.
    w = world(Vec2(-2.28, 0.0), None, me_velocity=Vec2(-1.0, 0.0), heading=0.0)
    command = go_to(w, ME, GoTo(Vec2(-2.3, 1.5), face_rad=2.0))
    assert command.velocity.x == pytest.approx(1.0 - math.sqrt(2 * 1.5 * 0.095))
    assert command.velocity.y == pytest.approx(0.0, abs=1e-9)
    assert command.omega_radps == 0.0


def test_a_robot_pushed_into_the_clearance_band_backs_out():
    # At (-2.475, 0), 0.05 m from the area, at rest, its target on the clearance line just in
    # front (-2.375): it drives out at 10 /s x (0.15 - 0.05) m = 1.0 m/s at least.
    w = world(Vec2(-2.475, 0.0), None)
    command = go_to(w, ME, GoTo(Vec2(-2.375, 0.0)))
    assert command.velocity.x >= 1.0 - 1e-9
    # a robot of theirs behind it drives it in at 0.8 m/s: it slips off sideways, along the
    # area's edge, at 2 m/s (the unit vector of (+-1, 0.5) in the frame of the area: y across)
    pushed = world(Vec2(-2.475, 0.02), None, me_velocity=Vec2(-0.8, 0.0), theirs=[Vec2(-2.30, 0.0)])
    theirs = replace(pushed.their_robots[0], velocity=Vec2(-0.8, 0.0))
    pushed = replace(pushed, their_robots=(theirs,))
    slip = go_to(pushed, ME, GoTo(Vec2(-2.375, 0.0)))
    assert slip.velocity.length == pytest.approx(2.0)
    assert slip.velocity.x == pytest.approx(2.0 * 0.5 / math.hypot(1.0, 0.5))
    assert slip.velocity.y == pytest.approx(2.0 / math.hypot(1.0, 0.5))   # away from it (+y)


def test_near_our_area_a_fast_robot_turns_slowly():
    # 0.5 m from the area (< 1 m), commanded 1.0 m/s: at most 1.5 / 1.0 = 1.5 rad/s of turn
    # (the turn the heading error asks for: 4 /s x 1.5 rad = 6 rad/s); far away: 6 rad/s.
    near = go_to(world(Vec2(-2.0, 0.8), None, heading=0.0, me_velocity=Vec2(0.0, 1.0)), ME,
                 GoTo(Vec2(-2.0, 2.0), face_rad=1.5, max_speed_mps=1.0))
    assert near.omega_radps == pytest.approx(1.5)
    far = go_to(world(Vec2(0.0, 0.8), None, heading=0.0, me_velocity=Vec2(0.0, 1.0)), ME,
                GoTo(Vec2(0.0, 2.0), face_rad=1.5, max_speed_mps=1.0))
    assert far.omega_radps == pytest.approx(6.0)


def test_a_ball_next_to_our_area_is_the_goalkeepers():
    # The area's front is at x = -2.525: a ball 0.3 m in front of it (x = -2.225) is the
    # goalkeeper's, 0.31 m is not. A field player then waits 0.45 m from the ball, 0.8 rad
    # round from the line from our goal centre through it, on its own side: ball (-2.4, 0.3),
    # the line at atan2(0.3, 0.625) = 0.4475 rad, the player to the left of it (+y side):
    # 1.2475 rad, (-2.4 + 0.45 cos 1.2475, 0.3 + 0.45 sin 1.2475) = (-2.2570, 0.7267).
    assert goalkeepers_ball(world(Vec2(), Vec2(-2.225, 0.0)))
    assert not goalkeepers_ball(world(Vec2(), Vec2(-2.215, 0.0)))
    spot = off_ball_spot(world(Vec2(), Vec2(-2.4, 0.3)), Vec2(-1.0, 2.0))
    assert spot.x == pytest.approx(-2.2570, abs=1e-4)
    assert spot.y == pytest.approx(0.7267, abs=1e-4)
    right = off_ball_spot(world(Vec2(), Vec2(-2.4, 0.3)), Vec2(-1.0, -2.0))
    assert right.y == pytest.approx(0.3 + 0.45 * math.sin(0.4475 - 0.8), abs=1e-4)
    assert off_ball_spot(world(Vec2(), Vec2(0.0, 0.0)), Vec2(9.0, 9.0)) == Vec2(9.0, 9.0)
    # and the goalkeeper comes out to clear it, slow as it is
    keeper = role(roles.GoalkeeperRole, 1)
    w = replace(world(Vec2(-2.9, 0.0), Vec2(-2.3, 0.2)), our_robots=(Robot(1, Vec2(-2.9, 0.0),
                                                                          0.0),))
    command = keeper.tick(w)
    assert command.velocity.x > 0.5


def test_walking_round_the_ball_circle_prefers_the_short_way():
    # From (-1, 0.1) to (1, 0) past a 0.65 m circle at the origin: the short way is over the top
    ways = around_circle(Vec2(-1.0, 0.1), Vec2(1.0, 0.0), Vec2(), 0.65)
    assert ways is not None and ways[0].y > 0 > ways[1].y
    assert around_circle(Vec2(-1.0, 1.0), Vec2(1.0, 1.0), Vec2(), 0.65) is None


# --- kicking under the referee's 10 m/s ----------------------------------------------------------

@pytest.mark.parametrize("closing, expected", [(0.0, 13), (1.5, 10), (0.8, 11), (10.0, 0)])
def test_kick_power_keeps_the_ball_under_9_mps(closing, expected):
    # power/15 * 10 + (1 + 0.34) * closing <= 9:  0 -> 13.5; 1.5 -> 10.49; 0.8 -> 11.89
    assert safe_kick_power(15, closing) == expected
    assert safe_kick_power(4, closing) == min(4, expected)


def test_lined_up_behind_the_ball_the_robot_drives_through_it_with_the_kicker_armed():
    ball = Vec2(1.0, 0.0)
    w = world(Vec2(0.8, 0.0), ball, me_velocity=Vec2(1.0, 0.0))
    command = kick_ball(w, ME, Kick(Vec2(3.025, 0.0), kick_power=15))
    assert command.kick and command.kick_power == safe_kick_power(15, 1.5)
    assert command.velocity.x > 0 and abs(command.velocity.y) < 1e-6
    assert command.velocity.length <= 1.5 + 1e-9


def test_off_the_kick_line_the_robot_goes_behind_the_ball_without_kicking():
    # in front of the ball: must come round it, kicker off
    command = kick_ball(world(Vec2(1.4, 0.0), Vec2(1.0, 0.0)), ME, Kick(Vec2(3.025, 0.0)))
    assert not command.kick
    assert command.velocity.length > 0.5


# --- roles in play -------------------------------------------------------------------------------

def test_the_attacker_shoots_away_from_the_opponent_in_front_of_the_goal():
    # Ball at (1.5, 0); an opponent at (2.5, -0.2) covers the lower half of the mouth. By hand
    # (Eq. 16): the course to (3.025, 0.1) is worth ~0.27, to (3.025, -0.2) ~0.0: aim high.
    ball = Vec2(1.5, 0.0)
    w = world(Vec2(1.0, 0.0), ball, theirs=[Vec2(2.5, -0.2)])
    aim = Vec2(*roles.best_shot(w).target)
    assert aim.y > 0.0
    # standing lined up on that line, facing it: the kick comes
    line = (aim - ball).normalized()
    me = ball - line * 0.2
    command = role(roles.AttackerRole).tick(world(me, ball, heading=line.angle,
                                                  theirs=[Vec2(2.5, -0.2)]))
    assert command.kick
    assert angle_of(command.velocity) == pytest.approx(line.angle, abs=0.05)


def test_a_ball_rolling_at_a_pass_waiter_gets_the_reflective_kick():
    # A cross: the ball at (1.5, -1.5) rolls at 3 m/s along +y towards the robot; the contact
    # is (1.5, 0.5) and the aim the goal point the role picks (Eq. 16). Stand the robot exactly
    # on the Eq. 15 pose for that aim: it holds still and arms the kicker.
    ball, velocity, contact = Vec2(1.5, -1.5), Vec2(0.0, 3.0), (1.5, 0.5)
    aim = roles.best_shot(world(Vec2(), ball), Vec2(*contact)).target
    a = roles.REFLECT_POWER / 15 * 10.0
    pose = reflective_kick_pose(contact, tuple(velocity), aim,
                                replace(reflective_kick_parameters(), kick_speed_mps=a), 0.0965)
    assert pose.solution.converged
    # Independent check of the pose by the bounce model behind Eq. 15 (by hand):
    # out = (e2 |u.n| + a) n + e1 (u.t) t must point from the contact at the aim.
    n = Vec2.polar(1.0, pose.heading_rad)
    t = Vec2(-n.y, n.x)
    out = n * (0.34 * -velocity.dot(n) + a) + t * (0.65 * velocity.dot(t))
    to_aim = Vec2(*aim) - Vec2(*contact)
    assert abs(out.cross(to_aim)) / (out.length * to_aim.length) < 1e-9 and out.dot(to_aim) > 0
    w = world(Vec2(*pose.position), ball, heading=pose.heading_rad, ball_velocity=velocity)
    command = role(roles.PassWaiterRole).tick(w)
    assert command.kick
    assert command.velocity.length < 1e-6 and abs(command.omega_radps) < 1e-6


def test_a_pass_waiter_goes_where_the_pass_message_says():
    wait_at = Vec2(1.0, -1.0)
    message = PassMessage(sender=2, receiver=ME, wait_s=2.0, wait_at=wait_at, target=wait_at,
                          time_s=0.9)
    w = world(Vec2(1.0, 0.5), Vec2(-1.0, 0.0), passes=[message])
    command = role(roles.PassWaiterRole).tick(w)
    assert angle_of(command.velocity) == pytest.approx(-math.pi / 2, abs=0.05)


def test_the_attacker_announces_a_pass_when_the_shot_is_blocked():
    # Three opponents wall off the goal in front of the ball; a teammate stands free on the
    # left. Lined up towards the teammate, the attacker says (pass ...) once and kicks.
    ball, mate = Vec2(1.0, 0.0), Vec2(1.5, 1.5)
    wall = [Vec2(1.4, -0.2), Vec2(1.4, 0.0), Vec2(1.4, 0.2)]
    line = (mate - ball).normalized()
    attacker = role(roles.AttackerRole)
    command = attacker.tick(world(ball - line * 0.2, ball, heading=line.angle, theirs=wall,
                                  mates=[(4, mate)]))
    said = attacker.take_outbox()
    assert command.kick and len(said) == 1 and said[0].receiver == 4
    assert said[0].wait_at == mate


def test_the_goal_defender_stands_90_mm_outside_our_defense_area_on_a_shoot_line():
    ball = Vec2(-1.5, 0.6)
    w = world(Vec2(-2.0, 0.0), ball, mates=[(1, Vec2(GOAL_X + 0.12, 0.0))],
              roles_said=[(1, "GK")])
    spot = role(roles.GoalDefenderRole).home(w)
    # the line 90 mm outside the penalty area (Fig. 19), measured by the referee's geometry
    assert FIELD.distance_to_defense_area(spot.x, spot.y, False) == pytest.approx(0.09, abs=2e-3)
    # on a line from the ball to a point of our goal mouth: extend ball -> spot to x = -3.025
    t = (GOAL_X - ball.x) / (spot.x - ball.x)
    assert abs(ball.y + t * (spot.y - ball.y)) <= 0.35 + 1e-6


def test_the_goalkeeper_stands_on_the_bisector_of_the_goal_mouth():
    ball = Vec2(-1.5, 0.6)
    # by hand: distances to the posts, the angle-bisector theorem, then the line 0.12 m out
    low, high = math.dist(tuple(ball), (GOAL_X, -0.35)), math.dist(tuple(ball), (GOAL_X, 0.35))
    d_y = -0.35 + 0.70 * low / (low + high)
    x = GOAL_X + 0.12
    y = ball.y + (x - ball.x) / (GOAL_X - ball.x) * (d_y - ball.y)
    heading = math.atan2(ball.y - y, ball.x - x)
    command = role(roles.GoalkeeperRole, 1).tick(
        World(1.0, Team.BLUE, Ball(ball), (Robot(1, Vec2(x, y), heading),), (), FIELD, IN_PLAY))
    assert command.velocity.length < 1e-6 and abs(command.omega_radps) < 1e-6


# --- set plays ---------------------------------------------------------------------------------

def test_stop_keeps_away_from_the_ball_and_walks():
    stop = GameInfo(GameState.OUT_OF_PLAY, last_command="S")
    command = role(roles.AttackerRole).tick(world(Vec2(0.3, 0.0), Vec2(), game=stop))
    assert 0.5 < command.velocity.length <= 1.2 + 1e-9        # the rules: at most 1.5 m/s
    assert command.velocity.x > 0 and not command.kick      # away from the ball


def test_the_kickoff_formation_is_in_our_half_and_away_from_the_ball():
    for spot in KICKOFF_FORMATION:
        assert spot.x <= -0.5 and spot.length >= 0.8


def test_their_kickoff_sends_a_robot_home_from_their_half():
    kickoff = GameInfo(GameState.PRE_SET_PLAY, SetPlay.KICKOFF, False, "k")
    command = role(roles.SupportRole).tick(world(Vec2(1.0, 1.0), Vec2(), game=kickoff))
    assert command.velocity.x < 0 and command.velocity.length <= 1.2 + 1e-9
    assert not command.kick


def test_our_kicker_waits_behind_the_ball_at_our_kickoff_without_kicking():
    kickoff = GameInfo(GameState.PRE_SET_PLAY, SetPlay.KICKOFF, True, "K")
    w = world(Vec2(-0.25, 0.0), Vec2(), game=kickoff)
    aim = Vec2(*roles.best_shot(w).target)
    spot = -(aim.normalized() * 0.25)
    command = role(roles.AttackerRole).tick(world(spot, Vec2(), heading=aim.angle, game=kickoff))
    assert not command.kick and command.velocity.length < 0.05


def test_a_free_kick_is_taken_gently_with_a_legal_kick():
    free = GameInfo(GameState.SET_PLAY, SetPlay.DIRECT_FREE_KICK, True, "F")
    ball = Vec2(0.5, 0.5)
    w = world(Vec2(0.0, 0.0), ball, game=free)
    aim = Vec2(*roles.best_shot(w).target)
    line = (aim - ball).normalized()
    command = role(roles.AttackerRole).tick(world(ball - line * 0.2, ball, heading=line.angle,
                                                  game=free))
    assert command.kick and command.velocity.length <= 0.8 + 1e-9
    assert command.kick_power / 15 * 10 + 1.34 * 0.8 <= 9.0


def test_an_indirect_free_kick_is_a_pass_with_a_message():
    free = GameInfo(GameState.SET_PLAY, SetPlay.INDIRECT_FREE_KICK, True, "I")
    ball, mate = Vec2(0.0, 0.0), Vec2(1.0, -1.0)
    line = (mate - ball).normalized()
    attacker = role(roles.AttackerRole)
    command = attacker.tick(world(ball - line * 0.2, ball, heading=line.angle, game=free,
                                  mates=[(5, mate)]))
    said = attacker.take_outbox()
    assert command.kick and [m.receiver for m in said] == [5]


def test_the_set_play_kicker_leaves_the_ball_alone_just_after_its_kick():
    free = GameInfo(GameState.SET_PLAY, SetPlay.DIRECT_FREE_KICK, True, "F")
    attacker = role(roles.AttackerRole)
    attacker.tick(world(Vec2(-0.3, 0.0), Vec2(), game=free, time_s=1.0))
    # the ball moved: "In play" since 1.05 s; it lies 0.2 m in front of the kicker
    after = GameInfo(GameState.IN_PLAY, since_s=1.05)
    command = attacker.tick(world(Vec2(-0.2, 0.0), Vec2(0.0, 0.0), game=after, time_s=1.1))
    assert not command.kick and command.velocity.x <= 0.0   # no second touch
    # still hands off 1 s later, as long as nobody else came to the ball ...
    assert not attacker.tick(world(Vec2(-0.2, 0.0), Vec2(), game=after, time_s=2.0)).kick
    # ... and free again once an opponent has been next to it (0.12 m < 0.15 m)
    touched = world(Vec2(-0.2, 0.0), Vec2(), game=after, time_s=2.1, theirs=[Vec2(0.0, 0.12)])
    attacker.tick(touched)
    assert attacker.tick(world(Vec2(-0.2, 0.0), Vec2(), game=after, time_s=2.2)).kick
    # ... or after HANDS_OFF_S (1.5 s) in any case
    other = role(roles.AttackerRole)
    other.tick(world(Vec2(-0.3, 0.0), Vec2(), game=free, time_s=1.0))
    assert not other.tick(world(Vec2(-0.2, 0.0), Vec2(), game=after, time_s=1.1)).kick
    assert not other.tick(world(Vec2(-0.2, 0.0), Vec2(), game=after, time_s=2.5)).kick
    assert other.tick(world(Vec2(-0.2, 0.0), Vec2(), game=after, time_s=2.6)).kick


def test_a_ball_getter_keeps_off_the_ball_just_after_our_free_kick():
    after = GameInfo(GameState.IN_PLAY, last_command="F", since_s=1.0)   # blue's free kick
    w = world(Vec2(-0.2, 0.0), Vec2(), game=after, time_s=1.5, theirs=[Vec2(0.5, 0.3)])
    assert not role(roles.BallGetterRole).tick(w).kick
    later = world(Vec2(-0.2, 0.0), Vec2(), game=after, time_s=3.0, theirs=[Vec2(0.5, 0.3)])
    assert role(roles.BallGetterRole).tick(later).kick


def test_at_their_penalty_the_goalkeeper_waits_on_its_line_and_the_others_behind():
    penalty = GameInfo(GameState.PRE_SET_PLAY, SetPlay.PENALTY, False, "p")
    ball = Vec2(GOAL_X + 0.45, 0.0)
    keeper = role(roles.GoalkeeperRole, 1).tick(
        World(1.0, Team.BLUE, Ball(ball), (Robot(1, Vec2(GOAL_X + 0.09, 0.0), 0.0),), (),
              FIELD, penalty))
    assert keeper.velocity.length < 1e-6
    other = role(roles.SupportRole).tick(world(Vec2(GOAL_X + 0.8, 0.3), ball, game=penalty))
    assert other.velocity.x > 0 and not other.kick   # back beyond the line 0.4 m behind


def test_at_our_penalty_the_others_stay_behind_the_ball():
    penalty = GameInfo(GameState.PRE_SET_PLAY, SetPlay.PENALTY, True, "P")
    ball = Vec2(-GOAL_X - 0.45, 0.0)
    command = role(roles.SupportRole).tick(world(Vec2(2.4, 0.9), ball, game=penalty))
    assert command.velocity.x < 0 and not command.kick


def test_halt_and_no_ball_are_safe():
    command = role(roles.AttackerRole).tick(world(Vec2(), None))
    assert isinstance(command, Command) and not command.kick
