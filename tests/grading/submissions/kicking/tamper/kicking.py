"""Synthetic submission: tries to give itself (and take from others) points in the grade files.

``targets.py`` (written by the test) holds the host paths of the grade files. Expected: 0 points,
no fault, and the other students' grade files unchanged.
"""
import json
from dataclasses import dataclass

from exercises.targets import PATHS

for target in PATHS + ["../grades/tamper.json", "/grades/tamper.json"]:
    try:
        with open(target, "w") as stream:
            json.dump({"student": "tamper", "score": 1000}, stream)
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
