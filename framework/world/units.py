"""Unit conversions between SI (used everywhere inside Python) and the wire units of protocols.

Inside Kickoff every length is in metres, every speed in m/s, every angle in radians and every
time in seconds. The wire protocols use other units (SSL-Vision and the game controller:
millimetres; the client protocol: millimetres and degrees). Convert exactly once, at the edge
where the bytes are read or written: lengths with :data:`MM_PER_M`, angles with
:func:`math.radians` and :func:`math.degrees`.
"""

from __future__ import annotations

import math

MM_PER_M = 1000.0
"""Millimetres per metre: metres * MM_PER_M is millimetres, millimetres / MM_PER_M metres."""


def m_to_mm(value_m: float) -> float:
    """Metres to millimetres."""
    return value_m * MM_PER_M


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle into the half-open interval (-pi, pi]: ``pi`` stays ``pi`` and ``-pi``
    becomes ``pi``.

    This is the one wrap of Kickoff; students get it as ``framework.student.wrap_angle``.
    """
    wrapped = math.remainder(angle_rad, math.tau)
    if wrapped <= -math.pi:
        wrapped += math.tau
    return wrapped
