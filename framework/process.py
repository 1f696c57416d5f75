"""How a ``kickoff`` process claims the machine: niceness, the real-time and batch classes, and
memory locking (Linux), with the ``--nice``, ``--rt-priority`` and ``--lock-memory`` options.

Each function returns False (and, where the user asked for it, prints the command-line fix) when
the system refuses, so a program can carry on or stop with a clear message.
"""

from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import os
import sys

from framework.options import whole_number

niceness = whole_number(-20, 19, "a niceness")
"""An argparse type: a niceness, -20 to 19."""
rt_priority = whole_number(1, 99, "a real-time priority")
"""An argparse type: a SCHED_FIFO priority, 1 to 99."""


def process_alive(pid: int) -> bool:
    """True if process ``pid`` runs: it exists and is not a zombie (a killed worker not yet
    reaped). A process of another user counts as alive."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as stat:
            state = stat.read().rpartition(")")[2].split()[:1]
    except OSError:
        return True
    return state != ["Z"]


def set_niceness(value: int, program: str) -> bool:
    """Give this process the niceness ``value``; False (and a message) if not allowed."""
    try:
        os.setpriority(os.PRIO_PROCESS, 0, value)
    except PermissionError:
        print(f"{program}: --nice {value}: not allowed; a niceness below 0 needs root (or "
              f"CAP_SYS_NICE). Run it with sudo, or leave --nice out.", file=sys.stderr)
        return False
    return True


def set_rt_priority(value: int, program: str) -> bool:
    """Run this process in the SCHED_FIFO class at ``value``; False (and a message) if not
    allowed.

    A SCHED_FIFO process runs as soon as it is ready, ahead of every ordinary process and
    kernel thread, whatever their niceness; Linux still keeps 5 % of each second for the others
    (``/proc/sys/kernel/sched_rt_runtime_us``), so a bug cannot freeze the computer.
    """
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(value))
    except PermissionError:
        print(f"{program}: --rt-priority {value}: not allowed; the real-time class needs root "
              f"(or CAP_SYS_NICE, or an rtprio limit: ulimit -r). Run it with sudo, or leave "
              f"--rt-priority out.", file=sys.stderr)
        return False
    return True


def run_as_batch_work(pid: int = 0) -> bool:
    """Put process ``pid`` (0: this one) in Linux's batch class (SCHED_BATCH); False if the
    system has none or refuses, and then the process simply runs as before.

    A batch process that becomes ready (a datagram woke it) does not take the CPU from the
    process running there; it waits its turn. Lockstep clients are batch work: the match
    process, which they all wait for, then keeps its CPU while it sends them their ``see``.
    Processes the batch process starts later inherit the class.
    """
    if not hasattr(os, "SCHED_BATCH"):
        return False
    try:
        os.sched_setscheduler(pid, os.SCHED_BATCH, os.sched_param(0))
    except OSError:  # refused (a container's policy), or the process is gone
        return False
    return True


MCL_CURRENT, MCL_FUTURE = 1, 2  # <sys/mman.h> on Linux


def lock_memory(program: str) -> bool:
    """Keep all of this process's memory in RAM (mlockall(2)); False (and a message) if not
    allowed.

    Without it the kernel may page out the server's code and data that it has not touched for
    a while (on the course machines a memory-reclaim daemon does so every few minutes), and the
    next touch waits for the disk: a stall of tens of milliseconds that is neither the CPU nor
    the server's own work.
    """
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        failed = libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0
    except (OSError, AttributeError):
        print(f"{program}: --lock-memory: this system has no mlockall; leave --lock-memory "
              f"out.", file=sys.stderr)
        return False
    if failed:
        reason = os.strerror(ctypes.get_errno())
        print(f"{program}: --lock-memory: not allowed ({reason}); locking the memory needs root "
              f"(CAP_IPC_LOCK) or a memlock limit above the process's size (ulimit -l). Run it "
              f"with sudo, or leave --lock-memory out.", file=sys.stderr)
        return False
    return True


def claim_the_machine(program: str, nice: int = 0, rt_priority: int | None = None,
                      lock: bool = False) -> bool:
    """Apply ``--nice``, ``--lock-memory`` and ``--rt-priority`` to this process.

    Returns False (after the message of the first one that is not allowed) if any fails.
    """
    return ((not nice or set_niceness(nice, program))
            and (not lock or lock_memory(program))
            and (not rt_priority or set_rt_priority(rt_priority, program)))


def add_priority_options(parser: argparse.ArgumentParser, subject: str) -> None:
    """--nice, --rt-priority and --lock-memory, for ``subject`` (the process they change)."""
    parser.add_argument("--nice", type=niceness, default=0, metavar="N",
                        help=f"run {subject} at this niceness, -20 (first in line for the CPU) "
                             f"to 19; on a shared computer -20 keeps other programs from "
                             f"delaying the 60 Hz cycle (below 0 needs root; default 0)")
    parser.add_argument("--rt-priority", type=rt_priority, default=None, metavar="P",
                        help=f"run {subject} in the real-time class (SCHED_FIFO) at priority "
                             f"1-99, ahead of every ordinary program whatever its niceness "
                             f"(needs root)")
    parser.add_argument("--lock-memory", action="store_true",
                        help=f"keep the memory of {subject} in RAM (mlockall), so that nothing "
                             f"it needs is paged out and read back in the middle of a cycle "
                             f"(needs root)")
