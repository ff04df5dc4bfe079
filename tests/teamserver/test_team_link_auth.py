"""The team link sealed with the team's key, through the real teamserver's sockets: a peer
without the key, with a wrong one, or replaying a captured session is refused and counted, and
takes no robot slot; the legitimate robot keeps its slot and its link."""

from __future__ import annotations

import asyncio
import sqlite3
from pathlib import Path

import pytest

from teamserver.service import TeamserverService
from teamserver.settings import load_settings
from tests.conftest import UNIT
from tests.support.netutil import eventually, free_tcp_port, free_udp_port
from wireformat.codec import MessageCodec
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, Team_pb2
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.team_auth import TeamLinkSession
from wireformat.transport import StreamClient

pytestmark = [pytest.mark.network, pytest.mark.timeout(60 * UNIT)]
KEY = "randomkey"
CODEC = MessageCodec()


def beacon(number: int, seq: int = 1) -> BeaconSignal_pb2.BeaconSignal:
    b = BeaconSignal_pb2.BeaconSignal(
        seq=seq, team_name="Carologistics", peer_name=f"R-{number}", number=number,
        team_color=Team_pb2.CYAN,
    )  # fmt: skip
    b.time.sec, b.time.nsec = 0, 0
    return b


def observation(number: int, observation_id: int = 1) -> obs.ZoneObservation:
    return obs.ZoneObservation(
        teamColor=Team_pb2.CYAN,
        observationId=observation_id,
        robotId=number,
        zone=5,  # type: ignore[arg-type]
        empty=True,
    )


class RawPeer:
    """A TCP peer that writes the bytes it is given (after a real handshake when it has a
    session: robot ``number``'s beacon and observation ``observation_id``, sealed, and with
    ``replay`` the same sealed bytes once more), records all it wrote, and reads until the
    teamserver cuts the connection."""

    def __init__(self, port: int, number: int = 1, observation_id: int = 1) -> None:
        self.port = port
        self.number, self.observation_id = number, observation_id
        self.wrote = bytearray()

    async def run(
        self, data: bytes, session: TeamLinkSession | None = None, replay: bool = False
    ) -> None:
        reader, writer = await asyncio.open_connection("127.0.0.1", self.port)
        try:
            if session is not None:
                session.feed(await reader.read(1024))  # the challenge
                self.wrote += session.take_output()  # the proof
                n, oid = self.number, self.observation_id
                frames = [CODEC.encode(beacon(n)), CODEC.encode(observation(n, oid))]
                sealed = session.seal(frames)
                self.wrote += sealed + (sealed if replay else b"")
            self.wrote += data
            writer.write(bytes(self.wrote))
            await writer.drain()
            while await reader.read(4096):
                pass
        finally:
            writer.close()


async def test_only_a_robot_with_the_key_takes_a_slot_and_a_captured_session_is_useless(
    tmp_path: Path,
) -> None:
    settings = load_settings(
        team_name="Carologistics", color="cyan", key=KEY,
        store_url=f"sqlite+aiosqlite:///{tmp_path / 'store.sqlite'}",
        public_send=free_udp_port(), public_recv=free_udp_port(), team_send=free_udp_port(),
        team_recv=free_udp_port(), robot_port=free_tcp_port(), tick_period=0.02,
    )  # fmt: skip
    assert settings.robot_host == "127.0.0.1"  # loopback unless told otherwise
    service = TeamserverService(settings)
    await service.start()
    port = service.robots.port
    assert service.robots.server._server is not None
    bound = {sock.getsockname()[0] for sock in service.robots.server._server.sockets}
    assert bound == {"127.0.0.1"}  # the socket itself: no other interface reaches it
    heard: list[object] = []
    legit = StreamClient(
        "127.0.0.1", port, on_message=lambda r: heard.append(r.message), reconnect=False,
        session_factory=lambda: TeamLinkSession.robot(KEY, Team_pb2.CYAN, 1),
    )  # fmt: skip
    stats = service.robots.server.stats
    try:
        # robot 1 with the key, whose every byte an eavesdropper records, then leaves
        recorded = RawPeer(port)
        session = TeamLinkSession.robot(KEY, Team_pb2.CYAN, 1)
        recording = asyncio.get_running_loop().create_task(recorded.run(b"", session))
        await eventually(lambda: 1 in service.robots.by_robot, 5 * UNIT)
        recording.cancel()
        await eventually(lambda: 1 not in service.robots.by_robot, 5 * UNIT)
        await legit.start()  # the real robot 1
        await legit.wait_connected(5 * UNIT)
        legit.send(beacon(1))
        await eventually(lambda: 1 in service.robots.by_robot, 5 * UNIT)
        slot = service.robots.by_robot[1]
        # each attacker's observation has an id of its own: one that got in would be stored
        attempts = {
            "wrong key": (RawPeer(port, 1, 2), b"", TeamLinkSession.robot("not-the-key", 0, 1)),
            "no key": (RawPeer(port), CODEC.encode(beacon(1)) + CODEC.encode(observation(1, 3)),
                       None),
            "the captured session replayed": (RawPeer(port), bytes(recorded.wrote), None),
        }  # fmt: skip
        refused_before = stats.errors["AuthRefused"]
        for what, (peer, data, attacker) in attempts.items():
            await asyncio.wait_for(peer.run(data, attacker), 10 * UNIT)
            assert service.robots.by_robot[1] is slot, what  # the real robot keeps its slot
        assert stats.errors["AuthRefused"] - refused_before == len(attempts)
        # a frame replayed inside a live session (robot 2's, with the key) ends that session
        # at the copy: its observation 5 is stored once, as the original, nothing more
        replayed = RawPeer(port, 2, 5)
        replay_session = TeamLinkSession.robot(KEY, Team_pb2.CYAN, 2)
        await asyncio.wait_for(replayed.run(b"", replay_session, replay=True), 10 * UNIT)
        assert stats.errors["AuthRefused"] - refused_before == len(attempts) + 1
        heard.clear()
        await asyncio.sleep(1.2)  # the teamserver beacons once a second: the link still works
        assert legit.connected and service.robots.by_robot[1] is slot
        assert any(isinstance(m, BeaconSignal_pb2.BeaconSignal) and m.number == 0 for m in heard)
        await service.store.flush()
        with sqlite3.connect(tmp_path / "store.sqlite") as db:
            stored = list(
                db.execute("select robot_id, robot_observation_id from zone_observations")
            )
        # the recorded robot's observation and robot 2's original; no attacker's
        assert sorted(stored) == [(1, 1), (2, 5)]
    finally:
        await legit.close()
        await service.close()
