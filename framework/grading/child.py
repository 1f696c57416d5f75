"""What runs inside the sandbox: import the student's module and answer calls over a pipe.

Protocol (one JSON object per line; the grader writes to our standard input, we answer on the
standard output we had at start-up; the student's ``print`` goes to standard error instead):

* we send ``{"ready": true}`` before any student code runs (a failure before it is the grader's,
  an infrastructure error);
* ``{"import": "exercises.kicking"}`` -> ``{"ok": null}`` or a fault;
* ``{"call": "name", "args": [...]}`` -> ``{"ok": value}`` or ``{"fault": label, "reason": text}``.
  A function that is not the student's own (its ``__module__`` is not the student's module or
  its code object's ``co_filename`` is not the student's file: imported, re-exported from
  ``framework``, ``exercises`` or elsewhere) is not called: the answer is the fault ``not your
  code``. The grader checks the same from the source (:mod:`framework.grading.attempt`).

Values are JSON with two tags: ``{"__tuple__": [...]}`` for tuples and ``{"__dataclass__": name,
"fields": {...}}`` for dataclass instances (both ways). numpy numbers and arrays become Python
numbers and lists. Anything else returned is an ``illegal output``.

Labels: ``crash`` (an exception), ``memory`` (MemoryError), ``rule violation`` (``sys.exit``,
starting processes, opening sockets, filling the sandbox's disk: a task is a pure function),
``illegal output``. A Python audit hook spots the rule violations Python makes so they can be
named; it is not what stops them: the sandbox's namespaces and limits are
(:mod:`framework.grading.sandbox`), and before any student code runs, :func:`main` installs the
seccomp filter (:mod:`framework.grading.seccomp`) that kills this process on a system call a
task may not make, whatever library made it (the grader labels that death).

Everything this process sends is untrusted: student code runs in it. The grader checks it.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
import os
import sys
import time
import traceback

from framework.grading import seccomp

FORBIDDEN_EVENTS = {
    "os.fork": "started a process (os.fork)",
    "os.forkpty": "started a process (os.forkpty)",
    "os.system": "ran a shell command (os.system)",
    "os.exec": "replaced the process (os.exec*)",
    "os.posix_spawn": "started a process (os.posix_spawn)",
    "os.spawn": "started a process (os.spawn*)",
    "subprocess.Popen": "started a process (subprocess)",
    "socket.__new__": "opened a network socket (socket.socket)",
    "socket.connect": "opened a network connection (socket.connect)",
    "socket.bind": "opened a network socket (socket.bind)",
    "socket.sendto": "sent over the network (socket.sendto)",
    "os.kill": "sent a signal to a process (os.kill)",
}


class RuleViolation(BaseException):
    """Raised into student code when it does something a task must not do."""


class _Watch:
    active = False
    violation: str | None = None
    exception: str | None = None


def _audit(event: str, args: tuple) -> None:
    if _Watch.active and event in FORBIDDEN_EVENTS:
        _Watch.violation = _Watch.violation or FORBIDDEN_EVENTS[event]
        raise RuleViolation(FORBIDDEN_EVENTS[event])


def decode(value, module=None):
    """JSON value -> Python value (tuples and dataclass dicts as described above).

    A dataclass is built from the class of that name in the student's ``module`` (so the
    student's own ``Obstacle`` is what their ``plan_path`` receives).
    """
    if isinstance(value, list):
        return [decode(item, module) for item in value]
    if isinstance(value, dict):
        if "__tuple__" in value:
            return tuple(decode(item, module) for item in value["__tuple__"])
        if "__dataclass__" in value:
            name = value["__dataclass__"]
            cls = getattr(module, name, None)
            if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
                raise TypeError(f"your module has no dataclass {name}; keep the exercise's "
                                f"classes and their fields")
            return cls(**{key: decode(item, module) for key, item in value["fields"].items()})
        return {key: decode(item, module) for key, item in value.items()}
    return value


def encode(value, depth: int = 0):
    """Python value -> JSON value; raises TypeError for what a task may not return."""
    if depth > 20:
        raise TypeError("the value is nested more than 20 levels deep")
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value)
    if type(value).__module__ == "numpy":
        if hasattr(value, "tolist"):
            return encode(value.tolist(), depth + 1)
    if isinstance(value, tuple):
        return {"__tuple__": [encode(item, depth + 1) for item in value]}
    if isinstance(value, list):
        return [encode(item, depth + 1) for item in value]
    if isinstance(value, dict):
        return {str(key): encode(item, depth + 1) for key, item in value.items()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"__dataclass__": type(value).__name__,
                "fields": {field.name: encode(getattr(value, field.name), depth + 1)
                           for field in dataclasses.fields(value)}}
    raise TypeError(f"a {type(value).__name__} object")


def _student_trace(error: BaseException) -> str:
    frames = [frame for frame in traceback.extract_tb(error.__traceback__)
              if not frame.filename.endswith(("framework/grading/child.py",))]
    lines = traceback.format_list(frames[-6:])
    return "".join(lines) + f"{type(error).__name__}: {error}"


FULL_BYTES = 64 * 1024
"""A watched tmpfs with less free space than this is full (a write then failed with ENOSPC)."""


def full_disk() -> str | None:
    """The first of the sandbox's tmpfs folders (``KICKOFF_DISK``) that is full, with its size."""
    for folder in filter(None, os.environ.get("KICKOFF_DISK", "").split(":")):
        try:
            stat = os.statvfs(folder)
        except OSError:
            continue
        if stat.f_bavail * stat.f_frsize < FULL_BYTES:
            return f"{folder} ({stat.f_blocks * stat.f_frsize / 2**20:.0f} MiB)"
    return None


def _run(function, args):
    """Run student code; return ("ok", value) or (label, reason)."""
    label, value = _run_unwatched(function, args)
    full = full_disk()
    if full is not None:
        return "rule violation", (f"your code filled the sandbox's folder {full} with files; a "
                                  f"task must not write files (keep what you compute in "
                                  f"variables), and the space a submission may write is small")
    return label, value


def _run_unwatched(function, args):
    _Watch.violation = None
    _Watch.exception = None
    _Watch.active = True
    try:
        result = function(*args)
    except RuleViolation as error:
        return "rule violation", f"your code {error}; a task must be a pure function"
    except SystemExit as error:
        return "rule violation", (f"your code called sys.exit({error.code!r}); return a value "
                                  f"instead of ending the program")
    except MemoryError:
        return "memory", "your code ran out of memory (MemoryError); the limit is the sandbox's"
    except RecursionError as error:
        return "crash", "your code recursed too deeply (RecursionError):\n" + _student_trace(error)
    except KeyboardInterrupt:
        return "crash", "your code raised KeyboardInterrupt"
    except BaseException as error:  # noqa: BLE001 - anything the student raises is a crash
        _Watch.exception = type(error).__name__
        return "crash", "your code raised an exception:\n" + _student_trace(error)
    finally:
        _Watch.active = False
    if _Watch.violation:
        return "rule violation", f"your code {_Watch.violation}; a task must be a pure function"
    return "ok", result


def _is_own(function, module) -> bool:
    """True if ``function`` was defined in ``module``'s own file (decorators unwrapped)."""
    try:
        target = inspect.unwrap(function)
    except ValueError:
        return False
    code = getattr(target, "__code__", None)
    filename = getattr(module, "__file__", None)
    if code is None or not filename:
        return False
    return (getattr(target, "__module__", None) == module.__name__
            and os.path.realpath(code.co_filename) == os.path.realpath(filename))


def serve(reader, writer) -> None:
    """Answer requests from ``reader`` on ``writer`` until the reader closes."""
    module = None

    def send(message: dict) -> None:
        try:
            text = json.dumps(message, allow_nan=True)
        except (TypeError, ValueError) as error:
            text = json.dumps({"fault": "illegal output", "reason": f"cannot send: {error}"})
        writer.write(text + "\n")
        writer.flush()

    send({"ready": True})
    for line in reader:
        request = json.loads(line)
        if "import" in request:
            label, value = _run(importlib.import_module, (request["import"],))
            if label == "ok":
                module = value
                send({"ok": None})
            else:
                send({"fault": label, "reason": value})
            continue
        name = request["call"]
        function = getattr(module, name, None) if module is not None else None
        if not callable(function):
            send({"fault": "crash", "reason": f"your module has no function {name}(); keep the "
                                              f"name and signature of the exercise"})
            continue
        if not _is_own(function, module):
            send({"fault": "not your code",
                  "reason": f"not your code: {name}() is not defined in your own file (it comes "
                            f"from another module), so this check earns nothing. Write "
                            f"{name}() yourself with `def {name}(...)` where it says # YOUR "
                            f"CODE HERE."})
            continue
        arguments = request.get("args", [])
        cpu = time.process_time()
        label, value = _run(lambda f=function, a=arguments, m=module: f(*decode(a, m)), ())
        cpu = time.process_time() - cpu
        if label != "ok":
            send({"fault": label, "reason": value, "exception": _Watch.exception, "cpu_s": cpu})
            continue
        try:
            send({"ok": encode(value), "cpu_s": cpu})
        except TypeError as error:
            send({"fault": "illegal output", "reason": f"{name}() returned {error}, which a "
                                                       f"task may not return"})


def main() -> int:
    """Entry point: ``python -m framework.grading.child``."""
    protocol_out = os.fdopen(os.dup(1), "w", buffering=1)
    protocol_in = os.fdopen(os.dup(0), "r", buffering=1)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)  # the student's input() reads nothing
    os.dup2(2, 1)  # the student's print() goes to standard error, not into the protocol
    sys.stdout = sys.stderr
    sys.setrecursionlimit(5000)
    problem = seccomp.install_for_sandbox()
    if problem is not None:
        print(problem, file=sys.stderr)
        return 3
    sys.addaudithook(_audit)
    serve(protocol_in, protocol_out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
