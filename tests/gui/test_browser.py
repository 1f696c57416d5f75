"""The GUI in a real browser: what it draws, manual control down to the radio bytes, the
connection log, and replay seeking. Every server runs on 127.0.0.1 with ports the OS chooses."""

from __future__ import annotations

import math
import socket
import threading
import time

import pytest

from framework.gui.server import GuiServer, ServerFeed, SimFeed
from framework.protocol import messages as msg
from framework.radio.packet import decode_packet
from framework.radio.transport import UdpSink
from framework.server.core import ServerConfig, ServerCore
from framework.server.endpoints import parse_udp_url
from framework.server.realtime import RealtimeServer
from framework.world.field import field_by_name
from framework.world.state import Team
from sim.realtime import RealtimeSimulator
from sim.simulator import SimConfig, Simulator
from tests.gui.conftest import shoot

BLUE_RGB = (0x2F, 0x6F, 0xDF)
YELLOW_RGB = (0xF2, 0xD2, 0x1B)
FIELD_RGB = (0x2E, 0x7D, 0x32)


def _pixel(page, x: float, y: float) -> tuple[int, int, int]:
    return tuple(page.evaluate(
        "([x, y]) => Array.from(document.getElementById('field').getContext('2d')"
        ".getImageData(Math.round(x), Math.round(y), 1, 1).data.slice(0, 3))", [x, y]))


def _expected_px(page, field, x_m: float, y_m: float) -> tuple[float, float]:
    """Where docs/gui.md says a field point is drawn: the field and its boundary fitted and
    centred in the canvas, y up. Computed here, not by the page."""
    width, height = page.evaluate(
        "() => { const r = document.getElementById('field').getBoundingClientRect();"
        " return [r.width, r.height]; }")
    half_x = field.length_m / 2 + field.boundary_width_m
    half_y = field.width_m / 2 + field.boundary_width_m
    scale = min(width / (2 * half_x), height / (2 * half_y))
    return width / 2 + x_m * scale, height / 2 - y_m * scale


def _close(rgb, expected, tolerance=30) -> bool:
    return all(abs(a - b) <= tolerance for a, b in zip(rgb, expected))


def test_robots_are_drawn_where_the_simulator_put_them(page, loop_thread):
    field = field_by_name("ssl2010")
    sim = Simulator(SimConfig(referee=None, controller="numpy"), seed=3)
    placed = {(Team.BLUE, 0): (1.0, 0.5, 0.3), (Team.YELLOW, 2): (-2.0, -1.2, 2.0)}
    for (team, robot_id), (x, y, heading) in placed.items():
        sim.place_robot(team, robot_id, x, y, heading)
    sim.place_ball(0.4, -0.9)
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    vision = parse_udp_url(f"udp://127.0.0.1:{sink.getsockname()[1]}")
    runner = RealtimeSimulator(sim, vision, parse_udp_url("udp://127.0.0.1:0"))
    feed = SimFeed(sim)
    runner.on_frame = feed.on_frame
    gui = GuiServer(feed)
    port = loop_thread.run(gui.start("127.0.0.1", 0))
    task = loop_thread.spawn(runner.run(30.0))
    try:
        page.goto(f"http://127.0.0.1:{port}/")
        page.wait_for_function("window.kickoff.frames > 3 && window.kickoff.drawn.robots.length")
        drawn = page.evaluate("window.kickoff.drawn")
        truth = loop_thread.call(sim.world)
        by_key = {(r["team"], r["number"]): r for r in drawn["robots"]}
        assert len(by_key) == 2 * field.robots_per_team
        for (team, robot_id), (x, y, heading) in placed.items():
            robot = by_key[(team.value, robot_id + 1)]
            assert robot["x"] == pytest.approx(x, abs=0.005)
            assert robot["y"] == pytest.approx(y, abs=0.005)
            assert robot["heading"] == pytest.approx(heading, abs=0.02)
            state = truth.robot(team, robot_id)
            assert robot["x"] == pytest.approx(state.x_m, abs=0.005)
            # The pixels: the team's colour at the robot's back (its number is in the middle),
            # the field's green a robot's diameter away where nothing stands.
            back = heading + math.pi
            px, py = _expected_px(page, field, x + 0.06 * math.cos(back),
                                  y + 0.06 * math.sin(back))
            colour = BLUE_RGB if team is Team.BLUE else YELLOW_RGB
            assert _close(_pixel(page, px, py), colour), (team, _pixel(page, px, py))
            ex, ey = _expected_px(page, field, x, y + 0.25)
            assert _close(_pixel(page, ex, ey), FIELD_RGB)
        assert page.locator("#positions tbody tr").first.inner_text().startswith("blue 1\t1000")
        shoot(page, "sim-robots")
    finally:
        task.cancel()
        loop_thread.run(gui.stop())
        runner.close()
        sim.close()
        sink.close()


def _radio_slots(sink: socket.socket, number: int, want, timeout_s: float = 5.0):
    """Read blue radio packets until robot ``number``'s slot satisfies ``want``; its fields."""
    deadline = time.monotonic() + timeout_s
    fields = None
    while time.monotonic() < deadline:
        sink.settimeout(max(0.01, deadline - time.monotonic()))
        try:
            data = sink.recv(64)
        except TimeoutError:
            break
        packet = decode_packet(data)
        if packet.team is not Team.BLUE or packet.page != 0:
            continue
        fields = packet.slots[number - 1].fields
        if want(fields):
            return fields, packet
    raise AssertionError(f"no radio packet for blue {number} matched; last fields {fields}")


def test_manual_control_reaches_the_radio_packets(page, loop_thread):
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    core = ServerCore(ServerConfig(client_timeout_s=30.0), start_time=time.monotonic())
    server = loop_thread.call(lambda: RealtimeServer(
        core, ("127.0.0.1", 0), radio={Team.BLUE: UdpSink("127.0.0.1", sink.getsockname()[1])}))
    gui = GuiServer(ServerFeed(core, stats=server.stats))
    port = loop_thread.run(gui.start("127.0.0.1", 0))
    task = loop_thread.spawn(server.run(60.0))
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    driving = threading.Event()

    def drive() -> None:
        # A client drives blue 3 at 500 mm/s: radio speed code round(0.5 / 0.016) = 31. It keeps
        # sending, as a client does every frame: a silent one's robot gets STOP within 100 ms.
        client.sendto(msg.Init(1, 3, Team.BLUE, "student").encode(),
                      ("127.0.0.1", server.client_port))
        while not driving.wait(0.016):
            client.sendto(b"(com (500 0 0 0 0 0))", ("127.0.0.1", server.client_port))

    driver = threading.Thread(target=drive, daemon=True)
    driver.start()
    try:
        fields, _ = _radio_slots(sink, 3, lambda f: f.speed == 31)
        page.goto(f"http://127.0.0.1:{port}/")
        page.wait_for_function("window.kickoff.frames > 2")
        page.check("#manual-blue-3")
        page.click("#manual-toggle")
        page.locator("body").focus()
        page.keyboard.down("w")
        # 1.0 m/s straight ahead: 1.0 / 0.016 = 62.5, which rounds up to 63 (docs/radio.md);
        # direction 0; the other robots keep STOP.
        fields, packet = _radio_slots(sink, 3, lambda f: f.speed == 63)
        assert (fields.direction, fields.omega, fields.kick_mode) == (0, 0, 0)
        assert all(packet.slots[k].fields.speed == 0 for k in (0, 1, 3, 4))
        # Forward and left at once: direction 45 degrees = 45 / (360 / 256) = 32 codes.
        page.keyboard.down("a")
        fields, _ = _radio_slots(sink, 3, lambda f: f.direction == 32)
        assert fields.speed == 63
        page.wait_for_selector("#commands tr.manual")
        assert "manual" in page.locator("#commands tr.manual").first.inner_text()
        shoot(page, "server-manual-control")
        page.keyboard.up("a")
        page.keyboard.up("w")
        page.click("#manual-toggle")  # off: the client's 500 mm/s comes back
        fields, _ = _radio_slots(sink, 3, lambda f: f.speed == 31)
    finally:
        driving.set()
        driver.join(timeout=5)
        task.cancel()
        loop_thread.run(gui.stop())
        loop_thread.call(server.close)
        client.close()
        sink.close()


def test_connection_log_shows_a_connection_and_a_timeout(page, loop_thread):
    core = ServerCore(ServerConfig(client_timeout_s=1.0), start_time=time.monotonic())
    server = loop_thread.call(lambda: RealtimeServer(core, ("127.0.0.1", 0)))
    gui = GuiServer(ServerFeed(core, stats=server.stats))
    port = loop_thread.run(gui.start("127.0.0.1", 0))
    task = loop_thread.spawn(server.run(60.0))
    alive = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    silent = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    address = ("127.0.0.1", server.client_port)
    stop = threading.Event()

    def keep_alice_alive():
        # Its own thread, every 50 ms: a slow page.inner_text() on a loaded machine (it has
        # taken over 0.3 s) must not make alice look silent too.
        while not stop.wait(0.05):
            alive.sendto(b"(com (0 0 0))", address)

    keeper = threading.Thread(target=keep_alice_alive, daemon=True)
    try:
        page.goto(f"http://127.0.0.1:{port}/")
        alive.sendto(msg.Init(1, 1, Team.BLUE, "alice-pc").encode(), address)
        silent.sendto(msg.Init(1, 2, Team.YELLOW, "bob-pc").encode(), address)
        keeper.start()
        deadline = time.monotonic() + 10.0
        log = page.locator("#log")
        while time.monotonic() < deadline:
            text = log.inner_text()
            if "communication lost" in text:
                break
            time.sleep(0.05)
        text = log.inner_text()
        assert "alice-pc(blue,1)" in text and "connected" in text
        lost = [line for line in text.splitlines() if "communication lost" in line]
        assert len(lost) == 1 and "bob-pc(yellow,2)" in lost[0]
        assert "alice-pc" not in lost[0]
        page.wait_for_function(
            "document.querySelector('#clients tbody').innerText.includes('alice-pc')")
        clients = page.locator("#clients tbody").inner_text()
        assert "bob-pc" not in clients
        assert page.locator("#log li.lost").count() == 1
        shoot(page, "server-connection-log")
    finally:
        stop.set()
        if keeper.is_alive():
            keeper.join(1.0)
        task.cancel()
        loop_thread.run(gui.stop())
        loop_thread.call(server.close)
        alive.close()
        silent.close()


def test_replay_seeks_to_a_given_time(page, loop_thread, tmp_path):
    path = tmp_path / "match.log"
    with Simulator(SimConfig(controller="numpy"), seed=5, log=str(path)) as sim:
        sim.place_robot(Team.BLUE, 0, 1.0, 0.5, 0.0)
        for _ in range(120):  # 0-2 s
            sim.step(())
        sim.place_robot(Team.BLUE, 0, -1.5, -0.8, 1.0)
        for _ in range(120):  # 2-4 s
            sim.step(())
    gui = GuiServer(None, replays=[path])
    port = loop_thread.run(gui.start("127.0.0.1", 0))
    try:
        page.goto(f"http://127.0.0.1:{port}/")
        page.wait_for_function("window.kickoff.state.replay && window.kickoff.frames > 0")
        assert page.locator("#timeline .mark").count() >= 2  # the referee's first commands
        for seconds, (x, y) in ((3.0, (-1.5, -0.8)), (1.0, (1.0, 0.5))):
            page.fill("#replay-time-input", str(seconds))
            page.click("#replay-go")
            page.wait_for_function(f"window.kickoff.state.replay.shown === {seconds}")
            page.wait_for_function(f"window.kickoff.drawn.time === {seconds}")
            robot = next(r for r in page.evaluate("window.kickoff.drawn.robots")
                         if r["team"] == "blue" and r["number"] == 1)
            assert robot["x"] == pytest.approx(x, abs=0.01)  # vision noise: 2 mm sigma
            assert robot["y"] == pytest.approx(y, abs=0.01)
            assert page.locator("#replay-time").inner_text().startswith(f"{seconds:.2f} /")
            shoot(page, f"replay-at-{seconds:g}s")
        page.fill("#replay-time-input", "3")
        page.click("#replay-go")
        page.wait_for_function("window.kickoff.drawn.time === 3")
    finally:
        loop_thread.run(gui.stop())


def test_debug_drawings_of_a_version_2_client_are_drawn(page, loop_thread):
    field = field_by_name("ssl2010")
    core = ServerCore(ServerConfig(client_timeout_s=30.0), start_time=time.monotonic())
    server = loop_thread.call(lambda: RealtimeServer(core, ("127.0.0.1", 0)))
    gui = GuiServer(ServerFeed(core, stats=server.stats))
    port = loop_thread.run(gui.start("127.0.0.1", 0))
    task = loop_thread.spawn(server.run(60.0))
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    address = ("127.0.0.1", server.client_port)
    try:
        client.sendto(msg.Init(2, 2, Team.YELLOW, "artist").encode(), address)
        # A horizontal line across the lower half, and a circle of 400 mm around (1.5, 1.0) m.
        client.sendto(b"(draw (line -2000 -1500 2000 -1500) (circle 1500 1000 400))", address)
        page.goto(f"http://127.0.0.1:{port}/")
        page.wait_for_function("window.kickoff.state.frame && "
                               "window.kickoff.state.frame.drawings.length === 2")
        page.wait_for_timeout(100)  # one more animation frame
        drawing_rgb = (0xFF, 0xF5, 0x9D)  # yellow team's drawing colour
        for x, y in ((0.0, -1.5), (-1.9, -1.5), (1.5, 1.4), (1.1, 1.0)):
            px, py = _expected_px(page, field, x, y)
            assert _close(_pixel(page, px, py), drawing_rgb, tolerance=60), (x, y)
        px, py = _expected_px(page, field, 0.5, -1.3)  # beside the line: grass
        assert _close(_pixel(page, px, py), FIELD_RGB)
        shoot(page, "server-debug-drawings")
    finally:
        task.cancel()
        loop_thread.run(gui.stop())
        loop_thread.call(server.close)
        client.close()
