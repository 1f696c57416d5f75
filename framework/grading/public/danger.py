"""Public checks of the value-of-danger exercise (Eqs. 17-20, Table 4, Fig. 19, section 6.3).

Expected numbers come from the paper's formulas worked by hand with Table 4's values
(a = 2.627 m/s^2, t_delay = 0.149 s, v_bmax = 10 m/s, v_bpass = 5 m/s) and our p = 1.0 m,
q = 0.8 m, on the 2010 field (goal line x = -3.025 m, mouth 0.70 m, defense radius 0.50 m,
straight stretch 0.35 m), not from the reference solution.
"""

from __future__ import annotations

import math

from framework.grading.checks import Check, Drawing, Verdict, close, pair, real

P = 1.0  # our p (m), the weight of a direct line
GOAL_X, HALF_MOUTH = -3.025, 0.35
GOAL_POINTS = tuple((GOAL_X, -HALF_MOUTH + 0.0875 * i) for i in range(9))


def danger_drawing(ball, values, title, defenders=()) -> Drawing:
    """The nine direct shoot lines, labelled by their alpha_i, and the ball."""
    segments = tuple((tuple(ball), g, f"alpha_{i} = {v:.3f}", "tab:red" if v > 0 else "tab:gray")
                     for i, (g, v) in enumerate(zip(GOAL_POINTS, values)))
    points = ((tuple(ball), "ball", "tab:orange"),) + tuple(
        (tuple(d), "a defender's place", "tab:blue") for d in defenders)
    return Drawing(title, segments=segments[::2], points=points,
                   paths=((((GOAL_X, -HALF_MOUTH), (GOAL_X, HALF_MOUTH)), "our goal mouth",
                           "black"),))


def direct_reach_by_hand(ctx) -> Verdict:
    # |gk - ball| = 2.9 m: t_D = 2.9 / 10 - 0.149 = 0.141 s; r_D = 2.627 * 0.141^2 / 2 = 0.026114
    got = real(ctx.call("direct_reach", (-2.9, 0.0), (0.0, 0.0)), "direct_reach")
    if close(got, 0.0261135, 1e-6):
        return Verdict(True, "r_D = 2.627 * (2.9/10 - 0.149)^2 / 2 = 0.02611 m (Eq. 17)")
    return Verdict(False, f"direct_reach((-2.9, 0), (0, 0)) returned {got:.6f}; by Eq. 17 "
                          f"t_D = 2.9/10 - 0.149 = 0.141 s and "
                          f"r_D = 2.627 * 0.141^2 / 2 = 0.026114")


def no_time_to_react(ctx) -> Verdict:
    # |gk - ball| = 0.9 m: t_D = 0.09 - 0.149 < 0, so r_D = 0.
    got = real(ctx.call("direct_reach", (-2.9, 0.0), (-2.0, 0.0)), "direct_reach")
    return Verdict(close(got, 0.0, 1e-12), f"direct_reach((-2.9, 0), (-2, 0)) returned {got}; "
                                          f"t_D = 0.9/10 - 0.149 < 0, so the reach must be 0")


def indirect_reach_by_hand(ctx) -> Verdict:
    # |ball - opp| = sqrt(2) = 1.414214 m at 5 m/s: 0.282843 s; |opp - gk| = sqrt(4.61) = 2.147091
    # m at 10 m/s: 0.214709 s; t_In = 0.282843 + 0.214709 - 0.149 = 0.348552 s;
    # r_In = 2.627 * 0.348552^2 / 2 = 0.159573 m.
    got = real(ctx.call("indirect_reach", (-2.9, 0.0), (0.0, 0.0), (-1.0, 1.0)), "indirect_reach")
    if close(got, 0.159573, 2e-6):
        return Verdict(True, "r_In = 0.15957 m as worked by hand (Eq. 18)")
    return Verdict(False, f"indirect_reach((-2.9, 0), (0, 0), (-1, 1)) returned {got:.6f}; by "
                          f"Eq. 18 t_In = sqrt(2)/5 + sqrt(4.61)/10 - 0.149 = 0.348552 s and "
                          f"r_In = 2.627 * t_In^2 / 2 = 0.159573 m")


def direct_values_without_goalkeeper(ctx) -> Verdict:
    # No goalkeeper: nothing is covered, alpha_i = p / |ball - g_i| (Eq. 19). Ball at (-1.5, 0):
    # alpha_4 = 1 / 1.525 = 0.655738; alpha_0 = 1 / hypot(1.525, 0.35) = 0.639121.
    lines = ctx.call("direct_lines", (-1.5, 0.0), None)
    if not isinstance(lines, (tuple, list)) or len(lines) != 9:
        return Verdict(False, f"direct_lines must return nine shoot lines, one per g_i; got "
                              f"{lines!r:.200}")
    values = [real(getattr(line, "value", None), f"direct_lines(...)[{i}].value")
              for i, line in enumerate(lines)]
    want = [P / math.dist((-1.5, 0.0), g) for g in GOAL_POINTS]
    drawing = danger_drawing((-1.5, 0.0), values, "your alpha_i, ball at (-1.5, 0)")
    if all(close(v, w, 1e-6) for v, w in zip(values, want)):
        return Verdict(True, "alpha_4 = 1/1.525 = 0.6557 ... alpha_0 = 0.6391: all nine right",
                       drawing)
    bad = next(i for i, (v, w) in enumerate(zip(values, want)) if not close(v, w, 1e-6))
    return Verdict(False, f"alpha_{bad} is {values[bad]:.6f}; Eq. 19 gives p / |ball - g_{bad}| "
                          f"= {want[bad]:.6f} (no goalkeeper: no line is covered)", drawing)


def goalkeeper_covers_the_middle(ctx) -> Verdict:
    # Goalkeeper at (-2.9, 0), ball at (0, 0): r_D = 0.026114 + body 0.109 = 0.135114 m. The line
    # to g_4 = (-3.025, 0) passes through the goalkeeper: covered, alpha_4 = 0. The line to
    # g_0 = (-3.025, -0.35) passes 0.35 * 2.9 / 3.025 = 0.3355 m... farther than 0.135: open.
    lines = ctx.call("direct_lines", (0.0, 0.0), (-2.9, 0.0))
    if not isinstance(lines, (tuple, list)) or len(lines) != 9:
        return Verdict(False, f"direct_lines must return nine shoot lines; got {lines!r:.200}")
    middle, post = lines[4], lines[0]
    middle_value = real(getattr(middle, "value", None), "value")
    post_value = real(getattr(post, "value", None), "value")
    ok = (getattr(middle, "covered", None) is True and close(middle_value, 0.0, 1e-12)
          and getattr(post, "covered", None) is False
          and close(post_value, 1.0 / math.hypot(3.025, 0.35), 1e-6))
    return Verdict(ok, f"line to g_4: covered={getattr(middle, 'covered', None)}, value "
                       f"{middle_value:.4f} (expected covered, 0); line to g_0: covered="
                       f"{getattr(post, 'covered', None)}, value {post_value:.4f} (expected open, "
                       f"{1.0 / math.hypot(3.025, 0.35):.4f})")


def one_defender_in_front_of_the_goal(ctx) -> Verdict:
    # Ball at (-1.5, 0), no goalkeeper, no opponent, one defender: the highest value is alpha_4
    # (g_4 is nearest). Its line runs along y = 0, through the straight part of the defense
    # area, pushed out to 0.50 + 0.09 = 0.59 m in front of the goal line: (-2.435, 0).
    placements = ctx.call("place_defenders", (-1.5, 0.0), None, (), ((-2.0, 1.0),))
    if not isinstance(placements, (tuple, list)) or len(placements) != 1:
        return Verdict(False, f"one defender must get one place; got {placements!r:.200}")
    spot = pair(getattr(placements[0], "position", None), "DefenderPlacement.position")
    drawing = danger_drawing((-1.5, 0.0), [P / math.dist((-1.5, 0.0), g) for g in GOAL_POINTS],
                             "the defender's place", (spot,))
    if close(spot[0], -2.435, 1e-6) and close(spot[1], 0.0, 1e-6):
        return Verdict(True, "the defender stands at (-2.435, 0): on the most dangerous line, "
                             "0.59 m in front of the goal", drawing)
    return Verdict(False, f"place_defenders put the defender at {spot}; the most dangerous line "
                          f"is ball -> g_4 (y = 0), which leaves the defense area pushed out by "
                          f"90 mm at (-3.025 + 0.59, 0) = (-2.435, 0)", drawing)


CHECKS = (
    Check("direct_reach", "Eq. 17: the goalkeeper's reach before a direct shot", 2,
          direct_reach_by_hand),
    Check("no_time", "Eq. 17: no time to react", 1, no_time_to_react),
    Check("indirect_reach", "Eq. 18: the reach before a pass and a shot", 2,
          indirect_reach_by_hand),
    Check("direct_values", "Eq. 19: the values of danger of the direct lines", 2,
          direct_values_without_goalkeeper),
    Check("covered", "a line the goalkeeper covers has no danger", 2,
          goalkeeper_covers_the_middle),
    Check("one_defender", "Fig. 19: one defender's place", 2, one_defender_in_front_of_the_goal),
)
