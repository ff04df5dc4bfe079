"""The robot server: TCP, any number of robots, each attached by the number in its beacon.

A connection is anonymous until its first BeaconSignal of our team; from then on it is robot
``number``'s link. A robot that connects again under its number takes over (the older connection
is closed). Anything a robot sends that the teamserver cannot use is logged and counted; the
connection stays up.

With the team's key every connection first proves it (docs/team-link.md, "Encryption";
:mod:`wireformat.team_auth`): a peer without the key, with a wrong one or replaying a captured
session is cut before it can beacon (counted as ``AuthRefused`` in ``server.stats``), and an
authenticated robot may only beacon as the colour and number it proved the key for.
"""

from __future__ import annotations

from collections.abc import Callable

import structlog
from google.protobuf.message import Message

from teamserver.team_link import TeamLinkError
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2
from wireformat.team_auth import TeamLinkSession
from wireformat.transport import NotConnected, Received, StreamConnection, StreamServer
from wireformat.transport.common import format_address
from wireformat.transport.throttle import RateLimitedWarnings

log = structlog.get_logger("teamserver.robots")


class RobotServer:
    def __init__(
        self,
        host: str,
        port: int,
        team_color: int,
        on_attach: Callable[[int], None],
        on_detach: Callable[[int], None],
        on_message: Callable[[int, Message], None],
        key: str | None = None,
    ) -> None:
        self.team_color = team_color
        self._on_attach = on_attach
        self._on_detach = on_detach
        self._on_message = on_message
        self.by_robot: dict[int, StreamConnection] = {}
        self.robot_of: dict[StreamConnection, int] = {}
        self.errors = 0
        # A robot (or anyone) sending what we cannot use as fast as it can must not become as
        # many log lines: per peer the first in full, then a count every 5 s.
        self.warnings = RateLimitedWarnings(lambda event, fields: log.warning(event, **fields))
        self.server = StreamServer(
            port, host, on_message=self._received, on_disconnect=self._closed,
            session_factory=None if not key else lambda: TeamLinkSession.server(key),
        )  # fmt: skip

    @property
    def port(self) -> int:
        return self.server.port

    async def start(self) -> None:
        await self.server.start()

    async def close(self) -> None:
        await self.server.close()
        self.warnings.flush()

    def send(self, robot: int, message: Message) -> bool:
        conn = self.by_robot.get(robot)
        if conn is None or not conn.is_open:
            return False
        try:
            conn.send(message)
        except NotConnected:
            return False
        return True

    def broadcast(self, message: Message) -> None:
        for robot in list(self.by_robot):
            self.send(robot, message)

    def _received(self, conn: StreamConnection, received: Received) -> None:
        msg = received.message
        robot = self.robot_of.get(conn)
        if robot is None:
            if not isinstance(msg, BeaconSignal_pb2.BeaconSignal):
                self.errors += 1
                self.warnings.warn(
                    format_address(conn.peer), "message before beacon", type=msg.DESCRIPTOR.name
                )
                return
            if (
                not msg.HasField("team_color")
                or msg.team_color != self.team_color
                or msg.number < 1
            ):
                self.errors += 1
                self.warnings.warn(format_address(conn.peer), "beacon refused", number=msg.number)
                return
            proved = None if conn.session is None else conn.session.identity
            if proved is not None and proved != (msg.team_color, msg.number):
                self.errors += 1
                self.warnings.warn(
                    format_address(conn.peer), "beacon for another robot than the key proved",
                    number=msg.number, proved=proved[1],
                )  # fmt: skip
                return
            robot = msg.number
            old = self.by_robot.get(robot)
            if old is not None and old is not conn:
                self.robot_of.pop(old, None)
                old.close()
            self.by_robot[robot] = conn
            self.robot_of[conn] = robot
            log.info("robot link up", robot=robot, peer=str(conn.peer))
            self._on_attach(robot)
        try:
            self._on_message(robot, msg)
        except (TeamLinkError, ValueError) as error:
            self.errors += 1
            self.warnings.warn(f"robot {robot}", "bad message from robot", error=str(error))
        except Exception:  # a robot's message must never take the server down
            self.errors += 1
            log.exception("message from robot failed", robot=robot, type=msg.DESCRIPTOR.name)

    def _closed(self, conn: StreamConnection, reason: str) -> None:
        robot = self.robot_of.pop(conn, None)
        if robot is not None and self.by_robot.get(robot) is conn:
            del self.by_robot[robot]
            self._on_detach(robot)
