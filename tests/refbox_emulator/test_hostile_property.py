"""Property: whatever frames a hostile peer sends to the referee box's TCP port and UDP
channels (any message type, strings of invalid UTF-8, NaN, infinities, extreme integers), the
process drops or handles each without a handler failure, and keeps serving a legitimate
simulator-and-referee client in exact simulator time."""

from __future__ import annotations

import socket
from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from refbox_emulator import Channel
from tests.conftest import UNIT
from tests.support.hostile import hostile_frames
from tests.support.netgame import LoopThread, NetGame, sim_time_sync, start_net_game
from tests.support.netutil import eventually
from wireformat.msgs.llsf_msgs import GameInfo_pb2, Team_pb2
from wireformat.transport import StreamClient, TransportStats

pytestmark = [pytest.mark.timeout(600), pytest.mark.network]

TARGETS = ["tcp", *Channel]
TARGET_NAMES = ["tcp", *(ch.value for ch in Channel)]
#: Examples per run: each one is a round trip through real sockets (about 10 ms).
EXAMPLES = 300


class HostileRig:
    """A running referee box (simulator time), its legitimate client, and a hostile TCP
    client and UDP socket, all on loopback; the service runs on a loop in a thread."""

    def __init__(self) -> None:
        self.thread = LoopThread()
        self.game: NetGame = self.thread.run(start_net_game())
        self.hostile = StreamClient(
            "127.0.0.1", self.game.service.server.port, on_message=lambda _r: None
        )
        self.thread.run(self._connect())
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sent = {target: 0 for target in TARGET_NAMES}
        self.legit_time = 0.0

    async def _connect(self) -> None:
        await self.hostile.start()
        await self.hostile.wait_connected(2 * UNIT)
        await eventually(lambda: len(self.game.service.server.connections) == 2)

    def close(self) -> None:
        service = self.game.service
        for name, stats in [("tcp", service.server.stats)] + [
            (ch.value, p.stats) for ch, p in service.peers.items()
        ]:
            print(f"{name}: {stats.received} accepted, dropped {dict(stats.errors)}")
        self.udp.close()
        self.thread.run(self.hostile.close())
        self.thread.run(self.game.close())
        self.thread.close()

    def attack(self, frames: list[tuple[str, bytes]]) -> None:
        self.thread.run(self._attack(frames))

    async def _attack(self, frames: list[tuple[str, bytes]]) -> None:
        ports = self.game.service.settings.model_dump()
        for target, frame in frames:
            if target == "tcp":
                conn = self.hostile._conn
                assert conn is not None and conn._transport is not None
                conn._transport.write(frame)
            else:
                self.udp.sendto(frame, ("127.0.0.1", ports[target]["recv_port"]))
            self.sent[target] += 1
        await self.settle()

    def _settled(self) -> bool:
        game, service = self.game, self.game.service
        server = service.server.stats
        return (
            _arrived(server) >= game.tcp.stats.sent + self.sent["tcp"]
            and all(
                _arrived(service.peers[ch].stats) >= game.peers[ch].stats.sent + self.sent[ch.value]
                for ch in Channel
            )
            and _arrived(game.tcp.stats) + _arrived(self.hostile.stats) >= server.sent
            and all(
                _arrived(game.peers[ch].stats) >= service.peers[ch].stats.sent for ch in Channel
            )
        )

    async def settle(self) -> None:
        """Everything sent either way has arrived and been handled (the service is idle)."""
        await eventually(self._settled, 5 * UNIT)

    def served(self) -> None:
        """A legitimate simulator step and referee command take effect."""
        self.thread.run(self._served())

    async def _served(self) -> None:
        game, clock = self.game, self.game.service.clock
        sim = max(self.legit_time, clock.now() - clock._offset) + 0.04
        self.legit_time = sim
        game.tcp.send(sim_time_sync(sim))
        await self.settle()
        assert clock.now() == pytest.approx(sim + clock._offset)
        name = f"T{round(sim * 100)}"
        game.tcp.send(GameInfo_pb2.SetTeamName(team_name=name, team_color=Team_pb2.CYAN))
        await self.settle()
        assert game.box.team_names[Team_pb2.CYAN] == name


def _arrived(stats: TransportStats) -> int:
    return stats.received + sum(stats.errors.values())


@pytest.fixture(scope="module")
def rig() -> Iterator[HostileRig]:
    rig = HostileRig()
    try:
        yield rig
    finally:
        rig.close()


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(frames=st.lists(st.tuples(st.sampled_from(TARGETS), hostile_frames()), max_size=8))
def test_the_referee_box_keeps_serving_under_hostile_frames(
    rig: HostileRig, frames: list[tuple[str | Channel, bytes]]
) -> None:
    rig.attack([(t if isinstance(t, str) else t.value, f) for t, f in frames])
    rig.served()
    service = rig.game.service
    failures = service.server.stats.errors["HandlerError"] + sum(
        p.stats.errors["HandlerError"] for p in service.peers.values()
    )
    assert failures == 0
