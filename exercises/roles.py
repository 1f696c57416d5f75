# Your exercise: write your code where it says YOUR CODE HERE; the rest is given.
"""The reference team's roles (paper Table 3) and the goalkeeper, built on the paper's algorithms.

Every field role obeys the game layer first (:func:`exercises.set_plays.referee_command`: keep
0.65 m from the ball and walk while the ball is dead or the other team has a set play, take the
positions of kick-offs and penalties), and only then plays. In "In play" each role does what
Table 3 says, with the tasks of :mod:`exercises.skills`:

====  ==========================================================================================
AT1   shoots at the goal point with the highest value of safety (Eq. 16); passes with
      ``(say (pass ...))`` when a teammate's course is much safer; kicks a ball rolling towards
      it on with the reflective kick (Eq. 15)
AT2   stands diagonally ahead of the ball, where the course from the ball is safest (Eq. 16);
      reflective kick at the goal when the ball comes
BG    takes the ball the opponent has: goes round to the goal side of the ball and clears it
      up the field at the safest goal point
PC    stands on the course between the ball and the opponent most likely to receive a pass
PW1,  wait for a pass on the left (+y) and right wing of their half, at the spot whose course
PW2   from the ball is safest (Eq. 16); go where a teammate's ``(pass ...)`` says; reflective
      kick at the goal when the ball comes
GD    placed by the value of danger (Eqs. 17-20, Fig. 19): the selected shoot lines, the m
      highest, crossed with the line 90 mm outside our defense area, the nearest GD to each
GK    on the bisector of the goal mouth seen from the ball (``danger.goalkeeper_position``), on
      the ball's course when it comes at our goal; clears a slow ball in or next to (0.3 m)
      our defense area -- field players leave that ball alone
====  ==========================================================================================

Every robot moves with the path planner of Fig. 16 (:func:`exercises.skills.go_to`), with the
other robots and both defense areas as obstacles, so field players never enter a defense area
(at most one defender -- the goalkeeper -- in ours; no attacker touches the ball in theirs);
near an area they brake early, turn slowly, and back out of its clearance band when pushed
(:func:`exercises.skills.brake_before_defense_areas`).

Frame: ours, as always: we attack +x (see framework.student).

The team exercise (``exercises/roles.py``, docs/start.md): the parts marked ``YOUR CODE
HERE`` are yours -- where each role stands (``home``) and what it does in play (``play``; the
goalkeeper's place and clearance in its ``tick``), the shared decisions ``receive`` (the
reflective kick) and ``shoot_or_pass``, and how our kicker takes our set plays (``set_play``;
``set_plays.take_set_play`` is ready to use). Given, and keeping even the stub within the
rules: the game layer first in ``tick`` (stop distance, kick-off and penalty places), the
kicker keeping off the ball after a set play it took (no double touch), and the tasks of
``skills.py``. The stub's field robots stand still facing the ball and its goalkeeper stands
in the middle of the goal: a legal match, and a poor one.
"""

from __future__ import annotations

import math

from framework.student import Command, GameState, Role, SetPlay, Team, Vec2, World
from exercises.danger import goalkeeper_position, owner_of_ball, place_defenders
from exercises.safety import value_of_safety
from exercises.set_plays import KEEP_AWAY_M, keep_away, referee_command, take_set_play
from exercises.skills import (
    PLAY_SPEED_MPS,
    STOP_SPEED_MPS,
    GoTo,
    Kick,
    ReflectiveKick,
    ball_coming_to,
    ball_position,
    best_pass,
    best_shot,
    face_ball,
    go_to,
    goalkeepers_ball,
    is_lined_up,
    kick_ball,
    off_ball_spot,
    power_for_speed,
    reflective_kick,
)

# --- tunables (one place) --------------------------------------------------------------------

SHOT_POWER = 11
"""Kick power of a shot in play (lowered by safe_kick_power when the robot is fast)."""
CLEAR_POWER = 10
"""Kick power of a clearance (BG, GD, GK)."""
REFLECT_POWER = 6
"""Kick power of a reflective kick: Eq. 15's a = 6 / 15 x 10 m/s = 4 m/s."""
SAFE_SHOT = 0.25
"""A shot whose value of safety (Eq. 16) is at least this is taken without looking further."""
PASS_GAIN = 3.0
"""Pass instead of shooting when the pass's value of safety is this many times the shot's."""
PASS_SPEED_MPS = 4.0
"""Speed of a pass in play (m/s)."""
HANDS_OFF_S = 1.5
"""After a set play it took, the kicker leaves the ball alone until another robot has been next
to the ball (``TOUCH_M``), or this long (s): a second touch first is a "double touch"."""
TOUCH_M = 0.15
"""A robot this close to the ball (centre to centre, m) may have touched it."""
GOALKEEPER_CLEAR_SPEED_MPS = 0.8
"""The goalkeeper comes out to clear a ball in our defense area slower than this (m/s)."""


def attack_ball(world: World, number: int, params: Kick) -> Command:
    """Kick the ball at ``params.aim`` (the task :func:`exercises.skills.kick_ball`)."""
    return kick_ball(world, number, params)


def in_their_defense_area(world: World, point: Vec2, margin_m: float = 0.05) -> bool:
    """True if ``point`` is in their defense area or within ``margin_m`` of it (m)."""
    field = world.field
    return (field.in_defense_area(point.x, point.y, positive_side=True)
            or field.in_defense_area(point.x + margin_m, point.y, positive_side=True))


# --- roles --------------------------------------------------------------------------------------

class _FieldRole(Role):
    """Shared plumbing: the game state first, then the role's own play."""

    kicker = False

    def __init__(self, number, rng) -> None:
        super().__init__(number, rng)
        self._announced_s = -math.inf   # when this role last said (pass ...)

    def home(self, world: World) -> Vec2:
        """Where this role stands when it is not playing the ball (m)."""
        return Vec2(-1.0, 0.0)

    def play(self, world: World) -> Command:
        """The role's behaviour in "In play" (the ball is seen)."""
        raise NotImplementedError

    def tick(self, world: World) -> Command:
        command = referee_command(world, self.number, self.home(world), self.kicker)
        if command is not None:
            return command
        if world.ball is None:
            return face_ball(world, self.number)
        if world.game.state is GameState.SET_PLAY:
            return self.set_play(world)
        return self.play(world)

    def set_play(self, world: World) -> Command:
        """Our set play, for the kicker (the referee's "Set play" state, ours)."""
        # YOUR CODE HERE
        return face_ball(world, self.number)

    def face(self, world: World) -> float:
        """The heading that faces the ball (rad)."""
        return (ball_position(world) - self.me(world).position).angle

    def wait_at(self, world: World, spot: Vec2) -> Command:
        """Stand at ``spot`` facing the ball."""
        return go_to(world, self.number, GoTo(spot, self.face(world)))

    def receive(self, world: World) -> Command | None:
        """The reflective kick at the safest goal point (Eq. 15, Eq. 16) if the ball rolls
        towards us, else None."""
        # YOUR CODE HERE
        return None

    def shoot_or_pass(self, world: World) -> Command:
        """Shoot at the safest goal point (Eq. 16), or pass to a much safer teammate.

        The pass is announced with ``(say (pass ...))`` (:meth:`Role.say_pass`) once, when the
        robot lines up for the kick, so the receiver comes to wait for it.
        """
        # YOUR CODE HERE
        return face_ball(world, self.number)

    def ready_to_announce(self, world: World) -> bool:
        """True at most once a second: a pass is announced once, not every frame."""
        if world.time_s - self._announced_s < 1.0:
            return False
        self._announced_s = world.time_s
        return True

    def ball_is_playable(self, world: World) -> bool:
        """False when the ball is in their defense area (or next to it) or is the goalkeeper's
        (in ours or within ``KEEPER_BALL_M`` of it, :func:`exercises.skills.goalkeepers_ball`):
        field players stay out."""
        ball = ball_position(world)
        return not (in_their_defense_area(world, ball) or goalkeepers_ball(world))


class AttackerRole(_FieldRole):
    """AT1, Attacker1: "to attack the opponent team's goal positively" (Table 3).

    Shoots at the goal point with the highest value of safety (Eq. 16) or passes to a much
    safer teammate; a ball rolling towards it is kicked on with the reflective kick (Eq. 15).
    AT1 is also our kicker in set plays (the role layer ranks the robot nearest to the ball
    first); after a set play it took, it keeps off the ball until another robot has been next
    to it (at most ``HANDS_OFF_S``), so that it never touches it twice in a row.
    """

    kicker = True

    def __init__(self, number, rng) -> None:
        super().__init__(number, rng)
        self._set_play_seen_s = -math.inf
        self._hands_off_until_s = -math.inf

    def home(self, world: World) -> Vec2:
        if world.ball is None:
            return Vec2(-0.3, 0.0)
        return world.ball.position - Vec2(0.3, 0.0)

    def set_play(self, world: World) -> Command:
        self._set_play_seen_s = world.time_s
        # YOUR CODE HERE
        return face_ball(world, self.number)

    def play(self, world: World) -> Command:
        if world.time_s - self._set_play_seen_s < 0.3:  # the set play we took just ended
            self._hands_off_until_s = world.game.since_s + HANDS_OFF_S
            self._set_play_seen_s = -math.inf
        if world.time_s < self._hands_off_until_s and someone_else_at_ball(world, self.number):
            self._hands_off_until_s = -math.inf
        if world.time_s < self._hands_off_until_s:
            return stand_off(world, self.number)
        # YOUR CODE HERE
        return face_ball(world, self.number)


def someone_else_at_ball(world: World, number: int) -> bool:
    """True if a robot other than ``number`` (either team) is within ``TOUCH_M`` of the ball."""
    ball = ball_position(world)
    return any(r.position.distance_to(ball) <= TOUCH_M for r in world.their_robots) or any(
        r.position.distance_to(ball) <= TOUCH_M for r in world.our_robots if r.number != number)


def stand_off(world: World, number: int) -> Command:
    """Keep 0.35 m from the ball, facing it (a robot that must not touch it now)."""
    me = world.our_robot(number)
    assert me is not None  # a role runs only while its robot is seen
    ball = ball_position(world)
    return go_to(world, number, GoTo(keep_away(me.position, ball, 0.35),
                                     (ball - me.position).angle, avoid_ball_m=0.3))


def just_after_our_free_kick(world: World) -> bool:
    """True in the first moments of "In play" that followed a free kick of ours (the game
    layer keeps the referee's character: upper case for blue, lower case for yellow)."""
    ours = "FI" if world.team is Team.BLUE else "fi"
    return (world.game.last_command != "" and world.game.last_command in ours
            and world.time_s - world.game.since_s < 1.5)


class BallGetterRole(_FieldRole):
    """BG, BallGetter: "to take the ball which the opponent has" (Table 3).

    Goes round to the goal side of the ball (the staging point of the kick lies between the
    ball and our goal when the aim is theirs) and clears it towards the safest goal point.
    """

    kicker = True

    def home(self, world: World) -> Vec2:
        if world.ball is None:
            return Vec2(-0.5, 0.0)
        return (world.ball.position + world.our_goal) * 0.5

    def play(self, world: World) -> Command:
        # YOUR CODE HERE
        # The kicker of our free kick may become BG when an opponent comes near; it has no
        # memory of the kick (that lives in the AT1 object), so: hands off for a moment.
        if just_after_our_free_kick(world) and not someone_else_at_ball(world, self.number):
            return stand_off(world, self.number)
        # YOUR CODE HERE
        return face_ball(world, self.number)


class SupportRole(_FieldRole):
    """AT2, Attacker2: "to assist Attacker1" (Table 3).

    Stands diagonally ahead of the ball on the side with the safer course from the ball
    (Eq. 16), facing it; a ball that rolls towards it gets the reflective kick (Eq. 15).
    """

    def home(self, world: World) -> Vec2:
        # YOUR CODE HERE
        return super().home(world)

    def play(self, world: World) -> Command:
        # YOUR CODE HERE
        return face_ball(world, self.number)


class PassCutterRole(_FieldRole):
    """PC, PassCutter: "to interfere with the pass between opponents" (Table 3).

    Stands on the course from the ball to the opponent most likely to receive (the one nearest
    to our goal, the ball owner excepted), 40 % of the way from the receiver to the ball.
    """

    def home(self, world: World) -> Vec2:
        # YOUR CODE HERE
        return super().home(world)

    def play(self, world: World) -> Command:
        # YOUR CODE HERE
        return face_ball(world, self.number)


class PassWaiterRole(_FieldRole):
    """PW1, PassWaiter1: "to wait for the pass from friends" (Table 3), on the left (+y).

    Waits in their half at the spot whose course from the ball is safest (Eq. 16) among a few
    on its wing; when a teammate announces a pass to it, it goes where the message says; a ball
    rolling towards it is kicked on at the goal (reflective kick, Eq. 15).
    """

    side = 1.0

    def home(self, world: World) -> Vec2:
        # YOUR CODE HERE
        return super().home(world)

    def play(self, world: World) -> Command:
        # YOUR CODE HERE
        return face_ball(world, self.number)


class PassWaiter2Role(PassWaiterRole):
    """PW2, PassWaiter2: like PW1, on the right wing (-y)."""

    side = -1.0


class GoalDefenderRole(_FieldRole):
    """GD, GoalDefender: "to defend the goal outside of the penalty area" (Table 3).

    Placed by the value of danger (section 6.3, Eqs. 17-20, Fig. 19,
    :func:`exercises.danger.place_defenders`): the defenders are every teammate that announced
    the role GD (``world.roles``) and this robot; each computes the same placement and goes to
    its own place. A ball close in front of it is cleared up the field.
    """

    def defenders(self, world: World) -> list[int]:
        """RoboNums of our GDs, this robot included, in order."""
        seen = {r.number for r in world.our_robots}
        numbers = {n for n, symbol in world.roles if symbol == "GD" and n in seen}
        return sorted(numbers | {self.number})

    def home(self, world: World) -> Vec2:
        # YOUR CODE HERE
        return super().home(world)

    def play(self, world: World) -> Command:
        # YOUR CODE HERE
        return face_ball(world, self.number)


class GoalkeeperRole(Role):
    """GK: keeps the goal (the paper improved its goalkeeper without saying how; our rule).

    Stands on the bisector of the goal mouth seen from the ball
    (:func:`exercises.danger.goalkeeper_position`); when the ball rolls towards our goal it
    moves onto the ball's course instead; it comes out to clear a slow ball lying in our
    defense area or within 0.3 m of it (:func:`exercises.skills.goalkeepers_ball`: the field
    players leave that ball alone, a crowd at the edge of our area gives penalties). Outside
    "In play" it keeps the stop distance from the ball, except at their penalty, where it
    waits on the goal line.
    """

    def tick(self, world: World) -> Command:
        field = world.field
        game = world.game
        if world.ball is None:
            return go_to(world, self.number, GoTo(world.our_goal + Vec2(0.12, 0.0), 0.0,
                                                  STOP_SPEED_MPS, field_player=False))
        ball, velocity = world.ball.position, world.ball.velocity
        in_play = game.state is GameState.IN_PLAY
        # YOUR CODE HERE
        spot, heading = world.our_goal + Vec2(0.12, 0.0), 0.0
        if game.set_play is SetPlay.PENALTY and game.set_play_ours is False:
            spot = Vec2(world.our_goal.x + 0.09, spot.y)   # on the goal line until the kick
        elif not in_play and not game.our_set_play:
            spot = keep_away(spot, ball, KEEP_AWAY_M)        # the stop distance holds for us
        speed = PLAY_SPEED_MPS + 0.5 if in_play else STOP_SPEED_MPS
        return go_to(world, self.number, GoTo(spot, heading, speed, field_player=False))


__all__ = ["AttackerRole", "BallGetterRole", "GoalDefenderRole", "GoalkeeperRole",
           "PassCutterRole", "PassWaiter2Role", "PassWaiterRole", "SupportRole", "attack_ball",
           "face_ball", "go_to"]
