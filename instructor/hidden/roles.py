"""Hidden checks of the role-assignment exercise: seeded random situations compared against the
reference solution (``solutions/role_assignment.py``, which ships only to instructors; the
framework's role layer holds the mechanism, not the conditions), and a shuffled table with
other thresholds (the answer must come from the data)."""

from __future__ import annotations

from framework.grading.checks import Check, Verdict
from framework.grading.public.roles import integer, situation_drawing, symbol, table_data
from solutions import role_assignment as reference

SYMBOLS = ("AT1", "AT2", "BG", "PC", "PW1", "PW2", "GD")


def random_situation(rng, length: float):
    half_w = length / 3.0
    numbers = [int(n) for n in rng.choice(8, size=int(rng.integers(1, 7)), replace=False)]
    ours = [(n, (float(rng.uniform(-length / 2, length / 2)), float(rng.uniform(-half_w, half_w))))
            for n in numbers]
    theirs = [(float(rng.uniform(-length / 2, length / 2)), float(rng.uniform(-half_w, half_w)))
              for _ in range(int(rng.integers(0, 7)))]
    if rng.random() < 0.6:   # the ball near some robot, so every distance class occurs
        x, y = ours[int(rng.integers(len(ours)))][1] if rng.random() < 0.6 or not theirs else \
            theirs[int(rng.integers(len(theirs)))]
        ball = (x + float(rng.uniform(-0.6, 0.6)), y + float(rng.uniform(-0.6, 0.6)))
    else:
        ball = (float(rng.uniform(-length / 2 - 0.2, length / 2 + 0.2)),
                float(rng.uniform(-half_w, half_w)))
    goalkeeper = None if rng.random() < 0.25 else numbers[int(rng.integers(len(numbers)))]
    number = numbers[int(rng.integers(len(numbers)))]
    return number, ball, ours, theirs, goalkeeper


def reference_role(data: dict, number, in_play, ball, ours, theirs, length, goalkeeper):
    return reference.choose_role(number, in_play, ball, tuple(ours), tuple(theirs), length, data,
                                 goalkeeper)


def compare_random(ctx, data: dict, cases: int, what: str) -> Verdict:
    for _ in range(cases):
        length = float(ctx.rng.choice([6.05, 9.0, 12.0]))
        number, ball, ours, theirs, goalkeeper = random_situation(ctx.rng, length)
        in_play = bool(ctx.rng.random() < 0.8)
        expected = reference_role(data, number, in_play, ball, ours, theirs, length, goalkeeper)
        got = symbol(ctx.call("choose_role", number, in_play, ball, tuple(ours), tuple(theirs),
                              length, data, goalkeeper), "choose_role")
        if got != expected:
            return Verdict(False, f"{what}: robot {number}, in_play={in_play}, ball "
                                  f"({ball[0]:.3f}, {ball[1]:.3f}), ours {ours}, theirs {theirs}, "
                                  f"field length {length}, goalkeeper {goalkeeper}: you chose "
                                  f"{got!r}, expected {expected!r}",
                           situation_drawing(ball, ours, theirs, goalkeeper,
                                             "a failed random situation"))
    return Verdict(True, f"{cases} {what}")


def random_situations(ctx) -> Verdict:
    return compare_random(ctx, table_data(), 40, "random situations")


def shuffled_table(ctx) -> Verdict:
    """Every cell redrawn, rows in another order, other thresholds and areas, three ranks."""
    rng = ctx.rng
    data = table_data()
    data["conditions"] = {"possessed_m": 0.2, "near_m": 0.8, "middle_m": 2.0,
                          "area_ends": [0.1, 0.25, 0.45, 0.7, 0.9]}
    data["by_rank"] = {"roles": [str(rng.choice(SYMBOLS)) for _ in range(3)]}
    rows = [{"rank": r, "distance": d,
             **{rel: [str(rng.choice(SYMBOLS)) for _ in range(6)]
                for rel in ("neither", "ours", "theirs", "both")}}
            for r in range(3) for d in ("possessed", "near", "middle", "far")]
    data["row"] = [rows[int(i)] for i in rng.permutation(len(rows))]
    return compare_random(ctx, data, 25, "situations with a shuffled table")


def random_areas(ctx) -> Verdict:
    area_ends = list(table_data()["conditions"]["area_ends"])
    for _ in range(30):
        length = float(ctx.rng.uniform(4.0, 13.0))
        x = float(ctx.rng.uniform(-length / 2 - 0.5, length / 2 + 0.5))
        expected = reference.ball_area(x, length, area_ends)
        got = integer(ctx.call("ball_area", x, length, list(area_ends)), "ball_area")
        if got != expected:
            return Verdict(False, f"ball_area({x:.4f}, {length:.3f}, {area_ends}) "
                                  f"returned {got}; expected {expected}")
    return Verdict(True, "30 random balls on random field lengths")


def random_ranks(ctx) -> Verdict:
    for _ in range(20):
        count = int(ctx.rng.integers(1, 8))
        numbers = [int(n) for n in ctx.rng.choice(12, size=count, replace=False)]
        # distances on a coarse grid so that ties happen often
        distances = {n: float(ctx.rng.integers(1, 5)) * 0.25 for n in numbers}
        number = numbers[int(ctx.rng.integers(count))]
        expected = reference.rank(number, tuple(distances.items()))
        got = integer(ctx.call("rank", number, tuple(distances.items())), "rank")
        if got != expected:
            return Verdict(False, f"rank({number}, {tuple(distances.items())}) returned {got}; "
                                  f"expected {expected} (ties go to the lower RoboNum)")
    return Verdict(True, "20 random rankings with ties")


CHECKS = (
    Check("hidden_random", "random situations against the reference", 4,
          random_situations),
    Check("hidden_shuffled", "a different table and thresholds given as data", 2,
          shuffled_table),
    Check("hidden_areas", "random areas", 1, random_areas),
    Check("hidden_ranks", "random ranks with ties", 1, random_ranks),
)
