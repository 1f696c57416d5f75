"""A small S-expression reader and writer, with source positions.

The client protocol (docs/protocol.md) sends one S-expression per UDP datagram, in ASCII, in the
style of the RoboCup Simulation League: ``(com (1000 90 0 0 0 0))``. This module knows nothing
about messages: it turns text into a tree of :class:`Atom` and :class:`SList` nodes, each carrying
the character offset where it starts, and turns Python values back into text. The message set is
declared once, in :mod:`framework.protocol.messages`.

Grammar (ASCII only)::

    expr   := list | atom
    list   := "(" expr* ")"
    atom   := string | comma | bare
    string := '"' ( any printable char except '"' and '\\' | '\\"' | '\\\\' )* '"'
    comma  := ","                      (the seed writes points as "(x , y)")
    bare   := one or more printable chars other than whitespace, "(", ")", '"', ","

Bare atoms are kept as text; deciding whether ``12.5`` is a number is the message layer's job,
so that its error can say which field was wrong.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from framework.protocol.errors import SexpError

MAX_TEXT_LENGTH = 8192
"""Longest text accepted, in characters; a UDP datagram of the protocol is far shorter."""

MAX_DEPTH = 16
"""Deepest nesting of lists accepted (the deepest protocol message nests 4 levels)."""


@dataclass(frozen=True, slots=True)
class Atom:
    """A leaf: ``text`` as written (without quotes for strings), at character ``position``."""

    text: str
    position: int
    quoted: bool = False

    def __str__(self) -> str:
        return self.text


@dataclass(frozen=True, slots=True)
class SList:
    """A parenthesised list of nodes; ``position`` is the offset of its ``(``."""

    items: tuple[Node, ...]
    position: int

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, index):
        return self.items[index]

    @property
    def head(self) -> str | None:
        """The text of the first item if it is a bare atom (a message's name), else None."""
        if self.items and isinstance(self.items[0], Atom) and not self.items[0].quoted:
            return self.items[0].text
        return None


Node = Atom | SList


class Symbol(str):
    """A bare word to write without quotes, e.g. ``Symbol("init")``."""

    __slots__ = ()


class Quoted(str):
    """A string to write in double quotes, e.g. ``Quoted("robot 3 is taken")``."""

    __slots__ = ()


COMMA = Symbol(",")

_TOKEN = re.compile(
    r"""(?P<ws>[ \t\r\n]+)
      | (?P<open>\()
      | (?P<close>\))
      | (?P<comma>,)
      | (?P<string>"(?:[^"\\\x00-\x1f\x7f]|\\["\\])*")
      | (?P<bare>[^\s()",\x00-\x1f\x7f]+)
    """,
    re.VERBOSE,
)
_BARE = re.compile(r'[^\s()",\x00-\x1f\x7f]+')


def parse(data: str | bytes) -> SList:
    """Parse exactly one top-level list.

    Args:
        data: the datagram, as bytes (must be ASCII) or text.

    Returns:
        The top-level :class:`SList`.

    Raises:
        SexpError: with the offset of the first fault: non-ASCII or control characters, an
            unterminated string, unbalanced parentheses, nesting deeper than :data:`MAX_DEPTH`,
            text longer than :data:`MAX_TEXT_LENGTH`, a top-level atom, or text after the list.
    """
    text = _as_text(data)
    if len(text) > MAX_TEXT_LENGTH:
        raise SexpError(f"message is {len(text)} characters long; the limit is "
                        f"{MAX_TEXT_LENGTH}", position=MAX_TEXT_LENGTH)
    stack: list[tuple[int, list[Node]]] = []
    result: SList | None = None
    position = 0
    end = len(text)
    while position < end:
        match = _TOKEN.match(text, position)
        if match is None:
            raise SexpError(_describe_bad_char(text, position), position=position)
        kind = match.lastgroup
        start = position
        position = match.end()
        if kind == "ws":
            continue
        if result is not None:
            raise SexpError("unexpected text after the end of the message; send one "
                            "S-expression per datagram", position=start)
        if kind == "open":
            if len(stack) >= MAX_DEPTH:
                raise SexpError(f"lists nested deeper than {MAX_DEPTH} levels", position=start)
            stack.append((start, []))
        elif kind == "close":
            if not stack:
                raise SexpError("')' without a matching '('", position=start)
            list_start, items = stack.pop()
            node = SList(tuple(items), list_start)
            if stack:
                stack[-1][1].append(node)
            else:
                result = node
        else:
            if not stack:
                raise SexpError("a message must be a list in parentheses, like (bye)",
                                position=start)
            raw = match.group()
            if kind == "string":
                atom = Atom(_unescape(raw[1:-1]), start, quoted=True)
            else:
                atom = Atom(raw, start)
            stack[-1][1].append(atom)
    if stack:
        raise SexpError(f"{len(stack)} list(s) not closed: missing ')'", position=stack[-1][0])
    if result is None:
        raise SexpError("empty message", position=0)
    return result


def _as_text(data: str | bytes) -> str:
    if isinstance(data, (bytes, bytearray, memoryview)):
        raw = bytes(data)
        try:
            return raw.decode("ascii")
        except UnicodeDecodeError as error:
            raise SexpError(f"byte 0x{raw[error.start]:02X} is not ASCII; the protocol is "
                            f"plain ASCII text", position=error.start) from None
    if not isinstance(data, str):
        raise TypeError(f"parse() takes str or bytes, not {type(data).__name__}")
    if not data.isascii():
        offset = next(i for i, char in enumerate(data) if ord(char) > 127)
        raise SexpError(f"character {data[offset]!r} is not ASCII; the protocol is plain "
                        f"ASCII text", position=offset)
    return data


def _describe_bad_char(text: str, position: int) -> str:
    char = text[position]
    if char == '"':
        return ("unterminated or invalid string: a string ends with '\"' and may contain "
                "only printable characters, '\\\"' and '\\\\'")
    return f"control character 0x{ord(char):02X} is not allowed"


def _unescape(body: str) -> str:
    return body.replace('\\"', '"').replace("\\\\", "\\") if "\\" in body else body


def _escape(text: str) -> str:
    if any(ord(char) < 32 or ord(char) > 126 for char in text):
        raise ValueError(f"string {text!r} contains characters the protocol cannot carry "
                         f"(only printable ASCII)")
    return text.replace("\\", "\\\\").replace('"', '\\"')


def format_float(value: float) -> str:
    """Write a float as the shortest text that reads back to exactly the same float."""
    if isinstance(value, int):
        return str(value)
    if value.is_integer():  # False for inf and nan
        if abs(value) < 1e15:
            return str(int(value))  # "3" rather than "3.0"; -0.0 becomes "0"
    elif not math.isfinite(value):
        raise ValueError(f"{value} cannot be sent: the protocol carries finite numbers only")
    return repr(value)


def dumps(value) -> str:
    """Write a Python value as S-expression text.

    Lists and tuples become lists; :class:`Symbol` and plain ``str`` become bare atoms (they must
    be valid bare words); :class:`Quoted` becomes a quoted string; ``int`` and ``float`` become
    numbers; :class:`Atom` and :class:`SList` are written back as they were read.
    """
    parts: list[str] = []
    _write(value, parts)
    return "".join(parts)


def _write(value, parts: list[str]) -> None:
    if isinstance(value, (list, tuple)):
        parts.append("(")
        for index, item in enumerate(value):
            if index:
                parts.append(" ")
            _write(item, parts)
        parts.append(")")
    elif isinstance(value, SList):
        _write(list(value.items), parts)
    elif isinstance(value, Atom):
        _write(Quoted(value.text) if value.quoted else Symbol(value.text), parts)
    elif isinstance(value, Quoted):
        parts.append(f'"{_escape(value)}"')
    elif isinstance(value, str):
        if value != "," and not _BARE.fullmatch(value):
            raise ValueError(f"{value!r} cannot be written as a bare word; use Quoted()")
        parts.append(value)
    elif isinstance(value, bool):
        raise TypeError("booleans have no protocol form; send 0 or 1")
    elif isinstance(value, int):
        parts.append(str(value))
    elif isinstance(value, float):
        parts.append(format_float(value))
    else:
        raise TypeError(f"cannot write {type(value).__name__} as an S-expression")
