"""The baseline's two roles: a ball chaser and a goalkeeper that follows the ball's y.

Deliberately simple and deterministic (no randomness, no memory): a yardstick, not a rival.
Uses only ``framework.student``. Frame: ours, we attack +x. Its measured strength (against the
reference team, 20 seeded matches with sides swapped) is what ``kickoff tournament`` measures.
"""

from __future__ import annotations

from framework.student import Command, GameState, Role, Vec2, World, angle_difference

SPEED_MPS = 1.5
STOP_SPEED_MPS = 1.0
KEEP_AWAY_M = 0.65
KICK_POWER = 10
"""6.7 m/s off a robot at rest; with the chaser's 1.5 m/s run-up the ball leaves at about
8.7 m/s, under the referee's 10 m/s (a full-power kick would be a foul every time)."""


def _drive(world: World, number: int, target: Vec2, face_rad: float, speed_mps: float,
           kick: bool = False) -> Command:
    me = world.our_robot(number)
    if me is None:  # not seen: a role's tick does not run then
        return Command.stop()
    error = target - me.position
    velocity = error * 3.0
    if velocity.length > speed_mps:
        velocity = velocity.normalized() * speed_mps
    turn = angle_difference(face_rad, me.heading_rad)
    return Command(velocity, max(-5.0, min(5.0, 4.0 * turn)), kick=kick,
                   kick_power=KICK_POWER if kick else 0)


class Chaser(Role):
    """Runs at the ball, kicker armed, facing the opponent's goal. Keeps away in stops."""

    def tick(self, world: World) -> Command:
        me = self.me(world)
        if world.ball is None:
            return Command.stop()
        ball = world.ball.position
        state = world.game.state
        if state is not GameState.IN_PLAY and not (state is GameState.SET_PLAY
                                                   and world.game.set_play_ours):
            away = me.position - ball
            # At a kick-off (Pre set play) every robot must be in its own half: one that is
            # not walks back even if it is far enough from the ball.
            outside_half = state is GameState.PRE_SET_PLAY and me.position.x > -0.15
            if away.length >= KEEP_AWAY_M and not outside_half:
                return Command.stop()
            if away.length < 1e-6:
                away = Vec2(-1.0, 0.0)
            spot = ball + away.normalized() * (KEEP_AWAY_M + 0.1)
            if state is GameState.PRE_SET_PLAY:
                spot = Vec2(min(spot.x, -0.2), spot.y)  # our half for kick-offs
            return _drive(world, self.number, spot, me.heading_rad, STOP_SPEED_MPS)
        goal = world.their_goal
        shot = (goal - ball).normalized()
        behind = ball - shot * 0.1
        return _drive(world, self.number, behind + shot * 0.15, shot.angle, SPEED_MPS,
                      kick=True)


class LineKeeper(Role):
    """Stands on our goal line at the ball's y (within the goal), facing the field."""

    def tick(self, world: World) -> Command:
        if world.ball is None:
            return Command.stop()
        half = world.field.goal_width_m / 2 - 0.06
        y = max(-half, min(half, world.ball.position.y))
        spot = Vec2(world.our_goal.x + 0.12, y)
        if world.game.state is not GameState.IN_PLAY:
            if spot.distance_to(world.ball.position) < KEEP_AWAY_M:
                return Command.stop()
            return _drive(world, self.number, spot, 0.0, STOP_SPEED_MPS)
        return _drive(world, self.number, spot, 0.0, SPEED_MPS)


__all__ = ["Chaser", "LineKeeper"]
