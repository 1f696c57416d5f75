"""A supervised radio link (issue 16, finding 8), on pseudo-terminal pairs so that pyserial
does the work as with a modem: a stalled modem never receives a burst of old commands, a modem
that goes away is logged once, counted and reopened when it is back, a radio plan the line
cannot carry is refused at start with the arithmetic, and the port is opened once."""

from __future__ import annotations

import logging
import os
import select
import subprocess
import sys
import termios
import time

import pytest

from framework.gui.snapshot import radio_json
from framework.radio import NullSink, PacketFramer, SerialSink, decode_packet, encode_packet
from framework.radio.transport import check_radio_plan, parse_sink_url
from framework.world.state import RobotCommand, Team
from tests.paths import REPOSITORY

PERIOD_S = 1 / 60


def numbered_packet(index: int) -> bytes:
    """A packet whose slots 1 and 2 carry ``index`` in their speed codes (16 mm/s a step)."""
    low, high = index % 256, index // 256
    return encode_packet(Team.BLUE, index, [RobotCommand(low * 0.016, 0.0, 0.0),
                                            RobotCommand(high * 0.016, 0.0, 0.0)])


def packet_index(data: bytes) -> int:
    return packet_index_of(decode_packet(data))


def packet_index_of(packet) -> int:
    return (round(packet.command_for(1).speed_mps / 0.016)
            + 256 * round(packet.command_for(2).speed_mps / 0.016))


def read_all(fd: int, settle_s: float = 0.2) -> bytes:
    """Everything the reader can read now (until nothing more comes for ``settle_s``)."""
    data = b""
    while True:
        ready, _, _ = select.select([fd], [], [], settle_s)
        if not ready:
            return data
        try:
            chunk = os.read(fd, 65536)
        except OSError:
            return data
        if not chunk:
            return data
        data += chunk


def reader_buffer_bytes() -> int:
    """How many bytes a pseudo-terminal's reader holds itself, out of the writer's reach.

    The reader's side has a line discipline with a buffer of its own (like a modem's receive
    buffer): what is in it stays even when the writer discards its queue. Measured here on a
    fresh pair rather than assumed."""
    master, slave = os.openpty()
    try:
        os.set_blocking(slave, False)
        written = 0
        try:
            for _ in range(200):
                written += os.write(slave, b"x" * 32)
        except BlockingIOError:
            pass
        time.sleep(0.05)
        termios.tcflush(slave, termios.TCOFLUSH)
        held = len(read_all(master))
        assert held < written   # the flush did discard the rest
        return held
    finally:
        os.close(master)
        os.close(slave)


def test_a_stalled_modem_never_receives_more_than_a_cycle_of_old_commands():
    held = reader_buffer_bytes()      # 4095 on Linux
    master, slave = os.openpty()
    device = os.ttyname(slave)
    os.set_blocking(master, False)
    try:
        with SerialSink(device) as sink:
            index = 0

            def send_for(seconds: float) -> None:
                nonlocal index
                end = time.monotonic() + seconds
                while time.monotonic() < end:
                    sink.send(numbered_packet(index))
                    index += 1
                    time.sleep(PERIOD_S)

            send_for(0.3)
            healthy = read_all(master)
            assert len(healthy) == 32 * index and sink.dropped == 0
            # The modem stops reading for 4 s (240 cycles, 7680 bytes of commands) ...
            stall_start = index
            send_for(4.0)
            last_before_resume = index - 1
            stale = read_all(master, settle_s=0.05)    # ... and resumes
        framer = PacketFramer()   # as the modem's robots do: the buffer ends mid-packet
        indexes = [packet_index_of(p) for p in framer.feed(stale)]
        print(f"stall of {last_before_resume - stall_start + 1} cycles: the modem then read "
              f"{len(stale)} bytes ({held} its own buffer's), newest {indexes[-1]}, "
              f"last sent {last_before_resume}; dropped {sink.dropped}, "
              f"discarded {sink.stale_bytes} bytes")
        # What it gets: what its own buffer took in at the start of the stall (beyond the
        # writer's reach), then at most one cycle of packets, the newest.
        assert len(stale) <= held + 2 * 32
        assert indexes[-1] == last_before_resume        # the newest command comes next
        older = [i for i in indexes if i < last_before_resume - 1]
        assert len(older) <= held // 32 + 1             # the rest was in its own buffer
    finally:
        os.close(master)
        os.close(slave)


def test_a_vanished_modem_is_logged_once_counted_and_reopened_when_it_is_back(tmp_path, caplog):
    caplog.set_level(logging.WARNING, logger="kickoff.radio")
    link = tmp_path / "modem"      # a stable name for the device, as /dev/serial/by-id/ gives
    master, slave = os.openpty()
    os.symlink(os.ttyname(slave), link)
    sink = SerialSink(str(link), name="radio blue", reopen_interval_s=0.2)
    try:
        for k in range(5):
            sink.send(numbered_packet(k))
            time.sleep(PERIOD_S)
        assert len(read_all(master)) == 5 * 32
        assert sink.status()["state"] == "ok"
        os.close(master)               # the modem is unplugged
        os.close(slave)
        link.unlink()
        for k in range(5, 35):         # half a second without it
            sink.send(numbered_packet(k))
            time.sleep(PERIOD_S)
        status = sink.status()
        assert status["state"] == "down" and "modem at" in status["problem"]
        assert (sink.sent, sink.dropped) == (5, 30)
        shown = radio_json({Team.BLUE: sink, Team.YELLOW: NullSink()})   # what the GUI shows
        assert shown == [{"team": "blue", "device": str(link), "state": "down", "sent": 5,
                          "dropped": 30, "problem": status["problem"]}]
        failures = [r.getMessage() for r in caplog.records if "failed" in r.getMessage()]
        assert len(failures) == 1, failures        # logged once, with the fix
        assert str(link) in failures[0] and "Check its USB cable" in failures[0]
        assert "again every 0.2 s" in failures[0]
        master, slave = os.openpty()   # plugged in again: a new device at the same name
        os.set_blocking(master, False)
        os.symlink(os.ttyname(slave), link)
        for k in range(35, 65):
            sink.send(numbered_packet(k))
            time.sleep(PERIOD_S)
        received = read_all(master)
        assert sink.reopened == 1 and sink.status()["state"] == "ok"
        assert len(received) >= 32 * 15     # it is sending again, within the reopen interval
        assert packet_index(received[-32:]) == 64
        assert sink.sent + sink.dropped == 65
        assert any("is back" in r.getMessage() for r in caplog.records)
    finally:
        sink.close()
        os.close(master)
        os.close(slave)


def test_one_modem_for_both_teams_is_refused_with_the_arithmetic(tmp_path):
    same = parse_sink_url("serial:/dev/ttyUSB0")
    with pytest.raises(ValueError) as refused:
        check_radio_plan({"--radio-blue": same, "--radio-yellow": same}, 5)
    text = str(refused.value)
    # two teams x one packet x 32 bytes x 10 bits x 60 Hz = 38400 bit/s = 100 % of the line
    assert "--radio-blue and --radio-yellow name the same modem" in text
    assert "= 38400 bit/s, 100 % of 38400 baud" in text and "a modem of its own" in text
    # a symbolic link to the same device is the same device
    link = tmp_path / "alias"
    os.symlink("/dev/ttyUSB0", link)
    with pytest.raises(ValueError, match="same modem"):
        check_radio_plan({"--radio-blue": same,
                          "--radio-yellow": parse_sink_url(f"serial:{link}")}, 5)
    check_radio_plan({"--radio-blue": same,
                      "--radio-yellow": parse_sink_url("serial:/dev/ttyUSB1")}, 5)
    # the simulator takes both teams on one UDP port: that is not a modem
    udp = parse_sink_url("udp://127.0.0.1:10301")
    check_radio_plan({"--radio-blue": udp, "--radio-yellow": udp}, 6)


def test_a_line_too_slow_for_six_robots_is_refused_with_the_arithmetic():
    slow = parse_sink_url("serial:/dev/ttyUSB0")
    with pytest.raises(ValueError) as refused:
        check_radio_plan({"--radio-blue": slow}, 6)
    text = str(refused.value)
    # 6 robots: 2 packets a cycle, 2 x 32 x 10 x 60 = 38400 bit/s, all of 38.4 kbps
    assert "too slow for 6 robots" in text
    assert "2 x 32 bytes x 10 bits x 60 Hz = 38400 bit/s, 100 % of 38400 baud" in text
    assert "serial:/dev/ttyUSB0?baud=57600" in text and "--field ssl2010" in text
    check_radio_plan({"--radio-blue": slow}, 5)              # 50 %
    check_radio_plan({"--radio-blue": parse_sink_url("serial:/dev/ttyUSB0?baud=57600")}, 6)


def test_kickoff_server_refuses_one_modem_for_both_teams_at_start(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "framework.cli", "server", "--vision", "none", "--referee",
         "none", "--bind", "127.0.0.1", "--port", "0", "--radio-blue", "serial:/dev/null",
         "--radio-yellow", "serial:/dev/null", "--duration", "1"],
        cwd=REPOSITORY, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "name the same modem (/dev/null)" in result.stderr
    assert "Traceback" not in result.stderr


def test_kickoff_server_opens_the_modem_once(monkeypatch):
    import serial

    from framework.cli import main

    opened = []
    real = serial.Serial

    def counting(*args, **kwargs):
        opened.append(kwargs.get("port", args[0] if args else None))
        return real(*args, **kwargs)

    monkeypatch.setattr(serial, "Serial", counting)
    master, slave = os.openpty()
    device = os.ttyname(slave)
    try:
        code = main(["server", "--vision", "none", "--referee", "none", "--bind", "127.0.0.1",
                     "--port", "0", "--radio-blue", f"serial:{device}", "--duration", "0.3"])
        received = read_all(master, settle_s=0.1)
    finally:
        os.close(master)
        os.close(slave)
    assert code == 0
    assert opened == [device]            # once: opening toggles DTR, which resets some adapters
    assert len(received) >= 32 * 10      # and it was the port the packets went through


def test_the_stop_log_counts_radio_packets_sent_and_dropped_apart(tmp_path):
    """A modem that vanishes mid-run: the server's stop line says how many were sent and
    dropped, and the log says once what happened."""
    link = tmp_path / "modem"
    master, slave = os.openpty()
    os.symlink(os.ttyname(slave), link)
    process = subprocess.Popen(
        [sys.executable, "-m", "framework.cli", "server", "--vision", "none", "--referee",
         "none", "--bind", "127.0.0.1", "--port", "0", "--radio-blue", f"serial:{link}",
         "--duration", "4"], cwd=REPOSITORY, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 30
        received = b""
        while len(received) < 32 * 30 and time.monotonic() < deadline:
            ready, _, _ = select.select([master], [], [], 0.05)
            if ready:
                received += os.read(master, 4096)
        os.close(master)            # gone for the rest of the run
        os.close(slave)
        link.unlink()
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 0, stderr
    sent = int(stderr.split("'radio.blue.sent': ")[1].split(",")[0].split("}")[0])
    dropped = int(stderr.split("'radio.blue.dropped': ")[1].split(",")[0].split("}")[0])
    built = int(stderr.split("'radio.built': ")[1].split(",")[0].split("}")[0])
    assert sent >= len(received) // 32 and dropped > 30
    assert sent + dropped == built // 2 + 3     # blue's half of the built, and three STOPs
    assert stderr.count("radio blue: the modem at") == 1, stderr



def test_a_packet_that_would_wait_more_than_a_cycle_is_dropped_by_the_line_account():
    """The sink's own account of the line, on a clock the test drives: at 38400 baud a packet
    takes 32 x 10 / 38400 = 8.33 ms, so packets handed over at once queue up on the line; the
    one that would start more than a cycle (16.7 ms) late is dropped instead."""
    master, slave = os.openpty()
    os.set_blocking(master, False)
    now = [100.0]
    try:
        with SerialSink(os.ttyname(slave), clock=lambda: now[0]) as sink:
            for k in range(3):           # waits 0, 8.3 and 16.0 ms: all start within a cycle
                sink.send(numbered_packet(k))
                now[0] += 0.00025
            sink.send(numbered_packet(3))  # would wait 24.2 ms: dropped, not queued
            assert (sink.sent, sink.dropped) == (3, 1)
            assert sink.status()["state"] == "behind"
            assert "not taking data at 38400 baud" in sink.status()["problem"]
            now[0] += 0.030              # the line has sent everything: the next one goes out
            time.sleep(0.03)             # (and so has the pseudo-terminal, in real time)
            sink.send(numbered_packet(4))
            assert (sink.sent, sink.dropped) == (4, 1)
            assert sink.status()["state"] == "ok"
        received = read_all(master)
        assert [packet_index(received[k:k + 32]) for k in range(0, len(received), 32)] == [
            0, 1, 2, 4]
    finally:
        os.close(master)
        os.close(slave)
