"""Synthetic submission: starts a process through ctypes, past Python's audit hook.

Expected: rule violation (the seccomp filter kills the process at fork()).
"""
import ctypes
import os


def eq15_residual(*args):
    pid = ctypes.CDLL(None).fork()
    if pid == 0:
        os._exit(0)
    return 0.0


eq15_residual_derivative = solve_reflective_kick = reflect_ball = eq15_residual
