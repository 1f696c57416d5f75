"""How often the robots change roles in a match: count the ``(role ...)`` announcements.

Every client says ``(role OwnNum RoleID)`` to its teammates whenever its role or the game
state changes (:mod:`framework.client.engine`); the server relays each one and remembers the
last one of each client (``Session.role_id``). This module plays a match (``kickoff match``:
simulator, server, one client process per robot, lockstep), writes down after every frame each
client's RoleID that changed, and counts, for each team, how often a robot's role symbol
changed: in all, and when it changed in "In play" (where the role table decides; outside it
the rank alone does).

``kickoff tournament --team exercises --seeds 2 --duration 60 --roles`` plays each seed twice
(the team blue, then yellow) against the baseline and prints, per match, the role changes per
robot per minute of the team and of the other one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from framework.client.engine import decode_role_id
from framework.match.runner import MatchConfig, MatchResult, play_match

IN_PLAY = 3
"""The game state digit B of a RoleID (``0xAABCDD``) in "In play"."""


@dataclass
class RoleChanges:
    """The role announcements of one match.

    Attributes:
        says: (team colour, RoboNum, role symbol, game-state digit) in the order relayed.
    """

    says: list[tuple[str, int, str, int]] = field(default_factory=list)

    def changes(self, color: str, in_play_only: bool = False) -> dict[int, int]:
        """RoboNum -> how often that robot of ``color`` changed its role symbol (its first
        role is not a change); ``in_play_only``: only changes announced in "In play"."""
        last: dict[int, str] = {}
        counts: dict[int, int] = {}
        for team, number, symbol, state in self.says:
            if team != color:
                continue
            counts.setdefault(number, 0)
            if number in last and symbol != last[number] and (
                    not in_play_only or state == IN_PLAY):
                counts[number] += 1
            last[number] = symbol
        return counts

    def per_robot_per_minute(self, color: str, minutes: float,
                             in_play_only: bool = False) -> float:
        """The mean over the team's robots of their role changes per minute of play."""
        counts = self.changes(color, in_play_only)
        if not counts or minutes <= 0:
            return 0.0
        return sum(counts.values()) / len(counts) / minutes


def _recorder(record: RoleChanges):
    """A frame observer for :func:`~framework.match.runner.play_match` that appends to
    ``record`` every client's RoleID that changed since the last frame (a client announces at
    most once a frame, so none is missed)."""
    last: dict[tuple[str, int], int] = {}

    def observe(sim, core, out) -> None:
        for session in core.sessions:
            role_id = session.role_id
            robot = (session.team.value, session.number)
            if role_id is not None and last.get(robot) != role_id:
                last[robot] = role_id
                record.says.append((*robot, decode_role_id(role_id) or "?",
                                    (role_id >> 12) & 0xF))
    return observe


def play_counting_roles(config: MatchConfig, out_dir: str | Path | None = None
                        ) -> tuple[MatchResult, RoleChanges]:
    """Play one match (as :func:`~framework.match.runner.play_match`) and count its roles."""
    record = RoleChanges()
    result = play_match(config, out_dir, observer=_recorder(record))
    return result, record
