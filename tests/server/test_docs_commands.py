"""Every ``kickoff`` command line in docs/server.md's shell examples is one the CLI accepts."""

from __future__ import annotations

import re
import shlex

from framework.cli import build_parser
from tests.paths import DOCS

DOC = DOCS / "server.md"


def _command_lines() -> list[str]:
    lines = []
    for block in re.findall(r"```(?:sh|bash|console)\n(.*?)```", DOC.read_text(), re.S):
        for line in block.replace("\\\n", " ").splitlines():  # join continued lines
            line = line.strip().removeprefix("$ ").removeprefix("sudo ")
            if line.startswith("kickoff "):
                lines.append(line)
    return lines


def test_the_server_page_shows_commands():
    assert any("--lock-memory" in line for line in _command_lines())


def test_every_command_line_on_the_server_page_parses():
    parser = build_parser()
    for line in _command_lines():
        # parse_args exits (fails the test) if it does not parse
        args = parser.parse_args(shlex.split(line, comments=True)[1:])
        assert callable(getattr(args, "run", None)) or args.command, line
