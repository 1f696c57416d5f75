"""Public checks of the turn-to-the-ball exercise (section 6.1, task layer), worked by hand.

The controller: omega = clamp(K * wrap(psi - theta), -omega_max, omega_max), K = 4 /s,
omega_max = 6 rad/s, wrap into (-pi, pi] (docs/algorithms/turn-to-ball.md).
"""

from __future__ import annotations

import math

from framework.grading.checks import Check, Drawing, Verdict, close, real

K, OMEGA_MAX = 4.0, 6.0


def turn_drawing(robot, heading, ball, omega, title) -> Drawing:
    """The robot, its front direction, the ball, and where omega would turn it in 0.25 s."""
    segments = [(tuple(robot), (robot[0] + 0.4 * math.cos(heading),
                                robot[1] + 0.4 * math.sin(heading)), "front (theta)", "black"),
                (tuple(robot), tuple(ball), "to the ball (psi)", "tab:green")]
    if omega is not None and math.isfinite(omega):
        after = heading + 0.25 * omega
        segments.append((tuple(robot), (robot[0] + 0.3 * math.cos(after),
                                        robot[1] + 0.3 * math.sin(after)),
                         "front after 0.25 s at your omega", "tab:red"))
    return Drawing(title, tuple(segments), ((tuple(robot), "robot", "black"),
                                            (tuple(ball), "ball", "tab:orange")))


def bearing_by_hand(ctx) -> Verdict:
    got = ctx.call("bearing", (1.0, 1.0), (1.0, 3.0))
    if got is None or not close(real(got, "bearing((1, 1), (1, 3))"), math.pi / 2, 1e-9):
        return Verdict(False, f"bearing((1, 1), (1, 3)) returned {got}; the ball is straight "
                              f"up (+y): pi/2")
    got = ctx.call("bearing", (0.0, 0.0), (0.0, 0.0005))
    if got is not None:
        return Verdict(False, f"bearing((0, 0), (0, 0.0005)) returned {got!r}; a ball 0.5 mm "
                              f"from the centre has no bearing: None")
    return Verdict(True, "bearing: (1,1) -> (1,3) is pi/2; a ball 0.5 mm away has none")


def proportional_by_hand(ctx) -> Verdict:
    # Heading 0, ball at (2, 0.2): psi = atan(0.1) = 0.0996687, omega = 4 * psi = 0.398675.
    robot, ball = (0.0, 0.0), (2.0, 0.2)
    got = real(ctx.call("face_ball", robot, 0.0, ball), "face_ball")
    drawing = turn_drawing(robot, 0.0, ball, got, f"your omega = {got:.4f} rad/s")
    if close(got, 0.3986746, 1e-6):
        return Verdict(True, "omega = 4 * atan(0.1) = 0.39867 rad/s", drawing)
    return Verdict(False, f"face_ball((0,0), 0, (2, 0.2)) returned {got:.6f}; by hand "
                          f"K * atan2(0.2, 2) = 4 * 0.0996687 = 0.398675 rad/s", drawing)


def limited_by_hand(ctx) -> Verdict:
    # Heading 0, ball straight to the left: e = pi/2, K e = 6.283 > 6: the limit, +6.
    # Heading 0, ball at (1, -1): e = -pi/4, K e = -3.1416 (within the limit).
    first = real(ctx.call("face_ball", (0.0, 0.0), 0.0, (0.0, 1.0)), "face_ball")
    second = real(ctx.call("face_ball", (0.0, 0.0), 0.0, (1.0, -1.0)), "face_ball")
    drawing = turn_drawing((0.0, 0.0), 0.0, (0.0, 1.0), first, f"your omega = {first:.3f}")
    if close(first, 6.0, 1e-9) and close(second, -math.pi, 1e-9):
        return Verdict(True, "a quarter turn is limited to 6 rad/s; an eighth the other way "
                             "gives -pi rad/s", drawing)
    return Verdict(False, f"for a ball to the left (e = pi/2) you returned {first:.4f} "
                          f"(expected the limit 6.0: 4 * pi/2 = 6.28 > 6); for a ball at "
                          f"(1, -1) {second:.4f} (expected 4 * -pi/4 = -3.1416)", drawing)


def short_way_by_hand(ctx) -> Verdict:
    # Heading 3.0 rad, ball at (-1, -0.1): psi = atan2(-0.1, -1) = -3.041924. psi - theta =
    # -6.041924, wrapped +2 pi: 0.241261 (turn left, the short way), omega = 0.965045.
    robot, ball = (0.0, 0.0), (-1.0, -0.1)
    got = real(ctx.call("face_ball", robot, 3.0, ball), "face_ball")
    drawing = turn_drawing(robot, 3.0, ball, got, f"your omega = {got:.4f} rad/s")
    if close(got, 0.9650452, 1e-6):
        return Verdict(True, "across the +-pi seam the robot turns the short way: 0.96505 "
                             "rad/s", drawing)
    return Verdict(False, f"face_ball((0,0), 3.0, (-1, -0.1)) returned {got:.6f}; psi - theta "
                          f"= -6.0419 wraps to +0.241261, so omega = 4 * 0.241261 = 0.965045 "
                          f"(turn left, not the long way right)", drawing)


def tolerance_by_hand(ctx) -> Verdict:
    # Heading 0.05, ball along +x: e = -0.05, within tolerance 0.1: 0. Tolerance 0.01: -0.2.
    inside = real(ctx.call("face_ball", (0.0, 0.0), 0.05, (1.0, 0.0), 4.0, 6.0, 0.1),
                  "face_ball")
    outside = real(ctx.call("face_ball", (0.0, 0.0), 0.05, (1.0, 0.0), 4.0, 6.0, 0.01),
                   "face_ball")
    if inside == 0.0 and close(outside, -0.2, 1e-9):
        return Verdict(True, "|e| = 0.05 within a tolerance of 0.1 gives 0; of 0.01 gives -0.2")
    return Verdict(False, f"heading 0.05, ball on +x: with tolerance 0.1 you returned "
                          f"{inside} (expected 0.0), with 0.01 {outside} (expected 4 * -0.05 = "
                          f"-0.2)")


CHECKS = (
    Check("bearing", "bearing of the ball", 1, bearing_by_hand),
    Check("proportional", "P control on the heading error", 2, proportional_by_hand),
    Check("limit", "the turn-rate limit", 2, limited_by_hand),
    Check("short_way", "the short way across +-pi", 2, short_way_by_hand),
    Check("tolerance", "facing within the tolerance", 1, tolerance_by_hand),
)
