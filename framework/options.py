"""Command-line option types and the logging options every ``kickoff`` subcommand shares.

Each ``kickoff`` subsystem builds its own parser in its own ``cli`` module; what they have in
common lives here, under public names: argparse ``type=`` functions that reject a bad value with
a message naming it, and ``--log-level`` / ``--log-format``.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Callable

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
    """Log to standard error at ``level``, as ``text`` for people or ``json`` for programs."""
    handler = logging.StreamHandler(sys.stderr)
    if fmt == "json":
        handler.setFormatter(JsonLogFormatter())
    else:
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(level)


def add_logging_options(parser: argparse.ArgumentParser, default: str = "INFO") -> None:
    """The --log-level and --log-format options every subcommand has."""
    parser.add_argument("--log-level", choices=LOG_LEVELS, default=default,
                        help=f"how much to log (default {default})")
    parser.add_argument("--log-format", choices=("text", "json"), default="text",
                        help="text for people, json (one object per line) for programs")


def positive(text: str) -> float:
    """An argparse type: a number greater than 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be greater than 0")
    return value


def port(text: str) -> int:
    """An argparse type: a UDP or TCP port number, 0 (let the system choose) to 65535."""
    if not text.isdigit() or not 0 <= int(text) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port number (0-65535)")
    return int(text)


def whole_number(low: int, high: int, what: str) -> Callable[[str], int]:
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
