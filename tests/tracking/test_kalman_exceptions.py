"""Exceptional situations: kicks, deflections, missed and false detections, robots coming and
going, heading wrap-around. Expected values come from the scene geometry, not from the tracker."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from framework.tracking import TrackerConfig, WorldTracker
from framework.world.detections import MERGED_CAMERA, BallDetection, CameraFrame
from framework.world.state import Team
from tests.tracking.reference import error_covariance_at_constant_velocity
from tests.tracking.scenes import PERIOD_S, ball_frame, robot, robot_frame

SIGMA = 0.003


def run_ball(positions_at, frames: int, seed: int = 0, config: TrackerConfig | None = None,
             period_s: float = PERIOD_S):
    """Feed one noisy ball (``positions_at(t) -> (x, y)`` or None) and collect estimates."""
    rng = np.random.default_rng(seed)
    tracker = WorldTracker(config)
    estimates = []
    for k in range(frames):
        t = k * period_s
        position = positions_at(t)
        if position is None:
            tracker.update(ball_frame(k, t))
        else:
            tracker.update(ball_frame(k, t, (position[0] + rng.normal(0, SIGMA),
                                             position[1] + rng.normal(0, SIGMA))))
        estimates.append(tracker.estimate(t).ball)
    return tracker, estimates


@pytest.mark.parametrize("speed", [2.0, 5.0, 8.0])
@pytest.mark.parametrize("phase", [0.1, 0.5, 0.9])
def test_kicked_ball_is_followed_within_four_frames(speed, phase):
    """A ball at rest kicked to ``speed`` between frames 60 and 61 (``phase`` of the way)."""
    t_kick = (60 + phase) * PERIOD_S
    def truth(t):
        return 0.5 + (speed * (t - t_kick) if t > t_kick else 0.0), -0.3
    tracker, estimates = run_ball(truth, 100, seed=int(speed * 10 + phase * 10))
    assert estimates[60].vx_mps == pytest.approx(0.0, abs=0.25)
    # Frame 61 is the first after the kick; by frame 64 (4 frames, 67 ms) the estimate must be
    # on the ball and at its speed, and stay there. 0.5 m/s is about 4 sigma of the velocity of
    # a re-initialised filter (3-point fit: 0.13 m/s).
    for k in range(64, 100):
        ball = estimates[k]
        x_true, y_true = truth(k * PERIOD_S)
        assert abs(ball.x_m - x_true) < 0.02, k
        assert abs(ball.y_m - y_true) < 0.02, k
        assert ball.vx_mps == pytest.approx(speed, abs=0.5), k
        assert ball.vy_mps == pytest.approx(0.0, abs=0.5), k
    assert tracker.counters.reinitialisations == 1
    assert tracker.counters.objects_lost == 0


@pytest.mark.parametrize("phase", [0.2, 0.7])
def test_deflected_ball_reverses_within_four_frames(phase):
    """A ball at 3 m/s hits a robot's front at x = 1 m and comes back at 0.65 * 3 m/s (the
    seed's tangential coefficient e1 used here as a plain reversal)."""
    t_hit = (60 + phase) * PERIOD_S
    v_in, v_out = 3.0, -0.65 * 3.0
    x_hit = 1.0

    def truth(t):
        if t <= t_hit:
            return x_hit + v_in * (t - t_hit), 0.2
        return x_hit + v_out * (t - t_hit), 0.2

    tracker, estimates = run_ball(truth, 100, seed=5)
    assert estimates[59].vx_mps == pytest.approx(v_in, abs=0.25)
    for k in range(64, 100):
        ball = estimates[k]
        assert ball.vx_mps == pytest.approx(v_out, abs=0.5), k
        assert abs(ball.x_m - truth(k * PERIOD_S)[0]) < 0.02, k
    assert tracker.counters.reinitialisations == 1


def test_gentle_kick_is_followed_without_reinitialisation():
    """0.3 m/s moves the ball 5 mm per frame: inside the gate, the filter itself follows.

    Without noise the steady-state filter (position gain 0.63, velocity gain 18.4 /s) reaches
    90 % of a velocity step in about 5 frames; allow 8.
    """
    t_kick = 60.5 * PERIOD_S
    def truth(t):
        return (0.3 * (t - t_kick) if t > t_kick else 0.0), 0.0
    tracker, estimates = run_ball(truth, 120, seed=9)
    for k in range(69, 120):
        assert estimates[k].vx_mps == pytest.approx(0.3, abs=0.2), k
    assert tracker.counters.reinitialisations == 0


def test_missed_ball_coasts_then_is_lost_after_coast_time():
    """Frames every 16 ms: the last detection is at t0, coast time 0.3 s = 18.75 periods, so the
    ball is reported (extrapolated) up to t0 + 0.288 s and lost from t0 + 0.304 s."""
    period = 0.016
    config = TrackerConfig()
    velocity = (1.0, 0.5)
    k_last = 50
    t0 = k_last * period

    def truth(t):
        if t > t0 + 1e-9:
            return None
        return -1.0 + velocity[0] * t, velocity[1] * t

    tracker, estimates = run_ball(truth, 100, config=config, period_s=period)
    last = estimates[k_last]
    for k in range(k_last + 1, 100):
        dt = k * period - t0
        ball = estimates[k]
        if dt <= config.ball_coast_s:
            assert ball is not None, k
            # Coasting is the constant-velocity prediction of the last estimate.
            assert ball.x_m == pytest.approx(last.x_m + last.vx_mps * dt, abs=1e-9)
            assert ball.y_m == pytest.approx(last.y_m + last.vy_mps * dt, abs=1e-9)
        else:
            assert ball is None, k
    assert [k for k in range(k_last + 1, 100) if estimates[k] is None][0] == k_last + 19
    assert tracker.counters.objects_lost == 1
    assert tracker.counters.measurements_gated == 0


def test_estimate_reports_lost_exactly_at_coast_time():
    config = TrackerConfig()
    tracker, _ = run_ball(lambda t: (0.0, 0.0), 10, config=config)
    t_last = 9 * PERIOD_S
    assert tracker.estimate(t_last + config.ball_coast_s - 1e-6).ball is not None
    assert tracker.estimate(t_last + config.ball_coast_s + 1e-6).ball is None


def test_ball_reappears_after_loss_only_after_confirmation():
    config = TrackerConfig()
    # Seen for 1 s, hidden for 0.5 s (lost), then seen again elsewhere.
    def truth(t):
        return (0.0, 0.0) if t < 1.0 else (None if t < 1.5 else (2.0, 1.0))
    tracker, estimates = run_ball(truth, 120, config=config)
    first_back = next(k for k in range(120) if k * PERIOD_S >= 1.5)
    for k in range(first_back, first_back + config.ball_confirm_detections - 1):
        assert estimates[k] is None, k
    ball = estimates[first_back + config.ball_confirm_detections - 1]
    assert ball is not None and abs(ball.x_m - 2.0) < 0.01
    assert tracker.counters.objects_appeared == 2
    assert tracker.counters.objects_lost == 1


def twin_trackers(frames_a, frames_b):
    """Run two trackers on two frame lists; return their estimates at every frame time."""
    out = []
    for frames in (frames_a, frames_b):
        tracker = WorldTracker()
        estimates = []
        for frame in frames:
            tracker.update(frame)
            estimates.append(tracker.estimate(frame.t_capture_s))
        out.append((tracker, estimates))
    return out


def rolling_ball_frames(count, seed):
    rng = np.random.default_rng(seed)
    return [ball_frame(k, k * PERIOD_S, (1.0 + 0.8 * k * PERIOD_S + rng.normal(0, SIGMA),
                                         1.0 + rng.normal(0, SIGMA))) for k in range(count)]


def test_single_false_ball_far_away_does_not_move_estimate():
    clean = rolling_ball_frames(80, seed=11)
    dirty = list(clean)
    # Frame 40: the real ball is not seen; one false blob appears 3 m away.
    dirty[40] = ball_frame(40, 40 * PERIOD_S, (-2.0, -0.5))
    clean[40] = ball_frame(40, 40 * PERIOD_S)
    (clean_tracker, clean_est), (dirty_tracker, dirty_est) = twin_trackers(clean, dirty)
    for k in range(80):
        assert dirty_est[k] == clean_est[k], k
    assert dirty_tracker.counters.measurements_gated == 1
    assert dirty_tracker.counters.reinitialisations == 0


def test_false_ball_next_to_real_one_is_ignored_even_if_more_confident():
    clean = rolling_ball_frames(80, seed=12)
    dirty = list(clean)
    for k in (30, 31, 45):
        real = clean[k].balls[0]
        false_blob = BallDetection(0.2, -1.5, confidence=1.0)
        dimmer_real = BallDetection(real.x_m, real.y_m, confidence=0.4)
        dirty[k] = CameraFrame(MERGED_CAMERA, k, k * PERIOD_S, k * PERIOD_S,
                               (false_blob, dimmer_real))
    (_, clean_est), (dirty_tracker, dirty_est) = twin_trackers(clean, dirty)
    for k in range(80):
        assert dirty_est[k] == clean_est[k], k
    assert dirty_tracker.counters.reinitialisations == 0


def test_two_agreeing_outliers_are_not_enough_to_reinitialise():
    """A reflection seen twice in the same place while the ball is hidden is still ignored."""
    clean = rolling_ball_frames(80, seed=13)
    dirty = list(clean)
    for k in (40, 41):
        clean[k] = ball_frame(k, k * PERIOD_S)
        dirty[k] = ball_frame(k, k * PERIOD_S, (-1.0, 1.5))
    (_, clean_est), (dirty_tracker, dirty_est) = twin_trackers(clean, dirty)
    assert dirty_est == clean_est
    assert dirty_tracker.counters.reinitialisations == 0


def robot_run(detections_at, frames, config=None, period_s=PERIOD_S):
    """``detections_at(k, t) -> list of RobotDetection``; returns the tracker and estimates."""
    tracker = WorldTracker(config)
    estimates = []
    for k in range(frames):
        t = k * period_s
        tracker.update(robot_frame(k, t, *detections_at(k, t)))
        estimates.append(tracker.estimate(t))
    return tracker, estimates


def test_one_frame_false_robot_is_never_reported():
    def detections(k, t):
        seen = [robot(Team.BLUE, 1, -1.0 + 0.5 * t, 0.0)]
        if k == 30:
            seen.append(robot(Team.YELLOW, 7, 2.0, 1.0))
        return seen

    tracker, estimates = robot_run(detections, 90)
    assert all(world.robot(Team.YELLOW, 7) is None for world in estimates)
    assert tracker.robot_filter(Team.YELLOW, 7) is None  # the candidate was dropped
    assert tracker.counters.candidates_dropped == 1
    assert tracker.counters.objects_appeared == 1


@pytest.mark.parametrize("confirm", [1, 3, 5])
def test_robot_appearing_is_reported_after_configured_detections(confirm):
    config = TrackerConfig(robot_confirm_detections=confirm)
    first = 20

    def detections(k, t):
        return [robot(Team.YELLOW, 4, 0.5, -0.5, 1.0)] if k >= first else []

    tracker, estimates = robot_run(detections, 40, config)
    reported = [k for k in range(40) if estimates[k].robot(Team.YELLOW, 4) is not None]
    assert reported[0] == first + confirm - 1
    assert reported == list(range(first + confirm - 1, 40))
    assert tracker.counters.objects_appeared == 1


def test_robot_leaving_is_lost_after_coast_time():
    period = 0.016
    config = TrackerConfig()
    last_seen = 30  # robot_coast_s 0.5 s = 31.25 periods: reported up to frame 61, lost at 62

    def detections(k, t):
        return [robot(Team.BLUE, 2, 0.3 * t, 0.1, 0.0)] if k <= last_seen else []

    tracker, estimates = robot_run(detections, 80, config, period)
    present = [k for k in range(80) if estimates[k].robot(Team.BLUE, 2) is not None]
    assert present == list(range(2, 62))
    assert tracker.counters.objects_lost == 1
    assert tracker.robot_filter(Team.BLUE, 2) is None


def test_robot_put_down_elsewhere_is_reinitialised_there():
    def detections(k, t):
        x = 0.5 if k < 50 else -1.5
        return [robot(Team.BLUE, 5, x, 0.0, 0.3)]

    tracker, estimates = robot_run(detections, 70)
    # Frames 50-52 disagree with the prediction and agree with each other: re-initialised at
    # frame 52 (reinit_frames = 3).
    assert estimates[51].robot(Team.BLUE, 5).x_m == pytest.approx(0.5, abs=0.01)
    for k in range(52, 70):
        state = estimates[k].robot(Team.BLUE, 5)
        assert state.x_m == pytest.approx(-1.5, abs=0.01)
        assert math.hypot(state.vx_mps, state.vy_mps) < 0.1
    assert tracker.counters.reinitialisations == 1


@pytest.mark.parametrize("omega", [3.0, -3.0, 8.0])
def test_heading_across_pi_has_no_jump_and_correct_omega(omega):
    """A robot spinning at ``omega`` through +-pi, heading noise 0.02 rad.

    Tolerances from the Lyapunov analysis of the heading filter (tests/tracking/reference.py):
    per-frame omega error sigma_w (about 0.40 rad/s with the defaults) and heading error
    sigma_h (about 0.015 rad). Every frame must be within 5 sigma, which for |omega| >= 3 rad/s
    also means the sign of omega is never wrong.
    """
    config = TrackerConfig()
    errors = error_covariance_at_constant_velocity(
        PERIOD_S, config.robot_angular_accel_psd, config.robot_heading_sigma_rad)
    sigma_h, sigma_w = np.sqrt(np.diag(errors))
    assert 5 * sigma_w < 3.0
    rng = np.random.default_rng(21)
    start = math.pi - 1.0 if omega > 0 else -math.pi + 1.0

    def detections(k, t):
        heading = start + omega * t + rng.normal(0, config.robot_heading_sigma_rad)
        return [robot(Team.YELLOW, 1, 0.0, 0.0, heading)]

    _, estimates = robot_run(detections, 150, config)
    states = [world.robot(Team.YELLOW, 1) for world in estimates[2:]]
    for before, after in zip(states, states[1:]):
        assert -math.pi < after.heading_rad <= math.pi
        step = math.remainder(after.heading_rad - before.heading_rad, math.tau)
        # A jump through the wrong side of the circle would be a step near 2 pi.
        assert abs(step - omega * PERIOD_S) < 0.1
    assert any(abs(s.heading_rad) > 3.0 for s in states)  # it did turn through +-pi
    omegas = []
    for k, state in enumerate(states[40:], start=42):
        truth = math.remainder(start + omega * k * PERIOD_S, math.tau)
        assert abs(math.remainder(state.heading_rad - truth, math.tau)) < 5 * sigma_h
        assert abs(state.omega_radps - omega) < 5 * sigma_w
        assert math.copysign(1.0, state.omega_radps) == math.copysign(1.0, omega)
        omegas.append(state.omega_radps)
    # ~108 frames with a filter memory of ~5 frames: about 20 independent samples.
    assert abs(np.mean(omegas) - omega) < 3 * sigma_w / math.sqrt(20)


def test_robot_without_orientation_keeps_tracking_position():
    def detections(k, t):
        heading = 0.7 if k < 30 or k > 40 else None
        return [robot(Team.BLUE, 0, 1.0 * t, 0.0, heading)]

    tracker, estimates = robot_run(detections, 60)
    for k in range(30, 41):
        state = estimates[k].robot(Team.BLUE, 0)
        assert state.x_m == pytest.approx(k * PERIOD_S, abs=0.01)
        assert state.heading_rad == pytest.approx(0.7, abs=0.05)
    assert tracker.counters.measurements_gated == 0


def test_robots_sorted_by_team_then_id():
    seen = [robot(Team.YELLOW, 2, 0, 0), robot(Team.BLUE, 9, 1, 0), robot(Team.YELLOW, 0, 2, 0),
            robot(Team.BLUE, 3, 3, 0)]
    _, estimates = robot_run(lambda k, t: seen, 5)
    order = [(r.team, r.robot_id) for r in estimates[-1].robots]
    assert order == [(Team.BLUE, 3), (Team.BLUE, 9), (Team.YELLOW, 0), (Team.YELLOW, 2)]


def test_estimate_does_not_change_the_filters():
    tracker, _ = robot_run(lambda k, t: [robot(Team.BLUE, 1, 0.5 * t, 0, 2.0 * t)], 30)
    tracker.update(ball_frame(30, 30 * PERIOD_S, (0.1, 0.1)))
    kf = tracker.robot_filter(Team.BLUE, 1)
    x, p = kf.x.copy(), kf.P.copy()
    first = tracker.estimate(30 * PERIOD_S + 0.1)
    tracker.estimate(30 * PERIOD_S + 5.0)
    assert tracker.estimate(30 * PERIOD_S + 0.1) == first
    np.testing.assert_array_equal(kf.x, x)
    np.testing.assert_array_equal(kf.P, p)
    state = first.robot(Team.BLUE, 1)
    assert state.x_m == pytest.approx(0.5 * (30 * PERIOD_S + 0.1), abs=0.01)


def test_late_frame_is_applied_without_predicting_backwards():
    tracker, _ = run_ball(lambda t: (0.0, 0.0), 30)
    before = copy.deepcopy(tracker.ball_filter.P)
    tracker.update(ball_frame(30, 29 * PERIOD_S - 0.005, (0.001, 0.0)))
    assert tracker.time_s == pytest.approx(29 * PERIOD_S)
    assert tracker.counters.late_frames == 1
    # An update without a prediction can only shrink the covariance.
    assert tracker.ball_filter.P[0, 0] < before[0, 0]


def test_vision_clock_restart_drops_every_track():
    tracker, _ = run_ball(lambda t: (0.0, 0.0), 30)
    tracker.update(ball_frame(0, 0.0, (1.0, 1.0)))  # 0.48 s back: a late frame, kept
    assert tracker.counters.clock_resets == 0
    tracker.update(ball_frame(0, -5.0, (1.0, 1.0)))
    assert tracker.counters.clock_resets == 1
    assert tracker.estimate(-5.0).ball is None
    assert tracker.time_s == -5.0


def test_before_any_frame_the_world_is_empty():
    world = WorldTracker().estimate(3.0)
    assert world.time_s == 3.0 and world.ball is None and world.robots == ()


@pytest.mark.parametrize("field, value", [
    ("ball_sigma_m", 0.0), ("reinit_frames", 1), ("ball_coast_s", -0.1),
    ("robot_confirm_detections", 0),
])
def test_invalid_config_is_refused(field, value):
    with pytest.raises(ValueError, match=field):
        TrackerConfig(**{field: value})


def test_unmerged_duplicate_robot_uses_the_most_confident_detection():
    def detections(k, t):
        return [robot(Team.BLUE, 6, 2.0, 2.0, 0.0, confidence=0.2),
                robot(Team.BLUE, 6, 0.4 * t, 0.0, 0.0, confidence=0.9)]

    tracker, estimates = robot_run(detections, 30)
    state = estimates[-1].robot(Team.BLUE, 6)
    assert state.x_m == pytest.approx(0.4 * 29 * PERIOD_S, abs=0.01)
    assert tracker.counters.measurements_gated == 0
