"""The agent as an asyncio process: a thin shell that feeds ``AgentCore`` and sends what it says.

Links (docs/robot-agent.md):

* the simulator's robot link (TCP client, reconnects and says hello again): frames, camera
  images and gripper results in; drive, gripper and camera commands out. In lockstep the core
  decides on every ``SimTick`` and the tick is acknowledged (``SimTickAck``) right after this
  tick's commands, so a seeded lockstep match plays the same each time; otherwise the core
  decides on every sensor frame. Camera images are classified in a worker thread, in order
  (about 30-60 ms of CPU each), so that beacons keep flowing while a light is read; in
  lockstep a tick waits for the images that came before it;
* the team link to the teamserver (TCP client, reconnects by itself; on every connect a beacon
  and everything unacknowledged goes out again); with the team's key every connection proves it
  and seals its frames (docs/team-link.md, "Encryption");
* the referee box's public channel (GameState: game time, running, whether our team is named)
  and the team channel (our beacons; the team's MachineInfo in), AES-128-CBC once the public
  GameState names the team and plaintext when it stops doing so.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from typing import Any

import structlog
from google.protobuf.message import Message

from robot_agent.shell.core import AgentCore, Identity
from robot_agent.shell.settings import AgentSettings
from wireformat.msgs.llsf_msgs import GameState_pb2, MachineInfo_pb2
from wireformat.msgs.rcll_sim import SimRobotLink_pb2 as link
from wireformat.msgs.rcll_sim import SimSensorData_pb2 as sensors
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.team_auth import TeamLinkSession
from wireformat.team_channel import team_channel_switch
from wireformat.timestamps import seconds
from wireformat.transport import BroadcastPeer, NotConnected, Received, StreamClient
from wireformat.transport.common import Address

# wall s: beacon the teamserver at least this often, also when sim time stands or runs fast
KEEPALIVE = 0.25


class AgentService:
    """One robot agent: ``await start()``, ``await closed()``, ``await close()``."""

    def __init__(self, settings: AgentSettings, core: AgentCore | None = None) -> None:
        self.settings = s = settings
        identity = Identity(s.team_name, s.team, s.number)
        self.core = core or AgentCore(identity, wall_clock=time.time)
        self.log = structlog.get_logger("robot_agent").bind(
            robot=s.number, team=s.color, team_name=s.team_name
        )
        self.sim = StreamClient(
            *s.sim, on_message=self._on_sim, on_connect=self._sim_up,
            on_disconnect=self._sim_down, backoff=s.reconnect,
        )  # fmt: skip
        ts_host, ts_port = s.teamserver_address
        self.teamserver = StreamClient(
            ts_host, ts_port, on_message=self._on_teamserver, on_connect=self._teamserver_up,
            on_disconnect=self._teamserver_down, backoff=s.reconnect,
            session_factory=(
                (lambda: TeamLinkSession.robot(s.key, int(s.team), s.number)) if s.key else None
            ),
        )  # fmt: skip
        self.public = BroadcastPeer(
            s.refbox_host, s.public[0], s.public[1], on_message=self._on_public
        )
        team_send, team_recv = s.team_ports
        # Before our team is named the referee box may already encrypt: such datagrams are
        # dropped quietly, as by any robot.
        self.team_channel = BroadcastPeer(
            s.refbox_host, team_send, team_recv, on_message=self._on_team_channel,
            on_error=self._quiet,
        )  # fmt: skip
        self.welcomed = asyncio.Event()
        self._closed = asyncio.Event()
        self._last_keepalive = 0.0
        self._jobs: set[asyncio.Task[Any]] = set()
        self._classified: asyncio.Task[None] | None = None  # the last image being classified
        self.refused: str | None = None
        self.ticks = 0

    # -- lifecycle ---------------------------------------------------------------------------
    async def start(self) -> None:
        """Open every link and wait for the simulator's welcome."""
        await self.public.start()
        await self.team_channel.start()
        await self.teamserver.start()
        await self.sim.start()
        self._spawn(self._keepalive())
        self.log.info(
            "agent started", sim=_addr(self.settings.sim),
            teamserver=_addr(self.settings.teamserver_address),
        )  # fmt: skip
        await asyncio.wait_for(self.welcomed.wait(), self.settings.welcome_timeout)
        if self.refused is not None:
            raise ConnectionRefusedError(self.refused)
        self._spawn(self._warm_up())

    async def closed(self) -> None:
        """Returns once the agent stopped (``close``, or the simulator refused the robot)."""
        await self._closed.wait()

    async def close(self) -> None:
        for job in list(self._jobs):
            job.cancel()
        for job in list(self._jobs):
            with contextlib.suppress(asyncio.CancelledError):
                await job
        await self.sim.close()
        await self.teamserver.close()
        self.public.close()
        self.team_channel.close()
        self._closed.set()
        self.log.info("agent stopped", sim_time=round(self.core.now, 3))

    def _spawn(self, coroutine: Any) -> asyncio.Task[Any]:
        job = asyncio.get_running_loop().create_task(coroutine)
        self._jobs.add(job)
        job.add_done_callback(self._jobs.discard)
        return job

    async def _warm_up(self) -> None:
        """Load OpenCV and the light model off the event loop before the first reading."""
        started = time.perf_counter()
        await asyncio.to_thread(self.core.classifier)
        self.log.debug("light classifier loaded", seconds=round(time.perf_counter() - started, 3))

    async def _keepalive(self) -> None:
        while True:
            await asyncio.sleep(KEEPALIVE / 2)
            now = asyncio.get_running_loop().time()
            if now - self._last_keepalive >= KEEPALIVE:
                self._last_keepalive = now
                self._to_teamserver([self.core.beacon()])

    # -- the simulator -----------------------------------------------------------------------
    def _sim_up(self) -> None:
        me = self.core.identity
        hello = link.SimRobotHello(
            team_color=int(me.team), robot_number=me.number, team_name=me.team_name,  # type: ignore[arg-type]
            robot_name=me.peer_name,
        )  # fmt: skip
        self.sim.send(hello)
        self.log.info("simulator link up")

    def _sim_down(self, reason: str) -> None:
        self.log.warning("simulator link down", reason=reason)

    def _on_sim(self, received: Received) -> None:
        msg = received.message
        core = self.core
        if isinstance(msg, sensors.SimSensorFrame):
            core.on_frame(msg)
            if not core.lockstep:
                core.decide()
                self._flush()
        elif isinstance(msg, link.SimTick):
            self.ticks += 1
            if self._classified is None or self._classified.done():
                self._tick(msg.tick)
            else:  # this tick's decision waits for the images that came before it
                self._spawn(self._tick_after(self._classified, msg.tick))
        elif isinstance(msg, sensors.SimCameraImage):
            if not msg.HasField("request_seq") and core.reading_light:
                before = self._classified
                self._classified = self._spawn(self._classify(before, msg))
        elif isinstance(msg, link.SimGripperResult):
            core.on_grip_result(msg)
        elif isinstance(msg, link.SimRobotWelcome):
            try:
                core.on_welcome(msg)
            except ConnectionRefusedError as refused:
                self.log.error("simulator refused the robot", reason=str(refused))
                self.refused = str(refused)
                self.welcomed.set()
                self._closed.set()
                return
            self._flush()
            self.welcomed.set()
        self._log_notes()

    def _tick(self, tick: int) -> None:
        self.core.decide()
        self._flush(ack=tick)
        self._log_notes()

    async def _tick_after(self, classified: asyncio.Task[None], tick: int) -> None:
        with contextlib.suppress(Exception):
            await classified
        self._tick(tick)

    async def _classify(
        self, before: asyncio.Task[None] | None, msg: sensors.SimCameraImage
    ) -> None:
        """Classify one image off the event loop and feed it after the ones before it."""
        if before is not None:  # one at a time: in order, and the classifier is not shared
            with contextlib.suppress(Exception):
                await before
        classifier = await asyncio.to_thread(self.core.classifier)
        try:
            frame = await asyncio.to_thread(classifier.classify_encoded, msg.data)
        except ValueError as error:
            self.log.warning("camera image unreadable", error=str(error))
            return
        self.core.on_light_frame(seconds(msg.sim_time), frame)

    # -- the teamserver ----------------------------------------------------------------------
    def _teamserver_up(self) -> None:
        self.log.info(
            "teamserver link up", unacknowledged_results=self.core.reports.pending_results,
            unacknowledged_observations=self.core.reports.pending_observations,
        )  # fmt: skip
        self.core.on_teamserver_connected()
        self._flush(robot=False)

    def _teamserver_down(self, reason: str) -> None:
        self.log.warning("teamserver link down", reason=reason)

    def _on_teamserver(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, prs.PrsTask):
            self.core.on_task(msg)
        elif isinstance(msg, obs.TeamLinkAck):
            self.core.on_ack(msg)
        elif isinstance(msg, obs.TeamFieldBelief):
            self.core.on_field_belief(msg)
        self._log_notes()
        self._flush(robot=False)

    # -- the referee box ---------------------------------------------------------------------
    def _on_public(self, received: Received) -> None:
        msg = received.message
        if not isinstance(msg, GameState_pb2.GameState):
            return
        self.core.on_game_state(msg)
        me = self.core.identity
        switch = team_channel_switch(
            msg, team_color=int(me.team), team_name=me.team_name, key=self.settings.key,
            encrypted=self.team_channel.crypto.enabled,
        )  # fmt: skip
        if switch is not None:
            self.team_channel.set_crypto(switch)
            self.log.info("team channel", encrypted=switch.enabled)
        self._log_notes()

    def _on_team_channel(self, received: Received) -> None:
        msg = received.message
        if isinstance(msg, MachineInfo_pb2.MachineInfo):
            self.core.on_machine_info(msg)

    def _quiet(self, error: Exception, source: Address) -> None:
        return None

    # -- sending -----------------------------------------------------------------------------
    def _flush(self, robot: bool = True, ack: int | None = None) -> None:
        """Send what the core queued; ``robot`` false keeps the robot link's share for the
        next decision (in lockstep, commands go out with a tick only). With ``ack``, the
        tick's SimTickAck follows the commands in the same write, after what went to the
        referee box: the next tick, and with it the next sync, cannot start before that is on
        its way."""
        to_robot, to_teamserver, to_refbox = self.core.drain()
        if not robot:
            self.core.to_robot[:0] = to_robot
            to_robot = []
        self._to_teamserver(to_teamserver)
        for message in to_refbox:
            self.team_channel.send(message)
        if ack is not None:
            to_robot.append(link.SimTickAck(tick=ack))
        if to_robot and self.sim.connected:
            self.sim.send_all(to_robot)

    def _to_teamserver(self, messages: list[Message]) -> None:
        # what must arrive stays in the core's pending reports and goes again after a reconnect
        if not messages:
            return
        self._last_keepalive = asyncio.get_running_loop().time()
        with contextlib.suppress(NotConnected):
            self.teamserver.send_all(messages)  # one write

    def _log_notes(self) -> None:
        notes, self.core.notes = self.core.notes, []
        for event, fields in notes:
            level = fields.pop("level", "info")
            getattr(self.log, level)(event, sim_time=round(self.core.now, 3), **fields)


def _addr(address: tuple[str, int]) -> str:
    return f"{address[0]}:{address[1]}"
