"""UDP endpoint URLs (``udp://HOST:PORT``) and the sockets behind them.

The field's defaults are multicast groups (SSL-Vision 224.5.23.2:10006, simulators
224.5.23.2:10020, the game controller 224.5.23.1:10003); tests and benchmarks always pass a
unicast loopback URL such as ``udp://127.0.0.1:0`` (port 0: the operating system chooses).
"""

from __future__ import annotations

import argparse
import ipaddress
import socket
import struct
from collections.abc import Callable
from dataclasses import dataclass

from framework.protocol.referee import LEGACY_REFEREE_PORT, REFEREE_GROUP, REFEREE_PORT
from framework.protocol.vision import SIMULATOR_VISION_PORT, VISION_GROUP

DEFAULT_VISION_URL = f"udp://{VISION_GROUP}:{SIMULATOR_VISION_PORT}"
DEFAULT_REFEREE_URL = f"udp://{REFEREE_GROUP}:{REFEREE_PORT}"
DEFAULT_LEGACY_REFEREE_URL = f"udp://{REFEREE_GROUP}:{LEGACY_REFEREE_PORT}"
DEFAULT_CLIENT_PORT = 10700
DEFAULT_SIM_RADIO_URL = "udp://127.0.0.1:10040"
"""Where ``kickoff sim`` listens for the teams' radio packets unless told otherwise; point the
server's ``--radio-blue`` and ``--radio-yellow`` here."""
RECEIVE_BUFFER_BYTES = 1 << 20


@dataclass(frozen=True)
class UdpUrl:
    """A parsed ``udp://HOST:PORT``."""

    host: str
    port: int

    @property
    def is_multicast(self) -> bool:
        try:
            return ipaddress.ip_address(self.host).is_multicast
        except ValueError:
            return False

    @property
    def family(self) -> int:
        return socket.AF_INET6 if ":" in self.host else socket.AF_INET

    def __str__(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"udp://{host}:{self.port}"


def parse_udp_url(text: str, what: str = "address") -> UdpUrl:
    """Parse ``udp://HOST:PORT`` (IPv6 as ``udp://[::1]:PORT``).

    Raises:
        ValueError: naming ``what`` and the accepted form.
    """
    form = f"{what} must look like udp://127.0.0.1:10020 or udp://[::1]:10020, got {text!r}"
    if not text.startswith("udp://"):
        raise ValueError(form)
    rest = text[len("udp://"):]
    if rest.startswith("["):
        host, _, port_text = rest[1:].partition("]:")
    else:
        host, _, port_text = rest.rpartition(":")
    if not host or not port_text.isdigit() or not 0 <= int(port_text) <= 65535:
        raise ValueError(form)
    try:
        ipaddress.ip_address(host)
    except ValueError:
        if not host.replace("-", "").replace(".", "").isalnum():
            raise ValueError(form) from None
    return UdpUrl(host, int(port_text))


def open_receiver(url: UdpUrl) -> socket.socket:
    """A non-blocking UDP socket receiving what is sent to ``url``.

    A multicast URL binds the port on every interface and joins the group; a unicast URL binds
    exactly that address.
    """
    sock = socket.socket(url.family, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
    except OSError:
        pass  # the kernel's limit applies; the default buffer still works
    try:
        if url.is_multicast:
            sock.bind(("", url.port))
            if url.family == socket.AF_INET:
                request = struct.pack("4s4s", socket.inet_aton(url.host),
                                      socket.inet_aton("0.0.0.0"))
                sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, request)
            else:
                request = socket.inet_pton(socket.AF_INET6, url.host) + struct.pack("@I", 0)
                sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_JOIN_GROUP, request)
        else:
            sock.bind((url.host, url.port))
    except OSError as error:
        sock.close()
        raise OSError(f"cannot listen on {url}: {error.strerror or error}") from error
    sock.setblocking(False)
    return sock


def bound_port(sock: socket.socket) -> int:
    """The port a socket is bound to (useful after binding port 0)."""
    return sock.getsockname()[1]


def udp_url_or_none(what: str) -> Callable[[str], UdpUrl | None]:
    """An argparse type for the option ``what``: a ``udp://HOST:PORT`` URL, or ``none`` (off)."""
    def parse(text: str) -> UdpUrl | None:
        if text == "none":
            return None
        try:
            return parse_udp_url(text, what)
        except ValueError as error:
            raise argparse.ArgumentTypeError(f"{error}; or 'none' to switch it off") from None
    return parse
