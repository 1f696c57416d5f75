"""Matches with a student's team in the sandbox: the team exercise is graded by playing.

Threat model and design. The simulator, the server core and the referee run in the trusted
grader (:func:`framework.match.runner.play_match`, lockstep); so do the baseline's clients
(our code). Each of the student's robots is one ``kickoff client`` process inside its own
bubblewrap sandbox (:mod:`framework.grading.sandbox`: private file-system view, its own
*empty* network namespace, an unprivileged uid, resource limits). Its network namespace has a
loopback of its own and nothing else, so the student's code can reach neither the internet nor
any port of the host, not even the match server's.

The one way out is a socketpair inherited by the sandbox: inside, a small relay (``relay``,
run in the sandbox, so the student's code could replace it -- it only carries that robot's own
traffic) binds 127.0.0.1 in the sandbox's namespace and forwards every datagram of the client
over the socketpair; outside, a trusted launcher (``launch``, one per robot, a child of the
match runner) forwards them to the server's UDP port and the answers back. The launcher drops
any ``init`` that does not name this robot's colour and number, so a student cannot speak for
the other team. The result is read from the trusted simulator and referee, never from a file
the student's code could write.

What remains: the student's process can send the server any protocol message of its own robot
(as every client can); it can use its CPU-time limit and memory; a client that is slow answers
late -- the lockstep server waits ``budget_s`` of wall time per frame and then goes on, and the
robot stands still for that frame (after three late frames in a row the server stops waiting for
that client until it answers in time again); a role that computes for more than its CPU budget
per frame (``kickoff client --tick-budget``) is interrupted inside the client and its robot
stands still for that frame (a crashed or hung client: the robot stands still, the match goes
on).
"""

from __future__ import annotations

import argparse
import os
import selectors
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, cast

from framework.grading import sandbox, seccomp
from framework.world.state import Team

if TYPE_CHECKING:
    from framework.match.runner import ClientCommand

STUDENT = "student"
"""The team name that stands for the student's sandboxed team in a MatchConfig."""
INSIDE_PORT = 40000
"""The port the relay binds on the sandbox's own loopback (``plain``: any free port, as the
relays of a team then share the host's loopback)."""
RELAY_ADDRESS = "127.0.0.1:RELAY"
"""Stands for the relay's address in the client's command line; the relay puts in its port."""
MAX_DATAGRAM = 65535
CLIENT_TIMEOUT_S = 90.0
"""How long a client waits for the server's first word: sandboxes start slowly on a busy
grading machine, and the server is silent until every robot of both teams has connected."""
EXIT_RULE_VIOLATION = 70
"""A launcher's exit status: the seccomp filter killed the client (a process, a socket...)."""
EXIT_WALL = 71
"""A launcher's exit status: the robot used up its wall-clock budget and was stopped."""
EXIT_MEMORY = 72
"""A launcher's exit status: the kernel stopped the robot's sandbox for its memory limit."""
EXIT_LABELS = {EXIT_RULE_VIOLATION: "rule violation", EXIT_WALL: "timeout",
               EXIT_MEMORY: "memory"}


@dataclass(frozen=True)
class SandboxedTeam:
    """Where the student's team lives and how to sandbox its clients.

    Attributes:
        work: the host folder that becomes ``/submission`` (holds ``exercises/``, the team).
        kind: ``"bwrap"`` or ``"plain"`` (plain: limits only, for ``kickoff check``).
        slot: the parallel job's number (its uid, see sandbox.py).
        limits: resource limits of each robot's sandbox.
        strict: each robot's sandbox must have its cgroup and seccomp filter (grading).
        wall_budget_s: the wall-clock time a robot's sandbox may run (a match and its start),
            or None; past it the robot is stopped (``EXIT_WALL``).
    """

    work: Path
    kind: str = "bwrap"
    slot: int = 0
    limits: sandbox.Limits = sandbox.Limits(cpu_s=120)
    strict: bool = False
    wall_budget_s: float | None = None


def client_command(team: SandboxedTeam) -> ClientCommand:
    """A MatchConfig ``client_command``: the student's robots sandboxed, others as usual."""
    # Imported here, in the match process: the launch and relay processes this module also
    # runs as (two per sandboxed robot) do not need the simulator and the server it brings.
    from framework.match.runner import kickoff_client_command

    def command(name: str, color: Team, number: int, port: int, seed: int) -> list[str]:
        if name != STUDENT:
            return kickoff_client_command(name, color, number, port, seed) + [
                "--timeout", str(CLIENT_TIMEOUT_S)]
        return [sys.executable, "-m", "framework.grading.team_match", "launch",
                "--work", str(team.work), "--kind", team.kind, "--slot", str(team.slot),
                "--cpu", str(team.limits.cpu_s), "--memory", str(team.limits.memory_bytes),
                "--port", str(port), "--color", color.value, "--number", str(number),
                "--seed", str(seed)] + (["--strict"] if team.strict else []) + (
                    ["--wall", f"{team.wall_budget_s:.3f}"] if team.wall_budget_s else [])
    return command


def team_imports(team: SandboxedTeam, timeout_s: float = 60.0) -> str | None:
    """Load the student's team in a sandbox, as a client would at start-up.

    Returns:
        None if ``resolve_team`` accepts it, else what went wrong (the student's own output).

    Raises:
        InfrastructureError: the sandbox itself could not be started.
    """
    folder = sandbox.submission_folder(team.work, team.kind)
    code = ("import sys\nfrom framework.grading import seccomp\n"
            "problem = seccomp.install_for_sandbox()\n"
            "if problem:\n    print(problem, file=sys.stderr)\n    sys.exit(4)\n"
            "from framework.client.team import resolve_team, TeamError\n"
            "try:\n    resolve_team(sys.argv[1])\nexcept TeamError as error:\n"
            "    print(error, file=sys.stderr)\n    sys.exit(3)\n")
    argv = [sys.executable, "-c", code, f"{folder}/exercises"]
    env = sandbox.student_environment(team.work, team.kind, seccomp.TEAM, team.strict)
    if team.wall_budget_s is not None:
        timeout_s = min(timeout_s, max(1.0, team.wall_budget_s))
    group = sandbox.make_cgroup(team.limits, team.kind, team.strict)
    try:
        full = sandbox.command(argv, team.work, team.kind, team.slot, team.limits, group)
        result = subprocess.run(full, cwd=str(team.work), env=env, capture_output=True,
                                timeout=timeout_s, start_new_session=True,
                                preexec_fn=lambda: sandbox.apply_limits(team.limits, group))
    except subprocess.TimeoutExpired:
        return (f"loading your team took longer than {timeout_s:g} s: the code at the top "
                f"level of your files (outside every function) runs when they are imported")
    except OSError as error:
        raise sandbox.InfrastructureError(f"could not start the sandbox: {error}") from None
    finally:
        if group is not None:
            group.remove()
    if group is not None and group.oom_kills:
        return (f"loading your team used more than the "
                f"{team.limits.memory_bytes / 2**20:.0f} MiB of memory the sandbox allows")
    if result.returncode in (-seccomp.SIGNAL, 128 + seccomp.SIGNAL):
        from framework.grading.runner import SECCOMP_REASON
        return f"while your team was loaded, {SECCOMP_REASON}"
    if result.returncode == 0:
        return None
    text = (result.stderr or result.stdout).decode("utf-8", "replace").strip()
    if result.returncode != 3 and "Traceback" not in text:
        raise sandbox.InfrastructureError(f"the sandbox failed (exit {result.returncode}): "
                                          f"{text[-500:]}")
    return text[-1500:] or f"exit status {result.returncode}"


def init_allowed(datagram: bytes, color: str, number: int) -> bool:
    """True unless ``datagram`` could be an ``init`` for another robot than (color, number).

    Decoded with the protocol's own decoder (the server's); an ``init`` it cannot decode is
    dropped too, and so is anything that merely mentions ``init`` and does not decode.
    """
    from framework.protocol.messages import Init, decode_client

    try:
        message = decode_client(datagram)
    except Exception:  # noqa: BLE001 - undecodable: the server would drop it too...
        return b"init" not in datagram  # ...but never let a doubtful init through
    if not isinstance(message, Init):
        return True
    return message.team.value == color and message.number == number


def _launch(args: argparse.Namespace) -> int:
    """Trusted, on the host: start one robot's sandbox and carry its datagrams."""
    outside, inside = socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM)
    server = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    server.bind(("127.0.0.1", 0))
    server.connect(("127.0.0.1", args.port))
    limits = sandbox.Limits(cpu_s=args.cpu, memory_bytes=args.memory)
    work = Path(args.work)
    python = sys.executable
    team = f"{sandbox.submission_folder(work, args.kind)}/exercises"
    argv = [python, "-m", "framework.grading.team_match", "relay", "--fd", str(inside.fileno()),
            "--port", str(0 if args.kind == "plain" else INSIDE_PORT),
            "--", python, "-m", "framework.grading.team_client", "--team", team,
            "--color", args.color, "--number", str(args.number), "--server", RELAY_ADDRESS,
            "--seed", str(args.seed), "--timeout", str(CLIENT_TIMEOUT_S),
            "--log-level", "WARNING"]
    env = sandbox.student_environment(work, args.kind, seccomp.TEAM, args.strict,
                                      PYTHONUNBUFFERED="1")
    started = time.monotonic()
    try:
        group = sandbox.make_cgroup(limits, args.kind, args.strict)
        full = sandbox.command(argv, work, args.kind, args.slot, limits, group)
    except sandbox.InfrastructureError as error:
        print(f"kickoff: the robot's sandbox could not be made: {error}", file=sys.stderr)
        return 2
    process = subprocess.Popen(full, cwd=str(work), env=env, start_new_session=True,
                               pass_fds=(inside.fileno(),), stdin=subprocess.DEVNULL,
                               preexec_fn=lambda: sandbox.apply_limits(limits, group))
    inside.close()

    def end() -> None:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        if group is not None:
            group.remove()

    def stop(*_):
        end()
        raise SystemExit(0)

    signal.signal(signal.SIGTERM, stop)
    with selectors.DefaultSelector() as selector:
        selector.register(outside, selectors.EVENT_READ)
        selector.register(server, selectors.EVENT_READ)
        while process.poll() is None:
            if args.wall is not None and time.monotonic() - started > args.wall:
                end()
                print(f"your robot's client ran for more than the {args.wall:.0f} s of "
                      f"wall-clock time a match allows it (it waited or slept in its ticks), "
                      f"so it was stopped and the robot stood still for the rest of the match",
                      flush=True)
                return EXIT_WALL
            for key, _ in selector.select(0.5):
                try:
                    data = cast(socket.socket, key.fileobj).recv(MAX_DATAGRAM)
                except OSError:
                    continue
                if key.fileobj is outside:
                    if init_allowed(data, args.color, args.number):
                        try:
                            server.send(data)
                        except OSError:
                            pass
                else:
                    try:
                        outside.send(data)
                    except OSError:
                        pass
    code = process.returncode
    end()
    if group is not None and group.oom_kills:
        print(f"your robot's code used more than the {limits.memory_bytes / 2**20:.0f} MiB of "
              f"memory the sandbox allows (shared memory and files in /tmp count too), and the "
              f"kernel stopped it", flush=True)
        return EXIT_MEMORY
    if code in (128 + seccomp.SIGNAL, -seccomp.SIGNAL):
        from framework.grading.runner import SECCOMP_REASON
        print(SECCOMP_REASON.replace("A task must", "A role must"), flush=True)
        return EXIT_RULE_VIOLATION
    return code or 0


def _relay(args: argparse.Namespace) -> int:
    """Inside the sandbox: start the client and carry its datagrams over the socketpair."""
    pipe = socket.socket(fileno=args.fd)
    local = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    local.bind(("127.0.0.1", args.port))
    address = f"127.0.0.1:{local.getsockname()[1]}"
    client = subprocess.Popen([address if part == RELAY_ADDRESS else part
                               for part in args.client])
    peer = None   # the client's socket: the first to speak; any other is not carried
    with selectors.DefaultSelector() as selector:
        selector.register(pipe, selectors.EVENT_READ)
        selector.register(local, selectors.EVENT_READ)
        while client.poll() is None:
            for key, _ in selector.select(0.5):
                if key.fileobj is local:
                    data, sender = local.recvfrom(MAX_DATAGRAM)
                    if peer is None:
                        peer = sender
                    if sender == peer:
                        pipe.send(data)
                elif peer is not None:
                    local.sendto(pipe.recv(MAX_DATAGRAM), peer)
                else:
                    pipe.recv(MAX_DATAGRAM)
    from framework.grading.child import full_disk

    full = full_disk()
    if full is not None:
        print(f"your robot's code filled the sandbox's folder {full} with files; a role must "
              f"not write files (fault: rule violation, seen 1 time(s))", flush=True)
    code = client.returncode
    return 128 - code if code < 0 else code   # a signal's death as a shell reports it


def main(argv: list[str] | None = None) -> int:
    """``python -m framework.grading.team_match launch|relay ...`` (started by the grader)."""
    parser = argparse.ArgumentParser(prog="framework.grading.team_match")
    commands = parser.add_subparsers(dest="what", required=True)
    launch = commands.add_parser("launch")
    launch.add_argument("--work", required=True)
    launch.add_argument("--kind", default="bwrap", choices=("bwrap", "plain"))
    launch.add_argument("--slot", type=int, default=0)
    launch.add_argument("--cpu", type=int, default=120)
    launch.add_argument("--memory", type=int, default=768 * 2**20)
    launch.add_argument("--port", type=int, required=True)
    launch.add_argument("--color", required=True, choices=("blue", "yellow"))
    launch.add_argument("--number", type=int, required=True)
    launch.add_argument("--seed", type=int, default=0)
    launch.add_argument("--strict", action="store_true")
    launch.add_argument("--wall", type=float, default=None)
    relay = commands.add_parser("relay")
    relay.add_argument("--fd", type=int, required=True)
    relay.add_argument("--port", type=int, default=INSIDE_PORT)
    relay.add_argument("client", nargs=argparse.REMAINDER)
    args = parser.parse_args(argv)
    if args.what == "relay":
        if args.client and args.client[0] == "--":
            args.client = args.client[1:]
        return _relay(args)
    return _launch(args)


if __name__ == "__main__":
    sys.exit(main())
