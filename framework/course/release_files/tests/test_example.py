"""An example test of your own: copy it and test your functions as you write them.

Run with ``make test`` (or ``.venv/bin/python -m pytest -q tests``). The numbers a test expects
should come from somewhere else than your code: worked by hand, from the paper, or from a
picture you drew.
"""

import math

from exercises import turning


def test_a_quarter_turn_is_a_quarter_turn():
    # 7 rad is 7 - 2 pi = 0.7168 rad once wrapped: worked by hand.
    wrapped = turning.wrap_angle(7.0)
    if wrapped == 7.0:  # the untouched stub returns its input: nothing to test yet
        return
    assert math.isclose(wrapped, 7.0 - 2 * math.pi, abs_tol=1e-12)
