"""The language-neutral vector file: up to date, well-formed, and passed by the Python codec."""

from __future__ import annotations

import re
import subprocess
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import pytest

from framework.protocol.errors import RadioDecodeError
from framework.radio import SYNC, SlotFields, decode_packet, decode_slot, ecc, encode_fields
from framework.radio.make_vectors import VECTORS_PATH, main, render
from framework.world.state import RobotCommand

# Field count after the keyword, and the pattern of each field: an independent reading of the
# grammar in the file header (the way a C reader with sscanf would see it).
HEX = r"(?:[0-9A-F]{2})+"
INT = r"-?[0-9]+"
FLOAT = r"-?[0-9]+\.[0-9]+(?:e-?[0-9]+)?"
STATUS = r"ok|corrected|rejected"
RECORDS = {
    "sync": [HEX],
    "column": [INT, HEX],
    "quantize": [FLOAT, FLOAT, FLOAT, INT, INT, INT],
    "encode": [INT] * 6 + [HEX],
    "decode": [HEX, STATUS, INT] + [INT] * 6,
    "packet": [HEX, "blue|yellow", INT, INT] + [STATUS] * 5,
    "badpacket": [HEX, INT],
}


@dataclass(frozen=True)
class Record:
    line: int
    keyword: str
    fields: tuple[str, ...]


class VectorFileError(Exception):
    pass


def parse(text: str) -> list[Record]:
    records = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        keyword, *fields = line.split()
        if keyword not in RECORDS:
            raise VectorFileError(f"line {number}: unknown keyword {keyword!r}")
        patterns = RECORDS[keyword]
        if len(fields) != len(patterns):
            raise VectorFileError(f"line {number}: {keyword} needs {len(patterns)} fields")
        for field, pattern in zip(fields, patterns):
            if not re.fullmatch(pattern, field):
                raise VectorFileError(f"line {number}: bad field {field!r}")
        records.append(Record(number, keyword, tuple(fields)))
    return records


@pytest.fixture(scope="module")
def records() -> list[Record]:
    return parse(VECTORS_PATH.read_text(encoding="ascii"))


def test_committed_file_is_what_the_script_produces() -> None:
    assert VECTORS_PATH.read_text(encoding="ascii") == render()


def test_script_check_mode(tmp_path: Path) -> None:
    stale = tmp_path / "vectors.txt"
    stale.write_text("# old\n", encoding="ascii")
    assert main(["--output", str(stale), "--check"]) == 1
    assert main(["--output", str(stale)]) == 0
    assert stale.read_text(encoding="ascii") == render()
    assert main(["--output", str(stale), "--check"]) == 0


def test_script_runs_as_a_module_and_the_committed_file_is_current() -> None:
    command = [sys.executable, "-m", "framework.radio.make_vectors", "--check"]
    assert subprocess.run(command, capture_output=True).returncode == 0


def test_file_is_ascii_with_short_lines() -> None:
    raw = VECTORS_PATH.read_bytes()
    assert raw.isascii() and b"\r" not in raw and b"\t" not in raw
    # A C reader uses a fixed buffer with fgets; keep every line well inside 256 bytes.
    assert max(len(line) for line in raw.splitlines()) < 200


def test_parser_refuses_unknown_keywords_and_bad_fields() -> None:
    with pytest.raises(VectorFileError, match="unknown keyword"):
        parse("frobnicate 1 2\n")
    with pytest.raises(VectorFileError, match="needs"):
        parse("sync\n")
    with pytest.raises(VectorFileError, match="bad field"):
        parse("sync 0xD5\n")
    assert parse("# only a comment\n\n   # indented comment\n") == []


def test_file_covers_every_kind_of_vector(records: list[Record]) -> None:
    kinds = Counter(record.keyword for record in records)
    assert kinds["sync"] == 1 and kinds["column"] == 48
    assert kinds["quantize"] >= 5 and kinds["encode"] >= 10 and kinds["packet"] >= 5
    assert kinds["badpacket"] >= 5
    decode_statuses = Counter(r.fields[1] for r in records if r.keyword == "decode")
    assert decode_statuses["ok"] >= 10 and decode_statuses["rejected"] >= 10
    corrected_bits = {
        int(r.fields[2]) for r in records if r.keyword == "decode" and r.fields[1] == "corrected"
    }
    assert corrected_bits == set(range(48))  # every data and every check bit
    offsets = {int(r.fields[1]) for r in records if r.keyword == "badpacket"}
    assert {0, 1, 31, 32} <= offsets
    packet_statuses = {s for r in records if r.keyword == "packet" for s in r.fields[4:]}
    assert packet_statuses == {"ok", "corrected", "rejected"}


def _fields(values: tuple[str, ...]) -> SlotFields:
    return SlotFields(*(int(v) for v in values))


def test_codec_passes_every_vector(records: list[Record]) -> None:
    for record in records:
        f = record.fields
        where = f"line {record.line}"
        if record.keyword == "sync":
            assert int(f[0], 16) == SYNC, where
        elif record.keyword == "column":
            assert int(f[1], 16) == ecc.COLUMNS[int(f[0])], where
        elif record.keyword == "quantize":
            cmd = RobotCommand(float(f[0]), float(f[1]), float(f[2]))
            got = SlotFields.from_command(cmd)
            assert (got.speed, got.direction, got.omega) == tuple(map(int, f[3:])), where
        elif record.keyword == "encode":
            assert encode_fields(_fields(f[:6])).hex().upper() == f[6], where
        elif record.keyword == "decode":
            result = decode_slot(bytes.fromhex(f[0]))
            assert result.status == f[1], where
            bit = -1 if result.corrected_bit is None else result.corrected_bit
            assert bit == int(f[2]), where
            if result.status == "rejected":
                assert result.fields is None and result.command is None, where
                assert f[3:] == ("0",) * 6, where
            else:
                assert result.fields == _fields(f[3:]), where
                assert result.command == _fields(f[3:]).to_command(), where
        elif record.keyword == "packet":
            decoded = decode_packet(bytes.fromhex(f[0]))
            header = (decoded.team.value, decoded.page, decoded.sequence)
            assert header == (f[1], int(f[2]), int(f[3])), where
            assert tuple(slot.status for slot in decoded.slots) == f[4:], where
        elif record.keyword == "badpacket":
            with pytest.raises(RadioDecodeError) as caught:
                decode_packet(bytes.fromhex(f[0]))
            assert caught.value.position == int(f[1]), where


def test_single_error_vectors_keep_the_fields_of_their_clean_word(records: list[Record]) -> None:
    """Cross-check the file itself: flipping the reported bit back gives an error-free slot."""
    for record in records:
        if record.keyword == "decode" and record.fields[1] == "corrected":
            word = int(record.fields[0], 16) ^ (1 << int(record.fields[2]))
            clean = decode_slot(word.to_bytes(6, "big"))
            assert clean.status == "ok" and clean.fields == _fields(record.fields[3:])
