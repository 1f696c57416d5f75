"""The kickoff command line: help texts, refusal of bad options, and a short real server run."""

import json
import subprocess
import sys

import pytest

from framework.cli import build_parser
from tests.paths import REPOSITORY

KICKOFF = [sys.executable, "-m", "framework.cli"]


def test_server_help_explains_every_option():
    text = build_parser()._subparsers._group_actions[0].choices["server"].format_help()
    for option in ("--vision", "--referee", "--refbox", "--radio-blue", "--radio-yellow",
                   "--port", "--bind", "--field", "--client-timeout", "--nice", "--lock-memory",
                   "--rt-priority", "--log-level",
                   "--log-format"):
        assert option in text
    assert "224.5.23.2:10020" in text and "10700" in text and "serial:/dev/ttyUSB0" in text


@pytest.mark.parametrize("argv,complaint", [
    (["server", "--vision", "http://127.0.0.1:1"], "--vision must look like udp://"),
    (["server", "--port", "70000"], "not a port number"),
    (["server", "--client-timeout", "-1"], "must be greater than 0"),
    (["server", "--radio-blue", "carrier-pigeon"], "serial:"),
    (["server", "--field", "moon"], "invalid choice"),
    (["server", "--nice", "-21"], "not a niceness (-20 to 19)"),
    (["server", "--nice", "fast"], "not a whole number"),
    (["bench", "server", "--nice", "20"], "not a niceness (-20 to 19)"),
    (["server", "--rt-priority", "0"], "not a real-time priority (1 to 99)"),
    (["bench", "server", "--rt-priority", "high"], "not a whole number"),
])
def test_bad_options_are_refused_with_the_reason(argv, complaint):
    result = subprocess.run(KICKOFF + argv, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert complaint in result.stderr


def test_the_server_runs_and_logs_json():
    result = subprocess.run(
        KICKOFF + ["server", "--vision", "udp://127.0.0.1:0", "--referee", "none",
                   "--bind", "127.0.0.1", "--port", "0", "--duration", "0.5",
                   "--log-format", "json"],
        capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    lines = [json.loads(line) for line in result.stderr.splitlines()]
    assert lines[0]["message"].startswith("serving clients on udp://127.0.0.1:")
    assert "stopped after" in lines[-1]["message"]
    assert all(line["logger"] == "kickoff.server" for line in lines)


SHORT_SERVER = KICKOFF + ["server", "--vision", "udp://127.0.0.1:0", "--referee", "none",
                          "--bind", "127.0.0.1", "--port", "0", "--duration", "0.3"]


def _short_server_unprivileged(*options: str) -> subprocess.CompletedProcess:
    """A 0.3 s server run with ``options`` and without any privilege: no capabilities, none to
    be gained (setpriv), and no memlock, rtprio or nice allowance (prlimit, so the machine's own
    limits do not matter).

    The user stays the same on purpose: what the kernel checks for a niceness below 0, the FIFO
    class and mlockall are capabilities and these limits, not the uid, and a process of another
    user (nobody) could not read a clone in a folder of mode 700, its virtual environment, or a
    Python under /root. This one imports exactly what the test process does, wherever it lies.
    """
    return subprocess.run(["prlimit", "--memlock=0", "--rtprio=0", "--nice=0", "--",
                           "setpriv", "--inh-caps=-all", "--bounding-set=-all", "--no-new-privs",
                           "--", *SHORT_SERVER, *options],
                          capture_output=True, text=True, timeout=60)


def _probe(code: str) -> str:
    """What a fresh interpreter prints running ``code`` (so the test process is not changed)."""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_a_nicer_server_runs_and_a_forbidden_niceness_is_explained():
    """Raising the niceness is always allowed; lowering it needs root (setpriority(2))."""
    assert subprocess.run(SHORT_SERVER + ["--nice", "5"], capture_output=True,
                          timeout=60).returncode == 0
    unprivileged = _short_server_unprivileged("--nice", "-5")
    assert unprivileged.returncode == 2, unprivileged.stderr
    assert "--nice -5: not allowed; a niceness below 0 needs root" in unprivileged.stderr


def test_locked_memory_is_locked_and_a_forbidden_lock_is_explained():
    """mlockall(2) needs CAP_IPC_LOCK (root) or a memlock limit above the process's size."""
    locked = _probe("from framework.process import lock_memory; ok = lock_memory('probe'); "
                    "print(ok, [l for l in open('/proc/self/status') if l.startswith('VmLck')][0])")
    assert locked.startswith("True")
    assert int(locked.split()[2]) > 1000  # kB: the interpreter and its libraries
    unprivileged = _short_server_unprivileged("--lock-memory")
    assert unprivileged.returncode == 2, unprivileged.stderr
    assert "--lock-memory: not allowed" in unprivileged.stderr
    assert "needs root (CAP_IPC_LOCK)" in unprivileged.stderr


def test_a_real_time_server_is_in_the_fifo_class_and_a_forbidden_one_is_explained():
    fifo = _probe("import os; from framework.process import set_rt_priority; "
                  "print(set_rt_priority(7, 'probe'), os.sched_getscheduler(0) == os.SCHED_FIFO, "
                  "os.sched_getparam(0).sched_priority)")
    assert fifo.split() == ["True", "True", "7"]
    unprivileged = _short_server_unprivileged("--rt-priority", "10")
    assert unprivileged.returncode == 2, unprivileged.stderr
    assert "--rt-priority 10: not allowed; the real-time class needs root" in unprivileged.stderr


@pytest.mark.parametrize("start, started", [
    ("from framework.cli import build_parser; build_parser()", "framework.client.cli"),
    ("import framework.grading.team_match", "framework.grading.sandbox"),
])
def test_a_client_process_starts_without_the_simulator_server_or_tracker(start, started):
    """Every robot is its own ``kickoff client`` process (ten a match), and each builds the
    whole command line; a student's robot being graded has two more, the sandbox's launcher and
    relay (``framework.grading.team_match``). None of them may import the simulator (pymunk),
    the tracker (filterpy, and through it scipy) or the GUI and grading stacks, which they never
    use and which cost about 0.8 s of CPU per process (1.2 s against 0.4 s for
    ``kickoff client --help``)."""
    probe = f"import sys; {start}; print(' '.join(sorted(sys.modules)))"
    loaded = set(subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                                check=True).stdout.split())
    packages = {name.split(".")[0] for name in loaded}
    assert not packages & {"pymunk", "filterpy", "scipy", "aiohttp", "nbgrader", "serial"}
    assert not loaded & {"sim.simulator", "framework.server.core", "framework.tracking"}
    assert started in loaded  # the probe did what it says


def test_run_as_batch_work_puts_a_process_in_the_batch_class_or_says_it_could_not():
    import os
    import subprocess
    import sys

    from framework.process import run_as_batch_work

    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        assert os.sched_getscheduler(child.pid) == os.SCHED_OTHER
        assert run_as_batch_work(child.pid) is True
        assert os.sched_getscheduler(child.pid) == os.SCHED_BATCH
    finally:
        child.kill()
        child.wait()
    assert run_as_batch_work(child.pid) is False  # gone: refused, no exception


def test_a_reader_that_stops_early_gets_no_traceback(tmp_path):
    """``kickoff check turn | head -1``: the checks go on printing after the reader is gone."""
    (tmp_path / "turning.py").write_text((REPOSITORY / "exercises" / "turning.py").read_text()
                                         .replace("# YOUR CODE HERE", "x = 1  # mine", 1))
    process = subprocess.Popen(KICKOFF + ["check", "turn", "--dir", str(tmp_path), "--pictures",
                                          str(tmp_path / "pictures")],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path)
    process.stdout.readline()
    process.stdout.close()          # as head does after its line
    _, errors = process.communicate(timeout=300)
    assert b"Traceback" not in errors and b"BrokenPipeError" not in errors, errors.decode()
