"""The GUI shows the radio link (issue 16, finding 8): a modem that goes away turns its header
tag red with the problem and the counts, in a real browser; its pseudo-terminal stands in for
the modem, so pyserial does the work."""

from __future__ import annotations

import os
import time

from framework.gui.server import GuiServer, ServerFeed
from framework.radio import NullSink, SerialSink, encode_packet
from framework.server.core import ServerConfig, ServerCore
from framework.world.state import RobotCommand, Team


def test_a_modem_that_goes_away_is_shown_in_the_header(page, loop_thread, tmp_path):
    link = tmp_path / "modem"
    master, slave = os.openpty()
    os.symlink(os.ttyname(slave), link)
    sink = SerialSink(str(link), name="radio blue")
    core = ServerCore(ServerConfig(), start_time=time.monotonic())
    gui = GuiServer(ServerFeed(core, radio={Team.BLUE: sink, Team.YELLOW: NullSink()}))
    port = loop_thread.run(gui.start("127.0.0.1", 0))
    packet = encode_packet(Team.BLUE, 0, [RobotCommand(0.0, 0.0, 0.0)])
    closed = False
    try:
        loop_thread.call(sink.send, packet)
        page.goto(f"http://127.0.0.1:{port}/")
        page.wait_for_function(
            "document.getElementById('radio-status').innerText.includes('radio blue ok')")
        tags = page.locator("#radio-status span")
        assert tags.count() == 1                    # no tag for the team without a modem
        assert "bad" not in tags.first.get_attribute("class")
        os.close(master)                            # unplugged
        os.close(slave)
        closed = True
        link.unlink()
        for _ in range(3):
            loop_thread.call(sink.send, packet)
        page.wait_for_function(
            "document.getElementById('radio-status').innerText.includes('radio blue down')")
        tag = page.locator("#radio-status span").first
        assert "bad" in tag.get_attribute("class")
        title = tag.get_attribute("title")
        assert title.startswith(f"{link}: 1 sent, 3 dropped")
        assert "Check its USB cable" in title
    finally:
        loop_thread.run(gui.stop())
        loop_thread.call(sink.close)
        if not closed:
            os.close(master)
            os.close(slave)
