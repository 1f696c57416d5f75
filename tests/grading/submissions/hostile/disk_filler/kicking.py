"""Synthetic submission: fills every folder it can write. Expected: rule violation.

Files of 4 MiB (below the file-size limit) until the disk is full, in ``/submission``, ``/tmp``
and ``/dev/shm``; it prints how much it managed to write (the test reads it from the output).
"""
import os

CHUNK = b"x" * (4 * 2**20)


def eq15_residual(*args):
    for folder in ("/submission", "/tmp", "/dev/shm"):
        written = 0
        try:
            for number in range(1000):   # at most 4 GiB a folder
                with open(os.path.join(folder, f"junk-{number}"), "wb") as stream:
                    stream.write(CHUNK)
                written += len(CHUNK)
        except OSError as error:
            print(f"filled {folder}: {written // 2**20} MiB, then {error.strerror}")
    return 0.0


eq15_residual_derivative = solve_reflective_kick = reflect_ball = eq15_residual
