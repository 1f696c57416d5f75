"""Synthetic move_to submission: plan_path raises on every call.

Expected: 0 of 19 points, fault crash (every check calls plan_path; in a scenario the robot
stands still from the first tick and the grader stops asking after 60 faulty ticks in a row).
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
    return [][1]    # IndexError
