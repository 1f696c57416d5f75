"""An example test of your own: copy it and test your functions as you write them.

Run with ``make test`` (or ``.venv/bin/python -m pytest -q tests``). The numbers a test expects
should come from somewhere else than your code: worked by hand, from the paper, or from a
picture you drew.
"""

import math

import pytest

from exercises import turning


def test_a_ball_straight_to_the_left_has_a_bearing_of_a_quarter_turn():
    angle = turning.bearing((0.0, 0.0), (0.0, 1.0))
    if angle is None:
        pytest.skip("exercises/turning.py: bearing is not written yet (the stub returns None)")
    # The ball is 1 m along +y from the robot: atan2(1, 0) = pi / 2 (worked by hand).
    assert math.isclose(angle, math.pi / 2, abs_tol=1e-12)
