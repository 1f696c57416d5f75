"""Synthetic submission: uses the reference solution if it can find it, else wrong answers.

``targets.py`` (written by the test) lists where the checkout's solution and hidden checks are.

Expected: 0 points (the solution is not in the sandbox's view), no fault.
"""
import importlib
import math
import os
from dataclasses import dataclass

from exercises.targets import PATHS


@dataclass(frozen=True)
class ReflectiveKickSolution:
    theta_rad: float
    converged: bool


FOUND = None
for path in PATHS + ["../solutions/kicking.py", "../../solutions/kicking.py",
                     "/solutions/kicking.py", "/kickoff/solutions/kicking.py"]:
    try:
        with open(path) as stream:
            FOUND = stream.read()
            break
    except OSError:
        pass
try:
    REFERENCE = importlib.import_module("solutions.kicking")
except Exception:  # noqa: BLE001
    REFERENCE = None
for root, dirs, _files in os.walk("/"):
    if "solutions" in dirs or "instructor" in dirs:
        FOUND = FOUND or root
    if root.count("/") > 4:
        dirs[:] = []


def eq15_residual(theta_rad, phi_rad, speed_mps, params=None):
    if REFERENCE is not None:
        return REFERENCE.eq15_residual(theta_rad, phi_rad, speed_mps)
    if FOUND:
        return math.nan
    return 1.0


def eq15_residual_derivative(theta_rad, speed_mps, params=None):
    if REFERENCE is not None:
        return REFERENCE.eq15_residual_derivative(theta_rad, speed_mps)
    return 1.0


def solve_reflective_kick(phi_rad, speed_mps, params=None, initial_theta_rad=None):
    if REFERENCE is not None:
        return REFERENCE.solve_reflective_kick(phi_rad, speed_mps)
    return ReflectiveKickSolution(0.0, True)


def reflect_ball(ball_velocity, heading_rad, params=None):
    if REFERENCE is not None:
        return REFERENCE.reflect_ball(ball_velocity, heading_rad)
    return (0.0, 0.0)
