"""Vision time: each camera's capture times, checked against its own history and our clock.

SSL-Vision stamps every camera frame with its capture time on the vision computer's clock. The
tracker predicts the world from those times, so one wrong time can do great harm: a frame 10^6 s
ahead (a spoofed packet, a camera with a wrong clock) would make every later frame look 10^6 s
old and empty the world. :class:`VisionClocks` keeps the harm to the frame itself:

* Each sender (source address and camera id, a *camera* below) has its own history. Its
  *offset*, capture time minus the server's time at arrival, stays nearly constant while both
  clocks run (it moves only by the network's jitter). A frame whose offset differs from its
  camera's by more than ``max_jump_s`` jumped: it is dropped and counted.
* A camera whose frames keep agreeing with one another but not with its history (its clock was
  restarted) is resynchronised after ``resync_frames`` such frames in a row.
* The first camera sets the *reference* vision clock, in which the tracker works. A camera whose
  clock agrees with it (within ``max_jump_s``, as every camera of one SSL-Vision does) passes
  its frames unchanged; one on another clock (a second vision source, a camera that restarted)
  has its capture times translated into the reference clock. So no camera, and no source, can
  move the clock another camera's frames are judged by.
* Two sources sending the same camera id are two cameras: the second gets an internal id of its
  own, so that neither replaces the other's frames in the merge.

A state machine with no I/O, like the rest of the core: ``now`` is the caller's clock (the wall
clock in real time, the virtual clock in lockstep, where offsets are constant and every frame
passes unchanged).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

from framework.world.detections import CameraFrame

INTERNAL_IDS = 1000
"""The first internal camera id given to a camera whose id another source already uses."""


@dataclass(frozen=True)
class VisionClockConfig:
    """Settings of :class:`VisionClocks`. Times in seconds.

    Attributes:
        max_jump_s: the largest change of a camera's offset (capture time minus arrival time)
            accepted from one frame to the next. 0.25 s: far above network jitter and the
            stalls of a loaded server (tens of ms), well below what would blind the tracker
            (robots coast 0.5 s, the ball 0.3 s).
        resync_frames: consistent frames in a row after which a camera whose clock jumped is
            followed to its new clock. 10 frames: 1/6 s at 60 Hz.
        max_cameras: cameras (source and id) tracked at once; frames of further cameras are
            dropped until one has been silent for ``forget_after_s``. 8: SSL-Vision runs at
            most 8 cameras, and every camera costs the merge and the filter work per frame.
        forget_after_s: a camera silent this long is forgotten.
    """

    max_jump_s: float = 0.25
    resync_frames: int = 10
    max_cameras: int = 8
    forget_after_s: float = 10.0

    def __post_init__(self) -> None:
        if self.max_jump_s <= 0 or self.resync_frames < 1 or self.max_cameras < 1:
            raise ValueError("max_jump_s must be > 0 s, resync_frames and max_cameras >= 1")


@dataclass
class _Camera:
    internal_id: int
    shift_s: float  # subtracted from its capture times: 0.0 on the reference clock
    last_seen: float
    run_offset_s: float = 0.0
    run_length: int = 0


class VisionClocks:
    """Checks and translates camera frames' capture times (see the module docstring)."""

    ACCEPTED = "accepted"
    JUMPED = "jumped"
    RESYNCED = "resynced"
    TOO_MANY = "too-many-cameras"

    def __init__(self, config: VisionClockConfig | None = None) -> None:
        self.config = config or VisionClockConfig()
        self.reference_offset_s: float | None = None
        """Capture time minus server time of the reference clock; None before any frame."""
        self._cameras: dict[tuple[str, int], _Camera] = {}

    def check(self, frame: CameraFrame, source: str,
              now: float) -> tuple[str, CameraFrame | None]:
        """Judge one frame that arrived at ``now``.

        Returns:
            (verdict, frame): the verdict is :attr:`ACCEPTED`, :attr:`RESYNCED` (accepted, the
            camera follows a new clock), :attr:`JUMPED` or :attr:`TOO_MANY` (dropped, frame
            None). An accepted frame is in the reference clock and carries its camera's
            internal id (its own id unless another source already uses it).
        """
        config = self.config
        offset = frame.t_capture_s - now
        key = (source, frame.camera_id)
        camera = self._cameras.get(key)
        verdict = self.ACCEPTED
        if camera is None:
            camera = self._add(key, frame.camera_id, offset, now)
            if camera is None:
                return self.TOO_MANY, None
        reference = self.reference_offset_s
        assert reference is not None  # set by the first camera
        if abs(offset - reference - camera.shift_s) > config.max_jump_s:
            if camera.run_length and abs(offset - camera.run_offset_s) <= config.max_jump_s:
                camera.run_length += 1
            else:
                camera.run_offset_s, camera.run_length = offset, 1
            camera.last_seen = now
            if camera.run_length < config.resync_frames:
                return self.JUMPED, None
            camera.shift_s = self._shift(offset)
            verdict = self.RESYNCED
        camera.run_length = 0
        camera.last_seen = now
        if camera.shift_s == 0.0 and offset > reference:
            # The smallest network delay seen gives the best estimate of the clocks' offset.
            self.reference_offset_s = offset
        if camera.shift_s or camera.internal_id != frame.camera_id:
            frame = dataclasses.replace(frame, camera_id=camera.internal_id,
                                        t_capture_s=frame.t_capture_s - camera.shift_s,
                                        t_sent_s=frame.t_sent_s - camera.shift_s)
        return verdict, frame

    def _shift(self, offset: float) -> float:
        assert self.reference_offset_s is not None  # set by the first camera
        shift = offset - self.reference_offset_s
        return 0.0 if abs(shift) <= self.config.max_jump_s else shift

    def _add(self, key: tuple[str, int], camera_id: int, offset: float,
             now: float) -> _Camera | None:
        config = self.config
        if len(self._cameras) >= config.max_cameras:
            for old_key, old in list(self._cameras.items()):
                if now - old.last_seen > config.forget_after_s:
                    del self._cameras[old_key]
            if len(self._cameras) >= config.max_cameras:
                return None
        if self.reference_offset_s is None:
            self.reference_offset_s = offset
        taken = {camera.internal_id for camera in self._cameras.values()}
        internal_id = camera_id
        if camera_id in taken:
            internal_id = next(i for i in itertools.count(INTERNAL_IDS) if i not in taken)
        camera = _Camera(internal_id, self._shift(offset), now)
        self._cameras[key] = camera
        return camera

    def cameras(self) -> dict[tuple[str, int], float]:
        """(source, camera id) -> the shift (s) subtracted from that camera's capture times."""
        return {key: camera.shift_s for key, camera in self._cameras.items()}
