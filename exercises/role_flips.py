# GENERATED from solutions/role_flips.py by `kickoff exercises`: do not edit; edit solutions/role_flips.py and regenerate.
"""How often the robots change roles in a match: count the ``(role ...)`` announcements.

Every client says ``(role OwnNum RoleID)`` to its teammates whenever its role or the game
state changes (:mod:`framework.client.engine`); the server relays each one. This module plays
a match (``kickoff match``: simulator, server, one client process per robot, lockstep) with a
server core that also writes those announcements down, and counts, for each team, how often a
robot's role symbol changed: in all, and when it changed in "In play" (where the role table
decides; outside it the rank alone does).

Run from the repository: ``python -m solutions.role_flips --seeds 2 --duration 60`` plays each
seed twice (this team blue, then yellow) against the baseline and prints, per match, the role
changes per robot per minute of this team and of the other one.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from dataclasses import dataclass, field
from pathlib import Path

import framework.grading.match as match_module
from framework.client.engine import decode_role_id
from framework.grading.match import MatchConfig, MatchResult, play_match
from framework.protocol import messages as msg
from framework.server.core import ServerCore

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


class _CountingCore(ServerCore):
    """The unchanged server core, writing down the ``(role ...)`` messages it relays."""

    record: RoleChanges | None = None

    def _on_say(self, session, say, now):
        inner = say.message
        if self.record is not None and isinstance(inner, msg.Role) and \
                inner.sender == session.number:
            symbol = decode_role_id(inner.role_id) or "?"
            self.record.says.append((session.team.value, session.number, symbol,
                                     (inner.role_id >> 12) & 0xF))
        return super()._on_say(session, say, now)


@contextlib.contextmanager
def _counting(record: RoleChanges):
    """While inside, matches of :func:`framework.grading.match.play_match` run on a server core
    that writes the role announcements into ``record`` (the match runner builds its core by
    the name ``ServerCore`` of its module; we lend it ours for the one match)."""
    original = match_module.ServerCore

    def make(*args, **kwargs):
        core = _CountingCore(*args, **kwargs)
        core.record = record
        return core

    match_module.ServerCore = make
    try:
        yield record
    finally:
        match_module.ServerCore = original


def play_counting_roles(config: MatchConfig, out_dir: str | Path | None = None
                        ) -> tuple[MatchResult, RoleChanges]:
    """Play one match (as :func:`~framework.grading.match.play_match`) and count its roles."""
    record = RoleChanges()
    with _counting(record):
        result = play_match(config, out_dir)
    return result, record


def main(argv: list[str] | None = None) -> int:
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
    totals = []
    for seed in range(args.first, args.first + args.seeds):
        for ours in ("blue", "yellow"):
            theirs = "yellow" if ours == "blue" else "blue"
            blue, yellow = (TEAM, args.opponent) if ours == "blue" else (args.opponent, TEAM)
            result, record = play_counting_roles(
                MatchConfig(blue, yellow, seed=seed, duration_s=args.duration),
                Path(args.out) / f"seed{seed}-{ours}")
            minutes = result.simulated_s / 60.0
            mine = (record.per_robot_per_minute(ours, minutes),
                    record.per_robot_per_minute(ours, minutes, in_play_only=True))
            other = (record.per_robot_per_minute(theirs, minutes),
                     record.per_robot_per_minute(theirs, minutes, in_play_only=True))
            totals.append(mine)
            print(f"| {seed} | {ours} | {mine[0]:.1f} ({mine[1]:.1f}) | {other[0]:.1f} "
                  f"({other[1]:.1f}) |", flush=True)
    mean = [sum(t[k] for t in totals) / len(totals) for k in (0, 1)]
    print(f"\n{TEAM}: {mean[0]:.1f} role changes per robot per minute ({mean[1]:.1f} in play), "
          f"mean of {len(totals)} matches")
    return 0


if __name__ == "__main__":
    sys.exit(main())
