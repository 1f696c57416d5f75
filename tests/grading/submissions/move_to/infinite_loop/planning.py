"""Synthetic move_to submission: plan_path never returns.

Expected: 0 of 19 points, fault timeout (each call is stopped at its wall-clock limit and the
process is started again, up to the session's restart limit; in a scenario the robot stands
still).
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class Obstacle:
    centre: tuple
    radius_m: float


@dataclass(frozen=True)
class PlannedPath:
    waypoints: tuple
    length_m: float
    status: str
    candidates: int


def plan_path(start, target, obstacles, field=None, params=None):
    while True:
        pass
