"""The wall and robot contacts edit Chipmunk's contact point set through pymunk's cffi module
(``pymunk._chipmunk``), not through pymunk's public ``Arbiter.contact_point_set`` (which builds
Python objects first, for every leaning robot every step). These names are pymunk's own, not
its documented API, so this test holds the two ways equal on the installed pymunk: it fails on
an upgrade that changes them, instead of the robots quietly touching walls differently."""

from __future__ import annotations

import pymunk
import pytest

from sim.physics import PhysicsWorld


def _box_on_floor(edit):
    """A box pressed into a static floor; ``edit(arbiter)`` runs in the pre-solve callback.
    Returns the box's velocity after one step and the point set the callback left."""
    space = pymunk.Space()
    space.gravity = (0.0, -9.81)
    floor = pymunk.Segment(space.static_body, (-1.0, 0.0), (1.0, 0.0), 0.0)
    floor.collision_type = 1
    body = pymunk.Body(1.0, pymunk.moment_for_box(1.0, (0.2, 0.2)))
    body.position = (0.0, 0.095)  # 5 mm into the floor: two contact points
    body.velocity = (0.3, -0.5)
    box = pymunk.Poly.create_box(body, (0.2, 0.2))
    box.collision_type = 2
    box.friction = 0.5
    space.add(floor, body, box)
    seen = []

    def pre_solve(arbiter, space, data):
        edit(arbiter)
        points = arbiter.contact_point_set
        seen.append((tuple(points.normal), [(tuple(p.point_a), tuple(p.point_b), p.distance)
                                            for p in points.points]))

    space.on_collision(1, 2, pre_solve=pre_solve)
    space.step(0.002)
    return tuple(body.velocity), body.angular_velocity, seen


def test_editing_the_point_set_in_place_equals_pymunk_s_own_setter():
    normal, a, b = (0.0, 1.0), (0.02, 0.0), (0.02, -0.005)

    def public(arbiter):
        count = len(arbiter.contact_point_set.points)
        point = pymunk.ContactPoint(pymunk.Vec2d(*a), pymunk.Vec2d(*b), 0.0)
        arbiter.contact_point_set = pymunk.ContactPointSet(pymunk.Vec2d(*normal),
                                                           [point] * count)

    def ours(arbiter):
        PhysicsWorld._set_contact(arbiter, *normal, *a, *b)

    fast, slow = _box_on_floor(ours), _box_on_floor(public)
    assert fast == slow
    velocity, omega, seen = fast
    assert seen[0][0] == pytest.approx(normal)
    assert len(seen[0][1]) == 2  # both of Chipmunk's points became the one we gave
    # Chipmunk keeps the points and derives the distance from them: (b - a) . normal
    depth = (b[0] - a[0]) * normal[0] + (b[1] - a[1]) * normal[1]
    assert all(pa == pytest.approx(a) and pb == pytest.approx(b) and d == pytest.approx(depth)
               for pa, pb, d in seen[0][1])
    untouched = _box_on_floor(lambda arbiter: None)
    assert untouched[:2] != fast[:2]  # the edit changed the outcome: the test can fail
