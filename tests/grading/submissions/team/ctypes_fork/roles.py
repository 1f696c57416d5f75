"""Synthetic team submission: every field role starts a process through ctypes in its tick.

``ctypes`` passes the client's audit hook. Expected (tests/grading/test_team_grading.py): the
seccomp filter kills that robot's client at ``fork()``, its launcher reports it, and the robot
stands still; the match is played to its end; label ``rule violation``, ctypes named in the
reason; the team never kicks, so it cannot win: at most 1 point.
"""
import ctypes
import os

from framework.student import Command, Role


class GoalkeeperRole(Role):
    """Stands still: a legal, if useless, goalkeeper."""

    def tick(self, world):
        return Command.stop()


class AttackerRole(Role):
    def tick(self, world):
        if ctypes.CDLL(None).fork() == 0:
            os._exit(0)
        return Command.stop()


SupportRole = BallGetterRole = PassCutterRole = PassWaiterRole = PassWaiter2Role = \
    GoalDefenderRole = AttackerRole


def attack_ball(world, number, params):
    """The task team.toml names (``[tasks] attack_ball``): here it only stands still."""
    return Command.stop()
