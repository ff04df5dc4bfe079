"""The simulator process shell on real loopback sockets: machine events reach a referee-box stub
over TCP, robots talk over their links, and lockstep runs over sockets are bit-identical."""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable

import pytest
from google.protobuf.message import Message

from physics_sim import ClockMode, HubConfig, SimConfig, SimulationHub, World
from physics_sim.geometry import StationPoint
from physics_sim.service import SimService, SimServiceSettings
from tests.conftest import UNIT
from tests.support.netutil import eventually
from tests.support.refbox_standin import GS, game_state
from tests.support.sim_harness import FAST_STATIONS, f16_poses, info, machine_msg, pose_in_front
from wireformat.msgs.llsf_msgs import MachineCommands_pb2, SimTimeSync_pb2
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as L
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as S
from wireformat.transport import Received, StreamClient, StreamConnection, StreamServer

pytestmark = [pytest.mark.timeout(60), pytest.mark.asyncio(loop_factories=["asyncio"])]


def _hub(mode: ClockMode, speed: float = math.inf, robots: int = 0) -> SimulationHub:
    world = World(SimConfig(seed=5, stations=FAST_STATIONS), placement=f16_poses())
    return SimulationHub(world, HubConfig(mode=mode, speed=speed, expected_robots=robots))


async def _robot(port: int, team: int, number: int, inbox: list[Message]) -> StreamClient:
    client = StreamClient("127.0.0.1", port, on_message=lambda r: inbox.append(r.message))
    await client.start()
    await client.wait_connected(2 * UNIT)
    client.send(L.SimRobotHello(team_color=team, robot_number=number, team_name="Carologistics"))  # type: ignore[arg-type]
    return client


async def test_machine_events_reach_the_referee_box_over_tcp() -> None:
    to_refbox: list[Message] = []

    def on_connect(conn: StreamConnection) -> None:
        # a game that has not started: the simulator may send its clock at once
        conn.send(game_state(GS.PRE_GAME, GS.WAIT_START, 0.0))
        # the emulator's full-detail MachineInfo: pose, state, instruction (dispense a red base)
        bs = machine_msg("C-BS", "PROCESSING", pose=f16_poses()["C-BS"])
        bs.instruction_bs.side, bs.instruction_bs.color = 2, 1  # type: ignore[assignment]
        conn.send(info(bs))

    stub = StreamServer(
        0, "127.0.0.1", on_message=lambda c, r: to_refbox.append(r.message), on_connect=on_connect
    )
    await stub.start()
    hub = _hub(ClockMode.PACED, speed=math.inf)
    service = SimService(
        hub,
        SimServiceSettings(
            robot_host="127.0.0.1", robot_port=0, refbox_port=stub.port, refbox_host="127.0.0.1"
        ),
    )
    await service.start()
    try:

        def states() -> list[tuple[str, int]]:
            return [
                (m.machine_name, m.state)
                for m in to_refbox
                if isinstance(m, MachineCommands_pb2.SetMachineState)
            ]

        await eventually(lambda: ("C-BS", MachineCommands_pb2.DELIVERED) in states(), 10 * UNIT)
        assert any(isinstance(m, SimTimeSync_pb2.SimTimeSync) for m in to_refbox)
        # a robot picks the base from the output: RETRIEVED reaches the referee box
        inbox: list[Message] = []
        robot = await _robot(service.server.port, 0, 1, inbox)
        await eventually(lambda: any(isinstance(m, L.SimRobotWelcome) for m in inbox))
        rid = hub.world.robots()[0]
        pose = pose_in_front(hub.world, "C-BS", StationPoint.CONVEYOR_OUTPUT)
        body = hub.world.robot(rid).body
        body.position, body.angle = (pose.x, pose.y), pose.yaw  # set-up only: put it in place
        robot.send(
            L.SimGripperCommand(
                seq=7,
                action=L.SimGripperCommand.PICK,
                point=int(StationPoint.CONVEYOR_OUTPUT),
                machine="C-BS",
            )
        )  # type: ignore[arg-type]
        await eventually(lambda: any(isinstance(m, L.SimGripperResult) for m in inbox), 10 * UNIT)
        (result,) = [m for m in inbox if isinstance(m, L.SimGripperResult)]
        assert result.seq == 7 and result.outcome == L.SimGripperResult.SUCCEEDED
        assert result.holding.base_color == 1
        await eventually(lambda: ("C-BS", MachineCommands_pb2.RETRIEVED) in states(), 10 * UNIT)
        frames = [m for m in inbox if isinstance(m, S.SimSensorFrame)]
        assert frames and frames[-1].gripper == S.GRIPPER_HOLDING
        await robot.close()
    finally:
        await service.close()
        await stub.close()


async def _lockstep_run(ticks: int, order: list[int]) -> list[list[bytes]]:
    hub = _hub(ClockMode.LOCKSTEP, robots=2)
    service = SimService(
        hub, SimServiceSettings(robot_host="127.0.0.1", robot_port=0, refbox_host=None)
    )
    await service.start()
    logs: list[list[bytes]] = [[], []]
    clients: list[StreamClient] = [None, None]  # type: ignore[list-item]
    done = asyncio.Event()

    def handler(i: int) -> Callable[[Received], None]:
        def on_message(r: Received) -> None:
            logs[i].append(r.message.SerializeToString())
            if isinstance(r.message, L.SimTick):
                tick = r.message.tick
                if tick >= ticks:
                    done.set()
                    return
                vx = 0.4 + 0.1 * math.sin(tick / 5 + i)
                clients[i].send(
                    L.SimDriveCommand(vx=vx, vy=0.1 * i, omega=0.3 * math.cos(tick / 7))
                )
                clients[i].send(L.SimTickAck(tick=tick))

        return on_message

    try:
        for i in order:  # connection order must not matter
            client = StreamClient("127.0.0.1", service.server.port, on_message=handler(i))
            await client.start()
            await client.wait_connected(2 * UNIT)
            clients[i] = client
            client.send(L.SimRobotHello(team_color=i, robot_number=1))  # type: ignore[arg-type]
            await asyncio.sleep(0.05)
        await asyncio.wait_for(done.wait(), 30 * UNIT)
    finally:
        for c in clients:
            if c is not None:
                await c.close()
        await service.close()
    return logs


async def test_lockstep_over_sockets_is_bit_identical() -> None:
    first = await _lockstep_run(60, [0, 1])
    second = await _lockstep_run(60, [1, 0])
    cut = [min(len(a), len(b)) for a, b in zip(first, second, strict=True)]
    assert cut[0] > 100  # welcome, 60 ticks and their frames
    assert [log[:n] for log, n in zip(first, cut, strict=True)] == [
        log[:n] for log, n in zip(second, cut, strict=True)
    ]
    assert first[0][: cut[0]] != first[1][: cut[1]]
