"""Hidden checks of the turn-to-the-ball exercise: seeded random cases against an independent
formula (the error as atan2(sin, cos) of the angle difference), and edge cases."""

from __future__ import annotations

import math

from framework.grading.checks import Check, Verdict, close, real
from framework.grading.public.turn import turn_drawing


def expected_omega(robot, heading, ball, gain, limit, tolerance) -> float:
    dx, dy = ball[0] - robot[0], ball[1] - robot[1]
    if math.hypot(dx, dy) < 1e-3:
        return 0.0
    diff = math.atan2(dy, dx) - heading
    error = math.atan2(math.sin(diff), math.cos(diff))
    if abs(error) <= tolerance:
        return 0.0
    return max(-limit, min(limit, gain * error))


def random_turns(ctx) -> Verdict:
    for _ in range(25):
        robot = (float(ctx.rng.uniform(-4, 4)), float(ctx.rng.uniform(-3, 3)))
        ball = (float(ctx.rng.uniform(-4, 4)), float(ctx.rng.uniform(-3, 3)))
        heading = float(ctx.rng.uniform(-15, 15))
        gain = float(ctx.rng.uniform(0.5, 8.0))
        limit = float(ctx.rng.uniform(0.5, 10.0))
        tolerance = float(ctx.rng.choice([0.0, ctx.rng.uniform(0.0, 0.3)]))
        expected = expected_omega(robot, heading, ball, gain, limit, tolerance)
        got = real(ctx.call("face_ball", robot, heading, ball, gain, limit, tolerance),
                   "face_ball")
        if not close(got, expected, 1e-7):
            return Verdict(False, f"robot {robot}, heading {heading:.4f} rad, ball {ball}, "
                                  f"K = {gain:.3f}, limit {limit:.3f}, tolerance "
                                  f"{tolerance:.3f}: you returned {got:.6f}, expected "
                                  f"{expected:.6f}",
                           turn_drawing(robot, heading, ball, got, "a failed random case"))
    return Verdict(True, "25 random situations (headings up to +-15 rad, random K and limits)")


def ball_at_centre(ctx) -> Verdict:
    got = real(ctx.call("face_ball", (1.0, 2.0), 0.7, (1.0002, 2.0)), "face_ball")
    return Verdict(got == 0.0, f"a ball 0.2 mm from the robot's centre has no bearing: expected "
                               f"0.0, got {got!r}")


def facing_already(ctx) -> Verdict:
    # Heading 2 pi + 0.3 facing a ball at bearing 0.3: the error is 0 after wrapping.
    ball = (math.cos(0.3), math.sin(0.3))
    got = real(ctx.call("face_ball", (0.0, 0.0), 2 * math.pi + 0.3, ball), "face_ball")
    return Verdict(close(got, 0.0, 1e-9), f"heading 2 pi + 0.3 already faces a ball at bearing "
                                          f"0.3: expected 0, got {got!r}")


def bad_parameters(ctx) -> Verdict:
    for args, what in ((((0, 0), 0.0, (1, 0), 0.0, 6.0, 0.0), "K = 0"),
                       (((0, 0), 0.0, (1, 0), 4.0, -1.0, 0.0), "a negative limit"),
                       (((0, 0), math.nan, (1, 0)), "a NaN heading")):
        raised = ctx.raises("face_ball", *args)
        if raised != "ValueError":
            return Verdict(False, f"{what} must raise ValueError; got {raised or 'no exception'}")
    return Verdict(True, "bad parameters raise ValueError")


CHECKS = (
    Check("hidden_random", "random situations", 4, random_turns),
    Check("hidden_centre", "ball at the robot's centre", 1, ball_at_centre),
    Check("hidden_facing", "already facing, heading beyond 2 pi", 1, facing_already),
    Check("hidden_parameters", "bad parameters rejected", 1, bad_parameters),
)
