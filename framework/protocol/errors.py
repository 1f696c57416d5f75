"""Typed errors for every input that comes from outside the process.

Every decoder in Kickoff raises a subclass of :class:`InputError` when bytes from the network, a
file or a serial port are not what they should be. The error names *what* was wrong and *where*
(a byte or character offset when there is one), so that a log line or a student's error message
can point straight at the fault. Servers catch :class:`InputError`, count it and carry on; they
never crash on bad input.
"""

from __future__ import annotations


class InputError(ValueError):
    """Base class: outside input that Kickoff refuses.

    Attributes:
        reason: what was wrong, in words a student can act on.
        position: offset (characters for text, bytes for binary data) of the fault, or None.
        source: where the input came from (``"client 127.0.0.1:5000"``, a file name), or "".
    """

    kind = "input"

    def __init__(self, reason: str, position: int | None = None, source: str = "") -> None:
        self.reason = reason
        self.position = position
        self.source = source
        super().__init__(self._format())

    def _format(self) -> str:
        where = f" at offset {self.position}" if self.position is not None else ""
        origin = f"{self.source}: " if self.source else ""
        return f"{origin}{self.kind} error{where}: {self.reason}"

    def with_source(self, source: str) -> InputError:
        """Return the same error, labelled with where the input came from."""
        self.source = source
        self.args = (self._format(),)
        return self


class SexpError(InputError):
    """Malformed S-expression text (unbalanced parentheses, bad characters, ...)."""

    kind = "S-expression"


class MessageError(InputError):
    """A well-formed S-expression that is not a valid protocol message."""

    kind = "message"


class VisionDecodeError(InputError):
    """Bytes that are not a valid SSL-Vision wrapper packet."""

    kind = "vision packet"


class RefereeDecodeError(InputError):
    """Bytes that are not a valid legacy referee-box packet or game-controller Referee message."""

    kind = "referee packet"


class RadioDecodeError(InputError):
    """Bytes that are not a valid 32-byte radio packet (see docs/radio.md)."""

    kind = "radio packet"


class LogFileError(InputError):
    """A file that is not a valid SSL log file."""

    kind = "log file"
