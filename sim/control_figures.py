"""The figures of ``docs/control.md``: step responses of the control law (seed Eqs. 1-14) on the
rigid-body plant, the achieved-versus-commanded map of curves at the grip limit, and the cost of
one control step.

    python -m sim.control_figures [--bench] [--curves] [--figure DIR]
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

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


CURVE_SPEEDS_MPS = tuple(0.25 * k for k in range(1, 13))
"""Commanded forward speeds of the curve map, 0.25..3 m/s."""
CURVE_OMEGAS_RADPS = tuple(0.5 * k for k in range(1, 11))
"""Commanded rotations of the curve map, 0.5..5 rad/s."""
CURVE_TABLE_CASES = ((1.0, 4.0), (2.0, 2.0), (3.0, 1.0), (1.5, 2.0), (0.5, 4.0))
"""The curves ``docs/control.md`` tabulates (the first two are issue 21's)."""


@dataclass(frozen=True)
class CurveMap:
    """What robots commanded ``(V, 0, Omega)`` in the robot frame achieve, after 2 s from rest.

    Attributes:
        speed_mps: commanded forward speeds, shape (S,).
        omega_radps: commanded rotations, shape (W,).
        achieved_mps: mean speed over the last 0.5 s, shape (S, W).
        lag_deg: largest angle between the velocity and the heading in the last 0.5 s, (S, W).
        curvature_ratio: achieved Omega / |V| over commanded Omega / V, shape (S, W).
    """

    speed_mps: np.ndarray
    omega_radps: np.ndarray
    achieved_mps: np.ndarray
    lag_deg: np.ndarray
    curvature_ratio: np.ndarray


def curve_map(params: RobotParameters | None = None,
              speeds: tuple[float, ...] = CURVE_SPEEDS_MPS,
              omegas: tuple[float, ...] = CURVE_OMEGAS_RADPS,
              seconds: float = 2.0) -> CurveMap:
    """Drive every (speed, omega) curve at once on :class:`sim.plant.RigidBodyPlant` (one robot
    per curve, the numpy law, radio commands at 60 Hz) and measure what was achieved."""
    params = params or robot_by_name()
    grid_v, grid_w = np.meshgrid(np.asarray(speeds, float), np.asarray(omegas, float),
                                 indexing="ij")
    n = grid_v.size
    law = ControlLaw(params, n)
    plant = RigidBodyPlant(params, n)
    packet = (grid_v.ravel(), np.zeros(n), grid_w.ravel())
    run = closed_loop(law, plant, lambda _t: packet, seconds)
    tail = run.times_s > seconds - 0.5
    velocity = run.velocity[tail]                       # (T, n, 3) in the robot frame
    speed = np.hypot(velocity[..., 0], velocity[..., 1])
    lag = np.degrees(np.abs(np.arctan2(velocity[..., 1], velocity[..., 0])))
    curvature = (velocity[..., 2] / np.maximum(speed, 1e-9)) / (grid_w.ravel() / grid_v.ravel())
    shape = grid_v.shape
    return CurveMap(np.asarray(speeds, float), np.asarray(omegas, float),
                    speed.mean(axis=0).reshape(shape), lag.max(axis=0).reshape(shape),
                    curvature.mean(axis=0).reshape(shape))


def curve_table(params: RobotParameters | None = None) -> str:
    """The curves of :data:`CURVE_TABLE_CASES`: commanded, what the command limits leave,
    achieved (on the rigid-body plant), as a Markdown table."""
    params = params or robot_by_name()
    speeds = tuple(v for v, _ in CURVE_TABLE_CASES)
    omegas = tuple(w for _, w in CURVE_TABLE_CASES)
    law = ControlLaw(params, len(speeds))
    limited = law.limit(np.stack([speeds, np.zeros(len(speeds)), omegas], axis=1))
    rows = ["| commanded | centripetal | after the limits | achieved speed | velocity from heading"
            " | curvature achieved / commanded |", "|---|---|---|---|---|---|"]
    for k, (v, w) in enumerate(CURVE_TABLE_CASES):
        one = curve_map(params, (v,), (w,))
        rows.append(f"| {v:g} m/s, {w:g} rad/s | {v * w:.1f} m/s^2 | {limited[k, 0]:.3f} m/s, "
                    f"{limited[k, 2]:.3f} rad/s | {one.achieved_mps[0, 0]:.3f} m/s | "
                    f"{one.lag_deg[0, 0]:.2f} deg | {one.curvature_ratio[0, 0]:.4f} |")
    return "\n".join(rows) + "\n"


def curve_map_figure(path: Path, params: RobotParameters | None = None) -> CurveMap:
    """The achieved-versus-commanded map (docs/img/control_curve_map.png)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = params or robot_by_name()
    data = curve_map(params)
    figure, axes = plt.subplots(1, 2, figsize=(11.0, 4.4), dpi=110)
    extent = (data.omega_radps[0] - 0.25, data.omega_radps[-1] + 0.25,
              data.speed_mps[0] - 0.125, data.speed_mps[-1] + 0.125)
    ratio = data.achieved_mps / data.speed_mps[:, np.newaxis]
    image = axes[0].imshow(ratio, origin="lower", extent=extent, aspect="auto",
                           vmin=0.4, vmax=1.0, cmap="viridis")
    figure.colorbar(image, ax=axes[0], label="achieved / commanded speed")
    omega = np.linspace(0.3, data.omega_radps[-1] + 0.25, 200)
    grip = 4.3  # m/s^2: four wheels at the traction limit, sideways (docs/physics.md)
    for ax in axes:
        ax.plot(omega, grip / omega, "w--", lw=1.2, label="V Omega = 4.3 m/s^2 (grip sideways)")
        ax.plot(omega, 0.8 * grip / omega, "w:", lw=1.2, label="80 % of it")
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        ax.set_xlabel("commanded Omega (rad/s)")
        ax.set_ylabel("commanded forward speed (m/s)")
    axes[0].set_title("speed achieved (rigid-body plant, 2 s)")
    axes[0].legend(loc="upper right", fontsize=7)
    image = axes[1].imshow(data.lag_deg, origin="lower", extent=extent, aspect="auto",
                           vmin=0.0, vmax=5.0, cmap="magma")
    figure.colorbar(image, ax=axes[1], label="largest |angle velocity - heading| (deg)")
    axes[1].set_title("direction of travel kept")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    plt.close(figure)
    return data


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
    parser.add_argument("--curves", action="store_true",
                        help="also print the table of curves at the grip limit")
    parser.add_argument("--figure", type=Path, metavar="DIR",
                        help="write the curve map control_curve_map.png into DIR")
    args = parser.parse_args(argv)
    print(step_response_table(), end="")
    if args.curves:
        print(curve_table(), end="")
    if args.figure is not None:
        data = curve_map_figure(args.figure / "control_curve_map.png")
        print(f"wrote {args.figure / 'control_curve_map.png'}: largest angle between velocity "
              f"and heading {data.lag_deg.max():.2f} deg, slowest achieved/commanded "
              f"{(data.achieved_mps / data.speed_mps[:, None]).min():.3f}")
    if args.bench:
        print(f"ControlLaw.step, 10 robots: median {bench_step():.1f} us cruising, "
              f"{bench_step(saturated=True):.1f} us fully saturated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
