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
        missing = [name for name in HEADER_FIELDS if name not in header]
        if missing:
            raise ValueError(f"a recording header needs {', '.join(missing)}")
        self.path = Path(path)
        self._file: BinaryIO = open(self.path, "wb")
        self._file.write(MAGIC + json.dumps(header, sort_keys=True).encode() + b"\n")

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
    except ValueError as error:
        raise RecordingError(f"{path}: byte {len(MAGIC)}: the settings line is not JSON "
                             f"({error})") from None
    if not isinstance(header, dict) or any(name not in header for name in HEADER_FIELDS):
        raise RecordingError(f"{path}: byte {len(MAGIC)}: the settings must name "
                             f"{', '.join(HEADER_FIELDS)}")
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
