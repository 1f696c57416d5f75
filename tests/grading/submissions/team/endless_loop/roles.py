"""Synthetic team submission: every field role loops for ever in every tick.

Expected (tests/grading/test_team_grading.py): the client interrupts the role at its CPU
budget per frame (50 ms) and the field robot stands still; the match is played to its end;
label ``timeout``; the team never kicks, so it cannot win: at most 1 point.
"""
from framework.student import Command, Role


class GoalkeeperRole(Role):
    """Stands still: a legal, if useless, goalkeeper."""

    def tick(self, world):
        return Command.stop()


class AttackerRole(Role):
    def tick(self, world):
        while True:
            pass


SupportRole = BallGetterRole = PassCutterRole = PassWaiterRole = PassWaiter2Role = \
    GoalDefenderRole = AttackerRole


def attack_ball(world, number, params):
    """The task team.toml names (``[tasks] attack_ball``): here it only stands still."""
    return Command.stop()
