"""The steady-state shortcut of the tracker is the same filter as filterpy's full path.

Reference: the same tracker with the shortcut switched off (every frame through filterpy's
``predict``/``update``), fed the same frames; the frames exercise every way out of the steady
state (missed detections, a heading that comes and goes, an outlier, a kick that re-initialises
the ball, a late frame, a change of frame period).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import framework.tracking.kalman as kalman
from framework.tracking import TrackerConfig, WorldTracker
from framework.world.detections import BallDetection
from framework.world.state import Team
from tests.tracking.reference import steady_state_gain
from tests.tracking.scenes import PERIOD_S, robot, robot_frame


def _scene(frames: int, seed: int, jitter_s: float = 0.0):
    """A ball and three robots with every exceptional event, as (time, frame) pairs."""
    rng = np.random.default_rng(seed)
    t = 0.0
    out = []
    for k in range(frames):
        if k == 700:
            period = 1.0 / 50.0  # the camera's frame rate changes
        elif k == 0:
            period = PERIOD_S
        t += period + (rng.uniform(-jitter_s, jitter_s) if jitter_s else 0.0)
        noise = rng.normal(0.0, 0.003, size=(4, 2))
        # The ball rolls, then is kicked at frame 400 (a jump in velocity).
        bx = 0.4 * t if k < 400 else 0.4 * t + 2.5 * (t - 400 * PERIOD_S)
        balls = (BallDetection(bx + noise[0, 0], -0.2 + noise[0, 1], 0.9),)
        if k == 250:
            balls = (BallDetection(bx + 1.0, 0.8, 0.9),)  # a one-frame outlier
        if 500 <= k < 510:
            balls = ()  # hidden under a robot
        robots = [robot(Team.BLUE, 1, 0.5 + 0.3 * math.cos(t) + noise[1, 0],
                        0.2 + 0.3 * math.sin(t) + noise[1, 1], 0.9 * t)]
        if not 300 <= k < 306:  # missed detections
            robots.append(robot(Team.BLUE, 2, -1.0 + noise[2, 0], 0.5 + noise[2, 1], -2.0 * t))
        heading = None if 150 <= k < 200 else 0.3  # the pattern's orientation comes and goes
        robots.append(robot(Team.YELLOW, 4, 1.5 - 0.2 * t + noise[3, 0], noise[3, 1], heading))
        out.append((t, robot_frame(k, t, *robots, balls=balls)))
        if k == 600:
            out.append((t, robot_frame(k, t - 0.004, *robots, balls=balls)))  # a late frame
    return out


def _run(frames, steady: bool, monkeypatch) -> tuple[list, WorldTracker]:
    monkeypatch.setattr(kalman, "STEADY_RELATIVE_TOLERANCE", 1e-12 if steady else -1.0)
    tracker = WorldTracker(TrackerConfig())
    estimates = []
    for t, frame in frames:
        tracker.update(frame)
        estimates.append(tracker.estimate(t + 0.005))
    return estimates, tracker


def _values(world) -> list[float]:
    values = []
    if world.ball is not None:
        b = world.ball
        values += [b.x_m, b.y_m, b.vx_mps, b.vy_mps]
    for r in world.robots:
        values += [r.x_m, r.y_m, math.cos(r.heading_rad), math.sin(r.heading_rad),
                   r.vx_mps, r.vy_mps, r.omega_radps]
    return values


def test_steady_shortcut_gives_filterpys_estimates(monkeypatch):
    frames = _scene(900, seed=5)
    fast, fast_tracker = _run(frames, True, monkeypatch)
    full, full_tracker = _run(frames, False, monkeypatch)
    counters = fast_tracker.counters
    # The shortcut did most of the work, and every exceptional event still happened.
    assert counters.steady_updates > 0.8 * counters.measurements_used
    assert full_tracker.counters.steady_updates == 0
    assert counters.reinitialisations == full_tracker.counters.reinitialisations >= 1
    assert counters.measurements_gated == full_tracker.counters.measurements_gated >= 2
    assert counters.late_frames == 1 and counters.objects_lost == 0
    for k, (a, b) in enumerate(zip(fast, full)):
        assert [(r.team, r.robot_id) for r in a.robots] == [(r.team, r.robot_id)
                                                            for r in b.robots], k
        assert (a.ball is None) == (b.ball is None), k
        np.testing.assert_allclose(_values(a), _values(b), rtol=0, atol=1e-9, err_msg=str(k))


def test_steady_gain_is_the_riccati_solution(monkeypatch):
    """The gain the shortcut uses is the discrete Riccati solution (scipy, by another method)."""
    _, tracker = _run(_scene(200, seed=6), True, monkeypatch)
    track = tracker._robots[(0, 1)]
    assert track.steady is not None
    gain = np.array(track.steady.gain)
    config = tracker.config
    gain_xy, _ = steady_state_gain(PERIOD_S, config.robot_accel_psd, config.robot_sigma_m)
    gain_heading, _ = steady_state_gain(PERIOD_S, config.robot_angular_accel_psd,
                                        config.robot_heading_sigma_rad)
    np.testing.assert_allclose([gain[0, 0], gain[3, 0]], gain_xy.ravel(), rtol=1e-9)
    np.testing.assert_allclose([gain[2, 2], gain[5, 2]], gain_heading.ravel(), rtol=1e-9)


@pytest.mark.parametrize("jitter_s", [1e-6, 2e-4])
def test_jittered_clock_takes_filterpys_full_path(monkeypatch, jitter_s):
    """Frame periods that differ by more than float rounding never use a fixed gain."""
    _, tracker = _run(_scene(300, seed=7, jitter_s=jitter_s), True, monkeypatch)
    assert tracker.counters.steady_updates == 0
    assert tracker.counters.measurements_used > 1000


def test_steady_path_gives_a_new_state_array_every_frame(monkeypatch):
    """Like filterpy: a caller that keeps ``filter.x`` of every frame keeps the history."""
    frames = _scene(120, seed=8)
    monkeypatch.setattr(kalman, "STEADY_RELATIVE_TOLERANCE", 1e-12)
    tracker = WorldTracker(TrackerConfig())
    kept = []
    for _, frame in frames[:120]:
        tracker.update(frame)
        kept.append(tracker.robot_filter(Team.BLUE, 1).x)
    assert tracker.counters.steady_updates > 0
    assert len({id(x) for x in kept}) == len(kept)
    xs = [x[0, 0] for x in kept]
    assert xs[100] != xs[119]


def test_steady_gate_rejects_a_nan_detection_like_the_full_path(monkeypatch):
    """Only direct API callers can send NaN (the vision decoder refuses it); it is gated."""
    for steady in (True, False):
        monkeypatch.setattr(kalman, "STEADY_RELATIVE_TOLERANCE", 1e-12 if steady else -1.0)
        tracker = WorldTracker(TrackerConfig())
        for k in range(200):
            tracker.update(robot_frame(k, k * PERIOD_S, robot(Team.BLUE, 1, 0.5, 0.2, 0.3)))
        assert (tracker.counters.steady_updates > 0) == steady
        tracker.update(robot_frame(200, 200 * PERIOD_S, robot(Team.BLUE, 1, math.nan, 0.2, 0.3)))
        assert tracker.counters.measurements_gated == 1
        state = tracker.estimate(200 * PERIOD_S).robot(Team.BLUE, 1)
        assert state.x_m == pytest.approx(0.5, abs=1e-3)
