# Given: this file works as it is; read it, use it, change it if you need to.
"""Checks for the points the algorithms receive: they come from the world model, which comes from
the network, so a NaN or a malformed point is reported with its name instead of producing a
nonsense path or angle."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

Point = tuple[float, float]


def require_point(name: str, value: Any) -> Point:
    """Return ``value`` as an ``(x, y)`` tuple of floats (m), or raise a clear error.

    Args:
        name: what the point is, for the message (e.g. ``"start"``).
        value: the point given: two finite numbers.

    Raises:
        ValueError: ``value`` is not two finite numbers.
    """
    try:
        x, y = value
        point = (float(x), float(y))
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an (x, y) pair of numbers in metres, got {value!r}") \
            from None
    if not (math.isfinite(point[0]) and math.isfinite(point[1])):
        raise ValueError(f"{name} must be finite, got {value!r}: is the object tracked?")
    return point


def as_point(value: Iterable[float]) -> Point:
    """``value``, any two numbers (a tuple, a list, a Vec2), as an ``(x, y)`` tuple, unchecked:
    :func:`require_point` checks."""
    x, y = value
    return x, y


def require_points(name: str, values: Sequence[Any]) -> tuple[Point, ...]:
    """:func:`require_point` for every element of ``values``; the message names the index."""
    values = tuple(values)  # read twice if one is wrong, so not an iterator
    try:
        return tuple(require_point(name, value) for value in values)
    except ValueError:
        # Only now is it worth writing each element's name ("obstacles[3]"), for the message.
        for index, value in enumerate(values):
            require_point(f"{name}[{index}]", value)
        raise
