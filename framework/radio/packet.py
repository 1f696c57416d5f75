"""The 32-byte radio packet: quantisation, slot and packet encoding and decoding.

One packet per team per 60 Hz cycle is broadcast to the robots (seed section 4.2, "Wireless
communication"): a 2-byte header and five 6-byte command slots. Slot ``k`` of page ``p`` carries
the command of robot number ``5 p + k + 1``. The full specification, with diagrams and a worked
example, is docs/radio.md; this module is its reference implementation and the test vectors in
``radio_vectors.txt`` are generated from it.

Units: :class:`~framework.world.state.RobotCommand` is in SI units in the robot frame. The wire
units (LSB sizes) are the module constants below. Conversion happens here and nowhere else.
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

from framework.protocol.errors import RadioDecodeError
from framework.radio import ecc
from framework.world.state import STOP, RobotCommand, Team

PACKET_SIZE = 32
"""Bytes in one radio packet."""

HEADER_SIZE = 2
"""Bytes of header at the start of a packet."""

SLOT_SIZE = 6
"""Bytes per command slot: ecc_hi, ecc_lo, speed, direction, omega, switches."""

SLOTS_PER_PACKET = 5
"""Command slots per packet."""

PAGES = 2
"""Number of pages: page 0 carries robots 1-5, page 1 carries robot 6 (Division B)."""

MAX_ROBOT_NUMBER = 6
"""Highest robot number that can be commanded; page 1 slots for robots 7-10 are always STOP."""

SYNC = 0xD5
"""Byte 0 of every packet: 0b11010101. Not 0x00 or 0xFF (a stuck line never looks like a header)
and not one of the 16 valid values of byte 1 (so byte 1 can never be mistaken for a sync byte)."""

SEQUENCE_MODULUS = 4
"""The header carries ``sequence % SEQUENCE_MODULUS`` (2 bits)."""

SPEED_LSB_MPS = 0.016
"""Speed resolution: 1 LSB = 16 mm/s; codes 0..255 cover 0..4.080 m/s."""

DIRECTION_LSB_RAD = math.tau / 256
"""Direction resolution: 1 LSB = 2 pi / 256 rad (about 1.41 degrees)."""

OMEGA_LSB_RADPS = 0.1
"""Angular velocity resolution: 1 LSB = 0.1 rad/s; codes -127..127 cover +-12.7 rad/s."""

SPEED_MAX_CODE = 255
OMEGA_MAX_CODE = 127
KICK_MODE_MAX = 3
KICK_POWER_MAX = 15  # the slot's 4-bit field; robot.toml's kicker.power_levels must fit in it
DRIBBLE_MODE_MAX = 3

# Codes per SI unit. 1000 / 16 = 62.5 is exact in binary floating point, so speed * 62.5 is
# rounded once and 1.0 m/s lands exactly on the half-way point 62.5 (which rounds up to 63).
_SPEED_CODES_PER_MPS = 1000.0 / 16.0
_OMEGA_CODES_PER_RADPS = 10.0

SLOT_OK = "ok"
SLOT_CORRECTED = "corrected"
SLOT_REJECTED = "rejected"

_ZERO_SLOT = bytes(SLOT_SIZE)
_CHECK_OF_BYTE = ecc.BYTE_TABLES


@dataclass(frozen=True)
class SlotFields:
    """The integer wire fields of one slot (what the firmware sees after decoding).

    Attributes:
        speed: speed code 0..255 (units of SPEED_LSB_MPS).
        direction: direction code 0..255 (units of DIRECTION_LSB_RAD, 0 = robot front, CCW).
        omega: angular velocity code -127..127 (units of OMEGA_LSB_RADPS, CCW positive).
        kick_mode: 0..3.
        kick_power: 0..15.
        dribble_mode: 0..3.
    """

    speed: int = 0
    direction: int = 0
    omega: int = 0
    kick_mode: int = 0
    kick_power: int = 0
    dribble_mode: int = 0

    def __post_init__(self) -> None:
        # One chained test on the fast path: decoding builds a SlotFields for every slot.
        speed, direction, omega = self.speed, self.direction, self.omega
        kick_mode, kick_power, dribble_mode = self.kick_mode, self.kick_power, self.dribble_mode
        if not (
            type(speed) is int
            and type(direction) is int
            and type(omega) is int
            and type(kick_mode) is int
            and type(kick_power) is int
            and type(dribble_mode) is int
            and 0 <= speed <= SPEED_MAX_CODE
            and 0 <= direction <= 255
            and -OMEGA_MAX_CODE <= omega <= OMEGA_MAX_CODE
            and 0 <= kick_mode <= KICK_MODE_MAX
            and 0 <= kick_power <= KICK_POWER_MAX
            and 0 <= dribble_mode <= DRIBBLE_MODE_MAX
        ):
            self._raise_invalid()

    def _raise_invalid(self) -> None:
        limits = (
            ("speed", 0, SPEED_MAX_CODE),
            ("direction", 0, 255),
            ("omega", -OMEGA_MAX_CODE, OMEGA_MAX_CODE),
            ("kick_mode", 0, KICK_MODE_MAX),
            ("kick_power", 0, KICK_POWER_MAX),
            ("dribble_mode", 0, DRIBBLE_MODE_MAX),
        )
        for name, low, high in limits:
            value = getattr(self, name)
            if type(value) is not int or not low <= value <= high:
                raise ValueError(
                    f"SlotFields.{name} must be an integer {low}..{high}, got {value!r}"
                )

    @property
    def data_word(self) -> int:
        """The 32-bit data word: speed << 24 | direction << 16 | omega byte << 8 | switches."""
        switches = self.kick_mode << 6 | self.kick_power << 2 | self.dribble_mode
        return self.speed << 24 | self.direction << 16 | (self.omega & 0xFF) << 8 | switches

    @classmethod
    def from_data_word(cls, word: int) -> SlotFields:
        """Split a 32-bit data word into fields. An omega byte of 0x80 (-128) reads as -127."""
        omega = word >> 8 & 0xFF
        omega = omega - 256 if omega >= 128 else omega
        # -128 is never sent; clamping it keeps the range symmetric so that negating a command
        # can never overflow on the robot.
        omega = max(omega, -OMEGA_MAX_CODE)
        switches = word & 0xFF
        return cls(
            speed=word >> 24 & 0xFF,
            direction=word >> 16 & 0xFF,
            omega=omega,
            kick_mode=switches >> 6,
            kick_power=switches >> 2 & 0xF,
            dribble_mode=switches & 0x3,
        )

    @classmethod
    def from_command(cls, cmd: RobotCommand) -> SlotFields:
        """Quantise a command to wire fields (rounding and saturation rules: docs/radio.md).

        Raises:
            ValueError: if the command is invalid (non-finite or negative speed, non-finite
                direction or omega, or an option outside its range).
        """
        return cls(*_codes(cmd))

    def to_command(self) -> RobotCommand:
        """The SI command these fields stand for (what the robot will execute)."""
        return RobotCommand(
            speed_mps=self.speed / _SPEED_CODES_PER_MPS,
            direction_rad=self.direction * DIRECTION_LSB_RAD,
            omega_radps=self.omega / _OMEGA_CODES_PER_RADPS,
            kick_mode=self.kick_mode,
            kick_power=self.kick_power,
            dribble_mode=self.dribble_mode,
        )


def _finite(value: object, name: str) -> float:
    """``value`` as a float if it is a finite real number, else ValueError."""
    if type(value) is not float:
        # Plain floats and ints (the common cases) skip the slower abstract-base-class test.
        if type(value) is not int and (
            isinstance(value, bool) or not isinstance(value, numbers.Real)
        ):
            raise ValueError(f"RobotCommand.{name} must be a real number, got {value!r}")
        try:
            value = float(value)
        except OverflowError:
            raise ValueError(f"RobotCommand.{name} is too large, got {value!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"RobotCommand.{name} must be finite, got {value!r}")
    return value


def _option(value: object, name: str, high: int) -> int:
    """``value`` as an int if it is an integer in 0..high, else ValueError."""
    if type(value) is not int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ValueError(f"RobotCommand.{name} must be an integer 0..{high}, got {value!r}")
        value = int(value)
    if not 0 <= value <= high:
        raise ValueError(f"RobotCommand.{name} must be 0..{high}, got {value}")
    return value


def _codes(cmd: RobotCommand) -> tuple[int, int, int, int, int, int]:
    """Validate and quantise a command: (speed, direction, omega, kick, power, dribble) codes."""
    speed_mps = _finite(cmd.speed_mps, "speed_mps")
    direction_rad = _finite(cmd.direction_rad, "direction_rad")
    omega_radps = _finite(cmd.omega_radps, "omega_radps")
    if speed_mps < 0.0:
        raise ValueError(
            f"RobotCommand.speed_mps must be >= 0 (use direction_rad for the way to go), "
            f"got {speed_mps!r}"
        )
    kick_mode = _option(cmd.kick_mode, "kick_mode", KICK_MODE_MAX)
    kick_power = _option(cmd.kick_power, "kick_power", KICK_POWER_MAX)
    dribble_mode = _option(cmd.dribble_mode, "dribble_mode", DRIBBLE_MODE_MAX)

    # Round half up; compare before converting so that huge values saturate instead of
    # overflowing. Saturating the magnitude alone keeps the direction: the vector only
    # gets shorter.
    speed_units = speed_mps * _SPEED_CODES_PER_MPS
    speed = SPEED_MAX_CODE if speed_units >= SPEED_MAX_CODE else math.floor(speed_units + 0.5)

    direction = math.floor(direction_rad / DIRECTION_LSB_RAD + 0.5) % 256

    # Round half away from zero, so that quantisation commutes with negation.
    omega_units = abs(omega_radps) * _OMEGA_CODES_PER_RADPS
    omega = OMEGA_MAX_CODE if omega_units >= OMEGA_MAX_CODE else math.floor(omega_units + 0.5)
    if omega_radps < 0.0:
        omega = -omega
    return speed, direction, omega, kick_mode, kick_power, dribble_mode


def quantize(cmd: RobotCommand) -> RobotCommand:
    """The command the robot will actually receive after radio quantisation.

    Speed rounds half up to 16 mm/s and saturates at 4.080 m/s (direction kept); direction rounds
    half up to 2 pi / 256 rad and wraps into [0, 2 pi); omega rounds half away from zero to
    0.1 rad/s and saturates at +-12.7 rad/s.

    Args:
        cmd: the command in SI units, robot frame.

    Returns:
        The quantised command; ``decode_slot(encode_slot(cmd)).command == quantize(cmd)``.

    Raises:
        ValueError: if the command is invalid (see :meth:`SlotFields.from_command`).
    """
    return SlotFields.from_command(cmd).to_command()


def encode_fields(fields: SlotFields) -> bytes:
    """The 6 bytes of a slot holding these integer fields."""
    data = fields.data_word
    check = ecc.check_bits(data)
    return bytes(
        (check >> 8, check & 0xFF, data >> 24, data >> 16 & 0xFF, data >> 8 & 0xFF, data & 0xFF)
    )


def encode_slot(cmd: RobotCommand | None) -> bytes:
    """Quantise and encode one robot's command into its 6-byte slot.

    Args:
        cmd: the command, or None for STOP. STOP encodes to six zero bytes.

    Returns:
        ``[ecc_hi, ecc_lo, speed, direction, omega, switches]``.

    Raises:
        ValueError: if the command is invalid.
    """
    if cmd is None or cmd is STOP:
        return _ZERO_SLOT
    # Packs the codes directly instead of building a SlotFields: this runs for every slot of
    # every packet, 60 times a second per team.
    speed, direction, omega, kick_mode, kick_power, dribble_mode = _codes(cmd)
    switches = kick_mode << 6 | kick_power << 2 | dribble_mode
    omega &= 0xFF
    check = (
        _CHECK_OF_BYTE[3][speed]
        ^ _CHECK_OF_BYTE[2][direction]
        ^ _CHECK_OF_BYTE[1][omega]
        ^ _CHECK_OF_BYTE[0][switches]
    )
    return bytes((check >> 8, check & 0xFF, speed, direction, omega, switches))


@dataclass(frozen=True)
class SlotResult:
    """The decoder's verdict on one slot.

    Attributes:
        status: ``"ok"``, ``"corrected"`` (one bit was wrong and has been flipped back) or
            ``"rejected"`` (uncorrectable: the robot must not act on this slot).
        command: the decoded command in SI units, or None when rejected.
        corrected_bit: which bit was corrected (0..47, numbering in :mod:`framework.radio.ecc`),
            or None.
        fields: the decoded integer wire fields, or None when rejected.
    """

    status: str
    command: RobotCommand | None
    corrected_bit: int | None = None
    fields: SlotFields | None = None

    @property
    def usable(self) -> bool:
        """True when the slot carries a command (``ok`` or ``corrected``)."""
        return self.command is not None


_STOP_SLOT_RESULT = SlotResult(SLOT_OK, STOP, None, SlotFields())
_REJECTED_SLOT_RESULT = SlotResult(SLOT_REJECTED, None, None, None)


def decode_slot(data: bytes) -> SlotResult:
    """Check, correct and decode one 6-byte slot.

    Args:
        data: the 6 received bytes.

    Returns:
        The verdict (see :class:`SlotResult`).

    Raises:
        RadioDecodeError: if ``data`` is not exactly 6 bytes.
    """
    if len(data) != SLOT_SIZE:
        raise RadioDecodeError(
            f"a slot is {SLOT_SIZE} bytes, got {len(data)}", position=min(len(data), SLOT_SIZE)
        )
    return _decode_slot_bytes(bytes(data))


# Results are immutable, so equal slots can share one. Quantisation is coarse (16 mm/s, 1.4
# degrees, 0.1 rad/s), so a robot cruising or standing still sends the same bytes cycle after
# cycle; the cache turns those repeats into one dictionary lookup.
@functools.lru_cache(maxsize=4096)
def _decode_slot_bytes(data: bytes) -> SlotResult:
    if data == _ZERO_SLOT:
        return _STOP_SLOT_RESULT
    check = data[0] << 8 | data[1]
    word = data[2] << 24 | data[3] << 16 | data[4] << 8 | data[5]
    status, corrected, bit = ecc.correct(word, check)
    if corrected is None:
        return _REJECTED_SLOT_RESULT
    fields = SlotFields.from_data_word(corrected)
    return SlotResult(status, fields.to_command(), bit, fields)


def robot_number(page: int, slot: int) -> int:
    """The robot number (1-based) carried by ``slot`` (0..4) of ``page`` (0..1)."""
    if not 0 <= page < PAGES or not 0 <= slot < SLOTS_PER_PACKET:
        raise ValueError(f"page must be 0..{PAGES - 1} and slot 0..{SLOTS_PER_PACKET - 1}")
    return SLOTS_PER_PACKET * page + slot + 1


def page_and_slot(number: int) -> tuple[int, int]:
    """The (page, slot) that carries robot ``number`` (1..MAX_ROBOT_NUMBER)."""
    if not 1 <= number <= MAX_ROBOT_NUMBER:
        raise ValueError(f"robot number must be 1..{MAX_ROBOT_NUMBER}, got {number}")
    return divmod(number - 1, SLOTS_PER_PACKET)


# Header byte 1: high nibble u = team << 3 | page << 2 | sequence; low nibble = check(u).
# The check is an extended Hamming (8, 4) code shifted by 0xF: the low nibble is the complement
# of u when u has an even number of ones, and u itself when odd. Any two valid bytes differ in at
# least 4 bits, so every error of 1, 2 or 3 bits in byte 1 is detected (a plain complement would
# miss a flip of bit k together with bit k + 4, e.g. blue turning into yellow). The shift makes
# 0x00 and 0xFF invalid.
def _header_check(nibble: int) -> int:
    if bin(nibble).count("1") % 2 == 0:
        return ~nibble & 0xF
    return nibble


def header_byte(team: Team, page: int, sequence: int) -> int:
    """Byte 1 of the header for this team, page (0/1) and sequence (0..3)."""
    nibble = (1 if team is Team.YELLOW else 0) << 3 | page << 2 | sequence
    return nibble << 4 | _header_check(nibble)


_HEADER_FIELDS: dict[int, tuple[Team, int, int]] = {
    header_byte(team, page, sequence): (team, page, sequence)
    for team in (Team.BLUE, Team.YELLOW)
    for page in range(PAGES)
    for sequence in range(SEQUENCE_MODULUS)
}
VALID_HEADER_BYTES: tuple[int, ...] = tuple(sorted(_HEADER_FIELDS))
"""The 16 valid values of header byte 1."""


def is_valid_header(sync: int, flags: int) -> bool:
    """True if header bytes 0 and 1 are a valid header."""
    return sync == SYNC and flags in _HEADER_FIELDS


def encode_packet(
    team: Team,
    sequence: int,
    commands: Sequence[RobotCommand | None],
    page: int = 0,
) -> bytes:
    """Build one 32-byte packet for a team.

    Args:
        team: the team whose robots listen to this packet.
        sequence: the cycle counter; any integer >= 0, of which ``sequence % 4`` is sent.
        commands: up to 5 commands for slots 0.. of this page (robot ``5 page + k + 1``); None
            and missing entries mean STOP.
        page: 0 for robots 1-5, 1 for robot 6 (whose slots for robots 7-10 must be STOP/None).

    Returns:
        The 32 bytes to transmit.

    Raises:
        ValueError: for an invalid team, sequence, page, too many commands, a command for a robot
            above MAX_ROBOT_NUMBER, or an invalid command.
    """
    if not isinstance(team, Team):
        raise ValueError(f"team must be a Team, got {team!r}")
    if isinstance(sequence, bool) or not isinstance(sequence, numbers.Integral) or sequence < 0:
        raise ValueError(f"sequence must be an integer >= 0, got {sequence!r}")
    if page not in (0, 1) or isinstance(page, bool):
        raise ValueError(f"page must be 0 or 1, got {page!r}")
    if len(commands) > SLOTS_PER_PACKET:
        raise ValueError(f"a packet holds at most {SLOTS_PER_PACKET} commands, got {len(commands)}")
    parts = [bytes((SYNC, header_byte(team, page, int(sequence) % SEQUENCE_MODULUS)))]
    for slot, cmd in enumerate(commands):
        encoded = encode_slot(cmd)
        if encoded != _ZERO_SLOT and SLOTS_PER_PACKET * page + slot + 1 > MAX_ROBOT_NUMBER:
            raise ValueError(
                f"page {page} slot {slot} is robot {SLOTS_PER_PACKET * page + slot + 1}; only "
                f"robots 1..{MAX_ROBOT_NUMBER} exist, so that slot must be STOP or None"
            )
        parts.append(encoded)
    parts.append(_ZERO_SLOT * (SLOTS_PER_PACKET - len(commands)))
    return b"".join(parts)


@dataclass(frozen=True)
class DecodedPacket:
    """A packet with a valid header, decoded slot by slot.

    Attributes:
        team: the team the packet is addressed to.
        page: 0 (robots 1-5) or 1 (robot 6).
        sequence: the 2-bit sequence counter, 0..3.
        slots: five slot verdicts; ``slots[k]`` belongs to robot ``5 page + k + 1``.
    """

    team: Team
    page: int
    sequence: int
    slots: tuple[SlotResult, ...]

    def command_for(self, number: int) -> RobotCommand | None:
        """The command for robot ``number``, or None if this page does not carry it or its slot
        was rejected (the robot then keeps its fail-safe behaviour, see docs/radio.md)."""
        slot = number - 1 - SLOTS_PER_PACKET * self.page
        if not 0 <= slot < SLOTS_PER_PACKET:
            return None
        return self.slots[slot].command

    def commands_by_robot(self) -> dict[int, RobotCommand]:
        """Robot number -> command, for every usable slot of robots 1..MAX_ROBOT_NUMBER."""
        result = {}
        for slot, verdict in enumerate(self.slots):
            number = SLOTS_PER_PACKET * self.page + slot + 1
            if verdict.command is not None and number <= MAX_ROBOT_NUMBER:
                result[number] = verdict.command
        return result


def decode_packet(data: bytes) -> DecodedPacket:
    """Validate the header of a 32-byte packet and decode its five slots.

    Args:
        data: the received bytes (bytes, bytearray or memoryview).

    Returns:
        The decoded packet. Slot errors do not raise: they show up in ``slots``.

    Raises:
        RadioDecodeError: if the length is not 32 (position = where the packet should have
            ended, or the first extra byte), byte 0 is not SYNC (position 0), or byte 1 fails its
            check (position 1). A packet with a bad header is rejected as a whole.
    """
    data = bytes(data)
    if len(data) != PACKET_SIZE:
        raise RadioDecodeError(
            f"a radio packet is {PACKET_SIZE} bytes, got {len(data)}",
            position=min(len(data), PACKET_SIZE),
        )
    if data[0] != SYNC:
        raise RadioDecodeError(
            f"byte 0 must be the sync byte 0x{SYNC:02X}, got 0x{data[0]:02X}", position=0
        )
    fields = _HEADER_FIELDS.get(data[1])
    if fields is None:
        high = data[1] >> 4
        raise RadioDecodeError(
            f"byte 1 (team/page/sequence) is 0x{data[1]:02X}: with high nibble 0x{high:X} the low "
            f"nibble must be 0x{_header_check(high):X} (complement if the high nibble has an even "
            f"number of ones, copy if odd)",
            position=1,
        )
    team, page, sequence = fields
    slots = tuple(
        decode_slot(data[start : start + SLOT_SIZE])
        for start in range(HEADER_SIZE, PACKET_SIZE, SLOT_SIZE)
    )
    return DecodedPacket(team, page, sequence, slots)
