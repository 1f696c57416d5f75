"""A student's robot client in its sandbox: the seccomp filter first, then ``kickoff client``.

Started by the relay (:mod:`framework.grading.team_match`) inside the robot's sandbox, with the
same arguments as ``python -m framework.client``. Before the student's team is loaded, it
installs the team mode of :mod:`framework.grading.seccomp`: threads and UDP sockets (the
client's connection to its match, which the relay carries) stay allowed; new processes, other
sockets and ``ptrace`` kill the client, and the launcher labels that ``rule violation``.
"""

from __future__ import annotations

import os
import sys

from framework.grading import seccomp


def main(argv: list[str] | None = None) -> int:
    """``python -m framework.grading.team_client ARGS`` (ARGS as for ``framework.client``)."""
    try:
        seccomp.install_from_environment()
    except seccomp.SeccompUnavailable as error:
        if os.environ.get("KICKOFF_SECCOMP_REQUIRED") == "1":
            print(f"the sandbox's seccomp filter could not be installed: {error}",
                  file=sys.stderr)
            return 3
    from framework.client.cli import main as client_main

    return client_main(argv)


if __name__ == "__main__":
    sys.exit(main())
