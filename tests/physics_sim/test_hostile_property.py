"""Property: whatever a hostile robot link sends to the simulator (any robot-link message,
strings of invalid UTF-8, NaN, infinities, extreme integers; after a hello or without one),
the simulator drops or handles it without a handler failure and keeps serving a legitimate
robot on the same port."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from google.protobuf.message import Message
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from physics_sim import ClockMode, HubConfig, SimConfig, SimulationHub, World
from physics_sim.service import SimService, SimServiceSettings
from tests.conftest import UNIT
from tests.support.hostile import hostile_frames
from tests.support.netgame import LoopThread
from tests.support.netutil import eventually
from tests.support.sim_harness import FAST_STATIONS, f16_poses
from wireformat.codec import MessageCodec
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as L
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as S
from wireformat.registry import default_registry
from wireformat.transport import StreamClient, TransportStats

pytestmark = [pytest.mark.timeout(600), pytest.mark.network]

EXAMPLES = 200
ROBOT_LINK = [default_registry().message_class(k) for k in default_registry() if k[0] == 5010]


def _arrived(stats: TransportStats) -> int:
    return stats.received + sum(stats.errors.values())


class SimRig:
    """A paced simulator (1x, no referee box) with one legitimate robot, on a loop thread."""

    def __init__(self) -> None:
        self.thread = LoopThread()
        world = World(SimConfig(seed=3, stations=FAST_STATIONS), placement=f16_poses())
        hub = SimulationHub(world, HubConfig(mode=ClockMode.PACED, speed=1.0))
        self.service = SimService(
            hub, SimServiceSettings(robot_host="127.0.0.1", robot_port=0, refbox_host=None)
        )
        self.inbox: list[Message] = []
        self.robot = StreamClient("127.0.0.1", 0, on_message=lambda r: self.inbox.append(r.message))
        self.thread.run(self._start())

    async def _start(self) -> None:
        await self.service.start()
        self.robot.port = self.service.server.port
        await self.robot.start()
        await self.robot.wait_connected(2 * UNIT)
        self.robot.send(L.SimRobotHello(team_color=0, robot_number=1, team_name="Carologistics"))  # type: ignore[arg-type]
        await eventually(lambda: any(isinstance(m, L.SimRobotWelcome) for m in self.inbox))

    def close(self) -> None:
        stats = self.service.server.stats
        print(
            f"robot link: {stats.received} accepted, dropped {dict(stats.errors)}, "
            f"hub refused {self.service.hub.stats.protocol_errors}"
        )
        self.thread.run(self.robot.close())
        self.thread.run(self.service.close())
        self.thread.close()

    def attack(self, frames: list[bytes]) -> None:
        self.thread.run(self._attack(frames))

    async def _attack(self, frames: list[bytes]) -> None:
        hostile = StreamClient(
            "127.0.0.1", self.service.server.port, on_message=lambda _r: None, reconnect=False
        )
        await hostile.start()
        await hostile.wait_connected(2 * UNIT)
        stats = self.service.server.stats
        expected = _arrived(stats) + len(frames)
        conn = hostile._conn
        assert conn is not None and conn._transport is not None
        conn._transport.write(b"".join(frames))
        await eventually(lambda: _arrived(stats) >= expected, 5 * UNIT)
        await hostile.close()

    def served(self) -> None:
        self.thread.run(self._served())

    async def _served(self) -> None:
        before = sum(isinstance(m, S.SimWorldSnapshot) for m in self.inbox)
        self.robot.send(L.SimWorldSnapshotRequest())
        await eventually(
            lambda: sum(isinstance(m, S.SimWorldSnapshot) for m in self.inbox) > before, 5 * UNIT
        )
        del self.inbox[:-10]  # keep memory flat over the run


@pytest.fixture(scope="module")
def rig() -> Iterator[SimRig]:
    rig = SimRig()
    try:
        yield rig
    finally:
        rig.close()


def hello(number: int, team: int) -> bytes:
    return MessageCodec().encode(L.SimRobotHello(team_color=team, robot_number=number))  # type: ignore[arg-type]


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(
    greet=st.none() | st.tuples(st.integers(2, 6), st.integers(0, 1)),
    frames=st.lists(hostile_frames(ROBOT_LINK), max_size=8),
)
def test_the_simulator_keeps_serving_under_hostile_robot_links(
    rig: SimRig, greet: tuple[int, int] | None, frames: list[bytes]
) -> None:
    rig.attack(([hello(*greet)] if greet else []) + frames)
    rig.served()
    assert rig.service.server.stats.errors["HandlerError"] == 0
    assert rig.robot.connected
