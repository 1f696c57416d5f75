"""Synthetic team submission: every field role raises an exception in every tick.

Expected (tests/grading/test_team_grading.py): the match is played to its end; the client
catches the exception every frame and the field robot stands still; label ``crash``, the
exception named in the reason; the team never kicks, so it cannot win: at most 1 point.
"""
from framework.student import Command, Role


class GoalkeeperRole(Role):
    """Stands still: a legal, if useless, goalkeeper."""

    def tick(self, world):
        return Command.stop()


class AttackerRole(Role):
    def tick(self, world):
        return 1 / 0    # ZeroDivisionError, every frame


SupportRole = BallGetterRole = PassCutterRole = PassWaiterRole = PassWaiter2Role = \
    GoalDefenderRole = AttackerRole


def attack_ball(world, number, params):
    """The task team.toml names (``[tasks] attack_ball``): here it only stands still."""
    return Command.stop()
