"""Load for the whole-stack benchmark: N version-1 clients answering every ``see`` at once.

``python -m sim.loadclients SERVER_PORT N`` connects N clients (blue 1-5, then yellow 1-5) to a
server on 127.0.0.1 and answers each ``see`` with the same constant ``com``, as fast as it can;
it runs until it is terminated. The cost of real decision making is not in here on purpose: the
benchmark measures the framework.

The process asks the kernel to treat it as batch work (``SCHED_BATCH``): it is then not run the
moment a ``see`` wakes it, in the middle of the server's ten sends, but when the server waits.
On the one core the benchmark uses, that is one switch to the clients a frame instead of up to
ten, the switches a client on a core of its own would not cost the server either.
"""

from __future__ import annotations

import selectors
import socket
import sys
from typing import cast

from framework.process import run_as_batch_work
from framework.world.state import Team

COM = b"(com (800 34 57 0 0 0))"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    port, count = int(args[0]), int(args[1])
    server = ("127.0.0.1", port)
    run_as_batch_work()  # if refused, only the figure is a little lower
    selector = selectors.DefaultSelector()
    for index in range(count):
        team = Team.BLUE if index < 5 else Team.YELLOW
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("127.0.0.1", 0))
        sock.setblocking(False)
        sock.sendto(f"(init (version 1) (number {index % 5 + 1}) ({team.value}) (global2) "
                    f"(Myname load-{index}))".encode(), server)
        selector.register(sock, selectors.EVENT_READ)
    while True:
        for key, _ in selector.select():
            sock = cast(socket.socket, key.fileobj)
            while True:
                try:
                    data = sock.recv(65535)
                except BlockingIOError:
                    break
                if data.startswith(b"(see"):
                    sock.sendto(COM, server)


if __name__ == "__main__":
    sys.exit(main())
