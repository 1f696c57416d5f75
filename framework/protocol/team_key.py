"""Team keys: the optional secret with which a team's clients claim its robots (protocol v2).

On a shared lab network, any program can send ``(init ...)`` for any robot. A server given a
key for a team (``kickoff server --team-key blue=FILE``) accepts an ``init`` for that team only
with ``(key TeamKey)`` holding the key (``kickoff client --team-key FILE`` sends it). The key is
a line of text in a file the course team hands out; it travels in plain text, so it keeps out
other teams' programs and mistakes, not someone who can read the network's traffic.
"""

from __future__ import annotations

import secrets
from pathlib import Path

from framework.protocol.messages import KEY_PATTERN


def read_team_key(path: str | Path) -> str:
    """The key in a key file: its first line, without surrounding spaces.

    Raises:
        ValueError: the file cannot be read, or its first line is not 8-128 letters, digits or
            ``_ . : @ + / = -``; the message names the file and what is wrong.
    """
    try:
        text = Path(path).read_text(encoding="ascii", errors="replace")
    except OSError as error:
        raise ValueError(f"team key file {path}: {error.strerror or error}") from None
    lines = text.splitlines()
    key = lines[0].strip() if lines else ""
    if not KEY_PATTERN.fullmatch(key):
        raise ValueError(f"team key file {path}: the first line must be the key, 8-128 "
                         f"letters, digits or _ . : @ + / = -; it is {len(key)} characters "
                         f"long or holds another character. Make a key with: python3 -c "
                         f"'import secrets; print(secrets.token_urlsafe(24))' > {path}")
    return key


def new_team_key() -> str:
    """A fresh random key (32 characters, 192 bits)."""
    return secrets.token_urlsafe(24)
