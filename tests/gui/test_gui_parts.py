"""The GUI's parts without a browser: manual control, the commands table, replays, the mailbox
and the WebSocket's answers to bad input. Expected numbers are worked out by hand in comments."""

from __future__ import annotations

import json
import math
from pathlib import Path

import aiohttp
import pytest

from framework.gui.control import HOLD_S, ControlError, ManualControl, parse_manual
from framework.gui.replay import ReplayLog
from framework.gui.server import GuiServer, ServerFeed, _Browser
from framework.gui.snapshot import commands_json, field_json
from framework.protocol.errors import LogFileError
from framework.protocol.logfile import LogWriter, MessageType
from framework.protocol.referee import RefereeState, RefereeTeamInfo, encode_referee
from framework.protocol.vision import encode_detection, encode_geometry
from framework.radio.packet import decode_packet
from framework.server.core import ServerCore
from framework.world.detections import BallDetection, CameraFrame, RobotDetection
from framework.world.field import field_by_name
from framework.world.state import STOP, RobotCommand, Team

FORWARD = {"speed_mps": 1.0, "direction_rad": 0.0, "omega_radps": 0.0, "kick_mode": 0,
           "kick_power": 0, "dribble_mode": 0}


# --- manual control ------------------------------------------------------------------------------

def test_parse_manual_accepts_a_command_for_chosen_robots():
    robots, command = parse_manual({"type": "manual", "robots": [["blue", 3], ["yellow", 5]],
                                    "command": dict(FORWARD, kick_mode=1, kick_power=15)}, 5)
    assert robots == [(Team.BLUE, 3), (Team.YELLOW, 5)]
    assert command == RobotCommand(1.0, 0.0, 0.0, 1, 15, 0)


@pytest.mark.parametrize("message, words", [
    ({"robots": [["blue", 6]], "command": FORWARD}, "a number from 1 to 5"),
    ({"robots": [["red", 1]], "command": FORWARD}, "\"blue\" or \"yellow\""),
    ({"robots": "blue 1", "command": FORWARD}, "list of [colour, number]"),
    ({"robots": [["blue", 1]], "command": dict(FORWARD, speed_mps="fast")}, "speed_mps"),
    ({"robots": [["blue", 1]], "command": dict(FORWARD, speed_mps=float("nan"))}, "speed_mps"),
    ({"robots": [["blue", 1]], "command": dict(FORWARD, speed_mps=9.0)}, "0 to 4"),
    ({"robots": [["blue", 1]], "command": dict(FORWARD, kick_power=16)}, "kick_power"),
    ({"robots": [["blue", 1]], "command": dict(FORWARD, kick_mode=True)}, "kick_mode"),
    ({"robots": [["blue", 1]], "command": dict(FORWARD, turbo=1)}, "unknown field"),
])
def test_parse_manual_names_what_is_wrong(message, words):
    with pytest.raises(ControlError, match="manual command") as error:
        parse_manual(message, 5)
    assert words in str(error.value)


def _blue_slot(core: ServerCore, number: int):
    packet = next(decode_packet(out.data) for out in core.radio_packets(0.0)
                  if out.team is Team.BLUE)
    return packet.slots[number - 1].fields


def test_manual_commands_replace_the_clients_until_released():
    core = ServerCore()
    core.on_datagram(("127.0.0.1", 5000), b"(init (version 1) (number 2) (blue) (global2) "
                                         b"(Myname kid))", 0.0)
    core.on_datagram(("127.0.0.1", 5000), b"(com (500 0 0))", 0.0)
    assert _blue_slot(core, 2).speed == 31  # 0.5 m/s / 0.016 m/s per code = 31.25
    control = ManualControl(core)
    owner = object()
    control.apply(owner, {"robots": [["blue", 2]], "command": FORWARD}, now=10.0)
    assert _blue_slot(core, 2).speed == 63  # 1.0 / 0.016 = 62.5, rounded half up
    control.expire(10.0 + HOLD_S / 2)
    assert _blue_slot(core, 2).speed == 63
    control.expire(10.0 + 2 * HOLD_S)  # the browser fell silent: STOP, still manual
    assert core.command_for(Team.BLUE, 2) == STOP
    assert (Team.BLUE, 2) in core.overrides
    control.release(owner)
    assert _blue_slot(core, 2).speed == 31
    assert not core.overrides


def test_manual_control_drops_robots_left_out_of_the_next_message():
    core = ServerCore()
    control = ManualControl(core)
    owner = object()
    control.apply(owner, {"robots": [["blue", 1], ["blue", 4]], "command": FORWARD}, 0.0)
    control.apply(owner, {"robots": [["blue", 4]], "command": FORWARD}, 0.1)
    assert set(core.overrides) == {(Team.BLUE, 4)}
    control.apply(owner, {"robots": []}, 0.2)
    assert not core.overrides


def test_commands_table_shows_protocol_units_and_radio_codes():
    core = ServerCore()
    core.on_datagram(("127.0.0.1", 5001), b"(init (version 1) (number 1) (yellow) (global2) "
                                         b"(Myname kid))", 0.0)
    core.on_datagram(("127.0.0.1", 5001), b"(com (500 90 30 1 15 2))", 0.0)
    rows = {(r["team"], r["number"]): r for r in commands_json(core)}
    row = rows[("yellow", 1)]
    assert row["source"] == "client"
    assert row["protocol"] == [500.0, 90.0, 30.0, 1, 15, 2]
    # speed 500 / 16 = 31.25 -> 31; direction 90 / (360/256) = 64; omega 30 deg/s =
    # 0.5236 rad/s / 0.1 = 5.24 -> 5.
    assert row["radio"] == [31, 64, 5, 1, 15, 2]
    assert rows[("blue", 1)]["source"] == "none" and rows[("blue", 1)]["radio"] == [0] * 6
    assert len(rows) == 10


# --- the mailbox ---------------------------------------------------------------------------------

def test_a_browser_that_does_not_read_keeps_only_the_newest_frame():
    browser = _Browser(ws=None)
    for index in range(1000):
        browser.offer("frame", f"frame {index}")
    browser.offer("log", "log 1")
    assert browser.mailbox == {"frame": "frame 999", "log": "log 1"}
    assert browser.skipped == 999


# --- replays -------------------------------------------------------------------------------------

def _team(score=0, fouls=0, yellow_cards=0) -> RefereeTeamInfo:
    return RefereeTeamInfo(name="", score=score, red_cards=0, yellow_card_times_s=(),
                           yellow_cards=yellow_cards, timeouts=4, timeout_time_s=300.0,
                           goalkeeper=0, foul_counter=fouls)


def _referee(stage, command, counter, blue=None, yellow=None, status=None) -> bytes:
    return encode_referee(RefereeState(
        packet_timestamp_us=0, stage=stage, command=command, command_counter=counter,
        command_timestamp_us=0, yellow=yellow or _team(), blue=blue or _team(),
        stage_time_left_s=300.0, status_message=status))


UNIX_START_NS = 1_700_000_000_000_000_000  # official logs stamp records in UNIX time


def _write_log(target) -> None:
    def at(seconds):
        return UNIX_START_NS + round(seconds * 1e9)

    def camera(camera_id, t, robots, balls):
        return encode_detection(CameraFrame(camera_id, 1, t, t, balls=balls, robots=robots))

    with LogWriter(target) as log:
        log.write(at(0.0), MessageType.SSL_VISION_2014, encode_geometry(field_by_name()))
        log.write(at(0.0), MessageType.SSL_REFBOX_2013,
                  _referee("NORMAL_FIRST_HALF_PRE", "STOP", 1))
        log.write(at(1.0), MessageType.SSL_REFBOX_2013,
                  _referee("NORMAL_FIRST_HALF", "NORMAL_START", 2))
        log.write(at(1.5), MessageType.SSL_REFBOX_2013,
                  _referee("NORMAL_FIRST_HALF", "NORMAL_START", 2))  # a repeat: no event
        log.write(at(2.0), MessageType.SSL_REFBOX_2013,
                  _referee("NORMAL_FIRST_HALF", "STOP", 3, yellow=_team(fouls=1),
                           status="yellow 3 pushed blue 1"))
        log.write(at(3.0), MessageType.SSL_REFBOX_2013,
                  _referee("NORMAL_FIRST_HALF", "STOP", 4, blue=_team(score=1),
                           yellow=_team(fouls=1)))
        # 2.50 s: both cameras see blue 0 (near the halfway line) and a ball each.
        log.write(at(2.5), MessageType.SSL_VISION_2014, camera(
            0, 2.5, (RobotDetection(Team.BLUE, 0, 0.01, 0.2, 0.1),),
            (BallDetection(1.0, 1.0, 0.5),)))
        log.write(at(2.51), MessageType.SSL_VISION_2014, camera(
            1, 2.51, (RobotDetection(Team.BLUE, 0, 0.03, 0.4, 0.3),),
            (BallDetection(-1.0, -0.5, 0.9),)))
        # 2.80 s: only camera 0 again; camera 1's frame of 2.51 s is older than 0.1 s.
        log.write(at(2.8), MessageType.SSL_VISION_2014, camera(
            0, 2.8, (RobotDetection(Team.YELLOW, 4, -2.0, 1.0, math.pi / 2),), ()))
        log.write(at(4.0), MessageType.SSL_REFBOX_2013,
                  _referee("NORMAL_FIRST_HALF", "STOP", 4, blue=_team(score=1),
                           yellow=_team(fouls=1, yellow_cards=1)))


def _events(replay):
    return [(e["time"], e["kind"], e["team"]) for e in replay.info()["events"]]


def test_replay_timeline_has_commands_stages_fouls_goals_and_cards(tmp_path):
    _write_log(tmp_path / "official.log")
    replay = ReplayLog(tmp_path / "official.log")
    assert replay.duration_s == pytest.approx(4.0)
    assert _events(replay) == [
        (0.0, "stage", None), (0.0, "command", None), (1.0, "stage", None),
        (1.0, "command", None), (2.0, "foul", "yellow"), (2.0, "command", None),
        (3.0, "goal", "blue"), (3.0, "command", None), (4.0, "card", "yellow")]
    texts = [e["text"] for e in replay.info()["events"]]
    assert texts[4] == "foul by yellow: yellow 3 pushed blue 1"
    assert texts[6] == "goal for blue (1:0)"
    # The field comes from the log's geometry packet (named "vision"), same dimensions.
    assert dict(replay.info()["field"], name="ssl2010") == field_json(field_by_name())
    replay.close()


def test_replay_frame_merges_cameras_within_the_window(tmp_path):
    _write_log(tmp_path / "official.log.gz")  # compressed, as official logs are shipped
    replay = ReplayLog(tmp_path / "official.log.gz")
    frame = replay.frame_at(2.55)
    assert frame["robots"] == [["blue", 1, 0.02, 0.3, pytest.approx(0.2, abs=1e-4), 0, 0, 0]]
    assert frame["ball"] == [-1.0, -0.5, 0.0, 0.0]  # the more confident candidate
    assert frame["referee"]["command"] == "STOP" and frame["referee"]["counter"] == 3
    later = replay.frame_at(2.85)
    assert [r[:4] for r in later["robots"]] == [["yellow", 5, -2.0, 1.0]]
    assert later["ball"] is None
    assert replay.frame_at(99.0)["time"] == pytest.approx(4.0)  # clamped to the end
    assert replay.frame_at(1.2)["robots"] == []  # before any detection
    with pytest.raises(ValueError, match="finite"):
        replay.frame_at(float("nan"))
    replay.close()


def test_a_file_that_is_not_a_log_is_refused_with_its_name(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("hello")
    with pytest.raises(LogFileError, match="not an SSL log file"):
        ReplayLog(path)


# --- the HTTP and WebSocket surface --------------------------------------------------------------

def test_upload_and_websocket_answer_bad_input_with_a_reason(tmp_path, loop_thread):
    _write_log(tmp_path / "official.log")
    # A compressed upload larger than any single HTTP read: 2000 blank records of 100 bytes.
    import gzip
    import os
    big = tmp_path / "big.log"
    _write_log(big)
    raw = big.read_bytes() + b"".join(
        (UNIX_START_NS + 5_000_000_000 + i).to_bytes(8, "big") + (0).to_bytes(4, "big")
        + (100).to_bytes(4, "big") + os.urandom(100) for i in range(2000))
    compressed = gzip.compress(raw, compresslevel=1)
    assert len(compressed) > 100_000

    async def scenario():
        gui = GuiServer(ServerFeed(ServerCore()))
        port = await gui.start("127.0.0.1", 0)
        base = f"http://127.0.0.1:{port}"
        try:
            async with aiohttp.ClientSession() as session:
                async with session.post(f"{base}/api/replays?name=x.log", data=b"junk") as reply:
                    refused = (reply.status, await reply.text())
                async with session.post(f"{base}/api/replays?name=official.log",
                                        data=(tmp_path / "official.log").read_bytes()) as reply:
                    opened = await reply.json()
                async with session.post(f"{base}/api/replays?name=big.log.gz",
                                        data=compressed) as reply:
                    opened_big = await reply.json()
                async with session.get(f"{base}/api/replays/{opened['id']}/frame?t=2.55") as r:
                    frame = await r.json()
                async with session.get(f"{base}/api/replays/{opened['id']}/frame?t=soon") as r:
                    bad_time = r.status
                async with session.get(f"{base}/api/replays/77") as reply:
                    missing = reply.status
                async with session.ws_connect(f"{base}/ws") as ws:
                    kinds = [json.loads((await ws.receive()).data)["type"] for _ in range(3)]

                    async def answer() -> dict:
                        # the reply to what we sent (an error); periodic frames and log lines
                        # may come first
                        for _ in range(100):
                            message = json.loads((await ws.receive()).data)
                            if message["type"] == "error":
                                return message
                        raise AssertionError("no error reply among 100 messages")

                    await ws.send_str("not json")
                    not_json = await answer()
                    await ws.send_str(json.dumps({"type": "manual", "robots": [["blue", 9]]}))
                    bad_robot = await answer()
            leftovers = [p for r in gui.replays.values() for p in (r._temporary, r._source)
                         if p is not None]
        finally:
            await gui.stop()
        return (refused, opened, frame, bad_time, missing, kinds, not_json, bad_robot,
                opened_big, leftovers)

    (refused, opened, frame, bad_time, missing, kinds, not_json, bad_robot, opened_big,
     leftovers) = loop_thread.run(scenario(), timeout=60)
    assert opened_big["duration"] == pytest.approx(5.0 + 1999e-9)
    # The uploaded copies (and the decompressed one) are deleted when the GUI stops.
    assert len(leftovers) == 3 and not any(Path(p).exists() for p in leftovers)
    assert refused[0] == 400 and "x.log" in refused[1] and "not an SSL log file" in refused[1]
    assert opened["name"] == "official.log" and opened["duration"] == pytest.approx(4.0)
    assert frame["robots"][0][:4] == ["blue", 1, 0.02, 0.3]
    assert bad_time == 400 and missing == 404
    assert kinds == ["hello", "field", "log"]
    assert not_json["type"] == "error" and "not JSON" in not_json["text"]
    assert bad_robot["type"] == "error" and "1 to 5" in bad_robot["text"]


# --- debug drawings (version 2) -------------------------------------------------------------------

def test_a_version_2_clients_drawings_reach_the_gui_in_metres():
    from framework.gui.snapshot import server_frame_json

    core = ServerCore()
    v2, v1 = ("127.0.0.1", 6002), ("127.0.0.1", 6001)
    core.on_datagram(v2, b"(init (version 2) (number 4) (blue) (global2) (Myname v2))", 0.0)
    core.on_datagram(v1, b"(init (version 1) (number 1) (yellow) (global2) (Myname v1))", 0.0)
    core.on_datagram(v2, b'(draw (line 0 0 1000 500) (circle -1000 200 90) (text 5 -300 "aim"))',
                     0.0)
    core.on_datagram(v1, b"(draw (point 1 2))", 0.0)
    drawings = server_frame_json(core, 0.0)["drawings"]
    assert drawings == [["blue", 4, "line", 0.0, 0.0, 1.0, 0.5],
                        ["blue", 4, "circle", -1.0, 0.2, 0.09],
                        ["blue", 4, "text", 0.005, -0.3, "aim"]]
    assert core.counters["client.rejected.v2-only"] == 1
    core.on_datagram(v2, b"(draw)", 0.0)
    assert server_frame_json(core, 0.0)["drawings"] == []


# --- kickoff match --view ------------------------------------------------------------------------

def test_match_view_publishes_the_true_positions_and_the_connection_log():
    from framework.gui.match_view import MatchView
    from framework.server.core import ServerConfig
    from sim.simulator import SimConfig, Simulator

    with Simulator(SimConfig(controller="numpy", referee=None), seed=2) as sim:
        sim.place_robot(Team.YELLOW, 1, 0.7, -0.4, 0.5)
        core = ServerCore(ServerConfig(field=sim.field))
        core.on_datagram(("127.0.0.1", 7000), b"(init (version 1) (number 2) (yellow) (global2) "
                                             b"(Myname kid))", 0.0)
        # Unpaced, one snapshot per 1000 s at most; its GUI thread is not started here.
        view = MatchView(sim.field, speed=0, rate_hz=0.001)
        view(sim, core, sim.step(()))
        frame = view.feed.frame(0.0)
        robot = next(r for r in frame["robots"] if r[:2] == ["yellow", 2])
        assert robot[2:5] == [pytest.approx(0.7, abs=0.002), pytest.approx(-0.4, abs=0.002),
                              pytest.approx(0.5, abs=0.01)]
        assert frame["clients"][0]["name"] == "kid" and frame["source"] == "match"
        assert "kid(yellow,2)" in view.feed.log()[1]["lines"][0]["text"]
        view(sim, core, sim.step(()))  # too soon for the next snapshot: nothing is built
        assert view.feed.frame(0.0) is frame


def test_match_view_publishes_its_first_frame_however_young_the_monotonic_clock(monkeypatch):
    # time.monotonic counts from the machine's boot on Linux: a fresh container may be 5 s old.
    # The first frame is published whatever the clock says; the next only a period later.
    from types import SimpleNamespace

    from framework.gui import match_view
    from framework.server.core import ServerConfig
    from sim.simulator import SimConfig, Simulator

    clock = [5.0]
    monkeypatch.setattr(match_view, "time", SimpleNamespace(monotonic=lambda: clock[0],
                                                            sleep=lambda s: None))
    with Simulator(SimConfig(controller="numpy", referee=None), seed=2) as sim:
        core = ServerCore(ServerConfig(field=sim.field))
        view = match_view.MatchView(sim.field, speed=0, rate_hz=0.1)   # a period of 10 s
        assert view.feed.frame(0.0) is None
        view(sim, core, sim.step(()))
        first = view.feed.frame(0.0)
        assert first is not None and first["source"] == "match"
        clock[0] = 14.9                                  # 9.9 s later: too soon
        view(sim, core, sim.step(()))
        assert view.feed.frame(0.0) is first
        clock[0] = 15.0                                  # a whole period later: the next frame
        view(sim, core, sim.step(()))
        assert view.feed.frame(0.0) is not first
