"""Vision time (issue 16, finding 2): a camera's capture time is checked against its own history
and the server's clock; no camera or source can blind the server to another's robots."""

from framework.protocol import messages as msg
from framework.protocol.vision import decode_wrapper, encode_detection
from framework.server.core import ServerConfig, ServerCore
from framework.server.synthetic import SyntheticScene
from framework.server.vision_clock import VisionClockConfig, VisionClocks
from framework.world.detections import BallDetection, CameraFrame
from framework.world.state import Team

CLIENT = ("127.0.0.1", 40001)
VISION = "vision 127.0.0.1:10020"
SPOOFER = "vision 127.0.0.1:666"
ROBOTS = 10  # the synthetic scene's: five a team, every one seen by one camera at least


def _core():
    core = ServerCore(ServerConfig())
    core.on_datagram(CLIENT, msg.Init(1, 1, Team.BLUE, "pc").encode(), 0.0)
    return core


def _frame(camera_id, t_capture_s, balls=()):
    return encode_detection(CameraFrame(camera_id, 1, t_capture_s, t_capture_s, balls, ()))


def _run(core, scene, frames, start=0, extra=None, shift=None):
    """Feed ``frames`` frames of the scene at 60 Hz (now = capture time), answering every see
    with a com so the session lasts; returns the robots each see held."""
    seen = []
    for k in range(start, start + frames):
        now = k / 60
        for packet in scene.packets(now):
            if shift is not None:
                packet = shift(packet)
            core.on_vision(packet, now, source=VISION)
        if extra is not None:
            for data, source in extra(k, now):
                core.on_vision(data, now, source=source)
        outputs = core.on_frame(now)
        see = msg.decode_server(outputs[0][1])
        seen.append(len(see.robots))
        core.on_datagram(CLIENT, b"(com (0 0 0))", now)
    return seen


def test_one_frame_from_camera_7_a_million_seconds_ahead_blinds_nothing():
    core, scene = _core(), SyntheticScene(seed=1)
    assert _run(core, scene, 30)[-1] == ROBOTS

    def spoof(k, now):
        return [(_frame(7, now + 1e6), VISION)] if k == 30 else []

    after = _run(core, scene, 120, start=30, extra=spoof)
    assert min(after) == ROBOTS, after


def test_a_frame_that_jumps_2_s_is_dropped_and_counted():
    core, scene = _core(), SyntheticScene(seed=2)
    _run(core, scene, 30)

    def jump(k, now):
        return [(_frame(0, now + 2.0, (BallDetection(0.0, 0.0, 1.0),)), VISION)] if k == 40 else []

    after = _run(core, scene, 60, start=30, extra=jump)
    assert min(after) == ROBOTS
    assert core.counters["vision.rejected.jumped"] == 1
    assert core.rejections(VISION) == {"vision.rejected.jumped": 1}


def test_a_camera_whose_clock_restarts_is_followed_after_a_run_of_consistent_frames():
    core, scene = _core(), SyntheticScene(seed=3)
    _run(core, scene, 60)

    def restart_camera_0(packet):
        frame = decode_wrapper(packet).detection
        if frame.camera_id != 0:
            return packet
        return encode_detection(CameraFrame(0, frame.frame_number, frame.t_capture_s - 100.0,
                                            frame.t_sent_s - 100.0, frame.balls, frame.robots))

    after = _run(core, scene, 120, start=60, shift=restart_camera_0)
    resync = VisionClockConfig().resync_frames
    assert core.counters["vision.rejected.jumped"] == resync - 1
    assert core.counters["vision.resynced"] == 1
    # camera 0 alone sees the blue robots far on its side: they stay in the world, so its
    # frames are used again (robots coast only 0.5 s, 30 frames, on a camera that is dropped)
    assert after[-1] == ROBOTS and min(after[60:]) == ROBOTS


def test_a_second_source_cannot_empty_the_world_with_its_own_camera_0():
    core, scene = _core(), SyntheticScene(seed=4)
    _run(core, scene, 30)

    def flood(k, now):
        # three empty frames a cycle claiming camera 0: one on our clock, two far off it
        return [(_frame(0, now), SPOOFER), (_frame(0, now + 1e6 + k), SPOOFER),
                (_frame(0, now - 5e5), "vision 127.0.0.1:667")]

    after = _run(core, scene, 120, start=30, extra=flood)
    assert min(after) == ROBOTS, after


def test_frames_on_the_reference_clock_pass_unchanged():
    clocks = VisionClocks()
    frames = [CameraFrame(camera, k, 1.7e9 + k / 60, 1.7e9 + k / 60, (), ())
              for k in range(5) for camera in (0, 1)]
    for index, frame in enumerate(frames):
        verdict, out = clocks.check(frame, VISION, (index // 2) / 60)
        assert verdict == VisionClocks.ACCEPTED and out is frame
    verdict, out = clocks.check(CameraFrame(0, 9, 50.0, 50.0, (), ()), SPOOFER, 0.1)
    # another source, another clock, the same id: its own internal id, translated times
    assert verdict == VisionClocks.ACCEPTED and out.camera_id == 1000
    assert abs(out.t_capture_s - (1.7e9 + 0.1)) < 1e-6
