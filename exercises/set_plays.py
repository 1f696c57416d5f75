# Given: this file works as it is; read it, use it, change it if you need to.
"""The game layer's behaviour (paper section 6.1, Fig. 14): what a robot does outside "In play".

:func:`referee_command` is called first by every field role; it returns the command the game
state asks for, or None when the role may play (in "In play", and for the kicker of our own set
play, who then takes it with :func:`take_set_play`).

=========================  ====================================================================
situation                  what the robots do
=========================  ====================================================================
Halt                       (the runtime stops the robot without asking the role)
Out of play (STOP)         keep 0.65 m from the ball (the rules: 0.5 m), at most 1.2 m/s
                           (the rules: 1.5 m/s), walking round the ball, not through it
kick-off, ours             the kicker waits 0.25 m behind the ball on the line to the best goal
                           point; the others in our half, outside the centre circle
kick-off, theirs           everybody in our half, 0.65 m from the ball
penalty, ours              the kicker behind the ball; the others 0.6 m behind the penalty mark
                           (the rules: 0.4 m)
penalty, theirs            the others 0.6 m farther from our goal than the mark; the
                           goalkeeper on its goal line
free kick, ours            the kicker kicks: direct -- shot at the safest goal point (Eq. 16);
                           indirect -- a pass to the safest teammate (Eq. 16) with
                           ``(say (pass ...))``; the others stand at their places, 0.65 m away
free kick, theirs          keep 0.65 m from the ball
=========================  ====================================================================

The kicker touches the ball once, with the kicker armed (:func:`exercises.skills.kick_ball`
drives round the ball to its staging point, never into it), and the role keeps off the ball for
a moment after a set play it took (:class:`exercises.roles.AttackerRole`): a second touch
before another robot's is the referee's "double touch".
"""

from __future__ import annotations

from typing import Protocol

from framework.student import Command, GameState, SetPlay, Vec2, World
from exercises.skills import GENTLE_APPROACH_SPEED_MPS as GENTLE
from exercises.skills import (
    STAGING_M,
    STOP_SPEED_MPS,
    GoTo,
    Kick,
    ball_position,
    best_pass,
    best_shot,
    go_to,
    kick_ball,
    power_for_speed,
)

KEEP_AWAY_M = 0.65
"""Distance kept from the ball when the rules ask for 0.5 m (a margin for noise and braking)."""
PENALTY_MARK_M = 0.45
"""The penalty mark's distance from the goal centre (m; Law 14 of the 2010 rules)."""
PENALTY_BEHIND_M = 0.6
"""Non-kickers stand this far behind the mark at a penalty (m; the rules: 0.4 m)."""
OWN_HALF_X_M = -0.15
"""At a kick-off everybody stays at x <= this (our half, with a margin; m)."""
SHOT_POWER = 11
"""Kick power of a set-play shot (7.3 m/s before the approach's share; see safe_kick_power)."""
PASS_SPEED_MPS = 4.0
"""Speed of a pass (m/s); the paper's Table 4 assumes 5 m/s for an opponent's pass."""


def keep_away(point: Vec2, ball: Vec2, distance_m: float = KEEP_AWAY_M) -> Vec2:
    """``point`` pushed radially out of the circle of ``distance_m`` round the ball."""
    offset = point - ball
    if offset.length >= distance_m:
        return point
    if offset.length < 1e-6:
        offset = Vec2(-1.0, 0.0)
    return ball + offset.normalized() * distance_m


KICKOFF_FORMATION = (Vec2(-0.7, 1.1), Vec2(-0.7, -1.1), Vec2(-1.7, 0.45), Vec2(-1.7, -0.45),
                     Vec2(-1.1, 0.0))
"""Where the robots that do not kick stand at a kick-off (m), RoboNum 2, 3, ...: all in our half and
at least 0.8 m from the ball, so the kicker (the robot nearest to the ball) stays the nearest
and the role layer does not swap roles while the robots walk to their places."""


def kickoff_spot(world: World, number: int) -> Vec2:
    """This robot's place at a kick-off (:data:`KICKOFF_FORMATION`, by RoboNum)."""
    return KICKOFF_FORMATION[(number - 2) % len(KICKOFF_FORMATION)]


def penalty_spot(world: World, number: int) -> Vec2:
    """This robot's place at a penalty: ``PENALTY_BEHIND_M`` behind the penalty mark (farther
    from the goal under attack), spread across the field by RoboNum. Measured from the mark,
    not from the ball: the referee judges the line from the mark, wherever the ball lies."""
    half = world.field.half_length_m
    if world.game.set_play_ours:
        x = half - PENALTY_MARK_M - PENALTY_BEHIND_M - 0.1
    else:
        x = -half + PENALTY_MARK_M + PENALTY_BEHIND_M + 0.1
    return Vec2(x, 0.45 * (number - 3))


def kicker_wait(world: World, number: int) -> Command:
    """Our kicker before the start: ``STAGING_M`` behind the ball on the line to the best goal
    point (Eq. 16), facing it, walking round the ball."""
    ball = ball_position(world)
    aim = Vec2(*best_shot(world).target)
    line = (aim - ball).normalized()
    spot = ball - line * STAGING_M
    if world.game.set_play is SetPlay.KICKOFF:
        spot = Vec2(min(spot.x, OWN_HALF_X_M), spot.y)
    return go_to(world, number, GoTo(spot, line.angle, STOP_SPEED_MPS, avoid_ball_m=0.2))


class PassAnnouncer(Protocol):
    """What :func:`take_set_play` needs of the kicker's role to announce a pass: the
    :class:`Role`'s ``say_pass`` and a ``ready_to_announce`` (the field roles of
    :mod:`exercises.roles` have both)."""

    def say_pass(self, receiver: int, wait_at: Vec2, target: Vec2,
                 wait_s: float = 3.0) -> None: ...

    def ready_to_announce(self, world: World) -> bool: ...


def take_set_play(world: World, number: int, role: PassAnnouncer | None) -> Command:
    """Our kicker takes the set play (``world.game.state`` is "Set play" and it is ours).

    Kick-off, penalty and direct free kick: a shot at the goal point with the highest value of
    safety (Eq. 16). Indirect free kick (a goal straight from it does not count): a pass to the
    teammate with the safest course, announced with ``role.say_pass`` so the receiver waits;
    with no teammate ahead to pass to, a shot all the same (a touch on the way by any robot,
    their goalkeeper too, makes it count).

    Args:
        world: the world.
        number: the kicker's RoboNum.
        role: the kicker's role object, which says the pass (it has ``say_pass`` and
            ``ready_to_announce``); None takes the kick without announcing anything.
    """
    ball = ball_position(world)
    if world.game.set_play is SetPlay.INDIRECT_FREE_KICK:
        receiver = best_pass(world, number)
        if receiver is not None:
            mate = world.our_robot(receiver[0])
            if mate is not None:
                distance = mate.position.distance_to(ball)
                power = power_for_speed(min(PASS_SPEED_MPS, 1.5 + distance))
                if role is not None and role.ready_to_announce(world):
                    role.say_pass(receiver[0], mate.position, mate.position, wait_s=3.0)
                return kick_ball(world, number, Kick(mate.position, power,
                                                     approach_speed_mps=GENTLE))
    aim = Vec2(*best_shot(world).target)
    return kick_ball(world, number, Kick(aim, SHOT_POWER, approach_speed_mps=GENTLE))


def referee_command(world: World, number: int, home: Vec2, kicker: bool) -> Command | None:
    """The command the game state asks for, or None ("In play", or our kicker's set play).

    Args:
        world: the world.
        number: this robot's RoboNum.
        home: where this robot's role would like to stand (m); unused by the reference team's
            set plays (see the comment on STOP), kept for roles that want it.
        kicker: True for the robot that takes our set plays (AT1: the nearest to the ball, as
            the role layer ranks robots outside "In play").
    """
    game = world.game
    me = world.our_robot(number)
    if game.state is GameState.IN_PLAY or me is None:
        return None
    ball = world.ball.position if world.ball is not None else Vec2()
    face = (ball - me.position).angle
    if game.state is GameState.SET_PLAY and game.set_play_ours and kicker:
        return None  # the role takes it (take_set_play)
    if world.ball is not None and kicker and game.set_play_ours and game.set_play in (
            SetPlay.KICKOFF, SetPlay.PENALTY):
        return kicker_wait(world, number)
    if game.set_play is SetPlay.KICKOFF:
        return go_to(world, number, GoTo(kickoff_spot(world, number), face, STOP_SPEED_MPS,
                                         avoid_ball_m=KEEP_AWAY_M))
    if game.set_play is SetPlay.PENALTY:
        return go_to(world, number, GoTo(penalty_spot(world, number), face, STOP_SPEED_MPS,
                                         avoid_ball_m=KEEP_AWAY_M))
    # STOP and free kicks (theirs, and ours for everybody but the kicker): stay where we are,
    # out of the circle round the ball, slowly. (Walking to the role's place instead makes
    # robots at similar distances from the ball swap ranks, and so roles, and chase each
    # other's places.)
    spot = keep_away(me.position, ball)
    return go_to(world, number, GoTo(spot, face, STOP_SPEED_MPS, avoid_ball_m=KEEP_AWAY_M))


__all__ = ["KEEP_AWAY_M", "KICKOFF_FORMATION", "keep_away", "kickoff_spot", "kicker_wait",
           "penalty_spot", "referee_command", "take_set_play"]
