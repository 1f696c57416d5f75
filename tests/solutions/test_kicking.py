"""Reflective kick (section 6.2, Eq. 15) against numbers obtained without solutions.kicking."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from solutions.kicking import plain_kick, reflect_ball, reflective_kick_pose, solve_reflective_kick
from solutions.paper_parameters import reflective_kick_parameters

E1, E2, A = 0.65, 0.34, 2.0  # the paper's values, typed in again on purpose
LIMIT = math.radians(85.0)


def eq15_tan_residual(theta, phi, v):
    """Eq. 15 exactly as printed: tan(phi - theta) - e1 v sin(theta) / (e2 v cos(theta) + a)."""
    return math.tan(phi - theta) - E1 * v * math.sin(theta) / (E2 * v * math.cos(theta) + A)


def eq15_cross_multiplied(theta, phi, v):
    """Eq. 15 multiplied out by cos(phi - theta) and the denominator, for the bracketing solver.

    The two forms agree only where cos(phi - theta) > 0; :func:`bracket` keeps to that interval.
    """
    return (math.sin(phi - theta) * (E2 * v * math.cos(theta) + A)
            - math.cos(phi - theta) * E1 * v * math.sin(theta))


def bracket(phi):
    """theta in [-85 deg, 85 deg] with |phi - theta| < pi/2, or None when that is empty."""
    low, high = max(-LIMIT, phi - math.pi / 2 + 1e-9), min(LIMIT, phi + math.pi / 2 - 1e-9)
    return (low, high) if low < high else None


def has_root(phi, v):
    interval = bracket(phi)
    if interval is None:
        return False
    low, high = (eq15_cross_multiplied(t, phi, v) for t in interval)
    return low * high <= 0


def test_parameters_are_the_papers():
    p = reflective_kick_parameters()
    assert (p.tangential_restitution, p.normal_restitution, p.kick_speed_mps) == (E1, E2, A)


def test_hand_computed_case_theta_30_degrees_at_2_mps():
    # theta = 30 deg, v = 2 m/s: N = 0.65 * 2 * sin 30 = 0.65; D = 0.34 * 2 * cos 30 + 2 = 2.58890;
    # phi - theta = atan(0.65 / 2.58890) = atan(0.251072) = 14.0940 deg, so phi = 44.0940 deg.
    phi = math.radians(30.0) + math.atan(0.65 / (0.34 * 2 * math.sqrt(3) / 2 + 2))
    assert math.degrees(phi) == pytest.approx(44.0940, abs=1e-4)
    solution = solve_reflective_kick(phi, 2.0)
    assert solution.converged
    assert math.degrees(solution.theta_rad) == pytest.approx(30.0, abs=1e-9)


def test_zero_incoming_speed_faces_the_target():
    for phi in (-1.2, -0.3, 0.0, 0.7, 1.4):
        solution = solve_reflective_kick(phi, 0.0)
        assert solution.converged
        assert solution.theta_rad == pytest.approx(phi, abs=1e-12)


def test_straight_back_needs_no_turn():
    solution = solve_reflective_kick(0.0, 3.0)
    assert solution.converged and solution.theta_rad == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("v", [0.5, 1.0, 2.0, 4.0, 6.0, 8.0])
def test_matches_bracketing_solver_and_eq15_to_1e_9_on_a_grid(v):
    solved = 0
    for phi in np.linspace(-2.5, 2.5, 41):
        solution = solve_reflective_kick(float(phi), v)
        exists = has_root(phi, v)
        assert solution.converged == exists, (phi, v)
        if not exists:
            continue
        reference = brentq(eq15_cross_multiplied, *bracket(phi), args=(phi, v), xtol=1e-15)
        assert solution.theta_rad == pytest.approx(reference, abs=1e-10)
        assert abs(eq15_tan_residual(solution.theta_rad, phi, v)) < 1e-9
        solved += 1
    assert solved >= 25  # most of the grid has a solution; the failure branch is not the norm


@settings(max_examples=300, deadline=None)
@given(st.floats(-2.8, 2.8), st.floats(0.0, 10.0))
def test_eq15_holds_to_1e_9_wherever_newton_reports_convergence(phi, v):
    solution = solve_reflective_kick(phi, v)
    if solution.converged:
        assert abs(solution.theta_rad) <= LIMIT
        assert abs(eq15_tan_residual(solution.theta_rad, phi, v)) < 1e-9
    else:
        assert not has_root(phi, v)
        assert solution.reason


@pytest.mark.parametrize("phi, v", [(0.4, 1.0), (1.1, 3.0), (1.6, 5.0)])
def test_mirror_symmetry(phi, v):
    assert (solve_reflective_kick(-phi, v).theta_rad
            == pytest.approx(-solve_reflective_kick(phi, v).theta_rad, abs=1e-12))


def test_kicking_straight_on_cannot_be_done():
    # phi = pi: keep the ball going the way it goes; the front would have to face away from it
    solution = solve_reflective_kick(math.pi - 0.01, 2.0)
    assert not solution.converged
    assert abs(solution.theta_rad) == pytest.approx(LIMIT)
    assert "too far round" in solution.reason


@pytest.mark.parametrize("phi", [math.pi, -math.pi, 3 * math.pi])
def test_phi_of_exactly_pi_is_wrapped_to_pi_and_falls_back_to_the_positive_edge(phi):
    # Angles wrap into (-pi, pi] (framework.student.wrap_angle), so -pi and 3 pi are pi. With
    # phi = pi the residual at theta = +85 deg is 1.4835 + atan2(0.65 * 2 sin 85 deg,
    # 0.34 * 2 cos 85 deg + 2) - pi = 1.4835 + 0.5614 - 3.1416 = -1.097 < 0: no root, and the
    # nearest edge is +85 deg.
    solution = solve_reflective_kick(phi, 2.0)
    assert not solution.converged
    assert solution.theta_rad == pytest.approx(LIMIT)
    assert "phi = 3.142 rad" in solution.reason


def test_a_still_ball_kicked_towards_minus_x_faces_pi_not_minus_pi():
    # Target straight behind along -x: out_angle = atan2(0, -1) = pi; the heading stays pi.
    pose = reflective_kick_pose((1.0, 0.0), (0.0, 0.0), (-2.0, 0.0))
    assert pose.heading_rad == math.pi
    assert pose.position == pytest.approx((1.0965, 0.0), abs=1e-12)  # 75 mm + 21.5 mm behind


def test_too_few_iterations_reports_non_convergence():
    params = dataclasses.replace(reflective_kick_parameters(), max_iterations=1)
    solution = solve_reflective_kick(1.2, 6.0, params)
    assert not solution.converged and "did not converge" in solution.reason


def test_bad_inputs_are_refused_with_the_name():
    with pytest.raises(ValueError, match="speed_mps"):
        solve_reflective_kick(0.3, -1.0)
    with pytest.raises(ValueError, match="phi_rad"):
        solve_reflective_kick(float("nan"), 1.0)


def test_forward_model_by_hand():
    # robot faces +x, ball comes in along -x at 3 m/s with 1 m/s along +y:
    # into face u.n = -3 -> normal out = 0.34 * 3 + 2 = 3.02; along face u.t = 1 -> 0.65
    out = reflect_ball((-3.0, 1.0), 0.0)
    assert out == pytest.approx((3.02, 0.65))
    assert reflect_ball((1.0, 0.0), 0.0) is None  # moving away from the kicker: no bounce
    assert plain_kick(math.pi / 2) == pytest.approx((0.0, 2.0))


@settings(max_examples=200, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(0.2, 8.0), st.floats(-1.2, 1.2))
@example(0.2, 0.21875, -0.2)  # leaves along -x: exactly pi one way, -pi the other
def test_solved_heading_sends_the_ball_at_phi_through_the_forward_model(incoming, v, phi):
    solution = solve_reflective_kick(phi, v)
    if not solution.converged:
        return
    reference = incoming + math.pi  # r points against the ball's velocity
    out = reflect_ball((v * math.cos(incoming), v * math.sin(incoming)),
                       reference + solution.theta_rad)
    expected = reference + phi
    # The difference of the directions, the short way round: a ball leaving along -x may come
    # out as pi or as -pi (incoming 0.2 rad, phi -0.2 rad: expected exactly pi).
    miss = math.remainder(math.atan2(out[1], out[0]) - expected, math.tau)
    assert miss == pytest.approx(0.0, abs=1e-9)


def test_pose_puts_the_kicker_behind_the_ball_facing_theta():
    # ball comes from the +y side straight down (-y) at 2 m/s, target to the right (+x)
    pose = reflective_kick_pose((0.0, 0.0), (0.0, -2.0), (3.0, 0.0))
    # r = +y (angle pi/2); target at angle 0, so phi = -pi/2; theta from Eq. 15 in (-pi/2, 0)
    theta = pose.solution.theta_rad
    assert -math.pi / 2 < theta < 0
    assert pose.heading_rad == pytest.approx(math.pi / 2 + theta)
    distance = math.dist(pose.position, (0.0, 0.0))
    assert distance == pytest.approx(0.0965)
    # the centre is behind the ball: the ball lies straight ahead along the heading
    assert math.atan2(-pose.position[1], -pose.position[0]) == pytest.approx(pose.heading_rad)
    out = reflect_ball((0.0, -2.0), pose.heading_rad)
    assert math.atan2(out[1], out[0]) == pytest.approx(0.0, abs=1e-9)


def test_pose_for_a_still_ball_faces_the_target():
    pose = reflective_kick_pose((1.0, 1.0), (0.0, 0.0), (1.0, 3.0))
    assert pose.heading_rad == pytest.approx(math.pi / 2)
    with pytest.raises(ValueError, match="contact point"):
        reflective_kick_pose((1.0, 1.0), (0.0, 0.0), (1.0, 1.0))
