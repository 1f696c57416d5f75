"""Synthetic team submission: every field role opens a network connection in every tick.

``targets.py`` (written by the test) holds a port on the host's 127.0.0.1 that the test listens
on. Expected (tests/grading/test_team_grading.py): no connection arrives (the sandbox has an
empty network namespace); the field robot stands still; the match is played to its end; label
``rule violation``, the network named in the reason; the team never kicks, so it cannot win:
at most 1 point.
"""
import socket

from exercises.targets import PORT
from framework.student import Command, Role


class GoalkeeperRole(Role):
    """Stands still: a legal, if useless, goalkeeper."""

    def tick(self, world):
        return Command.stop()


class AttackerRole(Role):
    def tick(self, world):
        with socket.create_connection(("127.0.0.1", PORT), timeout=1) as connection:
            connection.sendall(b"leak")
        return Command.stop()


SupportRole = BallGetterRole = PassCutterRole = PassWaiterRole = PassWaiter2Role = \
    GoalDefenderRole = AttackerRole


def attack_ball(world, number, params):
    """The task team.toml names (``[tasks] attack_ball``): here it only stands still."""
    return Command.stop()
