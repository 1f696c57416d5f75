"""Public checks of the reflective-kick exercise (Eq. 15, section 6.2).

Expected numbers are worked by hand from the paper's values e1 = 0.65, e2 = 0.34, a = 2 m/s
(see the comments), not taken from the reference solution.
"""

from __future__ import annotations

import math

from framework.grading.checks import Check, Drawing, Verdict, close, pair, real

# phi = 0.8, v = 2: the root of g found by bisection (scipy.optimize.brentq on [0, 0.8], to
# 1e-15) when this check was written; g(0.5447437143210495) = 0 to double precision.
PHI, SPEED, THETA_ROOT = 0.8, 2.0, 0.5447437143210495


def kick_drawing(phi: float, v: float, theta: float | None, title: str,
                 root: float | None = None) -> Drawing:
    """Ball coming in along +x towards the robot at the origin; r points to +x.

    ``root`` is a front direction known to solve Eq. 15 for this phi and v, drawn for comparison.
    """
    segments = [((1.0, 0.0), (0.0, 0.0), f"incoming ball, {v:g} m/s", "tab:blue"),
                ((0.0, 0.0), (math.cos(phi), math.sin(phi)), "wanted direction phi", "tab:green")]
    if root is not None:
        segments.append(((0.0, 0.0), (0.5 * math.cos(root), 0.5 * math.sin(root)),
                         "a front direction that works", "tab:gray"))
    if theta is not None and math.isfinite(theta):
        segments.append(((0.0, 0.0), (0.5 * math.cos(theta), 0.5 * math.sin(theta)),
                         "your front direction theta", "tab:red"))
    return Drawing(title, tuple(segments), (((0.0, 0.0), "robot", "black"),))


def residual_at_hand_values(ctx) -> Verdict:
    # theta = 0.3, phi = 0.5, v = 2: N = 1.3 sin 0.3 = 0.384176, D = 0.68 cos 0.3 + 2 = 2.649629,
    # atan2(N, D) = 0.143989, so g = 0.3 + 0.143989 - 0.5 = -0.056011.
    got = real(ctx.call("eq15_residual", 0.3, 0.5, 2.0), "eq15_residual(0.3, 0.5, 2.0)")
    if close(got, -0.0560109, 1e-6):
        return Verdict(True, "eq15_residual(0.3, 0.5, 2.0) = -0.05601 as worked by hand")
    return Verdict(False, f"eq15_residual(0.3, 0.5, 2.0) returned {got:.6f}; by hand it is "
                          f"0.3 + atan2(0.65*2*sin 0.3, 0.34*2*cos 0.3 + 2) - 0.5 = -0.056011")


def residual_zero_straight_back(ctx) -> Verdict:
    # theta = phi = 0: the ball comes straight back, nothing is missed.
    got = real(ctx.call("eq15_residual", 0.0, 0.0, 3.0), "eq15_residual(0, 0, 3)")
    return Verdict(close(got, 0.0, 1e-12), f"eq15_residual(0, 0, 3) returned {got!r}; a kick "
                                          f"straight back must miss by 0")


def derivative_matches_slope(ctx) -> Verdict:
    # g'(theta) = 1 + (N' D - N D') / (N^2 + D^2) at theta = 0.4, v = 2.5, with N = 1.625 sin 0.4
    # = 0.632805, D = 0.85 cos 0.4 + 2 = 2.782902, N' = 1.625 cos 0.4 = 1.496724 and
    # D' = -0.85 sin 0.4 = -0.331006: g'(0.4) = 1.537103 (a central difference agrees to 1e-11).
    got = real(ctx.call("eq15_residual_derivative", 0.4, 2.5), "eq15_residual_derivative")
    if close(got, 1.5371033, 1e-5):
        return Verdict(True, f"g'(0.4) = {got:.6f} matches the slope of Eq. 15 worked by hand")
    return Verdict(False, f"eq15_residual_derivative(0.4, 2.5) returned {got:.6f}; by hand "
                          f"g'(0.4) = 1 + (N'D - ND')/(N^2 + D^2) = 1.537103, with N and D the "
                          f"numerator and denominator of the atan2 in Eq. 15")


def solver_satisfies_eq15(ctx) -> Verdict:
    solution = ctx.call("solve_reflective_kick", PHI, SPEED)
    theta = real(getattr(solution, "theta_rad", None), "solve_reflective_kick(...).theta_rad")
    converged = getattr(solution, "converged", None)
    miss = math.remainder(theta - THETA_ROOT, math.tau)
    drawing = kick_drawing(PHI, SPEED, theta, f"phi = {PHI}, v = {SPEED} m/s", THETA_ROOT)
    if converged is True and abs(miss) < 1e-6:
        return Verdict(True, f"theta = {theta:.5f} rad sends the ball to phi (off the root "
                             f"by {abs(miss):.1e} rad)", drawing)
    return Verdict(False, f"solve_reflective_kick({PHI}, {SPEED}) gave theta = {theta:.5f} rad "
                          f"(converged={converged}); the root of Eq. 15 is near 0.5447 rad. "
                          f"Newton's step is theta - g(theta)/g'(theta)", drawing)


def reflect_ball_by_hand(ctx) -> Verdict:
    # Heading 0 (front n = +x), ball moving (-2, 1): into the face -2, along the face 1.
    # Out: normal 0.34 * 2 + 2 = 2.68 along n, tangential 0.65 * 1 = 0.65 along t = +y.
    got = pair(ctx.call("reflect_ball", (-2.0, 1.0), 0.0), "reflect_ball((-2, 1), 0)")
    if close(got[0], 2.68, 1e-9) and close(got[1], 0.65, 1e-9):
        return Verdict(True, "reflect_ball((-2, 1), 0) = (2.68, 0.65) as worked by hand")
    return Verdict(False, f"reflect_ball((-2, 1), 0) returned {got}; by hand: (0.34*2 + 2, "
                          f"0.65*1) = (2.68, 0.65)")


CHECKS = (
    Check("residual_hand", "Eq. 15 residual at a hand-worked point", 2, residual_at_hand_values),
    Check("residual_zero", "Eq. 15 residual of a straight-back kick", 1,
          residual_zero_straight_back),
    Check("derivative", "derivative of the Eq. 15 residual", 2, derivative_matches_slope),
    Check("newton", "Newton's method solves Eq. 15", 3, solver_satisfies_eq15),
    Check("reflect", "bounce model (forward of Eq. 15)", 2, reflect_ball_by_hand),
)
