"""The robot server's warnings about what it cannot use are rate-limited per host: thousands of
connections of one client, each sending a message before any beacon, make a handful of log
lines, and every such message is still counted; so do thousands of refused messages on one
robot's link."""

from __future__ import annotations

import math

import structlog

from teamserver.links.robot_server import RobotServer
from tests.support.team_core import beacon, core
from wireformat.msgs.llsf_msgs import GameState_pb2
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.transport import Received


class _Conn:
    """Stands in for a StreamConnection: the server only reads its peer and its (team link
    authentication) session here; no session: the plaintext link of a teamserver without key."""

    def __init__(self, port: int) -> None:
        self.peer = ("::ffff:127.0.0.1", port, 0, 0)
        self.session = None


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


async def test_a_robot_sending_thousands_of_refused_messages_writes_few_lines() -> None:
    """5,000 NaN observations on one robot's link: every one refused, counted by reason and
    answered; the log gets the burst and one summary line."""
    c = core()
    server = RobotServer(
        "127.0.0.1", 0, 0, lambda r: c.robot_connected(r, 0.0), lambda r: None,
        lambda r, m: c.on_robot(r, m, 0.0),
    )  # fmt: skip
    conn = _Conn(30_000)
    bad = obs.MachineObservation(
        teamColor=0, robotId=1, machineName="C-CS1", machineZone=3, machineZoneConfidence=0.5,
    )  # fmt: skip
    bad.pose.x, bad.pose.y, bad.pose.ori = math.nan, 1.0, 0.0
    bad.pose.timestamp.sec, bad.pose.timestamp.nsec = 0, 0
    with structlog.testing.capture_logs() as logs:
        server._received(conn, Received(beacon(1), conn.peer))  # type: ignore[arg-type]
        for oid in range(5_000):
            bad.observationId = oid
            server._received(conn, Received(bad, conn.peer))  # type: ignore[arg-type]
        server.warnings.flush()
    assert server.errors == 5_000 and c.refused == {"NOT_FINITE": 5_000}
    lines = [e for e in logs if e["event"].startswith("message refused")]
    assert len(lines) == server.warnings.burst + 1
    assert lines[0]["reason"] == "NOT_FINITE" and lines[-1]["suppressed"] == 5_000 - 5
    [ack] = [m for r, m in c.tick(0.1).to_robots if isinstance(m, obs.TeamLinkAck) and r == 1]
    assert sorted(r.observationId for r in ack.refused) == list(range(5_000))
