"""The figures of ``docs/control.md``: step responses of the control law (seed Eqs. 1-14) on the
rigid-body plant, and the cost of one control step.

    python -m sim.control_figures [--bench]
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from framework.world.robot import RobotParameters, robot_by_name
from sim.control import ControlLaw
from sim.plant import RigidBodyPlant, closed_loop, constant_commands, step_metrics

STEP_CASES: tuple[tuple[str, tuple[float, float, float], int, float], ...] = (
    ("1 m/s step in Vx", (1.0, 0.0, 0.0), 0, 1.0),
    ("1 m/s step in Vy", (1.0, math.pi / 2, 0.0), 1, 1.0),
    ("4 rad/s step in Omega", (0.0, 0.0, 4.0), 2, 4.0),
)
"""The step responses ``docs/control.md`` reports: name, (speed, direction, omega), axis, target."""


def step_response_table(params: RobotParameters | None = None) -> str:
    """The measured step responses on :class:`sim.plant.RigidBodyPlant`, as a Markdown table."""
    params = params or robot_by_name()
    rows = ["| step | overshoot | settling time (2 %) | rise time (90 %) | value after 1 s |",
            "|---|---|---|---|---|"]
    for name, command, axis, target in STEP_CASES:
        law = ControlLaw(params, 1)
        plant = RigidBodyPlant(params, 1)
        run = closed_loop(law, plant, constant_commands(1, *command), 1.0)
        m = step_metrics(run.times_s, run.velocity[:, 0, axis], target)
        rows.append(f"| {name} | {100 * m.overshoot:.1f} % | {1000 * m.settling_time_s:.0f} ms "
                    f"| {1000 * m.rise_time_s:.0f} ms | {m.final:.4f} |")
    return "\n".join(rows) + "\n"


def bench_step(n_robots: int = 10, repeats: int = 20000, saturated: bool = False) -> float:
    """Median wall time of one :meth:`ControlLaw.step` for ``n_robots`` robots, in microseconds.

    ``saturated=False`` times robots cruising at their commands (the common case);
    ``saturated=True`` feeds random wheel speeds so that every robot takes the full saturation
    path (the worst case).
    """
    params = robot_by_name()
    rng = np.random.default_rng(1)
    law = ControlLaw(params, n_robots)
    speed = rng.uniform(0.5, 2.0, n_robots)
    direction = rng.uniform(-3.0, 3.0, n_robots)
    omega = rng.uniform(-2.0, 2.0, n_robots)
    if saturated:
        law.set_commands(rng.uniform(0.0, 3.0, n_robots), direction, omega, 0.0)
        motor_omega = rng.uniform(-800.0, 800.0, (n_robots, 4))
        gyro = rng.uniform(-3.0, 3.0, n_robots)
        now = 0.01
    else:
        plant = RigidBodyPlant(params, n_robots)
        for k in range(1000):
            if k % 8 == 0:
                law.set_commands(speed, direction, omega, k * law.dt_s)
            plant.step(law.step(plant.motor_omega(), plant.gyro(), k * law.dt_s), law.dt_s)
        now = 1000 * law.dt_s
        law.set_commands(speed, direction, omega, now)
        motor_omega, gyro = plant.motor_omega(), plant.gyro()
    for _ in range(1000):
        law.step(motor_omega, gyro, now)
    times = np.empty(repeats)
    for k in range(repeats):
        start = time.perf_counter_ns()
        law.step(motor_omega, gyro, now)
        times[k] = time.perf_counter_ns() - start
    return float(np.median(times)) / 1000.0


def main(argv: list[str] | None = None) -> int:
    """``python -m sim.control_figures [--bench]``: step-response table, optionally step cost."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m sim.control_figures",
                                     description="Figures of the ODENS control law.")
    parser.add_argument("--bench", action="store_true",
                        help="also time ControlLaw.step for 10 robots")
    args = parser.parse_args(argv)
    print(step_response_table(), end="")
    if args.bench:
        print(f"ControlLaw.step, 10 robots: median {bench_step():.1f} us cruising, "
              f"{bench_step(saturated=True):.1f} us fully saturated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
