"""Team keys (issue 16): only a team's own clients claim its robots, even after a timeout;
without keys, today's behaviour."""

import subprocess
import sys

import pytest

from framework.protocol import messages as msg
from framework.protocol.team_key import new_team_key, read_team_key
from framework.server.core import ServerConfig, ServerCore
from framework.world.state import Team

KEY = "Xq3vT0b-9kLr2mPz_aW7yE5uN1cH8sJd"
OWN = ("127.0.0.1", 40001)
OTHER = ("127.0.0.1", 40002)


def init(version=2, number=1, team=Team.BLUE, key=None, name="pc"):
    return msg.Init(version, number, team, name, key=key).encode()


def error_code(outputs):
    message = msg.decode_server(outputs[0][1])
    assert isinstance(message, msg.Error)
    return message.code, message.text


def test_init_carries_the_key_in_version_2_only():
    data = init(key=KEY)
    assert data.endswith(b" (key " + KEY.encode() + b"))")
    assert msg.decode_client(data) == msg.Init(2, 1, Team.BLUE, "pc", key=KEY)
    with pytest.raises(msg.MessageError, match="version-2 part"):
        msg.decode_client(b"(init (version 1) (number 1) (blue) (global2) (Myname pc) "
                          b"(key " + KEY.encode() + b"))")
    with pytest.raises(msg.MessageError, match="TeamKey must be 8-128"):
        msg.decode_client(b"(init (version 2) (number 1) (blue) (global2) (Myname pc) (key ab))")
    with pytest.raises(msg.MessageError, match="twice"):
        msg.decode_client(b"(init (version 2) (number 1) (blue) (global2) (Myname pc) "
                          b"(key " + KEY.encode() + b") (key " + KEY.encode() + b"))")


def test_a_keyed_team_takes_only_clients_with_its_key_even_after_a_timeout():
    core = ServerCore(ServerConfig(team_keys={Team.BLUE: KEY}, client_timeout_s=1.0))
    code, text = error_code(core.on_datagram(OTHER, init(), 0.0))
    assert code == "bad-key" and "--team-key" in text
    code, text = error_code(core.on_datagram(OTHER, init(key="A" * 32), 0.0))
    assert code == "bad-key" and "not team blue's" in text
    assert core.on_datagram(OTHER, init(version=1), 0.0) == []  # v1 cannot send a key
    assert core.sessions.owner(Team.BLUE, 1) is None
    assert core.on_datagram(OWN, init(key=KEY), 0.1)[0][1] == b"(init 2 1 global2)"
    core.on_datagram(OWN, b"(com (100 0 0))", 0.2)
    core.on_frame(5.0)  # silent: the session ends
    assert core.sessions.owner(Team.BLUE, 1) is None
    code, _ = error_code(core.on_datagram(OTHER, init(), 5.1))
    assert code == "bad-key" and core.sessions.owner(Team.BLUE, 1) is None
    assert core.on_datagram(OWN, init(key=KEY), 5.2)[0][1] == b"(init 2 1 global2)"
    assert core.counters["client.rejected.bad-key"] == 4
    # the other team has no key: open to every client, as without keys
    assert core.on_datagram(OTHER, init(version=1, team=Team.YELLOW), 5.3) == [
        (OTHER, b"(init 1 1 global2)")]


def test_without_keys_any_client_claims_a_free_robot():
    core = ServerCore(ServerConfig())
    assert core.on_datagram(OTHER, init(version=1), 0.0) == [(OTHER, b"(init 1 1 global2)")]
    # a key nobody asked for is accepted and ignored
    assert core.on_datagram(OWN, init(number=2, key=KEY), 0.0)[0][1] == b"(init 2 2 global2)"


def test_a_key_file_is_its_first_line_and_a_bad_one_is_named(tmp_path):
    good = tmp_path / "blue.key"
    key = new_team_key()
    good.write_text(f"  {key}\n# the blue team's\n")
    assert read_team_key(good) == key
    bad = tmp_path / "bad.key"
    bad.write_text("short\n")
    with pytest.raises(ValueError, match=r"bad\.key: the first line must be the key"):
        read_team_key(bad)
    with pytest.raises(ValueError, match="missing.key"):
        read_team_key(tmp_path / "missing.key")


def _kickoff(*args):
    return subprocess.run([sys.executable, "-m", "framework.cli", *args], capture_output=True,
                          text=True, timeout=120)


def test_the_command_lines_refuse_a_bad_key_file(tmp_path):
    missing = tmp_path / "none.key"
    server = _kickoff("server", "--team-key", f"blue={missing}", "--duration", "1")
    assert server.returncode == 2 and "none.key" in server.stderr
    server = _kickoff("server", "--team-key", "green=x.key", "--duration", "1")
    assert server.returncode == 2 and "blue=FILE or yellow=FILE" in server.stderr
    client = _kickoff("client", "--team", "baseline", "--color", "blue", "--number", "1",
                      "--team-key", str(missing))
    assert client.returncode == 2 and "--team-key" in client.stderr and "none.key" in client.stderr


def test_kickoff_client_with_the_key_file_gets_its_robot_in_lockstep(tmp_path):
    from framework.server.lockstep import LockstepServer
    from tests.paths import REPOSITORY

    key_file = tmp_path / "blue.key"
    key_file.write_text(KEY + "\n")
    core = ServerCore(ServerConfig(team_keys={Team.BLUE: KEY}), start_time=0.0)
    fixed = str(REPOSITORY / "tests" / "client" / "teams" / "fixed")
    with LockstepServer(core, budget_s=1.0) as server:
        def client(*extra):
            return subprocess.Popen(
                [sys.executable, "-m", "framework.client", "--team", fixed, "--color", "blue",
                 "--number", str(len(extra) // 2 + 1), "--server", f"127.0.0.1:{server.port}",
                 "--defend", "negative", "--timeout", "3", "--duration", "4", *extra],
                cwd=REPOSITORY, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

        without, keyed = client(), client("--team-key", str(key_file))
        try:
            assert server.wait_for_clients(1, timeout_s=60.0)
            server.wait_for_clients(2, timeout_s=1.0)  # the keyless one never gets in
        finally:
            without.kill()
            keyed.kill()
            without.communicate()
            keyed.communicate()
    owners = {number: core.sessions.owner(Team.BLUE, number) for number in (1, 2)}
    assert owners[1] is None and owners[2] is not None
    assert core.counters["client.rejected.bad-key"] >= 1
