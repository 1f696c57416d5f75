"""A seccomp filter of our own: the kernel refuses the system calls a student's code may not make.

The audit hook in :mod:`framework.grading.child` only sees what Python itself does; a call made
through ``ctypes``, ``cffi`` or any C library (``libc.fork()``, ``libc.connect(...)``) passes it.
This filter is seen by the kernel on every system call of the sandboxed process and its threads,
whatever library made it, and cannot be removed once installed.

What it refuses (the process is killed at once, ``SECCOMP_RET_KILL_PROCESS``):

* new processes: ``fork``, ``vfork``, ``clone`` without ``CLONE_THREAD`` (threads stay allowed),
  ``execve``, ``execveat`` (``clone3`` answers ``ENOSYS``, its flags are in memory a filter
  cannot read; glibc then falls back to ``clone``, which the filter checks);
* sockets: every socket call in a function exercise (its only channel is the pipe it inherited);
  in a team client, every socket but a UDP one (the client's connection to its match, through the
  relay; the sandbox's network namespace holds nothing else to talk to);
* ``ptrace`` and friends: ``process_vm_readv``/``writev``, ``kcmp``, ``pidfd_getfd``,
  ``perf_event_open``, ``bpf``, ``userfaultfd``, ``io_uring_*`` (which would make socket calls the
  filter never sees), namespaces and mounts, keyrings, modules and ``kexec``;
* any other architecture's system calls (``int 0x80``, the x32 ABI).

Why kill and not an error number: a killed process cannot hide it. The grader sees the process
end by ``SIGSYS`` (nothing else in the sandbox sends it) and labels the call ``rule violation``
whatever the student's code did with an error; an ``errno`` can be ignored or swallowed by the
library that made the call. The price is that the process ends: the grader starts a new one for
the next check, as after any fatal fault.

The filter is a classic BPF program written here (``struct sock_filter``), x86-64 only for now;
:func:`install` says so on another machine.
"""

from __future__ import annotations

import ctypes
import errno
import os
import platform
import signal
import struct

FUNCTION = "function"
"""Mode of a function exercise's child: no socket at all."""
TEAM = "team"
"""Mode of a team client: UDP sockets only (its connection to the match)."""
MODES = (FUNCTION, TEAM)
ENVIRONMENT = "KICKOFF_SECCOMP"
REQUIRED_ENVIRONMENT = "KICKOFF_SECCOMP_REQUIRED"
"""Set to ``1`` by a strict sandbox: a program inside that cannot install its filter must stop
before it runs any student code (:func:`install_for_sandbox`)."""
"""The environment variable (set by the trusted grader) that asks for a mode, or ``off``."""
SIGNAL = signal.SIGSYS
"""The signal of a process the filter killed."""

_AUDIT_ARCH_X86_64 = 0xC000003E
_X32_SYSCALL_BIT = 0x40000000
_CLONE_THREAD = 0x00010000
_AF_INET, _AF_INET6, _SOCK_DGRAM = 2, 10, 2
_SOCK_TYPE_MASK = 0xF  # the type without SOCK_NONBLOCK and SOCK_CLOEXEC

_RET_KILL_PROCESS = 0x80000000
_RET_ERRNO = 0x00050000
_RET_ALLOW = 0x7FFF0000

# struct seccomp_data: int nr; __u32 arch; __u64 instruction_pointer; __u64 args[6];
_NR, _ARCH, _ARG0, _ARG1 = 0, 4, 16, 24

# x86-64 system call numbers (arch/x86/entry/syscalls/syscall_64.tbl).
X86_64_CLONE, X86_64_CLONE3, X86_64_SOCKET = 56, 435, 41
X86_64_PROCESSES = {"fork": 57, "vfork": 58, "execve": 59, "execveat": 322}
X86_64_SOCKETS = {"connect": 42, "accept": 43, "bind": 49, "listen": 50, "socketpair": 53,
                  "accept4": 288}
X86_64_OTHERS = {
    "ptrace": 101, "process_vm_readv": 310, "process_vm_writev": 311, "kcmp": 312,
    "pidfd_getfd": 438, "perf_event_open": 298, "bpf": 321, "userfaultfd": 323,
    "io_uring_setup": 425, "io_uring_enter": 426, "io_uring_register": 427,
    "unshare": 272, "setns": 308, "mount": 165, "umount2": 166, "pivot_root": 155,
    "chroot": 161, "open_tree": 428, "move_mount": 429, "fsopen": 430, "fsconfig": 431,
    "fsmount": 432, "fspick": 433, "mount_setattr": 442, "keyctl": 250, "add_key": 248,
    "request_key": 249, "init_module": 175, "finit_module": 313, "delete_module": 176,
    "kexec_load": 246, "kexec_file_load": 320, "open_by_handle_at": 304,
    "name_to_handle_at": 303,
}

# Classic BPF opcodes.
_LD_W_ABS = 0x20
_JEQ_K = 0x15
_JGE_K = 0x35
_JSET_K = 0x45
_AND_K = 0x54
_RET_K = 0x06


class SeccompUnavailable(RuntimeError):
    """The filter cannot be installed here (another architecture, or the kernel refused)."""


def program(mode: str) -> bytes:
    """The filter for ``mode`` (:data:`FUNCTION` or :data:`TEAM`) as ``struct sock_filter[]``."""
    if mode not in MODES:
        raise ValueError(f"unknown seccomp mode {mode!r}; one of {MODES}")
    # Each entry: (code, k, jump-if-true target, jump-if-false target); targets are labels
    # (strings) or None (the next instruction). Resolved into relative offsets below.
    code: list[tuple[int, int, str | None, str | None]] = [
        (_LD_W_ABS, _ARCH, None, None),
        (_JEQ_K, _AUDIT_ARCH_X86_64, None, "kill"),
        (_LD_W_ABS, _NR, None, None),
        (_JGE_K, _X32_SYSCALL_BIT, "kill", None),
        (_JEQ_K, X86_64_CLONE, "clone", None),
        (_JEQ_K, X86_64_CLONE3, "enosys", None),
    ]
    refused = {**X86_64_PROCESSES, **X86_64_OTHERS, **X86_64_SOCKETS}
    if mode == TEAM:
        code.append((_JEQ_K, X86_64_SOCKET, "socket", None))
    else:
        refused["socket"] = X86_64_SOCKET
    for number in sorted(refused.values()):
        code.append((_JEQ_K, number, "kill", None))
    code.append((_RET_K, _RET_ALLOW, None, None))
    labels = {"clone": len(code)}
    code += [(_LD_W_ABS, _ARG0, None, None),  # the low 32 bits of the flags (little-endian)
             (_JSET_K, _CLONE_THREAD, "allow", "kill")]
    if mode == TEAM:
        labels["socket"] = len(code)
        code += [(_LD_W_ABS, _ARG0, None, None),
                 (_JEQ_K, _AF_INET, "socket_type", None),
                 (_JEQ_K, _AF_INET6, "socket_type", "kill")]
        labels["socket_type"] = len(code)
        code += [(_LD_W_ABS, _ARG1, None, None),
                 (_AND_K, _SOCK_TYPE_MASK, None, None),
                 (_JEQ_K, _SOCK_DGRAM, "allow", "kill")]
    labels["allow"] = len(code)
    code.append((_RET_K, _RET_ALLOW, None, None))
    labels["kill"] = len(code)
    code.append((_RET_K, _RET_KILL_PROCESS, None, None))
    labels["enosys"] = len(code)
    code.append((_RET_K, _RET_ERRNO | errno.ENOSYS, None, None))

    def offset(index: int, target: str | None) -> int:
        if target is None:
            return 0
        jump = labels[target] - index - 1
        if not 0 <= jump <= 255:
            raise AssertionError("seccomp program: a jump out of reach")  # pragma: no cover
        return jump

    return b"".join(struct.pack("=HBBI", op, offset(i, true), offset(i, false), k)
                    for i, (op, k, true, false) in enumerate(code))


class _SockFprog(ctypes.Structure):
    _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.c_void_p)]


_PR_SET_NO_NEW_PRIVS = 38
_PR_SET_SECCOMP = 22
_SECCOMP_MODE_FILTER = 2


def install(mode: str) -> None:
    """Install the filter on this process (and whatever it becomes); it cannot be removed.

    Call it before any untrusted code runs and while this is the process's only thread.

    Raises:
        SeccompUnavailable: not Linux on x86-64, or the kernel refused the filter.
    """
    machine = platform.machine()
    if os.name != "posix" or platform.system() != "Linux" or machine not in ("x86_64", "AMD64"):
        raise SeccompUnavailable(f"the sandbox's seccomp filter is written for Linux on x86-64, "
                                 f"and this is {platform.system()} on {machine}")
    code = program(mode)
    buffer = ctypes.create_string_buffer(code, len(code))
    fprog = _SockFprog(len(code) // 8, ctypes.cast(buffer, ctypes.c_void_p))
    libc = ctypes.CDLL(None, use_errno=True)
    prctl = libc.prctl
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_void_p, ctypes.c_ulong,
                      ctypes.c_ulong]
    if prctl(_PR_SET_NO_NEW_PRIVS, 1, None, 0, 0) != 0:
        raise SeccompUnavailable(f"prctl(PR_SET_NO_NEW_PRIVS): {os.strerror(ctypes.get_errno())}")
    if prctl(_PR_SET_SECCOMP, _SECCOMP_MODE_FILTER, ctypes.addressof(fprog), 0, 0) != 0:
        raise SeccompUnavailable(f"prctl(PR_SET_SECCOMP): {os.strerror(ctypes.get_errno())}")


def install_from_environment() -> str | None:
    """Install the mode the grader asked for in :data:`ENVIRONMENT` (unset or ``off``: none).

    Returns:
        The mode installed, or None.

    Raises:
        SeccompUnavailable: a mode was asked for and cannot be installed.
    """
    mode = os.environ.pop(ENVIRONMENT, "off")
    if mode == "off":
        return None
    install(mode)
    return mode


def install_for_sandbox() -> str | None:
    """What every program inside the sandbox does first: :func:`install_from_environment`.

    Returns:
        None when the filter is installed, or none is required; else the reason the filter is
        missing, after which the program must stop before it runs student code.
    """
    try:
        install_from_environment()
    except SeccompUnavailable as error:
        if os.environ.get(REQUIRED_ENVIRONMENT) == "1":
            return f"the sandbox's seccomp filter could not be installed: {error}"
    return None
