"""A small task sender for trying plans by hand: it plays the teamserver for one task.

It listens where the agent expects its teamserver, waits for the beacon of robot ``number``,
sends one PrsTask, prints every observation (and acknowledges it, as the teamserver does) and
the result, and returns the result (``rcll agent task explore --zone 3``).
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from dataclasses import dataclass

from google.protobuf.message import Message

from field_model import Team
from field_model.products import BaseColor, CapColor, RingColor
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2
from wireformat.msgs.rcll_team import PrsTask_pb2 as prs
from wireformat.msgs.rcll_team import TeamObservations_pb2 as obs
from wireformat.team_auth import TeamLinkSession
from wireformat.transport import Received, StreamConnection, StreamServer

TASK_KINDS = (
    "explore", "move", "get-workpiece", "prepare-cap", "mount-ring", "mount-cap", "feed-slide",
    "dispose", "deliver",
)  # fmt: skip


@dataclass(frozen=True)
class TaskOptions:
    """What the task says; which fields a kind needs is checked by the agent (REJECTED)."""

    kind: str
    machine: str = ""
    zone: int | None = None
    side: str = ""
    waypoint: str = ""
    point: tuple[float, float, float] | None = None
    base_color: str | None = None
    ring_color: str | None = None
    cap_color: str | None = None
    gate: int | None = None
    ring_station: str = ""


def build_task(team: Team, task_id: int, robot: int, o: TaskOptions) -> prs.PrsTask:
    """The PrsTask for the options (ValueError when a required option is missing)."""
    msg = prs.PrsTask(teamColor=int(team), taskId=task_id, robotId=robot)  # type: ignore[arg-type]

    def need(value: object, what: str) -> None:
        if not value:
            raise ValueError(f"{o.kind} needs {what}")

    if o.kind == "explore":
        if o.zone is None and not o.machine:
            raise ValueError("explore needs --zone or --machine")
        zone = "" if o.zone is None else f"Z{o.zone}"
        msg.exploreTask.CopyFrom(
            prs.ExploreMachineTask(machine=o.machine, side=o.side, zoneId=zone)
        )
    elif o.kind == "move":
        if o.point is not None:
            msg.moveTask.x, msg.moveTask.y, msg.moveTask.ori = o.point
        elif o.waypoint:
            msg.moveTask.waypoint = o.waypoint
        elif o.zone is not None:
            msg.moveTask.zone = o.zone  # type: ignore[assignment]
        else:
            raise ValueError("move needs --point, --waypoint or --zone")
    elif o.kind == "get-workpiece":
        need(o.machine, "--machine")
        msg.getWorkPieceTask.providing_station = o.machine
        if o.base_color:
            msg.getWorkPieceTask.base_color = int(BaseColor[o.base_color.upper()])  # type: ignore[assignment]
    elif o.kind == "prepare-cap":
        need(o.machine, "--machine")
        msg.prepareCapTask.cap_station = o.machine
        msg.prepareCapTask.cap_color = (o.cap_color or "").upper()
    elif o.kind in ("mount-ring", "mount-cap"):
        need(o.machine, "--machine")
        if o.kind == "mount-ring":
            need(o.ring_color, "--ring-color")
            msg.mountRingTask.ring_station = o.machine
            msg.mountRingTask.ring_color = int(RingColor[(o.ring_color or "").upper()])  # type: ignore[assignment]
        else:
            msg.mountCapTask.cap_station = o.machine
            msg.mountCapTask.cap_color = int(CapColor[(o.cap_color or "black").upper()])  # type: ignore[assignment]
    elif o.kind == "feed-slide":
        need(o.machine, "--machine")
        msg.feedSlideTask.ring_station = o.machine
        if o.base_color:
            msg.feedSlideTask.base_color = int(BaseColor[o.base_color.upper()])  # type: ignore[assignment]
    elif o.kind == "dispose":
        need(o.machine, "--machine")
        msg.disposeWorkPieceTask.station = o.machine
        if o.ring_station:
            msg.disposeWorkPieceTask.feed_ring_station = o.ring_station
    elif o.kind == "deliver":
        need(o.machine, "--machine")
        msg.deliverWorkPieceTask.delivered_station = o.machine
        if o.gate is not None:
            msg.deliverWorkPieceTask.gate = o.gate
    else:
        raise ValueError(f"no task kind {o.kind!r}; one of {', '.join(TASK_KINDS)}")
    return msg


def describe(message: Message) -> str:
    """One line per message, for the terminal."""
    if isinstance(message, obs.MachineObservation):
        return (
            f"machine  {message.machineName} in Z{message.machineZone} "
            f"(confidence {message.machineZoneConfidence:.2f})"
        )
    if isinstance(message, obs.LightObservation):
        names = ("OFF", "ON", "BLINK")
        lamps = (
            f"red {names[message.red]} yellow {names[message.yellow]} green {names[message.green]}"
        )
        where = f"{message.machineName} in Z{message.machineZone}"
        return f"light    {where}: {lamps} ({message.confidence:.2f})"
    if isinstance(message, obs.ZoneObservation):
        return f"zone     Z{message.zone} searched: empty"
    if isinstance(message, prs.PrsTask):
        result = prs.PrsTask.ExecutionResult.Name(message.executionResult)
        if message.executionResult == prs.PrsTask.FAIL:
            reason = prs.FailureReason.Name(message.failureReason)
            result += f" {reason}: {message.failureText}"
        return f"result   task {message.taskId}: {result} (holding: {message.holding})"
    return message.DESCRIPTOR.name


class TaskSender:
    """Plays the teamserver for one task; ``await run()`` returns the result."""

    def __init__(
        self, host: str, port: int, team: Team, robot: int, task: prs.PrsTask,
        show: Callable[[str], None] = print, key: str | None = "randomkey",
    ) -> None:  # fmt: skip
        """``key``: the team's key, as the agent's ``--key`` (None or "": plaintext)."""
        self.team, self.robot, self.task, self.show = team, robot, task, show
        self.server = StreamServer(
            port, host, on_message=self._on,
            session_factory=(lambda: TeamLinkSession.server(key)) if key else None,
        )  # fmt: skip
        self.observations: list[Message] = []
        self._result: asyncio.Future[prs.PrsTask] | None = None
        self._sent = False

    async def run(self, timeout: float) -> prs.PrsTask:
        """Listen, send the task to the robot once it beacons, wait for its result."""
        self._result = asyncio.get_running_loop().create_future()
        await self.server.start()
        self.show(f"waiting for robot {self.robot} on port {self.server.port}")
        try:
            return await asyncio.wait_for(self._result, timeout)
        finally:
            await self.server.close()

    def _on(self, conn: StreamConnection, received: Received) -> None:
        msg = received.message
        if isinstance(msg, BeaconSignal_pb2.BeaconSignal):
            if not self._sent and msg.number == self.robot and msg.team_color == int(self.team):
                self._sent = True
                conn.send(self.task)
                self.show(f"sent     task {self.task.taskId} to {msg.peer_name}")
        elif isinstance(msg, obs.MachineObservation | obs.LightObservation | obs.ZoneObservation):
            self.observations.append(msg)
            self.show(describe(msg))
            conn.send(obs.TeamLinkAck(robotId=msg.robotId, observationIds=[msg.observationId]))
        elif isinstance(msg, prs.PrsTask) and msg.taskId == self.task.taskId:
            conn.send(obs.TeamLinkAck(robotId=msg.robotId, resultTaskIds=[msg.taskId]))
            self.show(describe(msg))
            if self._result is not None and not self._result.done():
                self._result.set_result(msg)
