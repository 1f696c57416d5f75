"""Synthetic team submission: every field role calls sys.exit in its first tick.

Expected (tests/grading/test_team_grading.py): the client does not end; the field robot stands
still; the match is played to its end; label ``rule violation``, ``sys.exit(3)`` named in the
reason; the team never kicks, so it cannot win: at most 1 point.
"""
import sys

from framework.student import Command, Role


class GoalkeeperRole(Role):
    """Stands still: a legal, if useless, goalkeeper."""

    def tick(self, world):
        return Command.stop()


class AttackerRole(Role):
    def tick(self, world):
        sys.exit(3)


SupportRole = BallGetterRole = PassCutterRole = PassWaiterRole = PassWaiter2Role = \
    GoalDefenderRole = AttackerRole


def attack_ball(world, number, params):
    """The task team.toml names (``[tasks] attack_ball``): here it only stands still."""
    return Command.stop()
