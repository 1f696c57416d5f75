"""An example test of your own: copy it and test your functions as you write them.

Run with ``make test`` (or ``.venv/bin/python -m pytest -q tests``). The numbers a test expects
should come from somewhere else than your code: worked by hand, from the paper, or from a
picture you drew.
"""

import math

import pytest

from exercises import turning


def test_wrapping_seven_radians_gives_seven_minus_two_pi():
    wrapped = turning.wrap_angle(7.0)
    if wrapped == 0.0:
        pytest.skip("exercises/turning.py: wrap_angle is not written yet (the stub returns 0.0)")
    # 7 rad is more than pi: one full turn less, 7 - 2 pi = 0.7168 rad (worked by hand).
    assert math.isclose(wrapped, 7.0 - 2 * math.pi, abs_tol=1e-12)
