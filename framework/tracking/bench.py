"""Per-frame cost of the tracking pipeline: ``python -m framework.tracking.bench``.

Builds a synthetic match scene (1 ball and 10 robots moving on smooth curves, seen by two
unsynchronised cameras with Gaussian noise), then times, frame by frame:

* ``merge``: :meth:`SVWatcher.push` of both camera frames plus :meth:`SVWatcher.take`;
* ``track``: :meth:`WorldTracker.update` of the merged frame plus :meth:`WorldTracker.estimate`.

The frames are generated before timing starts, so only the tracking code is measured.
"""

from __future__ import annotations

import argparse
import gc
import math
import statistics
import time

import numpy as np

from framework.tracking.kalman import WorldTracker
from framework.tracking.merge import SVWatcher
from framework.world.detections import BallDetection, CameraFrame, RobotDetection
from framework.world.state import Team
from framework.world.timing import FRAME_PERIOD_S

_OVERLAP_M = 0.2


def _scene(frames: int, seed: int) -> list[tuple[CameraFrame, CameraFrame]]:
    """Two camera frames per tick; camera 1 captures 7 ms after camera 0."""
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, math.tau, size=11)
    out = []
    for k in range(frames):
        per_camera: list[tuple[list, list]] = [([], []), ([], [])]
        for camera in (0, 1):
            t = k * FRAME_PERIOD_S + camera * 0.007
            for i in range(11):
                # Lissajous-like paths at up to ~1.5 m/s that cross the overlap band.
                x = 2.5 * math.sin(0.6 * t + phases[i])
                y = 1.7 * math.sin(0.45 * t + 2.0 * phases[i])
                x += rng.normal(0.0, 0.003)
                y += rng.normal(0.0, 0.003)
                on_camera = x <= _OVERLAP_M / 2 if camera == 0 else x >= -_OVERLAP_M / 2
                if not on_camera:
                    continue
                if i == 0:
                    per_camera[camera][0].append(BallDetection(x, y, 0.9))
                else:
                    team = Team.BLUE if i <= 5 else Team.YELLOW
                    heading = math.remainder(0.8 * t + phases[i], math.tau)
                    per_camera[camera][1].append(
                        RobotDetection(team, i if i <= 5 else i - 5, x, y, heading, 0.95)
                    )
        first, second = (
            CameraFrame(camera, k, k * FRAME_PERIOD_S + camera * 0.007,
                        k * FRAME_PERIOD_S + camera * 0.007 + 0.002,
                        tuple(per_camera[camera][0]), tuple(per_camera[camera][1]))
            for camera in (0, 1)
        )
        out.append((first, second))
    return out


def _summary(name: str, samples_ns: list[int]) -> str:
    ordered = sorted(samples_ns)
    p99 = ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]
    return (f"{name:>6}: median {statistics.median(ordered) / 1e3:7.1f} us   "
            f"p99 {p99 / 1e3:7.1f} us   max {ordered[-1] / 1e3:7.1f} us")


def run(frames: int = 2000, seed: int = 1, warmup: int = 200) -> dict[str, list[int]]:
    """Time the pipeline; returns the per-frame samples in nanoseconds (after warm-up)."""
    scene = _scene(frames + warmup, seed)
    watcher = SVWatcher()
    tracker = WorldTracker()
    merge_ns: list[int] = []
    track_ns: list[int] = []
    clock = time.perf_counter_ns
    gc.collect()
    for k, (first, second) in enumerate(scene):
        t0 = clock()
        watcher.push(first)
        watcher.push(second)
        merged = watcher.take()
        assert merged is not None  # both cameras' frames were pushed
        t1 = clock()
        tracker.update(merged)
        world = tracker.estimate(merged.t_capture_s)
        t2 = clock()
        if k >= warmup:
            merge_ns.append(t1 - t0)
            track_ns.append(t2 - t1)
    if world.ball is None or len(world.robots) != 10:
        raise RuntimeError(f"benchmark scene lost objects: {world}")
    return {"merge": merge_ns, "track": track_ns}


def main(argv: list[str] | None = None) -> None:
    """Print median and p99 per-frame cost of merge and of track (update + estimate)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    samples = run(args.frames, args.seed)
    print(f"1 ball + 10 robots, 2 cameras, {args.frames} frames")
    for name, values in samples.items():
        print(_summary(name, values))


if __name__ == "__main__":
    main()
