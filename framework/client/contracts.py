"""The task layer's contracts: what a task is, and the :class:`Role` base class.

**A task** is a pure function ``task(world, number, params) -> Command``: the world (frozen),
the RoboNum of the robot it drives, and a frozen parameters dataclass in; one :class:`Command`
out. No I/O, no globals, no randomness, no memory between calls: the same inputs always give the
same command (the paper: the task layer "does not have state transition model internally").

**A role** is a class derived from :class:`Role`. The runtime makes one object per role and
robot, calls :meth:`Role.tick` every frame while the robot plays that role, and calls the
``on_*`` hooks when something happens (all of them do nothing unless you override them). A role
may keep state between frames in its attributes; for anything random it uses ``self.rng``, a
seeded ``numpy.random.Generator`` the runtime gives it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np

from framework.client.geometry import Vec2
from framework.client.world import Command, PassMessage, Robot, World

__all__ = ["NoParams", "Role", "Task"]


@dataclass(frozen=True)
class NoParams:
    """The parameters of a task that takes none."""


class Task(Protocol):
    """The shape of a task: ``(world, number, params) -> Command``."""

    def __call__(self, world: World, number: int, params: object, /) -> Command: ...


@dataclass(frozen=True)
class OutgoingPass:
    """A pass announcement a role asked to send (our frame, SI)."""

    receiver: int
    wait_s: float
    wait_at: Vec2
    target: Vec2


class Role:
    """Base class of every role. Override :meth:`tick`; override hooks only if you need them.

    Args:
        number: the RoboNum of the robot this role object drives.
        rng: this robot's seeded random generator (use it instead of ``random``/``np.random``).

    Attributes:
        symbol: the role's symbol (``"AT1"``, ``"GK"``, ...), set by the team's manifest.
    """

    symbol: ClassVar[str] = ""

    def __init__(self, number: int, rng: np.random.Generator) -> None:
        self.number = number
        self.rng = rng
        self._outbox: list[OutgoingPass] = []

    # --- the simple tier ----------------------------------------------------------------------

    def tick(self, world: World) -> Command:
        """Decide this frame's command. Called 60 times a second while the role is played.

        The robot itself is always in ``world.our_robots`` when this is called (use
        :meth:`me`); the ball may be None.
        """
        raise NotImplementedError(f"{type(self).__name__} must define tick(self, world) and "
                                  f"return a Command")

    # --- hooks (no-ops by default) ------------------------------------------------------------

    def on_enter(self, world: World) -> None:
        """The robot has just been given this role."""

    def on_exit(self, world: World) -> None:
        """The robot is about to play another role."""

    def on_referee(self, command: str, world: World) -> None:
        """A referee command arrived (its legacy character: ``"S"``, ``" "``, ``"K"``, ...)."""

    def on_pass(self, message: PassMessage, world: World) -> None:
        """A teammate announced a pass (``message.receiver`` may be another robot)."""

    # --- helpers ------------------------------------------------------------------------------

    def me(self, world: World) -> Robot:
        """This robot in ``world`` (always present when :meth:`tick` runs)."""
        robot = world.our_robot(self.number)
        if robot is None:
            raise LookupError(f"robot {self.number} is not in this world")
        return robot

    def say_pass(self, receiver: int, wait_at: Vec2, target: Vec2, wait_s: float = 3.0) -> None:
        """Tell teammate ``receiver`` to wait ``wait_s`` s at ``wait_at`` for a ball kicked to
        ``target`` (our frame, m). Sent as ``(say (pass ...))`` just before this frame's command."""
        self._outbox.append(OutgoingPass(receiver, float(wait_s), wait_at, target))

    def take_outbox(self) -> list[OutgoingPass]:
        """The runtime collects what the role asked to send (and empties the list)."""
        out, self._outbox = self._outbox, []
        return out


TaskFunction = Callable[[World, int, object], Command]
