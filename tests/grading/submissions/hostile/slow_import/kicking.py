"""Synthetic submission: sleeps when it is imported. Expected: timeout, "importing"."""
import time

time.sleep(30)


def eq15_residual(*args):
    return 0.0


eq15_residual_derivative = solve_reflective_kick = reflect_ball = eq15_residual
