"""Cutting a serial byte stream into radio packets, and counting what the decoder saw.

A serial port delivers bytes in arbitrary chunks, and after a lost or garbage byte the receiver no
longer knows where a packet starts. :class:`PacketFramer` finds packets again by their header:
the sync byte 0xD5 followed by a valid header byte 1. A 0xD5 inside data fakes a header with
probability 16/256, so a candidate must also contain at least one slot that passes the error
check; a random 6-byte slot does so with probability 49/65536, which makes a false lock in random
bytes rarer than one per million sync bytes. A genuine packet whose five slots are all
uncorrectable carries nothing usable, so treating it as noise loses nothing. Once locked, packets
that follow each other back to back are taken 32 bytes at a time, so data bytes of a good packet
are never searched for a header. The algorithm is specified in docs/radio.md, section 9.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from framework.radio.packet import (
    HEADER_SIZE,
    PACKET_SIZE,
    SLOT_CORRECTED,
    SLOT_OK,
    SLOT_SIZE,
    SYNC,
    DecodedPacket,
    decode_packet,
    is_valid_header,
)


# Not frozen on purpose: this is a set of running counters owned by one receiver, updated on
# every packet. Use snapshot() to hand a frozen-in-time copy to someone else.
@dataclass
class DecodeStats:
    """Running decode statistics of one receiver.

    Attributes:
        packets_ok: packets with a valid header that were delivered.
        packets_bad: packets refused as a whole (wrong length, bad header, or in a stream a sync
            candidate with no usable slot).
        slots_ok: slots with syndrome 0.
        slots_corrected: slots with one corrected bit.
        slots_rejected: slots with an uncorrectable error.
        bytes_discarded: stream bytes skipped while searching for a header (framer only).
    """

    packets_ok: int = 0
    packets_bad: int = 0
    slots_ok: int = 0
    slots_corrected: int = 0
    slots_rejected: int = 0
    bytes_discarded: int = 0

    def record(self, packet: DecodedPacket) -> None:
        """Count a delivered packet and the verdicts of its slots."""
        self.packets_ok += 1
        for slot in packet.slots:
            if slot.status == SLOT_OK:
                self.slots_ok += 1
            elif slot.status == SLOT_CORRECTED:
                self.slots_corrected += 1
            else:
                self.slots_rejected += 1

    def record_bad(self) -> None:
        """Count a packet refused as a whole."""
        self.packets_bad += 1

    def snapshot(self) -> DecodeStats:
        """An independent copy of the current counts."""
        return DecodeStats(**asdict(self))

    def as_dict(self) -> dict[str, int]:
        """The counters by name, e.g. for a status line or a JSON report."""
        return asdict(self)


def _resume_offset(candidate: bytes, packet: DecodedPacket) -> int:
    """Where to continue searching after delivering ``packet``: normally after its 32 bytes.

    When a byte was lost, the packet is one byte short and its last 32nd byte is really the sync
    byte of the next packet; the slots after the loss are then shifted and rejected. A rejected
    slot carries nothing, so its bytes can be searched again at no risk: resuming at the first
    sync byte inside a rejected slot recovers the next packet instead of losing it too.
    """
    for index, slot in enumerate(packet.slots):
        if not slot.usable:
            start = HEADER_SIZE + SLOT_SIZE * index
            found = candidate.find(SYNC, start, start + SLOT_SIZE)
            if found >= 0:
                return found
    return PACKET_SIZE


class PacketFramer:
    """Reassembles radio packets from a byte stream delivered in arbitrary chunks.

    Example:
        >>> framer = PacketFramer()
        >>> packets = framer.feed(serial_port.read(4096))

    Attributes:
        stats: decode statistics, including ``bytes_discarded``.
    """

    def __init__(self) -> None:
        self._buffer = bytearray()
        self.stats = DecodeStats()

    @property
    def pending(self) -> int:
        """Bytes held back, waiting for the rest of a packet."""
        return len(self._buffer)

    def _discard(self, count: int) -> None:
        del self._buffer[:count]
        self.stats.bytes_discarded += count

    def feed(self, chunk: bytes) -> list[DecodedPacket]:
        """Add received bytes; return every complete packet they finish, in order.

        Args:
            chunk: any number of bytes (possibly empty), as read from the port.

        Returns:
            The packets completed by this chunk (possibly none).
        """
        buffer = self._buffer
        buffer += chunk
        packets: list[DecodedPacket] = []
        while buffer:
            start = buffer.find(SYNC)
            if start < 0:
                self._discard(len(buffer))
                break
            if start > 0:
                self._discard(start)
            if len(buffer) < 2:
                break
            if not is_valid_header(buffer[0], buffer[1]):
                # Not a header (or a damaged one): step over this sync byte and search again.
                self.stats.record_bad()
                self._discard(1)
                continue
            if len(buffer) < PACKET_SIZE:
                break
            candidate = bytes(buffer[:PACKET_SIZE])
            packet = decode_packet(candidate)
            if not any(slot.usable for slot in packet.slots):
                self.stats.record_bad()
                self._discard(1)
                continue
            del buffer[: _resume_offset(candidate, packet)]
            self.stats.record(packet)
            packets.append(packet)
        return packets

    def reset(self) -> None:
        """Forget any partial packet (e.g. after reopening the port); keeps the statistics."""
        self._buffer.clear()
