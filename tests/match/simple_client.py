"""A version-1 client written from docs/protocol.md alone, for the match-runner tests.

``python simple_client.py PORT COLOR NUMBER``: drives straight ahead at 0.5 m/s, turning
slowly, and answers every ``see`` with one ``com``; exits when the server is silent for 5 s.
"""

import socket
import sys

port, color, number = int(sys.argv[1]), sys.argv[2], int(sys.argv[3])
server = ("127.0.0.1", port)
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
sock.bind(("127.0.0.1", 0))
sock.settimeout(5.0)
sock.sendto(f"(init (version 1) (number {number}) ({color}) (global2) (Myname t{number}))"
            .encode(), server)
while True:
    try:
        data = sock.recv(65535)
    except TimeoutError:
        break
    if data.startswith(b"(see"):
        sock.sendto(b"(com (500 0 30))", server)
