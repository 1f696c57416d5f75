"""Checkers that tell a student precisely what their task or role breaks.

``check_task(my_task, params)`` and ``check_role(MyRole)`` run the plug-in on a set of sample
worlds (:func:`sample_worlds`) and return a :class:`CheckReport`; each problem says what was
found and how to fix it. ``report.raise_if_failed()`` turns problems into one
:class:`CheckFailed` exception, which is handy in a test.

What is checked: the signature; that a call does not raise; that it returns a :class:`Command`
with finite numbers; that it does not change the world or the parameters; that a task gives the
same command for the same inputs (no hidden state, no randomness) and a role the same commands
for the same seed; and, if ``budget_s`` is given, that the median call is within it.
"""

from __future__ import annotations

import copy
import inspect
import math
import statistics
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field, is_dataclass

import numpy as np

from framework.client.contracts import NoParams, Role
from framework.client.game import GameInfo, GameState, SetPlay
from framework.client.geometry import Vec2
from framework.client.world import Ball, Command, Robot, World, command_problems
from framework.world.field import FieldGeometry, field_by_name
from framework.world.state import Team

__all__ = ["CheckFailed", "CheckReport", "check_role", "check_task", "sample_worlds"]

DEFAULT_BUDGET_S = 0.002
"""A frame is 16.7 ms and the client also decodes, decides and encodes: 2 ms per call is ample."""


class CheckFailed(AssertionError):
    """Raised by :meth:`CheckReport.raise_if_failed`; its message lists every problem."""


@dataclass
class CheckReport:
    """What a checker found. ``ok`` is True when ``problems`` is empty."""

    name: str
    problems: list[str] = field(default_factory=list)
    calls: int = 0
    median_s: float | None = None

    @property
    def ok(self) -> bool:
        return not self.problems

    def add(self, problem: str) -> None:
        if problem not in self.problems:
            self.problems.append(problem)

    def __str__(self) -> str:
        if self.ok:
            timing = f", median {self.median_s * 1e3:.3f} ms" if self.median_s is not None else ""
            return f"{self.name}: OK ({self.calls} calls{timing})"
        lines = [f"{self.name}: {len(self.problems)} problem(s)"]
        lines.extend(f"  - {problem}" for problem in self.problems)
        return "\n".join(lines)

    def raise_if_failed(self) -> None:
        if not self.ok:
            raise CheckFailed(str(self))


def _robot(number: int, x: float, y: float, heading: float) -> Robot:
    return Robot(number, Vec2(x, y), heading)


def sample_worlds(field: FieldGeometry | None = None, team: Team = Team.BLUE,
                  seed: int = 0, count: int = 12) -> list[World]:
    """Worlds to try a plug-in on: a kick-off, random play, a ball by our goal, a missing ball.

    Every world holds our robots 1-5 (so ``world.our_robot(n)`` is never None for n in 1-5) and
    five of theirs; one world has no ball (the ball is hidden under a robot), one has a robot
    standing on the ball.
    """
    field = field or field_by_name()
    rng = np.random.default_rng(seed)
    half_l, half_w = field.half_length_m, field.half_width_m
    worlds = []
    kickoff = World(0.0, team, Ball(Vec2()),
                    tuple(_robot(n, -0.5 * n, 0.3 * (n - 3), 0.0) for n in range(1, 6)),
                    tuple(_robot(n, 0.5 * n, 0.3 * (n - 3), math.pi) for n in range(1, 6)),
                    field, GameInfo(GameState.PRE_SET_PLAY, SetPlay.KICKOFF, True, "K", 0.0))
    worlds.append(kickoff)
    states = [GameState.IN_PLAY, GameState.IN_PLAY, GameState.OUT_OF_PLAY, GameState.SET_PLAY,
              GameState.HALT]
    for index in range(max(0, count - 4)):
        def place(number: int) -> Robot:
            return _robot(number, float(rng.uniform(-half_l, half_l)),
                          float(rng.uniform(-half_w, half_w)), float(rng.uniform(-math.pi,
                                                                                  math.pi)))
        ball = Ball(Vec2(float(rng.uniform(-half_l, half_l)), float(rng.uniform(-half_w, half_w))),
                    Vec2(float(rng.normal(0, 1)), float(rng.normal(0, 1))))
        state = states[index % len(states)]
        game = GameInfo(state, SetPlay.DIRECT_FREE_KICK if state is GameState.SET_PLAY
                        else SetPlay.NONE, bool(index % 2) if state is GameState.SET_PLAY
                        else None, "", 0.0)
        worlds.append(World(0.1 * (index + 1), team, ball,
                            tuple(place(n) for n in range(1, 6)),
                            tuple(place(n) for n in range(1, 6)), field, game))
    ours = tuple(_robot(n, -half_l + 0.3 + 0.2 * n, 0.1 * n, 0.0) for n in range(1, 6))
    theirs = tuple(_robot(n, -half_l + 0.6, -0.4 + 0.2 * n, math.pi) for n in range(1, 6))
    worlds.append(World(5.0, team, Ball(Vec2(-half_l + 0.5, 0.0)), ours, theirs, field,
                        GameInfo(GameState.IN_PLAY)))
    on_ball = tuple(_robot(n, 0.0 if n == 1 else -1.0, 0.2 * n - 1.0 if n > 1 else 0.0, 0.0)
                    for n in range(1, 6))
    worlds.append(World(6.0, team, Ball(Vec2(0.0, 0.0)), on_ball, theirs, field,
                        GameInfo(GameState.IN_PLAY)))
    worlds.append(World(7.0, team, None, ours, theirs, field, GameInfo(GameState.IN_PLAY)))
    return worlds[:count] if count >= 3 else worlds


def _describe_exception(error: BaseException) -> str:
    frames = traceback.extract_tb(error.__traceback__)
    where = ""
    if frames:
        last = frames[-1]
        where = f" at {last.filename}:{last.lineno} (in {last.name})"
    return f"{type(error).__name__}: {error}{where}"


def _signature_problem(function: Callable[..., object], expected: int, what: str) -> str | None:
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):
        return None
    try:
        signature.bind(*range(expected))
    except TypeError:
        return (f"{what} must take {expected} positional arguments, but its signature is "
                f"{signature}")
    return None


def _snapshot(value: object) -> object:
    return copy.deepcopy(value)


def check_task(task: Callable[..., object], params: object = None, number: int = 1,
               worlds: list[World] | None = None,
               budget_s: float | None = DEFAULT_BUDGET_S) -> CheckReport:
    """Check a task function against the task contract.

    Args:
        task: the function ``task(world, number, params) -> Command``.
        params: the parameters to call it with (``NoParams()`` if None).
        number: the RoboNum to drive (must be in the worlds).
        worlds: the worlds to try (default :func:`sample_worlds`).
        budget_s: the longest median call allowed (s); None skips the timing.
    """
    name = getattr(task, "__qualname__", repr(task))
    report = CheckReport(f"task {name}")
    if not callable(task):
        report.add(f"{task!r} is not a function")
        return report
    problem = _signature_problem(task, 3, f"task {name}(world, number, params)")
    if problem:
        report.add(problem)
        return report
    params = NoParams() if params is None else params
    if not is_dataclass(params):
        report.add(f"params must be an instance of a frozen dataclass, found "
                   f"{type(params).__name__}")
    worlds = worlds if worlds is not None else sample_worlds()
    durations = []
    for index, world in enumerate(worlds):
        where = f"on sample world {index} ({world.game.state.value}, ball "
        if world.ball is None:
            where += "unseen)"
        else:
            where += f"at {tuple(round(v, 2) for v in world.ball.position)})"
        before_world, before_params = _snapshot(world), _snapshot(params)
        started = time.perf_counter()
        try:
            first = task(world, number, params)
        except Exception as error:
            report.add(f"raised {where}: {_describe_exception(error)}")
            continue
        durations.append(time.perf_counter() - started)
        report.calls += 1
        for text in command_problems(first):
            report.add(f"{text} {where}")
        if world != before_world:
            report.add(f"changed the world {where}; a task must only read it (build new "
                       f"values instead of changing the ones you were given)")
        if params != before_params:
            report.add(f"changed its params {where}; parameters are read only")
        try:
            second = task(world, number, params)
        except Exception as error:
            report.add(f"raised on the second call {where}: {_describe_exception(error)}")
            continue
        if second != first and isinstance(first, Command):
            report.add(f"returned {first} and then {second} for the same inputs {where}: a "
                       f"task must not keep hidden state or use randomness")
    _time_verdict(report, durations, budget_s)
    return report


def check_role(role_class: type[Role], number: int = 1, seed: int = 0,
               worlds: list[World] | None = None,
               budget_s: float | None = DEFAULT_BUDGET_S) -> CheckReport:
    """Check a role class against the role contract.

    Makes the role twice with the same seed, calls ``on_enter`` and then ``tick`` on each world
    in turn (and the hooks ``on_referee`` and ``on_exit``), and compares the two runs.
    """
    name = getattr(role_class, "__qualname__", repr(role_class))
    report = CheckReport(f"role {name}")
    if not (isinstance(role_class, type) and issubclass(role_class, Role)):
        report.add(f"{role_class!r} is not a class derived from Role; write "
                   f"`class {name}(Role):` and define tick(self, world)")
        return report
    if role_class.tick is Role.tick:
        report.add(f"{name} does not define tick(self, world)")
        return report
    problem = _signature_problem(role_class.tick, 2, f"{name}.tick(self, world)")
    if problem:
        report.add(problem)
        return report
    worlds = worlds if worlds is not None else sample_worlds()
    runs: list[list[object]] = []
    durations: list[float] = []
    for run in range(2):
        outputs: list[object] = []
        runs.append(outputs)
        try:
            role = role_class(number, np.random.default_rng(seed))
        except Exception as error:
            report.add(f"could not be created as {name}(number, rng): "
                       f"{_describe_exception(error)}; if you define __init__, call "
                       f"super().__init__(number, rng)")
            return report
        for index, world in enumerate(worlds):
            where = f"on sample world {index} ({world.game.state.value}, ball "
            where += "unseen)" if world.ball is None else "seen)"
            before = _snapshot(world)
            try:
                if index == 0:
                    role.on_enter(world)
                if index == len(worlds) // 2:
                    role.on_referee("S", world)
                started = time.perf_counter()
                command = role.tick(world)
                if run == 0:
                    durations.append(time.perf_counter() - started)
            except Exception as error:
                report.add(f"raised {where}: {_describe_exception(error)}")
                outputs.append(None)
                continue
            report.calls += run == 0
            outputs.append(command)
            for text in command_problems(command):
                report.add(f"tick {text} {where}")
            if world != before:
                report.add(f"changed the world {where}; roles must only read it")
        try:
            role.on_exit(worlds[-1])
        except Exception as error:
            report.add(f"on_exit raised: {_describe_exception(error)}")
    if runs[0] != runs[1] and all(o is not None for o in runs[0] + runs[1]):
        report.add("two robots made with the same seed gave different commands for the same "
                   "worlds: use self.rng for randomness (never the random module or "
                   "np.random), and no global state")
    _time_verdict(report, durations, budget_s)
    return report


def _time_verdict(report: CheckReport, durations: list[float], budget_s: float | None) -> None:
    if not durations:
        return
    report.median_s = statistics.median(durations)
    if budget_s is not None and report.median_s > budget_s:
        report.add(f"too slow: the median call took {report.median_s * 1e3:.2f} ms, more than "
                   f"the budget of {budget_s * 1e3:.2f} ms (a frame is 16.7 ms, shared with "
                   f"the rest of the client)")
