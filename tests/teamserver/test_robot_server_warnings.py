"""The robot server's warnings about what it cannot use are rate-limited per host: thousands of
connections of one client, each sending a message before any beacon, make a handful of log
lines, and every such message is still counted."""

from __future__ import annotations

import structlog

from teamserver.links.robot_server import RobotServer
from wireformat.msgs.llsf_msgs import GameState_pb2
from wireformat.transport import Received


class _Conn:
    """Stands in for a StreamConnection: the server only reads its peer here."""

    def __init__(self, port: int) -> None:
        self.peer = ("::ffff:127.0.0.1", port, 0, 0)


async def test_messages_before_a_beacon_from_many_connections_write_few_lines() -> None:
    server = RobotServer("127.0.0.1", 0, 0, lambda r: None, lambda r: None, lambda r, m: None)
    state = GameState_pb2.GameState(state=0, phase=0)
    state.game_time.sec, state.game_time.nsec = 0, 0
    with structlog.testing.capture_logs() as logs:
        for port in range(20_000, 25_000):
            conn = _Conn(port)
            server._received(conn, Received(state, conn.peer))  # type: ignore[arg-type]
        server.warnings.flush()
    assert server.errors == 5_000
    lines = [e for e in logs if e["event"].startswith("message before beacon")]
    assert len(lines) == server.warnings.burst + 1
    assert lines[-1]["suppressed"] == 5_000 - server.warnings.burst
