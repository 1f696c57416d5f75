"""Properties of the physics world itself: callback errors fail loudly, runs are reproducible.

pymunk 7 runs collision callbacks through cffi, which prints an exception raised inside a
callback and carries on ("Exception ignored from cffi callback"). The first test shows that with
plain pymunk; the others check that :class:`sim.physics.PhysicsWorld` turns such an exception into
a failure of ``step`` and refuses to go on, and that two worlds given the same inputs evolve
identically, bit for bit.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pymunk
import pytest

from framework.world.robot import robot_by_name
from sim.physics import PhysicsCallbackError, PhysicsWorld
from sim.physics_config import PhysicsConfig

SIM_CONFIG = PhysicsConfig.from_robot_parameters(robot_by_name())


def test_plain_pymunk_swallows_an_exception_in_a_collision_callback(monkeypatch):
    space = pymunk.Space()
    shapes = []
    for x, kind in ((0.0, 1), (1.5, 2)):
        body = pymunk.Body(1.0, 1.0)
        body.position = (x, 0.0)
        shape = pymunk.Circle(body, 1.0)
        shape.collision_type = kind
        space.add(body, shape)
        shapes.append(shape)
    calls = []

    def boom(arbiter, space, data):
        calls.append(1)
        raise RuntimeError("boom")

    swallowed = []
    monkeypatch.setattr(sys, "unraisablehook", swallowed.append)  # where cffi reports it
    space.on_collision(1, 2, begin=boom)
    space.step(0.01)  # does not raise: this is why PhysicsWorld must catch and re-raise
    assert calls == [1]
    assert [str(report.exc_value) for report in swallowed] == ["boom"]


class _FailingContactWorld(PhysicsWorld):
    """A world whose ball-robot contact handler fails, as a bug in it would."""

    def _ball_robot_contact(self, arbiter, robot):
        raise ZeroDivisionError("bug in the contact handler")


def _ball_into_robot(world: PhysicsWorld) -> None:
    world.place_robot(0, 0, 0.0, 0.0, 0.0)
    world.place_robot(1, 0, 2.5, 1.8, 0.0)
    world.place_ball(0.2, 0.0, -3.0, 0.0)


def test_an_exception_inside_a_callback_fails_the_step_and_breaks_the_world():
    world = _FailingContactWorld("ssl2010", n_per_team=1, config=SIM_CONFIG)
    _ball_into_robot(world)
    with pytest.raises(ZeroDivisionError, match="bug in the contact handler"):
        for _ in range(100):
            world.step(np.zeros((2, 4)))
    with pytest.raises(PhysicsCallbackError, match="create a new PhysicsWorld"):
        world.step(np.zeros((2, 4)))
    # The same scene in a sound world steps through the contact.
    sound = PhysicsWorld("ssl2010", n_per_team=1, config=SIM_CONFIG)
    _ball_into_robot(sound)
    for _ in range(100):
        sound.step(np.zeros((2, 4)))
    assert sound.state().ball_velocity[0] > 0.0  # it bounced off the robot's front


def _scripted_run(seed: int) -> bytes:
    """Five robots a side pushing about, the ball kicked and dribbled; every state as bytes."""
    rng = np.random.default_rng(seed)
    world = PhysicsWorld("ssl2010", config=SIM_CONFIG, seed=seed)
    n = world.n_robots
    for index in range(n):
        team, robot_id = divmod(index, world.n_per_team)
        world.place_robot(team, robot_id, rng.uniform(-2.5, 2.5), rng.uniform(-1.7, 1.7),
                          rng.uniform(-math.pi, math.pi))
    world.place_ball(0.0, 0.0, 4.0, 1.0)
    forces = rng.uniform(-4.0, 4.0, (n, 4))
    chunks = []
    for k in range(1500):
        if k % 50 == 0:
            forces = rng.uniform(-4.0, 4.0, (n, 4))
            robot = int(rng.integers(n))
            world.arm_kick(robot, float(rng.uniform(1.0, 10.0)))
            world.set_dribbler(int(rng.integers(n)), int(rng.integers(4)))
        world.step(forces)
        state = world.state()
        for array in (state.robot_pose, state.robot_velocity, state.ball_position,
                      state.ball_velocity, state.ball_rolling_velocity):
            chunks.append(array.tobytes())
        chunks.append(repr(world.touches).encode())
    return b"".join(chunks)


def test_two_fresh_worlds_with_the_same_inputs_are_identical_bit_for_bit():
    first, second = _scripted_run(5), _scripted_run(5)
    assert first == second
    assert _scripted_run(6) != first  # different inputs do make a difference
