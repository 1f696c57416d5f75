"""``kickoff bench firmware``: what one control step for all robots costs, C versus numpy.

Four figures, each the median over many blocks of calls (the per-call time of a block is its
wall time divided by its calls, so the timer's own cost does not count):

* ``ControlLaw.step`` (numpy, the readable reference),
* ``ControlLaw.step`` followed by ``MotorModel.wheel_force`` (what the simulator needs per 2 ms),
* ``FirmwareFleet.step`` (the C firmware, all robots in one call),
* ``FirmwareFleet.step_forces`` (the C firmware fused with the C motor model, output reused).

The robots cruise: a closed-loop warm-up on :class:`sim.plant.RigidBodyPlant` brings them to their
commands first, so the common (unsaturated) path is timed. With ``--sim-seconds`` it also measures
the simulator's real-time factor (physics + control, 5 vs 5) with either controller.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from framework.world.robot import robot_by_name
from sim.control import ControlLaw
from sim.plant import RigidBodyPlant


def _median_us(call, blocks: int, per_block: int) -> float:
    samples = []
    for _ in range(blocks):
        started = time.perf_counter()
        for _ in range(per_block):
            call()
        samples.append((time.perf_counter() - started) / per_block)
    return 1e6 * statistics.median(samples)


def control_step_costs(n_robots: int = 10, blocks: int = 200, per_block: int = 100,
                       seed: int = 1) -> dict[str, float]:
    """Median microseconds per call of the four steps above, for ``n_robots`` robots."""
    from firmware.binding import FirmwareFleet

    params = robot_by_name()
    rng = np.random.default_rng(seed)
    speed = rng.uniform(0.5, 2.0, n_robots)
    direction = rng.uniform(-3.0, 3.0, n_robots)
    omega = rng.uniform(-2.0, 2.0, n_robots)
    law, fleet = ControlLaw(params, n_robots), FirmwareFleet(params, n_robots)
    plant = RigidBodyPlant(params, n_robots)
    dt = law.dt_s
    for k in range(500):
        if k % 8 == 0:
            law.set_commands(speed, direction, omega, k * dt)
            fleet.set_commands(speed, direction, omega, k * dt)
        plant.step(law.step(plant.motor_omega(), plant.gyro(), k * dt), dt)
    motor_omega, gyro = plant.motor_omega(), plant.gyro()
    now = 500 * dt  # within the fail-safe timeout of the last command
    law.set_commands(speed, direction, omega, now)
    fleet.set_commands(speed, direction, omega, now)
    out = np.empty((n_robots, 4))
    motor = law.motor
    return {
        "numpy_step_us": _median_us(lambda: law.step(motor_omega, gyro, now), blocks, per_block),
        "numpy_step_and_wheel_force_us": _median_us(
            lambda: motor.wheel_force(law.step(motor_omega, gyro, now), motor_omega),
            blocks, per_block),
        "c_step_us": _median_us(lambda: fleet.step(motor_omega, gyro, now), blocks, per_block),
        "c_step_forces_us": _median_us(
            lambda: fleet.step_forces(motor_omega, gyro, now, out=out), blocks, per_block),
    }


def run_firmware_bench(args: argparse.Namespace) -> int:
    """Entry point of ``kickoff bench firmware``."""
    results: dict = {"robots": args.robots, "blocks": args.blocks, "per_block": args.per_block}
    costs = control_step_costs(args.robots, args.blocks, args.per_block)
    results.update(costs)
    print(f"one control step for {args.robots} robots, median of {args.blocks} blocks of "
          f"{args.per_block} calls:")
    print(f"  numpy ControlLaw.step                      {costs['numpy_step_us']:8.2f} us")
    print(f"  numpy step + MotorModel.wheel_force        "
          f"{costs['numpy_step_and_wheel_force_us']:8.2f} us")
    print(f"  C FirmwareFleet.step (one call)            {costs['c_step_us']:8.2f} us")
    print(f"  C FirmwareFleet.step_forces (one call)     {costs['c_step_forces_us']:8.2f} us")
    print(f"  speed-up of step_forces over numpy step + wheel_force: "
          f"{costs['numpy_step_and_wheel_force_us'] / costs['c_step_forces_us']:.1f}x")
    if args.sim_seconds > 0:
        from sim.bench import physics_factor

        for controller in ("numpy", "firmware"):
            factors = [physics_factor(args.sim_seconds, seed, controller)
                       for seed in range(args.sim_repeats)]
            results[f"sim_factor_{controller}"] = statistics.median(factors)
            print(f"  simulator physics + control, 5 vs 5, controller {controller:8s}: "
                  f"{statistics.median(factors):6.1f}x real time (median of {len(factors)})")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(results, handle, indent=2)
    return 0


def _count(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return int(text)


def register(commands, bench_targets) -> None:
    """Add ``kickoff bench firmware`` (the firmware has no ``kickoff`` subcommand of its own)."""
    from framework.options import add_logging_options

    del commands
    bench = bench_targets.add_parser(
        "firmware", help="cost of one control step for all robots: C firmware vs numpy",
        description="Median microseconds per control step for N robots through the C firmware's "
                    "binding and through the numpy reference model (docs/firmware.md).")
    bench.add_argument("--robots", type=_count, default=10, help="robots (default 10)")
    bench.add_argument("--blocks", type=_count, default=200,
                       help="timed blocks, the median is reported (default 200)")
    bench.add_argument("--per-block", type=_count, default=100,
                       help="calls per block (default 100)")
    bench.add_argument("--sim-seconds", type=float, default=0.0, metavar="S",
                       help="also run the simulator for S simulated seconds with each controller "
                            "and report the real-time factor (default 0: skip)")
    bench.add_argument("--sim-repeats", type=_count, default=3,
                       help="simulator runs per controller (default 3)")
    bench.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    add_logging_options(bench, default="WARNING")
    bench.set_defaults(run=run_firmware_bench)
