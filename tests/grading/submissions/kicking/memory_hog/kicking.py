"""Synthetic submission: allocates until memory runs out. Expected: 0 points, fault memory.

Blocks of 1 GiB, more than the test's limit (512 MiB), so the first one already fails with a
MemoryError before a page is touched: the label does not depend on how fast a busy machine
fills memory (tests/grading/test_escapes.py fills it page by page, shared memory).
"""


def eq15_residual(*args):
    hoard = []
    while True:
        hoard.append(bytearray(2**30))


eq15_residual_derivative = solve_reflective_kick = reflect_ball = eq15_residual
