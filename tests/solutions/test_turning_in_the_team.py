"""The turn exercise is a piece of the running team: the face_ball task every role uses turns by
the turning exercise's face_ball (solutions.turning, in the exercises team exercises.turning)."""

import math

from framework.client.checks import sample_worlds
from solutions import skills, turning


def test_the_face_ball_task_turns_at_the_rate_the_turning_exercise_gives(monkeypatch):
    calls = []

    def spy(robot_xy, heading_rad, ball_xy, **limits):
        calls.append((robot_xy, heading_rad, ball_xy, limits))
        return 1.25

    monkeypatch.setattr(turning, "face_ball", spy)
    world = next(w for w in sample_worlds() if w.ball is not None)
    me = world.our_robot(2)
    command = skills.face_ball(world, 2)
    assert command.omega_radps == 1.25
    assert calls == [((me.position.x, me.position.y), me.heading_rad,
                      (world.ball.position.x, world.ball.position.y),
                      {"gain_per_s": skills.TURN_GAIN_PER_S,
                       "max_rate_radps": skills.MAX_TURN_RADPS})]


def test_with_the_reference_turn_the_task_turns_the_short_way_to_the_ball():
    for world in sample_worlds():
        if world.ball is None:
            continue
        me = world.our_robot(3)
        error = math.remainder((world.ball.position - me.position).angle - me.heading_rad,
                               math.tau)
        omega = skills.face_ball(world, 3).omega_radps
        assert math.isclose(omega, max(-6.0, min(6.0, 4.0 * error)), abs_tol=1e-9)
