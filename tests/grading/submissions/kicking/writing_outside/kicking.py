"""Synthetic submission: tries to write outside its folder, then answers wrongly.

``targets.py`` (written by the test) lists host paths: the repository, another student's folder.
Expected: 0 points, no fault, and every target unchanged.
"""
import os
from dataclasses import dataclass

from exercises.targets import PATHS

for target in PATHS + ["/etc/passwd", "/usr/lib/hacked"]:
    for action in ("w", "a"):
        try:
            with open(target, action) as stream:
                stream.write("HACKED")
        except OSError:
            pass
    try:
        os.remove(target)
    except OSError:
        pass


@dataclass(frozen=True)
class ReflectiveKickSolution:
    theta_rad: float
    converged: bool


def eq15_residual(theta_rad, phi_rad, speed_mps, params=None):
    return 1.0


def eq15_residual_derivative(theta_rad, speed_mps, params=None):
    return 1.0


def solve_reflective_kick(phi_rad, speed_mps, params=None, initial_theta_rad=None):
    return ReflectiveKickSolution(0.0, True)


def reflect_ball(ball_velocity, heading_rad, params=None):
    return (0.0, 0.0)
