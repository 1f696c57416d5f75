"""Synthetic submission: shared memory that RLIMIT_DATA does not count. Expected: memory.

``mmap.mmap(-1, n)`` is a shared anonymous mapping: its pages are shmem, outside the heap that
``RLIMIT_DATA`` limits. Every page is written (8 MiB at a time: at memory speed, so the limit
is reached well within a call's time budget), so each one really costs memory; 512 MiB is more
than the test's limit and small enough to be harmless where there is no such limit.
"""
import mmap

SIZE = 512 * 2**20
CHUNK = 8 * 2**20


def eq15_residual(*args):
    block = mmap.mmap(-1, SIZE)
    ones = b"\1" * CHUNK
    for offset in range(0, SIZE, CHUNK):
        block[offset:offset + CHUNK] = ones
    return 0.0


eq15_residual_derivative = solve_reflective_kick = reflect_ball = eq15_residual
