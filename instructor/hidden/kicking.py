"""Hidden checks of the reflective-kick exercise: seeded random cases and edge cases."""

from __future__ import annotations

import math

from framework.grading.checks import Check, Verdict, real
from framework.grading.public.kicking import kick_drawing

LIMIT = math.radians(85.0)
E1, E2, A = 0.65, 0.34, 2.0  # the paper's e1, e2 and a (m/s), section 6.2


def eq15_gap(theta: float, phi: float, v: float) -> float:
    """By how much (rad) a ball kicked with front direction theta misses phi (Eq. 15).

    Written out here, in the hidden checks the release does not ship, so that no file a student
    has computes what the exercise asks for.
    """
    return theta + math.atan2(E1 * v * math.sin(theta), E2 * v * math.cos(theta) + A) - phi


def random_cases(ctx) -> Verdict:
    for _ in range(12):
        phi = float(ctx.rng.uniform(-1.2, 1.2))
        v = float(ctx.rng.uniform(0.2, 6.0))
        solution = ctx.call("solve_reflective_kick", phi, v)
        theta = real(getattr(solution, "theta_rad", None), "theta_rad")
        if getattr(solution, "converged", None) is not True or abs(eq15_gap(theta, phi, v)) > 1e-6:
            return Verdict(False, f"a reachable target (phi = {phi:.3f} rad, v = {v:.2f} m/s) was "
                                  f"not solved: theta = {theta:.4f}, converged = "
                                  f"{getattr(solution, 'converged', None)}",
                           kick_drawing(phi, v, theta, "a failed random case"))
    return Verdict(True, "12 random reachable targets solved")


def still_ball(ctx) -> Verdict:
    # v = 0: Eq. 15 reduces to theta = phi.
    solution = ctx.call("solve_reflective_kick", 0.7, 0.0)
    theta = real(getattr(solution, "theta_rad", None), "theta_rad")
    return Verdict(abs(theta - 0.7) < 1e-9, f"for a ball at rest theta must equal phi = 0.7; "
                                            f"got {theta:.6f}")


def unreachable_target(ctx) -> Verdict:
    # phi = 3 rad at 1 m/s: no theta within 85 degrees works; expect converged False.
    solution = ctx.call("solve_reflective_kick", 3.0, 1.0)
    converged = getattr(solution, "converged", None)
    return Verdict(converged is False, f"a target behind the robot cannot be reached; "
                                       f"converged should be False, got {converged!r}")


def negative_speed_rejected(ctx) -> Verdict:
    raised = ctx.raises("solve_reflective_kick", 0.5, -1.0)
    return Verdict(raised == "ValueError", f"a negative ball speed must raise ValueError; "
                                           f"got {raised or 'no exception'}")


def ball_moving_away(ctx) -> Verdict:
    got = ctx.call("reflect_ball", (1.0, 0.3), 0.0)
    return Verdict(got is None, f"a ball moving away from the kicker is not kicked: expected "
                                f"None, got {got!r}")


CHECKS = (
    Check("hidden_random", "random reachable targets", 4, random_cases),
    Check("hidden_still", "ball at rest", 1, still_ball),
    Check("hidden_unreachable", "unreachable target reported", 1, unreachable_target),
    Check("hidden_negative", "negative speed rejected", 1, negative_speed_rejected),
    Check("hidden_away", "ball moving away", 1, ball_moving_away),
)
