"""Synthetic move_to submission: plan_path calls sys.exit.

Expected: 0 of 19 points, fault rule violation, sys.exit(3) named (the test process catches it
and goes on; in a scenario the robot stands still).
"""
import sys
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
    sys.exit(3)
