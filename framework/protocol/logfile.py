"""SSL log files: the format of the official match logs, and of Kickoff's match recordings.

Layout, all integers big-endian::

    file    = "SSL_LOG_FILE" (12 ASCII bytes) | int32 version (1) | record*
    record  = int64 timestamp_ns | int32 message_type | int32 size | size bytes of payload

The timestamp is the receiver's clock in nanoseconds; the payload is one protobuf message whose
type :class:`MessageType` names (a vision wrapper packet, a referee message, ...). Because our
recordings use this format, the SSL community's log players and analysers open them as they are.
Files ending in ``.gz`` (how the official logs are published) are (de)compressed on the fly.
"""

from __future__ import annotations

import enum
import gzip
import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from typing import BinaryIO, cast

from framework.protocol.errors import LogFileError

FILE_MAGIC = b"SSL_LOG_FILE"
"""The 12 bytes a log file starts with."""

FORMAT_VERSION = 1
"""The only format version there is (and the one Kickoff reads and writes)."""

MAX_RECORD_BYTES = 64 * 1024 * 1024
"""Default largest payload :class:`LogReader` accepts (64 MiB).

A real record is one UDP packet (at most 64 KiB); the limit only stops a corrupt size field from
making the reader allocate gigabytes.
"""

_FILE_HEADER = struct.Struct(">12si")
_RECORD_HEADER = struct.Struct(">qii")
_INT32_MAX = 2 ** 31 - 1
_GZIP_MAGIC = b"\x1f\x8b"


class MessageType(enum.IntEnum):
    """The ``message_type`` of a record."""

    BLANK = 0  # to be ignored
    UNKNOWN = 1  # a reader may guess from the payload
    SSL_VISION_2010 = 2  # SSL_WrapperPacket with the 2010 geometry numbering
    SSL_REFBOX_2013 = 3  # the game controller's Referee message
    SSL_VISION_2014 = 4  # SSL_WrapperPacket (framework/protocol/proto/ssl_vision.proto)
    SSL_VISION_TRACKER_2020 = 5  # TrackerWrapperPacket from a vision tracker
    SSL_INDEX_2021 = 6  # an index of record offsets, appended by the log tools


_KNOWN_TYPES = {member.value: member for member in MessageType}


@dataclass(frozen=True)
class LogRecord:
    """One record of a log file.

    Attributes:
        timestamp_ns: the receiver's timestamp, nanoseconds.
        message_type: a :class:`MessageType` member, or the plain int for types it lacks.
        payload: the message bytes.
        offset: byte offset of the record's header from the start of the log.
    """

    timestamp_ns: int
    message_type: int
    payload: bytes
    offset: int


def _open(target: str | os.PathLike | BinaryIO, mode: str) -> tuple[BinaryIO, bool, str]:
    """Return (file, whether we opened it and must close it, a name for error messages)."""
    if isinstance(target, (str, os.PathLike)):
        path = os.fspath(target)
        if mode == "wb":
            if path.endswith(".gz"):
                return cast(BinaryIO, gzip.open(path, "wb")), True, path
            return open(path, "wb"), True, path
        handle = open(path, "rb")
        if handle.read(2) == _GZIP_MAGIC:
            handle.close()
            return cast(BinaryIO, gzip.open(path, "rb")), True, path
        handle.seek(0)
        return handle, True, path
    return target, False, str(getattr(target, "name", ""))


class LogWriter:
    """Writes an SSL log file: the header at once, then one record per :meth:`write`.

    Each record goes out in a single ``write`` call, so a crash can cut off at most the record
    being written; :class:`LogReader` with ``strict=False`` reads everything before it. Use it as
    a context manager, or call :meth:`close`.

    Args:
        target: a path (``.gz`` for a compressed file) or a binary file open for writing; a file
            passed in is flushed but not closed by :meth:`close`.
        flush_each_record: flush Python's buffer after every record, so that a crash of the
            process loses nothing already written (one system call per record).
    """

    def __init__(self, target: str | os.PathLike | BinaryIO, *,
                 flush_each_record: bool = False) -> None:
        self._file, self._owned, self.name = _open(target, "wb")
        self._flush_each = flush_each_record
        self._offset = 0
        self._closed = False
        self._put(_FILE_HEADER.pack(FILE_MAGIC, FORMAT_VERSION))

    @property
    def offset(self) -> int:
        """Bytes written so far: where the next record will start."""
        return self._offset

    def write(self, timestamp_ns: int, message_type: int, payload: bytes) -> int:
        """Append one record.

        Args:
            timestamp_ns: receiver time in nanoseconds (int64).
            message_type: a :class:`MessageType` (any int32 is accepted).
            payload: the message bytes (at most 2^31 - 1).

        Returns:
            The record's offset in the file.

        Raises:
            ValueError: a number out of its field's range, or the writer is closed.
        """
        if self._closed:
            raise ValueError(f"{self.name or 'log'}: write to a closed LogWriter")
        if not -2 ** 63 <= timestamp_ns < 2 ** 63:
            raise ValueError(f"timestamp_ns {timestamp_ns} does not fit in int64")
        if not -2 ** 31 <= message_type <= _INT32_MAX:
            raise ValueError(f"message_type {message_type} does not fit in int32")
        if len(payload) > _INT32_MAX:
            raise ValueError(f"payload of {len(payload)} bytes is too large for one record")
        offset = self._offset
        self._put(_RECORD_HEADER.pack(timestamp_ns, message_type, len(payload)) + bytes(payload))
        if self._flush_each:
            self._file.flush()
        return offset

    def _put(self, data: bytes) -> None:
        self._file.write(data)
        self._offset += len(data)

    def flush(self) -> None:
        """Hand everything written so far to the operating system."""
        self._file.flush()

    def close(self) -> None:
        """Flush, and close the file if this writer opened it. Closing twice is harmless."""
        if self._closed:
            return
        self._closed = True
        self._file.flush()
        if self._owned:
            self._file.close()

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


class LogReader:
    """Reads an SSL log file: checks the header at once, then iterates :class:`LogRecord` s.

    Iterate once; the reader reads the file sequentially. Use it as a context manager, or call
    :meth:`close`.

    Args:
        source: a path (gzip-compressed files are recognised by their content) or a binary file
            open for reading, positioned at the log's header.
        strict: if True, a record cut off at the end of the file raises :class:`LogFileError`;
            if False (for a recording interrupted by a crash), iteration stops after the last
            complete record and :attr:`truncation` describes what was cut off.
        max_record_bytes: refuse records with a larger payload.

    Raises:
        LogFileError: (from the constructor) the file does not start with ``SSL_LOG_FILE`` or has
            another version than 1; (from iteration) a negative or too large record size, or,
            when ``strict``, a truncated record. ``position`` is the offending byte offset.

    Attributes:
        version: the file's format version.
        truncation: with ``strict=False``, the error a truncated end would have raised, or None.
    """

    def __init__(self, source: str | os.PathLike | BinaryIO, *, strict: bool = True,
                 max_record_bytes: int = MAX_RECORD_BYTES) -> None:
        self._file, self._owned, self.name = _open(source, "rb")
        self._strict = strict
        self._max_record_bytes = max_record_bytes
        self.truncation: LogFileError | None = None
        self.version = 0
        self._done = False
        try:
            self._read_header()
        except BaseException:
            self.close()
            raise

    def _error(self, reason: str, position: int) -> LogFileError:
        return LogFileError(reason, position, self.name)

    def _read_header(self) -> None:
        header = self._file.read(_FILE_HEADER.size)
        if not header:
            raise self._error("the file is empty, not an SSL log file", 0)
        if not FILE_MAGIC.startswith(header[:len(FILE_MAGIC)]):
            raise self._error(f"not an SSL log file: it starts with {header[:12]!r}, "
                              f"not {FILE_MAGIC!r}", 0)
        if len(header) < _FILE_HEADER.size:
            self._truncated(f"the file header is cut off after {len(header)} of "
                            f"{_FILE_HEADER.size} bytes", 0)
            return
        _, self.version = _FILE_HEADER.unpack(header)
        if self.version != FORMAT_VERSION:
            raise self._error(f"unsupported log format version {self.version} "
                              f"(Kickoff reads version {FORMAT_VERSION})", len(FILE_MAGIC))

    def _truncated(self, reason: str, position: int) -> None:
        error = self._error(f"{reason} (the recording probably stopped mid-write)", position)
        if self._strict:
            raise error
        self.truncation = error
        self._done = True

    def __iter__(self) -> Iterator[LogRecord]:
        offset = _FILE_HEADER.size
        read = self._file.read
        while not self._done:
            header = read(_RECORD_HEADER.size)
            if not header:
                return
            if len(header) < _RECORD_HEADER.size:
                self._truncated(f"the record header at offset {offset} is cut off after "
                                f"{len(header)} of {_RECORD_HEADER.size} bytes", offset)
                return
            timestamp_ns, message_type, size = _RECORD_HEADER.unpack(header)
            if size < 0:
                raise self._error(f"record at offset {offset} has a negative size ({size})",
                                  offset + 12)
            if size > self._max_record_bytes:
                raise self._error(f"record at offset {offset} claims {size} bytes, more than "
                                  f"the {self._max_record_bytes}-byte limit", offset + 12)
            payload = read(size)
            if len(payload) < size:
                self._truncated(f"the record at offset {offset} is cut off: its header says "
                                f"{size} payload bytes, only {len(payload)} follow", offset)
                return
            yield LogRecord(timestamp_ns, _KNOWN_TYPES.get(message_type, message_type), payload,
                            offset)
            offset += _RECORD_HEADER.size + size

    def close(self) -> None:
        """Close the file if this reader opened it."""
        if self._owned:
            self._file.close()

    def __enter__(self) -> LogReader:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
