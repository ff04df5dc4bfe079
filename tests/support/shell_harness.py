"""The agent's world in tests: a real simulator service (lockstep, no referee box) and a stub
teamserver that speaks the team link (docs/team-link.md), all on loopback."""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator
from dataclasses import dataclass, field

from google.protobuf.message import Message

from field_model import Pose2D, zone_center
from physics_sim import ClockMode, HubConfig, Lamp, LampState, SimConfig, SimulationHub, World
from physics_sim.service import SimService, SimServiceSettings
from robot_agent.shell.service import AgentService
from robot_agent.shell.settings import AgentSettings
from tests.support.netutil import free_tcp_port, free_udp_port
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.team_auth import TeamLinkSession
from wireformat.transport import Backoff, Received, StreamConnection, StreamServer

MACHINE, ZONE = "C-RS1", 3  # the one machine of the hall, where fixture F16 has it
LAMPS = {Lamp.RED: LampState.OFF, Lamp.YELLOW: LampState.ON, Lamp.GREEN: LampState.BLINK}


@dataclass
class StubTeamserver:
    """A teamserver's robot server reduced to what a test looks at: it records what robots
    send, acknowledges observations and results (unless ``ack`` is false) and sends tasks."""

    ack: bool = True
    first_task: prs.PrsTask | None = None  # sent in answer to the first beacon
    beacons: list[BeaconSignal_pb2.BeaconSignal] = field(default_factory=list)
    results: list[prs.PrsTask] = field(default_factory=list)
    observations: list[Message] = field(default_factory=list)
    received: list[Message] = field(default_factory=list)  # results and observations, in order
    connections: int = 0

    def __post_init__(self) -> None:
        # sealed with the agent's default key, as a real teamserver with the team's key
        key = AgentSettings().key
        self.server = StreamServer(
            0, "127.0.0.1", on_message=self._on, on_connect=self._connected,
            session_factory=lambda: TeamLinkSession.server(key),
        )  # fmt: skip

    @property
    def port(self) -> int:
        return self.server.port

    def _connected(self, conn: StreamConnection) -> None:
        self.connections += 1

    def _on(self, conn: StreamConnection, received: Received) -> None:
        msg = received.message
        if isinstance(msg, BeaconSignal_pb2.BeaconSignal):
            self.beacons.append(msg)
            if self.first_task is not None:
                conn.send(self.first_task)
                self.first_task = None
        elif isinstance(msg, prs.PrsTask):
            self.results.append(msg)
            self.received.append(msg)
            if self.ack:
                conn.send(obs.TeamLinkAck(robotId=msg.robotId, resultTaskIds=[msg.taskId]))
        elif isinstance(msg, obs.MachineObservation | obs.LightObservation | obs.ZoneObservation):
            self.observations.append(msg)
            self.received.append(msg)
            if self.ack:
                conn.send(obs.TeamLinkAck(robotId=msg.robotId, observationIds=[msg.observationId]))

    def send(self, message: Message) -> None:
        self.server.broadcast(message)

    def of_type(self, kind: type[Message]) -> list[Message]:
        return [m for m in self.observations if isinstance(m, kind)]


def hall(seed: int = 1) -> World:
    """A hall with one machine (facing the field's middle) with lamps set, no referee box."""
    world = World(SimConfig(seed=seed))
    world.place_machine(MACHINE, Pose2D(*zone_center(ZONE), 2.4))
    world.set_lamps(MACHINE, LAMPS)
    return world


@contextlib.asynccontextmanager
async def agent_world(
    seed: int = 1, ack: bool = True, first_task: prs.PrsTask | None = None
) -> AsyncIterator[tuple[AgentService, SimService, StubTeamserver]]:
    """A started lockstep simulator, stub teamserver and agent; everything is closed afterwards.

    With ``first_task`` the agent has that task before the simulator starts (it connects to the
    teamserver first and retries the simulator), so the task starts at simulated time 0."""
    hub = SimulationHub(hall(seed), HubConfig(mode=ClockMode.LOCKSTEP, expected_robots=1))
    sim_port = free_tcp_port()
    sim = SimService(
        hub, SimServiceSettings(robot_host="127.0.0.1", robot_port=sim_port, refbox_host=None)
    )
    stub = StubTeamserver(ack=ack, first_task=first_task)
    await stub.server.start()
    if first_task is None:
        await sim.start()
    settings = AgentSettings(
        sim=("127.0.0.1", sim_port),
        teamserver=("127.0.0.1", stub.port),
        public=(free_udp_port(), free_udp_port()),
        team_channel=(free_udp_port(), free_udp_port()),
        reconnect=Backoff(initial=0.05, maximum=0.2),
        welcome_timeout=10.0,
    )
    agent = AgentService(settings)
    try:
        started = asyncio.get_running_loop().create_task(agent.start())
        if first_task is not None:
            while agent.core.current is None:
                await asyncio.sleep(0.01)
            await sim.start()
        await started
        yield agent, sim, stub
    finally:
        await agent.close()
        await stub.server.close()
        await sim.close()


def explore_task(task_id: int, zone: int, machine: str = "") -> prs.PrsTask:
    msg = prs.PrsTask(teamColor=0, taskId=task_id, robotId=1)  # type: ignore[arg-type]
    msg.exploreTask.CopyFrom(prs.ExploreMachineTask(machine=machine, side="", zoneId=f"Z{zone}"))
    return msg


def move_task(task_id: int, zone: int) -> prs.PrsTask:
    msg = prs.PrsTask(teamColor=0, taskId=task_id, robotId=1)  # type: ignore[arg-type]
    msg.moveTask.zone = zone  # type: ignore[assignment]
    return msg
