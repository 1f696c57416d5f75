"""The grader's side of a sandboxed student process: start it, call functions, read answers.

The trusted parent keeps every test input and expected value; the sandboxed child only ever
sees one call at a time (:mod:`framework.grading.child`). Hidden tests therefore never enter
the sandbox, and nothing the student's code prints can reveal them.

A call that runs over its time budget, or a process that dies, is a :class:`StudentFault`; the
process is restarted for the next call (up to ``max_restarts`` times), so one bad check costs
only that check.
"""

from __future__ import annotations

import dataclasses
import json
import os
import selectors
import shutil
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from framework.grading import attempt, sandbox, seccomp
from framework.grading.sandbox import InfrastructureError, Limits
from framework.paths import REPOSITORY

MAX_LINE_BYTES = 1 << 20
MAX_FILE_BYTES = 1 << 20
READY_TIMEOUT_S = 20.0

FAULT_LABELS = ("timeout", "crash", "illegal output", "memory", "rule violation",
                attempt.NOT_YOUR_CODE)


SECCOMP_REASON = ("your code made a system call the sandbox refuses, and the kernel stopped it: "
                  "starting a process (fork, exec), opening a network socket, or tracing a "
                  "process -- "
                  "also when it happens inside a library or through ctypes. A task must be a "
                  "pure function: compute the answer and return it")


class StudentFault(Exception):
    """The student's code failed a call: ``label`` is one of :data:`FAULT_LABELS`."""

    def __init__(self, label: str, reason: str, exception: str | None = None) -> None:
        super().__init__(f"{label}: {reason}")
        self.label = label
        self.reason = reason
        self.exception = exception


def encode_args(value):
    """Python -> JSON for call arguments (tuples and dataclasses tagged, see child.decode).

    A dataclass instance is sent as its class name and fields; the child builds it again from
    the class of the same name in the student's module (e.g. ``planning.Obstacle``).
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"__dataclass__": type(value).__name__,
                "fields": {f.name: encode_args(getattr(value, f.name))
                           for f in dataclasses.fields(value)}}
    if isinstance(value, tuple):
        return {"__tuple__": [encode_args(item) for item in value]}
    if isinstance(value, list):
        return [encode_args(item) for item in value]
    return value


def decode_value(value):
    """JSON -> Python for answers: tuples back, dataclasses as ``DataclassValue``."""
    if isinstance(value, list):
        return [decode_value(item) for item in value]
    if isinstance(value, dict):
        if set(value) == {"__tuple__"} and isinstance(value["__tuple__"], list):
            return tuple(decode_value(item) for item in value["__tuple__"])
        if set(value) == {"__dataclass__", "fields"} and isinstance(value["fields"], dict):
            return DataclassValue(str(value["__dataclass__"]),
                                  {str(k): decode_value(v) for k, v in value["fields"].items()})
        return {str(k): decode_value(v) for k, v in value.items()}
    return value


@dataclass(frozen=True)
class DataclassValue:
    """A dataclass instance returned by student code: its class name and its fields."""

    type_name: str
    fields: dict

    def __getattr__(self, name):
        try:
            return self.__dict__["fields"][name]
        except KeyError:
            raise AttributeError(name) from None


def prepare_work(submission: Path, work: Path, files: tuple[str, ...]) -> list[str]:
    """Fill ``work`` with the exercise package and the student's files; return notes for them.

    Only regular ``.py`` files at the top of the submission are taken (at most 1 MiB each);
    symbolic links and anything else are left out, with a note, so a submission cannot smuggle
    a link to a file outside its folder into the sandbox.
    """
    notes = []
    if work.exists():
        shutil.rmtree(work)
    package = work / "exercises"
    package.mkdir(parents=True)
    source = REPOSITORY / "exercises"
    for path in sorted(source.iterdir()):
        if path.is_file() and path.suffix in (".py", ".toml"):
            shutil.copyfile(path, package / path.name)
    found = set()
    for path in sorted(submission.iterdir()):
        if path.is_symlink():
            notes.append(f"{path.name}: a symbolic link; left out (submit the file itself)")
        elif not path.is_file():
            continue
        elif path.suffix != ".py":
            continue
        elif path.stat().st_size > MAX_FILE_BYTES:
            notes.append(f"{path.name}: larger than 1 MiB; left out")
        else:
            shutil.copyfile(path, package / path.name, follow_symlinks=False)
            found.add(path.name)
    for name in files:
        if name not in found:
            notes.append(f"{name} is missing from your submission; the unchanged stub was used")
    os.chmod(work, 0o777)
    for path in work.rglob("*"):
        os.chmod(path, 0o777 if path.is_dir() else 0o666)
    return notes


class WallBudget:
    """The wall-clock time a submission may take for one exercise, all its checks together.

    The CPU budgets count computing; this counts waiting too (``time.sleep``, a blocking read),
    so that a submission that sleeps in every call holds a grading slot for at most ``budget_s``.
    """

    def __init__(self, budget_s: float) -> None:
        self.budget_s = budget_s
        self.deadline = time.monotonic() + budget_s

    def remaining_s(self) -> float:
        return self.deadline - time.monotonic()

    def fault(self) -> StudentFault:
        return StudentFault("timeout", f"your code used up the {self.budget_s:g} s of wall-clock "
                                       f"time this exercise allows for all its checks together, "
                                       f"so this check was not run (or was cut short). The CPU "
                                       f"time your code computes is counted elsewhere; this "
                                       f"counts waiting too: do not call time.sleep() or wait "
                                       f"for input in a task")


class StudentSession:
    """One submission's sandboxed process, restarted after a fatal fault.

    Args:
        submission: the student's folder (read on the host, copied into the sandbox).
        module: the module to import inside, e.g. ``"exercises.kicking"``.
        files: the files the exercise expects (for notes when one is missing).
        scratch: a host folder for the sandbox's working copy and its standard error.
        kind: ``"bwrap"`` or ``"plain"`` (see :mod:`framework.grading.sandbox`).
        slot: the parallel job's number.
        limits: resource limits of the process.
        call_timeout_s: wall-clock budget of one call, s.
        max_restarts: how often a dead process is started again.
        strict: the sandbox must have its cgroup and its seccomp filter (grading); otherwise
            they are used where the machine allows them (``kickoff check``).
        wall: the wall-clock budget of the whole submission for this exercise (shared with
            other sessions of the same submission), or None.
    """

    def __init__(self, submission: Path, module: str, files: tuple[str, ...], scratch: Path,
                 kind: str = "bwrap", slot: int = 0, limits: Limits = Limits(),
                 call_timeout_s: float = 2.0, max_restarts: int = 3, strict: bool = False,
                 wall: WallBudget | None = None) -> None:
        self.submission = submission
        self.module = module
        self.files = files
        self.scratch = scratch
        self.kind = kind
        self.slot = slot
        self.limits = limits
        self.call_timeout_s = call_timeout_s
        self.max_restarts = max_restarts
        self.strict = strict
        self.wall = wall
        self.peak_memory_bytes = 0  # the highest memory use of its sandboxes (their cgroups)
        self.starts = 0
        self.notes: list[str] = []
        self.stderr_log: list[str] = []
        self.import_fault: StudentFault | None = None
        self.own_functions: set[str] | None = None  # top-level defs of the student's file
        self.timed_out: set[str] = set()
        self.last_fatal_label = "crash"  # the label of the last fault that ended the process
        self.last_cpu_s = 0.0  # CPU time of the last call, as the child measured it (untrusted)
        self._process: sandbox.SandboxedProcess | None = None
        self._buffer = b""

    # -- process ---------------------------------------------------------------------------
    def _start(self) -> None:
        if self.starts > self.max_restarts:
            raise StudentFault(self.last_fatal_label, f"your code stopped the test process "
                                        f"{self.max_restarts + 1} times; the remaining checks "
                                        f"were not run")
        self.starts += 1
        work = self.scratch / f"work{self.starts}"
        notes = prepare_work(self.submission, work, self.files)
        if self.starts == 1:
            self.notes.extend(notes)
        student_file = work / Path(*self.module.split(".")).with_suffix(".py")
        try:
            self.own_functions = attempt.own_functions(student_file.read_text(
                encoding="utf-8", errors="replace"))
        except OSError:
            self.own_functions = None
        self._process = sandbox.start([sys.executable, "-m", "framework.grading.child"], work,
                                      self.kind, self.slot, self.limits,
                                      sandbox.student_environment(work, self.kind,
                                                                  strict=self.strict),
                                      strict=self.strict)
        self._buffer = b""
        message = self._read(READY_TIMEOUT_S, starting=True)
        if message != {"ready": True}:
            self._stop()
            raise InfrastructureError(f"the sandbox did not start: {message!r}")
        import_timeout_s = self.call_timeout_s * 5
        cut = self.wall is not None and self.wall.remaining_s() < import_timeout_s
        if self.wall is not None and cut:
            import_timeout_s = max(0.001, self.wall.remaining_s())
        try:
            reply = self._request({"import": self.module}, import_timeout_s, "import")
        except StudentFault as fault:
            if fault.label != "timeout":
                raise
            limit = (f"the {import_timeout_s:.1f} s left of the {self.wall.budget_s:g} s of "
                     f"wall-clock time this exercise allows for all its checks"
                     if self.wall is not None and cut else f"{import_timeout_s:g} s")
            self.import_fault = StudentFault(
                "timeout", f"importing your module took longer than {limit}, so no check "
                           f"could run: the code at the top level of "
                           f"{self.module.split('.')[-1]}.py (outside every function) runs when "
                           f"the file is imported. Move long work into a function, and do not "
                           f"call time.sleep() or input() there")
            raise self.import_fault from None
        if "fault" in reply:
            self.import_fault = StudentFault(reply["fault"], "importing your module failed: "
                                             + str(reply.get("reason", "")))

    def _stop(self) -> None:
        if self._process is not None:
            self._process.kill()
            group = self._process.group
            if group is not None and group.peak_memory_bytes:
                self.peak_memory_bytes = max(self.peak_memory_bytes, group.peak_memory_bytes)
            text = self._process.stderr_text()
            if text.strip():
                self.stderr_log.append(text)
            self._process = None

    def close(self) -> None:
        """Stop the process (and keep what it printed in ``stderr_log``)."""
        self._stop()

    def _death_reason(self) -> StudentFault:
        process = self._process.process if self._process else None
        code = process.poll() if process else None
        if process is not None and code is None:
            try:
                code = process.wait(timeout=2)
            except Exception:  # noqa: BLE001 - still running: it is killed below
                code = None
        stderr = self._process.stderr_text(1500) if self._process else ""
        stopped = self._process
        self._stop()
        if stopped is not None and stopped.group is not None and stopped.group.oom_kills:
            megabytes = self.limits.memory_bytes / 2**20
            return StudentFault("memory", f"your code used more than the {megabytes:.0f} MiB of "
                                          f"memory the sandbox allows (shared memory and files "
                                          f"in /tmp count too), and the kernel stopped it")
        if code is not None and code > 128 and self.kind != "plain":
            code = -(code - 128)  # bubblewrap passes on a signal's death as 128 + signal
        if code is not None and code < 0:
            sig = -code
            if sig == seccomp.SIGNAL:
                return StudentFault("rule violation", SECCOMP_REASON)
            if sig == signal.SIGXCPU:
                return StudentFault("timeout", f"your code used up the CPU-time limit "
                                               f"({self.limits.cpu_s} s)")
            if sig == signal.SIGXFSZ:
                return StudentFault("rule violation", "your code wrote a file larger than the "
                                                      "file-size limit")
            if sig == signal.SIGKILL and stopped is not None and stopped.group is not None:
                # not the memory limit (its cgroup counted no OOM kill): the CPU-time limit
                return StudentFault("timeout", f"your code used up the CPU-time limit "
                                               f"({self.limits.cpu_s} s) and was stopped")
            if sig == signal.SIGKILL:
                return StudentFault("memory", "the test process was killed (SIGKILL), most "
                                              "likely for using too much memory or CPU")
            try:
                name = signal.Signals(sig).name
            except ValueError:
                name = str(sig)
            return StudentFault("crash", f"the test process died from signal {name}")
        detail = f"; its last output:\n{stderr}" if stderr.strip() else ""
        return StudentFault("crash", f"the test process ended (exit status {code}) in the middle "
                                     f"of a call{detail}")

    def _read(self, timeout_s: float, starting: bool = False) -> dict:
        assert self._process is not None  # _start made it
        process = self._process.process
        assert process.stdout is not None  # a pipe
        deadline = time.monotonic() + timeout_s
        with selectors.DefaultSelector() as selector:
            selector.register(process.stdout, selectors.EVENT_READ)
            while b"\n" not in self._buffer:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    if starting:
                        self._stop()
                        raise InfrastructureError("the sandbox did not answer within "
                                                  f"{READY_TIMEOUT_S:.0f} s of starting")
                    raise StudentFault("timeout", f"your code did not answer within "
                                                  f"{timeout_s:g} s")
                if not selector.select(remaining):
                    continue
                chunk = os.read(process.stdout.fileno(), 65536)
                if not chunk:
                    if starting:
                        stderr = self._process.stderr_text(1500)
                        self._stop()
                        raise InfrastructureError(f"the sandbox exited before it was ready: "
                                                  f"{stderr.strip() or 'no message'}")
                    raise self._death_reason()
                self._buffer += chunk
                if len(self._buffer) > MAX_LINE_BYTES:
                    self._stop()
                    raise StudentFault("illegal output", "your code's answer was larger than 1 MiB")
        line, self._buffer = self._buffer.split(b"\n", 1)
        try:
            message = json.loads(line)
        except ValueError:
            self._stop()
            raise StudentFault("illegal output", "the answer was not readable JSON (did your "
                                                 "code write to file descriptor 1 directly?)"
                               ) from None
        if not isinstance(message, dict):
            self._stop()
            raise StudentFault("illegal output", "the answer had the wrong shape")
        return message

    def _request(self, message: dict, timeout_s: float, name: str | None) -> dict:
        try:
            assert self._process is not None  # _start made it
            stdin = self._process.process.stdin
            assert stdin is not None  # a pipe
            stdin.write((json.dumps(message) + "\n").encode())
            stdin.flush()
        except (BrokenPipeError, OSError):
            fault = self._death_reason()
            self.last_fatal_label = fault.label
            raise fault from None
        try:
            return self._read(timeout_s)
        except StudentFault as fault:
            if fault.label == "timeout" and name is not None:
                self.timed_out.add(name)
            self.last_fatal_label = fault.label
            self._stop()
            raise

    # -- calls -----------------------------------------------------------------------------
    def call(self, name: str, *args, timeout_s: float | None = None,
             remember_timeout: bool = True):
        """Call the student's function ``name(*args)`` in the sandbox; return its value.

        Args:
            name: the function's name in the student's module.
            args: its arguments (numbers, strings, tuples, lists, dicts, dataclasses).
            timeout_s: the wall-clock budget of this call, s (default ``call_timeout_s``).
            remember_timeout: if True, a function that ran over its budget is not called again
                (later calls fail at once). Scenarios pass False: the next scenario starts the
                process again and asks once more.

        Raises:
            StudentFault: the call crashed, ran over its budget, returned something illegal, or
                broke a rule; or the module did not import.
            InfrastructureError: the sandbox itself failed.
        """
        if remember_timeout and name in self.timed_out:
            raise StudentFault("timeout", f"not run: {name}() already ran over its time budget "
                                          f"in an earlier check")
        if self.wall is not None and self.wall.remaining_s() <= 0:
            raise self.wall.fault()
        if self.import_fault is not None and self.import_fault.label == "timeout":
            raise self.import_fault
        if self._process is None:
            self._start()
        if self.import_fault is not None:
            raise self.import_fault
        if self.own_functions is not None and name not in self.own_functions:
            raise StudentFault(attempt.NOT_YOUR_CODE, attempt.not_your_code_reason(
                name, self.module.split(".")[-1] + ".py"))
        budget_s = timeout_s or self.call_timeout_s
        cut = self.wall is not None and self.wall.remaining_s() < budget_s
        if self.wall is not None and cut:
            budget_s = max(0.001, self.wall.remaining_s())
        try:
            reply = self._request({"call": name, "args": encode_args(list(args))}, budget_s,
                                  name if remember_timeout and not cut else None)
        except StudentFault as fault:
            if cut and fault.label == "timeout" and self.wall is not None:
                raise self.wall.fault() from None
            raise
        cpu = reply.get("cpu_s")
        self.last_cpu_s = float(cpu) if isinstance(cpu, (int, float)) and not isinstance(
            cpu, bool) and cpu >= 0 else 0.0
        if "fault" in reply:
            label = str(reply["fault"])
            if label not in FAULT_LABELS:
                label = "illegal output"
            raise StudentFault(label, str(reply.get("reason", ""))[:4000],
                               reply.get("exception") if isinstance(reply.get("exception"), str)
                               else None)
        if "ok" not in reply:
            raise StudentFault("illegal output", "the answer had the wrong shape")
        return decode_value(reply["ok"])

    def stderr(self) -> str:
        """What the student's code printed (standard output and error), last part."""
        if self._process is not None:
            text = self._process.stderr_text()
            return "\n".join(self.stderr_log + ([text] if text.strip() else []))
        return "\n".join(self.stderr_log)
