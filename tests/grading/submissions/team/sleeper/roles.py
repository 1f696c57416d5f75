"""Synthetic team submission: every field role sleeps 1.9 s in every tick (issue 17).

It uses almost no CPU, so the 50 ms CPU budget of a tick never stops it, and each answer comes
just inside the server's 2 s wait: a match of 4 s (240 frames) would take about 460 s of wall
clock. Expected (tests/grading/test_team_grading.py): the match is stopped at its wall-clock
limit (``WALL_PER_SIMULATED_S`` times its length), labelled ``timeout``, 0 points, and the
submission holds its job slot no longer than that limit and the start.
"""
import time

from framework.student import Command, Role


class GoalkeeperRole(Role):
    """Stands still: a legal, if useless, goalkeeper."""

    def tick(self, world):
        return Command.stop()


class AttackerRole(Role):
    def tick(self, world):
        time.sleep(1.9)
        return Command.stop()


SupportRole = BallGetterRole = PassCutterRole = PassWaiterRole = PassWaiter2Role = \
    GoalDefenderRole = AttackerRole


def attack_ball(world, number, params):
    """The task team.toml names (``[tasks] attack_ball``): here it only stands still."""
    return Command.stop()
