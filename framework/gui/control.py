"""Manual control (the seed's Fig. 11b): the GUI commands chosen robots instead of their clients.

The page sends, over its WebSocket, about ten times a second while manual control is on::

    {"type": "manual", "robots": [["blue", 3], ["yellow", 1]],
     "command": {"speed_mps": 1.0, "direction_rad": 0.0, "omega_radps": 0.0,
                 "kick_mode": 0, "kick_power": 0, "dribble_mode": 0}}

and ``{"type": "manual", "robots": []}`` to hand the robots back. :class:`ManualControl` checks
every field (the browser is outside input like any other) and writes the command into
:attr:`framework.server.core.ServerCore.overrides`, which :meth:`ServerCore.command_for` prefers
to the clients' commands when it builds the radio packets. Safety: if a browser stops refreshing
its command for :data:`HOLD_S`, its robots get STOP (they stay under manual control, so their
clients cannot take over behind the operator's back); when the browser's connection closes, the
robots go back to their clients.
"""

from __future__ import annotations

import math
import numbers

from framework.world.robot import robot_by_name
from framework.world.state import STOP, RobotCommand, Team

HOLD_S = 0.5
"""A manual command older than this (seconds) is replaced by STOP."""

_COMMAND_FIELDS = ("speed_mps", "direction_rad", "omega_radps", "kick_mode", "kick_power",
                   "dribble_mode")
_TEAMS = {team.value: team for team in Team}


class ControlError(ValueError):
    """A manual-control message the GUI cannot act on; the text says what to change."""


def _real(value, name: str, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            not math.isfinite(value) or not low <= float(value) <= high:
        raise ControlError(f"manual command: {name} must be a number from {low:g} to {high:g}, "
                           f"got {value!r}")
    return float(value)


def _integer(value, name: str, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= high:
        raise ControlError(f"manual command: {name} must be an integer from 0 to {high}, "
                           f"got {value!r}")
    return value


def parse_manual(message: dict, robots_per_team: int) -> tuple[list[tuple[Team, int]],
                                                                RobotCommand]:
    """Check a ``manual`` message; returns the robots and the command.

    Raises:
        ControlError: naming the field that is wrong and what it should be.
    """
    robots = message.get("robots")
    if not isinstance(robots, list) or len(robots) > 2 * robots_per_team:
        raise ControlError("manual command: 'robots' must be a list of [colour, number] pairs")
    chosen = []
    for entry in robots:
        if not (isinstance(entry, list) and len(entry) == 2 and entry[0] in _TEAMS
                and isinstance(entry[1], int) and not isinstance(entry[1], bool)
                and 1 <= entry[1] <= robots_per_team):
            raise ControlError(f"manual command: robot {entry!r} is not [\"blue\" or \"yellow\", "
                               f"a number from 1 to {robots_per_team}]")
        chosen.append((_TEAMS[entry[0]], entry[1]))
    raw = message.get("command", {})
    if not isinstance(raw, dict):
        raise ControlError("manual command: 'command' must be an object")
    unknown = sorted(set(raw) - set(_COMMAND_FIELDS))
    if unknown:
        raise ControlError(f"manual command: unknown field(s) {unknown}; the fields are "
                           f"{list(_COMMAND_FIELDS)}")
    command = RobotCommand(
        speed_mps=_real(raw.get("speed_mps", 0.0), "speed_mps", 0.0, 4.0),
        direction_rad=_real(raw.get("direction_rad", 0.0), "direction_rad", -10.0, 10.0),
        omega_radps=_real(raw.get("omega_radps", 0.0), "omega_radps", -12.0, 12.0),
        kick_mode=_integer(raw.get("kick_mode", 0), "kick_mode", 1),
        kick_power=_integer(raw.get("kick_power", 0), "kick_power",
                            robot_by_name().kicker.power_levels),
        dribble_mode=_integer(raw.get("dribble_mode", 0), "dribble_mode", 3))
    return chosen, command


class ManualControl:
    """Applies the browsers' manual commands to a server core's overrides.

    One browser at a time owns a robot: the last one to send a command for it. Call
    :meth:`expire` regularly (the GUI's tick does) so that a silent browser's robots stop.

    Args:
        core: the :class:`framework.server.core.ServerCore` whose robots are commanded.
    """

    def __init__(self, core) -> None:
        self.core = core
        self._owner: dict[tuple[Team, int], object] = {}
        self._updated: dict[tuple[Team, int], float] = {}

    def apply(self, owner: object, message: dict, now: float) -> None:
        """Act on a ``manual`` message from the browser ``owner`` at time ``now`` (seconds).

        Raises:
            ControlError: if the message is malformed (nothing is changed then).
        """
        robots, command = parse_manual(message, self.core.config.field.robots_per_team)
        for key in [k for k, o in self._owner.items() if o is owner and k not in robots]:
            self._release(key)
        for key in robots:
            self._owner[key] = owner
            self._updated[key] = now
            self.core.overrides[key] = command

    def release(self, owner: object) -> None:
        """Hand every robot ``owner`` controls back to its client (the browser went away)."""
        for key in [k for k, o in self._owner.items() if o is owner]:
            self._release(key)

    def expire(self, now: float) -> None:
        """STOP the robots whose browser has not refreshed their command for :data:`HOLD_S`."""
        for key, updated in self._updated.items():
            if now - updated > HOLD_S:
                self.core.overrides[key] = STOP

    def _release(self, key: tuple[Team, int]) -> None:
        self._owner.pop(key, None)
        self._updated.pop(key, None)
        self.core.overrides.pop(key, None)
