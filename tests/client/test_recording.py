"""Recording a client's datagrams and replaying them (``kickoff client --record``, ``kickoff
bench client --replay``).

The end-to-end test records a real ``kickoff client`` process of the reference team in the real
lockstep server and checks the replay against what the server itself received: the same number
of frames, and every answer the same.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from framework.client.bench import bench_replay
from framework.client.recording import (
    FROM_CLIENT,
    FROM_SERVER,
    MAGIC,
    Recorder,
    RecordingError,
    read_recording,
)
from framework.client.team import resolve_team
from framework.server.core import ServerConfig, ServerCore
from framework.server.lockstep import LockstepServer
from framework.server.synthetic import SyntheticScene
from framework.world.state import Team
from tests.client.test_sockets import REPOSITORY, force_start

HEADER = {"color": "blue", "number": 2, "team": "solutions", "seed": 7, "field": "ssl2010",
          "defend": "negative", "protocol": 2}


def test_a_recording_reads_back_datagram_for_datagram(tmp_path):
    path = tmp_path / "robot.rec"
    recorder = Recorder(path, HEADER)
    recorder.write(FROM_SERVER, b"(see 0.0)")
    recorder.write(FROM_CLIENT, b"(com (0 0 0))")
    recorder.write(FROM_SERVER, b"")
    recorder.close()
    recording = read_recording(path)
    assert recording.header == HEADER
    assert recording.datagrams == ((b"S", b"(see 0.0)"), (b"C", b"(com (0 0 0))"), (b"S", b""))
    # the layout of docs: magic line, JSON line, then direction + 4-byte length + bytes
    data = path.read_bytes()
    assert data.startswith(MAGIC)
    first = data.index(b"\n", len(MAGIC)) + 1
    assert json.loads(data[len(MAGIC):first - 1]) == HEADER
    assert data[first:first + 5] == b"S" + (9).to_bytes(4, "little")


def test_a_recording_cut_short_keeps_its_complete_datagrams(tmp_path):
    path = tmp_path / "robot.rec"
    recorder = Recorder(path, HEADER)
    recorder.write(FROM_SERVER, b"(see 1.0)")
    recorder.write(FROM_CLIENT, b"(com (100 0 0))")
    recorder.close()
    path.write_bytes(path.read_bytes()[:-4])  # killed halfway through the second datagram
    assert read_recording(path).datagrams == ((b"S", b"(see 1.0)"),)


def _header(**changes) -> bytes:
    return json.dumps({**HEADER, **changes}).encode()


@pytest.mark.parametrize("content, message", [
    (b"(see 0.0)", "not a client recording"),
    (MAGIC + b"{not json\n", "is not JSON"),
    (MAGIC + b"[" * 2000 + b"\n", "is not JSON"),
    (MAGIC + b"[1, 2]\n", "must be a JSON object"),
    (MAGIC + b'{"color": "blue"}\n', "must name color, number, team"),
    (MAGIC + _header(number="abc") + b"\n", "have number 'abc'; it must be a RoboNum 1-5"),
    (MAGIC + _header(number=9) + b"\n", "RoboNum 1-5"),
    (MAGIC + _header(color="red") + b"\n", "have color 'red'"),
    (MAGIC + _header(field="moon") + b"\n", "have field 'moon'"),
    (MAGIC + _header(seed=None) + b"\n", "have seed None"),
    (MAGIC + _header(team=["x"]) + b"\n", "have team"),
    (MAGIC + _header(defend="sideways") + b"\n", "have defend 'sideways'"),
    (MAGIC + _header(protocol=3) + b"\n", "have protocol 3"),
    (MAGIC + json.dumps(HEADER).encode() + b"\nX\x01\x00\x00\x00a", "byte "),
    (MAGIC + json.dumps(HEADER).encode() + b"\nS\xff\xff\xff\x7fa", "cannot be"),
])
def test_a_file_that_is_not_a_recording_is_refused_with_the_place(tmp_path, content, message):
    path = tmp_path / "bad.rec"
    path.write_bytes(content)
    with pytest.raises(RecordingError, match=message) as error:
        read_recording(path)
    assert str(path) in str(error.value)


def test_the_bench_command_names_a_bad_recording_and_exits_2(tmp_path):
    path = tmp_path / "bad.rec"
    path.write_bytes(b"hello")
    done = subprocess.run([sys.executable, "-m", "framework.cli", "bench", "client", "--replay",
                           str(path)], cwd=REPOSITORY, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2
    assert "not a client recording" in done.stderr and str(path) in done.stderr


def test_a_replay_does_not_run_a_team_folder_the_file_names(tmp_path):
    path = tmp_path / "robot.rec"
    recorder = Recorder(path, {**HEADER, "team": str(tmp_path / "someone-elses-team")})
    recorder.write(FROM_SERVER, b"(see 0 (RS 1))")
    recorder.close()
    done = subprocess.run([sys.executable, "-m", "framework.cli", "bench", "client", "--replay",
                           str(path)], cwd=REPOSITORY, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2
    assert "name it yourself: --team PATH" in done.stderr


def test_a_replay_skips_what_the_client_ignored_and_reports_an_unanswered_see(tmp_path):
    path = tmp_path / "robot.rec"
    recorder = Recorder(path, HEADER)
    recorder.write(FROM_SERVER, b"(see 0 (RS 1))")
    recorder.write(FROM_CLIENT, b"(com (0 0 0 0 0 0))")  # the stop a client sends
    recorder.write(FROM_SERVER, b"(garbage")  # the live client ignored it: so does the replay
    recorder.write(FROM_SERVER, b"(see 0.017 (RS 1))")  # stopped before it answered
    recorder.close()
    figures = bench_replay([read_recording(path)], {"solutions": resolve_team("solutions")})
    assert figures["frames"] == 2
    assert figures["unanswered_frames"] == 1
    assert figures["differing_frames"] == 0  # robot 2 is not seen: it stands still, as recorded
    assert "1 frame(s) had no recorded answer" in figures["lines"][-1]


def test_a_recorded_reference_client_replays_to_the_same_answers(tmp_path):
    path = tmp_path / "blue-2.rec"
    frames = 90
    core = ServerCore(ServerConfig(), start_time=0.0)
    scene = SyntheticScene(seed=1)
    process = None
    with LockstepServer(core, budget_s=3.0) as server:
        process = subprocess.Popen(
            [sys.executable, "-m", "framework.cli", "client", "--team", "solutions", "--color",
             "blue", "--number", "2", "--server", f"127.0.0.1:{server.port}", "--defend",
             "negative", "--seed", "7", "--timeout", "3", "--record", str(path)],
            cwd=REPOSITORY, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            assert server.wait_for_clients(1, timeout_s=20.0), process.stderr.read()
            received = []
            for k in range(frames):
                server.step(vision=scene.packets(k / 60),
                            referee=force_start() if k == 2 else [])
                received.append(core.sessions.owner(Team.BLUE, 2).command)
            assert server.stats.late == 0
        finally:
            process.terminate()
            _, stderr = process.communicate(timeout=10)
    assert process.returncode == 0, stderr
    recording = read_recording(path)
    assert recording.header["team"] == "solutions" and recording.header["seed"] == 7
    sees = [data for direction, data in recording.datagrams
            if direction == FROM_SERVER and data.startswith(b"(see")]
    coms = [data for direction, data in recording.datagrams
            if direction == FROM_CLIENT and data.startswith(b"(com")]
    assert len(sees) == len(coms) == frames  # one see a frame, each answered once
    assert len({command for command in received}) > 1  # it did decide, not only stand still
    figures = bench_replay([recording], {"solutions": resolve_team("solutions")})
    assert figures["frames"] == frames
    assert figures["differing_frames"] == 0
    # and another team's answers differ: the comparison can fail
    other = bench_replay([recording], {"baseline": resolve_team("baseline")}, "baseline")
    assert other["differing_frames"] > 0



def test_a_match_records_its_clients_only_into_a_folder_with_the_default_client():
    from framework.match.runner import MatchConfig, play_match
    with pytest.raises(ValueError, match="needs an output folder"):
        play_match(MatchConfig(blue="baseline", yellow="baseline", record_clients=True))
    with pytest.raises(ValueError, match="default client command only"):
        MatchConfig(blue="baseline", yellow="baseline", record_clients=True,
                    client_command=lambda *args: ["true"])
