"""The tracker's Kalman filter against numbers computed independently of framework.tracking
(see ``tests/tracking/reference.py``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from framework.tracking import TrackerConfig, WorldTracker, constant_velocity_model
from framework.world.state import Team
from tests.tracking.reference import (
    error_covariance_at_constant_velocity,
    steady_state_gain,
    van_loan,
)
from tests.tracking.scenes import PERIOD_S, ball_frame, noisy_ball_track, robot, robot_frame


def test_model_matrices_match_van_loan_discretisation():
    transition, noise = constant_velocity_model(0.021, (0.7, 3.0))
    for axis, q in enumerate((0.7, 3.0)):
        f, qd = van_loan(0.021, q)
        index = [axis, 2 + axis]
        np.testing.assert_allclose(transition[np.ix_(index, index)], f, rtol=1e-12)
        np.testing.assert_allclose(noise[np.ix_(index, index)], qd, rtol=1e-9)
    # Axes are independent: nothing couples x to y.
    assert transition[0, 3] == 0.0 and noise[0, 1] == 0.0 and noise[0, 3] == 0.0


def test_ball_gain_converges_to_riccati_solution():
    config = TrackerConfig()
    tracker = WorldTracker(config)
    frame = noisy_ball_track(lambda t: (0.3 * t, -0.1 * t), config.ball_sigma_m, seed=1)
    for k in range(600):
        tracker.update(frame(k))
    gain, _ = steady_state_gain(PERIOD_S, config.ball_accel_psd, config.ball_sigma_m)
    k_filter = tracker.ball_filter.K
    # x axis: rows (x, vx), column x; the y axis must be the same and uncoupled.
    np.testing.assert_allclose([k_filter[0, 0], k_filter[2, 0]], gain.ravel(), rtol=1e-6)
    np.testing.assert_allclose([k_filter[1, 1], k_filter[3, 1]], gain.ravel(), rtol=1e-6)
    assert abs(k_filter[0, 1]) < 1e-12 and abs(k_filter[2, 1]) < 1e-12


def test_robot_heading_gain_converges_to_riccati_solution():
    config = TrackerConfig()
    tracker = WorldTracker(config)
    for k in range(600):
        t = k * PERIOD_S
        tracker.update(robot_frame(k, t, robot(Team.BLUE, 3, 0.5, 0.5, 1.0 * t)))
    gain_heading, _ = steady_state_gain(
        PERIOD_S, config.robot_angular_accel_psd, config.robot_heading_sigma_rad)
    gain_xy, _ = steady_state_gain(PERIOD_S, config.robot_accel_psd, config.robot_sigma_m)
    k_filter = tracker.robot_filter(Team.BLUE, 3).K
    np.testing.assert_allclose([k_filter[2, 2], k_filter[5, 2]], gain_heading.ravel(), rtol=1e-6)
    np.testing.assert_allclose([k_filter[0, 0], k_filter[3, 0]], gain_xy.ravel(), rtol=1e-6)


def test_variable_dt_matches_a_reference_filter_step_by_step():
    """Irregular capture times: the tracker's x and P equal a plain-numpy filter's."""
    config = TrackerConfig()
    rng = np.random.default_rng(7)
    times = np.cumsum(rng.uniform(0.008, 0.035, size=80))
    zs = np.column_stack([1.2 * times, 0.4 - 0.8 * times]) + rng.normal(0, 0.003, (80, 2))
    tracker = WorldTracker(config)
    q = config.ball_accel_psd
    r = config.ball_sigma_m**2
    # Reference: per axis [p, v], initialised as the tracker documents (first measurement,
    # zero velocity, variances sigma^2 and initial speed sigma^2).
    x = [np.array([zs[0, axis], 0.0]) for axis in range(2)]
    p = [np.diag([r, config.ball_initial_speed_sigma_mps**2]) for _ in range(2)]
    tracker.update(ball_frame(0, times[0], tuple(zs[0])))
    for k in range(1, 80):
        dt = times[k] - times[k - 1]
        f, qd = van_loan(dt, q)
        for axis in range(2):
            x[axis] = f @ x[axis]
            p[axis] = f @ p[axis] @ f.T + qd
            s = p[axis][0, 0] + r
            gain = p[axis][:, 0] / s
            x[axis] = x[axis] + gain * (zs[k, axis] - x[axis][0])
            p[axis] = p[axis] - np.outer(gain, p[axis][0, :])
        tracker.update(ball_frame(k, times[k], tuple(zs[k])))
        kf = tracker.ball_filter
        for axis in range(2):
            index = [axis, 2 + axis]
            np.testing.assert_allclose(kf.x[index, 0], x[axis], rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(kf.P[np.ix_(index, index)], p[axis], rtol=1e-7,
                                       atol=1e-15)
    assert tracker.counters.measurements_gated == 0


@pytest.mark.parametrize("seed", [2, 3])
def test_velocity_converges_to_truth_at_constant_velocity(seed):
    """Velocity error: unbiased, and as large as the Lyapunov analysis predicts.

    The error of the steady-state filter on an unaccelerated ball has standard deviation
    sigma_v from the Lyapunov equation (about 0.063 m/s with the defaults). Over 1000 frames
    with a filter memory of roughly 5 frames there are about 200 independent samples: the mean
    error is then within 3 * sigma_v / sqrt(200) (about 0.013 m/s) and the measured RMS within
    about 15 % of sigma_v (4 standard errors of an RMS from 200 samples: 4 / sqrt(400) = 0.2;
    we allow 25 %).
    """
    config = TrackerConfig()
    truth_v = (1.5, -0.7)
    tracker = WorldTracker(config)
    frame = noisy_ball_track(lambda t: (-2.0 + truth_v[0] * t, 1.0 + truth_v[1] * t),
                             config.ball_sigma_m, seed=seed)
    errors = []
    for k in range(1100):
        tracker.update(frame(k))
        if k >= 100:  # one filter memory many times over: the start-up transient is gone
            ball = tracker.estimate(k * PERIOD_S).ball
            errors.append((ball.vx_mps - truth_v[0], ball.vy_mps - truth_v[1]))
    errors = np.array(errors)
    sigma_v = math.sqrt(error_covariance_at_constant_velocity(
        PERIOD_S, config.ball_accel_psd, config.ball_sigma_m)[1, 1])
    assert 0.05 < sigma_v < 0.08  # the defaults are what the docs say they are
    assert np.all(np.abs(errors.mean(axis=0)) < 3 * sigma_v / math.sqrt(200))
    rms = np.sqrt((errors**2).mean(axis=0))
    assert np.all(np.abs(rms / sigma_v - 1.0) < 0.25)
    # Converged: never further off than 5 sigma_v once the transient is over.
    assert np.abs(errors).max() < 5 * sigma_v


def test_filtered_position_error_is_below_measurement_noise():
    config = TrackerConfig()
    sigma = config.ball_sigma_m
    tracker = WorldTracker(config)
    def truth(t):  # ~0.9 m/s, gentle
        return 3.0 * math.cos(0.3 * t), 2.0 * math.sin(0.3 * t)
    frame = noisy_ball_track(truth, sigma, seed=4)
    filtered = []
    raw = []
    for k in range(1200):
        f = frame(k)
        tracker.update(f)
        if k >= 100:
            ball = tracker.estimate(f.t_capture_s).ball
            x, y = truth(f.t_capture_s)
            filtered.append((ball.x_m - x, ball.y_m - y))
            raw.append((f.balls[0].x_m - x, f.balls[0].y_m - y))
    filtered_rms = np.sqrt((np.array(filtered) ** 2).mean(axis=0))
    raw_rms = np.sqrt((np.array(raw) ** 2).mean(axis=0))
    predicted = math.sqrt(error_covariance_at_constant_velocity(
        PERIOD_S, config.ball_accel_psd, sigma)[0, 0])
    assert np.all(filtered_rms < 0.85 * raw_rms)
    # The Lyapunov prediction (about 2.2 mm for 3 mm noise) holds within 20 %.
    assert np.all(np.abs(filtered_rms / predicted - 1.0) < 0.2)
