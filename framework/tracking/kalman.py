"""The Kalman filter thread: track the ball and the robots from merged vision frames.

Seed section 4.2: "The positions and velocities of objects are estimated by Kalman filter, whose
observed values are the position of the objects given from S-V Watcher and whose model is a
constant velocity motion. Furthermore, this function tackles exceptional situations by evaluating
the difference between the observed value and the estimated value."

:class:`WorldTracker` keeps one :class:`filterpy.kalman.KalmanFilter` per object:

* ball, state ``[x, y, vx, vy]`` (m, m/s), measured ``[x, y]``;
* robot, state ``[x, y, theta, vx, vy, omega]`` (m, rad, m/s, rad/s), measured
  ``[x, y, theta]`` (or ``[x, y]`` when SSL-Vision gives no orientation).

Model (constant velocity, continuous white-noise acceleration, per axis with spectral density
``q``; ``dt`` is the time between two merged frames' capture times)::

    F = [[I, dt*I],           Q = [[dt^3/3 * diag(q), dt^2/2 * diag(q)],
         [0,    I]]                [dt^2/2 * diag(q), dt     * diag(q)]]
    H = [I, 0]                R = diag(sigma^2)

"Exceptional situations" are found from the innovation ``y = z - H x`` (observed minus
estimated): a measurement whose squared Mahalanobis distance ``y^T S^-1 y`` (``S = H P H^T + R``)
exceeds the gate, and which is also further than a small minimum radius, is not used. If several
consecutive frames are rejected and their measurements agree with each other (they fit one
straight constant-velocity line at a plausible speed), the object really did something the model
did not expect (a kick, a deflection, a robot put down elsewhere) and the filter is
re-initialised from those measurements. A single outlier therefore never moves the estimate, and
a real change is followed after ``reinit_frames`` frames. Missed detections coast on the
prediction for a bounded time, then the object is reported lost. New objects are reported only
after a few consecutive detections, so a one-frame false detection never appears.

The numbers and their reasons are in :class:`TrackerConfig` and ``docs/tracking.md``.

Speed: filterpy's ``predict``/``update`` cost a few microseconds of numpy calls each, so the
tracker does everything around them without numpy allocation: all filters of one kind share one
``F`` and one ``Q`` array, refilled in place once per frame (every filter is advanced to the same
frame time, so they all use the same ``dt``); ``H`` and ``R`` are built once; gating reads the
three needed entries of ``P`` as Python floats; :meth:`WorldTracker.estimate` extrapolates the
mean in Python floats and never touches the covariance.

Steady state: the covariance recursion of a Kalman filter does not depend on the measured values,
only on ``dt``, on which measurements were applied and on the starting ``P``. A track measured
every frame at a constant frame period therefore converges to a fixed ``P`` and gain ``K`` (the
solution of the discrete Riccati equation; ``tests/tracking/reference.py`` solves it with scipy).
Once filterpy's posterior ``P`` of a track agrees with the previous frame's to
``STEADY_RELATIVE_TOLERANCE`` at the same ``dt``, the track is *steady*: while every frame brings
the same ``dt`` (to ``STEADY_DT_TOLERANCE_S``) and an accepted measurement of the same kind, its
mean is advanced with the gain filterpy computed, ``x = F x + K (z - H F x)`` in Python floats,
and ``P`` stays the fixed point filterpy reached (the "steady-state Kalman filter", Simon,
*Optimal State Estimation*, 2006, section 7.3). This is the same filter to about 1e-12 relative;
the test compares the two paths over thousands of frames. Anything else (a missed detection, a
gated measurement, a heading that comes or goes, a different ``dt``, a second frame at the same
time) first lets filterpy predict as usual and the track is no longer steady until its ``P``
converges again. A real SSL-Vision clock jitters by more than ``STEADY_DT_TOLERANCE_S``, so
there every frame takes filterpy's full path; the simulator's clock is regular.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import KalmanFilter

from framework.world.detections import BallDetection, CameraFrame, RobotDetection
from framework.world.state import BallState, RobotState, Team, WorldState
from framework.world.units import wrap_angle

# Robots are keyed by (team index, id): tuples of ints hash in C, while Enum members hash in
# Python, which showed up in profiles. The index order is also the reporting order.
_TEAMS = (Team.BLUE, Team.YELLOW)

STEADY_RELATIVE_TOLERANCE = 1e-12
"""A track is steady when every entry of its posterior P moved by at most this fraction."""
STEADY_DT_TOLERANCE_S = 1e-9
"""Frame periods that differ by at most this (s) count as equal: float rounding of k/60."""

# Measurement kinds (a steady gain is only valid for the kind it converged with).
_BALL = 0
_ROBOT_POSITION = 2
_ROBOT_POSE = 3


@dataclass(frozen=True)
class TrackerConfig:
    """Parameters of the world tracker. Every default is explained in ``docs/tracking.md``.

    Measurement noise (standard deviations of one SSL-Vision detection after merging):

    Attributes:
        ball_sigma_m: ball position noise (m). Default 0.003 m: SSL-Vision's blob centre jitters
            by 1-2 mm on a still ball; the rest covers the calibration mismatch of two cameras in
            the overlap.
        robot_sigma_m: robot position noise (m). Default 0.003 m, for the same reasons.
        robot_heading_sigma_rad: robot orientation noise (rad). Default 0.02 rad (about 1 deg),
            the jitter of SSL-Vision's pattern orientation.

    Process noise (spectral densities of the white-noise acceleration):

    Attributes:
        ball_accel_psd: ball, per axis (m^2/s^3). Default 0.5. Rule of thumb for this model
            (Bar-Shalom): velocity changes by about ``sqrt(q * dt)`` per step, so ``q`` is about
            ``a_max^2 * dt``. Apart from collisions (handled by re-initialisation) the largest
            ball acceleration is sliding friction just after a kick, 3-4 m/s^2, giving
            ``q`` = 0.2-0.3; 0.5 leaves margin. Velocity noise on a ball at constant velocity is
            then about 0.06 m/s at 60 Hz.
        robot_accel_psd: robot, per axis (m^2/s^3). Default 0.5: the seed's robot acceleration
            2.6 m/s^2 (Table 4) gives ``a_max^2 * dt`` = 0.11; robots change their acceleration
            abruptly (a new command every frame, bumps), so we take about four times that.
        robot_angular_accel_psd: robot heading (rad^2/s^3). Default 20: 2.6 m/s^2 at the wheels
            and about 0.08 m from wheel to centre is about 33 rad/s^2, and
            ``33^2 * dt`` = 18.

    Initial uncertainty of a new (or re-initialised from one point) track:

    Attributes:
        ball_initial_speed_sigma_mps: default 3 m/s; a ball may appear already rolling.
        robot_initial_speed_sigma_mps: default 1.5 m/s.
        robot_initial_omega_sigma_radps: default 4 rad/s.

    Gating (the seed's "difference between the observed value and the estimated value"):

    Attributes:
        ball_gate_chi2: a ball candidate is accepted if its squared Mahalanobis distance is at
            most this. Default 16.0: the chi-square(2) 99.97 % quantile, so a correct measurement
            is rejected about once in 3000 frames (once a minute at 60 Hz).
        ball_gate_min_m: a ball candidate this close (m) to the prediction is always accepted,
            so an over-confident filter cannot reject the ball it is tracking. Default 0.015 m.
        robot_gate_chi2: as ``ball_gate_chi2`` for robot positions. Default 16.0.
        robot_gate_min_m: as ``ball_gate_min_m`` for robots. Default 0.05 m: robots bump into
            each other; a few centimetres of sudden displacement is a push, not an outlier.

    Re-initialisation (a kick, a deflection, an object moved by hand):

    Attributes:
        reinit_frames: after this many consecutive frames whose measurements all failed the gate
            but agree with each other, the filter restarts from them. Default 3: two agreeing
            outliers can still be a reflection that sits still; three on one straight line at a
            plausible speed are the object. A kicked ball is then followed after 3 frames (50 ms).
        reinit_agree_m: the measurements agree if none is further than this (m) from the
            least-squares constant-velocity line through them. Default 0.02 m (about 6 sigma).
        ball_max_speed_mps: fastest plausible ball (m/s). Default 12: the seed's 10 m/s shoot
            plus margin.
        robot_max_speed_mps: fastest plausible robot (m/s). Default 5.

    Lifetime:

    Attributes:
        ball_coast_s: a confirmed ball with no accepted measurement for longer than this (s) is
            lost. Default 0.3 s: a ball hidden under a robot's dribbler for a moment keeps its
            estimate; after that, 0.3 s of extrapolation is worse than saying "not seen".
        robot_coast_s: the same for robots. Default 0.5 s: robots move slowly and are rarely
            hidden, so their prediction stays useful longer.
        ball_confirm_detections: a new ball is reported after this many consecutive detections.
            Default 3.
        robot_confirm_detections: the same for a new robot. Default 3.
        tentative_timeout_s: detections of a not-yet-confirmed object count as consecutive if no
            gap between them is longer than this (s); otherwise the candidate is dropped.
            Default 0.05 s, three frames at 60 Hz, so a frame that lacks one camera does not reset
            the count.
        clock_reset_s: a frame more than this (s) older than the tracker's time means the vision
            clock restarted; every track is dropped. Default 1 s. Frames older by less are applied
            at the tracker's current time (no backwards prediction).
    """

    ball_sigma_m: float = 0.003
    robot_sigma_m: float = 0.003
    robot_heading_sigma_rad: float = 0.02
    ball_accel_psd: float = 0.5
    robot_accel_psd: float = 0.5
    robot_angular_accel_psd: float = 20.0
    ball_initial_speed_sigma_mps: float = 3.0
    robot_initial_speed_sigma_mps: float = 1.5
    robot_initial_omega_sigma_radps: float = 4.0
    ball_gate_chi2: float = 16.0
    ball_gate_min_m: float = 0.015
    robot_gate_chi2: float = 16.0
    robot_gate_min_m: float = 0.05
    reinit_frames: int = 3
    reinit_agree_m: float = 0.02
    ball_max_speed_mps: float = 12.0
    robot_max_speed_mps: float = 5.0
    ball_coast_s: float = 0.3
    robot_coast_s: float = 0.5
    ball_confirm_detections: int = 3
    robot_confirm_detections: int = 3
    tentative_timeout_s: float = 0.05
    clock_reset_s: float = 1.0

    def __post_init__(self) -> None:
        positive = (
            "ball_sigma_m", "robot_sigma_m", "robot_heading_sigma_rad", "ball_accel_psd",
            "robot_accel_psd", "robot_angular_accel_psd", "ball_initial_speed_sigma_mps",
            "robot_initial_speed_sigma_mps", "robot_initial_omega_sigma_radps", "ball_gate_chi2",
            "robot_gate_chi2", "reinit_agree_m", "ball_max_speed_mps", "robot_max_speed_mps",
            "clock_reset_s",
        )
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"TrackerConfig.{name} must be > 0, got {getattr(self, name)}")
        for name in ("ball_gate_min_m", "robot_gate_min_m", "ball_coast_s", "robot_coast_s",
                     "tentative_timeout_s"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"TrackerConfig.{name} must be >= 0, got {getattr(self, name)}")
        if self.reinit_frames < 2:
            raise ValueError(
                f"TrackerConfig.reinit_frames must be >= 2 (one rejected frame alone is an "
                f"outlier, not a new motion), got {self.reinit_frames}"
            )
        for name in ("ball_confirm_detections", "robot_confirm_detections"):
            if getattr(self, name) < 1:
                raise ValueError(f"TrackerConfig.{name} must be >= 1, got {getattr(self, name)}")


@dataclass(frozen=True)
class TrackerCounters:
    """What the :class:`WorldTracker` has done since it was created (or reset).

    Attributes:
        updates: frames passed to :meth:`WorldTracker.update`.
        measurements_used: detections that updated a filter.
        measurements_gated: detections rejected by the gate (outliers, or the first frames of a
            motion the model did not expect).
        reinitialisations: filters restarted from consecutive agreeing rejected measurements.
        objects_appeared: objects confirmed after ``*_confirm_detections`` detections.
        objects_lost: confirmed objects dropped after coasting for ``*_coast_s``.
        candidates_dropped: unconfirmed objects dropped (false detections, as far as we know).
        late_frames: frames older than the tracker's time, applied without prediction.
        clock_resets: vision clock restarts (every track dropped).
        steady_updates: measurements applied with a converged track's fixed gain (part of
            ``measurements_used``; see the module doc).
    """

    updates: int = 0
    measurements_used: int = 0
    measurements_gated: int = 0
    reinitialisations: int = 0
    objects_appeared: int = 0
    objects_lost: int = 0
    candidates_dropped: int = 0
    late_frames: int = 0
    clock_resets: int = 0
    steady_updates: int = 0


def constant_velocity_model(
    dt_s: float, accel_psds: Iterable[float]
) -> tuple[np.ndarray, np.ndarray]:
    """The transition matrix F and process noise Q of the constant-velocity model.

    State layout: all positions first, then the velocities in the same order
    (``[p_1..p_n, v_1..v_n]``). Each axis is an independent continuous white-noise acceleration
    model with spectral density ``q_i``::

        F_i = [[1, dt],   Q_i = q_i * [[dt^3/3, dt^2/2],
               [0,  1]]                [dt^2/2, dt    ]]

    Args:
        dt_s: time step (s).
        accel_psds: spectral density of each axis' acceleration noise ((unit/s^2)^2 * s, i.e.
            m^2/s^3 for a position, rad^2/s^3 for an angle).

    Returns:
        ``(F, Q)``, each of shape (2n, 2n).
    """
    psds = list(accel_psds)
    n = len(psds)
    transition = np.eye(2 * n)
    noise = np.zeros((2 * n, 2 * n))
    _fill_model(transition, noise, dt_s, psds)
    return transition, noise


def _fill_model(transition: np.ndarray, noise: np.ndarray, dt_s: float, psds) -> None:
    """Write F and Q for ``dt_s`` into existing arrays (no allocation: called every frame)."""
    n = len(psds)
    dt2 = dt_s * dt_s / 2.0
    dt3 = dt_s * dt_s * dt_s / 3.0
    for i, q in enumerate(psds):
        transition[i, n + i] = dt_s
        noise[i, i] = q * dt3
        noise[i, n + i] = noise[n + i, i] = q * dt2
        noise[n + i, n + i] = q * dt_s


def _small_inverse(matrix: np.ndarray) -> np.ndarray:
    """Inverse of a 2x2 or 3x3 matrix by cofactors; ``np.linalg.inv`` for anything else.

    Installed as filterpy's ``KalmanFilter.inv`` hook (filterpy documents it for swapping the
    inverse). The innovation covariance S is 2x2 or 3x3 and symmetric positive definite, and
    ``np.linalg.inv`` spends about 4 us on the checks and dispatch a LAPACK call needs; this costs
    about 1.4 us. Called once per measurement, that is roughly a tenth of the tracker's time.
    """
    size = matrix.shape[0]
    if size == 2:
        a, b, c, d = matrix.ravel().tolist()
        r = 1.0 / (a * d - b * c)
        return np.array([[d * r, -b * r], [-c * r, a * r]])
    if size == 3:
        a, b, c, d, e, f, g, h, i = matrix.ravel().tolist()
        co_a = e * i - f * h
        co_b = f * g - d * i
        co_c = d * h - e * g
        r = 1.0 / (a * co_a + b * co_b + c * co_c)
        return np.array([
            [co_a * r, (c * h - b * i) * r, (b * f - c * e) * r],
            [co_b * r, (a * i - c * g) * r, (c * d - a * f) * r],
            [co_c * r, (b * g - a * h) * r, (a * e - b * d) * r],
        ])
    return np.linalg.inv(matrix)


class _Steady:
    """A converged track's fixed gain and gate, read as Python floats (see the module doc)."""

    __slots__ = ("dt_s", "kind", "gain", "s00", "s01", "s11")

    def __init__(self, kf: KalmanFilter, dt_s: float, kind: int, r: float) -> None:
        self.dt_s = dt_s
        self.kind = kind
        self.gain = tuple(tuple(row) for row in kf.K.tolist())
        prior = kf.P_prior
        n = prior.shape[0]
        # The gate's innovation covariance, as _update_ball/_update_robots compute it.
        self.s00 = prior.item(0) + r
        self.s01 = prior.item(1)
        self.s11 = prior.item(n + 1) + r


class _Track:
    """One object's filter and bookkeeping (internal, mutable)."""

    __slots__ = ("kf", "t_meas_s", "hits", "confirmed", "rejected", "steady", "pending",
                 "last_post", "last_dt_s", "last_kind", "last_index")

    def __init__(self, kf: KalmanFilter, t_s: float, history: int) -> None:
        self.kf = kf
        self.t_meas_s = t_s
        self.hits = 1
        self.confirmed = False
        # Rejected frames since the last accepted measurement: (time, candidate tuples).
        self.rejected: deque = deque(maxlen=history)
        self.reset_steady()

    def reset_steady(self) -> None:
        """Forget convergence (a new filter, or P about to change)."""
        self.steady: _Steady | None = None
        # True while this frame's prediction is deferred to the steady-state update.
        self.pending = False
        self.last_post: np.ndarray | None = None
        self.last_dt_s: float | None = None
        self.last_kind = -1
        self.last_index = -1


class WorldTracker:
    """Kalman filters for the ball and every robot, fed with merged vision frames.

    A state machine with no I/O and no clock of its own: time comes only from the frames'
    ``t_capture_s``, so the same frames always give the same estimates (lockstep, replays and
    tests agree).
    """

    def __init__(self, config: TrackerConfig | None = None) -> None:
        """Create a tracker with no objects.

        Args:
            config: tracker parameters; the defaults of :class:`TrackerConfig` if omitted.
        """
        self.config = config if config is not None else TrackerConfig()
        cfg = self.config
        self._ball_psds = (cfg.ball_accel_psd, cfg.ball_accel_psd)
        self._robot_psds = (cfg.robot_accel_psd, cfg.robot_accel_psd, cfg.robot_angular_accel_psd)
        # Shared by every filter of a kind and rewritten in place each frame (see module doc).
        self._ball_f, self._ball_q = constant_velocity_model(0.0, self._ball_psds)
        self._robot_f, self._robot_q = constant_velocity_model(0.0, self._robot_psds)
        self._ball_h = np.eye(2, 4)
        self._ball_r = np.eye(2) * cfg.ball_sigma_m**2
        self._robot_h = np.eye(3, 6)
        self._robot_r = np.diag(
            [cfg.robot_sigma_m**2, cfg.robot_sigma_m**2, cfg.robot_heading_sigma_rad**2]
        )
        self._robot_h_pos = np.eye(2, 6)
        self._robot_r_pos = np.eye(2) * cfg.robot_sigma_m**2
        self._ball_var = cfg.ball_sigma_m**2
        self._robot_var = cfg.robot_sigma_m**2
        self._reset_state()
        self._n_updates = 0
        self._n_used = 0
        self._n_gated = 0
        self._n_reinit = 0
        self._n_appeared = 0
        self._n_lost = 0
        self._n_dropped = 0
        self._n_late = 0
        self._n_clock = 0
        self._n_steady = 0
        # The current update()'s prediction step (None: no prediction in this frame) and the
        # steady tracks whose prediction is deferred to their measurement (see the module doc).
        self._frame_dt_s: float | None = None
        self._pending: list[_Track] = []

    def _reset_state(self) -> None:
        self._time_s: float | None = None
        self._ball: _Track | None = None
        self._robots: dict[tuple[int, int], _Track] = {}
        self._sorted_keys: list[tuple[int, int]] | None = None

    # ------------------------------------------------------------------ public interface

    @property
    def time_s(self) -> float | None:
        """Capture time (s) all filters are at, or None before the first frame."""
        return self._time_s

    @property
    def counters(self) -> TrackerCounters:
        """A snapshot of the tracker's counters."""
        return TrackerCounters(
            updates=self._n_updates,
            measurements_used=self._n_used,
            measurements_gated=self._n_gated,
            reinitialisations=self._n_reinit,
            objects_appeared=self._n_appeared,
            objects_lost=self._n_lost,
            candidates_dropped=self._n_dropped,
            late_frames=self._n_late,
            clock_resets=self._n_clock,
            steady_updates=self._n_steady,
        )

    @property
    def ball_filter(self) -> KalmanFilter | None:
        """The ball's filterpy filter (confirmed or not), for inspection; do not modify it."""
        return self._ball.kf if self._ball is not None else None

    def robot_filter(self, team: Team, robot_id: int) -> KalmanFilter | None:
        """One robot's filterpy filter (confirmed or not), for inspection; do not modify it."""
        track = self._robots.get((0 if team is Team.BLUE else 1, robot_id))
        return track.kf if track is not None else None

    def update(self, frame: CameraFrame) -> None:
        """Advance every filter to ``frame.t_capture_s`` and apply the frame's detections.

        Args:
            frame: a merged frame from the S-V watcher (a single camera's frame also works);
                positions in metres, orientations in radians, times in seconds.
        """
        self._n_updates += 1
        self._frame_dt_s = None
        cfg = self.config
        t_s = frame.t_capture_s
        if self._time_s is None:
            self._time_s = t_s
        elif t_s < self._time_s - cfg.clock_reset_s:
            self._n_clock += 1
            self._reset_state()
            self._time_s = t_s
        elif t_s > self._time_s:
            self._expire(t_s)
            self._predict_all(t_s - self._time_s)
            self._time_s = t_s
        else:
            if t_s < self._time_s:
                self._n_late += 1
            # A late (or repeated-time) frame: its detections are at most a few milliseconds
            # old, so apply them at the current time rather than predicting backwards (Q would
            # be negative for dt < 0).
            t_s = self._time_s
        try:
            if frame.balls:
                self._update_ball(frame.balls, t_s)
            if frame.robots:
                self._update_robots(frame.robots, t_s)
        finally:
            if self._pending:
                for track in self._pending:
                    if track.pending:  # steady, but nothing accepted this frame: predict now
                        self._leave_steady(track)
                self._pending.clear()

    def estimate(self, time_s: float) -> WorldState:
        """The world predicted to ``time_s`` from the current filters (which are not changed).

        Only confirmed objects that are not lost at ``time_s`` are reported: an object whose
        last accepted measurement is more than its coast time before ``time_s`` is left out.

        Args:
            time_s: the time (s, vision clock) to predict to; normally now or the newest frame's
                capture time. Earlier times extrapolate backwards.

        Returns:
            The ball (None when lost or never confirmed) and the robots sorted by team (blue
            first) then id.
        """
        cfg = self.config
        if self._time_s is None:
            return WorldState(time_s=time_s, ball=None, robots=())
        dt = time_s - self._time_s
        ball = None
        track = self._ball
        if track is not None and track.confirmed and time_s - track.t_meas_s <= cfg.ball_coast_s:
            x, y, vx, vy = track.kf.x[:, 0].tolist()
            ball = BallState(x_m=x + vx * dt, y_m=y + vy * dt, vx_mps=vx, vy_mps=vy)
        keys = self._sorted_keys
        if keys is None:
            keys = sorted(key for key, tr in self._robots.items() if tr.confirmed)
            self._sorted_keys = keys
        robots = []
        coast = cfg.robot_coast_s
        for key in keys:
            track = self._robots[key]
            if time_s - track.t_meas_s > coast:
                continue
            x, y, th, vx, vy, om = track.kf.x[:, 0].tolist()
            robots.append(
                RobotState(
                    team=_TEAMS[key[0]],
                    robot_id=key[1],
                    x_m=x + vx * dt,
                    y_m=y + vy * dt,
                    heading_rad=wrap_angle(th + om * dt),
                    vx_mps=vx,
                    vy_mps=vy,
                    omega_radps=om,
                )
            )
        return WorldState(time_s=time_s, ball=ball, robots=tuple(robots))

    # ------------------------------------------------------------------ time

    def _expire(self, t_s: float) -> None:
        """Drop tracks not measured for too long (before predicting them: saves the work)."""
        cfg = self.config
        track = self._ball
        if track is not None:
            limit = cfg.ball_coast_s if track.confirmed else cfg.tentative_timeout_s
            if t_s - track.t_meas_s > limit:
                self._drop(track)
                self._ball = None
        stale = None
        for key, track in self._robots.items():
            limit = cfg.robot_coast_s if track.confirmed else cfg.tentative_timeout_s
            if t_s - track.t_meas_s > limit:
                if stale is None:
                    stale = []
                stale.append(key)
        if stale:
            for key in stale:
                self._drop(self._robots.pop(key))
            self._sorted_keys = None

    def _drop(self, track: _Track) -> None:
        if track.confirmed:
            self._n_lost += 1
        else:
            self._n_dropped += 1

    def _predict_all(self, dt_s: float) -> None:
        _fill_model(self._ball_f, self._ball_q, dt_s, self._ball_psds)
        _fill_model(self._robot_f, self._robot_q, dt_s, self._robot_psds)
        self._frame_dt_s = dt_s
        pending = self._pending
        tracks: Iterable[_Track] = self._robots.values()
        if self._ball is not None:
            tracks = (self._ball, *tracks)
        for track in tracks:
            steady = track.steady
            if steady is not None and abs(dt_s - steady.dt_s) <= STEADY_DT_TOLERANCE_S:
                track.pending = True  # predicted together with its measurement
                pending.append(track)
            else:
                track.steady = None
                track.kf.predict()

    def _steady_first(self, track: _Track, steady_update, measured, t_s: float) -> bool:
        """Try a steady track's fixed-gain update (``steady_update(track, measured, t_s)``).

        Returns True if it took the measurement. Otherwise the track is left ready for
        filterpy's full update: predicted, and no longer steady.
        """
        if track.pending:
            if steady_update(track, measured, t_s):
                return True
            self._leave_steady(track)
        elif track.steady is not None:
            track.steady = None  # a second frame at the same time: P is about to change
        return False

    def _leave_steady(self, track: _Track) -> None:
        """Do the deferred prediction with filterpy (F and Q are this frame's); not steady now."""
        track.pending = False
        track.steady = None
        track.kf.predict()

    def _learn(self, track: _Track, kind: int, r: float) -> None:
        """After filterpy's update: is the track's P at its fixed point? (module doc)"""
        dt_s = self._frame_dt_s
        post = track.kf.P
        last = track.last_post
        if (dt_s is not None and last is not None and track.last_dt_s is not None
                and track.last_kind == kind and track.last_index == self._n_updates - 1
                and abs(dt_s - track.last_dt_s) <= STEADY_DT_TOLERANCE_S
                and (np.abs(post - last) <= STEADY_RELATIVE_TOLERANCE * np.abs(post)).all()):
            track.steady = _Steady(track.kf, dt_s, kind, r)
        track.last_post = post if dt_s is not None else None
        track.last_dt_s = dt_s
        track.last_kind = kind
        track.last_index = self._n_updates

    # ------------------------------------------------------------------ ball

    def _new_ball_filter(self, x: float, y: float, vx: float, vy: float,
                         pos_var: float, vel_var: float) -> KalmanFilter:
        kf = KalmanFilter(dim_x=4, dim_z=2)
        kf.F = self._ball_f
        kf.Q = self._ball_q
        kf.H = self._ball_h
        kf.R = self._ball_r
        kf.inv = _small_inverse
        kf.x = np.array([[x], [y], [vx], [vy]])
        kf.P = np.diag([pos_var, pos_var, vel_var, vel_var])
        return kf

    def _start_ball(self, candidates: tuple[BallDetection, ...], t_s: float) -> None:
        best = max(candidates, key=lambda c: c.confidence)
        kf = self._new_ball_filter(best.x_m, best.y_m, 0.0, 0.0, self._ball_var,
                                   self.config.ball_initial_speed_sigma_mps**2)
        self._ball = _Track(kf, t_s, self.config.reinit_frames)
        self._check_confirm(self._ball, self.config.ball_confirm_detections)

    def _update_ball(self, candidates: tuple[BallDetection, ...], t_s: float) -> None:
        cfg = self.config
        track = self._ball
        if track is None:
            self._start_ball(candidates, t_s)
            return
        if self._steady_first(track, self._steady_ball, candidates, t_s):
            return
        kf = track.kf
        r = self._ball_var
        px, py = kf.x.item(0), kf.x.item(1)
        p = kf.P
        s00 = p.item(0) + r
        s01 = p.item(1)
        s11 = p.item(5) + r
        det = s00 * s11 - s01 * s01
        best = None
        best_d2 = math.inf
        best_e2 = math.inf
        for candidate in candidates:
            ex = candidate.x_m - px
            ey = candidate.y_m - py
            d2 = (s11 * ex * ex - 2.0 * s01 * ex * ey + s00 * ey * ey) / det
            if d2 < best_d2:
                best, best_d2, best_e2 = candidate, d2, ex * ex + ey * ey
        if best is not None and (best_d2 <= cfg.ball_gate_chi2
                                 or best_e2 <= cfg.ball_gate_min_m**2):
            # Passing H makes filterpy skip its reshape of z, which is already a column.
            kf.update(np.array([[best.x_m], [best.y_m]]), H=self._ball_h)
            self._learn(track, _BALL, r)
            self._accepted(track, t_s, cfg.ball_confirm_detections)
            return
        self._n_gated += 1
        track.last_post = None
        if not track.confirmed:
            # A candidate that jumped: start counting again from the most confident blob.
            self._n_dropped += 1
            self._start_ball(candidates, t_s)
            return
        track.rejected.append((t_s, [(c.x_m, c.y_m) for c in candidates]))
        if len(track.rejected) == cfg.reinit_frames:
            fit = _fit_chain(track.rejected, cfg.ball_max_speed_mps, cfg.reinit_agree_m)
            if fit is not None:
                (x, y), (vx, vy), pos_scale, vel_scale = fit
                track.kf = self._new_ball_filter(x, y, vx, vy, self._ball_var * pos_scale,
                                                 self._ball_var * vel_scale)
                self._reinitialised(track, t_s)

    def _steady_ball(self, track: _Track, candidates: tuple[BallDetection, ...],
                     t_s: float) -> bool:
        """The steady-state update of a ball track; False if it does not apply this frame."""
        cfg = self.config
        steady = track.steady
        assert steady is not None  # called for pending tracks, which are steady (_predict_all)
        x, y, vx, vy = track.kf.x[:, 0].tolist()
        dt = steady.dt_s
        px = x + vx * dt
        py = y + vy * dt
        s00, s01, s11 = steady.s00, steady.s01, steady.s11
        det = s00 * s11 - s01 * s01
        best_d2 = best_e2 = math.inf
        ex = ey = 0.0
        for candidate in candidates:
            cx = candidate.x_m - px
            cy = candidate.y_m - py
            d2 = (s11 * cx * cx - 2.0 * s01 * cx * cy + s00 * cy * cy) / det
            if d2 < best_d2:
                best_d2, best_e2, ex, ey = d2, cx * cx + cy * cy, cx, cy
        if not (best_d2 <= cfg.ball_gate_chi2 or best_e2 <= cfg.ball_gate_min_m**2):
            return False  # written as the full path's test, so that NaN fails it too
        (k00, k01), (k10, k11), (k20, k21), (k30, k31) = steady.gain
        # A new array, as filterpy makes at every step (a caller may keep the old one).
        track.kf.x = np.array([[px + k00 * ex + k01 * ey], [py + k10 * ex + k11 * ey],
                               [vx + k20 * ex + k21 * ey], [vy + k30 * ex + k31 * ey]])
        track.pending = False
        self._n_steady += 1
        self._accepted(track, t_s, cfg.ball_confirm_detections)
        return True

    # ------------------------------------------------------------------ robots

    def _new_robot_filter(self, detection: RobotDetection, velocity=(0.0, 0.0, 0.0),
                          pos_scale: float | None = None,
                          vel_scale: float | None = None) -> KalmanFilter:
        cfg = self.config
        kf = KalmanFilter(dim_x=6, dim_z=3)
        kf.F = self._robot_f
        kf.Q = self._robot_q
        kf.H = self._robot_h
        kf.R = self._robot_r
        kf.inv = _small_inverse
        heading = detection.orientation_rad
        heading_var = cfg.robot_heading_sigma_rad**2
        if heading is None:
            # Unknown heading: any angle is as likely as any other.
            heading, heading_var = 0.0, math.pi**2
        kf.x = np.array([[detection.x_m], [detection.y_m], [wrap_angle(heading)],
                         [velocity[0]], [velocity[1]], [velocity[2]]])
        pos_var = self._robot_var * (pos_scale if pos_scale is not None else 1.0)
        vel_var = (self._robot_var * vel_scale if vel_scale is not None
                   else cfg.robot_initial_speed_sigma_mps**2)
        kf.P = np.diag([pos_var, pos_var, heading_var, vel_var, vel_var,
                        cfg.robot_initial_omega_sigma_radps**2])
        return kf

    def _update_robots(self, detections: tuple[RobotDetection, ...], t_s: float) -> None:
        cfg = self.config
        chosen: dict[tuple[int, int], RobotDetection] = {}
        for detection in detections:
            key = (0 if detection.team is Team.BLUE else 1, detection.robot_id)
            previous = chosen.get(key)
            # The S-V watcher leaves one detection per id; for unmerged input keep the best.
            if previous is None or detection.confidence > previous.confidence:
                chosen[key] = detection
        robots = self._robots
        gate = cfg.robot_gate_chi2
        gate_min_sq = cfg.robot_gate_min_m**2
        r = self._robot_var
        for key, detection in chosen.items():
            track = robots.get(key)
            if track is None:
                robots[key] = track = _Track(self._new_robot_filter(detection), t_s,
                                             cfg.reinit_frames)
                self._check_confirm(track, cfg.robot_confirm_detections)
                continue
            if self._steady_first(track, self._steady_robot, detection, t_s):
                continue
            kf = track.kf
            px, py, pth = kf.x.item(0), kf.x.item(1), kf.x.item(2)
            p = kf.P
            s00 = p.item(0) + r
            s01 = p.item(1)
            s11 = p.item(7) + r
            ex = detection.x_m - px
            ey = detection.y_m - py
            d2 = (s11 * ex * ex - 2.0 * s01 * ex * ey + s00 * ey * ey) / (s00 * s11 - s01 * s01)
            if d2 <= gate or ex * ex + ey * ey <= gate_min_sq:
                heading = detection.orientation_rad
                if heading is None:
                    kf.update(np.array([[detection.x_m], [detection.y_m]]),
                              R=self._robot_r_pos, H=self._robot_h_pos)
                    self._learn(track, _ROBOT_POSITION, r)
                else:
                    # Unwrap the measured heading next to the prediction, so the innovation is
                    # the short way round: 3.1 -> -3.1 rad is +0.08 rad, not -6.2 rad.
                    heading = pth + wrap_angle(heading - pth)
                    kf.update(np.array([[detection.x_m], [detection.y_m], [heading]]),
                              H=self._robot_h)
                    self._learn(track, _ROBOT_POSE, r)
                th = kf.x.item(2)
                if th > math.pi or th <= -math.pi:
                    kf.x[2, 0] = wrap_angle(th)
                self._accepted(track, t_s, cfg.robot_confirm_detections)
                continue
            self._n_gated += 1
            track.last_post = None
            if not track.confirmed:
                self._n_dropped += 1
                robots[key] = track = _Track(self._new_robot_filter(detection), t_s,
                                             cfg.reinit_frames)
                self._check_confirm(track, cfg.robot_confirm_detections)
                continue
            track.rejected.append((t_s, [(detection.x_m, detection.y_m)], detection))
            if len(track.rejected) == cfg.reinit_frames:
                fit = _fit_chain(track.rejected, cfg.robot_max_speed_mps, cfg.reinit_agree_m)
                if fit is not None:
                    (x, y), (vx, vy), pos_scale, vel_scale = fit
                    fitted = RobotDetection(detection.team, detection.robot_id, x, y,
                                             detection.orientation_rad)
                    track.kf = self._new_robot_filter(fitted, (vx, vy, 0.0), pos_scale,
                                                      vel_scale)
                    self._reinitialised(track, t_s)

    def _steady_robot(self, track: _Track, detection: RobotDetection, t_s: float) -> bool:
        """The steady-state update of a robot track; False if it does not apply this frame."""
        cfg = self.config
        steady = track.steady
        assert steady is not None  # called for pending tracks, which are steady (_predict_all)
        heading = detection.orientation_rad
        if steady.kind != (_ROBOT_POSITION if heading is None else _ROBOT_POSE):
            return False
        x, y, th, vx, vy, om = track.kf.x[:, 0].tolist()
        dt = steady.dt_s
        px = x + vx * dt
        py = y + vy * dt
        pth = th + om * dt
        ex = detection.x_m - px
        ey = detection.y_m - py
        s00, s01, s11 = steady.s00, steady.s01, steady.s11
        d2 = (s11 * ex * ex - 2.0 * s01 * ex * ey + s00 * ey * ey) / (s00 * s11 - s01 * s01)
        if not (d2 <= cfg.robot_gate_chi2 or ex * ex + ey * ey <= cfg.robot_gate_min_m**2):
            return False  # written as the full path's test, so that NaN fails it too
        gain = steady.gain
        if heading is None:
            (k00, k01), (k10, k11), (k20, k21), (k30, k31), (k40, k41), (k50, k51) = gain
            new = (px + k00 * ex + k01 * ey, py + k10 * ex + k11 * ey,
                   pth + k20 * ex + k21 * ey, vx + k30 * ex + k31 * ey,
                   vy + k40 * ex + k41 * ey, om + k50 * ex + k51 * ey)
        else:
            eth = wrap_angle(heading - pth)  # the short way round, as in _update_robots
            ((k00, k01, k02), (k10, k11, k12), (k20, k21, k22), (k30, k31, k32),
             (k40, k41, k42), (k50, k51, k52)) = gain
            new = (px + k00 * ex + k01 * ey + k02 * eth, py + k10 * ex + k11 * ey + k12 * eth,
                   pth + k20 * ex + k21 * ey + k22 * eth, vx + k30 * ex + k31 * ey + k32 * eth,
                   vy + k40 * ex + k41 * ey + k42 * eth, om + k50 * ex + k51 * ey + k52 * eth)
        th = new[2]
        if th > math.pi or th <= -math.pi:
            new = (new[0], new[1], wrap_angle(th), new[3], new[4], new[5])
        # A new array, as filterpy makes at every step (a caller may keep the old one).
        column = np.array(new)
        column.shape = (6, 1)
        track.kf.x = column
        track.pending = False
        self._n_steady += 1
        self._accepted(track, t_s, cfg.robot_confirm_detections)
        return True

    # ------------------------------------------------------------------ bookkeeping

    def _accepted(self, track: _Track, t_s: float, confirm: int) -> None:
        self._n_used += 1
        track.t_meas_s = t_s
        track.hits += 1
        if track.rejected:
            track.rejected.clear()
        if not track.confirmed:
            self._check_confirm(track, confirm)

    def _check_confirm(self, track: _Track, confirm: int) -> None:
        if not track.confirmed and track.hits >= confirm:
            track.confirmed = True
            self._n_appeared += 1
            self._sorted_keys = None

    def _reinitialised(self, track: _Track, t_s: float) -> None:
        track.reset_steady()  # a new filter
        self._n_reinit += 1
        self._n_used += 1
        track.t_meas_s = t_s
        track.rejected.clear()


def _fit_chain(history, max_speed_mps: float, agree_m: float):
    """Find one object moving at constant velocity through consecutive rejected frames.

    Starting from each candidate of the newest frame, walk back through the older frames taking
    the nearest candidate reachable at ``max_speed_mps``; then fit ``p(t) = p0 + v t`` by least
    squares and accept the chain if no point is further than ``agree_m`` from the line and the
    speed is plausible.

    Args:
        history: ``(t_s, [(x_m, y_m), ...], ...)`` per rejected frame, oldest first.
        max_speed_mps: fastest plausible speed (m/s).
        agree_m: largest allowed distance (m) of a point from the fitted line.

    Returns:
        ``((x, y), (vx, vy), pos_scale, vel_scale)`` at the newest time, where the position and
        velocity variances of the fit are ``sigma^2 * pos_scale`` and ``sigma^2 * vel_scale``
        for a measurement variance ``sigma^2``; or None if no chain agrees.
    """
    frames = list(history)
    times = [entry[0] for entry in frames]
    t_mean = sum(times) / len(times)
    spread = sum((t - t_mean) ** 2 for t in times)
    if spread <= 0.0:
        return None
    t_last = times[-1]
    for start in frames[-1][1]:
        chain = [start]
        t_next = t_last
        for entry in reversed(frames[:-1]):
            reach = max_speed_mps * (t_next - entry[0]) + agree_m
            nearest = None
            nearest_d = math.inf
            for point in entry[1]:
                d = math.hypot(point[0] - chain[-1][0], point[1] - chain[-1][1])
                if d < nearest_d:
                    nearest, nearest_d = point, d
            if nearest is None or nearest_d > reach:
                break
            chain.append(nearest)
            t_next = entry[0]
        else:
            chain.reverse()
            xs = [point[0] for point in chain]
            ys = [point[1] for point in chain]
            x_mean = sum(xs) / len(xs)
            y_mean = sum(ys) / len(ys)
            vx = sum((t - t_mean) * (x - x_mean) for t, x in zip(times, xs)) / spread
            vy = sum((t - t_mean) * (y - y_mean) for t, y in zip(times, ys)) / spread
            worst = max(
                math.hypot(x - (x_mean + vx * (t - t_mean)), y - (y_mean + vy * (t - t_mean)))
                for t, x, y in zip(times, xs, ys)
            )
            if worst <= agree_m and math.hypot(vx, vy) <= max_speed_mps:
                lever = t_last - t_mean
                x = x_mean + vx * lever
                y = y_mean + vy * lever
                # Variances of a least-squares line evaluated at the newest time.
                pos_scale = 1.0 / len(times) + lever * lever / spread
                vel_scale = 1.0 / spread
                return (x, y), (vx, vy), pos_scale, vel_scale
    return None
