"""Hidden checks of the value-of-danger exercise: seeded random situations and edge cases.

The expected values are the paper's formulas (Eqs. 17-20) written out once more here; no call
to the reference solution.
"""

from __future__ import annotations

import math

from framework.grading.checks import Check, Verdict, close, pair, real
from framework.grading.public.danger import GOAL_POINTS, P, danger_drawing

# Table 4 and our q (m): a (m/s^2), t_delay (s), v_bmax and v_bpass (m/s).
A, T_DELAY, V_SHOT, V_PASS, Q = 2.627, 0.149, 10.0, 5.0, 0.8


def reach(time_s: float) -> float:
    """a t^2 / 2, or 0 for t <= 0 (Eqs. 17, 18); kept out of the public checks the release ships."""
    return 0.0 if time_s <= 0 else A * time_s * time_s / 2.0


def random_reaches(ctx) -> Verdict:
    for _ in range(10):
        gk = (float(ctx.rng.uniform(-3.0, -2.6)), float(ctx.rng.uniform(-0.4, 0.4)))
        ball = (float(ctx.rng.uniform(-2.0, 2.5)), float(ctx.rng.uniform(-1.9, 1.9)))
        opp = (float(ctx.rng.uniform(-2.0, 2.5)), float(ctx.rng.uniform(-1.9, 1.9)))
        want_d = reach(math.dist(gk, ball) / V_SHOT - T_DELAY)
        want_i = reach(math.dist(ball, opp) / V_PASS + math.dist(opp, gk) / V_SHOT - T_DELAY)
        got_d = real(ctx.call("direct_reach", gk, ball), "direct_reach")
        got_i = real(ctx.call("indirect_reach", gk, ball, opp), "indirect_reach")
        if not (close(got_d, want_d, 1e-9) and close(got_i, want_i, 1e-9)):
            return Verdict(False, f"a random situation gave r_D = {got_d:.6f}, r_In = "
                                  f"{got_i:.6f}; Eqs. 17 and 18 give {want_d:.6f}, {want_i:.6f}")
    return Verdict(True, "10 random situations: r_D and r_In right")


def random_direct_values(ctx) -> Verdict:
    for _ in range(8):
        ball = (float(ctx.rng.uniform(-2.0, 2.5)), float(ctx.rng.uniform(-1.9, 1.9)))
        lines = ctx.call("direct_lines", ball, None)
        if not isinstance(lines, (tuple, list)) or len(lines) != 9:
            return Verdict(False, "direct_lines must return nine lines")
        values = [real(getattr(line, "value", None), "value") for line in lines]
        want = [P / max(math.dist(ball, g), 1e-3) for g in GOAL_POINTS]
        if not all(close(v, w, 1e-9) for v, w in zip(values, want)):
            return Verdict(False, f"ball at ({ball[0]:.2f}, {ball[1]:.2f}): your alpha_i are "
                                  f"{[round(v, 4) for v in values]}, Eq. 19 gives "
                                  f"{[round(w, 4) for w in want]}",
                           danger_drawing(ball, values, "a failed random situation"))
    return Verdict(True, "8 random balls: all nine alpha_i right")


def indirect_values_without_goalkeeper(ctx) -> Verdict:
    # Two opponents, no goalkeeper: beta_i,n = q / |opp_n - g_i| for each (Eq. 20).
    opponents = ((-1.0, 1.0), (0.5, -0.8))
    got = ctx.call("indirect_lines", (0.0, 0.0), None, opponents, None)
    if not isinstance(got, dict) or sorted(got) != ["0", "1"]:
        return Verdict(False, f"indirect_lines must return {{n: nine lines}} for every opponent "
                              f"n (no owner here); got {got!r:.200}")
    for n in range(2):
        group = got[str(n)]
        values = [real(getattr(line, "value", None), "value") for line in group]
        want = [Q / math.dist(opponents[n], g) for g in GOAL_POINTS]
        if len(values) != 9 or not all(close(v, w, 1e-9) for v, w in zip(values, want)):
            return Verdict(False, f"opponent {n}: your beta_i,n are "
                                  f"{[round(v, 4) for v in values]}; Eq. 20 gives "
                                  f"{[round(w, 4) for w in want]}")
    return Verdict(True, "beta_i,n of two opponents right")


def more_defenders_than_values(ctx) -> Verdict:
    # No opponents: only max and min of alpha are selected, so 4 defenders get 2 places.
    placements = ctx.call("place_defenders", (-1.0, 0.5), None, (),
                          ((-2.0, 1.0), (-2.0, -1.0), (-1.5, 0.0), (-2.5, 0.0)))
    count = len(placements) if isinstance(placements, (tuple, list)) else None
    return Verdict(count == 2, f"with no opponent only two values are selected (max and min of "
                               f"alpha_i), so 4 defenders get 2 places; got {count}")


def nearest_defender_goes(ctx) -> Verdict:
    # One place, (-2.435, 0) (see the public check); of defenders at (-2.3, 0.1) and (-1, 1) the
    # first is nearer and must be the one chosen (defender_index 0).
    placements = ctx.call("place_defenders", (-1.5, 0.0), None, (), ((-1.0, 1.0), (-2.3, 0.1)))
    if not isinstance(placements, (tuple, list)) or not placements:
        return Verdict(False, f"expected placements; got {placements!r:.200}")
    first = placements[0]
    index = getattr(first, "defender_index", None)
    spot = pair(getattr(first, "position", None), "position")
    return Verdict(index == 1 and close(spot[0], -2.435, 1e-6),
                   f"the highest value's place (-2.435, 0) must go to the nearest defender, "
                   f"index 1 at (-2.3, 0.1); got index {index!r} at {spot}")


def bad_owner_rejected(ctx) -> Verdict:
    raised = ctx.raises("place_defenders", (0.0, 0.0), None, ((1.0, 1.0),), ((-2.0, 0.0),), 5)
    return Verdict(raised == "ValueError", f"owner_index 5 with one opponent must raise "
                                           f"ValueError; got {raised or 'no exception'}")


CHECKS = (
    Check("hidden_reaches", "random r_D and r_In", 3, random_reaches),
    Check("hidden_direct", "random alpha_i", 3, random_direct_values),
    Check("hidden_indirect", "beta_i,n of two opponents", 2, indirect_values_without_goalkeeper),
    Check("hidden_few_values", "more defenders than selected values", 1,
          more_defenders_than_values),
    Check("hidden_nearest", "the nearest defender takes the place", 1, nearest_defender_goes),
    Check("hidden_owner", "a wrong owner index is rejected", 1, bad_owner_rejected),
)
