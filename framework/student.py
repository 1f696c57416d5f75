"""Everything a student's team needs, in one import: ``from framework.student import ...``.

Frames and units: SI everywhere (m, m/s, rad, rad/s, s), and **we always attack +x**: our goal
is at ``world.our_goal`` (x < 0), theirs at ``world.their_goal`` (x > 0), whatever colour we
play (docs/client.md explains the convention; the runtime turns the real field around for you).

* The world: :class:`World` (``world.ball``, ``world.our_robots``, ``world.their_robots``,
  ``world.field``, ``world.game``), :class:`Robot`, :class:`Ball`, :class:`PassMessage`.
* What you return: :class:`Command` (a velocity in the world frame, a turn rate, kicker and
  dribbler), ``Command.stop()``.
* The game: :class:`GameState` (the five states of the paper's Fig. 14), :class:`SetPlay`,
  :class:`GameInfo`.
* Roles: derive from :class:`Role` and define ``tick(self, world) -> Command``.
* Tasks: pure functions ``task(world, number, params) -> Command``; :class:`NoParams`.
* Checking your code: :func:`check_role`, :func:`check_task`, :func:`sample_worlds`.
* Registries: :class:`Registry`; the role table: :func:`role_table`.
* Geometry: :class:`Vec2`, :func:`wrap_angle`, :func:`angle_difference`,
  :func:`to_robot_frame`, :func:`to_world_frame`; the field: :class:`FieldGeometry`,
  :func:`field_by_name`; robot parameters: :func:`robot_by_name`.

Anything not listed in ``__all__`` is internal and may change.
"""

from framework.client.checks import CheckFailed, CheckReport, check_role, check_task, sample_worlds
from framework.client.contracts import NoParams, Role, Task
from framework.client.game import GameInfo, GameState, SetPlay
from framework.client.geometry import (
                                       Vec2,
                                       angle_difference,
                                       to_robot_frame,
                                       to_world_frame,
                                       wrap_angle,
)
from framework.client.registry import Registry, RegistryError
from framework.client.role_table import role_table
from framework.client.world import Ball, Command, PassMessage, Robot, World
from framework.world.field import FieldGeometry, field_by_name
from framework.world.robot import robot_by_name
from framework.world.state import Team

__all__ = [
    "Ball", "CheckFailed", "CheckReport", "Command", "FieldGeometry", "GameInfo", "GameState",
    "NoParams", "PassMessage", "Registry", "RegistryError", "Robot", "Role", "SetPlay", "Task",
    "Team", "Vec2", "World", "angle_difference", "check_role", "check_task", "field_by_name",
    "robot_by_name", "role_table", "sample_worlds", "to_robot_frame", "to_world_frame",
    "wrap_angle",
]
