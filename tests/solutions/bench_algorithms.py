"""Cost of one call of each reference algorithm, on random but seeded scenes.

Run: ``.venv/bin/python -m tests.solutions.bench_algorithms [--calls N] [--seed S]``. A benchmark,
not a test: it asserts nothing about speed, it prints the median and the 99th percentile of the
thread's CPU time per call.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from framework.world.field import field_by_name
from solutions.danger import goalkeeper_position, place_defenders
from solutions.kicking import reflective_kick_pose
from solutions.planning import inflate_obstacles, plan_path
from solutions.safety import best_course, goal_mouth_targets, goal_posts


def _time(function, scenes) -> np.ndarray:
    # CPU time of this thread: on a loaded machine wall time mostly measures the other processes
    costs = []
    for scene in scenes:
        begin = time.thread_time()
        function(*scene)
        costs.append(time.thread_time() - begin)
    return np.array(costs) * 1e3


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    field = field_by_name()
    half = np.array([field.half_length_m, field.half_width_m])

    def spot() -> tuple[float, float]:
        x, y = rng.uniform(-half, half)
        return (float(x), float(y))

    planning = []
    while len(planning) < args.calls:
        robots = [spot() for _ in range(9)]  # the other nine robots on the field
        start, target = spot(), spot()
        if all(math.dist(start, c) > 0.2 for c in robots):
            planning.append((start, target, inflate_obstacles(robots), field))
    kicks = [(spot(), tuple(rng.uniform(-4, 4, 2)), spot()) for _ in range(args.calls)]
    shots = [(spot(), goal_mouth_targets(field),
              [spot() for _ in range(5)] + list(goal_posts(field)))
             for _ in range(args.calls)]
    defence = [(spot(), goalkeeper_position(spot(), field)[0], [spot() for _ in range(5)],
                [spot() for _ in range(2)], 0, field) for _ in range(args.calls)]
    rows = [("plan_path, 9 robots on the field", _time(plan_path, planning)),
            ("reflective_kick_pose (Eq. 15, Newton)", _time(reflective_kick_pose, kicks)),
            ("best_course over 9 goal points (Eq. 16)", _time(best_course, shots)),
            ("place_defenders, 2 defenders (Eqs. 17-20)", _time(place_defenders, defence))]
    print(f"{args.calls} calls each, seed {args.seed}; CPU milliseconds per call")
    for name, costs in rows:
        print(f"  {name:44s} median {np.median(costs):7.3f}  p99 {np.percentile(costs, 99):7.3f}"
              f"  max {costs.max():7.3f}")


if __name__ == "__main__":
    main()
