"""A robot's side of a match, datagram by datagram: record it live, replay it offline.

``kickoff client --record FILE`` (and ``kickoff match --record-clients``) writes every datagram
the client receives from the server and every datagram it sends. ``kickoff bench client
--replay FILE`` feeds the received ones to a fresh :class:`~framework.client.engine.RobotBrain`
and times each frame: the decision cost on the situations of a real match, not of a synthetic
scene. Because a client decides only from what it receives (and its seed), the replay must
answer exactly as the robot did; the bench counts the frames where it does not, which tells a
student whether their roles are deterministic.

File format (all integers little-endian):

* the line ``KICKOFF-RECORD 1``, then one line of JSON: ``color``, ``number``, ``team``,
  ``seed``, ``field``, ``defend`` (``"auto"``, ``"positive"`` or ``"negative"``), ``protocol``;
* then records, each a direction byte (``S``: from the server, ``C``: from the client), a 4-byte
  length and that many bytes of datagram.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from framework.client.world import DEFEND_SIDES
from framework.world.field import FIELD_NAMES, field_by_name
from framework.world.state import Team

__all__ = ["MAGIC", "FROM_CLIENT", "FROM_SERVER", "Recorder", "Recording", "RecordingError",
           "read_recording"]

MAGIC = b"KICKOFF-RECORD 1\n"
FROM_SERVER = b"S"
FROM_CLIENT = b"C"
HEADER_FIELDS = ("color", "number", "team", "seed", "field", "defend", "protocol")
MAX_HEADER_BYTES = 4096
MAX_DATAGRAM_BYTES = 65535


class RecordingError(ValueError):
    """A file that is not a complete recording; the message names the file and the byte."""


class Recorder:
    """Appends a client's datagrams to a recording file (buffered; :meth:`close` flushes).

    Args:
        path: the file to write (replaced if it exists).
        header: the client's settings (:data:`HEADER_FIELDS`).
    """

    def __init__(self, path: str | Path, header: dict) -> None:
        problem = _header_problem(header)
        if problem:
            raise ValueError(f"a recording header {problem}")
        line = json.dumps(header, sort_keys=True).encode()
        if len(line) >= MAX_HEADER_BYTES:
            raise ValueError(f"a recording header is at most {MAX_HEADER_BYTES} bytes "
                             f"(a shorter team path?)")
        self.path = Path(path)
        self._file: BinaryIO = open(self.path, "wb")
        self._file.write(MAGIC + line + b"\n")

    def write(self, direction: bytes, data: bytes) -> None:
        """One datagram, ``FROM_SERVER`` or ``FROM_CLIENT``."""
        self._file.write(direction + len(data).to_bytes(4, "little") + data)

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()


@dataclass(frozen=True)
class Recording:
    """A recording read back: the client's settings and its datagrams in order.

    Attributes:
        path: where it was read from.
        header: the settings the client ran with (:data:`HEADER_FIELDS`).
        datagrams: ``(direction, data)`` pairs, ``direction`` being ``b"S"`` or ``b"C"``.
    """

    path: Path
    header: dict
    datagrams: tuple[tuple[bytes, bytes], ...]


def _header_problem(header: object) -> str | None:
    """What is wrong with a header (a phrase to follow "the settings"), or None."""
    if not isinstance(header, dict):
        return "must be a JSON object"
    missing = [name for name in HEADER_FIELDS if name not in header]
    if missing:
        return f"must name {', '.join(HEADER_FIELDS)} (missing: {', '.join(missing)})"
    colors = [team.value for team in Team]
    if header["color"] not in colors:
        return f"have color {header['color']!r}; it must be one of {', '.join(colors)}"
    if header["field"] not in FIELD_NAMES:
        return f"have field {header['field']!r}; it must be one of {', '.join(FIELD_NAMES)}"
    number, limit = header["number"], field_by_name(header["field"]).robots_per_team
    if type(number) is not int or not 1 <= number <= limit:
        return f"have number {number!r}; it must be a RoboNum 1-{limit}"
    if type(header["seed"]) is not int:
        return f"have seed {header['seed']!r}; it must be a whole number"
    if not isinstance(header["team"], str) or not header["team"]:
        return f"have team {header['team']!r}; it must be a team's name or folder"
    if header["defend"] not in DEFEND_SIDES:
        return f"have defend {header['defend']!r}; it must be {', '.join(DEFEND_SIDES)}"
    if header["protocol"] not in (1, 2) or type(header["protocol"]) is not int:
        return f"have protocol {header['protocol']!r}; it must be 1 or 2"
    return None


def read_recording(path: str | Path) -> Recording:
    """Read a file written by :class:`Recorder`.

    A recording cut short (the client was killed mid-write) is read up to its last complete
    datagram; anything else that does not follow the format raises.

    Raises:
        RecordingError: naming the file, the byte offset and what was expected there.
        OSError: if the file cannot be read.
    """
    path = Path(path)
    data = path.read_bytes()
    if not data.startswith(MAGIC):
        raise RecordingError(f"{path}: not a client recording (it should start with "
                             f"{MAGIC.strip().decode()!r}; make one with kickoff client "
                             f"--record FILE)")
    end = data.find(b"\n", len(MAGIC), len(MAGIC) + MAX_HEADER_BYTES)
    if end < 0:
        raise RecordingError(f"{path}: byte {len(MAGIC)}: expected a line of JSON settings")
    try:
        header = json.loads(data[len(MAGIC):end])
    except (ValueError, RecursionError) as error:
        raise RecordingError(f"{path}: byte {len(MAGIC)}: the settings line is not JSON "
                             f"({type(error).__name__})") from None
    problem = _header_problem(header)
    if problem:
        raise RecordingError(f"{path}: byte {len(MAGIC)}: the settings {problem}")
    datagrams = []
    offset = end + 1
    while offset + 5 <= len(data):
        direction = data[offset:offset + 1]
        if direction not in (FROM_SERVER, FROM_CLIENT):
            raise RecordingError(f"{path}: byte {offset}: expected a direction byte S or C, "
                                 f"got {direction!r}")
        length = int.from_bytes(data[offset + 1:offset + 5], "little")
        if length > MAX_DATAGRAM_BYTES:
            raise RecordingError(f"{path}: byte {offset + 1}: a datagram of {length} bytes "
                                 f"cannot be (at most {MAX_DATAGRAM_BYTES})")
        if offset + 5 + length > len(data):
            break  # cut short while writing: keep what is complete
        datagrams.append((direction, data[offset + 5:offset + 5 + length]))
        offset += 5 + length
    return Recording(path, header, tuple(datagrams))
