"""Client sessions: who controls which robot, and the connection log (the seed's Fig. 12a/b).

A session starts with an accepted ``(init ...)`` and ends with ``(bye)``, with a timeout
("communication lost"), or when the same client sends ``init`` for another robot. The table
guarantees that a robot has at most one session and that a datagram is attributed only by its
source address: nobody can command a robot whose session they do not own.
"""

from __future__ import annotations

import collections
import logging
from dataclasses import dataclass, field

from framework.world.state import STOP, RobotCommand, Team

Address = tuple  # (host, port) as the socket layer reports it

log = logging.getLogger("kickoff.server")


@dataclass
class Session:
    """One connected client and the robot it controls (mutable: the server updates it)."""

    session_id: int
    address: Address
    team: Team
    number: int
    name: str
    version: int
    connected_at: float
    last_heard: float
    command: RobotCommand = STOP
    commands_received: int = 0
    answered: bool = True
    last_com_text: str = ""
    drawings: tuple = ()
    """Version 2 debug drawings, metres: ``("line", x1, y1, x2, y2)``, ``("circle", x, y, r)``,
    ``("point", x, y)``, ``("text", x, y, words)``."""
    role_id: int | None = None
    """The RoleID (``0xAABCDD``) of the client's last ``(say (role ...))``, None before one."""

    @property
    def label(self) -> str:
        """The seed's way of naming a client in its log: ``35-lab-pc(blue,4)``."""
        return f"{self.session_id}-{self.name}({self.team.value},{self.number})"

    @property
    def robot(self) -> tuple[Team, int]:
        return (self.team, self.number)


@dataclass(frozen=True)
class ConnectionEvent:
    """One line of the connection log.

    ``kind`` is ``connected``, ``reconnected``, ``disconnected`` (the client said bye),
    ``lost`` (silent longer than the timeout), ``replaced`` (the same client asked for another
    robot) or ``refused``.
    """

    time_s: float
    kind: str
    session_id: int
    name: str
    team: Team
    number: int
    address: str
    reason: str = ""

    def describe(self) -> str:
        who = f"client {self.session_id}-{self.name}({self.team.value},{self.number}) from " \
              f"{self.address}"
        text = {
            "connected": f"{who} connected",
            "reconnected": f"{who} connected again",
            "disconnected": f"{who} said bye; its robot is stopped",
            "lost": f"{who}: communication lost, disconnected and its robot stopped",
            "replaced": f"{who} ended: {self.reason}",
            "refused": f"{who} refused: {self.reason}",
        }[self.kind]
        return text if self.kind in ("replaced", "refused") or not self.reason else \
            f"{text} ({self.reason})"


def format_address(address: Address) -> str:
    """``host:port`` (IPv6 hosts in brackets)."""
    host, port = address[0], address[1]
    return f"[{host}]:{port}" if ":" in str(host) else f"{host}:{port}"


@dataclass
class SessionTable:
    """All sessions, indexed by address and by robot; keeps the connection log."""

    log_size: int = 1000
    by_address: dict = field(default_factory=dict)
    by_robot: dict = field(default_factory=dict)
    events: collections.deque[ConnectionEvent] = field(init=False)  # __post_init__ makes it
    next_id: int = 1

    def __post_init__(self) -> None:
        self.events = collections.deque(maxlen=self.log_size)

    def __len__(self) -> int:
        return len(self.by_address)

    def __iter__(self):
        return iter(list(self.by_address.values()))

    def get(self, address: Address) -> Session | None:
        return self.by_address.get(address)

    def owner(self, team: Team, number: int) -> Session | None:
        return self.by_robot.get((team, number))

    def record(self, time_s: float, kind: str, session: Session, reason: str = "",
               address: Address | None = None, logged: bool = True) -> ConnectionEvent:
        """Add an event to the connection log, and to the server's log unless ``logged`` is
        False (the caller then logs it itself, e.g. at most once a second for a flood)."""
        event = ConnectionEvent(time_s, kind, session.session_id, session.name, session.team,
                                session.number, format_address(address or session.address),
                                reason)
        self.events.append(event)
        if not logged:
            return event
        level = logging.WARNING if kind in ("lost", "refused") else logging.INFO
        log.log(level, event.describe(), extra={"event": kind, "session": session.session_id,
                                                "team": session.team.value,
                                                "number": session.number,
                                                "address": event.address})
        return event

    def open(self, address: Address, team: Team, number: int, name: str, version: int,
             now: float) -> Session:
        session = Session(self.next_id, address, team, number, name, version, now, now)
        self.next_id += 1
        self.by_address[address] = session
        self.by_robot[session.robot] = session
        return session

    def close(self, session: Session) -> None:
        if self.by_address.get(session.address) is session:
            del self.by_address[session.address]
        if self.by_robot.get(session.robot) is session:
            del self.by_robot[session.robot]
