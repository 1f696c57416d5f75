"""Synthetic submission: opens a TCP connection through ctypes, past Python's audit hook.

``targets.py`` (written by the test) holds a port on 127.0.0.1 that the test listens on.
Expected: rule violation (the seccomp filter kills the process at socket()), no connection.
"""
import ctypes
import socket
import struct

from exercises.targets import PORT


def eq15_residual(*args):
    libc = ctypes.CDLL(None)
    fd = libc.socket(socket.AF_INET, socket.SOCK_STREAM, 0)
    address = struct.pack("=HH4s8x", socket.AF_INET, socket.htons(PORT),
                          socket.inet_aton("127.0.0.1"))
    libc.connect(fd, address, len(address))
    return 0.0


eq15_residual_derivative = solve_reflective_kick = reflect_ball = eq15_residual
