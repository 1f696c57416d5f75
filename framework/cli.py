"""The ``kickoff`` command.

Subcommands:
    server   run the server between the field (or a simulator) and the clients, in real time
    demo     the main job: the server serving scripted clients over loopback
    bench    measure the framework's speed (``kickoff bench server``)
"""

from __future__ import annotations

import argparse
import asyncio
import ctypes
import ctypes.util
import importlib
import json
import logging
import os
import sys
import time

from framework import __version__
from framework.world.field import FIELD_NAMES

LOG_LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR")


class JsonLogFormatter(logging.Formatter):
    """One JSON object per line: time, level, logger, message and the structured extras."""

    FIELDS = ("event", "session", "team", "number", "address")

    def format(self, record: logging.LogRecord) -> str:
        entry = {"time": round(record.created, 6), "level": record.levelname,
                 "logger": record.name, "message": record.getMessage()}
        for name in self.FIELDS:
            if hasattr(record, name):
                entry[name] = getattr(record, name)
        return json.dumps(entry)


def setup_logging(level: str, fmt: str) -> None:
    handler = logging.StreamHandler(sys.stderr)
    if fmt == "json":
        handler.setFormatter(JsonLogFormatter())
    else:
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(level)


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be greater than 0")
    return value


def _port(text: str) -> int:
    if not text.isdigit() or not 0 <= int(text) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port number (0-65535)")
    return int(text)


def _whole_number(low: int, high: int, what: str):
    """An argparse type: a whole number from ``low`` to ``high``, called ``what`` in errors."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what} ({low} to {high})")
        return value
    return parse


_niceness = _whole_number(-20, 19, "a niceness")
_rt_priority = _whole_number(1, 99, "a real-time priority")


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


def _add_priority_options(parser: argparse.ArgumentParser, subject: str) -> None:
    """--nice, --rt-priority and --lock-memory, for ``subject`` (the process they change)."""
    parser.add_argument("--nice", type=_niceness, default=0, metavar="N",
                        help=f"run {subject} at this niceness, -20 (first in line for the CPU) "
                             f"to 19; on a shared computer -20 keeps other programs from "
                             f"delaying the 60 Hz cycle (below 0 needs root; default 0)")
    parser.add_argument("--rt-priority", type=_rt_priority, default=None, metavar="P",
                        help=f"run {subject} in the real-time class (SCHED_FIFO) at priority "
                             f"1-99, ahead of every ordinary program whatever its niceness "
                             f"(needs root)")
    parser.add_argument("--lock-memory", action="store_true",
                        help=f"keep the memory of {subject} in RAM (mlockall), so that nothing "
                             f"it needs is paged out and read back in the middle of a cycle "
                             f"(needs root)")


def _udp_or_none(what: str):
    from framework.server.endpoints import parse_udp_url

    def parse(text: str):
        if text == "none":
            return None
        try:
            return parse_udp_url(text, what)
        except ValueError as error:
            raise argparse.ArgumentTypeError(f"{error}; or 'none' to switch it off") from None
    return parse


def _sink(text: str) -> str:
    from framework.radio.transport import open_sink
    try:
        open_sink(text).close()
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    except OSError:
        pass  # the device may appear later; the error will be reported when the server starts
    return text


def build_parser() -> argparse.ArgumentParser:
    from framework.server.endpoints import (DEFAULT_CLIENT_PORT, DEFAULT_LEGACY_REFEREE_URL,
                                            DEFAULT_REFEREE_URL, DEFAULT_VISION_URL)

    parser = argparse.ArgumentParser(
        prog="kickoff", description="Kickoff: a course framework for RoboCup SSL robot soccer.")
    parser.add_argument("--version", action="version", version=f"kickoff {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    server = commands.add_parser(
        "server", help="run the server between the field and the clients",
        description="Run the server in real time: receive SSL-Vision and referee packets, serve "
                    "the clients (docs/protocol.md), and send one radio packet per team 60 "
                    "times a second.")
    server.add_argument("--vision", type=_udp_or_none("--vision"), default=DEFAULT_VISION_URL,
                        metavar="URL",
                        help=f"where SSL-Vision or a simulator sends its packets (default "
                             f"{DEFAULT_VISION_URL}, the simulators' group; real SSL-Vision is "
                             f"udp://224.5.23.2:10006; tests use udp://127.0.0.1:PORT)")
    server.add_argument("--referee", type=_udp_or_none("--referee"),
                        default=DEFAULT_REFEREE_URL, metavar="URL",
                        help=f"the ssl-game-controller's Referee packets (default "
                             f"{DEFAULT_REFEREE_URL}; 'none' to ignore)")
    server.add_argument("--refbox", type=_udp_or_none("--refbox"), default=None,
                        metavar="URL",
                        help=f"a legacy 6-byte referee box, e.g. {DEFAULT_LEGACY_REFEREE_URL} "
                             f"(default none)")
    server.add_argument("--radio-blue", type=_sink, default="none", metavar="SINK",
                        help="where the blue team's radio packets go: serial:/dev/ttyUSB0 (the "
                             "modem, 38400 baud), udp://HOST:PORT (a simulator) or none")
    server.add_argument("--radio-yellow", type=_sink, default="none", metavar="SINK",
                        help="the same for the yellow team")
    server.add_argument("--port", type=_port, default=DEFAULT_CLIENT_PORT,
                        help=f"UDP port for the clients (default {DEFAULT_CLIENT_PORT})")
    server.add_argument("--bind", default="0.0.0.0", metavar="HOST",
                        help="address to listen on for clients (default all interfaces; "
                             "127.0.0.1 for this computer only)")
    server.add_argument("--field", choices=FIELD_NAMES, default="ssl2010",
                        help="field geometry (default ssl2010, the seed's rules)")
    server.add_argument("--client-timeout", type=_positive, default=1.0, metavar="S",
                        help="disconnect a client silent for S seconds (default 1.0)")
    server.add_argument("--duration", type=_positive, default=None, metavar="S",
                        help="stop after S seconds (default: run until Ctrl-C)")
    _add_priority_options(server, "the server")
    from framework.gui.cli import add_gui_options
    add_gui_options(server, "the server (field, clients, manual control, connection log)")
    _add_logging(server)

    demo = commands.add_parser("demo", help="the server serving scripted clients (loopback)")
    demo.add_argument("--duration", type=_positive, default=6.0, metavar="S",
                      help="how long to run, in seconds (default 6)")
    _add_logging(demo)

    bench = commands.add_parser("bench", help="measure the framework's speed")
    targets = bench.add_subparsers(dest="target", metavar="TARGET", required=True)
    bench_server = targets.add_parser(
        "server", help="server core cost per frame, and a real-time run with 10 clients")
    bench_server.add_argument("--frames", type=int, default=5000,
                              help="frames for the core measurement (default 5000)")
    bench_server.add_argument("--realtime", type=float, default=20.0, metavar="S",
                              help="seconds of the real-time run with 10 client processes "
                                   "(default 20; the target is stated for 600)")
    bench_server.add_argument("--fuzz", type=int, default=100_000, metavar="N",
                              help="malformed datagrams to fire at the core (default 100000)")
    _add_priority_options(bench_server, "the real-time server (not its load)")
    bench_server.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    _add_logging(bench_server, default="WARNING")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(commands, targets)
    return parser


# Subsystems that add their own subcommands: each module has ``register(commands, bench)``,
# which adds parsers to the two argparse sub-parser groups (``kickoff X`` and
# ``kickoff bench X``) and sets ``run=function(args) -> exit status`` as each parser's default.
COMMAND_MODULES: tuple[str, ...] = ("sim.cli", "framework.grading.cli", "framework.client.cli",
                                     "framework.gui.cli", "firmware.bench",
                                     "framework.grading.commands")


def add_logging_options(parser: argparse.ArgumentParser, default: str = "INFO") -> None:
    """The --log-level and --log-format options every subcommand has."""
    _add_logging(parser, default)


def _add_logging(parser: argparse.ArgumentParser, default: str = "INFO") -> None:
    parser.add_argument("--log-level", choices=LOG_LEVELS, default=default,
                        help=f"how much to log (default {default})")
    parser.add_argument("--log-format", choices=("text", "json"), default="text",
                        help="text for people, json (one object per line) for programs")


def run_server(args: argparse.Namespace) -> int:
    from framework.radio.transport import open_sink
    from framework.server.core import ServerConfig, ServerCore
    from framework.server.realtime import RealtimeServer
    from framework.world.field import field_by_name
    from framework.world.state import Team

    log = logging.getLogger("kickoff.server")
    config = ServerConfig(field=field_by_name(args.field), client_timeout_s=args.client_timeout)
    core = ServerCore(config, start_time=time.monotonic())
    referees = [(url, legacy) for url, legacy in ((args.referee, False), (args.refbox, True))
                if url is not None]
    try:
        radio = {Team.BLUE: open_sink(args.radio_blue), Team.YELLOW: open_sink(args.radio_yellow)}
        server = RealtimeServer(core, (args.bind, args.port), vision=args.vision,
                                referees=referees, radio=radio)
    except OSError as error:
        print(f"kickoff server: {error}", file=sys.stderr)
        return 2
    if not claim_the_machine("kickoff server", args.nice, args.rt_priority, args.lock_memory):
        server.close()
        return 2
    log.info("serving clients on udp://%s:%d; vision %s; referee %s; radio blue %s, yellow %s",
             args.bind, server.client_port, args.vision or "none",
             ", ".join(str(url) for url, _ in referees) or "none", args.radio_blue,
             args.radio_yellow)
    from framework.gui.cli import serve_with_gui
    try:
        stats = asyncio.run(serve_with_gui(server, args))
    except KeyboardInterrupt:
        stats = server.stats
    except OSError as error:  # the GUI's port
        print(f"kickoff server: {error}", file=sys.stderr)
        return 2
    finally:
        server.close()
    log.info("stopped after %d cycles (%d missed); counters: %s", stats.cycles,
             stats.missed_cycles, dict(sorted(core.counters.items())))
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging(args.log_level, args.log_format)
    run = getattr(args, "run", None)
    if run is not None:
        return run(args)
    if args.command == "server":
        return run_server(args)
    if args.command == "demo":
        from framework.server.demo import run_demo
        asyncio.run(run_demo(args.duration))
        return 0
    if args.command == "bench" and args.target == "server":
        from framework.server.bench import run_server_bench
        return run_server_bench(args)
    raise AssertionError(f"unhandled command {args.command}")  # argparse guarantees otherwise


if __name__ == "__main__":
    sys.exit(main())
