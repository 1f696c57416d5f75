"""Where radio packets go: the serial modem, UDP (the simulator), a noisy channel, or nowhere.

Sending side: every transport implements :class:`RadioSink` (``send(packet)``, ``close()``) and
never raises on a transmission problem, because the server loop must keep its 60 Hz whatever the
radio does: problems are counted in ``dropped`` instead. Programming errors (a packet that is not
32 bytes) still raise.

Receiving side (the simulator's robots, tests, a bench receiver): :class:`UdpRadioReceiver` and
:class:`SerialRadioReceiver` deliver decoded packets and keep :class:`DecodeStats`.

Serial settings of the Futaba modem (seed section 4.2): 38.4 kbit/s, 8 data bits, no parity,
1 stop bit. One packet is 32 x 10 bit times = 8.33 ms on the wire, half of the 16.7 ms cycle, so
one modem carries one team; two teams need two modems (as the seed's server has).
"""

from __future__ import annotations

import math
import os
import select
import socket
import time
from collections.abc import Iterable
from typing import Protocol, runtime_checkable
from urllib.parse import parse_qs

import numpy as np

from framework.protocol.errors import InputError
from framework.radio.framer import DecodeStats, PacketFramer
from framework.radio.packet import PACKET_SIZE, DecodedPacket, decode_packet

RADIO_BAUDRATE = 38400
"""Line rate of the radio modem in bit/s (8N1)."""

BITS_PER_BYTE_ON_WIRE = 10
"""Start bit + 8 data bits + stop bit."""

PACKET_AIR_TIME_S = PACKET_SIZE * BITS_PER_BYTE_ON_WIRE / RADIO_BAUDRATE
"""Time one packet occupies the serial line at RADIO_BAUDRATE: about 8.33 ms."""

SINK_URL_FORMS = (
    "serial:/dev/ttyUSB0",
    "serial:/dev/ttyUSB0?baud=38400",
    "udp://HOST:PORT",
    "none",
)
"""The forms of radio URL that :func:`open_sink` accepts."""


@runtime_checkable
class RadioSink(Protocol):
    """Anything the server can hand a 32-byte packet to."""

    def send(self, packet: bytes) -> None:
        """Transmit one packet, or count it as dropped; never block for long, never raise on
        a transmission failure."""

    def close(self) -> None:
        """Release the port or socket. Safe to call twice."""


def _check_packet(packet: bytes) -> None:
    if not isinstance(packet, (bytes, bytearray, memoryview)):
        raise TypeError(f"a radio packet must be bytes, got {type(packet).__name__}")
    if len(packet) != PACKET_SIZE:
        raise ValueError(f"a radio packet is {PACKET_SIZE} bytes, got {len(packet)}")


class _Closing:
    """Context-manager support for anything with a close() method."""

    def close(self) -> None:  # pragma: no cover - always overridden
        raise NotImplementedError

    def __enter__(self):
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


class NullSink(_Closing):
    """The sink for "no radio configured": counts packets and sends them nowhere.

    Attributes:
        sent: packets accepted.
        dropped: always 0.
    """

    def __init__(self) -> None:
        self.sent = 0
        self.dropped = 0

    def send(self, packet: bytes) -> None:
        """Count ``packet``."""
        _check_packet(packet)
        self.sent += 1

    def close(self) -> None:
        """Nothing to release."""


class SerialSink(_Closing):
    """The real radio: a Futaba modem behind a (USB-)serial port, 8N1.

    ``send`` never waits more than ``write_timeout_s``. If the port still holds more than
    ``max_backlog_bytes`` from earlier packets (the modem is behind), the new packet is dropped
    rather than queued: a late command is worse than a missing one, and the robots already
    handle a missing cycle. A write that times out part-way leaves a partial packet on the line;
    the robot's framer resynchronises on the next header.

    Args:
        device: the port, e.g. ``/dev/ttyUSB0``.
        baudrate: line rate in bit/s (default 38400, the modem's rate).
        write_timeout_s: longest time a send may block, in seconds.
        max_backlog_bytes: bytes still waiting in the port above which a packet is dropped.

    Attributes:
        sent: packets written completely.
        dropped: packets not (completely) written.
        last_error: the last serial error seen, or None.

    Raises:
        serial.SerialException: if the port cannot be opened (a configuration error, reported
            at start-up rather than swallowed).
    """

    def __init__(
        self,
        device: str,
        baudrate: int = RADIO_BAUDRATE,
        *,
        write_timeout_s: float = 0.002,
        max_backlog_bytes: int = PACKET_SIZE,
    ) -> None:
        import serial  # pyserial; imported here so a server without a radio never needs it

        self._serial = serial
        self.device = device
        self.baudrate = baudrate
        self.write_timeout_s = write_timeout_s
        self._max_backlog = max_backlog_bytes
        self.sent = 0
        self.dropped = 0
        self.last_error: Exception | None = None
        self._port = serial.Serial(
            port=device,
            baudrate=baudrate,
            bytesize=serial.EIGHTBITS,
            parity=serial.PARITY_NONE,
            stopbits=serial.STOPBITS_ONE,
            timeout=0,
            write_timeout=write_timeout_s,
            xonxoff=False,
            rtscts=False,
            dsrdtr=False,
        )
        # On POSIX pyserial opens the device non-blocking; we write to the descriptor ourselves
        # because pyserial's timed write reports a timeout whenever the call as a whole took
        # longer than the budget (a scheduling hiccup), even if every byte went out.
        try:
            self._fd: int | None = self._port.fileno()
        except (AttributeError, OSError, self._serial.SerialException):
            self._fd = None

    def _backlog(self) -> int:
        try:
            return self._port.out_waiting
        except (OSError, self._serial.SerialException):
            # Some drivers cannot report their queue; then only the write timeout protects us.
            return 0

    def _write_fd(self, fd: int, packet: bytes) -> int:
        """Write to a non-blocking descriptor until done or the deadline; bytes written."""
        deadline = time.monotonic() + self.write_timeout_s
        view = memoryview(packet)
        written = 0
        while True:
            try:
                written += os.write(fd, view[written:])
            except (BlockingIOError, InterruptedError):
                pass
            if written == len(packet):
                return written
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return written
            select.select([], [fd], [], remaining)

    def send(self, packet: bytes) -> None:
        """Write one packet, or drop it if the port is busy (see the class docstring)."""
        _check_packet(packet)
        if self._backlog() > self._max_backlog:
            self.dropped += 1
            return
        try:
            if self._fd is not None:
                written = self._write_fd(self._fd, bytes(packet))
            else:
                written = self._port.write(bytes(packet))
        except (OSError, self._serial.SerialException) as error:
            # A timeout (pyserial path) or the device went away: count it, keep the loop going.
            self.last_error = error
            self.dropped += 1
            return
        if written == PACKET_SIZE:
            self.sent += 1
        else:
            self.dropped += 1

    def close(self) -> None:
        """Close the port."""
        self._port.close()


class UdpSink(_Closing):
    """One UDP datagram per packet (how the server talks to the simulator's robots).

    The address is resolved once, here, so that ``send`` never waits for a name lookup.

    Args:
        host: receiver's host name or address.
        port: receiver's UDP port.

    Attributes:
        sent: datagrams handed to the OS.
        dropped: datagrams the OS refused (buffer full, unreachable, ...).
        last_error: the last OSError seen, or None.
    """

    def __init__(self, host: str, port: int) -> None:
        family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)[0]
        self.address = address
        self.sent = 0
        self.dropped = 0
        self.last_error: OSError | None = None
        self._socket = socket.socket(family, kind, proto)
        self._socket.setblocking(False)

    def send(self, packet: bytes) -> None:
        """Send one datagram, or count it as dropped."""
        _check_packet(packet)
        try:
            self._socket.sendto(packet, self.address)
        except OSError as error:
            self.last_error = error
            self.dropped += 1
            return
        self.sent += 1

    def close(self) -> None:
        """Close the socket."""
        self._socket.close()


class NoisyChannel(_Closing):
    """A simulated radio link in front of another sink: bit errors and lost packets.

    Each bit is flipped independently with probability ``bit_error_rate``; each packet is lost
    as a whole with probability ``loss_rate``. For every packet the generator is drawn in the
    same order (one uniform for the loss, then one per bit), so a seeded generator gives the same
    errors on every run.

    Args:
        sink: where the (damaged) packets go.
        bit_error_rate: probability in [0, 1] that any one bit is flipped.
        loss_rate: probability in [0, 1] that a packet is lost.
        rng: the random generator (derive it from the match seed).

    Attributes:
        sent: packets passed on to ``sink``.
        lost: packets dropped by the simulated channel.
        bits_total: bits of the packets passed on.
        bits_flipped: bits flipped in them.
    """

    def __init__(
        self,
        sink: RadioSink,
        bit_error_rate: float,
        loss_rate: float,
        rng: np.random.Generator,
    ) -> None:
        for name, value in (("bit_error_rate", bit_error_rate), ("loss_rate", loss_rate)):
            is_number = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not is_number or not math.isfinite(value) or not 0 <= value <= 1:
                raise ValueError(f"{name} must be a probability in [0, 1], got {value!r}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        self.sink = sink
        self.bit_error_rate = float(bit_error_rate)
        self.loss_rate = float(loss_rate)
        self._rng = rng
        self.sent = 0
        self.lost = 0
        self.bits_total = 0
        self.bits_flipped = 0

    @property
    def dropped(self) -> int:
        """Packets lost in the channel (the RadioSink counter name)."""
        return self.lost

    def damage(self, packet: bytes) -> bytes | None:
        """Apply the channel to one packet: None if lost, else the packet with bits flipped."""
        lost = self._rng.random() < self.loss_rate
        flips = self._rng.random(len(packet) * 8) < self.bit_error_rate
        if lost:
            self.lost += 1
            return None
        # packbits puts the first flag of each group of 8 in the most significant bit; which bit
        # gets which flag does not matter, only that each is independent.
        mask = np.packbits(flips)
        damaged = (np.frombuffer(packet, dtype=np.uint8) ^ mask).tobytes()
        self.bits_total += flips.size
        self.bits_flipped += int(np.count_nonzero(flips))
        return damaged

    def send(self, packet: bytes) -> None:
        """Damage ``packet`` and pass it on, or lose it."""
        damaged = self.damage(bytes(packet))
        if damaged is None:
            return
        self.sent += 1
        self.sink.send(damaged)

    def close(self) -> None:
        """Close the wrapped sink."""
        self.sink.close()


def open_sink(url: str) -> RadioSink:
    """Open the radio named by a URL.

    Accepted forms: ``serial:/dev/ttyUSB0`` (38400 baud), ``serial:/dev/ttyUSB0?baud=38400``,
    ``udp://HOST:PORT`` (IPv6 hosts in brackets, ``udp://[::1]:10400``), and ``none``.

    Args:
        url: the radio URL, e.g. from the server configuration.

    Returns:
        The opened sink.

    Raises:
        ValueError: if the URL has none of the accepted forms (the message lists them).
    """
    forms = ", ".join(SINK_URL_FORMS)

    def bad(why: str) -> ValueError:
        return ValueError(f"bad radio URL {url!r}: {why}; accepted forms are {forms}")

    if not isinstance(url, str):
        raise bad("not a string")
    text = url.strip()
    if text == "none":
        return NullSink()
    if text.startswith("serial:"):
        rest = text[len("serial:") :]
        device, _, query = rest.partition("?")
        if not device or device.startswith("//"):
            raise bad("give the device path directly after 'serial:'")
        baudrate = RADIO_BAUDRATE
        if query:
            options = parse_qs(query, keep_blank_values=True, strict_parsing=False)
            if set(options) != {"baud"} or len(options["baud"]) != 1:
                raise bad("the only serial option is baud=N")
            value = options["baud"][0]
            if not value.isdigit() or int(value) <= 0:
                raise bad(f"baud must be a positive integer, got {value!r}")
            baudrate = int(value)
        return SerialSink(device, baudrate)
    if text.startswith("udp://"):
        rest = text[len("udp://") :]
        if rest.startswith("["):
            host, bracket, after = rest[1:].partition("]")
            if not bracket or not after.startswith(":"):
                raise bad("an IPv6 host is written [ADDRESS]:PORT")
            port_text = after[1:]
        else:
            host, colon, port_text = rest.rpartition(":")
            if not colon or ":" in host:
                raise bad("expected HOST:PORT after 'udp://'")
        if not host or not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
            raise bad("expected a host and a port 1..65535")
        return UdpSink(host, int(port_text))
    raise bad("unknown scheme")


class UdpRadioReceiver(_Closing):
    """Receives radio packets sent by :class:`UdpSink` (the simulator's side of the radio).

    Args:
        host: address to bind, default 127.0.0.1.
        port: UDP port to bind; 0 lets the OS choose (read it back from ``address``).

    Attributes:
        stats: decode statistics.
        last_error: the last decode error, or None.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0) -> None:
        family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)[0]
        self._socket = socket.socket(family, kind, proto)
        self._socket.setblocking(False)
        self._socket.bind(address)
        self.stats = DecodeStats()
        self.last_error: InputError | None = None

    @property
    def address(self) -> tuple[str, int]:
        """The bound (host, port)."""
        host, port = self._socket.getsockname()[:2]
        return host, port

    def fileno(self) -> int:
        """The socket's descriptor, for select()."""
        return self._socket.fileno()

    def receive_datagrams(self, limit: int = 1000) -> list[bytes]:
        """Every datagram waiting now (at most ``limit``), raw; never blocks."""
        datagrams: list[bytes] = []
        while len(datagrams) < limit:
            try:
                # Twice the packet size, so an oversized datagram is seen as too long instead of
                # being silently truncated to a valid length.
                data = self._socket.recv(2 * PACKET_SIZE)
            except (BlockingIOError, InterruptedError):
                break
            datagrams.append(data)
        return datagrams

    def receive(self, limit: int = 1000) -> list[DecodedPacket]:
        """Every valid packet waiting now; invalid datagrams are counted and skipped."""
        return list(self._decode_all(self.receive_datagrams(limit)))

    def _decode_all(self, datagrams: Iterable[bytes]) -> Iterable[DecodedPacket]:
        for data in datagrams:
            try:
                packet = decode_packet(data)
            except InputError as error:
                self.last_error = error.with_source(f"udp {self.address[0]}:{self.address[1]}")
                self.stats.record_bad()
                continue
            self.stats.record(packet)
            yield packet

    def close(self) -> None:
        """Close the socket."""
        self._socket.close()


class SerialRadioReceiver(_Closing):
    """Reads radio packets from a serial port (a robot-side bench receiver, or a test).

    Args:
        device: the port, e.g. ``/dev/ttyUSB1`` or a pseudo-terminal.
        baudrate: line rate in bit/s, default 38400.

    Attributes:
        framer: the :class:`PacketFramer`; its ``stats`` are this receiver's statistics.
    """

    def __init__(self, device: str, baudrate: int = RADIO_BAUDRATE) -> None:
        import serial  # pyserial

        self._port = serial.Serial(
            port=device,
            baudrate=baudrate,
            bytesize=serial.EIGHTBITS,
            parity=serial.PARITY_NONE,
            stopbits=serial.STOPBITS_ONE,
            timeout=0,
        )
        self.framer = PacketFramer()

    @property
    def stats(self) -> DecodeStats:
        """The framer's decode statistics."""
        return self.framer.stats

    def receive(self) -> list[DecodedPacket]:
        """Read whatever bytes are waiting (never blocks) and return the packets they complete."""
        chunk = self._port.read(max(self._port.in_waiting, 1))
        return self.framer.feed(chunk)

    def close(self) -> None:
        """Close the port."""
        self._port.close()

