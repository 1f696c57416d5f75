"""Field geometry, world-state dataclasses and units (SI inside Python)."""

from framework.world.field import FIELD_NAMES, FieldGeometry, field_by_name
from framework.world.state import BallState, RobotCommand, RobotState, Team, WorldState

__all__ = [
    "BallState",
    "FIELD_NAMES",
    "FieldGeometry",
    "RobotCommand",
    "RobotState",
    "Team",
    "WorldState",
    "field_by_name",
]
