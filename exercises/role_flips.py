# GENERATED from solutions/role_flips.py by `kickoff exercises`: do not edit; edit solutions/role_flips.py and regenerate.
"""How often the robots change roles in a match: count the ``(role ...)`` announcements.

Every client says ``(role OwnNum RoleID)`` to its teammates whenever its role or the game
state changes (:mod:`framework.client.engine`); the server relays each one and remembers the
last one of each client (``Session.role_id``). This module plays a match (``kickoff match``:
simulator, server, one client process per robot, lockstep), writes down after every frame each
client's RoleID that changed, and counts, for each team, how often a robot's role symbol
changed: in all, and when it changed in "In play" (where the role table decides; outside it
the rank alone does).

Run from the repository: ``python -m solutions.role_flips --seeds 2 --duration 60`` plays each
seed twice (this team blue, then yellow) against the baseline and prints, per match, the role
changes per robot per minute of this team and of the other one.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

from framework.client.engine import decode_role_id
from framework.grading.match import MatchConfig, MatchResult, play_match

TEAM = __package__ or "solutions"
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
    """A frame observer for :func:`~framework.grading.match.play_match` that appends to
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
    """Play one match (as :func:`~framework.grading.match.play_match`) and count its roles."""
    record = RoleChanges()
    result = play_match(config, out_dir, observer=_recorder(record))
    return result, record


def main(argv: list[str] | None = None) -> int:
    from exercises import tournament  # it imports this module: not at the top

    parser = argparse.ArgumentParser(prog=f"python -m {TEAM}.role_flips", description=__doc__)
    parser.add_argument("--seeds", type=int, default=2, help="number of seeds (from --first)")
    parser.add_argument("--first", type=int, default=0, help="first seed")
    parser.add_argument("--duration", type=float, default=60.0, help="simulated s per match")
    parser.add_argument("--opponent", default="baseline", help="the other team")
    parser.add_argument("--out", default="role-flips-out", help="output folder")
    args = parser.parse_args(argv)
    if args.seeds < 1 or not args.duration > 0:
        parser.error("--seeds must be >= 1 and --duration > 0 seconds")
    print(f"| seed | {TEAM} plays | {TEAM}: changes / robot / min (in play) | "
          f"{args.opponent}: (in play) |")
    print("|---:|:---|---:|---:|")
    rows = tournament.play(range(args.first, args.first + args.seeds), args.duration,
                           Path(args.out), args.opponent, progress=lambda line: None)
    for r in rows:
        print(f"| {r['seed']} | {r['we_play']} | {r['role_changes_per_min']:.1f} "
              f"({r['role_changes_in_play_per_min']:.1f}) | "
              f"{r['opponent_role_changes_per_min']:.1f} "
              f"({r['opponent_role_changes_in_play_per_min']:.1f}) |")
    mean = [sum(r[key] for r in rows) / len(rows)
            for key in ("role_changes_per_min", "role_changes_in_play_per_min")]
    print(f"\n{TEAM}: {mean[0]:.1f} role changes per robot per minute ({mean[1]:.1f} in play), "
          f"mean of {len(rows)} matches")
    return 0


if __name__ == "__main__":
    sys.exit(main())
