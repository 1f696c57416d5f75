"""docs/radio.md must agree with the code: column table, header table, examples."""

from __future__ import annotations

import math
import re

from framework.radio import SYNC, decode_slot, ecc, encode_packet, encode_slot, header_byte
from framework.radio.make_vectors import VECTORS_PATH
from framework.world.state import RobotCommand, Team
from tests.paths import DOCS

DOC = DOCS / "radio.md"


def doc_text() -> str:
    return DOC.read_text(encoding="utf-8")


def test_column_table_matches_the_code() -> None:
    block = doc_text().split("<!-- columns:begin -->")[1].split("<!-- columns:end -->")[0]
    rows = re.findall(r"^\s*(\d+)\s+0x([0-9A-F]{4})\s+([\d ]+)$", block, flags=re.MULTILINE)
    assert len(rows) == 48
    for bit, column, ones in rows:
        assert int(column, 16) == ecc.COLUMNS[int(bit)]
        assert sum(1 << int(row) for row in ones.split()) == ecc.COLUMNS[int(bit)]


def test_check_equations_match_the_code() -> None:
    equations = re.findall(r"c(\d+)\s*=\s*((?:d\d+\s*\^?\s*)+)", doc_text())
    assert len(equations) == 16
    for row, terms in equations:
        bits = {int(b) for b in re.findall(r"d(\d+)", terms)}
        assert bits == {j for j in range(32) if ecc.DATA_COLUMNS[j] >> int(row) & 1}


def test_header_table_matches_the_code() -> None:
    pattern = r"^\| (blue|yellow) \| ([01]) \|((?: `[0-9A-F]{2}` \|){4})$"
    rows = re.findall(pattern, doc_text(), re.MULTILINE)
    assert len(rows) == 4
    for team, page, cells in rows:
        values = [int(v, 16) for v in re.findall(r"`([0-9A-F]{2})`", cells)]
        assert values == [header_byte(Team(team), int(page), s) for s in range(4)]
    assert f"0x{SYNC:02X}" in doc_text()


def test_worked_example() -> None:
    text = doc_text()
    cmd = RobotCommand(1.0, math.pi / 2, -1.0, kick_mode=1, kick_power=10, dribble_mode=2)
    slot = encode_slot(cmd)
    spaced = " ".join(f"{b:02X}" for b in slot)
    assert f"slot is `{spaced}`" in text
    damaged = bytearray(slot)
    damaged[4] ^= 0x20
    result = decode_slot(bytes(damaged))
    assert (result.status, result.corrected_bit) == ("corrected", 13)
    assert "syndrome `0x6001` = column of bit 13" in text
    packet = encode_packet(Team.YELLOW, 3, [cmd])
    assert " ".join(f"{b:02X}" for b in packet[:8]) in text
    assert packet[8:] == bytes(24)


def test_example_vector_lines_are_in_the_vector_file() -> None:
    block = doc_text().split("Example lines:")[1].split("```")[1]
    lines = set(VECTORS_PATH.read_text(encoding="ascii").splitlines())
    examples = [line for line in block.splitlines() if line.strip()]
    assert examples and all(line in lines for line in examples)
