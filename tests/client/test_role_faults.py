"""What the client does when a role's code misbehaves: the robot stands still, the client goes on,
and the log names the fault's kind the way the grader labels it (framework/client/engine.py).

Every expectation is a count of frames or calls worked out from the rule in the engine's
docstring (3 over-budget frames in a row, then asked again every 60 frames), not measured.
"""

from __future__ import annotations

import itertools
import logging
import socket

import pytest

from framework.client.engine import OVERRUNS_BEFORE_REST, REST_FRAMES, RobotBrain
from framework.client.team import resolve_team
from framework.protocol import messages as msg
from framework.world.state import Team

SYMBOLS = ("AT1", "AT2", "BG", "PC", "PW1", "PW2", "GD")
_NAMES = itertools.count()


def team_of(tmp_path, body: str, header: str = ""):
    """A team whose every role counts its calls in ``self.calls`` and then runs ``body``."""
    folder = tmp_path / f"faulty_team_{next(_NAMES)}"   # a package name not imported before
    folder.mkdir()
    (folder / "__init__.py").write_text("")
    (folder / "roles.py").write_text(
        header + "from framework.student import Command, Role, Vec2\n\n\nclass Faulty(Role):\n"
        "    calls = 0\n\n    def tick(self, world):\n        Faulty.calls += 1\n"
        + "".join(f"        {line}\n" for line in body.splitlines()))
    (folder / "team.toml").write_text("goalkeeper = 0\n[roles]\n" + "".join(
        f'{symbol} = ".roles:Faulty"\n' for symbol in SYMBOLS))
    return resolve_team(folder)


def brain_playing(team) -> RobotBrain:
    brain = RobotBrain(team, Team.BLUE, 2, defend_positive=False, tick_budget_s=0.05)
    brain.on_hear(msg.Hear(1.0, 99, msg.RefereeBox(ord("s"))))   # force start: in play
    return brain


FRAME = msg.See(1.0, msg.SeenBall(1000.0, 500.0), (msg.SeenRobot(Team.BLUE, 2, 0.0, 0.0, 0.0),))


def calls(brain: RobotBrain) -> int:
    """How often the team's role class was asked (one class for every symbol)."""
    return type(next(iter(brain.roles.values()))).calls


def test_a_role_calling_sys_exit_does_not_end_the_client(tmp_path, caplog):
    brain = brain_playing(team_of(tmp_path, "import sys\nsys.exit(3)"))
    with caplog.at_level(logging.WARNING, "kickoff.client"):
        for _ in range(3):
            com, _ = brain.on_see(FRAME)                 # no SystemExit comes out
            assert com.vel_mmps == 0.0
    assert brain.stats["role.rule-violations"] == 3
    assert "called sys.exit(3)" in caplog.text and "(fault: rule violation" in caplog.text


@pytest.mark.parametrize("catch", [False, True])
def test_a_role_opening_a_connection_is_stopped_and_named_even_if_it_catches_it(
        tmp_path, caplog, catch):
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(1)
    listener.setblocking(False)
    port = listener.getsockname()[1]
    connect = f"socket.create_connection(('127.0.0.1', {port}), timeout=1).sendall(b'x')"
    tried = f"try:\n    {connect}\nexcept BaseException:\n    pass\n" if catch else connect + "\n"
    body = tried + "return Command(Vec2(1.0, 0.0))"
    brain = brain_playing(team_of(tmp_path, body, header="import socket\n"))
    with caplog.at_level(logging.WARNING, "kickoff.client"):
        com, _ = brain.on_see(FRAME)
    with pytest.raises(BlockingIOError):
        listener.accept()                               # nothing connected
    listener.close()
    assert com.vel_mmps == 0.0                          # even the caught one stands still
    assert brain.stats["role.rule-violations"] == 1
    assert "opened a network connection" in caplog.text
    assert "(fault: rule violation" in caplog.text


def test_the_clients_own_socket_still_works_after_a_role_ran(tmp_path):
    brain = brain_playing(team_of(tmp_path, "return Command(Vec2(1.0, 0.0))"))
    com, _ = brain.on_see(FRAME)
    assert com.vel_mmps == pytest.approx(1000.0)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as a, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as b:
        b.bind(("127.0.0.1", 0))
        a.sendto(b"ok", b.getsockname())                # outside a role: not watched
        assert b.recv(10) == b"ok"


def test_a_role_over_budget_three_frames_in_a_row_rests_and_is_asked_again(tmp_path, caplog):
    # Endless for the first three calls, then a plain "drive at 1 m/s".
    body = (f"while Faulty.calls <= {OVERRUNS_BEFORE_REST}:\n    pass\n"
            "return Command(Vec2(1.0, 0.0))")
    brain = brain_playing(team_of(tmp_path, body))
    with caplog.at_level(logging.WARNING, "kickoff.client"):
        for _ in range(OVERRUNS_BEFORE_REST):
            com, _ = brain.on_see(FRAME)
            assert com.vel_mmps == 0.0
    assert brain.stats["role.over-budget"] == OVERRUNS_BEFORE_REST
    assert "asked again only every 60 frames" in caplog.text and "(fault: timeout" in caplog.text
    for _ in range(REST_FRAMES - 1):                     # resting: not asked, standing still
        com, _ = brain.on_see(FRAME)
        assert com.vel_mmps == 0.0
    assert calls(brain) == OVERRUNS_BEFORE_REST
    assert brain.stats["stopped.resting"] == REST_FRAMES - 1
    com, _ = brain.on_see(FRAME)                         # asked again, and in time now
    assert calls(brain) == OVERRUNS_BEFORE_REST + 1
    assert com.vel_mmps == pytest.approx(1000.0)
    com, _ = brain.on_see(FRAME)                         # ... and every frame after that
    assert calls(brain) == OVERRUNS_BEFORE_REST + 2


def test_a_raising_role_is_logged_as_a_crash_every_frame_and_never_rests(tmp_path, caplog):
    brain = brain_playing(team_of(tmp_path, "return 1 / 0"))
    with caplog.at_level(logging.WARNING, "kickoff.client"):
        for _ in range(10):
            brain.on_see(FRAME)
    assert calls(brain) == 10 and brain.stats["role.errors"] == 10
    assert "ZeroDivisionError" in caplog.text and "(fault: crash, seen 3 time(s))" in caplog.text
    assert "(fault: crash, seen 4 time(s))" not in caplog.text     # the first three only


def test_a_command_that_is_not_valid_is_logged_as_illegal_output(tmp_path, caplog):
    brain = brain_playing(team_of(tmp_path, "return 'forward'"))
    with caplog.at_level(logging.WARNING, "kickoff.client"):
        com, _ = brain.on_see(FRAME)
    assert com.vel_mmps == 0.0 and "(fault: illegal output" in caplog.text


def test_a_role_module_calling_sys_exit_when_imported_is_a_broken_role_not_the_end(tmp_path,
                                                                                   caplog):
    brain = brain_playing(team_of(tmp_path, "return Command()", header="import sys\nsys.exit(4)\n"))
    with caplog.at_level(logging.WARNING, "kickoff.client"):
        com, _ = brain.on_see(FRAME)
        com, _ = brain.on_see(FRAME)
    assert com.vel_mmps == 0.0 and brain.stats["role.broken"] == 1
    assert "SystemExit: 4" in caplog.text and "(fault: rule violation" in caplog.text


def test_a_budget_signal_that_interrupts_the_guards_exit_leaves_nothing_armed(tmp_path,
                                                                             monkeypatch):
    """The CPU timer can fire just as the role returns, inside the guard's own exit: then the
    guard must still be off afterwards, or the client's own sendto of its com would count as
    the role's forbidden network use."""
    import signal

    from framework.client import engine

    brain = brain_playing(team_of(tmp_path, "return Command(Vec2(1.0, 0.0))"))
    real_exit = engine._StudentCode.__exit__

    def interrupted_exit(self, *exc_info):
        raise engine.TickBudgetExceeded()  # as the timer's handler would, before any cleanup

    monkeypatch.setattr(engine._StudentCode, "__exit__", interrupted_exit)
    com, _ = brain.on_see(FRAME)
    monkeypatch.setattr(engine._StudentCode, "__exit__", real_exit)
    # every guarded call of this frame (the hooks on entering the role, the tick) was "over"
    assert com.vel_mmps == 0.0 and brain.stats["role.over-budget"] >= 1
    assert engine._Watch.running is False and engine._budget_armed is False
    assert signal.getitimer(signal.ITIMER_PROF) == (0.0, 0.0)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as a, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as b:
        b.bind(("127.0.0.1", 0))
        a.sendto(b"ok", b.getsockname())                # not taken for the role's
        assert b.recv(10) == b"ok"


def test_a_brain_in_another_thread_leaves_the_main_threads_timer_alone(tmp_path):
    import signal
    import threading

    team = team_of(tmp_path, "return Command(Vec2(1.0, 0.0))")
    main, other = brain_playing(team), brain_playing(team)
    with main._guard():
        worker = threading.Thread(target=other.on_see, args=(FRAME,))
        worker.start()
        worker.join()
        assert signal.getitimer(signal.ITIMER_PROF)[0] > 0.0   # still running for main's role
    assert signal.getitimer(signal.ITIMER_PROF) == (0.0, 0.0)
