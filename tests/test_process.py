"""framework.process: the helpers about processes that several layers share."""

from __future__ import annotations

import os
import subprocess
import sys
import time

from framework.process import process_alive


def test_a_running_process_is_alive_and_a_zombie_or_a_reaped_one_is_not():
    assert process_alive(os.getpid())
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    deadline = time.monotonic() + 10
    # exited but not reaped: a zombie, which a stale-leftover sweep must treat as gone
    while time.monotonic() < deadline:
        with open(f"/proc/{child.pid}/stat") as stat:
            if stat.read().rpartition(")")[2].split()[0] == "Z":
                break
        time.sleep(0.01)
    assert not process_alive(child.pid)
    child.wait()
    assert not process_alive(child.pid)     # reaped: no such process
