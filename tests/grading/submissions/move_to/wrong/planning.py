"""Synthetic move_to submission: the straight line, whatever is in the way, called "direct".

Expected: 2 of 19 points, no fault. Worked from the checks' geometry: the free straight line
(check direct, 1 point) and the scenario without obstacles (scenario_free, 1 point) pass; every
other scenario has a robot on the straight line (random_scenario puts one within 0.2 m of the
midpoint; the fixed ones by hand: (0, 0) on the line y = 0, (0, 0.55) on y = 0.5, ...), so the
robot touches it, and the detour check wants 2.0492 m with status "detour".
"""
import math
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
    start, target = tuple(start), tuple(target)
    return PlannedPath((start, target), math.dist(start, target), "direct", 1)
