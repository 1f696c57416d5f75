"""framework/world/units.py and timing.py: the one wrap of an angle, millimetres, the frame rate.

The expected values are worked by hand: 2 pi = 6.283185307179586, so 7 rad wraps to
7 - 2 pi = 0.716815 and -4 rad to -4 + 2 pi = 2.283185. The interval is (-pi, pi]: pi is in it
and -pi is not (it is the same direction as pi), the convention of the turn exercise's public
checks (framework/grading/public/turn.py) and of docs/algorithms/turn-to-ball.md.
"""

from __future__ import annotations

import math

import pytest

import framework.student
from framework.world.timing import FRAME_PERIOD_S, FRAME_RATE_HZ
from framework.world.units import MM_PER_M, m_to_mm, wrap_angle


@pytest.mark.parametrize("angle, wrapped", [
    (0.0, 0.0),
    (0.5, 0.5),
    (7.0, 0.7168146928204138),          # 7 - 2 pi
    (-4.0, 2.2831853071795862),         # -4 + 2 pi
    (math.pi, math.pi),                 # the closed end stays
    (-math.pi, math.pi),                # the open end becomes the closed one
    (3 * math.pi, math.pi),
    (-3 * math.pi, math.pi),
    (2 * math.pi, 0.0),
    (-math.pi + 1e-9, -math.pi + 1e-9),  # just inside the open end: unchanged
    (math.pi + 1e-9, -math.pi + 1e-9),   # just past pi: round to just above -pi
    (-math.pi - 1e-9, math.pi - 1e-9),   # just past -pi: round to just below pi
    (100.0, 100.0 - 32 * math.pi),      # 32 pi = 100.530965, so 100 - 32 pi = -0.530965
])
def test_wrap_angle_wraps_into_minus_pi_exclusive_to_pi_inclusive(angle, wrapped):
    got = wrap_angle(angle)
    assert got == pytest.approx(wrapped, abs=1e-12)
    assert -math.pi < got <= math.pi


def test_wrap_angle_at_the_ends_is_exact():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi


def test_the_students_wrap_angle_is_this_one():
    assert framework.student.wrap_angle is wrap_angle


def test_millimetres_per_metre():
    assert MM_PER_M == 1000.0
    assert m_to_mm(3.025) == pytest.approx(3025.0)


def test_the_frame_rate_is_60_hz():
    # DESIGN.md "Physical parameters": the radio task every 16.7 ms; SSL-Vision sends at 60 Hz.
    assert FRAME_RATE_HZ == 60
    assert FRAME_PERIOD_S == pytest.approx(0.0166667, abs=1e-7)
    assert FRAME_RATE_HZ * FRAME_PERIOD_S == 1.0
