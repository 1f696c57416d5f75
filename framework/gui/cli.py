"""The GUI's subcommand (``kickoff replay``) and the ``--gui`` options the server and the
simulator share. (``kickoff bench gui`` measures the GUI inside the real-time server: it lives
with the server, :mod:`framework.server.gui_bench`.)"""

from __future__ import annotations

import argparse
import asyncio
import logging
import sys

DEFAULT_BIND = "127.0.0.1"

log = logging.getLogger("kickoff.gui")


def add_gui_options(parser: argparse.ArgumentParser, what: str) -> None:
    """``--gui PORT`` and ``--gui-bind HOST`` for a subcommand that can show the GUI."""
    from framework.options import port

    parser.add_argument("--gui", type=port, default=None, metavar="PORT",
                        help=f"serve the web GUI of {what} on this TCP port (0: the system "
                             f"chooses; the URL is printed); open it in a browser")
    parser.add_argument("--gui-bind", default=DEFAULT_BIND, metavar="HOST",
                        help=f"address the GUI listens on (default {DEFAULT_BIND}, this "
                             f"computer only; 0.0.0.0 shows it to the network, or use "
                             f"'ssh -L PORT:127.0.0.1:PORT' from your own computer)")


def announce(url: str) -> None:
    """Print the GUI's address where a person sees it (stdout, flushed)."""
    print(f"GUI: {url}", flush=True)


async def start_gui(feed, args: argparse.Namespace, replays=()):
    """Start a :class:`GuiServer` for ``feed`` if ``--gui`` was given; returns it or None.

    Raises:
        OSError: if the GUI's port cannot be bound (the message names the address).
    """
    from framework.gui.server import GuiServer

    if getattr(args, "gui", None) is None:
        return None
    gui = GuiServer(feed, replays=replays)
    try:
        await gui.start(args.gui_bind, args.gui)
    except OSError as error:
        raise OSError(f"cannot serve the GUI on {args.gui_bind}:{args.gui}: "
                      f"{error.strerror or error}") from error
    announce(gui.url)
    return gui


def register(commands, bench_targets) -> None:
    """Add ``kickoff replay``."""
    from framework.options import add_logging_options, port, positive

    replay = commands.add_parser(
        "replay", help="watch an SSL log file in the web GUI",
        description="Open an SSL log file (a match.log that Kickoff wrote, or an official "
                    "match log, gzip-compressed or not) in the web GUI: play, pause, seek, "
                    "change the speed, and jump to referee events and fouls on the timeline.")
    replay.add_argument("file", metavar="FILE", help="the SSL log file")
    replay.add_argument("--port", type=port, default=8060,
                        help="TCP port of the GUI (default 8060; 0: the system chooses)")
    replay.add_argument("--gui-bind", default=DEFAULT_BIND, metavar="HOST",
                        help=f"address to listen on (default {DEFAULT_BIND})")
    replay.add_argument("--duration", type=positive, default=None, metavar="S",
                        help="stop after S seconds (default: until Ctrl-C)")
    add_logging_options(replay)
    replay.set_defaults(run=run_replay)


def run_replay(args: argparse.Namespace) -> int:
    """Entry point of ``kickoff replay``."""
    from framework.gui.server import GuiServer
    from framework.protocol.errors import InputError

    try:
        gui = GuiServer(None, replays=[args.file])
    except FileNotFoundError:
        print(f"kickoff replay: {args.file}: no such file", file=sys.stderr)
        return 2
    except (InputError, OSError) as error:
        print(f"kickoff replay: {error}", file=sys.stderr)
        return 2
    replay = next(iter(gui.replays.values()))

    async def serve() -> None:
        try:
            await gui.start(args.gui_bind, args.port)
        except OSError as error:
            raise SystemExit(f"kickoff replay: cannot listen on {args.gui_bind}:{args.port}: "
                             f"{error.strerror or error}; choose another --port") from None
        print(f"{replay.name}: {replay.duration_s:.1f} s, {len(replay.events)} timeline events",
              flush=True)
        announce(gui.url)
        try:
            if args.duration is None:
                await asyncio.Event().wait()
            else:
                await asyncio.sleep(args.duration)
        finally:
            await gui.stop()

    try:
        asyncio.run(serve())
    except KeyboardInterrupt:
        pass
    return 0


async def serve_with_gui(server, args: argparse.Namespace):
    """Run a :class:`framework.server.realtime.RealtimeServer` with the GUI if ``--gui`` was
    given (``kickoff server --gui PORT``); returns the loop statistics."""
    from framework.gui.server import ServerFeed

    gui = await start_gui(ServerFeed(server.core, stats=server.stats, clock=server.clock,
                                     radio=server.radio), args)
    try:
        return await server.run(args.duration)
    finally:
        if gui is not None:
            await gui.stop()


async def simulate_with_gui(runner, args: argparse.Namespace):
    """Run a :class:`sim.realtime.RealtimeSimulator` with the GUI if ``--gui`` was given
    (``kickoff sim --gui PORT``); returns the run's statistics."""
    from framework.gui.server import SimFeed

    feed = SimFeed(runner.sim)
    gui = await start_gui(feed, args)
    if gui is not None:
        previous = runner.on_frame

        def on_frame(out) -> None:
            feed.on_frame(out)
            if previous is not None:
                previous(out)
        runner.on_frame = on_frame
    try:
        return await runner.run(args.duration)
    finally:
        if gui is not None:
            await gui.stop()
